"""sweep: the paper's design study (MODEL.md section 10).

For each geometry of a grid, scan loads, take the load of maximum work per fibre length
``w = R (sin alpha_cold - sin alpha_hot)`` [J/m], and report it with the load and the
actuation strain (stroke) at that maximum, and the stored energy per fibre length of the
unloaded rest state. Two maps: (SI, tau_00) at a fixed pitch ratio, and (P/d, SI) at a fixed
tau_00. A geometry whose every load fails is recorded with its status.

The grid runs in chunks through an executor (this process, local worker processes or a Dask
cluster, :mod:`tcpa.executors`) and streams into a partial file, so an interrupted sweep
resumes where it stopped.
"""

from __future__ import annotations

import math
import resource
import time
from pathlib import Path

import numpy as np

from ..results import Dataset, write_result
from ..solver import Status
from .common import StageResult, apply_params, output_path
from .simulate import isobaric_work, stored_energy


def helix_of_design(spring_index, pitch_ratio, d: float):
    """(alpha_0 [rad], l_0 [m]) from SI = D/d and P/d (MODEL.md section 1)."""
    a = np.asarray(spring_index) * d / 2.0
    b = np.asarray(pitch_ratio) * d / (2.0 * math.pi)
    return np.arctan2(b, a), np.hypot(a, b)


def max_work_map(scene, spring_index, pitch_ratio, tau_00, loads):
    """Maximum work over ``loads`` at each geometry (arrays broadcast to one grid shape)."""
    d = scene.material.fiber_diameter
    SI, PD, TW = np.broadcast_arrays(np.asarray(spring_index, float), np.asarray(pitch_ratio, float),
                                     np.asarray(tau_00, float))
    a0, l0 = helix_of_design(SI, PD, d)
    res = isobaric_work(scene, loads, tau_00=TW, alpha_0=a0, l_0=l0)
    w = res["work_per_length"]
    valid = np.isfinite(w)
    wq = np.where(valid, w, -np.inf)
    i = np.argmax(wq, axis=-1)
    take = lambda arr: np.take_along_axis(arr, i[..., None], axis=-1)[..., 0]  # noqa: E731
    any_ok = valid.any(axis=-1)
    wmax = np.where(any_ok, take(wq), np.nan)
    load = np.where(any_ok, np.asarray(loads)[i], np.nan)
    stroke = np.where(any_ok, take(res["actuation_strain"]), np.nan)
    stable = np.where(any_ok, take(res["stable"]), False)
    # A geometry with no valid load keeps the status of its first failed point.
    first_bad = np.argmax(res["status"] != Status.CONVERGED, axis=-1)
    status = np.where(any_ok, Status.CONVERGED,
                      np.take_along_axis(res["status"], first_bad[..., None], axis=-1)[..., 0]).astype(np.int8)
    failed = np.sum(~valid, axis=-1).astype(np.int32)
    energy = stored_energy(scene, tau_00=TW, alpha_0=a0, l_0=l0)
    return {"max_work": wmax, "load_at_max": load, "stroke_at_max": stroke, "stable_at_max": stable,
            "status": status, "stored_energy": energy, "failed_loads": failed, "failed_points": int(failed.sum()),
            "equilibria": int(w.size * 2)}


def _grid(spec, name: str = "grid"):
    """(low, high, count) as the grid's points; a grid without points is refused, named."""
    try:
        lo, hi, n = spec
        lo, hi = float(lo), float(hi)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {spec!r}: expected (low, high, count)") from None
    if int(n) != n or n < 1:
        raise ValueError(f"{name} = {tuple(spec)!r}: the count must be a whole number >= 1 (a grid with no points)")
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise ValueError(f"{name} = {tuple(spec)!r}: the range must be finite")
    return np.linspace(lo, hi, int(n))


#: Per-geometry fields of a map: (name, units, dtype, fill value of a chunk not yet computed).
FIELDS = (("max_work", "J/m", "f8", np.nan), ("load_at_max", "N", "f8", np.nan),
          ("stroke_at_max", "-", "f8", np.nan), ("stable_at_max", "", "?", False),
          ("status", "", "i1", -1), ("stored_energy", "J/m", "f8", np.nan), ("failed_loads", "", "i4", -1))
MAPS = {"si_twist": "spring_index, tau_00", "pitch_si": "pitch_ratio, spring_index"}
#: Geometries per chunk (each chunk: this many geometries x loads x two temperatures).
DEFAULT_CHUNK = 250


