"""The solver's throughput: converged solves per second on load paths of the benchmark scenes,
warm-started and independent, against the per-point floor, the per-point scipy loop a user would
write (:mod:`tcpa.benchmark.baseline`) and the hand-written reference solver; timed in turn in
one run (:func:`~tcpa.benchmark.throughput.interleaved`), so the ratios hold on a shared machine."""

from __future__ import annotations

import time

import numpy as np

from tcpa.benchmark.floor import floor_evaluations
from tcpa.io.paths import configs_dir
from tcpa.physics.model import build_model
from tcpa.scene import load_scene
from tcpa.solver import equilibrium
from tcpa.testing.reference import reference_point

__all__ = ["SCENES", "interleaved", "solver_throughput"]

SCENES = {
    "C2 clamped": {
        "model.torsion": "C",
        "model.coupling": 2,
        "coupling.B_C1": 1e-5,
        "coupling.B_C2": 1e-8,
        "coupling.tau_i2": 20.0,
    },
    "B2 free": {
        "model.torsion": "B",
        "model.coupling": 2,
        "boundary.torsion": "free",
        "coupling.B_C1": 2e-4,
        "coupling.B_C2": 1e-8,
        "coupling.tau_i2": 20.0,
    },
}


def interleaved(fns: dict, repeat: int = 5) -> tuple[dict, dict]:
    """The best wall time of each of ``fns`` over ``repeat`` rounds that call them in turn (a
    drift of this shared machine's speed then touches them alike, so their ratios hold within a
    run), and the last output of each. A function that returns ``(seconds, output)`` times itself
    (the floor: its kernel call alone). Every output is dropped before each call but in the last
    round: with the previous output alive, every second call of a million points wrote into
    freshly mapped memory (50 and 66 ms in turn on the benchmark's grid)."""
    best, outs = {k: np.inf for k in fns}, {k: None for k in fns}
    for r in range(repeat):
        for k, fn in fns.items():
            outs = {m: (o if r == repeat - 1 and m != k else None) for m, o in outs.items()}
            t = time.perf_counter()
            out = fn()
            dt = time.perf_counter() - t
            if isinstance(out, tuple):
                dt, out = out
            best[k], outs[k] = min(best[k], dt), out
    return best, outs


def _kernel_times(sc, T, F) -> tuple:
    """(warm, independent, floor) best wall times [s] on the grid T x F (:func:`_interleaved`,
    compiled outside the timing) and the warm and independent results."""
    equilibrium(sc, T[:2], force=F, path_axis=1)
    equilibrium(sc, T[:2], force=F)
    floor_evaluations(sc, T[:2], force=F)
    t, o = interleaved(
        {
            "warm": lambda: equilibrium(sc, T, force=F, path_axis=1),
            "cold": lambda: equilibrium(sc, T, force=F),
            "floor": lambda: floor_evaluations(sc, T, force=F),
        }
    )
    return t["warm"], t["cold"], t["floor"], o["warm"], o["cold"]


