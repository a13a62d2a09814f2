"""Several models in one kernel call (tcpa.solver.many): each result is that of its own call, bit
for bit, and a fit's Jacobian columns evaluated together equal the columns one by one."""

from __future__ import annotations

import numpy as np
import pytest

from tcpa.io.data import read_tensile_csv
from tcpa.physics.model import build_model
from tcpa.scene import load_scene
from tcpa.solver import equilibrium
from tcpa.solver.labelled import VARIABLES
from tcpa.solver.many import equilibria
from tcpa.validation.bounds import LossObjective, bounds, mechanism_overrides, tau00_from_link
from tcpa.validation.datasets import shipped_datasets

#: Every per-point field of a result.
FIELDS = (*VARIABLES, "converged")


def _same(a, b) -> None:
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


def _dma_models():
    sc = load_scene("dma")
    twists = [20.0, 40.0, 400.0]  # the last far from the scene: points fail and fall back
    return [build_model(sc.with_values({"geometry.initial_internal_twist": t})) for t in twists]


@pytest.mark.parametrize("options", [dict(path_axis=-1, fallback=False, path_stop="limit"), dict(path_axis=-1), dict()])
def test_each_result_is_its_own_call(options):
    models = _dma_models()
    T = np.array([[25.0], [45.0], [62.0], [np.nan]])  # a non-finite input: decided before the solve
    F = np.linspace(0.0, 3.0, 40)[None, :]
    many = equilibria([(m, T, {"force": F}) for m in models], **options)
    alone = [equilibrium(m, T, force=F, **options) for m in models]
    for a, b in zip(many, alone, strict=True):
        _same(a, b)
    # the calls differ (the check can fail): the models' helices are not one another's
    assert not np.array_equal(many[0].alpha, many[1].alpha, equal_nan=True)
    statuses = set(np.unique(np.concatenate([r.status.ravel() for r in many])))
    assert len(statuses) >= 2


def test_calls_that_cannot_share_run_alone():
    m = _dma_models()[0]
    T = np.array([[30.0]])
    calls = [(m, T, {"force": np.linspace(0, 1, 5)[None, :]}), (m, T, {"force": np.linspace(0, 1, 7)[None, :]})]
    for a, (mm, t, ld) in zip(equilibria(calls), calls, strict=True):
        _same(a, equilibrium(mm, t, **ld))


@pytest.mark.parametrize("mechanism", ["microstructure", "untwist", "both"])
def test_jacobian_columns_together_equal_one_by_one(mechanism):
    ds = shipped_datasets()[0]
    data = read_tensile_csv(ds.data_path, ds.scene)
    over = mechanism_overrides(mechanism, "normal")
    tau00 = tau00_from_link(ds.scene)
    if tau00 is not None:
        over["geometry.initial_internal_twist"] = tau00
    base = ds.scene.with_values(over)
    obj = LossObjective(base, data, bounds(base, mechanism, "normal"))
    rng = np.random.default_rng(3)
    u0 = rng.uniform(0.2, 0.8, len(obj.names))
    us = [u0] + [u0 + 1e-7 * np.eye(len(u0))[j] for j in range(len(u0))] + [rng.uniform(0, 1, len(u0))]
    together = obj.residuals_many(us)
    for u, r in zip(us, together, strict=True):
        np.testing.assert_array_equal(r, obj.residuals(u))


def _ply_slip_objective():
    """A ply read as its fibres in the slip limit, fitted in the microstructure mechanism: toward
    its bounds many points fail from rest and the continuation saves them."""
    from tcpa.validation.ply import as_ply

    ds = next(d for d in shipped_datasets(every=True) if d.scene.specimen.fibers > 1)
    data = read_tensile_csv(ds.data_path, ds.scene)
    base = as_ply(ds.scene, "slip").with_values(mechanism_overrides("microstructure", "normal"))
    return LossObjective(base, data, bounds(base, "microstructure", "normal"))


def _flat_points(obj, u, over=None):
    """The model of the unit parameters ``u`` of ``obj`` (with scene values ``over``), and every
    point of its fit flat: (model, temperatures [C], load keyword), the recorded loads read as the
    muscle's (the test's slack)."""
    scene = obj.base.with_fitted(obj.scene_values(obj.params(np.asarray(u, float))))
    m = build_model(scene.with_values(over) if over else scene)
    T = np.broadcast_to(np.array(obj.states)[:, None], obj.loads.shape).ravel()
    if obj.data.measured == "strain":
        return m, T, "force", obj.loads.ravel()
    return m, T, "strain", m.muscle_strain(obj.loads).ravel()


#: Unit parameter vectors of :func:`_ply_slip_objective` whose points fall back (found by a search
#: over the bounds' corners; the tests check that they do).
_FALLING_BACK = (
    [0, 0, 1, 0.98, 1, 0.5],
    [0, 0.5, 1, 0, 0.02, 0.5],
    [0.5, 0.5, 0.02, 0, 0.5, 0.98],
    [1, 0.02, 0.98, 0, 0.02, 1],
)


def test_failed_points_of_several_calls_continue_together_as_alone(monkeypatch):
    # Flat calls of different sizes (each its own kernel call) and reference temperatures: every
    # call's failed points go into one homotopy, and each result is its call's.
    import tcpa.solver.continuation as cont

    obj = _ply_slip_objective()
    calls = []
    for u, k, T_ref in zip(_FALLING_BACK, (42, 30, 36, 25), (25.0, 30.0, 25.0, 20.0), strict=True):
        m, Tf, kind, vf = _flat_points(obj, u, {"material.T_ref": T_ref})
        fails = equilibrium(m, Tf, fallback=False, **{kind: vf}).status != 0
        pick = np.sort(np.concatenate([np.flatnonzero(fails), np.flatnonzero(~fails)[: k - fails.sum()]]))
        calls.append((m, Tf[pick], {kind: vf[pick]}))
    alone = [equilibrium(m, T, **ld) for m, T, ld in calls]
    homotopies = []
    real = cont.continuation
    monkeypatch.setattr(cont, "continuation", lambda p, b, *a, **k: homotopies.append(b.T.size) or real(p, b, *a, **k))
    together = equilibria(calls)
    for a, b in zip(together, alone, strict=True):
        _same(a, b)
    # the check can fail: every call fell back, in one homotopy, and each had points it saved
    assert len(homotopies) == 1
    for (m, T, ld), r in zip(calls, together, strict=True):
        first = equilibrium(m, T, fallback=False, **ld).status
        assert ((first != 0) & (r.status == 0)).any()


def test_jacobian_columns_of_a_ply_in_the_slip_limit_equal_one_by_one():
    # Far from its fit most points of a column fall back: the columns' re-solves are continued
    # together, each column as alone.
    obj = _ply_slip_objective()
    u0 = np.array([0.5, 0.5, 0.02, 0.01, 0.5, 0.97])
    us = [u0] + [u0 + 1e-7 * np.eye(len(u0))[j] for j in range(len(u0))]
    together = obj.residuals_many(us)
    for u, r in zip(us, together, strict=True):
        np.testing.assert_array_equal(r, obj.residuals(u))
    m, T, kind, v = _flat_points(obj, u0)
    flat = equilibrium(m, T, fallback=False, **{kind: v})
    assert (flat.status != 0).sum() >= 5  # the points fall back from rest
