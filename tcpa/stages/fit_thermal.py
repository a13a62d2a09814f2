"""fit-thermal: a muscle identified from what a lab records in time, and the inputs it was not
fitted on predicted.

Runs (``--data``, several fitted at once) of a time, an input (power, current, voltage or on/off)
and any of the fibre temperature, an isometric force (absolute or relative to a pretension) or
an isotonic strain or displacement (:mod:`tcpa.thermal.records`). The parameters are scene
values (:mod:`tcpa.thermal.identify`): the heat capacity, the loss (when a temperature is
recorded), the resistance coefficient, the softening lag and what ``[fit] free`` names, so the
result applies to any stage (``--params``). ``mechanisms = "all"`` fits every temperature law x
heat loss x lag and ranks them by AIC. Held-out runs (``--predict``) are simulated with the
fitted parameters; beside every run two baselines (:mod:`tcpa.thermal.baselines`: first order,
and two time constants with a gain quadratic in power) are fitted as carefully to the same
runs and predicted on the same held-out runs, and the heating and cooling time constants of the data, the model and the
baseline are measured segment by segment (:mod:`tcpa.thermal.timeconstants`).
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tcpa.errors import InputError
from tcpa.fitting.selection import supported_best
from tcpa.results.files import Dataset
from tcpa.results.stage import Row, StageResult, Summary, columns
from tcpa.solver.status import CONVERGED_STATUSES, failures
from tcpa.thermal.baselines import fit_baselines
from tcpa.thermal.identify import correlation_scale, fit_mechanism, mechanisms, simulate
from tcpa.thermal.lumped import lumped_for, surface_area
from tcpa.thermal.records import RECORDED, Record, read_records
from tcpa.thermal.timeconstants import heating_cooling

__all__ = ["ThermalSummary", "fit_thermal"]


@dataclass
class ThermalSummary(Summary):
    """The identification: the fitted parameters' 1-sigma uncertainties, the derived thermal
    quantities (heat capacity, loss conductance, time constant, h) and theirs, one row per
    mechanism (best first), the best mechanism, one row per run (fitted and held out: RMSE of
    the model and of each baseline, the hottest fibre temperature, time constants), the
    baselines' fits (parameters, those on a bound, notes), the parameters at a bound, whether
    every sample converged, and what fixes the temperature scale."""

    uncertainty: dict[str, float]
    derived: dict[str, float]
    derived_uncertainty: dict[str, float | None]
    mechanisms: list[ThermalMechanismRow]
    best_mechanism: str
    runs: list[RunRow]
    baselines: dict[str, dict]
    at_bound: list[str]
    all_converged: bool
    #: What fixes the temperature scale (one line) and the chosen fit's identifiability.
    identification: str = ""
    identifiability: dict | None = None


_UNITS = {q: u for q, u, _ in RECORDED.values()}


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_")


def _derived(scene, best) -> tuple[dict, dict]:
    """Heat capacity, nominal loss conductance, time constant and h of the fitted scene, with
    uncertainties where they follow from one fitted value (NaN where they do not; None where
    nothing they depend on was fitted: fixed by the scene)."""
    lump = lumped_for(scene)
    area = surface_area(scene)
    p, u = best.params, best.uncertainty
    d = {"C_th": lump.C_th, "G": lump.G, "tau_s": lump.tau, "h_W_per_m2K": lump.G / area}
    rel_c = u["actuation.specific_heat"] / p["actuation.specific_heat"] if "actuation.specific_heat" in p else None
    rel_g = None
    for name in ("actuation.h", "actuation.h_scale"):
        if name in p:  # G = x G_conv + G_rad is linear in the loss x fitted: dG/dx = G_conv
            x = p[name]
            G_conv = (lump.G - lumped_for(scene.with_values({name: 0.5 * x})).G) / (0.5 * x)
            rel_g = G_conv * u[name] / lump.G
    both = None if rel_c is None and rel_g is None else math.hypot(rel_c or 0.0, rel_g or 0.0)
    s = {
        "C_th": None if rel_c is None else lump.C_th * rel_c,
        "G": None if rel_g is None else lump.G * rel_g,
        "tau_s": None if both is None else lump.tau * both,
        "h_W_per_m2K": None if rel_g is None else lump.G / area * rel_g,
    }
    return d, s


@dataclass
class RunRow(Row):
    """One run, fitted or predicted: its label, role ("fit" or "predict"), the quantity it
    records, the model's RMSE, the run's peak, the hottest fibre temperature [C], the model's
    RMSE as % of the peak, each baseline's RMSE and % of the peak (columns ``rmse_<baseline>``,
    ``<baseline>_pct_of_peak``), the heating and cooling time constants of the data, the model
    and each baseline [s] (``tau_heat_<who>_s``, ``tau_cool_<who>_s``), a note on them, what
    kind of held-out run it is ("" when fitted) and its test."""

    run: str
    role: str
    quantity: str
    rmse_model: float
    peak: float
    hottest_C: float
    model_pct_of_peak: float = math.nan
    baselines: dict = columns()
    time_constants: dict = columns()
    note: str = ""
    held: str = ""
    test: str = ""


def _run_report(record, role: str, pred: dict, baselines: dict, quantity: str, R_0: float) -> tuple[RunRow, dict]:
    """Errors and time constants of one run (data, model, each baseline), and its datasets."""
    y = record.values[quantity]
    m = pred[quantity]
    y0 = y[record.time < record.t_on].mean() if (record.time < record.t_on).any() else y[0]
    peak = float(np.max(np.abs(y - y0)))
    ok = np.isfinite(m)
    pct = lambda e: 100 * e / peak if peak > 0 else math.nan  # noqa: E731
    row = RunRow(
        record.label,
        role,
        quantity,
        float(np.sqrt(np.mean((m[ok] - y[ok]) ** 2))) if ok.all() else math.nan,
        peak,
        float(np.nanmax(pred["temperature_model"])),
    )
    groups: dict[str, Any] = {
        "time": Dataset(record.time, "s"),
        "input": Dataset(record.input, record.input_column),
        f"data_{quantity}": Dataset(y, _UNITS[quantity]),
        f"model_{quantity}": Dataset(m, _UNITS[quantity]),
        "model_temperature": Dataset(pred["temperature_model"], "C"),
        "status": Dataset(pred["status"], ""),
    }
    if quantity in record.std:
        groups[f"data_std_{quantity}"] = Dataset(record.std[quantity], _UNITS[quantity])
    tc = {"data": heating_cooling(record.time, y, record.t_on, record.t_off)}
    tc["model"] = heating_cooling(record.time, m, record.t_on, record.t_off)
    row.model_pct_of_peak = pct(row.rmse_model)
    for name, fit in baselines.items():
        key = _slug(name)
        b = fit.predict(record, quantity, R_0)
        row.baselines[f"rmse_{key}"] = float(np.sqrt(np.mean((b - y) ** 2)))
        row.baselines[f"{key}_pct_of_peak"] = pct(row.baselines[f"rmse_{key}"])
        groups[f"{key}_{quantity}"] = Dataset(b, _UNITS[quantity])
        tc[key] = heating_cooling(record.time, b, record.t_on, record.t_off)
    for who, v in tc.items():
        row.time_constants[f"tau_heat_{who}_s"] = v["heating_s"]
        row.time_constants[f"tau_cool_{who}_s"] = v["cooling_s"]
    row.note = tc["data"]["note"]
    groups.update({k: v for k, v in row.items() if isinstance(v, (int, float, str))})
    return row, groups


def choose(fits):
    """The lowest AIC among the admissible fits (every run below the annealing temperature)
    that converged with nothing on a bound (a bound the data push a fit to is a finding,
    reported, not chosen) and that the data still support (within
    :data:`tcpa.fitting.selection.SUPPORT_AIC` of the best admissible fit); else the best
    admissible fit, its bound reported; else the best."""
    admissible = [f for f in fits if f.admissible]
    return supported_best(admissible or fits, lambda f: f.aic, lambda f: f.success and not f.at_bound)


@dataclass
class ThermalMechanismRow(Row):
    """One mechanism fitted to the runs: its parameters k, AIC and its difference from the best,
    BIC, the parameters at a bound, the hottest fibre temperature of its runs [C], the rank of
    its sensitivities (of k) and the parameters they leave correlated."""

    mechanism: str
    k: int
    aic: float
    delta_aic: float
    bic: float
    at_bound: str
    hottest_C: float
    rank: str
    correlated: str


def _mechanism_rows(fits) -> list[ThermalMechanismRow]:
    best = min(f.aic for f in fits)
    return [
        ThermalMechanismRow(
            f.mechanism.name,
            f.k,
            f.aic,
            f.aic - best,
            f.bic,
            ",".join(f.at_bound) or "-",
            f.hottest_C,
            f"{f.identifiability.get('rank', '?')}/{f.identifiability.get('k', '?')}",
            f.identifiability.get("correlated", "") or "-",
        )
        for f in sorted(fits, key=lambda f: f.aic)
    ]


def _mechanism_groups(fits) -> dict:
    return {
        _slug(f.mechanism.name): {
            "params": dict(f.params),
            "uncertainty": dict(f.uncertainty),
            "aic": f.aic,
            "bic": f.bic,
            "rss_weighted": f.rss,
            "n": f.n,
            "k": f.k,
            "at_bound": ",".join(f.at_bound),
            "success": int(f.success),
            "mechanism": f.mechanism.name,
            "hottest_C": f.hottest_C,
            "constraint_active": int(f.constraint_active),
            "admissible": int(f.admissible),
            "constraint": f.constraint,
            "identifiability": {k: v for k, v in f.identifiability.items()},
        }
        for f in fits
    }


def _failures(best, held_preds) -> dict[str, int]:
    bad = {
        f"fitted samples {k}": v for k, v in failures(np.concatenate([p["status"] for p in best.predictions])).items()
    }
    if held_preds:
        held_status = np.concatenate([p["status"] for p in held_preds])
        bad.update({f"held-out samples {k}": v for k, v in failures(held_status).items()})
    if not best.success:
        bad[f"fit of {best.mechanism.name}: {best.message}"] = 1
    return bad


def _primary(record) -> str:
    """The quantity a run is judged on: its mechanical one, else its temperature."""
    return next((q for q in record.values if q != "temperature"), "temperature")


def _reports(final, best, fitted, held, R_0):
    """Per run (fitted, then held out): the report row and the datasets; the baselines, fitted
    per recorded quantity on the fitted runs that record it (a held-out run of a kind no fitted
    run records has none: a black box cannot predict across tests)."""
    by_q = {}
    for q in dict.fromkeys(_primary(r) for r in fitted):
        by_q[q] = fit_baselines([r for r in fitted if _primary(r) == q], q, R_0)
    rows, runs = [], {}
    held_preds = [simulate(final, r, ceiling="anneal") for r in held]
    levels = [_level(r) for r in fitted]
    tests = {r.test for r in fitted}
    for role, recs, preds in (("fit", fitted, best.predictions), ("predict", held, held_preds)):
        for r, pred in zip(recs, preds, strict=True):
            q = _primary(r)
            row, groups = _run_report(r, role, pred, by_q.get(q, {}), q, R_0)
            row.held = "" if role == "fit" else "across tests" if r.test not in tests else _held_kind(_level(r), levels)
            row.test = groups["test"] = r.test
            groups["held"] = row.held
            rows.append(row)
            runs[f"{role}_{_slug(r.name)}"] = groups
    several = len(by_q) > 1
    baselines = {(f"{n} ({q})" if several else n): fit for q, fits in by_q.items() for n, fit in fits.items()}
    return rows, runs, baselines, held_preds


def _level(record) -> float:
    """A run's input level: the largest magnitude of its input (power, current or voltage)."""
    return float(np.max(np.abs(np.asarray(record.input, dtype=float))))


