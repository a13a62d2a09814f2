"""The energy terms of MODEL.md section 2, one class per effect.

Symbols: kappa curvature, tau total twist, tau_i internal twist [1/m]; rigidities from the
context at each point's temperature; rest constants kappa_p, tau_p, tau_0, tau_c, tau_i1.
"""

from __future__ import annotations

import numpy as np

from .base import EnergyTerm, StrainTerm, TermContext


def _zeros(q):
    return np.zeros((3,) + q.shape[1:]), np.zeros((3, 3) + q.shape[1:])


class Bending(StrainTerm):
    """U_B = 1/2 B (kappa - kappa_p)^2."""

    name = "bending"

    def in_strains(self, q, ctx):
        g, H = _zeros(q)
        dk = q[0] - ctx.rest.kappa_p
        B = ctx.rig.B
        g[0] = B * dk
        H[0, 0] = B
        return 0.5 * B * dk * dk, g, H


class OnePhaseTorsion(StrainTerm):
    """Case A: U_T = 1/2 C_tot (tau - tau_0)^2."""

    name = "torsion_one_phase"

    def in_strains(self, q, ctx):
        g, H = _zeros(q)
        dt = q[1] - ctx.rest.tau_0
        C = ctx.rig.C_tot
        g[1] = C * dt
        H[1, 1] = C
        return 0.5 * C * dt * dt, g, H


class TwoPhaseTorsion(StrainTerm):
    """Cases B and C: U_T = 1/2 [C (tau - tau_p)^2 + C_am (tau - tau_0)^2]."""

    name = "torsion_two_phase"

    def in_strains(self, q, ctx):
        g, H = _zeros(q)
        d1 = q[1] - ctx.rest.tau_p
        d2 = q[1] - ctx.rest.tau_0
        C, Cam = ctx.rig.C, ctx.rig.C_am
        g[1] = C * d1 + Cam * d2
        H[1, 1] = C + Cam
        return 0.5 * (C * d1 * d1 + Cam * d2 * d2), g, H


class CubicTorsion(StrainTerm):
    """Case C adds 1/3 C_3 (tau - tau_c)^3."""

    name = "torsion_cubic"

    def in_strains(self, q, ctx):
        g, H = _zeros(q)
        d = q[1] - ctx.rest.tau_c
        C3 = ctx.rig.C_3
        g[1] = C3 * d * d
        H[1, 1] = 2.0 * C3 * d
        return C3 * d * d * d / 3.0, g, H


class LinearCoupling(StrainTerm):
    """Coupling 1: U_C = B_C1 (tau_i - tau_i1)(kappa - kappa_p)."""

    name = "coupling_linear"

    def in_strains(self, q, ctx):
        g, H = _zeros(q)
        dk = q[0] - ctx.rest.kappa_p
        di = q[2] - ctx.rest.tau_i1
        b = ctx.coupling.B_C1
        g[0] = b * di
        g[2] = b * dk
        H[0, 2] = H[2, 0] = b
        return b * di * dk, g, H


class QuadraticCoupling(StrainTerm):
    """Coupling 2 adds B_C2 (tau_i - tau_i2)(kappa - kappa_p)^2."""

    name = "coupling_quadratic"

    def in_strains(self, q, ctx):
        g, H = _zeros(q)
        dk = q[0] - ctx.rest.kappa_p
        di = q[2] - ctx.coupling.tau_i2
        b = ctx.coupling.B_C2
        g[0] = 2.0 * b * di * dk
        g[2] = b * dk * dk
        H[0, 0] = 2.0 * b * di
        H[0, 2] = H[2, 0] = 2.0 * b * dk
        return b * di * dk * dk, g, H


class AxialForceWork(EnergyTerm):
    """W_R = R (sin alpha_0 - sin alpha): the potential of an imposed axial force R [N]."""

    name = "work_force"

    def evaluate(self, x, ctx):
        a = np.asarray(x[0], dtype=float)
        g, H = _zeros(np.asarray(x, dtype=float))
        R = ctx.force * np.ones_like(a)
        g[0] = -R * np.cos(a)
        H[0, 0] = R * np.sin(a)
        return R * (np.sin(ctx.rest.alpha_0) - np.sin(a)), g, H


class EndTorqueWork(EnergyTerm):
    """W_K = -K (tau_i + 1/l - tau_i0 - 1/l_0): the potential of an imposed end torque K [N m]."""

    name = "work_torque"

    def evaluate(self, x, ctx):
        x = np.asarray(x, dtype=float)
        l = x[1]
        g, H = _zeros(x)
        K = ctx.torque * np.ones_like(l)
        g[1] = K / (l * l)
        g[2] = -K
        H[1, 1] = -2.0 * K / (l * l * l)
        return -K * (x[2] + 1.0 / l - ctx.rest.link_0), g, H
