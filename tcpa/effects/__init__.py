"""The effects the model is assembled from: one module per effect (see :mod:`.base`).

==============================  ===========  ==========================================================
effect                          kind         the specification
==============================  ===========  ==========================================================
``bending``                     strain       section 2, U_B
``torsion_one_phase``           strain       section 2, U_T case A
``torsion_two_phase``           strain       section 2, U_T cases B, C; sections 4, 5
``torsion_cubic``               strain       section 2, U_T case C; section 6.1
``coupling_linear``             strain       section 2, U_C case 1
``coupling_quadratic``          strain       section 2, U_C case 2
``work_force``                  end_load     section 2, W_R; section 7
``work_torque``                 end_load     section 2, W_K; section 7
``material_frame``              frame        section 12
``temperature_softening``       temperature  section 5 (the linear law)
``glass_transition_softening``  temperature  section 14 (the glass transition)
``ply_of_fibres``               section      section 15 (a ply of fibres as one rod)
``thermal_untwist``             rest         section 13 (Haines et al. 2014)
``straight_rest``               rest         sections 8, 9 (isotropic analysis)
``slack``                       protocol     (test protocol: rest-length offset)
``softening_lag``               time         section 13 (heating-rate dependence; :mod:`tcpa.effects`)
``natural_convection``          heat_loss    section 14 (:mod:`tcpa.effects`)
``radiation``                   heat_loss    section 14 (:mod:`tcpa.effects`)
``twist_relaxation``            state        section 16 (the stored twist relaxes in time)
``amorphous_lag``               state        section 16 (the amorphous modulus lags, on the same shift)
==============================  ===========  ==========================================================

Effects of other packages register through the entry-point group ``tcpa.effects`` or with
:meth:`~tcpa.effects.registry.Registry.register`; a scene switches them on by their own
``enabled`` rule (by default when ``[model] extra`` names them)."""

import importlib
import inspect
import pkgutil

from tcpa.effects import fn
from tcpa.effects.base import (
    Couples,
    Effect,
    EndLoad,
    Frame,
    HeatLoss,
    Option,
    ProtocolEffect,
    Quantities,
    RestEffect,
    Rigidity,
    SceneField,
    SectionEffect,
    StateEffect,
    StrainEffect,
    TemperatureLaw,
    TermContext,
    TimeEffect,
    scene_field,
)
from tcpa.effects.registry import EFFECTS

#: Modules of this package that hold no effect of their own.
_NOT_EFFECTS = {"assembly", "base", "fn", "registry", "strains", "symbolic"}


#: The packages whose modules are the built-in effects: this one (the mechanics, the softening
#: and its lag, the heat loss, the relaxation of the stored twist).
_PACKAGES = (__name__,)


def _built_in() -> list[type[Effect]]:
    """Every effect class defined in a module of the effect packages, in assembly order: a
    built-in effect is one module there, found without a list to edit."""
    found = []
    mods = []
    for pkg in _PACKAGES:
        path = __path__ if pkg == __name__ else importlib.import_module(pkg).__path__
        mods += [f"{pkg}.{m.name}" for m in pkgutil.iter_modules(path) if m.name not in _NOT_EFFECTS]
    for name in mods:
        mod = importlib.import_module(name)
        found += [
            c
            for _, c in inspect.getmembers(mod, inspect.isclass)
            if issubclass(c, Effect) and c.__module__ == mod.__name__ and "name" in c.__dict__
        ]
    return sorted(found, key=lambda c: (c.order, c.name))


BUILT_IN = tuple(_built_in())
for _cls in BUILT_IN:
    if _cls.name not in EFFECTS._parts:
        EFFECTS.register(_cls)

register = EFFECTS.register
unregister = EFFECTS.unregister
registered = EFFECTS.registered

__all__ = [
    "EFFECTS",
    "register",
    "unregister",
    "registered",
    "fn",
    "Effect",
    "StrainEffect",
    "EndLoad",
    "Frame",
    "TemperatureLaw",
    "RestEffect",
    "ProtocolEffect",
    "TimeEffect",
    "StateEffect",
    "HeatLoss",
    "SectionEffect",
    "SceneField",
    "scene_field",
    "Option",
    "Rigidity",
    "Quantities",
    "TermContext",
    "Couples",
    "BUILT_IN",
]


def __getattr__(name: str):
    """The built-in effect classes by class name (``tcpa.effects.Bending``)."""
    for c in BUILT_IN:
        if c.__name__ == name:
            return c
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