def _held_kind(level: float, fitted: list[float]) -> str:
    """``"interpolation"`` for a held-out run whose input lies within the fitted runs' levels
    (between the least and the largest, either included), else ``"extrapolation"``."""
    lo, hi = min(fitted), max(fitted)
    tol = 1e-9 * max(abs(hi), 1e-300)
    return "interpolation" if lo - tol <= level <= hi + tol else "extrapolation"


def _identification(scene, best, fitted, static_law=None) -> str:
    """One line on what fixes the temperature scale of this fit (and the law, when a static
    test fixed it)."""
    if static_law is not None:
        rest = _identification(scene, best, fitted)
        law = static_law.describe()
        return f"the force-temperature law is fixed by a static test: {law}; the runs fit the rest: {rest}"
    if any("temperature" in r.values for r in fitted):
        return "the recorded temperature fixes the temperature scale (heat capacity and loss fitted)"
    cp = scene.actuation.specific_heat
    p = best.params
    if "actuation.specific_heat" in p:
        freed = p["actuation.specific_heat"]
        off = 100 * (freed / cp - 1)
        heat = f"the specific heat freed by [fit] free: {freed:.4g} J/(kg K), {off:+.0f} % from the scene's {cp:g}"
    else:
        heat = f"the specific heat ({cp:g} J/(kg K), the scene's material, not fitted)"
    f = scene.actuation.coating_mass_fraction
    if f > 0:
        heat += f" with a coating of {100 * f:g} % of the mass at {scene.actuation.coating_specific_heat:g} J/(kg K)"
    loss = "the convection correlation"
    if "actuation.h_scale" in p:
        lo, hi, _ = correlation_scale(scene)
        loss += (
            f" (scaled by {p['actuation.h_scale']:.3g}, bounded {lo:.3g}-{hi:.3g} by the published "
            "correlations' spread)"
        )
    line = f"force alone does not fix the temperature scale; it comes from {heat} and {loss}"
    if "actuation.resistance_coefficient" in p:
        supply = sorted({r.kind for r in fitted if r.kind in ("voltage", "current")})
        line += (
            f"; a supply held at a {' and a '.join(supply)} delivers a power that follows R(T): the "
            f"resistance's coefficient fitted, {p['actuation.resistance_coefficient']:.3g} /C"
        )
    return line