def sweep_chunk(scene_toml: str, spring_index, pitch_ratio, tau_00, loads, threads=None) -> dict:
    """One chunk of a design map (flat geometry arrays): the per-geometry fields of FIELDS.

    A plain function of plain inputs, so that any executor (a local process, a Dask worker on
    another machine) can run it."""
    import tomllib

    from ..executors import set_kernel_threads
    from ..scene import Scene

    set_kernel_threads(threads)
    scene = Scene.model_validate(tomllib.loads(scene_toml))
    m = max_work_map(scene, spring_index, pitch_ratio, tau_00, loads)
    return {name: np.asarray(m[name]) for name, *_ in FIELDS}


class SweepInterrupted(KeyboardInterrupt):
    """The sweep was interrupted; the chunks it finished are kept in the partial file."""


def partial_path(out: Path) -> Path:
    """Where an unfinished sweep streams its chunks (``<out>.partial.h5``)."""
    return out.with_name(out.stem + ".partial.h5")


def _fingerprint(sc, grids, R, chunk) -> str:
    import hashlib

    h = hashlib.sha256(sc.sha256().encode())
    for a in (*grids, R):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    h.update(str(chunk).encode())
    return h.hexdigest()


def _open_partial(path: Path, fp: str, shapes: dict, chunks: list, resume: bool, overwrite: bool):
    """The partial file, created with every dataset allocated (chunk writes then change no
    metadata, so a run killed mid-write leaves a readable file), or reopened to resume."""
    import h5py

    if path.exists():
        if not resume and not overwrite:
            raise FileExistsError(f"{path}: an unfinished sweep (from an interrupted run) is here; pass "
                                  "--resume to continue it or --force to start over")
        if resume:
            try:
                f = h5py.File(path, "r+")
            except OSError as exc:
                raise ValueError(f"{path}: the partial sweep cannot be read ({exc}); delete it or pass "
                                 "--force to start over") from None
            old = f.attrs.get("fingerprint", "")
            if old != fp:
                f.close()
                raise ValueError(f"{path}: the partial sweep was made for another scene, grid, load set or "
                                 "chunk size; rerun with the same ones, or --force to start over")
            return f
        path.unlink()
    path.parent.mkdir(parents=True, exist_ok=True)
    f = h5py.File(path, "w")
    f.attrs["fingerprint"] = fp
    for mp_name, shape in shapes.items():
        g = f.create_group(mp_name)
        n = int(np.prod(shape))
        for name, _units, dt, fill in FIELDS:
            g.create_dataset(name, data=np.full(n, fill, dtype=dt))
    f.create_dataset("chunk_done", data=np.zeros(len(chunks), dtype=bool))
    f.flush()
    return f


