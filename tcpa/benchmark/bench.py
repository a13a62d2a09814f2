"""Benchmarks: what the solver, the sweep and the fits cost, measured as ratios in one run.

``run_benchmark`` times, in one process and on the same points:

- equilibrium solves on 1000 load paths x 1000 loads of the DMA scene (case C2 clamped; case
  B2 free), end to end (:mod:`tcpa.benchmark.throughput`);
- the paper's design sweep (50 x 50 geometries, 100 loads, two temperatures) with peak memory;
- the six-case fit on the synthetic DMA data, fast route and (``paper_trials``) the paper's;
- fit-coupling (fast route, case B1) on a 1,000,000-row SYNTHETIC tensile CSV, end to end;
- one evaluation of the real monocoil's ``validate`` objective and a Jacobian's columns, on its
  compiled plan, its plan and the present path (:func:`fit_evaluation_cost`);
- the paper route's sampler and pruner, optuna's own and the cached ones, on one case
  (:func:`paper_route_cost`);
- (``with_scaling``) the same sweep, bootstrap and paper fit on one and two local worker
  processes, in this process and on a Dask LocalCluster: the speed-up of two workers over one.

Numbers are wall-clock on this machine: compare the ratios, not the absolute rates.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from tcpa.benchmark.throughput import SCENES, solver_throughput
from tcpa.io.paths import configs_dir, experiments_dir
from tcpa.scene import load_scene
from tcpa.testing.synthetic import SYNTHETIC_DMA_B2

__all__ = ["SCENES", "floors", "run_benchmark", "solver_throughput"]


def sweep_cost(n_geom: int, n_loads: int) -> dict:
    from tcpa.coils.work_maps import max_work_map

    dma = load_scene(configs_dir() / "dma.toml")
    SI = np.linspace(1.5, 8.0, n_geom)
    TW = np.linspace(0.0, 200.0, n_geom)
    R = np.geomspace(2e-3, 2.0, n_loads)
    max_work_map(dma, SI[:2, None], 1.1, TW[None, :2], R)  # compile
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t = time.perf_counter()
    m = max_work_map(dma, SI[:, None], 1.1, TW[None, :], R)
    dt = time.perf_counter() - t
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {
        "geometries": n_geom * n_geom,
        "loads": n_loads,
        "equilibria": m["equilibria"],
        "solver_time_s": dt,
        "equilibria_per_s": m["equilibria"] / dt,
        "peak_rss_MB": rss1 / 1024.0,
        "peak_rss_growth_MB": (rss1 - rss0) / 1024.0,
        "failed_points": m["failed_points"],
    }


def fit_cost(paper_trials: int, out_dir: Path) -> list[dict]:
    from tcpa.stages.fit_coupling import fit_coupling

    dma = load_scene(configs_dir() / "dma.toml")
    data = experiments_dir() / "synthetic-dma-B2.csv"
    method = "compare" if paper_trials else "fast"
    res = fit_coupling(dma, data, case="all", method=method, trials=max(paper_trials, 1))
    return [
        {
            "case": r["case"],
            "method": r["method"],
            "objective": r["objective"],
            "wall_time_s": r["wall_time_s"],
            "trials": r["trials"],
            "evaluations": r["evaluations"],
        }
        for r in res.summary.table
    ]


def large_csv(
    path: Path, rows: int = 1_000_000, resolution_N: float | None = 1e-4, seed: int = 0, random_loads: bool = False
) -> Path:
    """A SYNTHETIC tensile CSV of ``rows`` rows: the DMA scene's case B1 (the scene's own
    coupling) at its two temperatures, ``rows / 2`` forces per temperature from 0 to
    ``protocol.max_force``: a ramp, each force read to ``resolution_N`` (a load cell's resolution;
    None: every force distinct), strain with 2 % relative noise; or (``random_loads``) uniformly
    random, distinct forces in file order unsorted, strain with 2e-3 absolute noise
    (:func:`tcpa.testing.synthetic.tensile_csv`)."""
    from tcpa.testing.synthetic import tensile_csv

    sc = load_scene(configs_dir() / "dma.toml")
    if random_loads:
        F = np.random.default_rng(seed).uniform(0.0, sc.protocol.max_force, rows // 2)
        return tensile_csv(sc, path, loads=F, noise=0.0, floor=2e-3, seed=seed)
    F = np.linspace(0.0, sc.protocol.max_force, rows // 2)
    if resolution_N:
        F = np.round(F / resolution_N) * resolution_N
    return tensile_csv(sc, path, loads=F, noise=0.02, seed=seed)


def fit_large_cost(
    out_dir: Path, rows: int = 1_000_000, resolution_N: float | None = 1e-4, random_loads: bool = False
) -> dict:
    """Wall time of ``fit_coupling`` (fast route, case B1) on a :func:`large_csv` file, end to
    end (reading the CSV included), and how many equilibria each objective evaluation solves."""
    import tempfile

    from tcpa.fitting.objective import Objective
    from tcpa.io.data import read_tensile_csv
    from tcpa.stages.fit_coupling import fit_coupling

    dma = load_scene(configs_dir() / "dma.toml")
    with tempfile.TemporaryDirectory(dir=out_dir) as tmp:
        csv_path = large_csv(Path(tmp) / "synthetic-large.csv", rows, resolution_N, random_loads=random_loads)
        obj = Objective(dma, read_tensile_csv(csv_path, dma), "B1")
        t = time.perf_counter()
        res = fit_coupling(dma, csv_path, case="B1", method="fast")
        res.save(Path(tmp) / "fit.h5")  # end to end: the result written too
        dt = time.perf_counter() - t
        row = res.summary.table[0]
        # Every row is in the objective: one prediction per row, each from a converged equilibrium.
        counted = int(np.isfinite(np.asarray(res.prediction)).sum())
    return {
        "rows": rows,
        "random_loads": int(random_loads),
        "distinct_equilibria": int(sum(u.size for u, _ in obj.paths)),
        "resolution_N": resolution_N or 0.0,
        "wall_time_s": dt,
        "evaluations": row["evaluations"],
        "objective": row["objective"],
        "rows_counted": counted,
    }


def _warm(ex, n_tasks: int) -> None:
    """Start the executor's workers and load the compiled kernel in each (outside the timing)."""
    from tcpa.coils.work_maps import sweep_chunk

    toml = load_scene(configs_dir() / "dma.toml").to_toml()
    one = np.array([3.0])
    futs = [
        ex.submit(sweep_chunk, toml, one, one * 0.4, one * 20.0, np.array([0.1, 0.2]), ex.task_threads)
        for _ in range(n_tasks)
    ]
    for f in ex.as_completed(futs):
        f.result()


