"""Bending: ``U_B = 1/2 B (kappa - kappa_p)^2`` (MODEL.md section 2).

Fields: ``material.bending_rigidity`` B [N m^2] (at T_ref; its temperature law is
:mod:`tcpa.effects.softening`). Always on for a coiled muscle. Bending couple
``M = B (kappa - kappa_p)`` (section 3).
"""

from __future__ import annotations

from .base import Couples, Effect


def formula(k, t, i, B, kappa_p):
    dk = k - kappa_p
    return 0.5 * B * dk * dk, B * dk, 0.0, 0.0, B, 0.0, 0.0, 0.0, 0.0, 0.0


class Bending(Effect):
    """U_B = 1/2 B (kappa - kappa_p)^2."""

    name = "bending"
    kind = "strain"
    model_md = "section 2 (U_B), section 3 (M)"
    fields = {"material.bending_rigidity": "N m^2"}
    rows = ("B", "KP")
    outputs = ("e", "gk", "hkk")
    internal_twist_explicit = False
    formula = staticmethod(formula)

    def enabled(self, scene) -> bool:
        return True

    def couples(self, ctx, kappa, tau, tau_i) -> Couples:
        return Couples(M=ctx.rig.B * (kappa - ctx.rest.kappa_p))
