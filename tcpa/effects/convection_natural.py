"""Natural convection that follows the temperature (the specification, sections 13-14).

Natural convection from a horizontal cylinder in air (Churchill and Chu, 1975):

    Nu = (0.60 + 0.387 Ra^(1/6) / (1 + (0.559/Pr)^(9/16))^(8/27))^2,   h = Nu k / D,
    Ra = g beta dT D^3 / (nu alpha),   beta = 1 / T_film,

``D`` the correlation's length, air properties near 300 K. The length follows the coil's
openness (``actuation.convection_length``, section 14): a closed coil is one cylinder of its
outer diameter ``D_o``, an open coil's turns are thin cylinders of the fibre's diameter ``d``,
and between them ``D = D_o^(1-w) d^w`` with ``w = clip(g/d, 0, 1)``, ``g`` the gap between turns
at rest. With ``actuation.convection =
"constant"`` (the default) ``h`` is ``actuation.h``, or this correlation once, at
``actuation.convection_dT``; with ``"natural"`` it is evaluated at every step at the fibre's own
temperature difference (about ``dT^(1/4)`` when laminar), times ``actuation.h_scale`` (the
correlation is for a straight cylinder; a coil, its neighbours and its clamps change it), so
the loss ``h(dT) A dT`` is no longer linear in T. The constant-``h`` model is its limit at a
fixed ``dT``.
"""

from __future__ import annotations

import math

import numpy as np

from tcpa.effects.base import HeatLoss, Option, scene_field

# Air near room temperature (for the natural-convection correlation).
AIR = dict(k=0.0263, nu=1.68e-5, alpha=2.38e-5, Pr=0.707, g=9.81)


def natural_convection_h(length: float, dT: float, T_amb: float = 25.0) -> float:
    """Churchill-Chu correlation, horizontal cylinder in air [W/(m^2 K)]: ``length`` the
    cylinder's diameter [m] (:func:`convection_length` for a coil), ``dT`` the surface-to-air
    temperature difference [K], film properties of air near 300 K."""
    return nusselt(rayleigh(length, dT, T_amb)) * AIR["k"] / length


def rayleigh(length: float, dT: float, T_amb: float = 25.0) -> float:
    """The Rayleigh number of a horizontal cylinder of diameter ``length`` [m] in air at ``dT``
    [K] above ``T_amb`` [C] (film properties near 300 K, ``beta = 1/T_film``)."""
    dT = max(abs(dT), 1e-3)
    beta = 1.0 / (T_amb + 273.15 + 0.5 * dT)
    return AIR["g"] * beta * dT * length**3 / (AIR["nu"] * AIR["alpha"])


def nusselt(Ra: float, correlation: str = "churchill-chu", Pr: float = AIR["Pr"]) -> float:
    """Nusselt number of an isothermal horizontal cylinder by one of the published correlations:
    ``"churchill-chu"`` (Churchill and Chu 1975, Int. J. Heat Mass Transfer 18, 1049),
    ``"morgan"`` (Morgan 1975, Adv. Heat Transfer 11, 199: ``C Ra^n`` by ranges of Ra) or
    ``"kuehn-goldstein"`` (Kuehn and Goldstein 1976, Int. J. Heat Mass Transfer 19, 1127)."""
    if correlation == "churchill-chu":
        return (0.60 + 0.387 * Ra ** (1 / 6) / (1 + (0.559 / Pr) ** (9 / 16)) ** (8 / 27)) ** 2
    if correlation == "morgan":
        for top, C, n in ((1e-2, 0.675, 0.058), (1e2, 1.02, 0.148), (1e4, 0.850, 0.188), (1e7, 0.480, 0.250)):
            if Ra < top:
                return C * Ra**n
        return 0.125 * Ra**0.333
    if correlation == "kuehn-goldstein":
        laminar = 0.518 * Ra**0.25 * (1 + (0.559 / Pr) ** 0.6) ** (-5 / 12)
        return 2.0 / math.log(1 + 2.0 / (laminar**15 + (0.1 * Ra ** (1 / 3)) ** 15) ** (1 / 15))
    raise ValueError(f"correlation {correlation!r}: not one of churchill-chu, morgan, kuehn-goldstein")


#: The published correlations whose spread bounds the scale on Churchill-Chu's h.
CORRELATIONS = ("churchill-chu", "morgan", "kuehn-goldstein")


