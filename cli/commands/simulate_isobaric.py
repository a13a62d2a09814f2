"""``tcpa simulate-isobaric``: strain at both temperatures, actuation strain and work per load; work against tau_00."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..common import (
    result_path,
    OverwriteOpt,
    OutOpt,
    ParamsOpt,
    PlotOpt,
    SetOpt,
    app,
    command_line,
    guarded,
    maybe_plot,
    params_arg,
    parse_range,
    scene_arg,
    summary,
)


@app.command("simulate-isobaric")
def simulate_isobaric_cmd(
    ctx: typer.Context,
    scene: Path,
    params: Optional[Path] = ParamsOpt,
    loads: Optional[str] = typer.Option(None, "--loads", help="loads [N]: lo:hi:n (linear), lo:hi:n:log or a,b,c"),
    twists: Optional[str] = typer.Option(
        None, "--twists", help="tau_00 values [rad/m]: lo:hi:n (linear), lo:hi:n:log or a,b,c"
    ),
    plot: bool = PlotOpt,
    out: Optional[Path] = OutOpt,
    overwrite: bool = OverwriteOpt,
    set_: Optional[list[str]] = SetOpt,
):
    """Strain at both temperatures, actuation strain and work per load; work against tau_00."""
    from tcpa.stages.simulate import simulate_isobaric

    res = guarded(
        lambda: simulate_isobaric(
            scene_arg(scene, set_),
            params_arg(params),
            result_path(out, "simulate-isobaric"),
            loads=parse_range(loads),
            twists=parse_range(twists),
            overwrite=overwrite,
            inputs={"params": params} if params else None,
            command=command_line(ctx),
        )
    )
    summary(res)
    maybe_plot(res, plot)
