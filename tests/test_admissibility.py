"""A fit's inadmissible parameter vectors are a flag (tcpa.effects.assembly.admissibility),
never a caught error: a rule a scene breaks gives the fit's penalty, any other error is raised."""

import numpy as np
import pytest

from tcpa.effects import assembly
from tcpa.errors import SceneError
from tcpa.fitting import objective as O
from tcpa.io.data import read_tensile_csv
from tcpa.io.paths import experiments_dir

SOFT = {"material.amorphous_rigidity_slope": -1.0}  # the amorphous rigidity negative past 25 C


@pytest.fixture
def obj(dma):
    return O.Objective(dma, read_tensile_csv(experiments_dir() / "synthetic-dma-B2.csv", dma), "B2")


def test_admissibility_says_why_and_check_scene_raises_the_same(dma):
    bad = dma.with_fitted(SOFT, check=False)
    effects, why = assembly.admissibility(bad)
    assert effects and why is not None and "amorphous_rigidity_slope" in why and "is not positive" in why
    with pytest.raises(SceneError) as e:
        assembly.check_scene(bad)
    assert str(e.value) == why
    assert assembly.admissibility(dma) == (assembly.enabled_effects(dma), None)


def test_an_inadmissible_vector_gets_the_penalty(obj, monkeypatch):
    u = np.full(len(obj.names), 0.5)
    good = obj.value(obj.params(u))
    monkeypatch.setattr(obj, "scene_values", lambda params: {**O.Objective.scene_values(obj, params), **SOFT})
    assert obj._model(obj.params(u)) is None
    pen = obj.value(obj.params(u))
    assert np.isfinite(pen) and pen > good
    assert pen == float(sum(obj._errors(obj._no_scene()[0])))  # the penalty of no scene


@pytest.mark.parametrize("path", ["python", "plan", "compiled"])
def test_a_bug_in_the_model_is_raised_not_a_penalty(obj, monkeypatch, path):
    def broken(*a, **k):
        raise ValueError("operands could not be broadcast together")

    if path == "python":
        obj.use_plan = False
        monkeypatch.setattr(O, "build_model", broken)
    elif path == "plan":
        import tcpa.fitting.plan as plan

        obj.use_compiled = False
        monkeypatch.setattr(plan, "Model", broken)
    else:
        import tcpa.fitting.compiled as compiled

        monkeypatch.setattr(compiled, "run_kernel", broken)
    assert obj.path == path
    with pytest.raises(ValueError, match="broadcast"):
        obj.value(obj.params(np.full(len(obj.names), 0.5)))
