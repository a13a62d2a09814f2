"""validate --fit-on A --predict B: a specimen predicted from another of the same fibre.

Per reading, the source's winning mechanism (by AIC among the three of :mod:`tcpa.validation`)
is fitted to the source, carried to the target through the fibre (:mod:`tcpa.validation.transfer`) under
each slip limit of the ply model, and the target predicted with only the slack (and tau_00
without a link) free; then the ladder. Beside it: the target's direct fit, the target fitted as
a ply of fibres (whether its rigidities still sit at a bound), and the isobaric stroke the
monocoil's isometric fit predicts (what a lab would measure to test it).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from tcpa.errors import InputError
from tcpa.io.data import read_tensile_csv
from tcpa.parallel.executors import here_and_processes, processes, wait_for_any
from tcpa.results.files import Dataset
from tcpa.results.stage import Row, StageResult, Summary, columns
from tcpa.validation import MECHANISMS, READINGS, RealDataset, ValidationFit, fit_one, shipped_datasets
from tcpa.validation.bounds import mechanism_overrides, tau00_from_link
from tcpa.validation.ply import as_ply
from tcpa.validation.transfer import LADDER_TARGET_N, Transfer, isobaric_prediction, predicted_rungs

__all__ = ["TransferSummary", "chosen_pair", "transfer_caveat", "validate_transfer"]


@dataclass
class TransferSummary(Summary):
    """One table row per transfer (reading x slip limit), the target fitted as a ply of fibres,
    the source's winning mechanism per reading, the isobaric stroke the monocoil's fit predicts,
    every transfer in full, and the monocoil's test temperatures [C]."""

    rows: list[TransferRow]
    ply_fits: list[PlyFitRow]
    winners: dict[str, str]
    isobaric: dict
    transfers: list[Transfer]
    temperatures: tuple[float, float]


def _winner(ds, data, reading, starts, seed) -> tuple[str, ValidationFit]:
    """The mechanism with the lowest AIC on ``ds`` in this reading, and its fit."""
    fits = {m: _fit(ds, ds.scene, data, m, reading, starts, seed) for m in MECHANISMS}
    best = _best(fits)
    return best, fits[best]


def _best(fits: dict[str, ValidationFit]) -> str:
    """The mechanism of lowest AIC among ``fits`` (the first of equals, in their order)."""
    return min(fits, key=lambda m: fits[m].aic if math.isfinite(fits[m].aic) else math.inf)


def _fit(ds, scene, data, mech, reading, starts, seed) -> ValidationFit:
    """One fit of a transfer (a worker's task), without the held-out check, which a transfer does
    not report."""
    return fit_one(ds, scene, data, mech, reading, starts=starts, seed=seed, heldout=False)


@dataclass
class TransferRow(Row):
    """One transfer (reading x slip limit): the source's RMSE [N], the target's direct fit and
    its RMSE per temperature, the transferred prediction with only the slack fitted and per
    temperature, the RMSE at the end of the ladder with the parameters it freed, and whether the
    transfer met its goal."""

    transfer: str
    reading: str
    mechanism: str
    limit: str
    source_N: float
    direct_N: float
    direct_per_T: dict = columns()
    slack_only_N: float = math.nan
    slack_only_per_T: dict = columns()
    final_N: float = math.nan
    freed: str = "-"
    met: str = "no"


@dataclass
class PlyFitRow(Row):
    """The target fitted directly as a ply of fibres under one slip limit: its RMSE [N] and the
    parameters at a bound."""

    reading: str
    mechanism: str
    limit: str
    rmse_N: float
    at_bound: str


def _row(r: Transfer) -> TransferRow:
    first, last = r.rungs[0].score, r.rungs[-1]
    return TransferRow(
        f"{r.source} -> {r.target}",
        r.reading,
        r.mechanism,
        r.limit,
        r.source_rmse_N,
        r.direct.rmse_N,
        {f"direct_{t}C": v for t, v in r.direct.rmse_per_T.items()},
        first.rmse_N,
        {f"slack_only_{t}C": v for t, v in first.rmse_per_T.items()},
        last.score.rmse_N,
        ", ".join(n.split(".")[-1] for n in last.freed) or "-",
        "yes" if r.met else "no",
    )


