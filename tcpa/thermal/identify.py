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

from tcpa.effects import assembly
from tcpa.errors import InputError, SceneError
from tcpa.physics.model import build_model
from tcpa.thermal.response import ceiling_temperature, mark_past, run, thermal_path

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


def correlation_scale(scene) -> tuple[float, float, bool]:
    """Without a recorded temperature the loss comes from the convection correlation, with a
    scale on it bounded by the published correlations' spread (Churchill-Chu, Morgan,
    Kuehn-Goldstein) at the scene's convection length, from 1 K to the annealing temperature
    above the ambient: ``(1/r, r, log)`` (the specification, section 14)."""
    from tcpa.effects.convection_natural import correlation_spread
    from tcpa.thermal.lumped import length_of

    a = scene.actuation
    r = correlation_spread(length_of(scene), 1.0, max(scene.material.anneal_temperature - a.ambient, 2.0), a.ambient)
    return (1.0 / r, r, True)


#: Residual (in noise units) per degree C that a run's hottest fibre temperature passes the
#: annealing temperature: the fit is constrained to stay below it (where the loss is the one
#: thermal parameter freed, the constraint is a hard bound on it instead: :func:`loss_bound`).
ANNEAL_PENALTY = 100.0
#: The parameters of the thermal path (the fibre's temperature under an input): the heat
#: capacity, the loss and the resistance's temperature coefficient.
THERMAL = ("actuation.specific_heat", "actuation.h", "actuation.h_scale", "actuation.resistance_coefficient")
#: The rigidities that isometric and isotonic runs fitted together (or a static test at several
#: loads) fix through the muscle's compliance, freed within a factor :data:`RIGIDITY_SPAN` of the
#: scene's values.
RIGIDITIES = ("material.bending_rigidity", "material.torsional_rigidity")
#: The factor within which those rigidities are freed, either way from the scene's values.
RIGIDITY_SPAN = 5.0
#: The losses that a hard annealing bound applies to: the hottest temperature falls as they grow.
LOSSES = ("actuation.h", "actuation.h_scale")
#: T_g grid (fractions of the material's range) and widths [C] searched before the polish.
TG_GRID = (0.1, 0.3, 0.5, 0.7, 0.9)
WIDTH_GRID = (4.0, 12.0, 30.0)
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
        if not mechanical:
            return [m for m in ALL if m.law == "linear" and not m.lag]
        has_T = any("temperature" in r.values for r in records)
        # Without a temperature a constant h has no physical value to come from: the loss is
        # the convection correlation's.
        return [m for m in ALL if has_T or m.convection == "natural"]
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


def rigidity_bounds(scene) -> dict[str, tuple[float, float, bool]]:
    """The rigidities a compliance fixes, within :data:`RIGIDITY_SPAN` of the scene's values (log
    scale), or as ``[fit] free`` bounds them."""
    out = {}
    for n in RIGIDITIES:
        v = float(getattr(scene.material, n.split(".", 1)[1]))
        out[n] = (v / RIGIDITY_SPAN, v * RIGIDITY_SPAN, True)
    return out


def law_parameters(scene, law: str) -> dict[str, tuple[float, float, bool]]:
    """Dotted name -> (low, high, log scale) of the parameters of the temperature law ``law``
    (``"glass_transition"`` or ``"linear"``) within the material's range."""
    groups = _group_refs(scene)
    if law == "glass_transition":
        out = {k: BOUNDS[k] for k in ("material.glass_transition_temperature", "material.glass_transition_width")}
        out["material.glass_transition_temperature"] = glass_range(scene)
        out.update({f"material.{g}_rubbery_fraction": (*RUBBERY_BOUNDS, False) for g in groups})
        return out
    span = max(scene.temperatures.actuation - scene.material.T_ref, 1.0)
    return {f"material.{g}_rigidity_slope": (-0.999 * X / span, 0.0, False) for g, X in groups.items()}