def held_by_constraint(best, name: str) -> bool:
    """Whether ``name`` sits on the annealing constraint's lower bound (not on its own upper
    bound, which is a finding).

    Parameters
    ----------
    best : MechanismFit
        A mechanism's fit (:func:`tcpa.thermal.identify.fit_mechanism`).
    name : str
        One of its parameters on a bound.

    Returns
    -------
    bool
        True where the hard annealing bound holds it.
    """
    head = f"{name} >= "
    if not best.constraint.startswith(head):
        return False
    bound = float(best.constraint[len(head) :].split(" ")[0])
    return abs(best.params[name] - bound) <= 1e-3 * max(abs(bound), 1e-300)


def _resting(best, fitted, held, held_preds) -> list[str]:
    """What the first line says of predictions across tests: the parameters they rest on that
    no fitted record constrained (an isotonic run's compliance from isometric runs), and each
    held-out run that passes a limit point, with whether the fold is the fitted muscle's or a
    sign that the parameters are not the muscle's."""
    from tcpa.solver import Status
    from tcpa.thermal.identify import RIGIDITIES

    known = set(best.params) | set(best.fixed)
    loose = [n for n in RIGIDITIES if n not in known]
    tests = {r.test for r in fitted}
    across = sorted({r.test for r in held} - tests)
    if loose and across:
        out = [
            f"the {' and '.join(across)} predictions rest on {' and '.join(loose)}, which no fitted record "
            f"constrained (the scene's values: {' and '.join(sorted(tests))} runs alone do not fix the compliance)"
        ]
    else:
        out = []
    for r, pred in zip(held, held_preds, strict=True):
        fold = np.flatnonzero(pred["status"] == Status.LIMIT_POINT)
        if not fold.size:
            continue
        i = int(fold[0])
        why = (
            "a sign that the parameters are not the muscle's (its compliance was fitted to no record)"
            if loose and r.test in across
            else "a fold of the fitted muscle: the model has it give way there (or close its coil, which the "
            "model does not stop), which a test under this load would show"
        )
        T = float(pred["temperature_model"][i])
        out.append(f"{r.label} passes a limit point at t = {r.time[i]:.3g} s ({T:.4g} C): {why}")
    return out