def _group(r: Transfer, data) -> dict:
    g = {
        "data": {
            "temperature": Dataset(data.temperature, "C"),
            "strain": Dataset(data.strain, "-"),
            "force": Dataset(data.force, "N"),
        },
        "direct_prediction": Dataset(r.direct.prediction, "N"),
        "fibre": dict(r.fibre),
        "notes": "; ".join(r.notes),
        "direct_rmse_N": r.direct.rmse_N,
    }
    for i, rung in enumerate(r.rungs):
        s = rung.score
        g[f"rung_{i}"] = {
            "prediction": Dataset(s.prediction, "N"),
            "status": Dataset(s.status, ""),
            "freed": ",".join(rung.freed),
            "rmse_N": s.rmse_N,
            "params": dict(s.params),
            **{f"rmse_N_at_{t}C": v for t, v in s.rmse_per_T.items()},
        }
    return g


def _ply_fit(target, data, mech, reading, limit, starts, seed) -> PlyFitRow:
    """The target fitted directly as a ply of fibres under one slip limit (a worker's task): are
    its rigidities still at a bound?"""
    f = _fit(target, as_ply(target.scene, limit), data, mech, reading, starts, seed)
    return PlyFitRow(reading, mech, limit, f.rmse_N, ", ".join(f.at_bound) or "-")


def _temperatures(src, dst) -> tuple[float, float]:
    """The test temperatures of the monocoil of the pair (where the isobaric prediction is)."""
    mono = src if src.scene.specimen.fibers == 1 else dst
    return mono.scene.temperatures.low, mono.scene.temperatures.actuation


def _isobaric(src, dst, src_data, dst_data, starts, seed, src_winners: dict) -> dict:
    """The isobaric stroke the monocoil's isometric fit predicts (its best fit by AIC over both
    readings and the three mechanisms), with the strain at which its turns touch.
    ``src_winners``: reading -> (mechanism, fit) of the source, already fitted."""
    mono = src if src.scene.specimen.fibers == 1 else (dst if dst.scene.specimen.fibers == 1 else None)
    if mono is None:
        return {}
    mono_data = src_data if mono is src else dst_data
    known = src_winners if mono is src else {}
    fits: list[tuple[str, str, ValidationFit]] = []
    for r in READINGS:
        mech_r, fit_r = known[r] if r in known else _winner(mono, mono_data, r, starts, seed)
        fits.append((r, mech_r, fit_r))
    reading, mech, f = min(fits, key=lambda x: x[2].aic if math.isfinite(x[2].aic) else math.inf)
    values = {k: v for k, v in f.values.items() if not k.startswith("softening.")}
    over = {**mechanism_overrides(mech, reading), **values, **f.slopes}
    if tau00_from_link(mono.scene) is not None:
        over["geometry.initial_internal_twist"] = tau00_from_link(mono.scene)
    loads = np.linspace(0.05, float(np.nanmax(mono_data.force)) / 2, 8)
    pr = isobaric_prediction(mono.scene.with_values(over), loads)
    iso = {"dataset": mono.name, "fit": f"{reading} reading, {mech}", "solid_strain": pr.pop("solid_strain")}
    iso.update({k: Dataset(np.asarray(v, float), "N" if k == "load_N" else "") for k, v in pr.items()})
    return iso