def glass_range(scene) -> tuple[float, float, bool]:
    """Bounds of T_g [C]: above the reference temperature, below the annealing temperature.

    Raises
    ------
    SceneError
        An annealing temperature that leaves no room for a glass transition above T_ref.
    """
    m = scene.material
    lo = max(BOUNDS["material.glass_transition_temperature"][0], m.T_ref + 5.0)
    if not m.anneal_temperature > lo:
        raise SceneError(
            f"material.anneal_temperature = {m.anneal_temperature:g} C: a glass transition is fitted between "
            f"{lo:g} C (T_ref + 5, at least 30 C) and the annealing temperature, and this leaves no room"
        )
    return (lo, m.anneal_temperature, False)


def free_parameters(scene, mech: Mechanism, records, fixed=()) -> dict[str, tuple[float, float, bool]]:
    """Dotted name -> (low, high, log scale) of what this mechanism fits to these records, less
    the names ``fixed`` by another test (a static test's temperature law)."""
    sc = scene.with_values(mech.overrides())
    has_T = any("temperature" in r.values for r in records)
    mechanical = any(q != "temperature" for r in records for q in r.values)
    free = {}
    if has_T:  # a recorded temperature fixes the heat capacity and the loss
        free["actuation.specific_heat"] = BOUNDS["actuation.specific_heat"]
        key = "actuation.h_scale" if sc.actuation.convection == "natural" else "actuation.h"
        free[key] = BOUNDS[key]
        if any(r.kind == "current" for r in records):
            free["actuation.resistance_coefficient"] = BOUNDS["actuation.resistance_coefficient"]
    elif sc.actuation.convection == "natural" and "actuation.specific_heat" not in scene.fit.free:
        # Force alone does not fix the temperature scale: the heat capacity is the material's
        # (fitted only if [fit] free names it, and then the loss is the correlation's as it
        # stands, since the two trade) and the loss the correlation's, at most scaled.
        free["actuation.h_scale"] = correlation_scale(sc)
        if any(r.kind in ("voltage", "current") for r in records):
            # A supply held at a voltage or a current delivers a power that follows R(T): how the
            # force's rise bends with the level fixes the resistance's temperature coefficient.
            free["actuation.resistance_coefficient"] = BOUNDS["actuation.resistance_coefficient"]
    if mechanical and mech.lag:
        free["model.softening_lag"] = BOUNDS["model.softening_lag"]
    if {r.test for r in records} == {"isometric", "isotonic"}:
        # A held length's force is the stiffness times the stored twist's drive, a lifted
        # weight's stroke the drive over the stiffness: together they fix the compliance.
        free.update(rigidity_bounds(scene))
    groups = _group_refs(sc)  # the names of either law's parameters (their bounds are not needed here)
    law_params = {
        "material.glass_transition_temperature",
        "material.glass_transition_width",
        *(f"material.{g}_rubbery_fraction" for g in groups),
        *(f"material.{g}_rigidity_slope" for g in groups),
    }
    if mechanical and mech.law != "scene":
        free.update(law_parameters(sc, mech.law))
    for name, (lo, hi) in scene.fit.free.items():
        if name in law_params and mech.law != "scene" and name not in free:
            continue  # a parameter of the other law
        free[name] = (float(lo), float(hi), lo > 0 and hi / lo > 20)
    return {n: b for n, b in free.items() if n not in fixed}


