"""The per-point floor of the solver (the benchmark's reference): it evaluates what the solver
evaluates at a point's start, and its step is the Newton step of those derivatives, computed
here independently with numpy."""

import numpy as np

import tcpa
from tcpa.benchmark.floor import floor_evaluations
from tcpa.physics.model import build_model
from tcpa.solver.grid import controlled, input_shape, pack_grid, prepare_grid
from tcpa.solver.problem import Problem, run_kernel


def test_the_floor_is_one_evaluation_and_one_newton_step_at_the_start():
    sc = tcpa.load_scene(
        "dma", {"model.torsion": "C", "model.coupling": 2, "coupling.B_C2": 1e-8, "boundary.torsion": "free"}
    )
    T = np.linspace(25.0, 62.0, 3)[:, None]
    F = np.linspace(0.1, 2.0, 4)[None, :]
    _, out = floor_evaluations(sc, T, force=F)
    # The solver inspecting the same starts without iterating gives the same balance norms.
    model = controlled(build_model(sc), F, None)
    p = Problem(model)
    shape = input_shape(sc, T, F, None, None, None, None)
    g = prepare_grid(model, T, F, None, None, None, None, None, shape, None)
    inspect = run_kernel(p, pack_grid(p, g), g.n, g.S, False, 1e-10, 0)
    np.testing.assert_allclose(out.residual, inspect.residual, rtol=1e-14)
    # The step: the free system of the kernel's derivatives at the start, solved by numpy.
    b = g.batch()
    y = p.start(b)
    grad, H, _, _ = p.derivatives(y, b)
    assert list(p.free) == [0, 1, 2]  # a free end under force control: all three coordinates
    for i in range(g.n):
        d = np.linalg.solve(H[:, :, i], -grad[:, i])
        np.testing.assert_allclose([out.alpha[i], out.l[i], out.tau_i[i]], y[:, i] + d, rtol=1e-9, atol=1e-12)