def transfer_caveat(results: list[Transfer], won: dict[str, tuple[str, ValidationFit]]) -> str:
    """What the first line says beside "done": transfers that miss with the slack alone,
    transferred slopes limited to stay in the material's range, and source fits with a
    parameter at its bound (each a finding, not a success).

    Parameters
    ----------
    results : list of Transfer
        The transfers.
    won : dict
        Per reading, the source's winning mechanism and its fit.

    Returns
    -------
    str
        The findings ("" when there are none).

    Raises
    ------
    None
        It only reads the results.
    """
    n, parts = len(results), []
    miss = sum(1 for r in results if not r.rungs[0].score.rmse_N <= LADDER_TARGET_N)
    if miss:
        parts.append(f"{miss} of {n} transfers not within {LADDER_TARGET_N:g} N with the slack alone (see freed)")
    limited = sum(1 for r in results if any("limited to a 95 % loss" in note for note in r.notes))
    if limited:
        parts.append(f"{limited} of {n} with a transferred slope limited to stay in the material's range (see notes)")
    bound = [reading for reading, (_, f) in won.items() if f.at_bound]
    if bound:
        parts.append(f"the source fit has a parameter at its bound in the {' and '.join(bound)} reading (a finding)")
    return "; ".join(parts)


def chosen_pair(fit_on, predict, limits) -> tuple:
    """The source and target datasets of a transfer, after checking the names and limits.

    Parameters
    ----------
    fit_on, predict : str or RealDataset
        A shipped dataset's name, or a lab's own
        :class:`~tcpa.validation.datasets.RealDataset` (its scene and data).
    limits : sequence of str
        The ply's slip limits: ``slip``, ``bonded``.

    Returns
    -------
    tuple
        The source and the target :class:`~tcpa.validation.datasets.RealDataset`.

    Raises
    ------
    InputError
        An unknown limit or dataset name.
    """
    for limit in limits:
        if limit not in ("slip", "bonded"):
            raise InputError(f"--limit {limit!r}: a ply's slip limit is 'slip' or 'bonded'")
    out = []
    for d in (fit_on, predict):
        if isinstance(d, RealDataset):
            out.append(d)
            continue
        shipped = {x.name: x for x in shipped_datasets(every=True)}
        if d not in shipped:
            raise InputError(
                f"--fit-on / --predict {d!r}: not a shipped dataset ({', '.join(shipped)}); for your own pair give "
                "--fit-on A.toml --fit-data A.csv --predict B.toml --predict-data B.csv"
            )
        out.append(shipped[d])
    return out[0], out[1]


def _chain(src, dst, dst_data, mech, reading, limit, src_fit, starts, seed):
    """The target predicted under one slip limit (a worker's task): the fibre, notes and ladder."""
    return predicted_rungs(src, dst, dst_data, mech, reading, limit, src_fit, starts, seed)


def _source_then_targets(ex, src, dst, src_data, dst_data, readings, limits, starts, seed) -> tuple[dict, dict]:
    """Submit every fit of the source, and each reading's target fits as soon as its mechanism is
    known, whichever reading that is (every fit a task of its own: one long fit does not hold
    others). Returns, per reading in their order, (mechanism, source fit, direct fit, ladders,
    ply fits) as futures where they are, and (mechanism, source fit) of its winner."""
    # the mechanism that frees the most (the longest) first
    src_fits = {
        r: {m: ex.submit(_fit, src, src.scene, src_data, m, r, starts, seed) for m in reversed(MECHANISMS)}
        for r in readings
    }
    ply = dst.scene.specimen.fibers != 1  # the target fitted directly as a ply too
    later: dict[str, tuple] = {}
    while len(later) < len(readings):
        ready = [r for r in readings if r not in later and all(f.done() for f in src_fits[r].values())]
        if not ready:
            wait_for_any(f for r in readings if r not in later for f in src_fits[r].values())
            continue
        for reading in ready:
            fits = {m: src_fits[reading][m].result() for m in MECHANISMS}
            mech = _best(fits)
            # The longest first, of any reading (the ply fits, which run into the fallback most,
            # then the ladders): workers take from the front.
            plies = [
                ex.submit(_ply_fit, dst, dst_data, mech, reading, lim, starts, seed, priority=1)
                for lim in limits
                if ply
            ]
            chains = [
                ex.submit(_chain, src, dst, dst_data, mech, reading, lim, fits[mech], starts, seed, priority=2)
                for lim in limits
            ]
            direct = ex.submit(_fit, dst, dst.scene, dst_data, mech, reading, starts, seed, priority=3)
            later[reading] = (mech, fits[mech], direct, chains, plies)
    return {r: later[r] for r in readings}, {r: (later[r][0], later[r][1]) for r in readings}


