"""The straight twisted-annealed fibre in torsion (the specification, section 9), from the scene's effects.

No coil: ``kappa = 0``, ``tau_p = 0``, ``tau = tau_i = Omega/L + tau_00``, rest at ``T_ref``. The
reaction torque at an end rotation ``Omega`` [rad] over a test length ``L`` [m] is the torsional
couple ``T = dU/dtau`` of the scene's strain effects (their ``couples``) with the rest constants
of a straight fibre (the as-made rest of section 4 with ``kappa_p = tau_p = 0``), at the
rigidities of the scene's temperature law. For the paper's two-phase + cubic fibre this is

    K = C (Omega/L + tau_00) + C_am(T) (Omega/L + tau_00 - tau_0) + C_3(T) (Omega/L)^2,
    tau_0 = tau_00 (1 + C / C_am(T_ref)),

so the knowledge of each torsion case stays in its effect. The expansion (swelling) comparator
keeps one phase and lets the radius grow with temperature.
"""

from __future__ import annotations

import math

import numpy as np

from tcpa.effects.assembly import enabled_effects, reference_rigidities, rigidities_at
from tcpa.effects.base import RestEffect, StrainEffect, TermContext
from tcpa.physics.model import rest_constants

#: Relative mismatch above which the torque is not taken as quadratic in the rotation (the
#: free-end rotation is then found numerically).
QUADRATIC_TOL = 1e-9


class StraightFiber:
    """The scene's fibre, straight, in torsion (its strain, rest and temperature effects)."""

    def __init__(self, scene, tau_00: float | None = None):
        self.scene = scene
        self.effects = enabled_effects(scene)
        self.tau_00 = scene.torsion_test.initial_internal_twist if tau_00 is None else float(tau_00)
        # A straight fibre is the helix at alpha_0 = pi/2 with l_0 -> inf: kappa_p = tau_p = 0.
        self.rest = rest_constants(scene, alpha_0=math.pi / 2, l_0=math.inf, tau_00=self.tau_00, effects=self.effects)
        self.ref = reference_rigidities(scene, self.effects)

    def couple(self, twist_rate, temperature):
        """The torsional couple T [N m] at total twist ``twist_rate`` [rad/m] and ``temperature``."""
        T = np.asarray(temperature, dtype=float)
        rig = rigidities_at(self.scene, self.effects, T, self.ref)
        rest = self.rest
        for e in self.effects:
            if isinstance(e, RestEffect):
                rest = e.rest_at(rest, self.scene, T)
        ctx = TermContext(rig=rig, rest=rest, scene=self.scene, temperature=T)
        tau = np.asarray(twist_rate, dtype=float)
        return sum(
            (e.couples(ctx, 0.0, tau, tau).T for e in self.effects if isinstance(e, StrainEffect)), 0.0 * tau + 0.0 * T
        )

    def torque(self, rotation, length: float, temperature):
        """Reaction torque [N m] at end rotation ``rotation`` [rad] of a fibre of ``length`` [m]."""
        return self.couple(np.asarray(rotation, dtype=float) / length + self.tau_00, temperature)

    def free_rotation(self, length: float, temperature):
        """Free-end rotation [rad] at ``temperature``: the root of K = 0 nearest zero.

        Returns ``(rotation, ok)``; ``ok`` is False (and rotation NaN) where no real root exists.
        The torque of the built-in effects is quadratic in the rotation (solved in closed form);
        otherwise the root is bracketed and refined numerically."""
        T = np.asarray(temperature, dtype=float)
        h = 1.0 + abs(self.tau_00)
        K = [self.couple(self.tau_00 + w, T) for w in (-h, 0.0, h, 2 * h)]
        c = K[1]
        b = (K[2] - K[0]) / (2 * h)
        a = (K[2] + K[0] - 2 * K[1]) / (2 * h * h)
        resid = np.abs(a * 4 * h * h + b * 2 * h + c - K[3])
        if np.all(resid <= QUADRATIC_TOL * (np.abs(K[3]) + np.abs(c) + 1e-300)):
            w, ok = _nearest_root(a, b, c)
        else:
            w, ok = self._numeric_root(T)
        return np.where(ok, w * length, np.nan), ok

    def relaxing_rotation(self, length: float, time, temperature):
        """Free-end rotation [rad] along a record in time with the stored twist relaxing (the
        specification, section 16): the amorphous rest twist carried sample by sample
        (:func:`tcpa.effects.twist_relaxation.free_end_path`) at the rigidities of each
        sample's ``temperature`` [C], from the as-made rest at the record's start. Returns
        ``(rotation, ok)``.

        Raises
        ------
        SceneError
            A fibre whose torsional couple is not the two phases' alone (the cubic term, a
            coupling or a rest effect): the free end's path is written for that couple.
        """
        from tcpa.effects.twist_relaxation import TwistRelaxation, free_end_path, free_end_spectrum
        from tcpa.errors import SceneError

        names = {e.name for e in self.effects if isinstance(e, (StrainEffect, RestEffect))}
        if not names <= {"bending", "torsion_two_phase"}:
            raise SceneError(
                f"twist relaxation at a free end needs the two-phase torsion alone; the scene adds "
                f"{', '.join(sorted(names - {'bending', 'torsion_two_phase'}))}"
            )
        (relax,) = [e for e in self.effects if isinstance(e, TwistRelaxation)]
        T = np.asarray(temperature, dtype=float)
        rig = rigidities_at(self.scene, self.effects, T, self.ref)
        C, C_am = float(np.broadcast_to(rig["C"], T.shape).flat[0]), np.broadcast_to(rig["C_am"], T.shape)
        t_r = relax.time_at(self.scene, T)
        weights, ratios = relax.spectrum(self.scene)
        if len(weights) > 1:
            m = free_end_spectrum(float(self.rest["tau_0"]), time, C, C_am, t_r, weights, ratios)
        else:
            m = free_end_path(float(self.rest["tau_0"]), time, C, C_am, t_r)
        tau = C_am * m / (C + C_am)  # the straight fibre's tau_p is 0
        return (tau - self.tau_00) * length, np.isfinite(tau)

    def _numeric_root(self, T):
        from scipy.optimize import brentq

        Tf = np.atleast_1d(T).ravel()
        w = np.full(Tf.shape, np.nan)
        for j, t in enumerate(Tf):
            f = lambda x, t=t: float(self.couple(self.tau_00 + x, t))  # noqa: E731
            for span in (1.0, 10.0, 100.0, 1e3, 1e4):
                lo, hi = -span * (1 + abs(self.tau_00)), span * (1 + abs(self.tau_00))
                if f(lo) * f(hi) <= 0:
                    w[j] = brentq(f, lo, hi, xtol=1e-14)
                    break
        w = w.reshape(np.shape(T))
        return w, np.isfinite(w)