def _caveat(best, rows, baselines, static_law=None, resting=()) -> tuple[str, str]:
    """What the first line says: the caveats (parameters on a bound, the static test's
    included, held-out runs where a baseline does as well as the model, predictions across
    tests, :func:`_resting`) and the facts (the held-out score against each baseline, the
    hottest fibre temperature)."""
    said, facts = list(resting), []
    if static_law is not None and static_law.at_bound:
        n = len(static_law.at_bound)
        said.append(
            f"the static test leaves {', '.join(static_law.at_bound)} at {'its bound' if n == 1 else 'their bounds'}: "
            "a finding"
        )
    if not best.admissible:
        said.append(best.constraint or "no admissible fit: a fitted or held-out run passes the annealing temperature")
    held_by = [n for n in best.at_bound if held_by_constraint(best, n)]
    if held_by:
        said.append(f"the annealing constraint holds the fit: {best.constraint}")
    others = [n for n in best.at_bound if n not in held_by]
    if others:
        n = len(others)
        said.append(f"{', '.join(others)} at {'its bound' if n == 1 else 'their bounds'}: a finding")
    names = list(dict.fromkeys(n.split(" (")[0] for n in baselines))
    for kind in ("interpolation", "extrapolation"):  # reported apart: the second is harder
        held = [r for r in rows if r["role"] == "predict" and r["held"] == kind]
        for name in names:
            key = f"rmse_{_slug(name)}"
            compared = [r for r in held if key in r and math.isfinite(r["rmse_model"])]
            worse = [r for r in compared if not r["rmse_model"] < r[key]]
            if worse:
                count = f"{len(worse)} of {len(compared)}"
                said.append(f"the {name} baseline does as well as the model on {count} held-out runs ({kind})")
            elif compared:
                facts.append(f"held out ({kind}), below the {name} baseline on {len(compared)}/{len(compared)} runs")
    across = [r for r in rows if r["role"] == "predict" and r["held"] == "across tests"]
    if across:
        kinds = " and ".join(sorted({r["test"] for r in across}))
        facts.append(f"{len(across)} {kinds} run(s) predicted across tests (no baseline can)")
    if rows:
        facts.append(f"hottest fibre {max(r['hottest_C'] for r in rows):.4g} C")
    return "; ".join(said), "; ".join(facts)


