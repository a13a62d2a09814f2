"""Fitting a fibre to a free-end torsion record, in rotation (the specification, section 9).

At a free end the torque vanishes, so a free-end record fixes no torque scale: it fixes ratios.
For the paper's two-phase fibre under the linear law the free-end twist is

    w(T) = Omega/L = tau_00 Lambda r dT / (1 + (1 - Lambda) r dT),    r = zeta_C / C_am(T_ref),

so the record identifies ``r`` (the amorphous rigidity's relative slope) and ``tau_00 Lambda``
(Lambda given), not ``C_tot``. The torque scale comes from the specimen: ``[specimen] modulus``
and ``poisson`` give ``C_tot = G J`` with ``G = E / (2 (1 + nu))`` and ``J = pi d^4 / 32``; it is
reported as given, not fitted.

Each mechanism is a temperature law (``linear`` or ``glass_transition``), the cubic term on or
off, and the softening lag on or off (with ``time_s``: the camera reads the surface, so a loop
may be a lag of the temperature the rigidities see). Each is fitted by bounded least squares
from several starts at the data's own scales (``tau_00`` by projection at each start, since the
free-end twist is linear in it), to the record's branches zeroed at their own cold starts
(:mod:`tcpa.fitting.cycles`), and scored by AIC, as ``validate`` scores its mechanisms.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from tcpa.effects.softening_lag import lag_step
from tcpa.fitting import cycles as cy
from tcpa.physics.fiber import StraightFiber

__all__ = [
    "FibreMechanism",
    "FreeEndFit",
    "RotationRecord",
    "fit_mechanism",
    "mechanisms",
    "model_rotation",
    "torque_scale",
]


@dataclass(frozen=True)
class FibreMechanism:
    """A temperature law, the cubic term on or off, the softening lag on or off, and the stored
    twist relaxing in time or not (the specification, section 16; without the cubic term)."""

    law: str = "linear"
    cubic: bool = False
    lag: bool = False
    relax: bool = False
    #: The relaxation time WLF above a fitted glass transition (else one Arrhenius law).
    wlf: bool = False
    #: A spectrum of two relaxation times (the second term's weight and time ratio fitted).
    spectrum: bool = False

    @property
    def name(self) -> str:
        return " + ".join(
            [{"linear": "linear", "glass_transition": "glass"}[self.law]]
            + (["cubic"] if self.cubic else [])
            + (["lag"] if self.lag else [])
            + ([f"relaxation{self._relaxation_kind}"] if self.relax else [])
        )

    @property
    def _relaxation_kind(self) -> str:
        kinds = (["WLF"] if self.wlf else []) + (["2 terms"] if self.spectrum else [])
        return f" ({', '.join(kinds)})" if kinds else ""

    def options(self) -> dict:
        """The scene's model options of this mechanism (the lag is applied here, not by the scene)."""
        return {
            "model.torsion": "C" if self.cubic else "B",
            "model.softening": ["amorphous", "cubic"] if self.cubic else ["amorphous"],
            "model.softening_law": self.law,
            "model.softening_lag": 0.0,
            "model.twist_relaxation": self.relax,
            **({"material.relaxation_glass_temperature": None} if self.relax and not self.wlf else {}),
            **({"material.relaxation_weight_2": 0.0} if self.relax and not self.spectrum else {}),
        }


#: Parameters fitted as their base-10 logarithm (they span decades): the relaxation time [s] and
#: the spectrum's time ratio.
LOG10 = ("material.relaxation_time", "material.relaxation_ratio_2")
#: Bounds of the spectrum's second term: its weight, and log10 of its time over the first's (a
#: second term up to a thousand times faster; slower is the first term's role).
SPECTRUM_BOUNDS = {"material.relaxation_weight_2": (0.0, 0.95), "material.relaxation_ratio_2": (-3.0, 0.0)}
#: Bounds of the relaxation's parameters: log10 of t_r [s] at the record's top temperature, and
#: the activation energy [J/mol].
RELAXATION_BOUNDS = {"material.relaxation_time": (0.0, 7.0), "material.relaxation_energy": (2.0e4, 8.0e5)}


