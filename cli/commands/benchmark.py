"""``tcpa benchmark``: solver throughput (batched, warm-started, vs a per-point scipy loop), sweep cost, fit cost."""

from __future__ import annotations

from pathlib import Path

import typer

from ..app import OverwriteOpt, app
from ..boundary import guarded, plain_command
from ..render import print_table


@app.command("benchmark")
def benchmark_cmd(
    quick: bool = typer.Option(False, "--quick", help="small sizes: checks that it runs"),
    paper_trials: int | None = typer.Option(
        None, "--paper-trials", help="also time the paper's optuna protocol with this many trials per case"
    ),
    scaling: bool = typer.Option(
        False, "--scaling", help="also time one against two local worker processes (and a Dask LocalCluster)"
    ),
    cold_start: bool = typer.Option(
        True, "--cold-start/--no-cold-start", help="time the first command on a machine (compiles the kernel, ~10 s)"
    ),
    out: Path = typer.Option(Path("runs/benchmark"), "--out", help="folder for the result"),
    overwrite: bool = OverwriteOpt,
    check: bool = typer.Option(False, "--check", help="exit 1 when a floor of the benchmark is not held (CI)"),
    commands: bool = typer.Option(
        False, "--commands", help="time whole commands instead (fresh interpreters: --help, stages, validate, ...)"
    ),
    against: Path | None = typer.Option(
        None, "--against", help="with --commands: a checkout of other code (an earlier commit), run interleaved"
    ),
    rounds: int = typer.Option(2, "--rounds", help="with --commands: runs of each command per tree"),
):
    """Solver throughput (batched, warm-started, vs a per-point scipy loop), sweep cost, fit cost;
    with --commands, the wall time of whole commands (this tree against --against)."""
    from tcpa.benchmark.reports import benchmark_report

    if commands:
        _commands(out, quick, against, rounds, overwrite)
        return

    res, target = guarded(
        lambda: benchmark_report(
            out,
            quick=quick,
            paper_trials=paper_trials,
            scaling=scaling,
            overwrite=overwrite,
            command=plain_command(),
            cold_start=cold_start,
        )
    )
    _print_report(res)
    print_table("the benchmark's floors (ratios in this run, and correctness)", res["floors"])
    typer.echo(f"written: {target}, {target.with_suffix('.json')}")
    failed = [r["check"] for r in res["floors"] if not r["ok"]]
    if failed:
        typer.secho(f"benchmark: {len(failed)} floor(s) not held: {'; '.join(failed)}", fg=typer.colors.RED, err=True)
        if check:
            raise typer.Exit(1)


def _commands(out: Path, quick: bool, against: Path | None, rounds: int, overwrite: bool) -> None:
    from tcpa.benchmark.reports import commands_report

    if rounds < 1:
        raise typer.BadParameter(f"--rounds {rounds}: need at least 1")
    rows, target = guarded(
        lambda: commands_report(
            out, quick=quick, against=against, rounds=rounds, overwrite=overwrite, command=plain_command()
        )
    )
    table = []
    for r in rows:
        row = {"command": r["command"], "this [s]": r["this_s"]}
        if against is not None:
            row.update({"other [s]": r["other_s"], "this/other": f"{r['this/other']:.2f}"})
        row["target [s]"] = "" if r["target_s"] != r["target_s"] else f"{r['target_s']:g}"
        row["note"] = r["note"]
        table.append(row)
    how = " (interleaved with --against)" if against else ""
    print_table(f"whole commands, wall time of each round in a fresh interpreter{how}", table)
    typer.echo(f"written: {target}, {target.with_suffix('.json')}")
    failed = [r["command"] for r in rows if "failed" in r["note"]]
    if failed:
        typer.secho(
            f"benchmark --commands: {len(failed)} command(s) failed: {', '.join(failed)}", fg=typer.colors.RED, err=True
        )
        raise typer.Exit(1)


def _quantities(title: str, values: dict) -> None:
    """A table of one benchmark's figures, a quantity a row."""
    print_table(title, [{"quantity": k, "value": v} for k, v in values.items()])


def _print_report(res: dict) -> None:
    """The benchmark's tables: throughput, sweep, actuation, closed loop, cold start, fits, scaling."""
    print_table(
        "equilibrium throughput (converged solves per second, one run)",
        [
            {
                "scene": r["scene"],
                "points": r["points"],
                "warm/s": f"{r['warm_per_s']:.3g}",
                "cold/s": f"{r['cold_per_s']:.3g}",
                "floor/s": f"{r['floor_per_s']:.3g}",
                "warm/floor": f"{r['warm_over_floor']:.2f}",
                "cold/floor": f"{r['cold_over_floor']:.2f}",
                "scipy warm/s": f"{r['scipy_warm_per_s']:.3g}",
                "scipy cold/s": f"{r['scipy_cold_per_s']:.3g}",
                "weak loop/s": f"{r['scipy_weak_per_s']:.3g}",
                "warm/scipy warm": f"{r['warm_over_scipy_warm']:.0f}",
                "cold/scipy cold": f"{r['cold_over_scipy_cold']:.0f}",
                "iter warm": f"{r['mean_iterations_warm']:.2f}",
                "dense warm/s": f"{r['dense_warm_per_s']:.3g}",
                "dense warm/floor": f"{r['dense_warm_over_floor']:.2f}",
                "iter dense": f"{r['mean_iterations_dense']:.3f}",
                "iter cold": f"{r['mean_iterations_cold']:.2f}",
            }
            for r in res["throughput"]
        ],
    )
    _quantities("design sweep", res["sweep"])
    _quantities("actuation in time (10 s Joule step, one equilibrium per step)", res["actuation"])
    _quantities("closed loop in time (PID on strain; batched against one equilibrium per step)", res["closed_loop"])
    _quantities(
        "one fit evaluation of the REAL monocoil's validate objective, and a Jacobian's columns (us)",
        res["fit_evaluation"],
    )
    _quantities(
        "the paper route's sampler and pruner, optuna's own and the cached ones (SYNTHETIC DMA data, case B2)",
        res["paper_route"],
    )
    if res["cold_start"]:
        _quantities(
            "first command on a machine (simulate-dma, empty kernel and numba caches; then cached)", res["cold_start"]
        )
    print_table("fits (SYNTHETIC DMA data, six cases)", res["fits"])
    for key, what in (
        ("fit_large", "forces read to 1e-4 N"),
        ("fit_large_distinct", "every force distinct"),
        ("fit_large_random", "random distinct forces"),
    ):
        _quantities(
            f"fit-coupling on a large SYNTHETIC tensile CSV, {what} (fast route, case B1, end to end)", res[key]
        )
    if res["scaling"]:
        print_table(
            "workers: wall time (s) and speed-up over one local process", [r for r in res["scaling"] if "sweep_s" in r]
        )
        print_table(
            "paper protocol on one study (SYNTHETIC DMA data, case B1): wall time (s)",
            [r for r in res["scaling"] if "fit_s" in r],
        )
    typer.echo(f"fast route total {res['fit_fast_total_s']:.2f} s; paper route total {res['fit_paper_total_s']:.2f} s")
