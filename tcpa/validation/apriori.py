"""The a priori scene: a muscle predicted from its fibre's datasheet and its recipe, with nothing
fitted.

From ``[specimen]`` alone (the datasheet: Young's modulus against temperature as a curve, or
glassy and rubbery moduli about a glass transition, or one modulus at T_ref; Poisson's ratio;
crystallinity; the recipe: link or inserted twist) every value the fit would otherwise supply:

- ``B = k_B E I`` and ``C = k_C G J`` at T_ref, ``G = E / 2(1 + nu)``, ``I = pi d^4/64``,
  ``J = 2 I`` of one fibre; ``k_B``, ``k_C`` the ply's factors (1 for a monocoil; a ply in its
  slipping limit, the bonded limit reported beside it);
- the softening as the secant of the datasheet's law from T_ref to the scene's hottest
  temperature: the bending rigidity follows ``E(T)``; of the torsional rigidity the crystalline
  share (the crystallinity) holds its modulus and the amorphous share takes the whole loss. A
  datasheet whose modulus falls below the crystalline share would make the amorphous rigidity
  negative: the loss is then held at ``LOSS_BOUNDS`` of :mod:`tcpa.validation.bounds` (95 %) and a
  note says so;
- ``tau_00 = 2 pi link - 1/l_0`` from the recorded link, else from the inserted twist (the
  link a coiling with held ends conserves);
- no coupling (``B_C1 = 0``), no slack, no cubic rigidity.

Each value comes with the field it came from (:attr:`APriori.rows`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tcpa.errors import SceneError
from tcpa.results.stage import Row
from tcpa.validation.bounds import LOSS_BOUNDS, mechanism_overrides
from tcpa.validation.ply import rod_factors

__all__ = ["APriori", "a_priori", "datasheet_modulus", "modulus_law"]


def modulus_law(specimen, material) -> tuple[str, object]:
    """Which datasheet law the specimen gives (``"curve"``, ``"glass"``, ``"constant"``) and
    ``E(T)`` [Pa] as a function of temperature [C] (scaled to ``specimen.modulus`` at T_ref when
    both a law and that value are given)."""
    sp = specimen
    if sp.modulus_curve is not None:
        Ts = np.array([p[0] for p in sp.modulus_curve], float)
        Es = np.array([p[1] for p in sp.modulus_curve], float)

        def curve(T):
            return np.interp(T, Ts, Es)

        law, E = "curve", curve
    elif sp.glass_transition_temperature is not None:
        Eg, Er, Tg, w = (
            sp.glassy_modulus,
            sp.rubbery_modulus,
            sp.glass_transition_temperature,
            sp.glass_transition_width,
        )

        def glass(T):
            return Er + (Eg - Er) * 0.5 * (1.0 - np.tanh((np.asarray(T, float) - Tg) / w))

        law, E = "glass", glass
    elif sp.modulus is not None:
        E0 = sp.modulus
        return "constant", lambda T: np.full(np.shape(T), E0, dtype=float)
    else:
        raise SceneError(
            "specimen: no datasheet modulus (modulus, modulus_curve or glassy/rubbery moduli with "
            "glass_transition_temperature): the a priori scene needs one"
        )
    if sp.modulus is None:
        return law, E
    scale = sp.modulus / float(E(material.T_ref))
    return law, (lambda T: scale * E(T))


def datasheet_modulus(scene, temperatures) -> np.ndarray:
    """``E(T)`` [Pa] at ``temperatures`` [C], checked to cover them (a curve is not extrapolated)."""
    sp = scene.specimen
    T = np.asarray(temperatures, float)
    if sp.modulus_curve is not None:
        lo, hi = sp.modulus_curve[0][0], sp.modulus_curve[-1][0]
        if T.min() < lo or T.max() > hi:
            raise SceneError(
                f"specimen.modulus_curve covers {lo:g}..{hi:g} C; the scene needs {T.min():g}..{T.max():g} C "
                "(T_ref and its test temperatures): extend the curve"
            )
    return modulus_law(sp, scene.material)[1](T)


def shear_modulus(scene, temperatures, E) -> tuple[float, ...]:
    """``G(T)`` [Pa] at ``temperatures`` [C]: the specimen's ``shear_modulus_curve`` (checked to
    cover them), else ``E/2(1 + poisson)`` of the moduli ``E`` at the same temperatures."""
    sp = scene.specimen
    if sp.shear_modulus_curve is None:
        return tuple(float(e) / (2 * (1 + sp.poisson)) for e in E)
    Ts = np.array([p[0] for p in sp.shear_modulus_curve], float)
    Gs = np.array([p[1] for p in sp.shear_modulus_curve], float)
    T = np.asarray(temperatures, float)
    if T.min() < Ts[0] or T.max() > Ts[-1]:
        raise SceneError(
            f"specimen.shear_modulus_curve covers {Ts[0]:g}..{Ts[-1]:g} C; the scene needs {T.min():g}..{T.max():g} "
            "C (T_ref and its test temperatures): extend the curve"
        )
    return tuple(float(g) for g in np.interp(T, Ts, Gs))


@dataclass
class APrioriRow(Row):
    """One a priori value: the quantity (a dotted scene name, or a modulus), its value and
    unit, and the field it came from."""

    quantity: str
    value: float
    unit: str
    from_: str


@dataclass
class SingleFit(Row):
    """One parameter freed from the a priori scene: the RMSE [N] its fit reaches and the share of
    the rung's gap to the direct fit it closes [%] (NaN until known)."""

    parameter: str
    rmse_N: float
    closes_pct_of_gap: float = math.nan