def _runs(scene, paths, predict, fit_condition) -> tuple[list[Record], list[Record]]:
    """The runs fitted and those predicted: every run of ``paths`` is fitted, except that of a
    wide file (one run per condition) only those whose condition is ``fit_condition`` are (the
    others are predicted); every run of ``predict`` is predicted."""
    fitted: list[Record] = []
    held: list[Record] = []
    for p in paths:
        for r in read_records(p, scene):
            chosen = fit_condition is None or all(
                k in r.condition and abs(r.condition[k] - v) <= 1e-9 * max(1.0, abs(v))
                for k, v in fit_condition.items()
            )
            (fitted if chosen else held).append(r)
    for p in predict:
        held += read_records(p, scene)
    if not fitted:
        conds = ", ".join(r.name for r in held) or "none"
        raise InputError(f"fit_condition = {fit_condition!r}: no run of the data has it (runs: {conds})")
    return fitted, held


def _fit_chain(scene, fitted, held, chain, fixed=None) -> list:
    """Mechanisms that contain one another, fitted in turn, each started also from the
    previous one's optimum (the same law with the lag from without it); ``fixed``: the law's
    values a static test fixed."""
    fits: list = []
    for mech in chain:
        start = fits[-1].params if fits else None
        fits.append(fit_mechanism(scene, fitted, mech, held, start=start, fixed=fixed))
    return fits


def _chains(chosen) -> list[list]:
    """The mechanisms grouped by law and heat loss: without the lag, then with it."""
    groups: dict = {}
    for m in chosen:
        groups.setdefault((m.law, m.convection), []).append(m)
    return [sorted(g, key=lambda m: m.lag) for g in groups.values()]


