"""One-phase torsion (case A): ``U_T = 1/2 C_tot (tau - tau_0)^2`` (MODEL.md section 2).

Fields: ``material.torsional_rigidity`` C_tot [N m^2]; ``model.torsion = "A"``. In case A the
rest twist is the as-made total twist, ``tau_0 = tau_00 + tau_p`` (section 4), and the single
rigidity softens as ``C_tot(T) = C + C_am(T)`` (:mod:`tcpa.effects.softening`). Torsional couple
``T = C_tot (tau - tau_0)`` (section 3).
"""

from __future__ import annotations

from .base import Couples, Effect


def formula(k, t, i, C_tot, tau_0):
    d = t - tau_0
    return 0.5 * C_tot * d * d, 0.0, C_tot * d, 0.0, 0.0, C_tot, 0.0, 0.0, 0.0, 0.0


class OnePhaseTorsion(Effect):
    """Case A: U_T = 1/2 C_tot (tau - tau_0)^2."""

    name = "torsion_one_phase"
    kind = "strain"
    model_md = "section 2 (U_T, case A), section 4 (tau_0)"
    fields = {"material.torsional_rigidity": "N m^2", "model.torsion": "A"}
    rows = ("CTOT", "TAU0")
    outputs = ("e", "gt", "htt")
    internal_twist_explicit = False
    formula = staticmethod(formula)

    def enabled(self, scene) -> bool:
        return scene.model.torsion == "A"

    def couples(self, ctx, kappa, tau, tau_i) -> Couples:
        return Couples(T=ctx.rig.C_tot * (tau - ctx.rest.tau_0))
