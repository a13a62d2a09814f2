"""The ``tcpa`` command line: thin typer wrappers around the library's stages."""

from __future__ import annotations

import sys
import traceback

import numpy as np
from pathlib import Path
from typing import Optional

import typer

app = typer.Typer(no_args_is_help=True, add_completion=False,
                  help="Mechanics of twisted and coiled polymer actuators: fit, simulate, sweep.")

_state = {"verbose": False}

SetOpt = typer.Option(None, "--set", help="override a scene value: dotted.name=value (repeatable)")
OutOpt = typer.Option(None, "--out", "-o", help="result file (default runs/<stage>-<time>.h5)")
ForceOpt = typer.Option(False, "--force", help="replace an existing result file")
ParamsOpt = typer.Option(None, "--params", help="a fit result (.h5) whose fitted parameters apply")
PlotOpt = typer.Option(False, "--plot", help="also write the result's figures (PNG) next to it")


WorkersOpt = typer.Option(1, "--workers", help="local worker processes (1: this process, all cores)")
SchedulerOpt = typer.Option(None, "--scheduler", help="a Dask scheduler address, tcp://host:port (tcpa[dask])")
DaskWorkersOpt = typer.Option(None, "--dask-workers", help="start a Dask LocalCluster of N workers here (tcpa[dask])")


def _executor(workers: int, scheduler: Optional[str], dask_workers: Optional[int]):
    from tcpa.executors import make_executor

    try:
        return make_executor(workers, scheduler, dask_workers)
    except (ValueError, RuntimeError, OSError) as exc:
        _fail(exc)


@app.callback()
def _main(verbose: bool = typer.Option(False, "--verbose", "-v", help="show the full trace on errors")):
    _state["verbose"] = verbose


def _command(ctx: typer.Context) -> str:
    """The command line of this run (from argv when run as ``tcpa``, else rebuilt from the
    parsed options, e.g. when invoked in-process)."""
    import shlex

    name = Path(sys.argv[0]).name
    if name == "tcpa" or "tcpa_cli" in sys.argv[0]:
        return shlex.join(["tcpa", *sys.argv[1:]])
    parts = ["tcpa", ctx.info_name or ""]
    for k, v in ctx.params.items():
        if v is None or v is False or v == []:
            continue
        flag = "--" + k.rstrip("_").replace("_", "-")
        if v is True:
            parts.append(flag)
        elif isinstance(v, (list, tuple)):
            parts += [x for item in v for x in (flag, str(item))]
        else:
            parts += [flag, str(v)]
    return shlex.join(parts)


def _message(exc: BaseException) -> str:
    """One line ``<what>: <why>`` for an expected failure."""
    if isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}"
    elif isinstance(exc, KeyError):
        text = f"missing entry {exc.args[0]!r}" if exc.args else "missing entry"
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())  # one line, whatever the message held


def _fail(exc: BaseException) -> None:
    """Print an expected failure as ``error: <what>: <why>`` and exit 2 (``-v``: the trace too)."""
    if _state["verbose"]:
        traceback.print_exception(exc)
    typer.secho(f"error: {_message(exc)}", fg=typer.colors.RED, err=True)
    raise typer.Exit(2)


def _scene(path: Path, sets: Optional[list[str]]):
    import tcpa
    from tcpa.scene import parse_override

    overrides = dict(parse_override(s) for s in (sets or []))
    return tcpa.load_scene(path, overrides)


def _params(path: Optional[Path]):
    if path is None:
        return None
    from tcpa.results import fitted_params

    return fitted_params(path)


#: What a user's input or the file system can cause: turned into one line and exit 2. Scene,
#: data and result-file errors are ValueError subclasses; file-system (and HDF5 I/O) errors are
#: OSError; a missing optional extra is ImportError; a result missing an entry, KeyError.
EXPECTED = (ValueError, OSError, ImportError, KeyError)


def _run(fn):
    """The one place where every expected failure of a command becomes ``error: ...``."""
    try:
        return fn()
    except EXPECTED as exc:
        _fail(exc)