def plain(values: dict) -> dict:
    """Fitted coordinates as scene values (a logarithm raised)."""
    return {k: (10.0 ** float(v) if k in LOG10 else v) for k, v in values.items()}


def mechanisms(spec: str, has_time: bool, scene=None) -> list[FibreMechanism]:
    """``"all"``: both laws, cubic off and on, and the lag off and on when the record has
    ``time_s``; ``"scene"``: the scene's own law and cubic (and its lag, if any)."""
    if spec == "scene":
        return [
            FibreMechanism(
                scene.model.softening_law,
                scene.model.torsion == "C",
                bool(has_time and scene.model.softening_lag > 0),
                bool(has_time and scene.model.twist_relaxation and scene.model.torsion != "C"),
            )
        ]
    lags = (False, True) if has_time else (False,)
    elastic = [
        FibreMechanism(law, cubic, lag)
        for law in ("linear", "glass_transition")
        for cubic in (False, True)
        for lag in lags
    ]
    relaxing = [FibreMechanism(law, False, lag, True) for law in ("linear", "glass_transition") for lag in lags]
    relaxing += [FibreMechanism(law, False, lags[-1], True, True) for law in ("linear", "glass_transition")]
    relaxing += [FibreMechanism(law, False, lags[-1], True, False, True) for law in ("linear", "glass_transition")]
    return elastic + (relaxing if has_time else [])


def torque_scale(scene) -> tuple[float, str]:
    """C_tot [N m^2] and where it comes from: G J of ``[specimen] modulus`` and ``poisson`` at the
    specimen's fibre diameter, else the scene's ``material.torsional_rigidity`` as given."""
    sp = scene.specimen
    if sp.modulus is not None:
        d = sp.one_fiber_diameter(scene.material)
        G = sp.modulus / (2.0 * (1.0 + sp.poisson))
        return G * math.pi * d**4 / 32.0, (
            f"G J from specimen.modulus = {sp.modulus:.4g} Pa, poisson = {sp.poisson:g}, d = {d * 1e3:.4g} mm"
        )
    return scene.material.torsional_rigidity, "material.torsional_rigidity as given (no specimen.modulus)"


@dataclass
class RotationRecord:
    """A free-end record prepared for a fit: temperature [C], rotation [rad], time [s] (or
    None), the branches fitted and how the rotation is zeroed: ``per-branch`` (each branch at
    its own cold start), ``none`` (one zero, the record's coldest rows) or ``absolute`` (free-end
    rows that are not a record in time: the rotation from the rest at T_ref, as measured)."""

    temperature: np.ndarray
    rotation: np.ndarray
    time: np.ndarray | None
    parts: list[cy.Branch]
    zero: str = "per-branch"
    rows: np.ndarray = field(init=False)
    observed: np.ndarray = field(init=False)
    range_rad: float = field(init=False)

    def __post_init__(self):
        self.rows = np.concatenate([b.rows for b in self.parts]) if self.parts else np.arange(self.temperature.size)
        self.observed = self.relative(self.rotation)
        self.range_rad = (
            cy.reversible_range(self.rotation, self.temperature, self.parts)
            if self.parts
            else float(np.ptp(self.rotation))
        )

    def relative(self, values: np.ndarray) -> np.ndarray:
        """``values`` on the fitted rows, zeroed at each branch's cold start (``per-branch``) or
        at the record's coldest rows (``none``: one zero for the whole record)."""
        if self.zero == "per-branch" and self.parts:
            return cy.zeroed(values, self.temperature, self.parts)[self.rows]
        if self.zero == "absolute":  # free-end rows at temperatures: the rotation from the rest at T_ref
            return np.asarray(values, dtype=float)[self.rows]
        cold = self.temperature <= self.temperature.min() + cy.COLD_FRACTION * np.ptp(self.temperature)
        return (values - float(np.mean(values[cold])))[self.rows]


