"""A fit's plan (tcpa.fitting.plan) against the present path: the same predictions, statuses and
residuals, bit for bit, on every shipped fit's objective and on generated scenes; the plan is
the path an objective takes, and a structure it does not hold runs the present path."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import CONFIGS, ROOT
from test_effect_plugin import ExtraBending

import tcpa
from tcpa.effects import Option, Quantities, registered, scene_field
from tcpa.effects.base import ProtocolEffect, RestEffect, SectionEffect, TemperatureLaw
from tcpa.fitting.objective import Objective, free_parameters
from tcpa.io.data import TensileData, read_tensile_csv
from tcpa.scene import SceneError, load_scene
from tcpa.scene.cases import ALL_CASES, case_of
from tcpa.testing.scenegen import RngDraw, generate
from tcpa.validation import shipped_datasets
from tcpa.validation.bounds import READINGS, LossObjective
from tcpa.validation.scoring import bounds, mechanism_overrides


def _twin(obj, plan: bool, compiled: bool = False):
    """A twin of ``obj`` that evaluates on the present path (``plan`` off), on the plan with the
    effects' hooks, or on the compiled plan."""
    twin = type(obj).__new__(type(obj))
    twin.__dict__.update(obj.__getstate__())
    twin.use_plan, twin.use_compiled = plan, compiled
    return twin


def _present(obj):
    return _twin(obj, False)


def _same(obj, us, compiled: bool = True):
    """Assert the plan's (with its hooks, and compiled where ``compiled``) predictions, statuses
    and residuals equal the present path's at every unit vector of ``us`` (one call each, of every
    state and of some states alone, and the whole set as a Jacobian's columns); returns how many
    points the paths left to the present path's stage 2, and whether the compiled plan ran
    (where its hooks can be traced and the fixed inputs leave every point to the solve; else the
    plan with its hooks does)."""
    present = _twin(obj, False)
    assert present.path == "python"
    plans = [_twin(obj, True, False)] + ([_twin(obj, True, True)] if compiled else [])
    assert plans[0].path == "plan"
    ran = compiled and plans[1].path == "compiled"
    left = 0
    for u in us:
        p = obj.params(u)
        a, sa = present.predict(p)
        ab, sab = present.predict(p, exact=False)
        for plan in plans:
            b, sb = plan.predict(p)
            np.testing.assert_array_equal(b, a)
            np.testing.assert_array_equal(sb, sa)
            b, sb = plan.predict(p, exact=False)  # a lower bound's (the paths alone)
            np.testing.assert_array_equal(b, ab)
            np.testing.assert_array_equal(sb, sab)
        # Some states alone (the optuna route's first state, then the others).
        for which in ([0], list(range(1, len(obj.states))), [len(obj.states) - 1]):
            if not which:
                continue
            a_s, sa_s = present.predict(p, states=which)
            for plan in plans:
                b_s, sb_s = plan.predict(p, states=which)
                np.testing.assert_array_equal(b_s, a_s)
                np.testing.assert_array_equal(sb_s, sa_s)
        left += int(np.sum(sa != 0))
        v = present.value(p)
        for cap in (0.0, 0.5 * v, v, np.inf):  # a value above a cap: from the stages needed
            want = present.value_above(p, cap)
            for plan in plans:
                assert plan.value_above(p, cap) == want
    ras = present.residuals_many(us)
    for plan in plans:
        for ra, rb in zip(ras, plan.residuals_many(us), strict=True):
            np.testing.assert_array_equal(rb, ra)
        np.testing.assert_array_equal(plan.residuals(us[0]), present.residuals(us[0]))
    return left, ran


def _units(n, k, seed):
    rng = np.random.default_rng(seed)
    # A random vector first: the plan learns nothing from the middle of the box (where a
    # symmetric coupling bound puts the constant at zero) that a later vector could contradict.
    return [rng.random(n), np.full(n, 0.5), np.zeros(n), np.ones(n)] + [rng.random(n) for _ in range(k)]


