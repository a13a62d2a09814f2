"""Validation on real data: readings x mechanisms x physical bounds, AIC/BIC, held-out checks.

For each real dataset (the shipped ones, listed in ``experiments/data/datasets.toml``, or any a
user brings with a scene whose ``[specimen]`` table describes the sample) and each reading of the rest curvature
(``model.bending_frame`` normal / material) the muscle is fitted with three mechanisms:

``microstructure``
    case B (two phases, Lambda = 0.3): the amorphous phase and the bending rigidity soften with
    temperature, the stored twist is released (the paper's mechanism); no thermal untwist.
``untwist``
    case A (one phase; C_tot and B soften): the stress-free twist shifts by ``u (T - T_ref)``
    (thermal untwist, Haines et al. 2014); no two-phase balance.
``both``
    case B with thermal untwist.

Bounds are physical and stated: B and C_tot within a factor ``FACTOR`` (3) of the reference
rigidities of the specimen (the scene's own table: for the shipped specimens the paper's DMA
table scaled by (d / 1 mm)^4, times the fibres of a ply; and, when ``[specimen] modulus`` is
recorded, E I and G J of the fibres; for a ply the upper bound uses the fully bonded bundle,
:mod:`tcpa.physics.effects.ply`); each softening slope
fitted as the fraction of the rigidity (B, or the amorphous part of C_tot) lost from T_ref to
the hottest test temperature, within 0 .. 95 % (the slopes follow from it); the untwist rate
within +-``UNTWIST_BOUND`` rad/m per C; the first-order coupling (normal reading) within the
positive-definite limit sqrt(B C_tot); the slack (rest length over clamp length minus 1) within
0 .. 10 %. tau_00 comes from the recorded initial link (``[specimen] link``: ``2 pi link -
1/l_0``) and is not fitted; where no link is recorded it is fitted from 0 to the twist of a 45
degree bias angle, ``2/d`` (a fibre snarls before that), and the report says so. The modulus
gives a second reference (E I, G J with G = E/3), reported beside the first. Every fit is also
set against the data's own floor: the RMSE of a cubic in strain per temperature.

Reported per dataset, reading and mechanism: RMSE [N] overall and per temperature, every
parameter with its reference value and whether it sits at a bound (within 0.1 % of the range),
AIC and BIC (Gaussian errors, n rows, k free parameters), and a held-out RMSE (fitted on every
other strain point of each temperature, predicting the rest). A prediction with non-finite
points is reported as failed for those points (status), never as a number.
"""

from __future__ import annotations

import math
import time
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from tcpa.errors import InputError
from tcpa.fitting.fast import fit_fast
from tcpa.fitting.objective import Objective
from tcpa.io.data import TensileData
from tcpa.io.paths import configs_dir, real_data_dir
from tcpa.physics.effects.ply import strand_factors
from tcpa.scene import load_scene
from tcpa.solver.status import Status

FACTOR = 3.0
UNTWIST_BOUND = 5.0  # [rad/m per C]
SLACK_BOUNDS = (0.0, 0.10)
#: Softening is fitted as the fraction of a rigidity lost from T_ref to the hottest test
#: temperature (so every point of the box is a valid scene); the slopes follow from it.
LOSS_B, LOSS_C = "softening.bending_loss", "softening.amorphous_loss"
LOSS_BOUNDS = (0.0, 0.95)
MECHANISMS = ("microstructure", "untwist", "both")
READINGS = ("normal", "material")


@dataclass(frozen=True)
class RealDataset:
    """A real dataset: its name, its measurement file and the scene of its specimen (with the
    ``[specimen]`` table: fibres, lay, recorded link and modulus)."""

    name: str
    data_path: Path
    scene: Any

    @property
    def file(self) -> str:
        return self.data_path.name


def shipped_datasets(data_dir: Path | None = None, every: bool = False) -> list[RealDataset]:
    """The shipped real datasets, from the manifest ``datasets.toml`` beside the data: those
    ``validate`` runs by default, or ``every`` one (also those named only on request,
    ``default = false``)."""
    data_dir = real_data_dir() if data_dir is None else Path(data_dir)
    if data_dir is None:
        raise FileNotFoundError("no real data found (experiments/data is missing)")
    manifest = data_dir / "datasets.toml"
    entries = tomllib.loads(manifest.read_text())["dataset"]
    return [
        RealDataset(e["name"], data_dir / e["file"], load_scene(configs_dir() / e["scene"]))
        for e in entries
        if every or e.get("default", True)
    ]