def _print_table(title: str, rows: list[dict]) -> None:
    from rich.console import Console
    from rich.table import Table

    if not rows:
        return
    t = Table(title=title)
    for k in rows[0]:
        t.add_column(str(k))
    from rich.markup import escape

    for r in rows:
        t.add_row(*(escape(_fmt(v)) for v in r.values()))
    Console().print(t)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, dict):
        return ", ".join(f"{k.split('.')[-1]}={_fmt(x)}" for k, x in v.items())
    if isinstance(v, list):
        return ",".join(map(str, v))
    return str(v)


def _summary(res) -> None:
    typer.echo(f"{res.stage}: {res.status} -> {res.path}")
    rows = [{"quantity": k, "value": v} for k, v in res.summary.items() if not isinstance(v, (list, dict))]
    _print_table(res.stage, rows)


def _range(text: Optional[str]):
    """'lo:hi:n' or a comma list."""
    if text is None:
        return None
    import numpy as np

    try:
        if ":" in text:
            lo, hi, n = text.split(":")
            lo, hi, n = float(lo), float(hi), int(n)
        else:
            return np.array([float(x) for x in text.split(",")])
    except ValueError:
        raise ValueError(f"{text!r}: expected lo:hi:n or a comma-separated list of numbers") from None
    if n < 1:
        raise ValueError(f"{text!r}: the count n of lo:hi:n must be at least 1")
    return np.linspace(lo, hi, n)


def _grid(text: Optional[str]):
    if text is None:
        return None
    try:
        lo, hi, n = text.split(":")
        return (float(lo), float(hi), int(n))
    except ValueError:
        raise ValueError(f"{text!r}: expected lo:hi:n (numbers, n a whole number)") from None


@app.command("fit-fiber")
def fit_fiber_cmd(ctx: typer.Context, scene: Path, data: Path = typer.Option(..., "--data", help="torsion-test CSV"),
                  plot: bool = PlotOpt, out: Optional[Path] = OutOpt, force: bool = ForceOpt, set_: Optional[list[str]] = SetOpt):
    """Fit the torsion table (C_tot, C_3, zeta_C, zeta_C3, tau_00) to a torsion test."""
    from tcpa.stages.fit_fiber import fit_fiber

    res = _run(lambda: fit_fiber(_scene(scene, set_), data, out, overwrite=force, command=_command(ctx)))
    _summary(res)
    _print_table("fitted parameters", [{"parameter": k, "value": v, "uncertainty": res.summary["uncertainty"][k]}
                                       for k, v in res.params.items()])
    typer.echo(f"rmse: {_fmt(res.rmse)}; fitted table: {res.summary['fitted_toml']}")
    _maybe_plot(res, plot)


@app.command("fit-coupling")
def fit_coupling_cmd(ctx: typer.Context, scene: Path, data: Path = typer.Option(..., "--data", help="tensile-test CSV"),
                     case: Optional[str] = typer.Option(None, "--case", help="A1 ... C2, or all"),
                     method: Optional[str] = typer.Option(None, "--method", help="paper | fast | compare"),
                     trials: Optional[int] = typer.Option(None, "--trials", help="optuna trials (paper route)"),
                     seed: Optional[int] = typer.Option(None, "--seed"),
                     storage: Optional[str] = typer.Option(None, "--storage", help="optuna storage: a journal file, sqlite:///f.db, postgresql+psycopg2://user@host/db, ...; processes on other machines with the same storage and study join the study"),
                     study: Optional[str] = typer.Option(None, "--study", help="study name prefix (default fit-coupling; the case is appended)"),
                     worker: Optional[int] = typer.Option(None, "--worker", help="index of this process among those sharing --storage (seeds its sampler)"),
                     workers: int = typer.Option(1, "--workers", help="local processes on one study"),
                     quiet: bool = typer.Option(False, "--quiet"),
                     plot: bool = PlotOpt, out: Optional[Path] = OutOpt, force: bool = ForceOpt, set_: Optional[list[str]] = SetOpt):
    """Fit tau_00 and the coupling constants to tensile data at both temperatures."""
    from tcpa.stages.fit_coupling import fit_coupling

    from tcpa.progress import Progress

    sc = _run(lambda: _scene(scene, set_))
    n_cases = 6 if (case or sc.fit.case) == "all" else 1
    uses_optuna = (method or sc.fit.method) in ("paper", "compare") and workers == 1
    with Progress((trials or sc.fit.trials) * n_cases, "paper protocol trials",
                  enabled=None if (uses_optuna and not quiet) else False) as bar:
        res = _run(lambda: fit_coupling(sc, data, out, case=case, method=method, trials=trials,
                                        seed=seed, storage=storage, workers=workers, overwrite=force,
                                        study=study, worker=worker,
                                        command=_command(ctx), progress=bar if uses_optuna else None))
    typer.echo(f"fit-coupling: best case {res.summary['best_case']}, rmse {res.rmse:.4g} {res.summary['unit']} -> {res.path}")
    _print_table("cases", [{k: r[k] for k in ("case", "method", "objective", "wall_time_s", "trials", "params", "at_bound", "status")}
                           for r in res.summary["table"]])
    _maybe_plot(res, plot)