@pytest.mark.parametrize("reading", READINGS)
@pytest.mark.parametrize("mechanism", ["untwist", "microstructure", "both"])
def test_every_validation_objective_equals_the_present_path(mechanism, reading):
    """Each shipped real dataset's objective under each mechanism and reading; the corners of the
    box (every parameter at a bound) included."""
    for ds in shipped_datasets():
        base = ds.scene.with_values(mechanism_overrides(mechanism, reading))
        obj = LossObjective(base, read_tensile_csv(ds.data_path, ds.scene), bounds(base, mechanism, reading))
        assert _same(obj, _units(len(obj.names), 6, 1))[1]  # compiled


@pytest.mark.parametrize("case", ALL_CASES)
def test_every_fit_coupling_case_equals_the_present_path(dma, case):
    """The six cases of fit-coupling on the shipped SYNTHETIC DMA record."""
    data = read_tensile_csv(ROOT / "experiments" / "synthetic-dma-B2.csv", dma)
    obj = Objective(dma, data, case)
    assert _same(obj, _units(len(obj.names), 4, 2))[1]  # compiled


def _generated_objective(seed: int):
    """An objective on a generated scene (every option drawn, tcpa.testing.scenegen) with its
    points as the data's rows (SYNTHETIC values: the model's own at the drawn values, so the
    residuals are zero there), freeing the case's parameters and the bending rigidity."""
    case = generate(RngDraw(np.random.default_rng(seed)))
    try:
        scene = load_scene(CONFIGS / "dma.toml", case.overrides)
        free = free_parameters(scene, case_of(scene))
    except SceneError:
        return None
    load = np.where(np.isfinite(case.load), case.load, 0.0)
    T = np.round(case.temperature, 0)
    r = tcpa.equilibrium(scene, T, **({"force": load} if scene.boundary.axial == "force" else {"strain": load}))
    measured = "strain" if scene.boundary.axial == "force" else "force"
    values = np.where(r.converged, r.strain if measured == "strain" else r.force, 0.0)
    strain = values if measured == "strain" else load
    force = load if measured == "strain" else values
    data = TensileData(None, T, strain, force, measured, "force_N")
    B = scene.material.bending_rigidity
    free["material.bending_rigidity"] = (0.3 * B, 3.0 * B)
    return Objective(scene, data, None, free=free)


def _generated(n: int, seed0: int) -> tuple[int, int, int, int]:
    """(scenes drawn, loaded, compiled, points left to stage 2) over ``n`` generated scenes."""
    made = ran = left = 0
    for seed in range(seed0, seed0 + n):
        obj = _generated_objective(seed)
        if obj is None:
            continue
        made += 1
        k, c = _same(obj, _units(len(obj.names), 2, seed))
        left, ran = left + k, ran + c
    return n, made, ran, left


@pytest.mark.parametrize("seed0", [0, 20])
def test_generated_scenes_equal_the_present_path(seed0):
    """40 generated scenes in all (two halves, each under the default tier's 5 s)."""
    n, made, ran, left = _generated(20, seed0)
    assert made >= n // 2  # most drawn scenes load
    assert ran >= made // 2  # most compile (the others have points flagged before any solve)
    assert left > 0  # and some points took the present path's stage 2 (no equilibrium on a path)


@pytest.mark.heavy
def test_a_thousand_generated_scenes_equal_the_present_path():
    n, made, ran, left = _generated(1000, 1000)
    assert made >= n // 2
    assert ran >= made // 2
    assert left > 0


def test_an_inadmissible_vector_is_a_flag(dma):
    """A parameter vector that makes a rigidity non-positive over the range is every row's
    penalty on both paths (no exception)."""
    data = read_tensile_csv(ROOT / "experiments" / "synthetic-dma-B2.csv", dma)
    slope = dma.material.bending_rigidity / (dma.temperatures.actuation - dma.material.T_ref)
    free = {"material.bending_rigidity_slope": (-3.0 * slope, 0.0)}
    obj = Objective(dma, data, None, free=free)
    r = obj.residuals(np.zeros(1))
    assert obj.path == "compiled"
    for twin in (_present(obj), _twin(obj, True, False)):
        np.testing.assert_array_equal(r, twin.residuals(np.zeros(1)))
    np.testing.assert_allclose(np.abs(r), obj.penalty * obj.weights)


