"""One interface for an energy term of the helix (MODEL.md section 2).

A term gives its energy per fibre length [J/m], gradient and Hessian in the helix variables
``x = (alpha [rad], l [m], tau_i [rad/m])``, vectorised over any number of points. Arrays are
laid out components first: gradient ``(3, *shape)``, Hessian ``(3, 3, *shape)``.

Elastic terms depend on the helix only through the strains ``q = (kappa, tau, tau_i)``
(curvature, total twist, internal twist); they implement :meth:`StrainTerm.in_strains` and
inherit the chain rule to the helix variables, so a new elastic term is three formulas.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class TermContext:
    """What a term may read: rigidities at the points' temperatures, rest constants, coupling,
    and the loads of the work terms (force R [N], torque K [N m])."""

    rig: Any
    rest: Any
    coupling: Any
    force: Any = 0.0
    torque: Any = 0.0


class EnergyTerm:
    """Base of every energy term: ``evaluate`` returns ``(energy, gradient, hessian)`` in x."""

    name: str = "term"

    def evaluate(self, x: np.ndarray, ctx: TermContext) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError


def strain_map(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Strains of the helix and their first and second derivatives in the helix variables.

    Returns ``q`` (3, ...), ``J = dq/dx`` (3, 3, ...), and the second derivatives of kappa and
    tau with respect to (alpha, l) as ``(k2, t2)``, each (3, 3, ...) (zero in tau_i).
    """
    a, l, ti = x[0], x[1], x[2]
    c, s = np.cos(a), np.sin(a)
    il = 1.0 / l
    il2 = il * il
    il3 = il2 * il
    kappa, tau_s = c * il, s * il
    zero, one = np.zeros_like(a), np.ones_like(a)
    q = np.stack([kappa, ti + tau_s, ti])
    J = np.array([[-s * il, -c * il2, zero], [c * il, -s * il2, one], [zero, zero, one]])
    k2 = np.array([[-c * il, s * il2, zero], [s * il2, 2 * c * il3, zero], [zero, zero, zero]])
    t2 = np.array([[-s * il, -c * il2, zero], [-c * il2, 2 * s * il3, zero], [zero, zero, zero]])
    return q, J, k2, t2


def strains_to_helix(q_grad: np.ndarray, q_hess: np.ndarray, J: np.ndarray, k2: np.ndarray,
                     t2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Chain rule: gradient and Hessian in x from those in q."""
    g = np.einsum("i...,ij...->j...", q_grad, J)
    H = np.einsum("ia...,ij...,jb...->ab...", J, q_hess, J) + q_grad[0] * k2 + q_grad[1] * t2
    return g, H


class StrainTerm(EnergyTerm):
    """An elastic term written in the strains (kappa, tau, tau_i)."""

    def in_strains(self, q: np.ndarray, ctx: TermContext) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Energy [J/m], gradient (3, ...) and Hessian (3, 3, ...) in q."""
        raise NotImplementedError

    def evaluate(self, x, ctx):
        q, J, k2, t2 = strain_map(np.asarray(x, dtype=float))
        e, gq, hq = self.in_strains(q, ctx)
        g, H = strains_to_helix(gq, hq, J, k2, t2)
        return e, g, H