def scaling(quick: bool, out_dir: Path) -> list[dict]:
    """Wall time of the same work on one and on two local worker processes (one kernel thread
    each), and in this process (the kernel's threads on every core): the design sweep, the
    bootstrap, the paper-protocol fit; a Dask LocalCluster of two when Dask is installed."""
    import tempfile

    from tcpa.parallel.executors import Dask, LocalProcesses, in_process
    from tcpa.stages.bootstrap import bootstrap
    from tcpa.stages.fit_coupling import fit_coupling
    from tcpa.stages.sweep import sweep

    dma = load_scene(configs_dir() / "dma.toml")
    data = experiments_dir() / "synthetic-dma-B2.csv"
    n = 12 if quick else 50
    grid = dict(
        spring_index=(1.5, 8.0, n),
        pitch_ratio=(1.0, 2.0, n),
        twist=(0.0, 200.0, n),
        loads=20 if quick else 100,
        chunk=25 if quick else 100,
    )
    resamples = 4 if quick else 24
    trials = 30 if quick else 1500
    kinds = [
        ("in-process", in_process),
        ("1 local process", lambda: LocalProcesses(1)),
        ("2 local processes", lambda: LocalProcesses(2)),
    ]
    try:
        import distributed  # noqa: F401

        kinds.append(("dask LocalCluster, 2 workers", lambda: Dask(workers=2)))
    except ImportError:
        pass
    rows = []
    with tempfile.TemporaryDirectory(dir=out_dir) as tmp:
        tmp = Path(tmp)
        sweep(
            dma, None, **{**grid, "spring_index": (1.5, 8.0, 2), "pitch_ratio": (1.0, 2.0, 2), "twist": (0.0, 200.0, 2)}
        )  # compile here
        for name, make in kinds:
            with make() as ex:
                _warm(ex, 4 * ex.workers)
                t = time.perf_counter()
                sweep(dma, None, **grid, executor=ex).save(tmp / "s.h5", overwrite=True)
                t_sweep = time.perf_counter() - t
                t = time.perf_counter()
                bootstrap(dma, data, case="B1", resamples=resamples, seed=0, executor=ex).save(
                    tmp / "b.h5", overwrite=True
                )
                t_boot = time.perf_counter() - t
            rows.append({"executor": name, "sweep_s": t_sweep, "bootstrap_s": t_boot})
        # The paper's protocol on one journal study: one process, then two on a new study.
        for w in (1, 2):
            t = time.perf_counter()
            journal = str(tmp / f"f{w}.optuna.journal")  # as the command line keeps it, beside the result
            fit_coupling(
                dma, data, case="B1", method="paper", trials=trials, workers=w, storage=journal, shared=False
            ).save(tmp / f"f{w}.h5")
            rows.append(
                {
                    "executor": f"paper fit, {w} worker{'s' if w > 1 else ''} on one study",
                    "fit_s": time.perf_counter() - t,
                    "trials": trials,
                }
            )
    base = {r["executor"]: r for r in rows}
    one = base["1 local process"]
    for r in rows:
        if "sweep_s" in r:
            r["sweep_speedup_vs_1_process"] = one["sweep_s"] / r["sweep_s"]
            r["bootstrap_speedup_vs_1_process"] = one["bootstrap_s"] / r["bootstrap_s"]
    f1, f2 = base["paper fit, 1 worker on one study"], base["paper fit, 2 workers on one study"]
    f2["fit_speedup_vs_1_worker"] = f1["fit_s"] / f2["fit_s"]
    return rows


