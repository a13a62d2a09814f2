"""Physical bounds of a validation fit: which parameters each mechanism frees and within what.

Bounds are physical and stated: B and C_tot within a factor :data:`~tcpa.validation.bounds.FACTOR` (3) of the
reference rigidities of the specimen (the scene's own table: for the shipped specimens the
paper's DMA table scaled by (d / 1 mm)^4, times the fibres of a ply; and, when
``[specimen] modulus`` is recorded, E I and G J of the fibres; for a ply the upper bound uses
the fully bonded bundle, :mod:`tcpa.validation.ply`); each softening slope fitted as the
fraction of the rigidity (B, or the amorphous part of C_tot) lost from T_ref to the hottest test
temperature, within 0 .. 95 % (the slopes follow from it, :class:`LossObjective`); the untwist
rate within +-:data:`~tcpa.validation.bounds.UNTWIST_BOUND` rad/m per C; the first-order coupling (normal reading)
within the positive-definite limit sqrt(B C_tot); the slack (rest length over clamp length
minus 1) within 0 .. 10 %. tau_00 comes from the recorded initial link (``[specimen] link``:
``2 pi link - 1/l_0``) and is not fitted; where no link is recorded it is fitted from 0 to the
twist of a 45 degree bias angle, ``2/d`` (a fibre snarls before that), and the report says so.
"""

from __future__ import annotations

import math

from tcpa.errors import InputError
from tcpa.fitting.objective import Objective
from tcpa.validation.ply import bonded_factor

__all__ = [
    "FACTOR",
    "LOSS_B",
    "LOSS_BOUNDS",
    "LOSS_C",
    "MECHANISMS",
    "READINGS",
    "SLACK_BOUNDS",
    "UNTWIST_BOUND",
    "LossObjective",
    "bounds",
    "mechanism_overrides",
    "references",
    "snarl_twist",
    "tau00_from_link",
]

#: B and C_tot are fitted within this factor of the specimen's reference rigidities.
FACTOR = 3.0
#: The bound of the untwist rate [rad/m per C], either sign.
UNTWIST_BOUND = 5.0
SLACK_BOUNDS = (0.0, 0.10)
#: Softening is fitted as the fraction of a rigidity lost from T_ref to the hottest test
#: temperature (so every point of the box is a valid scene); the slopes follow from it.
LOSS_B, LOSS_C = "softening.bending_loss", "softening.amorphous_loss"
LOSS_BOUNDS = (0.0, 0.95)
MECHANISMS = ("microstructure", "untwist", "both")
READINGS = ("normal", "material")


def references(scene) -> dict[str, dict[str, float]]:
    """Reference rigidities [N m^2] of the coiled rod: the scene's own table, and (when the
    specimen records one) from the modulus, E I and G J with G = E/3, times the fibres."""
    m, sp = scene.material, scene.specimen
    out = {
        "material.bending_rigidity": {"scene": m.bending_rigidity},
        "material.torsional_rigidity": {"scene": m.torsional_rigidity},
    }
    if sp.modulus is not None:
        d = sp.one_fiber_diameter(m)
        I = math.pi * d**4 / 64
        n = 1 if scene.model.ply != "one_rod" else sp.fibers  # a ply scene's table is one fibre's
        out["material.bending_rigidity"]["modulus"] = n * sp.modulus * I
        out["material.torsional_rigidity"]["modulus"] = n * sp.modulus / 3 * 2 * I
    return out


def snarl_twist(scene) -> float:
    """An upper bound of the rod's stored twist [rad/m]: a 45 degree surface (bias) angle,
    ``tan(45) = pi d N``, ``tau = 2 / d``; a fibre snarls before that."""
    return 2.0 / scene.material.fiber_diameter


def tau00_from_link(scene) -> float | None:
    """``tau_00 = 2 pi link - 1/l_0`` [rad/m] from the recorded link (the specification, section 1)."""
    if scene.specimen.link is None:
        return None
    _, l_0 = scene.rest_helix()
    return 2 * math.pi * scene.specimen.link - 1.0 / l_0


def mechanism_overrides(mechanism: str, reading: str) -> dict:
    base = {
        "model.bending_frame": reading,
        "model.slack": True,
        "model.softening": ["bending", "amorphous"],
        "model.coupling": 1 if reading == "normal" else 0,
        "coupling.B_C1": 0.0,
    }
    if mechanism == "microstructure":
        return {**base, "model.torsion": "B", "model.thermal_untwist": False}
    if mechanism == "untwist":
        return {**base, "model.torsion": "A", "model.thermal_untwist": True}
    if mechanism == "both":
        return {**base, "model.torsion": "B", "model.thermal_untwist": True}
    raise InputError(f"mechanism = {mechanism!r}: expected one of {', '.join(MECHANISMS)}")


def bounds(scene, mechanism: str, reading: str) -> dict[str, tuple[float, float]]:
    """The free parameters and their physical bounds (see the module docstring)."""
    ref = references(scene)
    rb, rc = ref["material.bending_rigidity"], ref["material.torsional_rigidity"]
    Bp, Cp = rb["scene"], rc["scene"]
    B_lo, B_hi = min(Bp, rb.get("modulus", Bp)) / FACTOR, FACTOR * bonded_factor(scene) * Bp
    C_lo, C_hi = min(Cp, rc.get("modulus", Cp)) / FACTOR, FACTOR * max(Cp, rc.get("modulus", Cp))
    out = {
        "material.bending_rigidity": (B_lo, B_hi),
        "material.torsional_rigidity": (C_lo, C_hi),
        LOSS_B: LOSS_BOUNDS,
        LOSS_C: LOSS_BOUNDS,
        "protocol.slack": SLACK_BOUNDS,
    }
    if mechanism in ("untwist", "both"):
        out["material.untwist_rate"] = (-UNTWIST_BOUND, UNTWIST_BOUND)
    if reading == "normal":
        lim = math.sqrt(B_hi * C_hi)
        out["coupling.B_C1"] = (-lim, lim)
    if scene.specimen.link is None:  # not recorded: fitted, from untwisted to the snarling bound
        out["geometry.initial_internal_twist"] = (0.0, snarl_twist(scene))
    out.update(scene.specimen.not_recorded)  # geometry the lab did not record, in its stated range
    return out


class LossObjective(Objective):
    """The fit objective with the softening given as lost fractions (see :data:`LOSS_B`)."""

    def __init__(self, scene, data, free):
        self.span = max(scene.temperatures.actuation, scene.temperatures.low) - scene.material.T_ref
        super().__init__(scene, data, None, free=free)

    def scene_values(self, params: dict) -> dict:
        p = dict(params)
        m = self.base.material
        B = p.get("material.bending_rigidity", m.bending_rigidity)
        C = p.get("material.torsional_rigidity", m.torsional_rigidity)
        if LOSS_B in p:
            p["material.bending_rigidity_slope"] = -p.pop(LOSS_B) * B / self.span
        if LOSS_C in p:
            p["material.amorphous_rigidity_slope"] = -p.pop(LOSS_C) * (1.0 - m.crystallinity) * C / self.span
        return p