@app.command("bootstrap")
def bootstrap_cmd(ctx: typer.Context, scene: Path, data: Path = typer.Option(..., "--data", help="tensile-test CSV"),
                  case: Optional[str] = typer.Option(None, "--case", help="A1 ... C2"),
                  resamples: int = typer.Option(100, "--resamples", help="bootstrap resamples (one fit each)"),
                  seed: Optional[int] = typer.Option(None, "--seed"),
                  workers: int = WorkersOpt, scheduler: Optional[str] = SchedulerOpt,
                  dask_workers: Optional[int] = DaskWorkersOpt,
                  quiet: bool = typer.Option(False, "--quiet"),
                  out: Optional[Path] = OutOpt, force: bool = ForceOpt, set_: Optional[list[str]] = SetOpt):
    """Uncertainty of the coupling fit: resample the data per temperature, fit each resample."""
    from tcpa.progress import Progress
    from tcpa.stages.bootstrap import bootstrap

    sc = _run(lambda: _scene(scene, set_))
    with _executor(workers, scheduler, dask_workers) as ex, \
            Progress(resamples, "bootstrap fits", enabled=None if not quiet else False) as bar:
        res = _run(lambda: bootstrap(sc, data, out, case=case, resamples=resamples, seed=seed, executor=ex,
                                     overwrite=force, command=_command(ctx), progress=bar))
    typer.echo(f"bootstrap: case {res.summary['case']}, {res.summary['converged']}/{res.summary['resamples']} "
               f"resamples converged, {res.summary['executor']} -> {res.path}")
    _print_table("parameters (SYNTHETIC data)" if "synthetic" in data.name.lower() else "parameters",
                 [{"parameter": n, **v} for n, v in res.summary["stats"].items()])


@app.command("simulate-dma")
def simulate_dma_cmd(ctx: typer.Context, scene: Path, params: Optional[Path] = ParamsOpt, plot: bool = PlotOpt, out: Optional[Path] = OutOpt,
                     force: bool = ForceOpt, set_: Optional[list[str]] = SetOpt):
    """Stress-strain at both temperatures, free stroke, blocked force, stiffness ratio."""
    from tcpa.stages.simulate import simulate_dma

    res = _run(lambda: simulate_dma(_scene(scene, set_), _params(params), out, overwrite=force,
                                    inputs={"params": params} if params else None, command=_command(ctx)))
    _summary(res)
    _maybe_plot(res, plot)


@app.command("simulate-isobaric")
def simulate_isobaric_cmd(ctx: typer.Context, scene: Path, params: Optional[Path] = ParamsOpt,
                          loads: Optional[str] = typer.Option(None, "--loads", help="loads [N]: lo:hi:n or a,b,c"),
                          twists: Optional[str] = typer.Option(None, "--twists", help="tau_00 values [rad/m]: lo:hi:n or a,b,c"),
                          plot: bool = PlotOpt, out: Optional[Path] = OutOpt, force: bool = ForceOpt, set_: Optional[list[str]] = SetOpt):
    """Strain at both temperatures, actuation strain and work per load; work against tau_00."""
    from tcpa.stages.simulate import simulate_isobaric

    res = _run(lambda: simulate_isobaric(_scene(scene, set_), _params(params), out, loads=_range(loads),
                                         twists=_range(twists), overwrite=force,
                                         inputs={"params": params} if params else None, command=_command(ctx)))
    _summary(res)
    _maybe_plot(res, plot)