@dataclass
class APriori:
    """The a priori scene, its values with the field each came from, its bonded-ply variant
    (None for a monocoil) and notes."""

    scene: Any
    rows: list[APrioriRow] = field(default_factory=list)
    bonded: Any | None = None
    notes: list[str] = field(default_factory=list)

    def values(self) -> dict[str, float]:
        """The predicted scene values by dotted name."""
        return {r["quantity"]: r["value"] for r in self.rows if isinstance(r["value"], float)}


def held_twist(scene) -> tuple[float, str]:
    """The twist the coiling held, ``2 pi link - 1/l_0`` [rad/m] (the a priori ``tau_00``), from
    ``[specimen] link`` or else ``inserted_twist``, and the field it came from.

    Raises
    ------
    SceneError
        A specimen that records neither.
    """
    sp = scene.specimen
    _, l_0 = scene.rest_helix()
    if sp.link is not None:
        return 2 * math.pi * sp.link - 1.0 / l_0, "specimen.link (2 pi link - 1/l_0)"
    if sp.inserted_twist is not None:
        return 2 * math.pi * sp.inserted_twist - 1.0 / l_0, "specimen.inserted_twist (its link, conserved)"
    raise SceneError("specimen: neither link nor inserted_twist recorded: tau_00 has no a priori value")


