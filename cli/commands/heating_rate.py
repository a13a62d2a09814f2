"""``tcpa heating-rate``: two softening tables fitted at different heating rates, with one
equilibrium slope and one lag of the amorphous modulus."""

from __future__ import annotations

from pathlib import Path

import typer

from ..app import OutOpt, OverwriteOpt, app
from ..boundary import guarded, run_stage
from ..inputs import scene_arg
from ..render import print_table, summary


@app.command("heating-rate")
def heating_rate_cmd(
    ctx: typer.Context,
    slow: Path,
    fast: Path,
    slow_rate: float = typer.Option(0.15, "--slow-rate", help="the slow table's heating rate [C/s] (the paper's DMA)"),
    fast_rate: float = typer.Option(
        41.0, "--fast-rate", help="the fast table's heating rate [C/s] (the paper's water)"
    ),
    fiber: Path | None = typer.Option(
        None,
        "--fiber",
        help="a fit-fiber result whose chosen mechanism relaxes: the lag's shift (else the slow scene's law)",
    ),
    out: Path | None = OutOpt,
    overwrite: bool = OverwriteOpt,
):
    """One parameter set for two softening tables (the specification, section 16): the lag of the
    amorphous modulus, on the stored twist's relaxation shift, that gives both tables' amorphous
    slopes from one equilibrium slope, and what the bending slopes (not lagged) then are."""
    from tcpa.results.files import fitted_params
    from tcpa.stages.heating_rate import heating_rate

    a, b = guarded(lambda: scene_arg(slow, None)), guarded(lambda: scene_arg(fast, None))
    law = guarded(lambda: None if fiber is None else fitted_params(fiber))
    res = run_stage(
        ctx, "heating-rate", out, overwrite,
        lambda _path: heating_rate(a, b, slow_rate=slow_rate, fast_rate=fast_rate, fiber=law,
                                   names=(slow.stem, fast.stem)),
    )  # fmt: skip
    summary(res, table=False)
    s = res.summary
    print_table(
        "one parameter set for both tables",
        [
            {"test": s.slow, "reaches_pct": 100 * s.slow_fraction, "lag_at_middle_s": s.slow_lag_at_middle_s},
            {"test": s.fast, "reaches_pct": 100 * s.fast_fraction, "lag_at_middle_s": s.fast_lag_at_middle_s},
        ],
    )
