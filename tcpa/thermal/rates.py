"""One parameter set against both of the paper's softening tables: the heating rate (the
specification, section 16, "the heating rate").

The paper fits separate softening slopes to its slow test (DMA, 0.15 C/s) and its fast one
(immersion in water, about 41 C/s). With the amorphous modulus lagging the temperature on the
relaxation's shift (:mod:`tcpa.effects.amorphous_lag`), one equilibrium slope and one lag give a
slope to each test: the fraction of the equilibrium softening the amorphous phase reaches at the
end of the test's ramp. :func:`both_tables` finds the lag that gives the ratio of the two tables'
amorphous slopes on a given shift, and says what the bending slopes, which the lag does not reach,
then are, beside what they would be were every group to lag alike (section 13's softening lag).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from tcpa.effects.amorphous_lag import lag_time, structural_path

__all__ = ["DMA_RATE", "WATER_RATE", "BothTables", "TableTest", "both_tables", "ramp_fraction_on_shift", "table_test"]

#: The DMA test's heating rate [C/s] (the paper, section "Water isobaric test": the water test's
#: rate "is almost 270 times higher than that observed in the DMA test (0.15 C/s)").
DMA_RATE = 0.15
#: The water test's heating rate [C/s] (the paper: "approximately 41 C/s").
WATER_RATE = 41.0


@dataclass(frozen=True)
class TableTest:
    """A test a softening table was fitted on: its heating ``rate`` [C/s] from ``T_0`` to
    ``T_1`` [C], and the table's slopes of the amorphous rigidity (of C_tot) and the bending
    rigidity (of B) [1/C]."""

    name: str
    rate: float
    T_0: float
    T_1: float
    amorphous_slope: float
    bending_slope: float


def table_test(scene, name: str, rate: float) -> TableTest:
    """The test of a scene's softening table: its slopes relative to the rigidities at T_ref,
    between ``[temperatures] low`` and ``actuation``, at ``rate`` [C/s]."""
    m, T = scene.material, scene.temperatures
    return TableTest(
        name,
        float(rate),
        float(T.low),
        float(T.actuation),
        m.amorphous_rigidity_slope / m.torsional_rigidity,
        m.bending_rigidity_slope / m.bending_rigidity,
    )


def ramp_fraction_on_shift(rate: float, T_0: float, T_1: float, t_m: float, shift: dict, steps: int = 4000) -> float:
    """The fraction of its equilibrium softening the amorphous phase reaches at the end of a ramp
    at ``rate`` [C/s] from ``T_0`` to ``T_1`` [C], its lag ``t_m`` [s] at ``shift["T_ref"]`` on
    the shift ``shift`` (``t_ref``, ``E_a``, ``T_ref``, ``T_g`` of
    :func:`~tcpa.effects.amorphous_lag.lag_time`), in ``steps`` exact lag steps (section 13's
    closed form when the shift is one)."""
    t = np.linspace(0.0, (T_1 - T_0) / rate, steps + 1)
    T = T_0 + rate * t
    path = structural_path(T_0, T, np.append(np.diff(t), 0.0), lag_time(T, t_m, **shift))
    return float((path[-1] - T_0) / (T_1 - T_0))


@dataclass
class BothTables:
    """One parameter set for both tables: the lag ``lag_s`` [s] at the shift's ``T_ref``, the
    equilibrium amorphous slope [1/C], per test the fraction reached, the lag at the test's
    middle temperature [s], and the bending slopes [1/C] observed, predicted with the amorphous
    phase alone lagging, and predicted were every group to lag alike; ``message`` says what
    holds."""

    shift: dict
    lag_s: float
    equilibrium_slope: float
    fraction: dict[str, float] = field(default_factory=dict)
    lag_at_middle_s: dict[str, float] = field(default_factory=dict)
    bending: dict[str, dict[str, float]] = field(default_factory=dict)
    solved: bool = True
    message: str = ""


def both_tables(slow: TableTest, fast: TableTest, *, t_ref: float, E_a: float, T_ref: float, T_g=None,
                steps: int = 4000) -> BothTables:  # fmt: skip
    """The lag on the shift (``t_ref`` [s] at ``T_ref`` [C], ``E_a`` [J/mol], WLF above
    ``T_g``) that gives the ratio of ``fast``'s amorphous slope to ``slow``'s, and what it says
    of both tests; a shift on which no lag gives that ratio says so (``solved`` False)."""
    shift = dict(t_ref=t_ref, E_a=E_a, T_ref=T_ref, T_g=T_g)
    target = fast.amorphous_slope / slow.amorphous_slope

    def fractions(log_tm: float) -> tuple[float, float]:
        t_m = math.exp(log_tm)
        return tuple(ramp_fraction_on_shift(x.rate, x.T_0, x.T_1, t_m, shift, steps) for x in (slow, fast))

    def gap(log_tm: float) -> float:
        f_slow, f_fast = fractions(log_tm)
        return f_fast / f_slow - target if f_slow > 0 else -target

    grid = np.linspace(math.log(1e-9), math.log(1e9), 73)
    values = [gap(g) for g in grid]
    cross = [i for i in range(len(grid) - 1) if values[i] * values[i + 1] <= 0]
    if not cross:
        return BothTables(shift, math.nan, math.nan, solved=False, message=(
            f"no lag on this shift gives the ratio {target:.3g} of the tables' amorphous slopes "
            f"(the ratio runs from {max(values):.3g} to {min(values):.3g} over lags of 1e-9 to 1e9 s)"))  # fmt: skip
    i = cross[0]
    log_tm = brentq(gap, grid[i], grid[i + 1], xtol=1e-12)
    t_m = math.exp(log_tm)
    f = dict(zip((slow.name, fast.name), fractions(log_tm), strict=True))
    out = BothTables(shift, t_m, slow.amorphous_slope / f[slow.name], fraction=f)
    for x in (slow, fast):
        out.lag_at_middle_s[x.name] = float(lag_time(0.5 * (x.T_0 + x.T_1), t_m, **shift))
    equilibrium_bending = slow.bending_slope / f[slow.name]
    for x in (slow, fast):
        out.bending[x.name] = {
            "observed": x.bending_slope,
            "amorphous_lag": slow.bending_slope,  # the bending keeps its equilibrium law
            "every_group_lags": equilibrium_bending * f[x.name],
        }
    # The equilibrium law must keep C_tot positive over both tests (it is what a slow test sees).
    hot = max(slow.T_1, fast.T_1)
    left = 1.0 + out.equilibrium_slope * (hot - slow.T_0)
    if left <= 0:
        out.solved = False
        out.message = (
            f"no physical lag on this shift: the lag that gives the ratio ({t_m:.3g} s at {T_ref:g} C) leaves the "
            f"{slow.name} test {f[slow.name]:.2%} of its equilibrium softening, and that equilibrium slope "
            f"({out.equilibrium_slope * 100:.3g} %/C) makes C_tot non-positive below {hot:g} C"
        )
        return out
    err_alone = abs(slow.bending_slope / fast.bending_slope - 1.0)
    err_all = abs(equilibrium_bending * f[fast.name] / fast.bending_slope - 1.0)
    out.message = (
        f"a lag of {t_m:.3g} s at {T_ref:g} C gives both amorphous slopes (equilibrium "
        f"{out.equilibrium_slope * 100:.3g} %/C; the {slow.name} test reaches {f[slow.name]:.1%}, the "
        f"{fast.name} test {f[fast.name]:.1%}); the bending slope of the {fast.name} test is then "
        f"{err_alone:.0%} off with the amorphous phase alone lagging, {err_all:.0%} off with every group "
        "lagging alike"
    )
    return out