def actuation_cost(steps: int = 10000, repeats: int = 3) -> dict:
    """A 10 s Joule-heated step (DMA table, 0.3 A, isobaric 0.5 N) with ``steps`` time steps:
    best wall time of ``repeats`` (thermal path, lag, one warm-started equilibrium per step)."""
    from tcpa.thermal.response import run

    sc = load_scene(
        configs_dir() / "dma.toml",
        {
            "temperatures.actuation": 78.0,
            "actuation.max_temperature": 75.0,
            "actuation.amplitude": 0.3,
            "actuation.duration": 10.0,
            "actuation.steps": steps,
            "model.softening_lag": 2.0,
        },
    )
    run(sc)  # compile and load outside the timing
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = run(sc)
        best = min(best, time.perf_counter() - t0)
    return {
        "steps": steps,
        "wall_time_s": best,
        "steps_per_s": steps / best,
        "failed_steps": int((r["status"] != 0).sum()),
    }


def closed_loop_cost(steps: int = 10000) -> dict:
    """PID on strain (DMA table, isobaric 0.5 N, lag 3 s; the target is the strain at 50 C
    reached in 200 s), ``steps`` time steps: wall time of the batched loop (the default) and of
    the one-equilibrium-per-step loop, one run each after a warm-up, and how far apart their
    trajectories are (largest difference of measured strain, temperatures and power)."""
    from tcpa.solver.protocols import isobaric_work
    from tcpa.thermal.control import control

    sc = load_scene(
        configs_dir() / "dma.toml",
        {
            "temperatures.actuation": 78.0,
            "actuation.max_temperature": 75.0,
            "actuation.h": 20.0,
            "actuation.duration": 200.0,
            "actuation.steps": steps,
            "actuation.force": 0.5,
            "model.softening_lag": 3.0,
        },
    )
    target = float(isobaric_work(sc.with_values({"temperatures.actuation": 50.0}), [0.5])["strain_act"][0])
    gains = dict(kp=20.0, ki=2.0, kd=1.0)
    control(sc.with_values({"actuation.steps": 50}), target, **gains)  # compile and load
    t0 = time.perf_counter()
    b = control(sc, target, **gains)
    t_batched = time.perf_counter() - t0
    t0 = time.perf_counter()
    s = control(sc, target, method="steps", **gains)
    t_steps = time.perf_counter() - t0
    keys = ("measured", "temperature", "temperature_eff", "power")
    return {
        "steps": steps,
        "batched_s": t_batched,
        "step_by_step_s": t_steps,
        "speed_up": t_steps / t_batched,
        "passes": b["passes"],
        "method": b["method"],
        "max_difference": max(float(np.nanmax(np.abs(b[k] - s[k]))) for k in keys),
        "rms_error": b["rms_error"],
    }