def solver_throughput(paths: int, steps: int, ref_points: int) -> list[dict]:
    """Converged solves per second on ``paths`` x ``steps`` points of each scene of SCENES
    (temperatures 25-62 C by path, forces 0-2 N along each path), end to end through
    :func:`~tcpa.solver.api.equilibrium`: warm-started along the paths, and every point independent
    (from rest). Against them, like for like, the strong per-point scipy loop of
    :mod:`tcpa.benchmark.baseline` (analytic Jacobian, model built once) warm-started along whole paths and
    cold, each on about ``ref_points`` of the same points; and the weak loop
    (:func:`tcpa.testing.reference.reference_point`: numerical Jacobian, model built per call,
    cold) as a labelled row, and the independent check of the helices."""
    from tcpa.benchmark.baseline import ScipyLoop

    dma = load_scene(configs_dir() / "dma.toml")
    rows = []
    for name, over in SCENES.items():
        sc = dma.with_values(over)
        T = np.linspace(25.0, 62.0, paths)[:, None]
        F = np.linspace(0.0, 2.0, steps)[None, :]
        t_warm, t_cold, t_floor, warm, cold = _kernel_times(sc, T, F)
        Tf, Ff = (a.ravel() for a in np.broadcast_arrays(T, F))
        # The strong loop: whole paths warm-started, and random points cold (same points).
        loop = ScipyLoop(build_model(sc))
        n_paths = max(1, min(paths, ref_points // steps))
        pick = np.linspace(0, paths - 1, n_paths).astype(int)
        wi = (pick[:, None] * steps + np.arange(steps)[None, :]).ravel()
        rng = np.random.default_rng(0)
        ci = np.sort(rng.choice(paths * steps, size=min(ref_points, paths * steps), replace=False))
        t0 = time.perf_counter()
        a_w, ok_w = loop.run(loop.params(Tf[wi], Ff[wi]), steps, warm=True)
        t_loop_warm = time.perf_counter() - t0
        t0 = time.perf_counter()
        a_c, ok_c = loop.run(loop.params(Tf[ci], Ff[ci]), 1, warm=False)
        t_loop_cold = time.perf_counter() - t0
        # The weak loop: reference_point per point from rest. Its equations are written by hand,
        # apart from the effects' energies (tcpa.testing.reference): the independent check of the
        # kernel's helices (the strong loop shares the kernel's generated derivatives).
        weak = ci[: max(1, ci.size // 4)]
        t0 = time.perf_counter()
        refs = [reference_point(sc, float(Tf[i]), float(Ff[i])) for i in weak]
        t_weak = time.perf_counter() - t0
        ok_weak = sum(r["success"] for r in refs)
        a_ref = np.array([r["alpha"] if r["success"] else np.nan for r in refs])
        n = paths * steps
        rate_warm = int(warm.converged.sum()) / t_warm
        rate_cold = int(cold.converged.sum()) / t_cold
        rate_floor = n / t_floor
        rate_lw = int(ok_w.sum()) / t_loop_warm
        rate_lc = int(ok_c.sum()) / t_loop_cold
        rate_weak = ok_weak / t_weak
        rows.append(
            {
                "scene": name,
                "points": n,
                "converged_warm": int(warm.converged.sum()),
                "converged_cold": int(cold.converged.sum()),
                "warm_per_s": rate_warm,
                "cold_per_s": rate_cold,
                "floor_per_s": rate_floor,
                "warm_over_floor": rate_warm / rate_floor,
                "cold_over_floor": rate_cold / rate_floor,
                "scipy_warm_per_s": rate_lw,
                "scipy_cold_per_s": rate_lc,
                "scipy_weak_per_s": rate_weak,
                "warm_over_scipy_warm": rate_warm / rate_lw,
                "cold_over_scipy_cold": rate_cold / rate_lc,
                "warm_over_scipy_weak": rate_warm / rate_weak,
                "scipy_points_warm": int(wi.size),
                "scipy_points_cold": int(ci.size),
                "scipy_points_weak": int(weak.size),
                "mean_iterations_warm": float(warm.iterations.mean()),
                **_dense_rates(sc, n),
                "mean_iterations_cold": float(cold.iterations.mean()),
                "max_alpha_diff_scipy_warm": float(np.nanmax(np.abs(a_w - warm.alpha.ravel()[wi]))),
                "max_alpha_diff_scipy_cold": float(np.nanmax(np.abs(a_c - cold.alpha.ravel()[ci]))),
                "max_alpha_diff_reference": float(np.nanmax(np.abs(a_ref - cold.alpha.ravel()[weak]))),
                "max_strain_diff_warm_cold": float(np.nanmax(np.abs(warm.strain - cold.strain))),
            }
        )
    return rows


def _dense_rates(sc, n: int) -> dict:
    """Warm-path solves per second on two dense paths of ``n`` points in all (a tensile test's
    rows: 25 and 62 C, forces 0-2 N), against the floor on the same points."""
    Td, Fd = np.array([25.0, 62.0])[:, None], np.linspace(0.0, 2.0, n // 2)[None, :]
    t, o = interleaved(
        {
            "dense": lambda: equilibrium(sc, Td, force=Fd, path_axis=1),
            "floor": lambda: floor_evaluations(sc, Td, force=Fd),
        }
    )
    t_dense, t_floor, dense = t["dense"], t["floor"], o["dense"]
    rate, floor = int(dense.converged.sum()) / t_dense, dense.status.size / t_floor
    return {
        "dense_points": int(dense.status.size),
        "dense_warm_per_s": rate,
        "dense_floor_per_s": floor,
        "dense_warm_over_floor": rate / floor,
        "mean_iterations_dense": float(dense.iterations.mean()),
    }