@app.command("sweep")
def sweep_cmd(ctx: typer.Context, scene: Path, params: Optional[Path] = ParamsOpt,
              si: Optional[str] = typer.Option(None, "--si", help="spring index lo:hi:n"),
              pd: Optional[str] = typer.Option(None, "--pd", help="pitch ratio P/d lo:hi:n"),
              twist: Optional[str] = typer.Option(None, "--twist", help="tau_00 lo:hi:n [rad/m]"),
              loads: Optional[int] = typer.Option(None, "--loads", help="loads per geometry"),
              workers: int = WorkersOpt, scheduler: Optional[str] = SchedulerOpt,
              dask_workers: Optional[int] = DaskWorkersOpt,
              chunk: Optional[int] = typer.Option(None, "--chunk", help="geometries per chunk (default 250)"),
              resume: bool = typer.Option(False, "--resume", help="continue an interrupted sweep from <out>.partial.h5"),
              quiet: bool = typer.Option(False, "--quiet"),
              plot: bool = PlotOpt, out: Optional[Path] = OutOpt, force: bool = ForceOpt, set_: Optional[list[str]] = SetOpt):
    """The design study: maximum work over (SI, tau_00) and (P/d, SI), in chunks (local processes or Dask).

    Chunks stream into <out>.partial.h5; an interrupted sweep continues with --resume."""
    from tcpa.progress import Progress
    from tcpa.stages.sweep import SweepInterrupted, sweep

    sc = _run(lambda: _scene(scene, set_))
    try:
        with _executor(workers, scheduler, dask_workers) as ex, \
                Progress(0, "sweep chunks", enabled=None if not quiet else False) as bar:
            res = _run(lambda: sweep(sc, _params(params), out, spring_index=_grid(si), pitch_ratio=_grid(pd),
                                     twist=_grid(twist), loads=loads, overwrite=force, executor=ex, chunk=chunk,
                                     resume=resume, progress=bar,
                                     inputs={"params": params} if params else None, command=_command(ctx)))
    except SweepInterrupted as exc:
        typer.secho(str(exc), fg=typer.colors.YELLOW, err=True)
        raise typer.Exit(130)
    _summary(res)
    typer.echo(f"best (SI, tau_00): {_fmt(res.summary['best_si_twist'])}")
    typer.echo(f"best (P/d, SI): {_fmt(res.summary['best_pitch_si'])}")
    _maybe_plot(res, plot)


def _maybe_plot(res, plot: bool) -> None:
    if plot and res.path is not None:
        from tcpa.plots import plot_result

        for p in plot_result(res.path):
            typer.echo(f"figure: {p}")


@app.command("plot")
def plot_cmd(file: Path):
    """Write the figures of a result file (PNG, next to it)."""
    from tcpa.plots import plot_result

    for p in _run(lambda: plot_result(file)):
        typer.echo(f"figure: {p}")


@app.command("show")
def show_cmd(file: Path):
    """Print a result's provenance and a summary of its contents."""
    import h5py

    from tcpa.results import open_result

    with _run(lambda: open_result(file)) as f:
        typer.echo(f"{file}  ({f.attrs.get('kind', '?')}, schema {f.attrs.get('schema_version', '?')})")
        for k in ("tcpa_version", "git_commit", "git_dirty", "created_utc", "command", "seed", "wall_time_s",
                  "scene_sha256", "data_sha256"):
            if k in f.attrs:
                typer.echo(f"  {k}: {f.attrs[k]}")
        for k, v in f.attrs.items():
            if k.startswith("input_"):
                typer.echo(f"  {k}: {v}")
        typer.echo(f"  versions: {f.attrs.get('versions', '')}")
        typer.echo("contents:")

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                typer.echo(f"  {name}  {obj.shape}  [{obj.attrs.get('units', '')}]")
            elif len(obj.attrs):
                vals = ", ".join(f"{k}={_fmt(v) if isinstance(v, float) else v}" for k, v in obj.attrs.items())
                typer.echo(f"  {name}/  {vals[:300]}")
        f.visititems(visit)
        scalars = {k: v for k, v in f.attrs.items() if isinstance(v, (float, int)) and k not in ("seed", "schema_version", "wall_time_s")}
        if scalars:
            typer.echo("summary: " + ", ".join(f"{k}={_fmt(float(v))}" for k, v in scalars.items()))


