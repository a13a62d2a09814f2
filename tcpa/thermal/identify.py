"""Identification of a muscle from what a lab records in time (the fit-thermal stage's numerics).

Every parameter is a scene value (dotted name), so a fit applies to any other stage
(``--params``): the heat capacity through ``actuation.specific_heat``, the loss through
``actuation.h`` (constant convection) or ``actuation.h_scale`` (convection that follows the
temperature), ``actuation.resistance_coefficient``, the lag ``model.softening_lag``, and any
field ``[fit] free`` names, e.g. the rigidities' temperature law, so that the force per degree
comes from the rod model and not from a separate gain. Several runs are fitted at once, each
weighted by its own noise. A *mechanism* is a choice of temperature law (linear, glass
transition), heat loss (constant h, natural convection with the scene's radiation) and lag (on,
off); each brings its own free parameters, and mechanisms are compared by AIC (as ``validate``
compares readings). Uncertainties (1 sigma) from the Jacobian scaled by the residual variance.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from itertools import product

import numpy as np
from scipy.optimize import least_squares

from tcpa.errors import InputError, SceneError
from tcpa.physics.effects import assembly
from tcpa.physics.model import build_model
from tcpa.thermal.response import run

#: Physical bounds of the parameters a mechanism frees (overridden by ``[fit] free``), and
#: whether each is searched on a log scale.
BOUNDS = {
    "actuation.specific_heat": (300.0, 6000.0, True),
    "actuation.h": (1.0, 500.0, True),
    "actuation.h_scale": (0.2, 5.0, True),
    "actuation.resistance_coefficient": (-0.01, 0.01, False),
    "model.softening_lag": (0.01, 100.0, True),
    "material.glass_transition_temperature": (30.0, 120.0, False),
    "material.glass_transition_width": (1.0, 40.0, False),
}
RUBBERY_BOUNDS = (0.02, 1.0)
#: Residual of a sample without a prediction (in noise units): large, finite.
NO_PREDICTION = 1e3


@dataclass(frozen=True)
class Mechanism:
    """A temperature law, a heat loss and a lag: what can make heating and cooling differ."""

    law: str  # "linear" | "glass_transition" | "scene"
    convection: str  # "constant" | "natural" | "scene"
    lag: bool

    @property
    def name(self) -> str:
        if self.law == "scene":
            return "scene"
        law = {"linear": "linear", "glass_transition": "glass"}[self.law]
        loss = {"constant": "const h", "natural": "natural"}[self.convection]
        return f"{law}, {loss}" + (", lag" if self.lag else "")

    def overrides(self) -> dict:
        out = {}
        if self.law != "scene":
            out["model.softening_law"] = self.law
        if self.convection != "scene":
            out["actuation.convection"] = self.convection
        if not self.lag:
            out["model.softening_lag"] = 0.0
        return out


#: The mechanisms ``all`` compares: every law x heat loss x lag.
ALL = tuple(
    Mechanism(law, conv, lag)
    for law, conv, lag in product(("linear", "glass_transition"), ("constant", "natural"), (False, True))
)


def mechanisms(spec: str, records) -> list[Mechanism]:
    """``scene``: the scene's own law and heat loss, the lag when something mechanical is
    recorded; ``all``: every combination (:data:`ALL`)."""
    mechanical = any(q != "temperature" for r in records for q in r.values)
    if spec == "scene":
        return [Mechanism("scene", "scene", mechanical)]
    if spec == "all":
        return list(ALL) if mechanical else [m for m in ALL if m.law == "linear" and not m.lag]
    raise InputError(f"mechanisms = {spec!r}: 'scene' or 'all'")


def _group_refs(scene) -> dict[str, float]:
    """Softening group -> its smallest reference rigidity at T_ref (what a linear slope may take)."""
    model = build_model(scene)
    ref = assembly.reference_rigidities(scene, model.effects)
    out: dict[str, float] = {}
    for name, spec in assembly.rigidity_specs(model.effects).items():
        if spec.group in scene.model.softening and np.isfinite(ref[name]):
            out[spec.group] = min(out.get(spec.group, math.inf), float(ref[name]))
    return out


def _law_parameters(scene, law: str) -> dict[str, tuple[float, float, bool]]:
    groups = _group_refs(scene)
    if law == "glass_transition":
        out = {k: BOUNDS[k] for k in ("material.glass_transition_temperature", "material.glass_transition_width")}
        out.update({f"material.{g}_rubbery_fraction": (*RUBBERY_BOUNDS, False) for g in groups})
        return out
    span = max(scene.temperatures.actuation - scene.material.T_ref, 1.0)
    return {f"material.{g}_rigidity_slope": (-0.999 * X / span, 0.0, False) for g, X in groups.items()}


def free_parameters(scene, mech: Mechanism, records) -> dict[str, tuple[float, float, bool]]:
    """Dotted name -> (low, high, log scale) of what this mechanism fits to these records."""
    sc = scene.with_values(mech.overrides())
    has_T = any("temperature" in r.values for r in records)
    mechanical = any(q != "temperature" for r in records for q in r.values)
    free = {"actuation.specific_heat": BOUNDS["actuation.specific_heat"]}
    if has_T:  # the loss is seen only in a recorded temperature (else it trades with the law)
        key = "actuation.h_scale" if sc.actuation.convection == "natural" else "actuation.h"
        free[key] = BOUNDS[key]
        if any(r.kind == "current" for r in records):
            free["actuation.resistance_coefficient"] = BOUNDS["actuation.resistance_coefficient"]
    if mechanical and mech.lag:
        free["model.softening_lag"] = BOUNDS["model.softening_lag"]
    law_params = {**_law_parameters(sc, "linear"), **_law_parameters(sc, "glass_transition")}
    if mechanical and mech.law != "scene":
        free.update(_law_parameters(sc, mech.law))
    for name, (lo, hi) in scene.fit.free.items():
        if name in law_params and mech.law != "scene" and name not in free:
            continue  # a parameter of the other law
        free[name] = (float(lo), float(hi), lo > 0 and hi / lo > 20)
    return free


def simulate(scene, record, quiet: bool = True) -> dict:
    """What the model predicts of each recorded quantity of ``record`` (its times and input),
    with the status of every sample and the warnings of the run."""
    sc = scene.with_values({"actuation.input": record.kind})
    with warnings.catch_warnings():
        if quiet:
            warnings.simplefilter("ignore")
        res = run(sc, t=record.time, u=record.input)
    out = {"status": res["status"], "warnings": res["warnings"], "temperature_model": res["temperature"]}
    for q in record.values:
        if q == "temperature":
            out[q] = res["temperature"]
        elif q == "force":
            out[q] = res["force"]
        elif q == "force_change":
            out[q] = res["force"] - res["force"][0]
        elif q == "strain":
            out[q] = res["strain"]
        elif q == "displacement":
            out[q] = (res["strain"] - res["strain"][0]) * sc.muscle_length
    return out


@dataclass
class MechanismFit:
    """One mechanism fitted to the records."""

    mechanism: Mechanism
    params: dict[str, float]
    uncertainty: dict[str, float]
    at_bound: list[str]
    rss: float
    n: int
    k: int
    success: bool
    message: str
    predictions: list[dict] = field(default_factory=list)

    @property
    def aic(self) -> float:
        return self.n * math.log(max(self.rss, 1e-300) / self.n) + 2 * self.k

    @property
    def bic(self) -> float:
        return self.n * math.log(max(self.rss, 1e-300) / self.n) + self.k * math.log(self.n)


def _coords(free):
    names = list(free)
    lo = np.array([math.log(free[n][0]) if free[n][2] else free[n][0] for n in names])
    hi = np.array([math.log(free[n][1]) if free[n][2] else free[n][1] for n in names])
    logged = np.array([free[n][2] for n in names])
    return names, lo, hi, logged


def _starts(scene, names, lo, hi, logged) -> list[np.ndarray]:
    """The scene's values (clipped into the bounds), and for a glass transition two more T_g."""
    x0 = []
    for n, a, b, lg in zip(names, lo, hi, logged, strict=True):
        v = scene.value(n)
        v = (a + b) / 2 if v is None else (math.log(v) if lg and v > 0 else (a if lg else v))
        x0.append(min(max(v, a + 1e-6 * (b - a)), b - 1e-6 * (b - a)))
    out = [np.array(x0)]
    if "material.glass_transition_temperature" in names:
        i = names.index("material.glass_transition_temperature")
        for frac in (0.25, 0.75):
            x = out[0].copy()
            x[i] = lo[i] + frac * (hi[i] - lo[i])
            out.append(x)
    return out


