"""Work of an imposed end torque: ``W_K = -K (tau_i + 1/l - tau_i0 - 1/l_0)`` (MODEL.md section 2).

Fields: ``boundary.torsion = "free"``, ``boundary.torque`` K [N m] (or per point). On a clamped
end the linking rate ``tau_i + 1/l`` is held, W_K is constant, and K is the reaction of the
``-l^2 dPi/dl`` equation (section 7). Compiled into every kernel, switched by the boundary
condition at run time. It adds ``-K`` to the twist and length equations.
"""

from __future__ import annotations

import numpy as np

from .base import Effect


def formula(il, K):
    """(dW_K/dl, dW_K/dtau_i, d2W_K/dl2) from 1/l and K."""
    return K * il * il, -K, -2.0 * K * il * il * il


class EndTorqueWork(Effect):
    """W_K = -K (tau_i + 1/l - tau_i0 - 1/l_0): the potential of an imposed end torque K [N m]."""

    name = "work_torque"
    kind = "load"
    model_md = "section 2 (W_K), section 7 (torsional boundary condition)"
    fields = {"boundary.torsion": "free", "boundary.torque": "N m"}
    rows = ("K",)
    internal_twist_explicit = False
    formula = staticmethod(formula)

    def enabled(self, scene) -> bool:
        return scene.boundary.torsion == "free"


    def evaluate(self, x, ctx):
        x = np.asarray(x, dtype=float)
        l, ti = x[1], x[2]
        K = np.broadcast_to(np.asarray(ctx.torque, dtype=float), l.shape)
        gl, gi, hll = formula(1.0 / l, K)
        g = np.zeros((3,) + l.shape)
        H = np.zeros((3, 3) + l.shape)
        g[1], g[2], H[1, 1] = gl, gi, hll
        return -K * (ti + 1.0 / l - ctx.rest.link_0), g, H
