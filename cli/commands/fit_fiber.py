"""``tcpa fit-fiber``: fit the torsion table (C_tot, C_3, zeta_C, zeta_C3, tau_00) to a torsion test."""

from __future__ import annotations

from pathlib import Path

import typer

from ..common import (
    AllowPartialOpt,
    OutOpt,
    OverwriteOpt,
    PlotOpt,
    ReadingOptions,
    SetOpt,
    app,
    finish,
    fmt,
    guarded,
    maybe_plot,
    params_rows,
    print_table,
    reading_options,
    run_stage,
    save_tidy,
    scene_arg,
    summary,
)


@app.command("fit-fiber")
@reading_options
def fit_fiber_cmd(
    ctx: typer.Context,
    scene: Path,
    data: Path = typer.Option(..., "--data", help="the torsion test (a CSV or spreadsheet; see tcpa data inspect)"),
    plot: bool = PlotOpt,
    out: Path | None = OutOpt,
    overwrite: bool = OverwriteOpt,
    set_: list[str] | None = SetOpt,
    allow_partial: bool = AllowPartialOpt,
    reading: ReadingOptions = None,
):
    """Fit the torsion table (C_tot, C_3, zeta_C, zeta_C3, tau_00) to a torsion test."""
    from tcpa.stages.fit_fiber import fit_fiber

    sc = guarded(lambda: scene_arg(scene, set_, reading))
    res = run_stage(ctx, "fit-fiber", out, overwrite, lambda _path: fit_fiber(sc, data))
    guarded(lambda: save_tidy(res, [data], sc, reading))
    summary(res)
    rows = params_rows(res.params)
    for r in rows:
        r["1 sigma"] = res.summary.uncertainty[r["parameter"]]
    print_table("fitted parameters", rows)
    typer.echo(f"rmse: {fmt(res.rmse)}; fitted table: {res.sidecar_path('.toml')}")
    maybe_plot(res, plot)
    finish(res, allow_partial)
