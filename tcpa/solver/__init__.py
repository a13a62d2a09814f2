"""The equilibrium solver of the uniform helix.

:func:`~tcpa.solver.api.equilibrium` solves every point of broadcast loads and temperatures and
returns an :class:`~tcpa.solver.result.EquilibriumResult` with per-point convergence, stability
and :class:`~tcpa.solver.status.Status`.

============================  =================================================================
module                        what it holds
============================  =================================================================
:mod:`.api`                   :func:`~tcpa.solver.api.equilibrium`
:mod:`.result`                :class:`~tcpa.solver.result.EquilibriumResult`
:mod:`.status`                :class:`~tcpa.solver.status.Status`, the per-point outcome codes
:mod:`.problem`               the low-level problem: :class:`~.problem.Problem`, batches, one
                              call of the kernel
:mod:`.grid`                  the inputs as groups x steps, statuses decided before the solve
:mod:`.many`                  :func:`~tcpa.solver.many.equilibria`: several models in one
                              call of the kernel (a fit's Jacobian columns)
:mod:`.continuation`          the fallback from the unloaded rest state
:mod:`.params`                the kernel's parameters, packed by how they vary
:mod:`.labelled`              named dimensions, coordinates and units
:mod:`.kernel`                the compiled kernel: generated from the effects, static numerics
============================  =================================================================
"""

from tcpa.solver.api import equilibrium
from tcpa.solver.result import DEFAULT_TOL, EquilibriumResult
from tcpa.solver.status import Status

__all__ = ["DEFAULT_TOL", "EquilibriumResult", "Status", "equilibrium"]
