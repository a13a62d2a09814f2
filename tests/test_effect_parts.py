"""What a set of effects holds by kind (its rigidity specs, temperature laws, section effects
and rest hooks) is derived once per set and shared by every model, check and solve of it
(tcpa.physics.effects.assembly.parts_of): read-only, the same for another list of the same
effects, and equal to what is derived afresh."""

import pytest

import tcpa
from tcpa.io.paths import experiments_dir
from tcpa.physics.effects import assembly
from tcpa.physics.effects.base import RestEffect, SectionEffect, StrainEffect, TemperatureLaw

CONFIGS = experiments_dir().parent / "scenes"


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.toml")), ids=lambda p: p.stem)
def test_the_parts_of_a_set_of_effects_are_those_derived_afresh(path):
    effects = assembly.enabled_effects(tcpa.load_scene(path))
    specs = assembly.rigidity_specs(effects)
    assert dict(specs) == {r.name: r for e in effects if isinstance(e, StrainEffect) for r in e.rigidities}
    laws = [e for e in effects if isinstance(e, TemperatureLaw)]
    assert assembly.temperature_law(effects) is (laws[0] if laws else None)
    hooks = [e for e in effects if isinstance(e, (StrainEffect, RestEffect))]
    assert list(assembly.rest_hooks(effects)) == sorted(hooks, key=lambda e: e.rest_order)
    assert list(assembly.parts_of(effects).sections) == [e for e in effects if isinstance(e, SectionEffect)]


def test_the_parts_are_kept_per_set_and_read_only():
    scene = tcpa.load_scene(CONFIGS / "supercoil.toml")
    effects = assembly.enabled_effects(scene)
    again = assembly.enabled_effects(scene)  # another list of the same effects
    assert again is not effects
    assert assembly.rigidity_specs(effects) is assembly.rigidity_specs(again)
    with pytest.raises(TypeError):
        assembly.rigidity_specs(effects)["B"] = None  # type: ignore[index]
    other = assembly.enabled_effects(tcpa.load_scene(CONFIGS / "dma.toml"))
    assert [e.name for e in other] != [e.name for e in effects]
    assert assembly.parts_of(other).effects == tuple(other)  # each set its own
    assert assembly.parts_of(effects).effects == tuple(effects)
