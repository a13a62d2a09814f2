"""Fitting the torsion table to a torsion test of the straight fibre (the specification, section 9).

Under the linear temperature law the torque of the two-phase (+ cubic) fibre is linear in five
combinations of its parameters,

    K = (C_tot + zeta_C dT) w - Lambda/(1-Lambda) tau_00 zeta_C dT + (C_3 + zeta_C3 dT) w^2,

with ``w = Omega/L`` and ``dT = T - T_ref``, so a linear least-squares solve gives the exact
optimum there; it starts a nonlinear least-squares polish in the table's own parameters (through
:class:`tcpa.physics.fiber.StraightFiber`, so any temperature law or torsion effect of the scene is the
one fitted), whose Jacobian gives the uncertainties. Fixed-end rows compare torques; free-end
rows beside them compare rotations, each kind weighted by its own noise. A record of free-end
rows only is fitted in rotation by :mod:`tcpa.fitting.free_end`.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import OptimizeResult, least_squares

from tcpa.io.data import TorsionData
from tcpa.physics.fiber import StraightFiber

#: The fitted parameters: dotted scene name -> (symbol, unit).
NAMES = {
    "material.torsional_rigidity": ("C_tot", "N m^2"),
    "material.cubic_torsional_rigidity": ("C_3", "N m^3"),
    "material.amorphous_rigidity_slope": ("zeta_C", "N m^2/C"),
    "material.cubic_rigidity_slope": ("zeta_C3", "N m^3/C"),
    "torsion_test.initial_internal_twist": ("tau_00", "rad/m"),
}


def fitted_names(scene) -> list[str]:
    """The parameters a torsion test fits: C_tot, zeta_C and tau_00, and C_3 and zeta_C3 when
    the scene's fibre has the cubic term."""
    cubic = "C_3" in StraightFiber(scene).ref
    names = ["material.torsional_rigidity", "material.amorphous_rigidity_slope", "torsion_test.initial_internal_twist"]
    if cubic:
        names[1:1] = ["material.cubic_torsional_rigidity"]
        names.append("material.cubic_rigidity_slope")
    return names


def linear_start(scene, data: TorsionData, names: list[str]) -> tuple[dict, str]:
    """The exact least-squares optimum of the linear-law combinations (see the module), and a
    status that says when the data cannot identify tau_00."""
    L = scene.torsion_test.length
    lam = scene.material.crystallinity
    cubic = "material.cubic_torsional_rigidity" in names
    w = data.rotation / L
    dT = data.temperature - scene.material.T_ref
    cols = [w, w * dT, dT] + ([w * w, w * w * dT] if cubic else [])
    kscale = max(np.max(np.abs(data.torque)), 1e-30)
    coef, *_ = np.linalg.lstsq(np.stack(cols, axis=1) / kscale, data.torque / kscale, rcond=None)
    a1, a2, a3 = coef[:3]
    status = "converged"
    if abs(a2) < 1e-300:
        status = "unidentifiable: no temperature dependence in the data (zeta_C = 0), tau_00 undetermined"
    start = {
        "material.torsional_rigidity": a1,
        "material.amorphous_rigidity_slope": a2,
        "torsion_test.initial_internal_twist": (
            (-a3 * (1 - lam) / (lam * a2)) if abs(a2) > 1e-300 else scene.torsion_test.initial_internal_twist
        ),
    }
    if cubic:
        start["material.cubic_torsional_rigidity"] = coef[3]
        start["material.cubic_rigidity_slope"] = coef[4]
    return start, status


def polish(
    scene, data: TorsionData, names: list[str], start: dict, weigh: bool = False
) -> tuple[dict, np.ndarray, OptimizeResult]:
    """Nonlinear least squares from ``start``: (parameters, 1-sigma uncertainties, scipy result).

    Fixed-end rows compare torques. Free-end rows ask the torque at the measured rotation to
    vanish; with ``weigh`` (and both kinds of row) they compare rotations instead, each kind
    divided by its own noise (the RMSE of a first pass in which each is divided by its scale)."""
    L = scene.torsion_test.length
    kscale = max(np.max(np.abs(data.torque)), 1e-30)
    free = ~data.fixed
    both = weigh and free.any() and data.fixed.any()
    x0 = np.array([start[n] for n in names])
    scale = np.where(np.abs(x0) > 0, np.abs(x0), 1.0)

    def fibre(z):
        # An iterate may pass through values a scene would refuse: the fitted scene is validated.
        return StraightFiber(scene.with_fitted(dict(zip(names, z * scale, strict=True)), check=False))

    def parts(z):
        f = fibre(z)
        rK = f.torque(data.rotation[data.fixed], L, data.temperature[data.fixed]) - data.torque[data.fixed]
        with np.errstate(all="ignore"):
            rot, ok = f.free_rotation(L, data.temperature[free])
        rR = np.where(ok, rot - data.rotation[free], 10.0 * max(np.ptp(data.rotation[free]), 1e-9))
        return rK, rR

    if not both:

        def resid(z):
            return (fibre(z).torque(data.rotation, L, data.temperature) - data.torque) / kscale

        sol = least_squares(resid, x0 / scale, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
        s2 = float(np.sum(sol.fun**2)) / max(data.torque.size - len(names), 1)
    else:
        sigma = [kscale, max(float(np.max(np.abs(data.rotation[free]))), 1e-12)]
        z = x0 / scale
        for _ in range(2):  # pass 1 at the data's scales, pass 2 at each kind's own noise

            def resid(z, sigma=sigma):
                rK, rR = parts(z)
                return np.concatenate([rK / sigma[0], rR / sigma[1]])

            sol = least_squares(resid, z, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
            z = sol.x
            rK, rR = parts(z)
            sigma = [max(float(np.sqrt(np.mean(rK**2))), 1e-30), max(float(np.sqrt(np.mean(rR**2))), 1e-30)]
        s2 = float(np.sum(sol.fun**2)) / max(data.torque.size - len(names), 1)
    x = sol.x * scale
    Jp = sol.jac / scale[None, :]
    try:
        sigma_x = np.sqrt(np.clip(np.diag(np.linalg.inv(Jp.T @ Jp) * s2), 0, None))
    except np.linalg.LinAlgError:
        sigma_x = np.full(len(names), np.inf)
    return dict(zip(names, map(float, x), strict=True)), sigma_x, sol
