"""The registry of effects: every effect the model can be assembled from, in assembly order.

The built-in effects register themselves when :mod:`tcpa.effects` is imported. An effect defined
elsewhere (a user's module) is added with :func:`register` and switched on by a scene that names
it in ``[model] extra = ["its_name"]``; see ``docs/effects.md``.
"""

from __future__ import annotations

import contextlib
from typing import Iterator

from .base import Effect

_REGISTRY: dict[str, Effect] = {}
_VERSION = [0]  # bumped on every change: what was built from the registry knows when to rebuild


def version() -> int:
    """A number that changes whenever an effect is registered or removed."""
    return _VERSION[0]


def register(effect: Effect | type[Effect], *, replace: bool = False) -> Effect:
    """Add an effect (an instance, or a class to instantiate) under its ``name``."""
    eff = effect() if isinstance(effect, type) else effect
    if not isinstance(eff, Effect):
        raise TypeError(f"{effect!r} is not a tcpa Effect")
    if eff.name in _REGISTRY and not replace:
        raise ValueError(f"an effect named {eff.name!r} is registered already (pass replace=True)")
    if eff.kind == "strain" and eff.formula is None:
        raise ValueError(f"effect {eff.name!r}: a strain effect needs a formula")
    _REGISTRY[eff.name] = eff
    _VERSION[0] += 1
    return eff


def unregister(name: str) -> None:
    if _REGISTRY.pop(name, None) is not None:
        _VERSION[0] += 1


@contextlib.contextmanager
def registered(effect: Effect | type[Effect]) -> Iterator[Effect]:
    """Register an effect for the duration of a ``with`` block."""
    eff = register(effect)
    try:
        yield eff
    finally:
        unregister(eff.name)


def get(name: str) -> Effect:
    try:
        return _REGISTRY[name]
    except KeyError:
        raise KeyError(f"no effect named {name!r} (registered: {', '.join(_REGISTRY)})") from None


def all_effects() -> list[Effect]:
    return list(_REGISTRY.values())


def names() -> list[str]:
    return list(_REGISTRY)


def effects_for(scene) -> list[Effect]:
    """The effects the scene calls for, in registry order."""
    from ..scene import SceneError

    for name in getattr(scene.model, "extra", ()):
        if name not in _REGISTRY:
            raise SceneError(f"model.extra names {name!r}, which is not a registered effect "
                             f"(registered: {', '.join(_REGISTRY)})")
    return [e for e in _REGISTRY.values() if e.enabled(scene)]