@app.command("make-synthetic")
def make_synthetic_cmd(out: Path = typer.Option(Path("experiments"), "--out", help="folder for the files"),
                       force: bool = ForceOpt):
    """Write the SYNTHETIC example data of every stage (documented parameters and noise)."""
    from tcpa.synthetic import make_synthetic

    paths = _run(lambda: make_synthetic(out, overwrite=force))
    for p in paths:
        typer.echo(f"wrote {p}")


@app.command("reproduce")
def reproduce_cmd(full: bool = typer.Option(False, "--full", help="the paper's protocol (5000 trials, full grids)"),
                  out: Optional[Path] = typer.Option(None, "--out", help="run folder (default runs/reproduce-<time>)"),
                  force: bool = ForceOpt, quiet: bool = typer.Option(False, "--quiet")):
    """Run the stages end to end on the bundled data and evaluate the paper's claims."""
    from tcpa.reproduce import reproduce

    from tcpa.progress import Progress

    with Progress(12, "reproduce", enabled=None if not quiet else False) as bar:
        def step(msg):
            bar.advance(description=msg[:60])
            if not quiet and not bar.enabled:
                typer.echo(msg)
        res = _run(lambda: reproduce(out, full=full, overwrite=force, echo=step))
    typer.echo(f"report: {res['report']}")
    _print_table("claims of the paper (MODEL.md section 11)",
                 [{"reading": r["reading"], "claim": r["claim"], "computed": r["computed"], "reproduced": r["reproduced"]}
                  for r in res["claims"]])
    typer.echo(f"claims table: {res['claims_path']}")


@app.command("benchmark")
def benchmark_cmd(quick: bool = typer.Option(False, "--quick", help="small sizes: checks that it runs"),
                  paper_trials: Optional[int] = typer.Option(None, "--paper-trials",
                                                             help="also time the paper's optuna protocol with this many trials per case"),
                  scaling: bool = typer.Option(False, "--scaling", help="also time one against two local worker processes (and a Dask LocalCluster)"),
                  out: Path = typer.Option(Path("runs/benchmark"), "--out", help="folder for the result"),
                  force: bool = ForceOpt):
    """Solver throughput (batched, warm-started, vs a per-point scipy loop), sweep cost, fit cost."""
    from tcpa.reports import benchmark_report

    res, target = _run(lambda: benchmark_report(out, quick=quick, paper_trials=paper_trials, scaling=scaling,
                                                overwrite=force, command=_command_plain()))
    _print_table("equilibrium throughput (converged solves per second, one run)",
                 [{"scene": r["scene"], "points": r["points"], "warm/s": f"{r['warm_per_s']:.3g}",
                   "cold/s": f"{r['cold_per_s']:.3g}", "scipy warm/s": f"{r['scipy_warm_per_s']:.3g}",
                   "scipy cold/s": f"{r['scipy_cold_per_s']:.3g}", "weak loop/s": f"{r['scipy_weak_per_s']:.3g}",
                   "warm/scipy warm": f"{r['warm_over_scipy_warm']:.0f}",
                   "cold/scipy cold": f"{r['cold_over_scipy_cold']:.0f}", "iter warm": f"{r['mean_iterations_warm']:.2f}",
                   "iter cold": f"{r['mean_iterations_cold']:.2f}"} for r in res["throughput"]])
    _print_table("design sweep", [{"quantity": k, "value": v} for k, v in res["sweep"].items()])
    _print_table("actuation in time (10 s Joule step, one equilibrium per step)",
                 [{"quantity": k, "value": v} for k, v in res["actuation"].items()])
    _print_table("fits (SYNTHETIC DMA data, six cases)", res["fits"])
    _print_table("fit-coupling on a large SYNTHETIC tensile CSV (fast route, case B1, end to end)",
                 [{"quantity": k, "value": v} for k, v in res["fit_large"].items()])
    if res["scaling"]:
        _print_table("workers: wall time (s) and speed-up over one local process",
                     [r for r in res["scaling"] if "sweep_s" in r])
        _print_table("paper protocol on one study (SYNTHETIC DMA data, case B1): wall time (s)",
                     [r for r in res["scaling"] if "fit_s" in r])
    typer.echo(f"fast route total {res['fit_fast_total_s']:.2f} s; paper route total {res['fit_paper_total_s']:.2f} s")
    typer.echo(f"written: {target}, {target.with_suffix('.json')}")