def test_a_structural_value_freed_runs_the_present_path(dma):
    """A freed value of a table that selects the structure (the model's switches) is one no plan
    holds: the objective says so and runs the present path."""
    data = read_tensile_csv(ROOT / "experiments" / "synthetic-dma-B2.csv", dma)
    obj = Objective(dma, data, None, free={"model.softening_lag": (0.0, 5.0)})
    assert obj.plan is None and obj.path == "python"
    assert np.isfinite(obj.residuals(np.full(1, 0.5))).all()


def test_an_objective_pickles_without_its_plan(dma):
    """A plan writes its scene in place and is the process's own: a pickled objective leaves it
    and finalizes its own."""
    import pickle

    data = read_tensile_csv(ROOT / "experiments" / "synthetic-dma-B2.csv", dma)
    obj = Objective(dma, data, "B1")
    u = np.full(len(obj.names), 0.3)
    before = obj.residuals(u)
    assert obj._plan
    again = pickle.loads(pickle.dumps(obj))
    assert again._plan is None
    np.testing.assert_array_equal(again.residuals(u), before)


# -- effects written outside the package: one of each kind a fit's evaluation asks --------------


class _GainedForce(ProtocolEffect):
    """A load cell read with a gain: the test records ``g F`` of a force ``F`` (a protocol
    effect with a fitted value)."""

    name = "force_gain"
    fields = (scene_field("protocol.force_gain", float, 1.0, "-", "gain of the load cell", gt=0),)

    def recorded_force(self, force, scene):
        return scene.protocol.force_gain * np.asarray(force, dtype=float)


class _ShiftedRest(RestEffect):
    """The amorphous rest twist shifted by a fitted constant (a rest effect)."""

    name = "rest_shift"
    fields = (scene_field("material.rest_shift", float, 0.0, "rad/m", "shift of tau_0"),)

    def rest_at(self, rest, scene, temperature):
        out = rest.copy()
        if "tau_0" in out:
            out["tau_0"] = out["tau_0"] + scene.material.rest_shift
        return out


class _ScaledSection(SectionEffect):
    """Every rigidity of the rod a fitted factor of its parts' (a section effect)."""

    name = "scaled_section"
    fields = (scene_field("material.section_factor", float, 1.0, "-", "rigidities of the rod over its parts'", gt=0),)

    def section(self, scene, rig, specs):
        return Quantities({k: scene.material.section_factor * v for k, v in rig.items()})


class _FlooredLaw(TemperatureLaw):
    """The linear law with each rigidity floored at a tenth of its T_ref value: a law that
    branches on the values (``np.maximum``), which the trace cannot follow."""

    name = "floored_softening"
    law = "floored"
    fields = (Option("model.softening_law", "floored", "linear, floored at a tenth"),)

    def soften(self, scene, temperature, ref, specs):
        dT = np.asarray(temperature, dtype=float) - scene.material.T_ref
        out = ref.copy()
        for name, spec in specs.items():
            if spec.group in scene.model.softening:
                slope = getattr(scene.material, f"{spec.group}_rigidity_slope")
                out[name] = np.maximum(ref[name] + slope * dT, 0.1 * ref[name])
        return out


PLUGINS = {
    # effect, its scene values, the fitted value and its bounds, the path its fit takes
    "strain": (
        ExtraBending,
        {
            "model.extra": ["extra_bending"],
            "model.softening": ["bending", "amorphous", "cubic", "extra_bending"],
            "material.extra_bending_rigidity": 7.5e-5,
            "material.extra_bending_rigidity_slope": -4e-7,
        },
        ("material.extra_bending_rigidity", (1e-5, 2e-4)),
        "compiled",
    ),
    "protocol": (_GainedForce, {"model.extra": ["force_gain"]}, ("protocol.force_gain", (0.8, 1.2)), "compiled"),
    "rest": (_ShiftedRest, {"model.extra": ["rest_shift"]}, ("material.rest_shift", (-50.0, 50.0)), "compiled"),
    "section": (
        _ScaledSection,
        {"model.extra": ["scaled_section"]},
        ("material.section_factor", (0.5, 2.0)),
        "compiled",
    ),
    "temperature": (
        _FlooredLaw,
        {"model.softening_law": "floored"},
        ("material.bending_rigidity_slope", (-8e-6, 0.0)),
        "plan",
    ),
}


