"""The per-point floor of the solver: what a solve cannot cost less than."""

from __future__ import annotations

import time

from tcpa.physics.model import Model, build_model
from tcpa.scene import Scene
from tcpa.solver.grid import controlled, input_shape, pack_grid, prepare_grid
from tcpa.solver.problem import Outputs, Problem


def floor_evaluations(scene: Scene | Model, temperature, force=None, strain=None) -> tuple[float, Outputs]:
    """The per-point floor of :func:`~tcpa.solver.api.equilibrium`: the kernel's ``floor`` on the same
    points, one evaluation of the balance equations and their Jacobian and one 3x3 Newton solve
    per point from the as-made rest, no Newton logic. Returns (wall time [s], the outputs:
    ``alpha``, ``l`` and ``tau_i`` hold the scaled start plus the step, ``residual`` the balance
    norm at the start)."""
    model = controlled(scene if isinstance(scene, Model) else build_model(scene), force, strain)
    p = Problem(model)
    shape = input_shape(model.scene, temperature, force, strain, None, None, None)
    g = prepare_grid(model, temperature, force, strain, None, None, None, None, shape, None)
    P = pack_grid(p, g)
    out = Outputs.empty(g.n, False)
    t0 = time.perf_counter()
    p.kernel.floor(int(g.S), P.args, p.flags, out.kernel, out.counts)
    return time.perf_counter() - t0, out
