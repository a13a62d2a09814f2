"""The energy terms of MODEL.md section 2, one class per effect.

The formulas live once, in :mod:`tcpa.kernel` (compiled); these classes give them the
vectorised energy-term interface. Symbols: kappa curvature, tau total twist, tau_i internal
twist [1/m]; rigidities from the context at each point's temperature; rest constants kappa_p,
tau_p, tau_0, tau_c, tau_i1.
"""

from __future__ import annotations

import numpy as np

from .. import kernel as kern
from .base import EnergyTerm, StrainTerm, TermContext


def _matrix(ctx: TermContext, n: int) -> np.ndarray:
    from ..solver import pack

    one = np.ones(n)
    return pack(ctx.rig, ctx.rest, ctx.coupling, ctx.force * one, ctx.torque * one, 0.0 * one,
                0.0 * one, one, one).full()


class _KernelStrainTerm(StrainTerm):
    _fn: str

    def in_strains(self, q, ctx):
        q = np.asarray(q, dtype=float)
        shape = q.shape[1:]
        qf = np.ascontiguousarray(q.reshape(3, -1))
        out = kern.term_loop(kern.TERM_NAMES.index(self._fn), qf, _matrix(ctx, qf.shape[1]))
        e = out[0]
        g = out[1:4]
        H = np.empty((3, 3, qf.shape[1]))
        for (i, j), k in {(0, 0): 4, (1, 1): 5, (2, 2): 6, (0, 1): 7, (0, 2): 8, (1, 2): 9}.items():
            H[i, j] = H[j, i] = out[k]
        return e.reshape(shape), g.reshape((3,) + shape), H.reshape((3, 3) + shape)


class Bending(_KernelStrainTerm):
    """U_B = 1/2 B (kappa - kappa_p)^2."""

    name, _fn = "bending", "bending"


class OnePhaseTorsion(_KernelStrainTerm):
    """Case A: U_T = 1/2 C_tot (tau - tau_0)^2."""

    name, _fn = "torsion_one_phase", "torsion_one_phase"


class TwoPhaseTorsion(_KernelStrainTerm):
    """Cases B and C: U_T = 1/2 [C (tau - tau_p)^2 + C_am (tau - tau_0)^2]."""

    name, _fn = "torsion_two_phase", "torsion_two_phase"


class CubicTorsion(_KernelStrainTerm):
    """Case C adds 1/3 C_3 (tau - tau_c)^3."""

    name, _fn = "torsion_cubic", "torsion_cubic"


class LinearCoupling(_KernelStrainTerm):
    """Coupling 1: U_C = B_C1 (tau_i - tau_i1)(kappa - kappa_p)."""

    name, _fn = "coupling_linear", "coupling_linear"


class QuadraticCoupling(_KernelStrainTerm):
    """Coupling 2 adds B_C2 (tau_i - tau_i2)(kappa - kappa_p)^2."""

    name, _fn = "coupling_quadratic", "coupling_quadratic"


class _WorkTerm(EnergyTerm):
    _rows: tuple

    def evaluate(self, x, ctx):
        x = np.asarray(x, dtype=float)
        shape = x.shape[1:]
        xf = np.ascontiguousarray(x.reshape(3, -1))
        n = xf.shape[1]
        out = kern.work_loop(xf, _matrix(ctx, n))
        g = np.zeros((3, n))
        H = np.zeros((3, 3, n))
        e = self._fill(out, g, H)
        return e.reshape(shape), g.reshape((3,) + shape), H.reshape((3, 3) + shape)


class AxialForceWork(_WorkTerm):
    """W_R = R (sin alpha_0 - sin alpha): the potential of an imposed axial force R [N]."""

    name = "work_force"

    def _fill(self, out, g, H):
        g[0], H[0, 0] = out[1], out[2]
        return out[0]


class EndTorqueWork(_WorkTerm):
    """W_K = -K (tau_i + 1/l - tau_i0 - 1/l_0): the potential of an imposed end torque K [N m]."""

    name = "work_torque"

    def _fill(self, out, g, H):
        g[1], g[2], H[1, 1] = out[4], out[5], out[6]
        return out[3]