def _rows(scene, law: str, v: dict) -> list[APrioriRow]:
    """The a priori values with the field each came from."""
    sp = scene.specimen
    d, nu, lam, T_ref, T_hot = v["d"], v["nu"], v["lam"], v["T_ref"], v["T_hot"]
    k_B, k_C, loss_B, loss_C = v["k_B"], v["k_C"], v["loss_B"], v["loss_C"]
    mod_from = {
        "curve": "specimen.modulus_curve" + (" scaled to specimen.modulus" if sp.modulus is not None else ""),
        "glass": "specimen.glassy/rubbery_modulus, glass_transition_temperature",
        "constant": "specimen.modulus",
    }[law]
    ply = f" x k_B = {k_B:.4g} (ply, slip limit)" if sp.fibers > 1 else ""
    plyc = f" x k_C = {k_C:.4g} (ply, slip limit)" if sp.fibers > 1 else ""
    lam_from = "specimen.crystallinity" if sp.crystallinity is not None else "material.crystallinity"
    return [
        APrioriRow("E(T_ref)", v["E_ref"], "Pa", f"{mod_from} at {T_ref:g} C"),
        APrioriRow(f"E({T_hot:g} C)", v["E_hot"], "Pa", mod_from),
        APrioriRow("material.bending_rigidity", v["B"], "N m^2", f"E I, d = {d * 1e3:g} mm{ply}"),
        APrioriRow(
            "material.torsional_rigidity",
            v["C"],
            "N m^2",
            (
                f"G J, G from specimen.shear_modulus_curve at {T_ref:g} C{plyc}"
                if sp.shear_modulus_curve is not None
                else f"G J, G = E/2(1 + {nu:g}) (specimen.poisson){plyc}"
            ),
        ),
        APrioriRow("material.crystallinity", float(lam), "-", lam_from),
        APrioriRow(
            "material.bending_rigidity_slope",
            v["slope_B"],
            "N m^2/C",
            f"secant of E(T), {T_ref:g}-{T_hot:g} C (loss {loss_B:.3f})",
        ),
        APrioriRow(
            "material.amorphous_rigidity_slope",
            v["slope_C"],
            "N m^2/C",
            f"secant of {'G' if sp.shear_modulus_curve is not None else 'E'}(T); the crystalline share "
            f"holds (amorphous loss {loss_C:.3f})",
        ),
        APrioriRow("geometry.initial_internal_twist", v["tau00"], "rad/m", v["tau_from"]),
        APrioriRow("coupling.B_C1", 0.0, "N m^2", "none a priori"),
        APrioriRow("protocol.slack", 0.0, "-", "none a priori"),
    ]


def _annealed(scene, tau00: float, tau_from: str, lam: float, law: dict | None) -> tuple[float, str]:
    """The held twist ``tau00`` after the recipe's anneal (``specimen.anneal_temperature`` and
    ``anneal_time``) under the relaxation ``law`` (the specification, section 16), with where it
    came from; unchanged without a law."""
    if law is None:
        return tau00, tau_from
    from tcpa.effects.twist_relaxation import law_spectrum, relaxation_time, relaxed_fraction

    sp = scene.specimen
    if sp.anneal_temperature is None or sp.anneal_time is None:
        raise SceneError(
            "specimen.anneal_temperature, anneal_time: the recipe's anneal is not recorded, so a relaxation law "
            "cannot say what it stored"
        )
    t_r = float(relaxation_time(sp.anneal_temperature, law["material.relaxation_time"],
                                law["material.relaxation_energy"], law["material.relaxation_temperature"],
                                law.get("material.relaxation_glass_temperature")))  # fmt: skip
    relaxed = relaxed_fraction(sp.anneal_time / t_r, *law_spectrum(law))
    how = (
        f"{tau_from}, annealed {sp.anneal_time:g} s at {sp.anneal_temperature:g} C: {relaxed:.3g} relaxed "
        f"(t_r {t_r:.3g} s), its amorphous share {1 - lam:g} kept"
    )
    return relaxed * (1.0 - lam) * tau00, how