def references(scene) -> dict[str, dict[str, float]]:
    """Reference rigidities [N m^2] of the coiled rod: the scene's own table, and (when the
    specimen records one) from the modulus, E I and G J with G = E/3, times the fibres."""
    m, sp = scene.material, scene.specimen
    out = {
        "material.bending_rigidity": {"scene": m.bending_rigidity},
        "material.torsional_rigidity": {"scene": m.torsional_rigidity},
    }
    if sp.modulus is not None:
        d = sp.one_fiber_diameter(m)
        I = math.pi * d**4 / 64
        n = 1 if scene.model.ply != "one_rod" else sp.fibers  # a ply scene's table is one fibre's
        out["material.bending_rigidity"]["modulus"] = n * sp.modulus * I
        out["material.torsional_rigidity"]["modulus"] = n * sp.modulus / 3 * 2 * I
    return out


def as_ply(scene, limit: str):
    """A one-rod ply scene read as a ply of its fibres (``model.ply = limit``): its table divided
    by the number of fibres, as the fibre's starting values (the bounds then are the fibre's)."""
    m, n = scene.material, scene.specimen.fibers
    return scene.with_values(
        {
            "model.ply": limit,
            "material.bending_rigidity": m.bending_rigidity / n,
            "material.torsional_rigidity": m.torsional_rigidity / n,
            "material.bending_rigidity_slope": m.bending_rigidity_slope / n,
            "material.amorphous_rigidity_slope": m.amorphous_rigidity_slope / n,
        }
    )


def bonded_factor(scene) -> float:
    """Bending stiffness of the fully bonded ply over its fibres bending alone, without lay angle
    (the parallel-axis sum, :mod:`tcpa.physics.effects.ply`; 1 for one fibre)."""
    sp, m = scene.specimen, scene.material
    if sp.fibers == 1 or scene.model.ply != "one_rod":  # a ply model carries the bonding itself
        return 1.0
    k_b, _ = strand_factors(sp.fibers, sp.one_fiber_diameter(m), sp.lay_radius(m), 0.0, sp.poisson, "bonded")
    return k_b / sp.fibers


def snarl_twist(scene) -> float:
    """An upper bound of the rod's stored twist [rad/m]: a 45 degree surface (bias) angle,
    ``tan(45) = pi d N``, ``tau = 2 / d``; a fibre snarls before that."""
    return 2.0 / scene.material.fiber_diameter


def tau00_from_link(scene) -> float | None:
    """``tau_00 = 2 pi link - 1/l_0`` [rad/m] from the recorded link (MODEL.md section 1)."""
    if scene.specimen.link is None:
        return None
    _, l_0 = scene.rest_helix()
    return 2 * math.pi * scene.specimen.link - 1.0 / l_0


def data_floor(data: TensileData) -> float:
    """The data's own floor [N]: the RMSE of a cubic in strain fitted to each temperature."""
    res = []
    for t in np.unique(data.temperature):
        rows = data.temperature == t
        x, y = data.strain[rows], data.values[rows]
        deg = min(3, rows.sum() - 1)
        res.append(y - np.polyval(np.polyfit(x, y, deg), x))
    r = np.concatenate(res)
    return float(np.sqrt(np.mean(r**2)))


def mechanism_overrides(mechanism: str, reading: str) -> dict:
    base = {
        "model.bending_frame": reading,
        "model.slack": True,
        "model.softening": ["bending", "amorphous"],
        "model.coupling": 1 if reading == "normal" else 0,
        "coupling.B_C1": 0.0,
    }
    if mechanism == "microstructure":
        return {**base, "model.torsion": "B", "model.thermal_untwist": False}
    if mechanism == "untwist":
        return {**base, "model.torsion": "A", "model.thermal_untwist": True}
    if mechanism == "both":
        return {**base, "model.torsion": "B", "model.thermal_untwist": True}
    raise InputError(f"mechanism = {mechanism!r}: expected one of {', '.join(MECHANISMS)}")