def real_fit_objective():
    """The objective of the first shipped REAL dataset (the monocoil) under the thermal-untwist
    mechanism, the normal reading (one of ``validate``'s fits), and the unit vectors of a
    finite-difference Jacobian's columns at the middle of its bounds (the first the point)."""
    from tcpa.io.data import read_tensile_csv
    from tcpa.validation import shipped_datasets
    from tcpa.validation.bounds import LossObjective
    from tcpa.validation.scoring import bounds, mechanism_overrides

    ds = shipped_datasets()[0]
    base = ds.scene.with_values(mechanism_overrides("untwist", "normal"))
    obj = LossObjective(base, read_tensile_csv(ds.data_path, ds.scene), bounds(base, "untwist", "normal"))
    u0 = np.full(len(obj.names), 0.5)
    return obj, [u0] + [u0 + 1e-7 * e for e in np.eye(len(obj.names))]


def fit_evaluation_cost(calls: int = 300, rounds: int = 5) -> dict:
    """One evaluation of the real monocoil's ``validate`` objective, and a Jacobian's columns
    (:meth:`~tcpa.fitting.objective.Objective.residuals_many`), on its compiled plan
    (:mod:`tcpa.fitting.compiled`), on its plan with the effects' hooks (:mod:`tcpa.fitting.plan`)
    and on the present path, timed in turn (the least of ``rounds`` rounds of ``calls`` calls
    each, so that the ratios hold within a run); the time to finalize and compile the plan, and
    the largest difference between the paths' residuals."""
    objs = {}
    for name in ("compiled", "plan", "present"):
        obj, us = real_fit_objective()
        obj.use_plan, obj.use_compiled = name != "present", name == "compiled"
        t = time.perf_counter()
        assert obj.path == {"present": "python"}.get(name, name)
        objs[name] = (obj, time.perf_counter() - t)
    best = {f"{n}_{k}": np.inf for n in objs for k in ("eval", "jac")}
    for obj, _ in objs.values():  # warm every path
        obj.residuals(us[0])
        obj.residuals_many(us)
    n_jac = max(1, calls // 10)
    for _ in range(rounds):
        for name, (obj, _) in objs.items():
            t = time.perf_counter()
            for i in range(calls):
                obj.residuals(us[i % len(us)])
            best[f"{name}_eval"] = min(best[f"{name}_eval"], (time.perf_counter() - t) / calls)
            t = time.perf_counter()
            for _ in range(n_jac):
                obj.residuals_many(us)
            best[f"{name}_jac"] = min(best[f"{name}_jac"], (time.perf_counter() - t) / n_jac)
    ref = objs["present"][0].residuals_many(us)
    diff = max(
        float(np.max(np.abs(a - b)))
        for name in ("compiled", "plan")
        for a, b in zip(objs[name][0].residuals_many(us), ref, strict=True)
    )
    out: dict = {"parameters": len(us[0]), "equilibria": int(objs["present"][0].loads.size)}
    for name in objs:
        out[f"{name}_evaluation_us"] = best[f"{name}_eval"] * 1e6
        out[f"{name}_jacobian_us"] = best[f"{name}_jac"] * 1e6
    out["compiled_finalize_s"] = objs["compiled"][1]
    out["plan_finalize_s"] = objs["plan"][1]
    out["evaluation_speed_up"] = best["present_eval"] / best["compiled_eval"]
    out["jacobian_speed_up"] = best["present_jac"] / best["compiled_jac"]
    out["compiled_jacobian_over_evaluation"] = best["compiled_jac"] / best["compiled_eval"]
    out["max_residual_difference"] = diff
    return out


def paper_route_cost(trials: int = 2000) -> dict:
    """The paper route (optuna, case B2 of the SYNTHETIC DMA data, ``trials`` trials) with
    optuna's own TPE sampler and Hyperband pruner, and with the cached ones the route uses
    (:mod:`tcpa.fitting.tpe`), one after the other: their wall times, their ratio, and whether
    the two fits are the same (parameters, objective, trials pruned; 1 = yes)."""
    from contextlib import nullcontext

    from tcpa.fitting.objective import Objective
    from tcpa.fitting.optuna_study import fit_paper
    from tcpa.fitting.tpe import optunas_own
    from tcpa.io.data import read_tensile_csv

    dma = load_scene(configs_dir() / "dma.toml")
    data = read_tensile_csv(experiments_dir() / "synthetic-dma-B2.csv", dma)
    fits, times = {}, {}
    for name, within in (("optuna", optunas_own), ("cached", nullcontext)):
        with within():
            t = time.perf_counter()
            fits[name] = fit_paper(Objective(dma, data, "B2"), "memory", "benchmark", 0, trials, "benchmark")
            times[name] = time.perf_counter() - t
    a, b = fits["optuna"], fits["cached"]
    same = a.params == b.params and a.objective == b.objective and a.pruned == b.pruned
    return {
        "trials": trials,
        "optuna_s": times["optuna"],
        "cached_s": times["cached"],
        "speed_up": times["optuna"] / times["cached"],
        "same_fit": float(same),
        "pruned": b.pruned,
    }


def cold_start_cost() -> dict:
    """The first command on a machine: ``tcpa simulate-dma`` on the bundled DMA scene in a fresh
    interpreter with empty kernel and numba caches, then the same command again with them filled
    (wall times, the difference the compile and its cache write), and whether each run compiled
    (it says so on stderr)."""
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "TCPA_KERNEL_CACHE": f"{tmp}/kernels", "NUMBA_CACHE_DIR": f"{tmp}/numba"}
        cmd = [sys.executable, "-m", "tcpa_cli.main", "simulate-dma", str(configs_dir() / "dma.toml")]
        times, compiled = [], []
        for k in range(2):
            t0 = time.perf_counter()
            r = subprocess.run([*cmd, "--out", f"{tmp}/dma{k}.h5"], env=env, capture_output=True, text=True)
            times.append(time.perf_counter() - t0)
            if r.returncode != 0:
                raise RuntimeError(f"simulate-dma failed in the cold-start benchmark: {r.stderr.strip()[-500:]}")
            compiled.append("compiling the solver kernel" in r.stderr)
    return {
        "first_command_s": times[0],
        "cached_command_s": times[1],
        "compile_s": times[0] - times[1],
        "first_compiled": compiled[0],
        "second_compiled": compiled[1],
    }