def lagged(temperature: np.ndarray, time: np.ndarray | None, t_r: float) -> np.ndarray:
    """The temperature the rigidities see: ``temperature`` lagged by ``t_r`` [s], the exact
    solution of ``dT_eff/dt = (T - T_eff)/t_r`` for a piecewise-linear record
    (:func:`tcpa.effects.softening_lag.lag_step`, step by step; as one linear filter when
    the record is evenly sampled); unchanged for ``t_r = 0`` or no time."""
    if time is None or t_r <= 0 or temperature.size < 2:
        return temperature
    dt = np.diff(time)
    if np.allclose(dt, dt[0], rtol=1e-9, atol=0) and dt[0] > 0:
        from scipy.signal import lfilter

        e = math.exp(-dt[0] / t_r)
        s = np.diff(temperature) / dt[0]
        # T_eff[k] = e T_eff[k-1] + T[k] - e T[k-1] - s_k t_r (1 - e)
        u = temperature[1:] - e * temperature[:-1] - s * t_r * (1.0 - e)
        y, _ = lfilter([1.0], [1.0, -e], u, zi=[e * temperature[0]])
        return np.concatenate([temperature[:1], y])
    out = np.empty_like(temperature)
    out[0] = temperature[0]
    for k in range(1, temperature.size):
        out[k] = lag_step(out[k - 1], temperature[k - 1], temperature[k], time[k] - time[k - 1], t_r)
    return out


