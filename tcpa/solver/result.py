"""The result of :func:`~tcpa.solver.api.equilibrium`: equilibria at every point of the broadcast
inputs, with per-point convergence, stability and status."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tcpa.solver import labelled
from tcpa.solver.status import Status

#: Default tolerance on the largest balance equation over its moment scale. Newton converges
#: quadratically, so the last iteration costs little; ``tcpa accuracy`` measures the curve
#: behind this choice.
DEFAULT_TOL = 1e-10


@dataclass
class EquilibriumResult:
    """Equilibria at every point, with per-point convergence, stability and status.

    Attributes
    ----------
    alpha : numpy.ndarray
        Helix angle [rad].
    l : numpy.ndarray
        Fibre length per coil over 2 pi [m].
    tau_i : numpy.ndarray
        Internal twist [rad/m].
    torque : numpy.ndarray
        End torque [N m] (the reaction on a clamped end).
    force : numpy.ndarray
        Axial force [N] (the reaction under displacement control).
    strain : numpy.ndarray
        Strain from the gauge state [-].
    temperature : numpy.ndarray
        Temperature of each point [C].
    converged : numpy.ndarray
        Whether the balance equations hold at the returned helix (statuses converged or fold).
    residual : numpy.ndarray
        Largest balance equation over the magnitudes of its own terms plus the elastic moment
        scale [-] (+inf where there is no equilibrium).
    iterations : numpy.ndarray
        Newton iterations, continuation included.
    stable : numpy.ndarray
        Whether the equilibrium is a minimum of the energy in the free directions.
    min_eigenvalue : numpy.ndarray
        Smallest eigenvalue of the scaled Hessian in the free directions [-] (+inf when no
        direction is free).
    status : numpy.ndarray
        :class:`~tcpa.solver.status.Status` codes (int8).
    fiber_area : float
        Fibre cross-section [m^2].
    tol : float
        The tolerance the points were solved to [-].
    free : tuple of int
        The free coordinates of the boundary conditions (0: alpha, 1: l, 2: link).
    dims : tuple of str
        Names of the dimensions, after the inputs that vary along them.
    coords : dict
        The coordinates of the dimensions.
    """

    alpha: np.ndarray
    l: np.ndarray
    tau_i: np.ndarray
    torque: np.ndarray
    force: np.ndarray
    strain: np.ndarray
    temperature: np.ndarray
    converged: np.ndarray
    residual: np.ndarray
    iterations: np.ndarray
    stable: np.ndarray
    min_eigenvalue: np.ndarray
    status: np.ndarray
    fiber_area: float = float("nan")
    tol: float = DEFAULT_TOL
    free: tuple[int, ...] = field(default=())
    dims: tuple[str, ...] = field(default=())
    coords: dict[str, Any] = field(default_factory=dict)

    @property
    def twist(self) -> np.ndarray:
        """The fibre's total twist ``tau = tau_i + sin(alpha)/l`` [rad/m] (the specification,
        section 1)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.tau_i + np.sin(self.alpha) / self.l

    @property
    def statuses(self) -> np.ndarray:
        """The status of every point as :class:`~tcpa.solver.status.Status` members (an
        object array)."""
        return np.vectorize(Status, otypes=[object])(self.status)

    def to_xarray(self) -> Any:
        """An ``xarray.Dataset`` with named dimensions, coordinates, units and CF status flags."""
        return labelled.to_xarray(self)

    def to_dataframe(self) -> Any:
        """A tidy ``pandas.DataFrame``: one row per point."""
        return labelled.to_dataframe(self)


def empty_result(shape: tuple, fiber_area: float, tol: float, free: tuple[int, ...]) -> EquilibriumResult:
    """The result of a batch with no points (every array of ``shape``, which has a zero)."""
    f, i, b = np.empty(shape), np.zeros(shape, dtype=np.int64), np.zeros(shape, dtype=bool)
    return EquilibriumResult(
        alpha=f,
        l=f.copy(),
        tau_i=f.copy(),
        torque=f.copy(),
        force=f.copy(),
        strain=f.copy(),
        temperature=f.copy(),
        converged=b,
        residual=f.copy(),
        iterations=i,
        stable=b.copy(),
        min_eigenvalue=f.copy(),
        status=np.zeros(shape, dtype=np.int8),
        fiber_area=fiber_area,
        tol=tol,
        free=free,
    )