def simulate(scene, record, quiet: bool = True, ceiling: str = "anneal") -> dict:
    """What the model predicts of each recorded quantity of ``record`` (its times and input),
    with the status of every sample and the warnings of the run. A fit or a prediction is
    outside the material past ``ceiling`` (``"anneal"``: the annealing temperature; ``"melt"``):
    those samples carry status 8."""
    sc = scene.with_values({"actuation.input": record.kind, **record.load})
    with warnings.catch_warnings():
        if quiet:
            warnings.simplefilter("ignore")
        res = run(sc, t=record.time, u=record.input)
    status = mark_past(res["status"], res["temperature"], ceiling_temperature(sc, ceiling))
    out = {"status": status, "warnings": res["warnings"], "temperature_model": res["temperature"]}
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
    #: Rank, condition and strong correlations of the Jacobian (:func:`identifiability`).
    identifiability: dict = field(default_factory=dict)
    #: Hottest fibre temperature [C] over every fitted and predicted run.
    hottest_C: float = math.nan
    #: Whether the annealing constraint holds the fit (hottest within 1 C of it).
    constraint_active: bool = False
    #: The hard bound of the annealing constraint on the loss, in words ("" where none applies,
    #: or it does not bind the bounds); ``admissible``: some value within the bounds keeps every
    #: constrained run below the annealing temperature.
    constraint: str = ""
    admissible: bool = True
    #: Values another test fixed (a static test's temperature law): set, not fitted.
    fixed: dict = field(default_factory=dict)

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


def _energy(record) -> float:
    """A run's input over time (its level times how long it is on): what makes it hot."""
    u = np.abs(np.asarray(record.input, float))
    return float(np.max(u)) * float(np.sum(np.diff(record.time) * (u[:-1] > 0)))


def _held_top(held) -> list:
    """Of the held-out runs, the one that can be hottest: of the largest input, the longest on
    at it (none when there are none)."""
    if not held:
        return []
    top = max(float(np.max(np.abs(r.input))) for r in held)
    at_top = [r for r in held if float(np.max(np.abs(r.input))) >= 0.999 * top]
    return [max(at_top, key=_energy)]


def _held_temperatures(base, held):
    """A function of the fitted values giving the hottest fibre temperature [C] of the held-out
    runs (what the fit will predict) that can be hottest (:func:`_held_top`; the thermal path
    alone: no equilibrium is solved). The final fit's hottest temperature is measured on every
    run (:func:`fit_mechanism`)."""
    held = _held_top(held)

    def hottest(values: dict) -> list[float]:
        out = []
        for r in held:
            sc = base.with_values({**values, "actuation.input": r.kind})
            T, _ = thermal_path(sc, r.time, r.input)
            out.append(float(np.max(T)))
        return out

    return hottest


def identifiability(jac: np.ndarray, names: list[str], pinned: np.ndarray) -> dict:
    """What the records identify: the rank of the (column-scaled) Jacobian of the parameters
    inside their bounds, its condition number and the pairs correlated beyond 0.95."""
    free = ~pinned
    J = jac[:, free]
    kept = [n for n, f in zip(names, free, strict=True) if f]
    if J.shape[1] == 0:
        return {"rank": 0, "k": 0, "condition": math.nan, "correlated": ""}
    norms = np.linalg.norm(J, axis=0)
    Js = J / np.where(norms > 0, norms, 1.0)
    sv = np.linalg.svd(Js, compute_uv=False)
    rank = int(np.sum(sv > 1e-6 * sv[0])) if sv[0] > 0 else 0
    pairs = []
    try:
        cov = np.linalg.inv(Js.T @ Js)
        d = np.sqrt(np.abs(np.diag(cov)))
        corr = cov / np.outer(d, d)
        for i in range(len(kept)):
            for j in range(i + 1, len(kept)):
                if abs(corr[i, j]) > 0.95:
                    pairs.append(f"{kept[i]} ~ {kept[j]} ({corr[i, j]:+.3f})")
    except np.linalg.LinAlgError:
        pairs.append("singular: some parameters are not identified")
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    return {"rank": rank, "k": len(kept), "condition": cond, "correlated": "; ".join(pairs)}


