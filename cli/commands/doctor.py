"""``tcpa doctor``: what this installation is and has."""

from __future__ import annotations

import typer

from ..app import app

#: Extras of the package and the module that shows each is installed.
EXTRAS = {
    "cosserat": "elastica",
    "dask": "distributed",
    "postgres": "psycopg2",
    "mysql": "pymysql",
    "xarray": "h5netcdf",
    "dev": "pytest",
}


@app.command("doctor")
def doctor_cmd(
    warm: bool = typer.Option(
        False, "--warm", help="compile the solver kernel now (the first stage then starts at once)"
    ),
):
    """Versions, the kernel cache (folder, size, whether the kernel is compiled), threads, the
    registered effects and loads, and which extras are installed; ``--warm`` compiles the
    kernel ahead (or loads it from the cache)."""
    import importlib.util
    import os
    import platform

    from tcpa import __version__
    from tcpa.effects.registry import EFFECTS
    from tcpa.io.cache import cache_dir, unsafe_reason
    from tcpa.results.files import versions
    from tcpa.solver.kernel.build import compiled, kernel_for, kernel_path
    from tcpa.thermal.loads import LOADS

    typer.echo(f"tcpa {__version__} on Python {platform.python_version()} ({platform.platform()})")
    typer.echo("versions: " + ", ".join(f"{k} {v}" for k, v in versions().items() if k != "python"))
    d = cache_dir()
    size = sum(p.stat().st_size for p in d.rglob("*") if p.is_file())
    typer.echo(f"kernel cache: {d} ({size / 1e6:.1f} MB; {unsafe_reason(d) or 'owned by you, writable by you only'})")
    path = kernel_path()
    if warm:
        import time

        t0 = time.perf_counter()
        was = compiled(path)
        kernel_for().compile()
        typer.echo(
            f"kernel: {'loaded from the cache' if was else 'compiled'} in {time.perf_counter() - t0:.1f} s (--warm)"
        )
    state = "compiled" if compiled(path) else "not compiled yet (the first solve, or doctor --warm, compiles it)"
    typer.echo(f"kernel: {path.name}: {state}")
    unchecked = "compiled plans where the effects' hooks trace (--warm checks one)"
    typer.echo(f"fit evaluation: {_fit_path() if warm else unchecked}")
    threads = os.environ.get("NUMBA_NUM_THREADS")
    typer.echo(
        f"threads: {threads or os.cpu_count()} kernel threads (NUMBA_NUM_THREADS={threads or 'unset'}), "
        f"{os.cpu_count()} CPUs"
    )
    typer.echo(f"effects: {', '.join(EFFECTS.names())}")
    typer.echo(f"loads: {', '.join(LOADS.names())}")
    for err in EFFECTS.entry_point_errors + LOADS.entry_point_errors:
        typer.echo(f"plugin not loaded: {err}")
    for extra, module in EXTRAS.items():
        typer.echo(f"extra {extra}: {'installed' if importlib.util.find_spec(module) else 'not installed'}")


def _fit_path() -> str:
    """Which path a fit on the bundled DMA scene (case B2, its SYNTHETIC record) evaluates on,
    and what finalizing its plan took."""
    import time

    from tcpa.fitting.objective import Objective
    from tcpa.io.data import read_tensile_csv
    from tcpa.io.paths import bundled_scene, experiments_dir
    from tcpa.scene import load_scene

    scene = load_scene(bundled_scene("dma.toml"))
    obj = Objective(scene, read_tensile_csv(experiments_dir() / "synthetic-dma-B2.csv", scene), "B2")
    t0 = time.perf_counter()
    path = obj.path
    return f"{path} (the DMA scene's case B2 fit; its plan finalized in {1e3 * (time.perf_counter() - t0):.1f} ms)"
