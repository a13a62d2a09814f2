"""bootstrap: uncertainty of the fitted coupling parameters by resampling the data.

Each resample draws, within each temperature state, as many rows as the state has, with
replacement (a stratified bootstrap: both states stay represented), and fits it with the fast
route (:func:`tcpa.stages.fit_coupling.fit_fast`). The resamples are independent tasks on an
executor (:mod:`tcpa.executors`): this process, local processes or a Dask cluster. Resample
``i`` uses the random stream ``(seed, i)``, so the result does not depend on where it ran.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..data import TensileData
from ..results import Dataset, write_result
from .common import StageResult
from .fit_coupling import Objective, case_overrides, fit_fast, output_and_data


def resample_rows(data: TensileData, seed: int, i: int) -> np.ndarray:
    """Row indices of resample ``i``: per state, rows drawn with replacement (state order kept)."""
    rng = np.random.default_rng([seed, i])
    out = []
    for t in data.states():
        rows = np.flatnonzero(data.temperature == t)
        out.append(np.sort(rng.choice(rows, size=rows.size, replace=True)))
    return np.concatenate(out)


def bootstrap_task(scene_toml: str, data: TensileData, case: str, rows, seed: int, starts: int,
                   threads=None) -> dict:
    """Fit one resample (rows of ``data``) with the fast route; plain inputs for any executor."""
    import tomllib

    from ..executors import set_kernel_threads
    from ..scene import Scene

    set_kernel_threads(threads)
    scene = Scene.model_validate(tomllib.loads(scene_toml))
    rows = np.asarray(rows)
    sub = replace(data, temperature=data.temperature[rows], strain=data.strain[rows], force=data.force[rows])
    fit = fit_fast(Objective(scene, sub, case), seed=seed, starts=starts)
    return {"params": fit.params, "objective": fit.objective, "status": fit.status}


def bootstrap(scene, data_path: str | Path, out: str | Path | None = None, *, case: str | None = None,
              resamples: int = 100, seed: int | None = None, executor=None, overwrite: bool = False,
              command: str | None = None, progress=None) -> StageResult:
    """Bootstrap distribution of the fast-route fit of one case: per-parameter mean, standard
    deviation and 2.5 / 97.5 % percentiles, the full-data fit, and every resample's parameters."""
    from ..executors import in_process

    t0 = time.perf_counter()
    case = case or scene.fit.case
    if case == "all":
        raise ValueError("case = 'all': the bootstrap takes one case (A1 ... C2)")
    case_overrides(case)
    if int(resamples) < 2:
        raise ValueError(f"resamples = {resamples}: need at least 2")
    seed = scene.fit.seed if seed is None else int(seed)
    out, data = output_and_data(scene, data_path, out, overwrite, "bootstrap")
    full = fit_fast(Objective(scene, data, case), seed=seed, starts=scene.fit.starts)
    names = list(full.params)
    ex = executor or in_process()
    toml = scene.to_toml()
    if progress is not None:
        progress.set_total(int(resamples))
    futures = {ex.submit(bootstrap_task, toml, data, case, resample_rows(data, seed, i), seed, scene.fit.starts,
                         ex.task_threads): i for i in range(int(resamples))}
    P = np.full((int(resamples), len(names)), np.nan)
    obj = np.full(int(resamples), np.nan)
    ok = np.zeros(int(resamples), dtype=bool)
    for fut in ex.as_completed(futures):
        i = futures[fut]
        r = fut.result()
        P[i] = [r["params"][n] for n in names]
        obj[i] = r["objective"]
        ok[i] = r["status"] == "converged"
        if progress is not None:
            progress.advance()
    use = P[ok] if ok.sum() >= 2 else P
    stats = {n: {"full_data": full.params[n], "mean": float(np.mean(use[:, j])), "std": float(np.std(use[:, j], ddof=1)),
                 "p2_5": float(np.percentile(use[:, j], 2.5)), "p97_5": float(np.percentile(use[:, j], 97.5))}
             for j, n in enumerate(names)}
    content = {
        "parameter_names": Dataset(np.array(names, dtype=str), ""),
        "resample_params": Dataset(P, "scene units", {"dims": "resample, parameter"}),
        "resample_objective": Dataset(obj, "-" if data.measured == "strain" else "N^2"),
        "resample_converged": Dataset(ok, ""),
        "params": dict(full.params),
        "stats": {n.replace(".", "__"): v for n, v in stats.items()},
        "case": case, "resamples": int(resamples), "resamples_used": int(len(use)),
        "executor": ex.describe(), "full_data_objective": full.objective,
    }
    path = write_result(out, "bootstrap", content, scene=scene, inputs={"tensile": data_path}, seed=seed,
                        wall_time_s=time.perf_counter() - t0, overwrite=overwrite, command=command,
                        attrs={"best_case": case})
    return StageResult("bootstrap", "ok", path, dict(full.params),
                       summary={"case": case, "resamples": int(resamples), "converged": int(ok.sum()),
                                "executor": ex.describe(), "wall_time_s": time.perf_counter() - t0, "stats": stats})