@app.command("accuracy")
def accuracy_cmd(quick: bool = typer.Option(False, "--quick", help="small sizes: checks that it runs"),
                 out: Path = typer.Option(Path("runs/accuracy"), "--out", help="folder for the result"),
                 force: bool = ForceOpt):
    """What accuracy costs in time: solver tolerance, fit budget, sweep resolution."""
    from tcpa.reports import accuracy_report

    res, target = _run(lambda: accuracy_report(out, quick=quick, overwrite=force, command=_command_plain()))
    _print_table("solver tolerance", res["tolerance"])
    _print_table("fit budget (SYNTHETIC DMA data, case B2)", res["fit_budget"])
    _print_table("sweep resolution", res["sweep_resolution"])
    typer.echo(f"written: {target}, {res['png']}, accuracy-*.csv")


@app.command("cosserat-check")
def cosserat_check_cmd(scene: Path = typer.Argument(Path("configs/dma.toml")),
                       quick: bool = typer.Option(False, "--quick", help="few coils, few elements (CI)"),
                       elements_per_coil: int = typer.Option(32, "--elements-per-coil"),
                       shear_factor: float = typer.Option(10.0, "--shear-factor",
                                                          help="stretch/shear stiffness over the physical value"),
                       forces: str = typer.Option("0.1,0.25,0.5,0.75,1.0", "--forces", help="loads [N]"),
                       convergence: bool = typer.Option(True, "--convergence/--no-convergence",
                                                        help="also the runs at other resolutions and stiffnesses"),
                       workers: int = typer.Option(2, "--workers"),
                       out: Path = typer.Option(Path("runs/cosserat"), "--out", help="folder for the result"),
                       force: bool = ForceOpt):
    """Check both uniform-helix readings against a PyElastica Cosserat rod (needs tcpa[cosserat])."""
    from tcpa.reports import cosserat_report

    sc = _run(lambda: _scene(scene, None))
    res, target = _run(lambda: cosserat_report(sc, out, quick=quick, elements_per_coil=elements_per_coil,
                                               shear_factor=shear_factor, forces=forces, convergence=convergence,
                                               workers=workers, overwrite=force, command=_command_plain()))
    _print_table("Cosserat rod (PyElastica) against the uniform helix, case A0, tau_00 = 0, clamped",
                 [{k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()} for r in res["rows"]])
    typer.echo(f"written: {target}, {target.with_suffix('.csv')}")


@app.command("simulate-actuation")
def simulate_actuation_cmd(ctx: typer.Context, scene: Path, params: Optional[Path] = ParamsOpt,
                           control: Optional[str] = typer.Option(None, "--control", help="pid: close the loop"),
                           on: Optional[str] = typer.Option(None, "--on", help="controlled quantity: strain | force"),
                           target: Optional[float] = typer.Option(None, "--target", help="target strain [-] or force [N]"),
                           kp: float = typer.Option(20.0, "--kp", help="proportional gain [W per unit]"),
                           ki: float = typer.Option(2.0, "--ki", help="integral gain [W per unit s]"),
                           kd: float = typer.Option(0.0, "--kd", help="derivative gain [W s per unit]"),
                           feedforward: bool = typer.Option(True, "--feedforward/--no-feedforward", help="static-model feedforward"),
                           frequencies: Optional[str] = typer.Option(None, "--frequencies", help="sine sweep [Hz]: lo:hi:n or a,b,c (log spaced for lo:hi:n)"),
                           plot: bool = PlotOpt, out: Optional[Path] = OutOpt, force: bool = ForceOpt,
                           set_: Optional[list[str]] = SetOpt):
    """The muscle heated in time ([actuation]: Joule current/voltage/power, bath or temperature path),
    quasi-static equilibrium at every step; step-response metrics, sine sweep, optional PID control."""
    from tcpa.stages.actuation import simulate_actuation
    from tcpa.stages.common import apply_params

    def freqs():
        if frequencies is None:
            return None
        if ":" in frequencies:
            lo, hi, n = frequencies.split(":")
            return np.geomspace(float(lo), float(hi), int(n))
        return _range(frequencies)

    def go():
        sc = apply_params(_scene(scene, set_), _params(params))
        ctl = None
        if control is not None:
            if control != "pid":
                raise ValueError(f"--control {control!r}: only pid is offered")
            if target is None:
                raise ValueError("--control pid needs --target")
            ctl = dict(target=target, kp=kp, ki=ki, kd=kd, on=on, feedforward=feedforward)
        return simulate_actuation(sc, out, frequencies=freqs(), control_args=ctl, overwrite=force, command=_command(ctx))

    res = _run(go)
    _summary(res)
    _maybe_plot(res, plot)