def bounds(scene, mechanism: str, reading: str) -> dict[str, tuple[float, float]]:
    """The free parameters and their physical bounds (see the module docstring)."""
    ref = references(scene)
    rb, rc = ref["material.bending_rigidity"], ref["material.torsional_rigidity"]
    Bp, Cp = rb["scene"], rc["scene"]
    B_lo, B_hi = min(Bp, rb.get("modulus", Bp)) / FACTOR, FACTOR * bonded_factor(scene) * Bp
    C_lo, C_hi = min(Cp, rc.get("modulus", Cp)) / FACTOR, FACTOR * max(Cp, rc.get("modulus", Cp))
    out = {
        "material.bending_rigidity": (B_lo, B_hi),
        "material.torsional_rigidity": (C_lo, C_hi),
        LOSS_B: LOSS_BOUNDS,
        LOSS_C: LOSS_BOUNDS,
        "protocol.slack": SLACK_BOUNDS,
    }
    if mechanism in ("untwist", "both"):
        out["material.untwist_rate"] = (-UNTWIST_BOUND, UNTWIST_BOUND)
    if reading == "normal":
        lim = math.sqrt(B_hi * C_hi)
        out["coupling.B_C1"] = (-lim, lim)
    if scene.specimen.link is None:  # not recorded: fitted, from untwisted to the snarling bound
        out["geometry.initial_internal_twist"] = (0.0, snarl_twist(scene))
    out.update(scene.specimen.not_recorded)  # geometry the lab did not record, in its stated range
    return out


def _information(rss: float, n: int, k: int) -> tuple[float, float]:
    if not (math.isfinite(rss) and rss > 0):
        return math.nan, math.nan
    base = n * math.log(rss / n)
    return base + 2 * k, base + k * math.log(n)


def _subset(d: TensileData, rows: np.ndarray) -> TensileData:
    return replace(d, temperature=d.temperature[rows], strain=d.strain[rows], force=d.force[rows])


def _every_other(d: TensileData) -> tuple[np.ndarray, np.ndarray]:
    """Rows of every other strain point per temperature (fit) and the rest (held out)."""
    fit, held = [], []
    for t in np.unique(d.temperature):
        rows = np.flatnonzero(d.temperature == t)
        rows = rows[np.argsort(d.strain[rows], kind="stable")]
        fit += list(rows[0::2])
        held += list(rows[1::2])
    return np.sort(np.array(fit)), np.sort(np.array(held))


class _Objective(Objective):
    """The fit objective with the softening given as lost fractions (see :data:`LOSS_B`)."""

    def __init__(self, scene, data, free):
        self.span = max(scene.temperatures.actuation, scene.temperatures.low) - scene.material.T_ref
        super().__init__(scene, data, None, free=free)

    def scene_values(self, params: dict) -> dict:
        p = dict(params)
        m = self.base.material
        B = p.get("material.bending_rigidity", m.bending_rigidity)
        C = p.get("material.torsional_rigidity", m.torsional_rigidity)
        if LOSS_B in p:
            p["material.bending_rigidity_slope"] = -p.pop(LOSS_B) * B / self.span
        if LOSS_C in p:
            p["material.amorphous_rigidity_slope"] = -p.pop(LOSS_C) * (1.0 - m.crystallinity) * C / self.span
        return p