def loss_bound(base, runs, name: str, lo: float, hi: float, logged: bool, limit: float) -> tuple[float, str, bool]:
    """The hard annealing constraint on the one thermal parameter freed, a loss (``name``, in the
    fit's coordinate: its log when ``logged``): the least value within ``[lo, hi]`` at which
    every run of ``runs`` keeps its fibre at or below ``limit`` [C] (the hottest temperature falls
    as the loss grows), found by bisection on the thermal path alone. Returns the new lower
    bound, what it says, and whether any value in the bounds is admissible (when none is: ``hi``,
    and why)."""

    def hottest(q: float) -> tuple[float, str]:
        v = math.exp(q) if logged else q
        out = (-math.inf, "")
        for r in runs:
            T, _ = thermal_path(base.with_values({name: v, "actuation.input": r.kind}), r.time, r.input)
            out = max(out, (float(np.max(T)), r.name))
        return out

    plain = (lambda q: math.exp(q)) if logged else (lambda q: q)
    T_lo, _ = hottest(lo)
    if T_lo <= limit:
        return lo, "", True
    T_hi, run = hottest(hi)
    if T_hi > limit:
        return (
            hi,
            (
                f"no admissible fit: even at {name} = {plain(hi):.4g}, its bound, run {run} heats the fibre to "
                f"{T_hi:.4g} C, past its annealing temperature {limit:g} C"
            ),
            False,
        )
    a, b = lo, hi  # hottest(a) > limit >= hottest(b)
    for _ in range(60):
        if b - a <= 1e-9 * max(1.0, abs(b)):
            break
        m = 0.5 * (a + b)
        if hottest(m)[0] > limit:
            a = m
        else:
            b = m
    return b, f"{name} >= {plain(b):.4g} keeps every run below the annealing temperature {limit:g} C", True


def fit_mechanism(
    scene, records, mech: Mechanism, held=(), start: dict[str, float] | None = None, fixed: dict | None = None
) -> MechanismFit:
    """Least squares (bounded) of this mechanism's free parameters to every record at once
    (``start``: the optimum of a mechanism it contains, e.g. the same law without the lag),
    constrained so that the hottest fibre temperature of every fitted and ``held`` (to be
    predicted) run stays below the annealing temperature; a glass transition is searched on
    a grid of T_g and widths over the material's range before the polish. ``fixed``: values
    another test fixed (a static test's law), set and not fitted."""
    fixed = dict(fixed or {})
    base = scene.with_values({**mech.overrides(), **fixed})
    free = free_parameters(scene, mech, records, fixed)
    names, lo, hi, logged = _coords(free)
    n_samples = sum(r.time.size for r in records for _ in r.values)
    limit = base.material.anneal_temperature
    hottest_held = _held_temperatures(base, held)
    constraint, admissible = "", True
    thermal = [n for n in names if n in THERMAL]
    if len(thermal) == 1 and thermal[0] in LOSSES:  # the constraint as a hard bound on the loss
        j = names.index(thermal[0])
        top = _held_top(held)
        bound, constraint, admissible = loss_bound(base, [*records, *top], names[j], lo[j], hi[j], logged[j], limit)
        lo[j] = min(bound, hi[j] - 1e-6 * (hi[j] - lo[j]))  # (least squares needs low < high)

    def values(q) -> dict[str, float]:
        return {n: float(math.exp(v) if lg else v) for n, v, lg in zip(names, q, logged, strict=True)}

    def resid(q):
        # Within their bounds the values make a valid scene field by field; the rules that span
        # effects (every rigidity positive over the range) are asked as a flag, not caught.
        sc = base.with_fitted(values(q), check=False)
        if assembly.admissibility(sc)[1] is not None:
            return np.full(n_samples + len(records) + len(held), NO_PREDICTION)
        out, hot = [], []
        for r in records:
            m = simulate(sc, r)
            hot.append(float(np.max(m["temperature_model"])))
            for quantity, y in r.values.items():
                s = max(r.noise[quantity], 1e-9 * max(np.ptp(y), 1e-300))
                out.append(
                    np.nan_to_num((m[quantity] - y) / s, nan=NO_PREDICTION, posinf=NO_PREDICTION, neginf=-NO_PREDICTION)
                )
        hot += hottest_held(values(q))
        out.append(ANNEAL_PENALTY * np.maximum(np.array(hot) - limit, 0.0))
        return np.concatenate(out)

    if start is None:
        starts = _grid_starts(resid, _starts(base, names, lo, hi, logged), names, lo, hi)
    else:  # a nested fit: from the simpler mechanism's optimum, and the best point of the grid
        given = _starts(base.with_values({k: v for k, v in start.items() if k in names}), names, lo, hi, logged)[0]
        starts = [given, *_grid_starts(resid, [given], names, lo, hi, keep=1)]
    best = _polish(resid, starts, lo, hi)
    p = values(best.x)
    n_data = n_samples
    rss = float(np.sum(best.fun[:n_data] ** 2))
    width = hi - lo
    pinned = np.array([min(v - a, b - v) < 1e-3 * w for v, a, b, w in zip(best.x, lo, hi, width, strict=True)])
    at_bound = [n for n, pin in zip(names, pinned, strict=True) if pin]
    sig = _sigmas(best, p, names, logged, pinned, rss)
    final = base.with_values(p)
    preds = [simulate(final, r) for r in records]
    hot = [float(np.max(m["temperature_model"])) for m in preds]
    for r in held:  # every held-out run, not only the one the constraint watched
        T, _ = thermal_path(final.with_values({"actuation.input": r.kind}), r.time, r.input)
        hot.append(float(np.max(T)))
    return MechanismFit(
        mech,
        p,
        dict(zip(names, map(float, sig), strict=True)),
        at_bound,
        rss,
        n_data,
        len(names),
        bool(best.success),
        str(best.message),
        preds,
        identifiability=identifiability(best.jac[:n_data], names, pinned),
        hottest_C=max(hot),
        constraint_active=max(hot) > limit - 1.0,
        constraint=constraint,
        admissible=admissible and max(hot) <= limit + 1e-6,
        fixed=fixed,
    )


