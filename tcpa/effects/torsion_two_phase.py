"""Two-phase torsion (cases B, C): ``U_T = 1/2 [C (tau - tau_p)^2 + C_am (tau - tau_0)^2]``.

MODEL.md sections 2, 4, 5. Fields: ``material.torsional_rigidity`` C_tot [N m^2] and
``material.crystallinity`` Lambda [-], split as ``C = Lambda C_tot`` (constant) and
``C_am(T_ref) = (1 - Lambda) C_tot`` (softening, :mod:`tcpa.effects.softening`);
``model.torsion = "B"`` or ``"C"``. The two phases rest at ``tau_p`` and ``tau_0`` and hold each
other in a stressed balance at the as-made twist (section 4): heating softens ``C_am`` and the
fibre untwists toward ``tau_p``. Torsional couple ``T = C (tau - tau_p) + C_am (tau - tau_0)``.
"""

from __future__ import annotations

from .base import Couples, Effect


def formula(k, t, i, C, C_am, tau_p, tau_0):
    d1 = t - tau_p
    d2 = t - tau_0
    return (0.5 * (C * d1 * d1 + C_am * d2 * d2), 0.0, C * d1 + C_am * d2, 0.0,
            0.0, C + C_am, 0.0, 0.0, 0.0, 0.0)


class TwoPhaseTorsion(Effect):
    """Cases B and C: U_T = 1/2 [C (tau - tau_p)^2 + C_am (tau - tau_0)^2]."""

    name = "torsion_two_phase"
    kind = "strain"
    model_md = "section 2 (U_T, cases B and C), section 4 (tau_p, tau_0), section 5 (C, C_am)"
    fields = {"material.torsional_rigidity": "N m^2", "material.crystallinity": "-", "model.torsion": "B | C"}
    rows = ("C", "CAM", "TP", "TAU0")
    outputs = ("e", "gt", "htt")
    internal_twist_explicit = False
    formula = staticmethod(formula)

    def enabled(self, scene) -> bool:
        return scene.model.torsion in ("B", "C")

    def couples(self, ctx, kappa, tau, tau_i) -> Couples:
        r = ctx.rest
        return Couples(T=ctx.rig.C * (tau - r.tau_p) + ctx.rig.C_am * (tau - r.tau_0))
