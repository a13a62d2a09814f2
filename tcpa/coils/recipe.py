"""From a recipe to a coil: what a fibre twisted and wound on a mandrel becomes.

Inputs: the twist inserted in the straight fibre ``N`` [turns/m], the fibre diameter ``d`` [m],
the mandrel diameter ``D_m`` [m], and the coil's pitch ``P`` [m] (or its coils per muscle
length ``n = 1/P``; by default the turns touch, ``P = d``). Kinematics:

- twisting (Haines et al., Science 343:868, 2014): the surface fibres lie at the bias angle
  ``tan(theta) = pi d N``;
- winding on the mandrel: the coil radius to the fibre's centre line ``a = (D_m + d)/2``,
  ``b = P / 2 pi``, the fibre length of one turn over 2 pi ``l = sqrt(a^2 + b^2)``, the helix
  angle ``alpha = atan2(b, a)`` (the specification, section 1);
- the link, held by the ends during coiling, is conserved: link = twist + writhe per fibre
  length, ``2 pi N = tau_00 + 1/l`` (the linking rate), so the twist stored in the coil is
  ``tau_00 = 2 pi N - 1/l`` and the writhe rate ``(1 - sin(alpha))/l``, the twist rate
  ``tau_00 + sin(alpha)/l``.
"""

from __future__ import annotations

import math

from tcpa.errors import InputError

__all__ = ["coil_from_recipe"]


def coil_from_recipe(
    inserted_twist: float,
    fiber_diameter: float,
    mandrel_diameter: float,
    *,
    pitch: float | None = None,
    coils_per_length: float | None = None,
) -> dict[str, float]:
    """The coil a recipe makes (module docstring): ``bias_angle_rad``, ``coil_radius_m``,
    ``pitch_m``, ``coils_per_length_per_m``, ``helix_angle_rad``, ``fiber_length_per_coil_m``
    (``l``), ``spring_index``, ``tau_00_rad_per_m``, ``link_rate_rad_per_m``,
    ``twist_rate_rad_per_m``, ``writhe_rate_rad_per_m``."""
    for name, v in (("inserted_twist", inserted_twist), ("fiber_diameter", fiber_diameter)):
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"{name} = {v!r}: must be positive")
    if not (math.isfinite(mandrel_diameter) and mandrel_diameter >= 0):
        raise InputError(f"mandrel_diameter = {mandrel_diameter!r}: must be zero or positive [m]")
    if pitch is not None and coils_per_length is not None:
        raise InputError("pitch and coils_per_length: give one (coils_per_length = 1/pitch)")
    if coils_per_length is not None:
        if not coils_per_length > 0:
            raise InputError(f"coils_per_length = {coils_per_length!r}: must be positive [1/m]")
        pitch = 1.0 / coils_per_length
    P = fiber_diameter if pitch is None else float(pitch)
    if P < fiber_diameter:
        raise InputError(f"pitch = {P:g} m: below the fibre diameter {fiber_diameter:g} m (the turns would overlap)")
    d = fiber_diameter
    a = (mandrel_diameter + d) / 2
    b = P / (2 * math.pi)
    l = math.hypot(a, b)
    alpha = math.atan2(b, a)
    link_rate = 2 * math.pi * inserted_twist
    tau00 = link_rate - 1.0 / l
    return {
        "bias_angle_rad": math.atan(math.pi * d * inserted_twist),
        "coil_radius_m": a,
        "pitch_m": P,
        "coils_per_length_per_m": 1.0 / P,
        "helix_angle_rad": alpha,
        "fiber_length_per_coil_m": l,
        "spring_index": 2 * a / d,
        "tau_00_rad_per_m": tau00,
        "link_rate_rad_per_m": link_rate,
        "twist_rate_rad_per_m": tau00 + math.sin(alpha) / l,
        "writhe_rate_rad_per_m": (1 - math.sin(alpha)) / l,
    }
