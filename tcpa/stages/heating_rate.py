"""heating-rate: one parameter set against two softening tables fitted at different heating
rates (the specification, section 16, "the heating rate").

The amorphous modulus lags the temperature on the stored twist's relaxation shift
(:mod:`tcpa.effects.amorphous_lag`); :func:`tcpa.thermal.rates.both_tables` finds the lag and
the equilibrium slope that give both tables' amorphous slopes, and says what the bending slopes,
which the lag does not reach, then are. The shift is the slow scene's relaxation law
(``material.relaxation_*``) or a fibre fit's (``fiber``: a ``fit-fiber`` result whose chosen
mechanism relaxes).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from tcpa.results.stage import StageResult, Summary
from tcpa.stages.anneal import GLASS, relaxation_law
from tcpa.thermal.rates import DMA_RATE, WATER_RATE, both_tables, table_test

__all__ = ["HeatingRateSummary", "heating_rate"]


@dataclass
class HeatingRateSummary(Summary):
    """The lag [s] at the shift's reference temperature [C] that gives both tables' amorphous
    slopes (NaN when none does), the equilibrium amorphous slope [%/C], per test the fraction of
    the equilibrium softening reached and the lag at its middle temperature [s], the fast test's
    bending slope observed and predicted both ways [%/C], and where the shift came from."""

    slow: str
    fast: str
    solved: bool
    lag_s: float
    lag_temperature_C: float
    equilibrium_slope_pct_per_C: float
    slow_fraction: float
    fast_fraction: float
    slow_lag_at_middle_s: float
    fast_lag_at_middle_s: float
    fast_bending_observed_pct_per_C: float
    fast_bending_amorphous_lag_pct_per_C: float
    fast_bending_every_group_pct_per_C: float
    law_from: str
    message: str


def heating_rate(
    slow_scene,
    fast_scene,
    *,
    slow_rate: float = DMA_RATE,
    fast_rate: float = WATER_RATE,
    fiber: dict | None = None,
    names: tuple[str, str] = ("slow", "fast"),
) -> StageResult[HeatingRateSummary]:
    """Both scenes' softening tables with one equilibrium slope and one lag.

    Parameters
    ----------
    slow_scene, fast_scene : Scene
        The scenes whose ``[material]`` slopes were fitted at ``slow_rate`` and ``fast_rate``
        between their ``[temperatures] low`` and ``actuation``.
    slow_rate : float
        The slow table's heating rate [C/s] (default: the paper's DMA test, 0.15 C/s).
    fast_rate : float
        The fast table's heating rate [C/s] (default: the paper's water test, 41 C/s).
    fiber : dict, optional
        A fibre fit's parameters holding the relaxation law, whose shift the lag follows; else
        the slow scene's ``material.relaxation_*``.
    names : (str, str)
        What to call the two tests.

    Returns
    -------
    StageResult[HeatingRateSummary]
        "ok" when a lag gives both amorphous slopes; "done" with the reason on the first line
        when none physical does.

    Raises
    ------
    InputError
        A fibre result without the relaxation law.
    """
    t0 = time.perf_counter()
    law, law_from = relaxation_law(slow_scene, fiber)
    law_from = law_from.replace("the scene's", "the slow scene's")
    slow, fast = table_test(slow_scene, names[0], slow_rate), table_test(fast_scene, names[1], fast_rate)
    T_ref = law["material.relaxation_temperature"]
    r = both_tables(slow, fast, t_ref=law["material.relaxation_time"], E_a=law["material.relaxation_energy"],
                    T_ref=T_ref, T_g=law.get(GLASS))  # fmt: skip
    nan = float("nan")
    b = r.bending.get(names[1], {})
    summary = HeatingRateSummary(
        names[0], names[1], r.solved, r.lag_s, T_ref, 100 * r.equilibrium_slope,
        r.fraction.get(names[0], nan), r.fraction.get(names[1], nan),
        r.lag_at_middle_s.get(names[0], nan), r.lag_at_middle_s.get(names[1], nan),
        100 * fast.bending_slope, 100 * b.get("amorphous_lag", nan), 100 * b.get("every_group_lags", nan),
        law_from, r.message,
    )  # fmt: skip
    params = {"model.amorphous_lag": r.lag_s} if r.solved else {}
    content = {k: v for k, v in summary.scalars().items()}
    prov = dict(scene=slow_scene, inputs={}, wall_time_s=time.perf_counter() - t0)
    return StageResult("heating-rate", "converged" if r.solved else "no lag", summary, params=params, total=2,
                       unit="tests", caveat="" if r.solved else r.message, facts=r.message if r.solved else "",
                       content=content, provenance=prov)  # fmt: skip