def _fit_all(scene, fitted, held, chosen, workers: int, progress, laws=None) -> list:
    """Every mechanism fitted, the chains of nested ones (:func:`_chains`) on ``workers``
    processes when there are several (each with one kernel thread); the fits are the same on
    any number of workers. Returned in the order of ``chosen``."""
    from tcpa.parallel.executors import here_and_processes, processes

    # The glass law's chains first: they fit more parameters, take the longest, and this process
    # starts on the first while workers started ahead still warm up.
    chains = sorted(_chains(chosen), key=lambda c: c[0].law != "glass_transition")
    n = max(1, min(int(workers), len(chains)))
    if progress is not None and len(chosen) > 1:
        progress(f"fitting {len(chosen)} mechanisms in {len(chains)} chains on {processes(n)}")
    with here_and_processes(n) as ex:
        fixed = [None if laws is None else laws[_law_of(scene, chain[0])].params for chain in chains]
        futures = [ex.submit(_fit_chain, scene, fitted, held, chain, f) for chain, f in zip(chains, fixed, strict=True)]
        done = {}
        for chain, fut in zip(chains, futures, strict=True):
            for mech, fit in zip(chain, fut.result(), strict=True):
                done[mech] = fit
                if progress is not None and len(chosen) > 1:
                    progress(f"fitted: {mech.name}")
    return [done[m] for m in chosen]


def _law_of(scene, mech) -> str:
    """The temperature law a mechanism fits: its own, or the scene's."""
    return scene.model.softening_law if mech.law == "scene" else mech.law


def _static_laws(scene, static, chosen) -> dict:
    """Per temperature law of the mechanisms, its values from the static test ``static``: a CSV
    of steady states (fitted here, :func:`tcpa.fitting.static_law.fit_law`) or a fit result
    holding the law's parameters (``fit-coupling``, ``validate``, or an earlier fit)."""
    from tcpa.fitting.static_law import LawFit, fit_law
    from tcpa.io.data import read_tensile_csv
    from tcpa.results.files import fitted_params
    from tcpa.thermal.identify import RIGIDITIES, THERMAL, Mechanism, law_parameters

    laws = sorted({_law_of(scene, m) for m in chosen})
    if Path(static).suffix.lower() in (".h5", ".hdf5"):
        params = fitted_params(static)
        # Besides the law: the rigidities and [fit] free's mechanical names the result holds.
        mechanical = [*RIGIDITIES, *(n for n in scene.fit.free if n not in THERMAL)]
        out = {}
        for law in laws:
            names = law_parameters(scene.with_values(Mechanism(law, "natural", False).overrides()), law)
            got = {n: float(params[n]) for n in names if n in params}
            got.update({n: float(params[n]) for n in mechanical if n in params and n not in got})
            if not all(n in got for n in names):
                missing = ", ".join(n for n in names if n not in params)
                raise InputError(f"static = {static}: the result does not hold the {law} law's {missing}")
            out[law] = LawFit(law, got, math.nan, 0, "", "from a fit result", str(static))
        return out
    data = read_tensile_csv(static, scene)
    return {law: fit_law(scene, data, law) for law in laws}


def _static_content(law) -> dict:
    """The result file's group of the static test's law (none without one)."""
    if law is None:
        return {}
    at_bound = ",".join(law.at_bound) or "-"
    return {
        "static": dict(
            law=law.law, params=dict(law.params), rmse=law.rmse, points=law.points, at_bound=at_bound, source=law.source
        )  # fmt: skip
    }


def _baseline_info(baselines) -> dict:
    """Per baseline: its parameters, AIC, fitted parameters, those on a bound and its notes."""
    return {
        name: {
            **fit.params,
            "aic": fit.aic,
            "k": fit.k,
            "at_bound": ",".join(fit.at_bound),
            "notes": "; ".join(fit.notes),
        }
        for name, fit in baselines.items()
    }


