"""The measurement reports (``tcpa benchmark``, ``tcpa accuracy``, ``tcpa cosserat-check``): each
runs its computation and writes one HDF5 result with provenance, plus a JSON or CSV copy."""

from __future__ import annotations

import csv
import json
import sys
import time
from pathlib import Path

import numpy as np

from tcpa.errors import InputError, MissingExtraError
from tcpa.results.files import Dataset, ResultExistsError, write_result


def rows_to_group(rows: list[dict]) -> dict:
    """A table (list of dicts with the same keys) as one dataset per column."""
    out = {}
    for k in rows[0].keys():
        vals = [r[k] for r in rows]
        out[k] = Dataset(np.asarray(vals, dtype=str if isinstance(vals[0], str) else float), "")
    return out


def timed_report(out: Path, name: str, overwrite: bool, compute, content_of, scene=None, command=None):
    """Run ``compute`` and write ``out/<name>.h5`` (refused before the work if it exists and
    ``overwrite`` is off). Returns (what compute returned, the result path)."""
    from tcpa.results.stage import check_writable

    out = Path(out)
    target = out / f"{name}.h5"
    check_writable(target)
    if target.exists() and not overwrite:
        raise ResultExistsError(f"{target} exists; pass --overwrite to replace it")
    t0 = time.perf_counter()
    res = compute()
    out.mkdir(parents=True, exist_ok=True)
    write_result(
        target,
        name,
        content_of(res),
        scene=scene,
        wall_time_s=time.perf_counter() - t0,
        overwrite=True,
        command=command or " ".join(["tcpa", *sys.argv[1:]]),
    )
    return res, target


def benchmark_report(
    out: Path,
    *,
    quick: bool = False,
    paper_trials=None,
    scaling: bool = False,
    overwrite: bool = False,
    command=None,
    cold_start: bool = True,
):
    """Throughput, sweep and fit cost (:func:`tcpa.benchmark.bench.run_benchmark`) to benchmark.{h5,json}."""
    from tcpa.benchmark.bench import run_benchmark

    def content(res):
        return {
            "throughput": rows_to_group(res["throughput"]),
            "fits": rows_to_group(res["fits"]),
            **(
                {"scaling": {r["executor"]: {k: v for k, v in r.items() if k != "executor"} for r in res["scaling"]}}
                if res["scaling"]
                else {}
            ),
            "sweep": dict(res["sweep"]),
            "actuation": dict(res["actuation"]),
            "fit_evaluation": dict(res["fit_evaluation"]),
            "paper_route": dict(res["paper_route"]),
            "fit_large": dict(res["fit_large"]),
            "fit_large_distinct": dict(res["fit_large_distinct"]),
            "fit_large_random": dict(res["fit_large_random"]),
            "fit_fast_total_s": res["fit_fast_total_s"],
            "fit_paper_total_s": res["fit_paper_total_s"],
            "floors": rows_to_group(res["floors"]),
            "quick": int(quick),
        }

    res, target = timed_report(
        out,
        "benchmark",
        overwrite,
        lambda: run_benchmark(
            quick=quick, paper_trials=paper_trials, out_dir=out, with_scaling=scaling, with_cold_start=cold_start
        ),
        content,
        command=command,
    )
    target.with_suffix(".json").write_text(
        json.dumps({k: v for k, v in res.items() if k != "synthetic_generator"}, indent=1, default=float)
    )
    return res, target


def commands_report(
    out: Path, *, quick: bool = False, against=None, rounds: int = 2, overwrite: bool = False, command=None
):
    """The waits of whole commands (:func:`tcpa.benchmark.commands.command_rows`) to
    benchmark-commands.{h5,json}."""
    from tcpa.benchmark.commands import command_rows

    res, target = timed_report(
        out,
        "benchmark-commands",
        overwrite,
        lambda: command_rows(quick=quick, against=against, rounds=rounds),
        lambda rows: {"commands": rows_to_group(rows), "against": str(against or ""), "rounds": int(rounds)},
        command=command,
    )
    target.with_suffix(".json").write_text(json.dumps({"against": str(against or ""), "rows": res}, indent=1))
    return res, target


def accuracy_report(out: Path, *, quick: bool = False, overwrite: bool = False, command=None):
    """Error against time (:func:`tcpa.testing.accuracy.run_accuracy`) to accuracy.h5 (and its CSVs, PNG)."""
    from tcpa.testing.accuracy import run_accuracy

    return timed_report(
        out,
        "accuracy",
        overwrite,
        lambda: run_accuracy(out, quick=quick),
        lambda res: {k: rows_to_group(res[k]) for k in ("tolerance", "fit_budget", "sweep_resolution")},
        command=command,
    )


def cosserat_report(
    scene,
    out: Path,
    *,
    quick: bool = False,
    elements_per_coil: int = 32,
    shear_factor: float = 10.0,
    forces: str = "0.1,0.25,0.5,0.75,1.0",
    convergence: bool = True,
    workers: int = 2,
    overwrite: bool = False,
    command=None,
):
    """The Cosserat-rod comparison (:func:`tcpa.testing.cosserat.check`, needs tcpa[cosserat]) to
    cosserat-check.{h5,csv}."""
    try:
        import elastica  # noqa: F401
    except ImportError:
        raise MissingExtraError("PyElastica is not installed: pip install 'tcpa[cosserat]'") from None
    from tcpa.testing.cosserat import check

    if quick:
        kw = dict(
            forces=(0.5,),
            coils=5,
            elements_per_coil=10,
            shear_factor=10.0,
            epc_levels=(),
            shear_levels=(),
            final_time=0.006,
            workers=1,
        )
    else:
        try:
            fs = tuple(float(x) for x in forces.split(","))
        except ValueError:
            raise InputError(f"--forces {forces!r}: expected a comma-separated list of loads [N]") from None
        kw = dict(
            forces=fs,
            elements_per_coil=elements_per_coil,
            shear_factor=shear_factor,
            epc_levels=(8, 16, 32) if convergence else (),
            shear_levels=(1.0, 10.0, 100.0) if convergence else (),
            workers=workers,
        )
    res, target = timed_report(
        out,
        "cosserat-check",
        overwrite,
        lambda: check(scene, **kw),
        lambda res: {"runs": rows_to_group(res["rows"])},
        scene=scene,
        command=command,
    )
    with open(target.with_suffix(".csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(res["rows"][0]))
        w.writeheader()
        w.writerows(res["rows"])
    return res, target