def _nearest_root(a, b, c):
    """The root of a w^2 + b w + c nearest zero (cancellation-free), and where one exists."""
    a, b, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, c)))
    disc = b * b - 4 * a * c
    ok = disc >= 0
    sq = np.sqrt(np.where(ok, disc, 0.0))
    denom = b + np.where(b >= 0, 1.0, -1.0) * sq
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(denom != 0, -2 * c / denom, 0.0)
    return w, ok


def torque(scene, rotation, length: float, temperature):
    """Reaction torque [N m] of the scene's straight fibre (see :class:`StraightFiber`)."""
    return StraightFiber(scene).torque(rotation, length, temperature)


def free_rotation(scene, length: float, temperature):
    """Free-end rotation [rad] and where it exists (see :meth:`StraightFiber.free_rotation`)."""
    return StraightFiber(scene).free_rotation(length, temperature)


def expansion_torque(
    rotation, length: float, temperature, C_ref: float, tau_00: float, beta: float, T_ref: float = 25.0
):
    """Torque of the swelling comparator: one phase, ``C = G J`` with ``J ~ r^4`` and
    ``r = r_ref (1 + beta (T - T_ref))`` at constant G; resting twisted state at tau_00 with a
    torque-free rest at ``T_ref``, so K = C(T) * Omega / L."""
    C = C_ref * (1.0 + beta * (np.asarray(temperature, dtype=float) - T_ref)) ** 4
    return C * np.asarray(rotation, dtype=float) / length


__all__ = ["StraightFiber", "torque", "free_rotation", "expansion_torque"]