def _sigmas(sol, p, names, logged, pinned, rss) -> list[float]:
    """1-sigma uncertainties from the Jacobian of the parameters inside their bounds, scaled by
    the residual variance; NaN for a parameter at a bound (no curvature there to read)."""
    free = ~pinned
    sig = [math.nan] * len(names)
    if not free.any():
        return sig
    J = sol.jac[:, free]
    s2 = rss / max(sol.fun.size - int(free.sum()), 1)
    try:
        sig_q = np.sqrt(np.maximum(np.diag(np.linalg.inv(J.T @ J)) * s2, 0.0))
    except np.linalg.LinAlgError:
        return sig
    for j, i in enumerate(np.flatnonzero(free)):
        sig[i] = p[names[i]] * sig_q[j] if logged[i] else sig_q[j]
    return sig


def fit_mechanism(scene, records, mech: Mechanism) -> MechanismFit:
    """Least squares (bounded) of this mechanism's free parameters to every record at once."""
    base = scene.with_values(mech.overrides())
    free = free_parameters(scene, mech, records)
    names, lo, hi, logged = _coords(free)
    n_samples = sum(r.time.size for r in records for _ in r.values)

    def values(q) -> dict[str, float]:
        return {n: float(math.exp(v) if lg else v) for n, v, lg in zip(names, q, logged, strict=True)}

    def resid(q):
        try:
            sc = base.with_values(values(q))
        except (SceneError, ValueError):
            return np.full(n_samples, NO_PREDICTION)
        out = []
        for r in records:
            m = simulate(sc, r)
            for quantity, y in r.values.items():
                s = max(r.noise[quantity], 1e-9 * max(np.ptp(y), 1e-300))
                out.append(
                    np.nan_to_num((m[quantity] - y) / s, nan=NO_PREDICTION, posinf=NO_PREDICTION, neginf=-NO_PREDICTION)
                )
        return np.concatenate(out)

    best = None
    for x0 in _starts(base, names, lo, hi, logged):
        sol = least_squares(
            resid, x0, bounds=(lo, hi), method="trf", x_scale=np.maximum(hi - lo, 1e-12) / 10, xtol=1e-10, ftol=1e-10
        )
        if best is None or sol.cost < best.cost:
            best = sol
    p = values(best.x)
    rss = float(np.sum(best.fun**2))
    width = hi - lo
    pinned = np.array([min(v - a, b - v) < 1e-3 * w for v, a, b, w in zip(best.x, lo, hi, width, strict=True)])
    at_bound = [n for n, pin in zip(names, pinned, strict=True) if pin]
    sig = _sigmas(best, p, names, logged, pinned, rss)
    final = base.with_values(p)
    preds = [simulate(final, r) for r in records]
    return MechanismFit(
        mech,
        p,
        dict(zip(names, map(float, sig), strict=True)),
        at_bound,
        rss,
        int(best.fun.size),
        len(names),
        bool(best.success),
        str(best.message),
        preds,
    )
