"""The kernel's parameter rows by name: what each is, its units, and where its value comes from.

A kernel's parameter vector holds the core rows (loads, the as-made helix, scales: what the
solver itself reads) and the rows its effects read (``Effect.rows``), in that order; which rows
an effect set has is decided when its kernel is built (:mod:`tcpa.kernel`), so a row no chosen
effect reads is not even in the vector. Values of rows listed here come from the model (rest
constants, rigidities at the temperature, the coupling table); an effect that needs a row not
listed provides it (``Effect.provides``).
"""

from __future__ import annotations

from typing import Any

#: The rows the solver body reads, always present, first and in this order.
CORE = ("A0", "L0", "T00", "LINK0", "R", "K", "LINK", "AFIX", "LS", "ES")

#: Every row the model can supply: name -> (meaning, units).
ROWS = {
    "A0": ("as-made helix angle alpha_0", "rad"),
    "L0": ("as-made fibre length per coil / 2 pi, l_0", "m"),
    "T00": ("as-made internal twist tau_00", "rad/m"),
    "LINK0": ("as-made linking rate tau_00 + 1/l_0", "rad/m"),
    "R": ("axial force (force control)", "N"),
    "K": ("end torque (free end)", "N m"),
    "LINK": ("linking rate held by a clamped end", "rad/m"),
    "AFIX": ("helix angle imposed by displacement control", "rad"),
    "LS": ("length scale l_0", "m"),
    "ES": ("energy scale (B + C_tot)/l_0^2", "J/m"),
    "KP": ("rest curvature kappa_p", "1/m"),
    "TP": ("rest torsion tau_p (stress-free twist of the crystalline phase)", "rad/m"),
    "TAU0": ("stress-free twist of the amorphous phase tau_0", "rad/m"),
    "TC": ("centre of the cubic torsion term tau_c", "rad/m"),
    "TI1": ("internal-twist reference of the linear coupling tau_i1", "rad/m"),
    "B": ("bending rigidity B(T)", "N m^2"),
    "C": ("crystalline torsional rigidity C", "N m^2"),
    "CAM": ("amorphous torsional rigidity C_am(T)", "N m^2"),
    "CTOT": ("total torsional rigidity C_tot(T)", "N m^2"),
    "C3": ("cubic torsional rigidity C_3(T)", "N m^3"),
    "BC1": ("first-order bend-twist coupling B_C1", "N m^2"),
    "BC2": ("second-order bend-twist coupling B_C2", "N m^3"),
    "TI2": ("internal-twist centre of the second-order coupling tau_i2", "rad/m"),
}

_FROM_CONTEXT = {
    "KP": lambda c: c.rest.kappa_p, "TP": lambda c: c.rest.tau_p, "TAU0": lambda c: c.rest.tau_0,
    "TC": lambda c: c.rest.tau_c, "TI1": lambda c: c.rest.tau_i1, "A0": lambda c: c.rest.alpha_0,
    "L0": lambda c: c.rest.l_0, "T00": lambda c: c.rest.tau_00, "LINK0": lambda c: c.rest.link_0,
    "B": lambda c: c.rig.B, "C": lambda c: c.rig.C, "CAM": lambda c: c.rig.C_am,
    "CTOT": lambda c: c.rig.C_tot, "C3": lambda c: c.rig.C_3,
    "BC1": lambda c: c.coupling.B_C1, "BC2": lambda c: c.coupling.B_C2, "TI2": lambda c: c.coupling.tau_i2,
    "R": lambda c: c.force, "K": lambda c: c.torque,
}


def value(name: str, ctx) -> Any:
    """The value of row ``name`` in a :class:`~tcpa.effects.base.TermContext` (arrays broadcast
    with the points). Rows provided by a registered effect are looked up there."""
    fn = _FROM_CONTEXT.get(name)
    if fn is not None:
        return fn(ctx)
    from . import registry

    for eff in registry.all_effects():
        if name in eff.provides:
            return eff.provides[name](ctx)
    raise KeyError(f"parameter row {name!r}: no part of the model provides it (known: {', '.join(ROWS)})")