def fit_thermal(
    scene,
    data,
    *,
    predict=(),
    mechanisms_spec="scene",
    fit_condition: dict[str, float] | None = None,
    progress=None,
    workers: int = 1,
    static=None,
) -> StageResult[ThermalSummary]:
    """Fit the muscle's thermal and mechanical parameters to its runs and predict the held-out ones.

    Parameters
    ----------
    scene : Scene
        The muscle with its ``[actuation]`` table.
    data : str, Path or sequence of them
        The fitted runs (records in time: temperature, force or length under an input).
    predict : sequence of str or Path
        Runs predicted from the fit (held out), each beside the two baselines fitted on the same
        runs.
    mechanisms_spec : str or list
        ``"scene"`` (the scene's own law and heat loss), ``"all"``, or a list of
        :class:`tcpa.thermal.identify.Mechanism`.
    fit_condition : dict, optional
        Of a wide file's runs, those fitted (``{"P": 2.0}``); the others are predicted.
    progress : callable, optional
        Called with one line of text per finished fit.
    workers : int
        Processes for the mechanisms' fits (each fit is the same on any number).
    static : str or Path, optional
        A static test of the same muscle (isometric or isobaric at steady temperatures, as
        ``validate`` fits; a CSV) or a fit result holding the temperature law's parameters: the
        law is fixed from it, and the runs fit only the thermal part.

    Returns
    -------
    StageResult[ThermalSummary]
        The fitted parameters, the chosen mechanism and its AIC, and per held-out run the
        model's and the baselines' errors; the first line says whether the hottest fibre stayed
        below the annealing temperature.

    Raises
    ------
    InputError
        A ``fit_condition`` no run has.
    DataError
        A run that cannot be read (file, line and column named).
    """
    t0 = time.perf_counter()
    paths = [data] if isinstance(data, (str, Path)) else list(data)
    fitted, held = _runs(scene, paths, predict, fit_condition)
    chosen = mechanisms(mechanisms_spec, fitted) if isinstance(mechanisms_spec, str) else list(mechanisms_spec)
    laws = None if static is None else _static_laws(scene, static, chosen)
    fits = _fit_all(scene, fitted, held, chosen, workers, progress, laws)
    best = choose(fits)
    settings = best.mechanism.overrides()
    options = {k: v for k, v in settings.items() if isinstance(v, str)}  # written apart: not numbers
    numbers = {**{k: v for k, v in settings.items() if k not in options}, **best.fixed, **best.params}
    final = scene.with_values({**settings, **best.fixed, **best.params})
    static_law = None if laws is None else laws[_law_of(scene, best.mechanism)]
    R_0 = lumped_for(final).R_0
    rows, runs, baselines, held_preds = _reports(final, best, fitted, held, R_0)
    caveat, facts = _caveat(best, rows, baselines, static_law, _resting(best, fitted, held, held_preds))
    baseline_info = _baseline_info(baselines)
    derived, derived_sigma = _derived(final, best)
    content = {
        "params": numbers,
        "settings": options,
        "uncertainty": dict(best.uncertainty),
        "derived": derived,
        "derived_uncertainty": {k: (math.nan if v is None else v) for k, v in derived_sigma.items()},
        "best_mechanism": best.mechanism.name,
        "identification": _identification(scene.with_values(settings), best, fitted, static_law),
        "mechanisms": _mechanism_groups(fits),
        "runs": runs,
        "baselines": {_slug(n): v for n, v in baseline_info.items()},
        **_static_content(static_law),
    }
    status_all = np.concatenate([p["status"] for p in best.predictions + held_preds])
    bad = _failures(best, held_preds)
    summary = ThermalSummary(
        uncertainty=dict(best.uncertainty),
        derived=derived,
        derived_uncertainty=derived_sigma,
        mechanisms=_mechanism_rows(fits),
        best_mechanism=best.mechanism.name,
        runs=rows,
        baselines=baseline_info,
        at_bound=best.at_bound,
        all_converged=bool(np.isin(status_all, CONVERGED_STATUSES).all()),
        identification=content["identification"],
        identifiability=dict(best.identifiability),
    )
    inputs = {f"fit_{i}": p for i, p in enumerate(paths)} | {f"predict_{i}": p for i, p in enumerate(predict)}
    if static is not None:
        inputs["static"] = static
    readings = {r.name: r.reading for r in fitted + held if r.reading is not None}
    return StageResult(
        "fit-thermal",
        "converged" if best.success else f"not converged: {best.message}",
        summary,
        params={**numbers, **options},
        failures=bad,
        total=int(status_all.size),
        unit="samples",
        caveat=caveat,
        facts=facts,
        content=content,
        provenance=dict(scene=scene, inputs=inputs, wall_time_s=time.perf_counter() - t0, readings=readings),
    )
