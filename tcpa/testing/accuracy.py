"""What accuracy costs in time: three measured curves, written as HDF5, CSV and a PNG.

1. Solver tolerance (1e-4 ... 1e-13): the largest strain error against the independent scipy
   reference (solved to 1e-14) on a subset of the points, mean iterations, and the time of a
   batched solve of all points.
2. Fit budget: the paper's optuna protocol (TPE + Hyperband) at increasing trial counts against
   the fast route, on the synthetic DMA data (case B2): objective reached and wall time.
3. Sweep resolution: the error of the maximum work against a fine reference, for the load grid
   (per geometry) and for the geometry grid (the design optimum), with the time of each.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path

import numpy as np

from tcpa.io.paths import configs_dir, experiments_dir
from tcpa.scene import load_scene
from tcpa.solver import equilibrium
from tcpa.testing.reference import reference_point

TOLERANCES = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13]


def tolerance_curve(points: int = 200_000, ref_points: int = 100) -> list[dict]:
    sc = load_scene(
        configs_dir() / "dma.toml",
        {"model.torsion": "C", "model.coupling": 2, "coupling.B_C2": 1e-8, "coupling.tau_i2": 20.0},
    )
    rng = np.random.default_rng(0)
    T = rng.uniform(25.0, 62.0, points)
    F = rng.uniform(0.0, 2.0, points)
    sub = rng.choice(points, ref_points, replace=False)
    ref = np.array([reference_point(sc, T[i], F[i], tol=1e-14)["alpha"] for i in sub])
    ref_strain = np.sin(ref) / np.sin(sc.rest_helix()[0]) - 1.0
    equilibrium(sc, T[:10], force=F[:10])
    rows = []
    for tol in TOLERANCES:
        t0 = time.perf_counter()
        r = equilibrium(sc, T, force=F, tol=tol)
        dt = time.perf_counter() - t0
        err = float(np.max(np.abs(r.strain[sub] - ref_strain)))
        rows.append(
            {
                "tolerance": tol,
                "max_strain_error": err,
                "mean_iterations": float(r.iterations.mean()),
                "converged_share": float(r.converged.mean()),
                "time_s": dt,
                "points": points,
            }
        )
    return rows


def fit_budget_curve(trials: list[int], case: str = "B2") -> list[dict]:
    from tcpa.fitting.fast import fit_fast
    from tcpa.fitting.objective import Objective
    from tcpa.fitting.optuna_study import fit_paper
    from tcpa.io.data import read_tensile_csv

    dma = load_scene(configs_dir() / "dma.toml")
    path = experiments_dir() / "synthetic-dma-B2.csv"
    data = read_tensile_csv(path, dma)
    rows = []
    f = fit_fast(Objective(dma, data, case), seed=0, starts=dma.fit.starts)
    rows.append(
        {"method": "fast", "trials": 0, "objective": f.objective, "time_s": f.wall_time_s, "evaluations": f.evaluations}
    )
    for n in trials:
        import optuna

        f = fit_paper(Objective(dma, data, case), optuna.storages.InMemoryStorage(), f"budget-{n}", 0, n, f"budget-{n}")
        rows.append(
            {
                "method": "paper",
                "trials": n,
                "objective": f.objective,
                "time_s": f.wall_time_s,
                "evaluations": f.evaluations,
            }
        )
    return rows


def sweep_resolution_curve(
    load_counts: list[int], geom_counts: list[int], fine_loads: int = 800, fine_geom: int = 100
) -> list[dict]:
    from tcpa.coils.work_maps import max_work_map

    dma = load_scene(configs_dir() / "dma.toml")
    SI = np.linspace(1.5, 8.0, 12)[:, None]
    TW = np.linspace(25.0, 200.0, 8)[None, :]
    ref = max_work_map(dma, SI, 1.1, TW, np.geomspace(2e-3, 2.0, fine_loads))["max_work"]
    rows = []
    for n in load_counts:
        t0 = time.perf_counter()
        w = max_work_map(dma, SI, 1.1, TW, np.geomspace(2e-3, 2.0, n))["max_work"]
        dt = time.perf_counter() - t0
        rows.append({"grid": "loads", "count": n, "max_rel_error": float(np.nanmax(np.abs(w / ref - 1))), "time_s": dt})
    loads = np.geomspace(2e-3, 2.0, 100)

    def optimum(k):
        si = np.linspace(1.5, 8.0, k)[:, None]
        pd = np.linspace(1.0, 2.0, k)[None, :]
        t0 = time.perf_counter()
        w = max_work_map(dma, si, pd, 50.0, loads)["max_work"]
        return float(np.nanmax(w)), time.perf_counter() - t0

    best, _ = optimum(fine_geom)
    for k in geom_counts:
        w, dt = optimum(k)
        rows.append({"grid": "geometry", "count": k, "max_rel_error": abs(w / best - 1), "time_s": dt})
    return rows


def plot(tol_rows, fit_rows, sweep_rows, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    t = np.array([r["time_s"] for r in tol_rows])
    e = np.array([max(r["max_strain_error"], 1e-17) for r in tol_rows])
    ax[0].semilogy(t, e, "o")
    for r, ti, ei in zip(tol_rows, t, e, strict=True):
        ax[0].annotate(
            f"{r['tolerance']:.0e} ({r['mean_iterations']:.2f} it)",
            (ti, ei),
            fontsize=7,
            xytext=(3, 3),
            textcoords="offset points",
        )
    ax[0].set(
        xlabel="batched solve time [s] (labels: tolerance, mean Newton iterations)",
        ylabel="max strain error vs scipy reference [-]",
        title=f"solver tolerance ({tol_rows[0]['points']} points)",
    )
    paper = [r for r in fit_rows if r["method"] == "paper"]
    fast = [r for r in fit_rows if r["method"] == "fast"]
    ax[1].loglog([r["time_s"] for r in paper], [r["objective"] for r in paper], "o-", label="paper: TPE + Hyperband")
    for r in paper:
        ax[1].annotate(
            str(r["trials"]), (r["time_s"], r["objective"]), fontsize=7, xytext=(3, 3), textcoords="offset points"
        )
    ax[1].loglog(
        [r["time_s"] for r in fast], [r["objective"] for r in fast], "s", ms=9, label="fast: multistart + least squares"
    )
    ax[1].set(
        xlabel="wall time [s]", ylabel="objective (sum of state MSE) [-]", title="fit budget, case B2 (SYNTHETIC data)"
    )
    ax[1].legend(fontsize=8)
    for g, mk in (("loads", "o-"), ("geometry", "s-")):
        rr = [r for r in sweep_rows if r["grid"] == g]
        ax[2].loglog([r["time_s"] for r in rr], [max(r["max_rel_error"], 1e-12) for r in rr], mk, label=f"{g} grid")
        for r in rr:
            ax[2].annotate(
                str(r["count"]),
                (r["time_s"], max(r["max_rel_error"], 1e-12)),
                fontsize=7,
                xytext=(3, 3),
                textcoords="offset points",
            )
    ax[2].set(xlabel="sweep time [s]", ylabel="relative error of maximum work [-]", title="sweep resolution")
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def run_accuracy(out_dir: str | Path, quick: bool = False) -> dict:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if quick:
        tol = tolerance_curve(points=5_000, ref_points=20)
        fit = fit_budget_curve([10, 30])
        sw = sweep_resolution_curve([10, 20], [5, 10], fine_loads=100, fine_geom=20)
    else:
        tol = tolerance_curve()
        fit = fit_budget_curve([100, 300, 1000, 3000, 5000])
        sw = sweep_resolution_curve([10, 20, 50, 100, 200, 400], [10, 20, 50], fine_loads=1600, fine_geom=100)
    for name, rows in (("tolerance", tol), ("fit_budget", fit), ("sweep_resolution", sw)):
        with open(out_dir / f"accuracy-{name}.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    png = plot(tol, fit, sw, out_dir / "accuracy.png")
    return {"tolerance": tol, "fit_budget": fit, "sweep_resolution": sw, "png": png, "out_dir": out_dir}