def a_priori(scene, reading: str = "normal", relaxation: dict | None = None) -> APriori:
    """The scene predicted from its ``[specimen]`` datasheet and recipe (module docstring), as
    ``validate`` reads it (microstructure mechanism, ``reading``); with a ``relaxation`` law
    (``material.relaxation_*``, a fibre fit's), the stored twist is what the recipe's anneal
    leaves of the held one (the specification, section 16)."""
    sp, m = scene.specimen, scene.material
    T_ref = m.T_ref
    T_hot = max(scene.temperatures.actuation, scene.temperatures.low)
    law, _ = modulus_law(sp, m)
    E_ref, E_hot = (float(v) for v in datasheet_modulus(scene, [T_ref, T_hot]))
    nu = sp.poisson
    lam = sp.crystallinity if sp.crystallinity is not None else m.crystallinity
    d = sp.one_fiber_diameter(m)
    I = math.pi * d**4 / 64
    k_B, k_C = rod_factors(scene, "slip")
    B = k_B * E_ref * I
    G_ref, G_hot = shear_modulus(scene, [T_ref, T_hot], (E_ref, E_hot))
    C = k_C * G_ref * 2 * I
    ratio = E_hot / E_ref
    loss_B = 1.0 - ratio
    loss_C = (1.0 - G_hot / G_ref) / (1.0 - lam)  # of the amorphous share (1 - lam) C
    notes = []
    if law == "constant":
        notes.append("the datasheet gives one modulus: the rigidities do not soften (no temperature law)")
    hi = LOSS_BOUNDS[1]
    if loss_C > hi:
        notes.append(
            f"the datasheet's {'shear ' if sp.shear_modulus_curve is not None else ''}modulus at {T_hot:g} C is "
            f"{G_hot / G_ref:.3f} of T_ref's, below the crystalline share "
            f"{lam:g} that holds its modulus: the amorphous loss is held at {hi:.0%} (it would be {loss_C:.2f})"
        )
        loss_C = hi
    if loss_B > hi:
        notes.append(f"the bending loss {loss_B:.2f} is held at {hi:.0%}")
        loss_B = hi
    loss_B, loss_C = max(loss_B, 0.0), max(loss_C, 0.0)
    span = T_hot - T_ref
    slope_B = -loss_B * B / span if span > 0 else 0.0
    slope_C = -loss_C * (1 - lam) * C / span if span > 0 else 0.0
    tau00, tau_from = _annealed(scene, *held_twist(scene), lam, relaxation)
    rows = _rows(scene, law, dict(d=d, nu=nu, lam=lam, T_ref=T_ref, T_hot=T_hot, E_ref=E_ref, E_hot=E_hot, B=B, C=C,
                                  k_B=k_B, k_C=k_C, slope_B=slope_B, slope_C=slope_C, loss_B=loss_B, loss_C=loss_C,
                                  tau00=tau00, tau_from=tau_from))  # fmt: skip
    over = {
        **mechanism_overrides("microstructure", reading),
        "material.crystallinity": float(lam),
        "material.bending_rigidity": B,
        "material.torsional_rigidity": C,
        "material.bending_rigidity_slope": slope_B,
        "material.amorphous_rigidity_slope": slope_C,
        "material.cubic_torsional_rigidity": 0.0,
        "material.cubic_rigidity_slope": 0.0,
        "geometry.initial_internal_twist": tau00,
        "coupling.B_C1": 0.0,
        "protocol.slack": 0.0,
    }
    sc = scene.with_values(over)
    bonded = None
    if sp.fibers > 1:
        kb_b, kc_b = rod_factors(scene, "bonded")
        bonded = sc.with_values(
            {
                "material.bending_rigidity": B * kb_b / k_B,
                "material.torsional_rigidity": C * kc_b / k_C,
                "material.bending_rigidity_slope": slope_B * kb_b / k_B,
                "material.amorphous_rigidity_slope": slope_C * kc_b / k_C,
            }
        )
        notes.append(f"ply limit: bonded k_B = {kb_b:.4g}, k_C = {kc_b:.4g} (slip {k_B:.4g}, {k_C:.4g})")
    return APriori(sc, rows, bonded, notes)


@dataclass
class APrioriRung:
    """A dataset predicted before any fit, beside what fitting buys: RMSE [N] a priori (nothing
    fitted), with the slack alone fitted, of the direct fit and the data's cubic floor; for a
    ply the bonded limit a priori; the a priori prediction; the single parameters freed from
    the a priori scene with the RMSE each reaches (best first); notes."""

    dataset: str
    apriori_N: float
    slack_only_N: float
    direct_N: float
    floor_N: float
    bonded_N: float | None
    prediction: np.ndarray
    status: np.ndarray
    rows: list[APrioriRow]
    singles: list[SingleFit] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    #: RMSE [N] a priori with the stored twist an anneal leaves instead of the whole held twist
    #: (the specification, section 16, in the limit of an anneal long against t_r: the
    #: amorphous share of it, C_am / (C + C_am)).
    annealed_N: float = math.nan

    @property
    def ratio(self) -> float:
        """A priori RMSE over the direct fit's."""
        return self.apriori_N / self.direct_N if self.direct_N > 0 else math.nan

    @property
    def annealed_ratio(self) -> float:
        """A priori RMSE with the annealed stored twist over the direct fit's."""
        return self.annealed_N / self.direct_N if self.direct_N > 0 else math.nan


