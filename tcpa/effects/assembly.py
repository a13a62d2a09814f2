"""What is assembled from the registered effects: the scene fields they declare, the effects a
scene calls for, and the rigidities at a temperature (the scene's checks and the model share
these, so each rule is written once)."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from tcpa.effects import fn
from tcpa.effects.base import (
    Option,
    Quantities,
    RestEffect,
    Rigidity,
    SceneField,
    SectionEffect,
    StrainEffect,
    TemperatureLaw,
)
from tcpa.effects.registry import EFFECTS, LOADS, version
from tcpa.errors import SceneError

#: What :func:`softening_groups` derives from the registered parts,
#: kept per registry version (they are asked at every model and solve; the parts do not change
#: without a new version).
_DERIVED: dict = {}


def _derived(key, build):
    """``build()`` kept under ``key`` for the registry's current version."""
    v = version()
    if _DERIVED.get("version") != v:
        _DERIVED.clear()
        _DERIVED["version"] = v
    hit = _DERIVED.get(key)
    if hit is None:
        hit = _DERIVED[key] = build()
    return hit


def enabled_effects(scene) -> list:
    """The effects the scene calls for, in registry order (``[model] extra`` must name
    registered effects)."""
    names = EFFECTS.names()
    for name in getattr(scene.model, "extra", ()):
        if name not in names:
            raise SceneError(
                f"model.extra names {name!r}, which is not a registered effect (registered: {', '.join(names)})"
            )
    return [e for e in EFFECTS.all() if e.enabled(scene)]


def softening_groups() -> dict[str, str]:
    """Softening group -> unit of its rigidities, over every registered strain effect."""
    return dict(_derived("softening_groups", _softening_groups))


def _softening_groups() -> dict[str, str]:
    out: dict[str, str] = {}
    for e in EFFECTS.all():
        for r in getattr(e, "rigidities", ()):
            if r.group is not None:
                out.setdefault(r.group, r.unit)
    return out


def scene_fields() -> list[SceneField | Option]:
    """Every scene field and option the registered effects and loads declare (a temperature law
    adds its fields per softening group)."""
    out: list = []
    groups = softening_groups()
    for part in (*EFFECTS.all(), *LOADS.all()):
        out += list(part.fields)
        if isinstance(part, TemperatureLaw):
            for g, unit in groups.items():
                out += list(part.group_fields(g, unit))
    return out


class EffectParts(NamedTuple):
    """What a set of effects holds by kind, derived once per set (:func:`parts_of`)."""

    effects: tuple  # kept, so that the ids of the key stay theirs
    specs: Mapping[str, Rigidity]
    laws: tuple
    sections: tuple
    rest_hooks: tuple


#: :func:`parts_of` by the ids of the effects (an effect's kind and declarations are its class's).
_PARTS: dict[tuple, EffectParts] = {}
#: The sequence of effects :func:`parts_of` was last asked for, and its parts (a set of effects is
#: never changed in place: a model's are fixed).
_LAST_PARTS: tuple = (None, None)


def parts_of(effects) -> EffectParts:
    """The rigidity specs, temperature laws, section effects and rest hooks (in rest order) of
    ``effects``, kept per set: every model, check and solve asks for them several times."""
    global _LAST_PARTS
    last = _LAST_PARTS
    if last[0] is effects:  # the same list as the last call (a model's own, asked again)
        return last[1]
    key = tuple(map(id, effects))
    hit = _PARTS.get(key)
    if hit is None:
        held = tuple(effects)
        specs = {r.name: r for e in held if isinstance(e, StrainEffect) for r in e.rigidities}
        hit = _PARTS[key] = EffectParts(
            held,
            MappingProxyType(specs),
            tuple(e for e in held if isinstance(e, TemperatureLaw)),
            tuple(e for e in held if isinstance(e, SectionEffect)),
            tuple(sorted((e for e in held if isinstance(e, (StrainEffect, RestEffect))), key=lambda e: e.rest_order)),
        )
    _LAST_PARTS = (effects, hit)
    return hit


def rigidity_specs(effects) -> Mapping[str, Rigidity]:
    """The rigidities the strain effects of ``effects`` declare, by name (read-only)."""
    return parts_of(effects).specs


def rest_hooks(effects) -> tuple:
    """The strain and rest effects of ``effects`` in the order they set rest constants."""
    return parts_of(effects).rest_hooks


def reference_rigidities(scene, effects) -> Quantities:
    """The rigidities of the effects at T_ref (NaN where the scene leaves one unset)."""
    out = Quantities()
    for name, r in rigidity_specs(effects).items():
        v = r.reference(scene)
        out[name] = np.nan if v is None else fn.number(v)
    return out