def model_rotation(scene, rec: RotationRecord, t_r: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The scene's free-end rotation [rad] at every row of the record (the temperature lagged by
    ``t_r``), and where it exists."""
    T = lagged(rec.temperature, rec.time, t_r)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fibre = StraightFiber(scene)
        if rec.time is not None and scene.model.twist_relaxation:
            return fibre.relaxing_rotation(scene.torsion_test.length, rec.time, T)
        return fibre.free_rotation(scene.torsion_test.length, T)


@dataclass
class FreeEndFit:
    """One mechanism fitted to a free-end record."""

    mechanism: FibreMechanism
    params: dict[str, float | str]
    uncertainty: dict[str, float]
    at_bound: list[str]
    rss: float
    n: int
    k: int
    rmse_rad: float
    pct_of_range: float
    aic: float
    prediction: np.ndarray  # zeroed model on the record's fitted rows
    success: bool
    message: str
    notes: list[str] = field(default_factory=list)

    @property
    def lag_s(self) -> float:
        return float(self.params.get("model.softening_lag", 0.0))


def _bounds(scene, mech: FibreMechanism, rec: RotationRecord, C_tot: float) -> dict[str, tuple[float, float]]:
    lam = scene.material.crystallinity
    # Over the scene's range as well as the record's: the fitted scene is checked over it.
    dT = max(float(max(rec.temperature.max(), scene.temperature_range[1]) - scene.material.T_ref), 1e-6)
    C_am = (1.0 - lam) * C_tot
    d = scene.specimen.one_fiber_diameter(scene.material)
    b: dict[str, tuple[float, float]] = {"torsion_test.initial_internal_twist": (-2.0 / d, 2.0 / d)}
    if mech.law == "linear":
        # The amorphous rigidity stays positive over the record: C_am + zeta_C dT > 0.
        b["material.amorphous_rigidity_slope"] = (-0.999 * C_am / dT, C_am / dT)
    else:
        lo, hi = float(rec.temperature.min()), float(rec.temperature.max())
        b["material.glass_transition_temperature"] = (lo - 0.5 * (hi - lo), hi + 0.5 * (hi - lo))
        b["material.glass_transition_width"] = (0.01 * (hi - lo), hi - lo)
        b["material.amorphous_rubbery_fraction"] = (1e-3, 1.0)
    if mech.cubic:
        w_max = max(float(np.max(np.abs(rec.rotation))) / scene.torsion_test.length, 1e-6)
        C3 = C_tot / w_max
        b["material.cubic_torsional_rigidity"] = (-C3, C3)
        if mech.law == "linear":
            b["material.cubic_rigidity_slope"] = (-C3 / dT, C3 / dT)
        else:
            b["material.cubic_rubbery_fraction"] = (1e-3, 1.0)
    if mech.lag:
        span = float(np.ptp(rec.time)) if rec.time is not None else 1.0
        b["model.softening_lag"] = (0.0, 0.1 * span)
    if mech.relax:
        b.update(RELAXATION_BOUNDS)
    if mech.wlf:  # the transition inside the record
        b["material.relaxation_glass_temperature"] = (float(rec.temperature.min()), float(rec.temperature.max()))
    if mech.spectrum:
        b.update(SPECTRUM_BOUNDS)
    return b


def _starts(mech: FibreMechanism, bounds: dict, rec: RotationRecord, C_tot: float, lam: float) -> list[dict]:
    """Starting points at the data's scales (tau_00 set by projection later)."""
    lo, hi = float(rec.temperature.min()), float(rec.temperature.max())
    if mech.law == "linear":
        zl, zh = bounds["material.amorphous_rigidity_slope"]
        base = [{"material.amorphous_rigidity_slope": f * zl} for f in (0.2, 0.5, 0.8, 0.95)]
    else:
        base = [
            {
                "material.glass_transition_temperature": lo + a * (hi - lo),
                "material.glass_transition_width": w * (hi - lo),
                "material.amorphous_rubbery_fraction": r,
            }
            for a in (0.4, 0.7, 1.0)
            for w in (0.1, 0.25)
            for r in (0.2,)
        ]
    out = []
    for s in base:
        s = dict(s)
        if mech.cubic:
            s["material.cubic_torsional_rigidity"] = 0.0
            s["material.cubic_rigidity_slope" if mech.law == "linear" else "material.cubic_rubbery_fraction"] = (
                0.0 if mech.law == "linear" else 0.5
            )
        if mech.lag:
            steps = np.diff(rec.time) if rec.time is not None else np.array([1.0])
            for t_r in (5.0 * float(np.median(steps)), 0.02 * float(np.ptp(rec.time))):
                out.append({**s, "model.softening_lag": min(t_r, bounds["model.softening_lag"][1] * 0.9)})
        else:
            out.append(s)
    if mech.relax:  # each start at a few relaxation times, at the record's scale
        span = math.log10(max(float(np.ptp(rec.time)), 10.0))
        out = [{**s, "material.relaxation_time": span + d, "material.relaxation_energy": 2.0e5}
               for s in out for d in (-1.0, 0.5)]  # fmt: skip
    if mech.wlf:
        out = [{**s, "material.relaxation_glass_temperature": lo + 0.6 * (hi - lo)} for s in out]
    if mech.spectrum:
        out = [
            {**s, "material.relaxation_weight_2": 0.3, "material.relaxation_ratio_2": r}
            for s in out
            for r in (-1.0, -2.0)
        ]
    return out


def _project_tau(scene, mech, rec, start: dict, bounds: dict) -> float:
    """The tau_00 that best fits the record at ``start`` (the free-end twist is linear in tau_00
    without the cubic term; with it, nearly so)."""
    sc = scene.with_fitted({**mech.options(), **plain(start), "torsion_test.initial_internal_twist": 1.0}, check=False)
    rot, ok = model_rotation(sc, rec, float(start.get("model.softening_lag", 0.0)))
    f = rec.relative(np.where(ok, rot, 0.0))
    den = float(f @ f)
    tau = float(f @ rec.observed) / den if den > 0 else 1.0
    lo, hi = bounds["torsion_test.initial_internal_twist"]
    return float(np.clip(tau, lo, hi))


def _information(rss: float, n: int, k: int) -> float:
    return n * math.log(max(rss, 1e-300) / n) + 2 * k