def validate_transfer(
    *,
    fit_on,
    predict,
    limits=("slip", "bonded"),
    readings=READINGS,
    starts: int = 16,
    seed: int = 0,
    progress=None,
    workers: int = 1,
) -> StageResult[TransferSummary]:
    """Fit one muscle and predict another from its fibre (module docstring).

    Parameters
    ----------
    fit_on : str or RealDataset
        The muscle fitted: a shipped dataset's name or a lab's own
        :class:`~tcpa.validation.datasets.RealDataset` (its scene and data).
    predict : str or RealDataset
        The muscle predicted from the fitted one's fibre.
    limits : sequence of str
        The ply's slip limits tried: ``slip`` and ``bonded``.
    readings : sequence of str
        Among ``normal`` and ``material``.
    starts : int
        Multistart points per fit.
    seed : int
        Seed of the starts.
    progress : callable, optional
        Called with one line of text per finished fit.
    workers : int
        Processes for the readings (the same result on any number).

    Returns
    -------
    StageResult[TransferSummary]
        Per reading and limit the predicted RMSE against the target's direct fit and floor; the
        first line says "done" with the transfers that miss.

    Raises
    ------
    InputError
        An unknown dataset or limit.
    DataError
        A data file that cannot be read.
    """
    t0 = time.perf_counter()
    src, dst = chosen_pair(fit_on, predict, limits)
    src_data, dst_data = read_tensile_csv(src.data_path, src.scene), read_tensile_csv(dst.data_path, dst.scene)
    results, content = [], {}
    n = max(1, min(int(workers), len(readings) * len(MECHANISMS)))
    if progress is not None:
        progress(f"{src.name} -> {dst.name}: {len(readings)} readings x {len(limits)} limits on {processes(n)}")
    with here_and_processes(n) as ex:
        later, won = _source_then_targets(ex, src, dst, src_data, dst_data, readings, limits, starts, seed)
        winners = {r: mech for r, (mech, _) in won.items()}
        ply_futures = []
        for reading in readings:
            mech, src_fit, direct, chains, plies = later[reading]
            for limit, chain in zip(limits, chains, strict=True):
                fibre, notes, rungs = chain.result()
                d = direct.result()
                r = Transfer(src.name, dst.name, mech, reading, limit, fibre, notes, src_fit.rmse_N, d, rungs)
                if progress is not None:
                    progress(f"{src.name} -> {dst.name}: {reading} reading, {mech}, {limit}")
                results.append(r)
                content[f"{reading}_{limit}"] = _group(r, dst_data)
            ply_futures += plies
        ply_rows = [f.result() for f in ply_futures]
    rows = [_row(r) for r in results]
    iso = _isobaric(src, dst, src_data, dst_data, starts, seed, won)
    if iso:
        content["isobaric_prediction"] = iso
    statuses = np.concatenate([r.rungs[0].score.status for r in results])
    bad = {}
    n_bad = int(np.sum(~np.isfinite(np.concatenate([r.rungs[0].score.prediction for r in results]))))
    if n_bad:
        bad["predicted points without an equilibrium"] = n_bad
    content["winners"] = dict(winners)
    return StageResult(
        "validate-transfer",
        "done",
        TransferSummary(rows, ply_rows, winners, iso, results, _temperatures(src, dst)),
        failures=bad,
        total=int(statuses.size),
        unit="predicted data points",
        caveat=transfer_caveat(results, won),
        content=content,
        provenance=dict(
            inputs={"source": src.data_path, "target": dst.data_path}, wall_time_s=time.perf_counter() - t0, seed=seed
        ),
    )