@app.command("fit-thermal")
def fit_thermal_cmd(ctx: typer.Context, scene: Path, data: Path = typer.Option(..., "--data", help="step-response CSV: time_s, current_A|voltage_V|power_W, temperature_C and/or strain"),
                    out: Optional[Path] = OutOpt, force: bool = ForceOpt, set_: Optional[list[str]] = SetOpt):
    """Identify the heat capacity, h A (time constant), resistance coefficient and softening lag t_r."""
    from tcpa.stages.actuation import fit_thermal

    res = _run(lambda: fit_thermal(_scene(scene, set_), data, out, overwrite=force, command=_command(ctx)))
    typer.echo(f"fit-thermal: {res.status} -> {res.path}")
    _print_table("fitted thermal parameters" + (" (SYNTHETIC data)" if "synthetic" in data.name.lower() else ""),
                 [{"parameter": k, "value": v, "uncertainty (1 sigma)": res.summary["uncertainty"].get(k, float("nan"))}
                  for k, v in res.params.items()])


@app.command("design")
def design_cmd(ctx: typer.Context, scene: Path,
               stroke: Optional[float] = typer.Option(None, "--stroke", help="required actuation strain, contraction positive [-]"),
               load: Optional[float] = typer.Option(None, "--load", help="load the muscle lifts [N]"),
               max_temperature: Optional[float] = typer.Option(None, "--max-temperature", help="highest actuation temperature [C]"),
               si: Optional[str] = typer.Option(None, "--si", help="spring index lo:hi:n"),
               pd: Optional[str] = typer.Option(None, "--pd", help="pitch ratio P/d lo:hi:n"),
               twist: Optional[str] = typer.Option(None, "--twist", help="tau_00 scanned lo:hi:n [rad/m]"),
               muscle_length: Optional[float] = typer.Option(None, "--muscle-length", help="muscle length at rest [m]"),
               objective: Optional[str] = typer.Option(None, "--objective", help="work | stiffness | fiber_length | twist"),
               check: bool = typer.Option(False, "--check", help="re-simulate the recommended design with simulate-isobaric"),
               plot: bool = PlotOpt, out: Optional[Path] = OutOpt, force: bool = ForceOpt, set_: Optional[list[str]] = SetOpt):
    """Design a muscle for a task: the coil that gives a stroke at a load, its Pareto front, its recipe."""
    from tcpa.stages.design import check as check_design, design

    sc = _run(lambda: _scene(scene, set_))
    res = _run(lambda: design(sc, out, stroke=stroke, load=load, max_temperature=max_temperature, spring_index=_grid(si),
                              pitch_ratio=_grid(pd), twist=_grid(twist), muscle_length=muscle_length,
                              objective=objective, overwrite=force, command=_command(ctx)))
    s = res.summary
    if res.status != "ok":
        typer.secho(s["message"], fg=typer.colors.YELLOW)
        typer.echo(f"design: infeasible -> {res.path}")
        raise typer.Exit(1)
    typer.echo(f"design: {s['feasible_designs']} designs meet a stroke of {s['target_stroke']:.4g} at {s['load_N']:g} N "
               f"(heated to {s['max_temperature_C']:g} C); Pareto front {s['pareto_size']}; recommended by {s['objective']} "
               f"in {s['wall_time_s']:.2f} s -> {res.path}")
    if s["on_edge"]:
        typer.secho("the recommended design lies on the edge of the ranges (" + "; ".join(s["on_edge"]) +
                    "): widen them if the making allows", fg=typer.colors.YELLOW)
    _print_table("recommended design", [{"quantity": k, "value": v} for k, v in {**s["recommended"], **s["prediction"]}.items()])
    _print_table("recipe (SI units: m, turns)", [{"step": k, "value": v} for k, v in s["recipe"].items()])
    if check:
        c = _run(lambda: check_design(sc, res))
        typer.echo(f"check (simulate-isobaric): target stroke {c['target_stroke']:.5g}, simulated {c['simulated_stroke']:.5g}, "
                   f"design {c['design_stroke']:.5g}; work {c['simulated_work_J']:.4g} J simulated, {c['design_work_J']:.4g} J "
                   f"designed; {'meets the target' if c['meets'] else 'DOES NOT meet the target'} -> {c['path']}")
    _maybe_plot(res, plot)