def nested_starts(mech: FibreMechanism, done: dict[FibreMechanism, FreeEndFit]) -> list[dict] | None:
    """Starts for ``mech`` from the fits of the mechanisms it extends by one term (the cubic at
    zero, the lag from the lagged fit of the same law, or 2 % of the record): None when none is fitted."""
    parents = []
    if mech.cubic:
        parents.append(FibreMechanism(mech.law, False, mech.lag, mech.relax))
    if mech.lag:
        parents.append(FibreMechanism(mech.law, mech.cubic, False, mech.relax))
    if mech.spectrum:  # from the one-term fit, a second term at a few weights and times
        parents.append(FibreMechanism(mech.law, mech.cubic, mech.lag, True, mech.wlf))
    elif mech.wlf:  # from the Arrhenius fit, its WLF branch above the record (the same law there)
        parents.append(FibreMechanism(mech.law, mech.cubic, mech.lag, True, False))
    elif mech.relax:
        parents.append(FibreMechanism(mech.law, mech.cubic, mech.lag, False))
    out = []
    for p in parents:
        if p in done:
            start = {k: v for k, v in done[p].params.items() if isinstance(v, float) and not k.startswith("model.")}
            start.pop("material.torsional_rigidity", None)
            if mech.lag and not p.lag:
                start["model.softening_lag"] = float(done.get(FibreMechanism(mech.law, False, True), done[p]).lag_s)
            elif p.lag:
                start["model.softening_lag"] = done[p].lag_s
            start = {k: (math.log10(v) if k in LOG10 else v) for k, v in start.items()}
            if mech.spectrum and not p.spectrum:
                out += [{**start, "material.relaxation_weight_2": w, "material.relaxation_ratio_2": r}
                        for w, r in ((0.3, -1.0), (0.5, -2.0))]  # fmt: skip
                continue
            out.append(start)
    return out or None


def _completed(start: dict, mech: FibreMechanism, rec: RotationRecord) -> dict:
    """A start with the cubic and lag parameters it lacks set to neutral values."""
    s = dict(start)
    if mech.cubic:
        s.setdefault("material.cubic_torsional_rigidity", 0.0)
        if mech.law == "linear":
            s.setdefault("material.cubic_rigidity_slope", 0.0)
        else:
            s.setdefault("material.cubic_rubbery_fraction", 0.5)
    if mech.lag and "model.softening_lag" not in s:
        s["model.softening_lag"] = 0.02 * float(np.ptp(rec.time)) if rec.time is not None else 0.0
    if mech.relax:  # (log10 of t_r at the record's top temperature: the record's span)
        s.setdefault("material.relaxation_time", math.log10(max(float(np.ptp(rec.time)), 10.0)))
        s.setdefault("material.relaxation_energy", 2.0e5)
        s.pop("material.relaxation_temperature", None)
    if mech.wlf:
        s.setdefault("material.relaxation_glass_temperature", float(rec.temperature.max()) - 1e-6)
    else:
        s.pop("material.relaxation_glass_temperature", None)
    if mech.spectrum:
        s.setdefault("material.relaxation_weight_2", 0.3)
        s.setdefault("material.relaxation_ratio_2", -1.0)
    else:
        s.pop("material.relaxation_weight_2", None)
        s.pop("material.relaxation_ratio_2", None)
    return s


def _sigma(J: np.ndarray, s2: float) -> np.ndarray:
    """One-sigma uncertainties from the Jacobian (infinite where it is singular)."""
    try:
        with np.errstate(all="ignore"):
            return np.sqrt(np.clip(np.diag(np.linalg.inv(J.T @ J)) * s2, 0, None))
    except np.linalg.LinAlgError:
        return np.full(J.shape[1], np.inf)


def _fit_notes(mech: FibreMechanism, rec: RotationRecord, params: dict, ok: np.ndarray) -> list[str]:
    notes = []
    if not ok.all():
        notes.append(f"{int((~ok).sum())} rows without a free-end rotation")
    if mech.law == "glass_transition":
        Tg = float(params["material.glass_transition_temperature"])
        if not rec.temperature.min() <= Tg <= rec.temperature.max():
            notes.append(
                f"T_g = {Tg:.4g} C lies outside the record's {rec.temperature.min():.4g}-{rec.temperature.max():.4g} C"
            )
    return notes


