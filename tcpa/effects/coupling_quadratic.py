"""Second-order bend-twist coupling: ``B_C2 (tau_i - tau_i2)(kappa - kappa_p)^2``.

MODEL.md sections 2, 3. Fields: ``coupling.B_C2`` [N m^3], ``coupling.tau_i2`` [rad/m],
``model.coupling = 2`` (added to the first-order term). It adds
``2 B_C2 (tau_i - tau_i2)(kappa - kappa_p)`` to the bending couple and ``B_C2 (kappa - kappa_p)^2``
to the twist equation; under the material-frame reading it acts as an extra bending rigidity
``2 B_C2 (tau_00 - tau_i2)``.
"""

from __future__ import annotations

from .base import Couples, Effect


def formula(k, t, i, B_C2, kappa_p, tau_i2):
    dk = k - kappa_p
    di = i - tau_i2
    return (B_C2 * di * dk * dk, 2.0 * B_C2 * di * dk, 0.0, B_C2 * dk * dk,
            2.0 * B_C2 * di, 0.0, 0.0, 0.0, 2.0 * B_C2 * dk, 0.0)


class QuadraticCoupling(Effect):
    """Coupling 2 adds B_C2 (tau_i - tau_i2)(kappa - kappa_p)^2."""

    name = "coupling_quadratic"
    kind = "strain"
    model_md = "section 2 (U_C, case 2), section 3"
    fields = {"coupling.B_C2": "N m^3", "coupling.tau_i2": "rad/m", "model.coupling": "2"}
    rows = ("BC2", "KP", "TI2")
    outputs = ("e", "gk", "gi", "hkk", "hki")
    formula = staticmethod(formula)

    def enabled(self, scene) -> bool:
        return scene.model.coupling == 2

    def twist_coupled(self, scene) -> bool:
        return scene.coupling.B_C2 != 0

    def couples(self, ctx, kappa, tau, tau_i) -> Couples:
        b, dk = ctx.coupling.B_C2, kappa - ctx.rest.kappa_p
        return Couples(M=2 * b * (tau_i - ctx.coupling.tau_i2) * dk, twist=b * dk * dk)
