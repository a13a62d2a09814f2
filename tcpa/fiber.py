"""The straight twisted-annealed fibre in torsion (MODEL.md section 9).

No coil: ``kappa = 0``, ``tau_p = 0``, ``tau = tau_i = Omega/L + tau_00``; rest at ``T_ref``.
Two-phase torque, for end rotation ``Omega`` [rad] over test length ``L`` [m]:

    K = C (Omega/L + tau_00) + C_am(T) (Omega/L + tau_00 - tau_0) + C_3(T) (Omega/L)^2,
    tau_0 = tau_00 (1 + C / C_am(T_ref)).

The expansion (swelling) comparator keeps one phase and lets the radius grow with temperature.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FiberParams:
    """The torsion table: C_tot [N m^2], Lambda [-], C_3 [N m^3], zeta_C [N m^2/C],
    zeta_C3 [N m^3/C], tau_00 [rad/m], T_ref [C]."""

    C_tot: float
    crystallinity: float
    C_3: float
    zeta_C: float
    zeta_C3: float
    tau_00: float
    T_ref: float = 25.0

    @classmethod
    def from_scene(cls, scene) -> "FiberParams":
        m = scene.material
        soft = set(scene.model.softening)
        c3 = m.cubic_torsional_rigidity if scene.model.torsion == "C" else 0.0
        return cls(C_tot=m.torsional_rigidity, crystallinity=m.crystallinity, C_3=c3,
                   zeta_C=m.amorphous_rigidity_slope if "amorphous" in soft else 0.0,
                   zeta_C3=(m.cubic_rigidity_slope if "cubic" in soft and scene.model.torsion == "C" else 0.0),
                   tau_00=scene.torsion_test.initial_internal_twist, T_ref=m.T_ref)

    def parts(self, temperature):
        """C (constant), C_am(T), C_3(T) and tau_0."""
        dt = np.asarray(temperature, dtype=float) - self.T_ref
        C = self.crystallinity * self.C_tot
        cam_ref = (1.0 - self.crystallinity) * self.C_tot
        C_am = cam_ref + self.zeta_C * dt
        C_3 = self.C_3 + self.zeta_C3 * dt
        tau_0 = self.tau_00 * (1.0 + C / cam_ref)
        return C, C_am, C_3, tau_0


def torque(p: FiberParams, rotation, length: float, temperature):
    """Reaction torque [N m] at end rotation ``rotation`` [rad] of a fibre of ``length`` [m]."""
    w = np.asarray(rotation, dtype=float) / length
    C, C_am, C_3, tau_0 = p.parts(temperature)
    return C * (w + p.tau_00) + C_am * (w + p.tau_00 - tau_0) + C_3 * w * w


def free_rotation(p: FiberParams, length: float, temperature):
    """Free-end rotation [rad] at ``temperature``: the root of K = 0 nearest zero.

    Returns ``(rotation, ok)``; ``ok`` is False (and rotation NaN) where no real root exists.
    """
    C, C_am, C_3, tau_0 = p.parts(temperature)
    a = C_3 * np.ones_like(C_am)
    b = C + C_am
    c = C * p.tau_00 + C_am * (p.tau_00 - tau_0)
    disc = b * b - 4 * a * c
    ok = disc >= 0
    sq = np.sqrt(np.where(ok, disc, 0.0))
    # The root nearest zero, in the cancellation-free form -2c / (b + sign(b) sqrt(disc)).
    denom = b + np.where(b >= 0, 1.0, -1.0) * sq
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(denom != 0, -2 * c / denom, 0.0)
    return np.where(ok, w * length, np.nan), ok


def expansion_torque(rotation, length: float, temperature, C_ref: float, tau_00: float,
                     beta: float, T_ref: float = 25.0):
    """Torque of the swelling comparator: one phase, ``C = G J`` with ``J ~ r^4`` and
    ``r = r_ref (1 + beta (T - T_ref))`` at constant G; resting twisted state at tau_00 with a
    torque-free rest at ``T_ref``, so K = C(T) * Omega / L."""
    C = C_ref * (1.0 + beta * (np.asarray(temperature, dtype=float) - T_ref)) ** 4
    return C * np.asarray(rotation, dtype=float) / length


def rest_drop(p: FiberParams, temperature: float) -> float:
    """Fractional drop of the amorphous rigidity at ``temperature`` (the paper's 67 % at 62 C)."""
    _, C_am, _, _ = p.parts(temperature)
    return 1.0 - float(C_am) / ((1.0 - p.crystallinity) * p.C_tot)


__all__ = ["FiberParams", "torque", "free_rotation", "expansion_torque", "rest_drop"]
