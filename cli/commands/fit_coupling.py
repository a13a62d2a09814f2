"""``tcpa fit-coupling``: fit tau_00 and the coupling constants to tensile data at both temperatures."""

from __future__ import annotations

from pathlib import Path

import typer

from ..app import AllowPartialOpt, OutOpt, OverwriteOpt, PlotOpt, SetOpt, app
from ..boundary import finish, guarded, journal_beside, run_stage
from ..inputs import ReadingOptions, reading_options, save_tidy, scene_arg
from ..render import maybe_plot, params_rows, print_table, summary


@app.command("fit-coupling")
@reading_options
def fit_coupling_cmd(
    ctx: typer.Context,
    scene: Path,
    data: Path = typer.Option(..., "--data", help="tensile-test CSV"),
    case: str | None = typer.Option(None, "--case", help="A1 ... C2, or all"),
    method: str | None = typer.Option(None, "--method", help="paper | fast | compare"),
    trials: int | None = typer.Option(None, "--trials", help="optuna trials (paper route)"),
    seed: int | None = typer.Option(None, "--seed"),
    storage: str | None = typer.Option(
        None,
        "--storage",
        help="optuna storage: a journal file, sqlite:///f.db, postgresql+psycopg2://user@host/db, ...; "
        "processes on other machines with the same storage and study join the study",
    ),
    study: str | None = typer.Option(
        None, "--study", help="study name prefix (default fit-coupling; the case is appended)"
    ),
    worker: int | None = typer.Option(
        None, "--worker", help="index of this process among those sharing --storage (seeds its sampler)"
    ),
    workers: int = typer.Option(1, "--workers", help="local processes on one study"),
    case_workers: int = typer.Option(
        1, "--case-workers", help="local processes that run the cases' studies side by side (--case all)"
    ),
    quiet: bool = typer.Option(False, "--quiet"),
    plot: bool = PlotOpt,
    out: Path | None = OutOpt,
    overwrite: bool = OverwriteOpt,
    set_: list[str] | None = SetOpt,
    allow_partial: bool = AllowPartialOpt,
    reading: ReadingOptions = None,
):
    """Fit tau_00 and the coupling constants to tensile data at both temperatures."""
    from tcpa.parallel.progress import Progress
    from tcpa.stages.fit_coupling import fit_coupling

    sc = guarded(lambda: scene_arg(scene, set_, reading))
    n_cases = 6 if (case or sc.fit.case) == "all" else 1
    uses_study = (method or sc.fit.method) in ("paper", "compare")
    uses_optuna = uses_study and workers == 1 and case_workers == 1
    with Progress(
        (trials or sc.fit.trials) * n_cases,
        "paper protocol trials",
        enabled=None if (uses_optuna and not quiet) else False,
    ) as bar:
        res = run_stage(
            ctx,
            "fit-coupling",
            out,
            overwrite,
            lambda path: fit_coupling(
                sc,
                data,
                case=case,
                method=method,
                trials=trials,
                seed=seed,
                # The paper route's study: --storage, shared with other processes, or a journal
                # file beside the result (an interrupted fit resumes from it).
                storage=storage if storage is not None else (journal_beside(path) if uses_study else None),
                shared=storage is not None,
                workers=workers,
                case_workers=case_workers,
                study=study,
                worker=worker,
                progress=bar if uses_optuna else None,
            ),
        )
    guarded(lambda: save_tidy(res, [data], sc, reading))
    summary(res, table=False)
    _say_cases(res)
    maybe_plot(res, plot)
    finish(res, allow_partial)


def _say_cases(res) -> None:
    """The best case, every case's objective and the best case's parameters."""
    unit = res.summary.unit if res.summary.unit not in ("", "-") else "(strain)"
    typer.echo(f"best case {res.summary.best_case}, rmse {res.rmse:.4g} {unit}")
    print_table(
        "cases",
        [
            {
                "case": r["case"],
                "method": r["method"],
                "objective": r["objective"],
                "time [s]": r["wall_time_s"],
                "trials": r["trials"],
                "status": r["status"],
            }
            for r in res.summary.table
        ],
    )
    best = next(
        r
        for r in res.summary.table
        if r["case"] == res.summary.best_case
        and r["params"] == {k: v for k, v in res.params.items() if k in r["params"]}
    )
    print_table(
        f"fitted parameters of the best case ({res.summary.best_case}, {best['method']} route)",
        params_rows(best["params"], bounds={}, at_bound=best["at_bound"]) if best["params"] else [],
    )