@pytest.mark.parametrize("kind", list(PLUGINS))
def test_a_plugin_of_each_kind_runs_the_path_it_can(kind):
    """A plugin effect of each kind, with a value of its own fitted: its hooks traced where they
    can be (the compiled plan), else run on the plan; equal to the present path either way, and
    the objective says which ran."""
    cls, over, (name, bounds_), path = PLUGINS[kind]
    with registered(cls):
        scene = load_scene(CONFIGS / "dma.toml", {"boundary.axial": "displacement", "model.slack": True, **over})
        data = read_tensile_csv(ROOT / "experiments" / "synthetic-dma-B2.csv", scene)
        free = {name: bounds_, "protocol.slack": (0.0, 0.05), "geometry.initial_internal_twist": (0.0, 500.0)}
        obj = Objective(scene, data, None, free=free)
        left, ran = _same(obj, _units(3, 3, 7))
        assert obj.path == path and ran == (path == "compiled")


SHIPPED_COILS = ["coated-thread", "dma", "joule", "monocoil-1mm", "monocoil", "supercoil", "water"]


@pytest.mark.parametrize("control", ["force", "displacement"])
@pytest.mark.parametrize("name", SHIPPED_COILS)
def test_every_shipped_coil_scene_equals_the_present_path(name, control):
    """Each shipped coil scene under each axial control, fitted to SYNTHETIC rows of its own
    model (two temperatures of its range, six loads each) with its rigidities, their slopes and
    its stored twist free: the compiled plan against the present path."""
    scene = load_scene(CONFIGS / f"{name}.toml", {"boundary.axial": control})
    lo, hi = scene.temperature_range
    T = np.repeat([lo, 0.5 * (lo + hi)], 6)
    if control == "force":
        load = np.tile(np.linspace(0.0, 0.05, 6), 2)
        r = tcpa.equilibrium(scene, T, force=load)
        data = TensileData(None, T, np.where(r.converged, r.strain, 0.0), load, "strain", "force_N")
    else:
        load = np.tile(np.linspace(0.0, 0.02, 6), 2)
        r = tcpa.equilibrium(scene, T, strain=load)
        data = TensileData(None, T, load, np.where(r.converged, r.force, 0.0), "force", "force_N")
    m = scene.material
    free = {
        "material.bending_rigidity": (0.5 * m.bending_rigidity, 2.0 * m.bending_rigidity),
        "material.torsional_rigidity": (0.5 * m.torsional_rigidity, 2.0 * m.torsional_rigidity),
        "geometry.initial_internal_twist": (0.0, 2.0 * max(scene.geometry.initial_internal_twist, 100.0)),
    }
    obj = Objective(scene, data, None, free=free)
    assert _same(obj, _units(len(free), 3, 11))[1]  # compiled


@pytest.mark.parametrize("case", ["B2", "C2"])
def test_a_unit_vector_maps_to_the_parameters_numpy_scalars_give(dma, case):
    """:meth:`Objective.params` on Python floats gives the values that the same operations on
    numpy scalars give (its earlier form), bit for bit, on the linear and the asinh scales."""
    obj = Objective(dma, read_tensile_csv(ROOT / "experiments" / "synthetic-dma-B2.csv", dma), case)
    assert any(n in obj._ASINH for n in obj.names)
    us = np.random.default_rng(4).random((200, len(obj.names))) * 1.2 - 0.1
    us[0, 0] = -0.0
    assert obj.params_many(us) == [obj.params(u) for u in us]  # (a Jacobian's columns: as arrays)
    for u in us:
        got = obj.params(u)
        uc = np.clip(u, 0.0, 1.0)
        for j, n in enumerate(obj.names):
            lo, hi = obj.lo[j], obj.hi[j]
            if n in obj._ASINH:
                c = obj._scale(j)
                a, b = np.arcsinh(lo / c), np.arcsinh(hi / c)
                want = float(min(max(c * np.sinh(a + uc[j] * (b - a)), lo), hi))
            else:
                want = float(lo + uc[j] * (hi - lo))
            assert got[n] == want
