"""Resamples of a tensile dataset and the fit of one resample (the bootstrap's tasks).

Each resample draws, within each temperature state, as many rows as the state has, with
replacement (a stratified bootstrap: both states stay represented). Resample ``i`` uses the
random stream ``(seed, i)``, so the result does not depend on where it ran; a task takes plain
inputs, so any executor (a local process, a Dask worker) can run it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from tcpa.fitting.fast import fit_fast
from tcpa.fitting.objective import Objective
from tcpa.io.data import TensileData
from tcpa.parallel.executors import set_kernel_threads
from tcpa.scene import scene_from_toml


def resample_rows(data: TensileData, seed: int, i: int) -> np.ndarray:
    """Row indices of resample ``i``: per state, rows drawn with replacement (state order kept)."""
    rng = np.random.default_rng([seed, i])
    out = []
    for t in data.states():
        rows = np.flatnonzero(data.temperature == t)
        out.append(np.sort(rng.choice(rows, size=rows.size, replace=True)))
    return np.concatenate(out)


def bootstrap_task(scene_toml: str, data: TensileData, case: str, rows, seed: int, starts: int, threads=None) -> dict:
    """Fit one resample (rows of ``data``) with the fast route; plain inputs for any executor."""
    set_kernel_threads(threads)
    scene = scene_from_toml(scene_toml)
    rows = np.asarray(rows)
    sub = replace(data, temperature=data.temperature[rows], strain=data.strain[rows], force=data.force[rows])
    fit = fit_fast(Objective(scene, sub, case), seed=seed, starts=starts)
    return {"params": fit.params, "objective": fit.objective, "status": fit.status}