#: A start after the first is polished this many evaluations first; it goes on only if its cost
#: is then below CAN_WIN times the best so far (a start that cannot win stops early).
PROBE_NFEV = 12
CAN_WIN = 1.0


def _polish(resid, starts, lo, hi):
    """Bounded least squares from each start, the best kept; a start after the first is probed
    (:data:`PROBE_NFEV`) and dropped when it cannot win."""
    opts = dict(bounds=(lo, hi), method="trf", x_scale=np.maximum(hi - lo, 1e-12) / 10, xtol=1e-10, ftol=1e-10)
    best = None
    for x0 in starts:
        if best is not None:
            probe = least_squares(resid, x0, max_nfev=PROBE_NFEV, **opts)
            if probe.status != 0 or probe.cost > CAN_WIN * best.cost:
                if probe.status != 0 and probe.cost < best.cost:
                    best = probe
                continue
            x0 = probe.x
        sol = least_squares(resid, x0, **opts)
        if best is None or sol.cost < best.cost:
            best = sol
    return best


def _grid_starts(resid, starts, names, lo, hi, keep: int = 3) -> list[np.ndarray]:
    """For a glass transition, the ``keep`` best points of a grid of T_g (over its bounds) x
    width around each start; other laws keep their starts."""
    if "material.glass_transition_temperature" not in names:
        return starts
    i = names.index("material.glass_transition_temperature")
    j = names.index("material.glass_transition_width")
    cands = []
    for x in starts[:1]:
        for f, w in product(TG_GRID, WIDTH_GRID):
            y = x.copy()
            y[i] = lo[i] + f * (hi[i] - lo[i])
            y[j] = min(max(w, lo[j]), hi[j])
            cands.append(y)
    costs = [float(np.sum(resid(y) ** 2)) for y in cands]
    order = np.argsort(costs)[:keep]
    return [cands[k] for k in order]