def fit_mechanism(
    scene, rec: RotationRecord, mech: FibreMechanism, C_tot: float, starts: list[dict] | None = None
) -> FreeEndFit:
    """Fit one mechanism to the record (bounded least squares from several starts: ``starts``,
    else at the data's scales)."""
    lam = scene.material.crystallinity
    fixed = {**mech.options(), "material.torsional_rigidity": C_tot}
    if mech.relax:  # t_r is fitted at the record's top temperature, where the record sees it
        fixed["material.relaxation_temperature"] = round(float(np.max(rec.temperature)))
    base = scene.with_fitted(fixed, check=False)
    bounds = _bounds(base, mech, rec, C_tot)
    names = list(bounds)
    lo = np.array([bounds[n][0] for n in names])
    hi = np.array([bounds[n][1] for n in names])
    scale = np.maximum(np.abs(lo), np.abs(hi))
    penalty = 10.0 * max(rec.range_rad, 1e-6)

    def predict(x):
        values = plain(dict(zip(names, x * scale, strict=True)))
        sc = base.with_fitted(values, check=False)
        rot, ok = model_rotation(sc, rec, float(values.get("model.softening_lag", 0.0)))
        return rec.relative(np.where(ok, rot, np.nan)), ok

    def resid(z):
        pred, ok = predict(z)
        r = pred - rec.observed
        return np.where(np.isfinite(r), r, penalty)

    best = None
    given = starts is not None
    tried = list(starts) if given else _starts(mech, bounds, rec, C_tot, lam)
    if given and mech.wlf:  # from the Arrhenius optimum, also with the transition inside the record
        T_lo, T_hi = float(rec.temperature.min()), float(rec.temperature.max())
        tried += [{**tried[0], "material.relaxation_glass_temperature": T_lo + 0.6 * (T_hi - T_lo)}]
    for s in tried:
        s = _completed(s, mech, rec)
        if not given:
            s["torsion_test.initial_internal_twist"] = _project_tau(base, mech, rec, s, bounds)
        x0 = np.clip(np.array([s.get(n, 0.5 * (bounds[n][0] + bounds[n][1])) for n in names]), lo, hi) / scale
        x0 = np.clip(x0, lo / scale + 1e-12, hi / scale - 1e-12)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sol = least_squares(resid, x0, bounds=(lo / scale, hi / scale), method="trf", x_scale="jac", max_nfev=400)
        if best is None or sol.cost < best.cost:
            best = sol
    assert best is not None
    x = best.x * scale
    pred, ok = predict(best.x)
    r = pred - rec.observed
    n, k = int(r.size), len(names)
    rss = float(np.sum(np.where(np.isfinite(r), r, penalty) ** 2))
    s2 = rss / max(n - k, 1)
    sigma = _sigma(best.jac / scale[None, :], s2)
    tol = 1e-6 * (hi - lo)
    at_bound = [nm for nm, v, a, b, t in zip(names, x, lo, hi, tol, strict=True) if v - a <= t or b - v <= t]
    params: dict[str, float | str] = {
        **{kk: v for kk, v in fixed.items() if kk != "model.softening" and v is not False and v is not None},
        **plain(dict(zip(names, map(float, x), strict=True))),
    }
    # A logarithm's one sigma carried to the value it stands for (to first order).
    sigma = np.array([sg * math.log(10.0) * float(params[n]) if n in LOG10 else sg
                      for n, sg in zip(names, sigma, strict=True)])  # fmt: skip
    notes = _fit_notes(mech, rec, params, ok)
    rmse = math.sqrt(rss / n)
    return FreeEndFit(
        mech,
        params,
        dict(zip(names, map(float, sigma), strict=True)),
        at_bound,
        rss,
        n,
        k,
        rmse,
        100.0 * rmse / rec.range_rad if rec.range_rad > 0 else float("nan"),
        _information(rss, n, k),
        pred,
        bool(best.success) and ok.all(),
        str(best.message),
        notes,
    )
