"""A free-end torsion record analysed and fitted as ``fit-fiber`` does: its branches and
cycles, the training, drift and loop reported apart, each mechanism fitted in rotation and
scored by AIC (:mod:`tcpa.fitting.free_end`), and another fibre of the same material predicted
from the fit.

The prediction carries the fitted material to fibre B: the crystallinity, the temperature law
(the linear law's relative slope ``zeta_C / C_am``, or the glass transition), the cubic term
relative to ``C_tot``, the lag; B's own ``C_tot`` from its specimen. Its ``tau_00`` follows the
hypothesis that the initial internal twist is proportional to the twist inserted before
annealing: ``tau_00,B = tau_00,A x inserted_B / inserted_A`` (``[specimen] inserted_twist``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tcpa.errors import DataError, SceneError
from tcpa.fitting import cycles as cy
from tcpa.fitting import free_end as fe
from tcpa.io.data import TorsionData
from tcpa.results.stage import Row

__all__ = ["Analysis", "Prediction", "analyse", "check_moves", "predict"]

#: Branch kinds ``--branches`` chooses from.
BRANCH_KINDS = {"heating": ("heating",), "cooling": ("cooling",), "both": ("heating", "cooling")}


@dataclass
class Analysis:
    """A free-end record, analysed and fitted."""

    record: fe.RotationRecord
    parts: list[cy.Branch]
    fitted_cycles: list[int]
    fits: list[fe.FreeEndFit]
    best: fe.FreeEndFit
    C_tot: float
    C_tot_source: str
    training: dict | None = None
    drift: list[cy.DriftRow] = field(default_factory=list)
    loops: list[cy.LoopRow] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def table(self) -> list[FibreMechanismRow]:
        """One row per mechanism, as ``validate`` reports them: k, RMSE, % of the reversible
        range, AIC and its difference from the best, parameters at a bound, notes."""
        best_aic = min(f.aic for f in self.fits)
        return [
            FibreMechanismRow(
                f.mechanism.name,
                f.k,
                f.rmse_rad,
                f.pct_of_range,
                f.aic,
                f.aic - best_aic,
                ", ".join(n.split(".")[-1] for n in f.at_bound) or "-",
                "yes" if f is self.best else "",
                "; ".join(f.notes) or "-",
            )
            for f in self.fits
        ]


@dataclass
class FibreMechanismRow(Row):
    """One mechanism fitted to a fibre's record: its parameters k, RMSE [rad] and % of the
    reversible range, AIC and its difference from the best, the parameters at a bound, whether
    it was chosen, and notes."""

    mechanism: str
    k: int
    rmse_rad: float
    pct_of_range: float
    aic: float
    delta_aic: float
    at_bound: str
    chosen: str
    notes: str


def check_moves(data: TorsionData) -> None:
    """One-line refusals: fewer than two temperatures, or a rotation that does not move above
    its own noise."""
    T = data.temperature
    if np.unique(np.round(T, 6)).size < 2 or np.ptp(T) <= 0:
        raise DataError(f"{data.path}: the record holds one temperature ({T[0]:g} C): a softening needs at least two")
    rot = data.rotation
    if rot.size < 3:
        raise DataError(f"{data.path}: {rot.size} free-end rows: too few to fit")
    noise = float(np.median(np.abs(np.diff(rot)))) / 0.6745 / np.sqrt(2.0) if rot.size > 2 else 0.0
    if np.ptp(rot) <= max(5.0 * noise, 1e-12):
        raise DataError(
            f"{data.path}: column 'rotation_rad' spans {np.ptp(rot):.3g} rad, within five times its noise "
            f"({noise:.3g} rad): nothing moves to fit"
        )


def _record(data: TorsionData, cycles: str | None, zero: str | None, branches: str):
    """The fitted record, its branches, the cycles chosen, and notes."""
    T, rot = data.temperature, data.rotation
    in_time = data.time is not None or data.cycle is not None
    if branches not in BRANCH_KINDS:
        raise DataError(f"--branches {branches!r}: one of {', '.join(BRANCH_KINDS)}")
    if zero is None:
        zero = "per-branch" if in_time else "none"
    if zero not in ("per-branch", "none"):
        raise DataError(f"--zero {zero!r}: 'per-branch' or 'none'")
    if not in_time:
        if zero == "per-branch":
            raise DataError(f"{data.path}: --zero per-branch needs a record in time (time_s or cycle)")
        return fe.RotationRecord(T, rot, None, [], zero="absolute"), [], [], []
    parts, notes = cy.branches(T, data.cycle)
    if not parts:
        raise DataError(f"{data.path}: no heating or cooling branch found in the temperature")
    chosen = cy.cycle_filter(cycles, [b.cycle for b in parts])
    fitted = [b for b in parts if b.cycle in chosen and b.kind in BRANCH_KINDS[branches]]
    if not fitted:
        raise DataError(f"{data.path}: cycles {chosen} hold no {branches} branch to fit")
    return fe.RotationRecord(T, rot, data.time, fitted, zero=zero), parts, chosen, notes


def _as_fitted(out: Analysis, scene, data: TorsionData, parts, scale: float) -> None:
    """The training, drift and loop of the chosen fit's rotation over the whole record, beside
    the measured ones (``*_model`` keys): what the fitted model makes of the same history."""
    best = out.best
    sc = scene.with_fitted({**best.mechanism.options(), **best.params}, check=False)
    rot, ok = fe.model_rotation(sc, out.record, best.lag_s)
    if not ok.all():
        return
    model = cy.training(rot, data.temperature, data.time, parts, scale)
    if out.training is not None and model is not None:
        out.training.update({"permanent_rad_model": model["permanent_rad"], "permanent_pct_of_range_model": model[
            "permanent_pct_of_range"]})  # fmt: skip
    for row, m in zip(out.drift, cy.drift(rot, data.temperature, parts, scale), strict=False):
        row.model.update({"drift_rad_model": m.drift_rad, "drift_pct_of_range_model": m.drift_pct_of_range})
    for loop, n in zip(out.loops, cy.loops(rot, data.temperature, parts), strict=False):
        loop.model.update({f"{k}_model": v for k, v in n.items() if k != "cycle"})


def analyse(
    scene,
    data: TorsionData,
    *,
    cycles: str | None = None,
    zero: str | None = None,
    branches: str = "heating",
    mechanisms: str = "all",
) -> Analysis:
    """Fit every mechanism to a free-end record (module docstring); the best by AIC."""
    check_moves(data)
    rec, parts, chosen, notes = _record(data, cycles, zero, branches)
    C_tot, source = fe.torque_scale(scene)
    mechs = fe.mechanisms(mechanisms, data.time is not None, scene)
    done: dict[fe.FibreMechanism, fe.FreeEndFit] = {}
    for m in sorted(
        mechs, key=lambda m: (m.cubic + m.lag + m.relax + m.wlf + m.spectrum, m.law)
    ):  # simpler first: they start the rest
        done[m] = fe.fit_mechanism(scene, rec, m, C_tot, fe.nested_starts(m, done))
    fits = [done[m] for m in mechs]
    # The best by AIC among the fits that converged with no parameter at a bound (a fit at a
    # bound is a finding, not a success) while the data still support them (within
    # SUPPORT_AIC of the best converged fit), else the best converged fit, else the best.
    from tcpa.fitting.selection import supported_best

    best = supported_best([f for f in fits if f.success] or fits, lambda f: f.aic, lambda f: not f.at_bound)
    out = Analysis(rec, parts, chosen, fits, best, C_tot, source, notes=list(notes))
    if parts:
        scale = rec.range_rad
        out.training = cy.training(data.rotation, data.temperature, data.time, parts, scale)
        out.drift = cy.drift(data.rotation, data.temperature, parts, scale)
        out.loops = cy.loops(data.rotation, data.temperature, parts)
        _as_fitted(out, scene, data, parts, scale)
        if 1 not in chosen and out.training is not None:
            out.notes.append("cycle 1 (the first heating: training) is reported apart, not fitted (--cycles)")
    if any(m.lag for m in mechs) and branches == "heating":
        out.notes.append("the lag is weakly identified from heating alone: --branches both tests the loop")
    return out


@dataclass
class Prediction:
    """Fibre B predicted from fibre A's fit, beside B's own direct fit (same mechanism)."""

    name: str
    params: dict
    tau_00_source: str
    rmse_rad: float
    pct_of_range: float
    range_rad: float
    prediction: np.ndarray
    record: fe.RotationRecord
    direct: fe.FreeEndFit


def carried(fit: fe.FreeEndFit, source_scene, target_scene, C_tot_A: float) -> tuple[dict, str]:
    """Fibre A's fitted material carried to fibre B (module docstring), and how tau_00 was set."""
    a, b = source_scene.specimen.inserted_twist, target_scene.specimen.inserted_twist
    if a is None or b is None:
        which = "the fitted fibre's" if a is None else "the predicted fibre's"
        raise SceneError(
            f"specimen.inserted_twist: {which} scene does not give it [turns/m]; a prediction takes tau_00 "
            "proportional to the inserted twist"
        )
    C_tot_B, _ = fe.torque_scale(target_scene)
    ratio = C_tot_B / C_tot_A
    p = dict(fit.params)
    p["material.torsional_rigidity"] = C_tot_B
    p["material.crystallinity"] = source_scene.material.crystallinity
    for k in (
        "material.amorphous_rigidity_slope",
        "material.cubic_torsional_rigidity",
        "material.cubic_rigidity_slope",
    ):
        if k in p:
            p[k] = float(p[k]) * ratio
    tau_A = float(p["torsion_test.initial_internal_twist"])
    p["torsion_test.initial_internal_twist"] = tau_A * b / a
    return p, f"tau_00,A x {b:g}/{a:g} turns/m (tau_00 proportional to the inserted twist)"


def predict(
    analysis: Analysis,
    source_scene,
    target_scene,
    data_B: TorsionData,
    name: str,
    *,
    cycles: str | None = None,
    zero: str | None = None,
    branches: str = "heating",
) -> Prediction:
    """Fibre B's record predicted from fibre A's fit (module docstring)."""
    check_moves(data_B)
    rec, _, _, _ = _record(data_B, cycles, zero, branches)
    params, how = carried(analysis.best, source_scene, target_scene, analysis.C_tot)
    mech = analysis.best.mechanism
    sc = target_scene.with_fitted({**mech.options(), **params}, check=False)
    rot, ok = fe.model_rotation(sc, rec, float(params.get("model.softening_lag", 0.0)))
    pred = rec.relative(np.where(ok, rot, np.nan))
    r = pred - rec.observed
    rmse = float(np.sqrt(np.nanmean(r**2))) if np.isfinite(r).any() else float("nan")
    C_tot_B, _ = fe.torque_scale(target_scene)
    direct = fe.fit_mechanism(target_scene, rec, mech, C_tot_B)
    return Prediction(name, params, how, rmse, 100.0 * rmse / rec.range_rad, rec.range_rad, pred, rec, direct)