def _score_at(scene, data, params: dict):
    from tcpa.validation.bounds import SLACK_BOUNDS, LossObjective
    from tcpa.validation.scoring import score

    obj = LossObjective(scene, data, {"protocol.slack": SLACK_BOUNDS})
    return score(obj, params, data)


def _fit_only(scene, data, free: dict, starts: int, seed: int) -> float:
    from tcpa.fitting.fast import fit_fast
    from tcpa.validation.bounds import LossObjective
    from tcpa.validation.scoring import score

    obj = LossObjective(scene, data, free)
    fit = fit_fast(obj, seed=seed, starts=starts)
    return score(obj, fit.params, data).rmse_N


def annealed_twist(apriori_scene) -> float:
    """The stored twist a long anneal leaves of the a priori scene's (the whole held twist):
    its amorphous share at T_ref, ``C_am / (C + C_am) tau_00`` (the specification, section 16,
    with ``t_a`` long against ``t_r``)."""
    m = apriori_scene.material
    return (1.0 - m.crystallinity) * apriori_scene.geometry.initial_internal_twist


def apriori_rung(name: str, scene, data, direct_N: float, *, singles: bool = False, starts: int = 8, seed: int = 0):
    """The a priori rung of one dataset (:class:`APrioriRung`); ``singles``: also free one
    parameter at a time from the a priori scene (validate's bounds around it)."""
    from tcpa.validation.bounds import SLACK_BOUNDS
    from tcpa.validation.scoring import data_floor

    ap = a_priori(scene)
    s0 = _score_at(ap.scene, data, {"protocol.slack": 0.0})
    slack = _fit_only(ap.scene, data, {"protocol.slack": SLACK_BOUNDS}, starts, seed)
    bonded = None
    if ap.bonded is not None:
        bonded = _score_at(ap.bonded, data, {"protocol.slack": 0.0}).rmse_N
    rung = APrioriRung(
        name, s0.rmse_N, slack, direct_N, data_floor(data), bonded, s0.prediction, s0.status, ap.rows, notes=ap.notes
    )
    rung.annealed_N = _score_at(ap.scene.with_values({"geometry.initial_internal_twist": annealed_twist(ap.scene)}),
                                data, {"protocol.slack": 0.0}).rmse_N  # fmt: skip
    if singles:
        rung.singles = single_parameters(ap.scene, data, rung, starts=starts, seed=seed)
    return rung


def single_parameters(apriori_scene, data, rung: APrioriRung, *, starts: int = 8, seed: int = 0) -> list[SingleFit]:
    """One parameter at a time freed from the a priori scene (validate's bounds around it): the
    RMSE [N] each reaches and the share of the gap to the direct fit it closes, best first."""
    return with_gap_closed(single_fits(apriori_scene, data, starts=starts, seed=seed), rung)


def single_fits(apriori_scene, data, *, starts: int = 8, seed: int = 0) -> list[SingleFit]:
    """The fits of :func:`single_parameters` (parameter, RMSE [N]), best first: they need no
    direct fit, so they can run beside it."""
    from tcpa.validation.bounds import bounds

    box = bounds(apriori_scene, "microstructure", "normal")
    box.pop("geometry.initial_internal_twist", None)
    out = [SingleFit(p, _fit_only(apriori_scene, data, {p: b}, starts, seed)) for p, b in box.items()]
    return sorted(out, key=lambda r: r.rmse_N if math.isfinite(r.rmse_N) else math.inf)


def with_gap_closed(fits: list[SingleFit], rung: APrioriRung) -> list[SingleFit]:
    """:func:`single_fits` rows with the share of the rung's gap each closes [%]."""
    return [dataclasses.replace(r, closes_pct_of_gap=_closes(rung.apriori_N, r.rmse_N, rung.direct_N)) for r in fits]


def _closes(apriori: float, reached: float, direct: float) -> float:
    """How much of the gap from the a priori RMSE to the direct fit's one freed parameter closes [%]."""
    gap = apriori - direct
    return 100.0 * (apriori - reached) / gap if gap > 0 and math.isfinite(reached) else math.nan