def sweep(scene, params: dict | None = None, out: str | Path | None = None, *, spring_index=None,
          pitch_ratio=None, twist=None, loads: int | None = None, max_force: float | None = None,
          overwrite=False, command: str | None = None, inputs=None, executor=None,
          chunk: int | None = None, resume: bool = False, progress=None) -> StageResult:
    """Both design maps; grids from ``[sweep]`` unless given as (low, high, count).

    The geometry grid runs in chunks of ``chunk`` geometries through ``executor``
    (:mod:`tcpa.executors`; default: this process). Chunks stream into ``<out>.partial.h5`` as
    they finish, so an interrupted sweep keeps them and ``resume=True`` computes only the rest;
    the result file is written (atomically) once every chunk is in, and the partial file removed.
    The numbers do not depend on the executor or the chunking.
    """
    from ..executors import in_process

    t0 = time.perf_counter()
    sc = apply_params(scene, params)
    sw = sc.sweep
    SI = _grid(sw.spring_index if spring_index is None else spring_index, "spring_index (--si)")
    PD = _grid(sw.pitch_ratio if pitch_ratio is None else pitch_ratio, "pitch_ratio (--pd)")
    TW = _grid(sw.twist if twist is None else twist, "twist (--twist)")
    # Geometric load spacing: the load of maximum work falls from ~1 N to ~0.1 N across the
    # spring-index range, and a linear grid resolves the small loads poorly.
    fmax = sw.max_force if max_force is None else float(max_force)
    if not (np.isfinite(fmax) and fmax > 0):
        raise ValueError(f"max_force = {fmax!r}: the largest load must be a positive number [N]")
    n_loads = sw.loads if loads is None else loads
    if int(n_loads) != n_loads or n_loads < 2:
        raise ValueError(f"loads (--loads) = {n_loads!r}: need a whole number >= 2 of loads per geometry")
    R = np.geomspace(fmax * 1e-3, fmax, int(n_loads))
    chunk = DEFAULT_CHUNK if chunk is None else chunk
    if int(chunk) != chunk or chunk < 1:
        raise ValueError(f"chunk (--chunk) = {chunk!r}: need a whole number >= 1 of geometries per chunk")
    chunk = int(chunk)
    out = output_path(out, overwrite, "sweep")
    geo = {"si_twist": np.broadcast_arrays(SI[:, None], np.float64(sw.pitch_ratio_fixed), TW[None, :]),
           "pitch_si": np.broadcast_arrays(SI[None, :], PD[:, None], np.float64(sw.twist_fixed))}
    shapes = {k: v[0].shape for k, v in geo.items()}
    flat = {k: [a.ravel() for a in v] for k, v in geo.items()}
    chunks = [(k, lo, min(lo + chunk, v[0].size)) for k, v in geo.items() for lo in range(0, v[0].size, chunk)]
    part = partial_path(out)
    f = _open_partial(part, _fingerprint(sc, (SI, PD, TW), R, chunk), shapes, chunks, resume, overwrite)
    ex = executor or in_process()
    toml = sc.to_toml()
    ts = time.perf_counter()
    try:
        done = f["chunk_done"][()]
        resumed = int(done.sum())
        todo = [i for i in range(len(chunks)) if not done[i]]
        if progress is not None:
            progress.set_total(len(todo))
        futures = {}
        for i in todo:
            k, lo, hi = chunks[i]
            si, pd, tw = (a[lo:hi] for a in flat[k])
            futures[ex.submit(sweep_chunk, toml, si, pd, tw, R, ex.task_threads)] = i
        for fut in ex.as_completed(futures):
            i = futures[fut]
            k, lo, hi = chunks[i]
            res = fut.result()
            for name, *_ in FIELDS:
                f[k][name][lo:hi] = res[name]
            f["chunk_done"][i] = True  # after the data: a chunk counts only once it is all there
            f.flush()
            if progress is not None:
                progress.advance()
        solver_time = time.perf_counter() - ts
        maps = {k: {name: f[k][name][()].reshape(shapes[k]) for name, *_ in FIELDS} for k in geo}
    except KeyboardInterrupt:
        n_done = int(f["chunk_done"][()].sum())
        raise SweepInterrupted(f"sweep interrupted: {n_done} of {len(chunks)} chunks are kept in {part}; "
                               "rerun the same command with --resume to compute the rest") from None
    finally:
        f.close()
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    m1, m2 = maps["si_twist"], maps["pitch_si"]
    n_eq = 2 * R.size * sum(int(np.prod(s)) for s in shapes.values())
    failed = int(sum(int(m["failed_loads"].sum()) for m in maps.values()))
    units = {name: u for name, u, *_ in FIELDS}
    content = {
        "spring_index": Dataset(SI, "-"), "pitch_ratio": Dataset(PD, "-"), "tau_00": Dataset(TW, "rad/m"),
        "load": Dataset(R, "N"),
        **{k: {name: Dataset(v, units[name], {"dims": MAPS[k]}) for name, v in maps[k].items()} for k in maps},
        "pitch_ratio_fixed": sw.pitch_ratio_fixed, "twist_fixed": sw.twist_fixed,
        "solver_time_s": solver_time, "peak_rss_MB": peak_mb,
        "equilibria": n_eq, "failed_points": failed,
        "executor": ex.describe(), "chunks": len(chunks), "chunk_geometries": chunk,
        "chunks_resumed": resumed,
    }
    path = write_result(out, "sweep", content, scene=sc, inputs=inputs, wall_time_s=time.perf_counter() - t0,
                        overwrite=overwrite, command=command)
    part.unlink(missing_ok=True)
    summary = {"equilibria": n_eq, "failed_points": failed, "solver_time_s": solver_time, "peak_rss_MB": peak_mb,
               "executor": ex.describe(), "chunks": len(chunks), "chunks_resumed": resumed,
               "geometries_without_result": int(np.sum(np.isnan(m1["max_work"])) + np.sum(np.isnan(m2["max_work"]))),
               "best_si_twist": _argmax_info(m1["max_work"], SI, TW, "spring_index", "tau_00"),
               "best_pitch_si": _argmax_info(m2["max_work"], PD, SI, "pitch_ratio", "spring_index")}
    return StageResult("sweep", "ok", path, dict(params or {}), summary=summary,
                       details={"si_twist": m1, "pitch_si": m2, "SI": SI, "PD": PD, "TW": TW})


def _argmax_info(w, ax0, ax1, n0, n1):
    if not np.isfinite(w).any():
        return {}
    i, j = np.unravel_index(np.nanargmax(w), w.shape)
    return {n0: float(ax0[i]), n1: float(ax1[j]), "max_work_J_per_m": float(w[i, j])}
