"""Cubic torsion (case C): ``1/3 C_3 (tau - tau_c)^3`` added to the two-phase term.

MODEL.md sections 2, 4 and 6.1. Fields: ``material.cubic_torsional_rigidity`` C_3 [N m^3]
(softening by ``material.cubic_rigidity_slope``), ``model.torsion = "C"``,
``model.cubic_center``: ``"rest"`` puts the centre at the as-made total twist
``tau_c = tau_00 + tau_p`` (default), ``"zero"`` at 0 (the appendix's literal ``tau^3``).
Torsional couple ``C_3 (tau - tau_c)^2``.
"""

from __future__ import annotations

from .base import Couples, Effect


def formula(k, t, i, C_3, tau_c):
    d = t - tau_c
    return C_3 * d * d * d / 3.0, 0.0, C_3 * d * d, 0.0, 0.0, 2.0 * C_3 * d, 0.0, 0.0, 0.0, 0.0


class CubicTorsion(Effect):
    """Case C adds 1/3 C_3 (tau - tau_c)^3."""

    name = "torsion_cubic"
    kind = "strain"
    model_md = "section 2 (U_T, case C), section 4 (tau_c), section 6.1 (cubic centre)"
    fields = {"material.cubic_torsional_rigidity": "N m^3", "model.torsion": "C", "model.cubic_center": "rest | zero"}
    rows = ("C3", "TC")
    outputs = ("e", "gt", "htt")
    internal_twist_explicit = False
    formula = staticmethod(formula)

    def enabled(self, scene) -> bool:
        return scene.model.torsion == "C"

    def couples(self, ctx, kappa, tau, tau_i) -> Couples:
        return Couples(T=ctx.rig.C_3 * (tau - ctx.rest.tau_c) ** 2)