def correlation_spread(length: float, dT_lo: float, dT_hi: float, T_amb: float = 25.0, n: int = 25) -> float:
    """The largest ratio between the published correlations' h (:data:`CORRELATIONS`) over the
    temperature differences ``dT_lo`` .. ``dT_hi`` [K] of a cylinder of diameter ``length`` [m]:
    the scale on Churchill-Chu's h is bounded by it either way (the specification, section 14).
    At the Rayleigh numbers of thin threads (1e-3 to 1e2) it is about 1.3, Kuehn-Goldstein's
    over Churchill-Chu's."""
    worst = 1.0
    for dT in np.geomspace(max(dT_lo, 1e-3), max(dT_hi, dT_lo, 1e-3), n):
        Ra = rayleigh(length, float(dT), T_amb)
        nu = [nusselt(Ra, c) for c in CORRELATIONS]
        worst = max(worst, max(nu) / min(nu))
    return float(worst)


#: The ways a coil's convection length is chosen (``actuation.convection_length``).
LENGTHS = ("openness", "outer", "fiber")


def convection_length(fiber_diameter: float, outer_diameter: float, gap: float, mode: str = "openness") -> float:
    """The correlation's length [m] for a coil (the specification, section 14).

    Parameters
    ----------
    fiber_diameter, outer_diameter : float
        The fibre's diameter ``d`` and the coil's outer diameter ``D_o`` [m].
    gap : float
        The gap between neighbouring turns at rest, pitch minus ``d`` [m] (at most 0: closed).
    mode : {"openness", "outer", "fiber"}
        ``"outer"``: ``D_o`` (the coil as one cylinder); ``"fiber"``: ``d`` (each turn a thin
        cylinder); ``"openness"``: ``D_o^(1-w) d^w``, ``w = clip(gap/d, 0, 1)``, so a closed
        coil is one cylinder and a coil open by a fibre diameter or more is thin cylinders.

    Returns
    -------
    float
        The length [m].

    Raises
    ------
    ValueError
        For a mode not in :data:`LENGTHS`.
    """
    if mode == "outer":
        return outer_diameter
    if mode == "fiber":
        return fiber_diameter
    if mode != "openness":
        raise ValueError(f"convection length {mode!r}: not one of {', '.join(LENGTHS)}")
    w = min(max(gap / fiber_diameter, 0.0), 1.0)
    return outer_diameter ** (1.0 - w) * fiber_diameter**w


class NaturalConvection(HeatLoss):
    """Convection whose h follows the fibre's temperature difference at every step."""

    name = "natural_convection"
    order = 150
    specification = "section 14 (convection that follows the temperature)"
    replaces_convection = True
    fields = (
        Option(
            "actuation.convection",
            "constant",
            "h constant: actuation.h, or the correlation at actuation.convection_dT",
            default=True,
        ),
        Option("actuation.convection", "natural", "h from the correlation at every step's temperature difference"),
        Option(
            "actuation.convection_length",
            "openness",
            "the correlation's length from the coil's openness: outer diameter closed, fibre "
            "diameter open by a fibre diameter or more, a geometric blend between",
            default=True,
        ),
        Option("actuation.convection_length", "outer", "the coil's outer diameter (the coil as one cylinder)"),
        Option("actuation.convection_length", "fiber", "the fibre's diameter (each turn a thin cylinder)"),
        scene_field(
            "actuation.h_scale",
            float,
            1.0,
            "-",
            "factor on the natural-convection correlation (convection = natural)",
            gt=0,
        ),
    )

    def enabled(self, scene) -> bool:
        return scene.actuation.convection == "natural"

    def conductance(self, scene, area_m2, length_m, T, T_amb):
        h = natural_convection_h(length_m, T - T_amb, T_amb) * scene.actuation.h_scale
        return h * area_m2

    def conductance_of(self, scene, area_m2, length_m):
        """:meth:`conductance` with the correlation's constants computed once: the same
        operations in the same order, so the same values to the last bit (tested)."""
        g, nu_alpha, k = AIR["g"], AIR["nu"] * AIR["alpha"], AIR["k"]
        D, D3 = length_m, length_m**3
        shape = (1 + (0.559 / AIR["Pr"]) ** (9 / 16)) ** (8 / 27)
        scale = scene.actuation.h_scale

        def G(T: float, T_amb: float) -> float:
            dT = max(abs(T - T_amb), 1e-3)
            beta = 1.0 / (T_amb + 273.15 + 0.5 * dT)
            Ra = g * beta * dT * D3 / nu_alpha
            Nu = (0.60 + 0.387 * Ra ** (1 / 6) / shape) ** 2
            return Nu * k / D * scale * area_m2

        return G
