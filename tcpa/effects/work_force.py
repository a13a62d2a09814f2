"""Work of an imposed axial force: ``W_R = R (sin alpha_0 - sin alpha)`` (MODEL.md section 2).

Fields: ``boundary.axial = "force"`` and the force R [N] of each point (tension positive). Under
displacement control the angle is imposed and R is the reaction of the ``l dPi/dalpha``
equation instead (section 7). Compiled into every kernel, switched by the boundary condition at
run time. It adds ``-R l cos(alpha)`` to the ``l dPi/dalpha`` equation.
"""

from __future__ import annotations

import numpy as np

from .base import Effect


def formula(c, s, R):
    """(dW_R/dalpha, d2W_R/dalpha2) from cos(alpha), sin(alpha) and R."""
    return -R * c, R * s


class AxialForceWork(Effect):
    """W_R = R (sin alpha_0 - sin alpha): the potential of an imposed axial force R [N]."""

    name = "work_force"
    kind = "load"
    model_md = "section 2 (W_R), section 7 (axial boundary condition)"
    fields = {"boundary.axial": "force", "force": "N"}
    rows = ("R",)
    internal_twist_explicit = False
    formula = staticmethod(formula)

    def enabled(self, scene) -> bool:
        return scene.boundary.axial == "force"


    def evaluate(self, x, ctx):
        x = np.asarray(x, dtype=float)
        a = x[0]
        R = np.broadcast_to(np.asarray(ctx.force, dtype=float), a.shape)
        ga, haa = formula(np.cos(a), np.sin(a), R)
        g = np.zeros((3,) + a.shape)
        H = np.zeros((3, 3) + a.shape)
        g[0], H[0, 0] = ga, haa
        return R * (np.sin(ctx.rest.alpha_0) - np.sin(a)), g, H