def run_benchmark(
    quick: bool = False,
    paper_trials: int | None = None,
    out_dir: str | Path = "runs",
    with_scaling: bool = False,
    with_cold_start: bool = True,
) -> dict:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if quick:
        thr = solver_throughput(paths=100, steps=50, ref_points=50)
        sw = sweep_cost(8, 20)
        fits = fit_cost(paper_trials if paper_trials is not None else 20, out_dir)
    else:
        thr = solver_throughput(paths=1000, steps=1000, ref_points=2000)
        sw = sweep_cost(50, 100)
        fits = fit_cost(paper_trials if paper_trials is not None else 0, out_dir)
    n_rows = 20_000 if quick else 1_000_000
    large = fit_large_cost(out_dir, rows=n_rows)
    distinct = fit_large_cost(out_dir, rows=n_rows, resolution_N=None)
    random_rows = fit_large_cost(out_dir, rows=n_rows, resolution_N=None, random_loads=True)
    sc_rows = scaling(quick, out_dir) if with_scaling else []
    act = actuation_cost(1000 if quick else 10000)
    loop = closed_loop_cost(1000 if quick else 10000)
    cold = cold_start_cost() if with_cold_start else {}
    evaluation = fit_evaluation_cost(100 if quick else 300)
    paper = paper_route_cost(500 if quick else 2000)
    out = {
        "fit_evaluation": evaluation,
        "paper_route": paper,
        "cold_start": cold,
        "throughput": thr,
        "sweep": sw,
        "fits": fits,
        "quick": quick,
        "scaling": sc_rows,
        "actuation": act,
        "closed_loop": loop,
        "fit_large": large,
        "fit_large_distinct": distinct,
        "fit_large_random": random_rows,
        "fit_fast_total_s": sum(r["wall_time_s"] for r in fits if r["method"] == "fast"),
        "fit_paper_total_s": sum(r["wall_time_s"] for r in fits if r["method"] == "paper"),
        "synthetic_generator": SYNTHETIC_DMA_B2,
    }
    out["floors"] = floors(out)
    return out