def temperature_law(effects) -> TemperatureLaw | None:
    laws = parts_of(effects).laws
    if len(laws) > 1:
        raise SceneError(f"more than one temperature law is enabled: {', '.join(e.name for e in laws)}")
    return laws[0] if laws else None


def section_rigidities(scene, effects, rig: Quantities, specs=None) -> Quantities:
    """The rod's rigidities from its parts' ``rig`` (the section effects; ``rig`` itself without
    one): a ply's from its fibres'."""
    parts = parts_of(effects)
    specs = parts.specs if specs is None else specs
    for e in parts.sections:
        rig = e.section(scene, Quantities(rig), specs)
    return rig


def rigidities_at(scene, effects, temperature, ref: Quantities | None = None) -> Quantities:
    """The rigidities at ``temperature`` [C] (any shape): the reference values changed by the
    enabled temperature law (constants without one), then by the section effects (a ply's
    rigidities from its fibres')."""
    specs = rigidity_specs(effects)
    ref = reference_rigidities(scene, effects) if ref is None else ref
    T = np.asarray(temperature, dtype=float)
    law = temperature_law(effects)
    out = law.soften(scene, T, ref, specs) if law is not None else ref
    out = section_rigidities(scene, effects, out, specs)
    zero = 0.0 * T
    return Quantities({k: fn.values(v) + zero for k, v in out.items()})


#: Points of the temperature range at which the positivity of the rigidities is checked under a
#: law that need not be monotone (a monotone law: its ends).
RANGE_POINTS = 33


def admissibility(scene) -> tuple[list, str | None]:
    """The enabled effects (:func:`enabled_effects`) and, when the scene breaks a rule that
    spans effects, the reason (None: admissible). The rules: known softening groups, each
    enabled effect's own rules (:meth:`~tcpa.effects.base.Effect.validate`), and every
    rigidity that must be positive positive over the scene's temperature range. A fit asks this
    at every evaluation: an inadmissible parameter vector is a flag, never a caught error."""
    groups = softening_groups()
    unknown = [g for g in scene.model.softening if g not in groups]
    if unknown:
        return [], (
            f"model.softening = {list(scene.model.softening)!r}: {', '.join(map(repr, unknown))} "
            f"is no softening group (known: {', '.join(groups)})"
        )
    if len(set(scene.model.softening)) != len(scene.model.softening):
        return [], f"model.softening = {list(scene.model.softening)!r} names a group twice"
    effects = enabled_effects(scene)
    return effects, rules_broken(scene, effects)


def rules_broken(scene, effects: list) -> str | None:
    """The part of :func:`admissibility` that a scene's values decide, its effects given (what a
    fit's plan asks at every evaluation, its structure fixed): each enabled effect's own rules,
    and every rigidity that must be positive positive over the scene's temperature range. The
    reason a rule is broken, or None."""
    for e in effects:
        why = e.validate(scene)
        if why:
            return str(why)
    T = range_temperatures(scene, effects)
    return nonpositive(rigidities_at(scene, effects, T), rigidity_specs(effects), T)


def range_temperatures(scene, effects) -> np.ndarray:
    """The temperatures [C] of the scene's range at which :func:`rules_broken` checks the
    rigidities: its ends under a monotone law, :data:`RANGE_POINTS` points otherwise."""
    lo, hi = scene.temperature_range
    law = temperature_law(effects)
    return np.array([lo, hi]) if law is None or law.monotone else np.linspace(lo, hi, RANGE_POINTS)


def nonpositive(rig, specs: dict, T: np.ndarray) -> str | None:
    """Why a rigidity that must be positive is not, at one of the range's temperatures ``T``
    (``rig``: the rigidities there), or None."""
    lo, hi = T[0], T[-1]
    for name, spec in specs.items():
        v = rig[name]
        if not spec.positive:
            continue
        low = v <= 0
        if not low.any() or not np.isfinite(v).all():  # (NaN is not <= 0)
            continue
        bad = np.flatnonzero(low)
        if bad.size:
            j = len(T) - 1 if v[-1] <= 0 else (0 if v[0] <= 0 else bad[0])
            return (
                f"{spec.source or name} = {v[j]:.4g} at {T[j]:g} C is not positive: the temperature range "
                f"[{lo:g}, {hi:g}] C of this scene would make it non-positive (check its slope or the temperatures)"
            )
    return None


def check_scene(scene) -> list:
    """The rules that span effects (:func:`admissibility`), raised as a
    :class:`~tcpa.errors.SceneError` naming the field, the value and the reason when broken.
    Returns the enabled effects, for a model built next."""
    effects, why = admissibility(scene)
    if why is not None:
        raise SceneError(why)
    return effects