@app.command("validate")
def validate_cmd(ctx: typer.Context,
                 dataset: Optional[list[str]] = typer.Option(None, "--dataset", help="a shipped dataset by name (repeatable; default all)"),
                 starts: int = typer.Option(32, "--starts", help="multistart points per fit (fast route)"),
                 seed: int = typer.Option(0, "--seed"),
                 plot: bool = PlotOpt, out: Optional[Path] = OutOpt, force: bool = ForceOpt,
                 quiet: bool = typer.Option(False, "--quiet")):
    """Fit every shipped REAL dataset under both readings and three mechanisms (microstructure,
    thermal untwist, both), with physical bounds; RMSE, at-bound flags, AIC/BIC, held-out RMSE."""
    from tcpa.stages.validate import table, validate

    res = _run(lambda: validate(out, datasets=dataset, starts=starts, seed=seed, overwrite=force,
                                command=_command(ctx), progress=None if quiet else typer.echo))
    _print_table("REAL data: best fit per reading and mechanism (RMSE and held-out RMSE in N)",
                 table(res.summary["rows"]))
    for name, v in res.summary["verdicts"].items():
        for reading, text in v.items():
            typer.echo(f"{name}, {reading} reading: {text}")
    typer.echo(f"validate: {res.status} -> {res.path}")
    _maybe_plot(res, plot)


@app.command("fuzz")
def fuzz_cmd(scenes: int = typer.Option(1000, "--scenes", help="generated scenes to check"),
             seed: int = typer.Option(0, "--seed", help="case i draws from the random stream (seed, i)"),
             out: Path = typer.Option(Path("runs/fuzz"), "--out", help="folder for fuzz.json"),
             quiet: bool = typer.Option(False, "--quiet")):
    """Check the solver over generated scenes: every converged point is an equilibrium by the
    independent equations of tcpa.reference; counts per status, violations, exceptions."""
    import json as _json

    from tcpa import scenegen
    from tcpa.progress import Progress

    with Progress(scenes, "scenes", enabled=None if not quiet else False) as bar:
        res = _run(lambda: scenegen.run(scenes, seed, progress=lambda i: bar.advance()))
    out.mkdir(parents=True, exist_ok=True)
    (out / "fuzz.json").write_text(_json.dumps(res, indent=1, default=float))
    _print_table(f"{scenes} generated scenes (seed {seed}): points per status",
                 [{"status": k, "points": v} for k, v in res["status_counts"].items()])
    typer.echo(f"refused scenes {res['refused_scenes']}; converged points failing the reference equations "
               f"{res['n_violating_points']}; exceptions {len(res['errors'])}; {res['seconds']:.1f} s "
               f"(slowest case {res['slowest_case_s']:.3f} s) -> {out / 'fuzz.json'}")
    if res["n_violating_points"] or res["errors"]:
        raise typer.Exit(1)


def _command_plain() -> str:
    import shlex

    return shlex.join(["tcpa", *sys.argv[1:]])


def main():  # pragma: no cover
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())