def fit_one(
    ds: RealDataset, scene, data: TensileData, mechanism: str, reading: str, *, starts: int = 32, seed: int = 0
) -> dict:
    """One dataset under one reading and mechanism: the fit, its scores and the held-out check."""
    over = mechanism_overrides(mechanism, reading)
    tau00 = tau00_from_link(scene)
    if tau00 is not None:
        over["geometry.initial_internal_twist"] = tau00
    base = scene.with_values(over)
    free = bounds(base, mechanism, reading)
    t0 = time.perf_counter()
    obj = _Objective(base, data, free)
    fit = fit_fast(obj, seed=seed, starts=starts)
    pred, st = obj.predict(fit.params)
    ok = np.isfinite(pred) & np.isin(st, [Status.CONVERGED, Status.FOLD])
    res = np.where(ok, pred - data.values, np.nan)
    n, k = int(data.values.size), len(free)
    rss = float(np.sum(res[ok] ** 2)) if ok.all() else math.nan
    rmse = math.sqrt(rss / n) if ok.all() else math.nan
    per_T = {
        f"{t:g}": (
            math.sqrt(float(np.mean(res[data.temperature == t] ** 2))) if ok[data.temperature == t].all() else math.nan
        )
        for t in np.unique(data.temperature)
    }
    aic, bic = _information(rss, n, k)
    # Held out: fit on every other strain point, predict the others.
    fr, hr = _every_other(data)
    obj_h = _Objective(base, _subset(data, fr), free)
    fit_h = fit_fast(obj_h, seed=seed, starts=starts)
    obj_p = _Objective(base, _subset(data, hr), free)
    ph, sh = obj_p.predict(fit_h.params)
    okh = np.isfinite(ph)
    held = math.sqrt(float(np.mean((ph - data.values[hr]) ** 2))) if okh.all() else math.nan
    ref = references(base)
    params = []
    for name, (lo, hi) in free.items():
        v = fit.params[name]
        at = min(abs(v - lo), abs(v - hi)) <= 1e-3 * (hi - lo)
        r = ref.get(name, {})
        params.append(
            dict(
                name=name,
                value=v,
                low=lo,
                high=hi,
                at_bound=bool(at),
                reference_scene=r.get("scene", math.nan),
                reference_modulus=r.get("modulus", math.nan),
            )
        )
    derived = {k: v for k, v in obj.scene_values(fit.params).items() if k.endswith("_slope")}
    return dict(
        dataset=ds.name,
        reading=reading,
        mechanism=mechanism,
        rmse_N=rmse,
        slopes=derived,
        rmse_per_T=per_T,
        aic=aic,
        bic=bic,
        n=n,
        k=k,
        heldout_rmse_N=held,
        floor_N=data_floor(data),
        tau_00_source="recorded link" if tau00 is not None else "fitted (no link recorded)",
        params=params,
        at_bound=[p["name"] for p in params if p["at_bound"]],
        prediction=pred,
        status=st,
        failed_points=int((~ok).sum()),
        wall_time_s=time.perf_counter() - t0,
    )


def verdict(rows: list[dict]) -> dict[str, str]:
    """Per reading: which mechanism the data support by AIC, and how strongly (Akaike weights;
    a difference below 2 does not discriminate)."""
    out = {}
    for reading in READINGS:
        rs = [r for r in rows if r["reading"] == reading and math.isfinite(r["aic"])]
        if not rs:
            out[reading] = "no mechanism fitted without failed points"
            continue
        rs.sort(key=lambda r: r["aic"])
        w = np.exp(-0.5 * (np.array([r["aic"] for r in rs]) - rs[0]["aic"]))
        w /= w.sum()
        if len(rs) == 1:
            out[reading] = f"{rs[0]['mechanism']} (the only one fitted)"
            continue
        d = rs[1]["aic"] - rs[0]["aic"]
        strength = (
            "the data do not discriminate"
            if d < 2
            else "weak support"
            if d < 4
            else "positive support"
            if d < 10
            else "strong support"
        )
        out[reading] = (
            f"{rs[0]['mechanism']} (AIC {rs[0]['aic']:.1f}; next {rs[1]['mechanism']} by "
            f"{d:.1f}: {strength}; Akaike weights "
            + ", ".join(f"{r['mechanism']} {wi:.2f}" for r, wi in zip(rs, w, strict=True))
            + ")"
        )
    return out


def table(rows: list[dict]) -> list[dict]:
    """The summary table: one row per dataset, reading and mechanism."""
    return [
        {
            "dataset": r["dataset"],
            "reading": r["reading"],
            "mechanism": r["mechanism"],
            "rmse_N": r["rmse_N"],
            **{f"rmse_{t}C": v for t, v in r["rmse_per_T"].items()},
            "heldout_N": r["heldout_rmse_N"],
            "floor_N": r["floor_N"],
            "x_floor": r["rmse_N"] / r["floor_N"] if r["floor_N"] > 0 else math.nan,
            "AIC": r["aic"],
            "BIC": r["bic"],
            "k": r["k"],
            "at_bound": ",".join(p.split(".")[-1] for p in r["at_bound"]) or "-",
        }
        for r in rows
    ]