def floors(res: dict) -> list[dict]:
    """What the benchmark holds itself to, each a floor far below what it measures (on this
    2-core machine, quick and full sizes): ratios measured in one run, so a slow phase of a
    shared machine moves both sides alike, and correctness beside them. One row per check: its
    name, the measured value, the floor (or limit) and whether it holds."""
    rows = []

    def check(name: str, value: float, floor: float, above: bool = True) -> None:
        ok = bool(value >= floor) if above else bool(value <= floor)
        rows.append({"check": name, "value": float(value), "floor": floor, "kind": "min" if above else "max", "ok": ok})

    for r in res["throughput"]:
        s = r["scene"]
        check(f"{s}: warm paths no slower than independent solves (warm/cold)", r["warm_per_s"] / r["cold_per_s"], 1.0)
        check(f"{s}: warm paths against the per-point floor (warm/floor)", r["warm_over_floor"], 0.1)
        check(f"{s}: batched warm paths against the scipy loop warm (ratio)", r["warm_over_scipy_warm"], 50.0)
        check(f"{s}: helices against the reference solver [rad]", r["max_alpha_diff_reference"], 1e-8, above=False)
        check(
            f"{s}: warm and independent solves land alike [strain]", r["max_strain_diff_warm_cold"], 1e-8, above=False
        )
    ev = res["fit_evaluation"]
    check("fit evaluation: the plan's residuals against the present path's [-]", ev["max_residual_difference"], 0.0,
          above=False)  # fmt: skip
    check("fit evaluation: the compiled plan against the present path (speed-up)", ev["evaluation_speed_up"], 1.5)
    check("fit evaluation: a Jacobian's columns in the compiled plan's evaluations (at most)",
          ev["compiled_jacobian_over_evaluation"], 8.0, above=False)  # fmt: skip
    pr = res["paper_route"]
    check("paper route: the cached sampler and pruner give optuna's fit (1 = yes)", pr["same_fit"], 1.0)
    check("paper route: the cached sampler and pruner against optuna's (speed-up)", pr["speed_up"], 1.0)
    loop = res["closed_loop"]
    check("closed loop: batched against step by step (speed-up)", loop["speed_up"], 2.0)
    check("closed loop: batched trajectory against step by step [-]", loop["max_difference"], 1e-10, above=False)
    for key in ("fit_large", "fit_large_distinct", "fit_large_random"):
        check(f"{key}: every data row counted (rows counted / rows)", res[key]["rows_counted"] / res[key]["rows"], 1.0)
    cold = res["cold_start"]
    if cold:
        check("first command compiled the kernel and the second loaded it (1 = yes)",
              float(cold["first_compiled"] and not cold["second_compiled"]), 1.0)  # fmt: skip
    return rows
