"""What an effect is: one piece of physics a scene can call for, in one module.

An effect declares the scene fields it reads (:class:`SceneField`, :class:`Option`: the scene
tables are built from these declarations), says when a scene switches it on (``enabled``), and
implements the hooks of its kind. The model (:class:`tcpa.physics.model.Model`) asks its effects; nothing
else reads the model switches of a scene.

Kinds, one base class each (the do-nothing version of every hook is a usable choice):

:class:`StrainEffect` (``"strain"``)
    An elastic energy per fibre length in the strains ``(kappa, tau, tau_i)``, written once as
    ``energy(kappa, tau, tau_i, *rows)``; its derivatives are generated symbolically
    (:mod:`tcpa.effects.symbolic`) and compiled into the kernel. ``rows`` are the names of the
    quantities it reads: rigidities (declared in ``rigidities``, softened by the temperature
    law), rest constants (set by ``rest``) or constants of the scene (``params``). ``couples``
    is its part of the balance equations of the specification, section 3, written from the printed
    equations (the reference solver sums these, independently of ``energy``).
:class:`EndLoad` (``"end_load"``)
    The potential of an imposed end load in the helix variables, with its declared ``role``
    (``"axial"``: the force R; ``"torque"``: the end torque K); compiled into every kernel and
    switched by the boundary condition at run time.
:class:`Frame` (``"frame"``)
    A change of the free coordinates (``locks_internal_twist``: the material-frame reading).
:class:`TemperatureLaw` (``"temperature"``)
    The rigidities at a temperature from their values at ``T_ref``, per softening group.
:class:`RestEffect` (``"rest"``)
    A change of the rest constants: once at ``T_ref`` (``rest``), or with temperature
    (``rest_at``).
:class:`ProtocolEffect` (``"protocol"``)
    A property of the test rather than of the muscle: how a recorded strain maps to the
    muscle's and what the test records of a prediction (e.g. slack in the clamps).
:class:`TimeEffect` (``"time"``)
    A filter of the temperature in time (e.g. the softening lag).
:class:`SectionEffect` (``"section"``)
    How the coiled rod's rigidities follow from those of what it is made of (a ply of fibres):
    applied to the rigidities at every temperature, after the temperature law.
:class:`HeatLoss` (``"heat_loss"``)
    How the fibre loses heat in the lumped thermal model when that depends on its temperature:
    a conductance [W/K] at a fibre and an ambient temperature (natural convection that follows
    the temperature difference, radiation). Without one, the loss is ``h A (T - T_amb)`` with a
    constant ``h``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from tcpa.effects.strains import strain_map, strains_to_helix
from tcpa.effects.symbolic import STRAIN_OUTPUTS, X_OUTPUTS, argument_names, load_derivatives, strain_derivatives
from tcpa.errors import RegistryError

# -- scene fields ----------------------------------------------------------------------------

#: A field default meaning "every softening group the registered effects declare".
ALL_GROUPS = "<every softening group>"


@dataclass(frozen=True)
class SceneField:
    """A scene field: ``path`` ("table.name"), its type, default, unit and meaning, and the
    pydantic constraints (``gt``, ``ge``, ``lt``, ``le``) its values obey."""

    path: str
    type: Any
    default: Any
    unit: str = ""
    description: str = ""
    constraints: tuple[tuple[str, Any], ...] = ()

    @property
    def table(self) -> str:
        return self.path.split(".", 1)[0]

    @property
    def name(self) -> str:
        return self.path.split(".", 1)[1]


def scene_field(
    path: str, type_: Any, default: Any, unit: str = "", description: str = "", **constraints: Any
) -> SceneField:
    return SceneField(path, type_, default, unit, description, tuple(sorted(constraints.items())))


@dataclass(frozen=True)
class Option:
    """One value of a scene option with a closed list of values (``model.torsion = "B"``): the
    option's values are those its effects declare; ``default`` marks the default value."""

    path: str
    value: Any
    description: str
    default: bool = False

    @property
    def table(self) -> str:
        return self.path.split(".", 1)[0]

    @property
    def name(self) -> str:
        return self.path.split(".", 1)[1]


# -- quantities --------------------------------------------------------------------------------


class Quantities(dict):
    """Named quantities (rigidities, rest constants) as a mapping an effect can extend, with
    attribute access (``rig.B``); values are numbers or arrays broadcasting with the points."""

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError:
            raise AttributeError(f"no quantity {name!r} (have: {', '.join(self)})") from None

    def copy(self) -> Quantities:
        return Quantities(self)

    def take(self, idx) -> Quantities:
        return Quantities({k: np.asarray(v)[idx] for k, v in self.items()})

    def broadcast(self, n: int) -> Quantities:
        """Every quantity as an array of n points (read-only views where it is one value)."""
        return Quantities({k: np.broadcast_to(np.asarray(v, dtype=float), (n,)) for k, v in self.items()})


@dataclass(frozen=True)
class Rigidity:
    """A rigidity a strain effect introduces: its name (a key of the rigidities and a kernel
    row), unit, value at ``T_ref`` (a function of the scene), softening group (``None``: constant
    in temperature) and whether it must stay positive; ``source`` names the scene fields it comes
    from (for messages)."""

    name: str
    unit: str
    reference: Callable[[Any], float]
    group: str | None = None
    positive: bool = True
    source: str = ""
    #: How the rod carries it: "bending" or "torsion" (what a cross-section model, e.g. a ply of
    #: fibres, scales it by); "" for neither.
    mode: str = ""


@dataclass(frozen=True)
class TermContext:
    """What an effect may read when evaluated outside the kernel: rigidities and rest constants
    at the points' temperatures, the scene, the loads (force R [N], torque K [N m]) and the
    temperatures [C]."""

    rig: Quantities
    rest: Quantities
    scene: Any
    force: Any = 0.0
    torque: Any = 0.0
    temperature: Any = None


@dataclass(frozen=True)
class Couples:
    """An effect's part of the balance equations: the bending couple ``M = dU/dkappa``, the
    torsional couple ``T = dU/dtau`` and the explicit internal-twist part ``dU/dtau_i`` [N m]."""

    M: Any = 0.0
    T: Any = 0.0
    twist: Any = 0.0


# -- effects ---------------------------------------------------------------------------------


class Effect:
    """Base of every effect (see the module docstring for the kinds)."""

    name: ClassVar[str] = "effect"
    kind: ClassVar[str] = "effect"
    #: Place in the assembly order (registry order) among the built-in effects, which are found
    #: in the modules of this package; an effect registered from elsewhere is added after them.
    order: ClassVar[float] = 1000.0
    specification: ClassVar[str] = ""
    fields: ClassVar[tuple[SceneField | Option, ...]] = ()

    def enabled(self, scene) -> bool:
        """Whether the scene calls for this effect (by default: when ``[model] extra`` names it)."""
        return self.name in getattr(scene.model, "extra", ())

    def validate(self, scene) -> str | None:
        """Cross-field rules of an enabled effect: why ``scene`` breaks them, naming the fields
        and values (None: it keeps them). Return the reason, do not raise: a fit asks this at
        every evaluation, and an inadmissible parameter vector is a flag there."""
        return None

    def check_definition(self) -> None:
        """Refuse a malformed effect when it is registered."""
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise RegistryError(f"effect name {self.name!r}: must be an identifier")

    def group_fields(self, group: str, unit: str) -> tuple[SceneField, ...]:
        """Scene fields this effect adds per softening group (temperature laws)."""
        return ()

    def __repr__(self) -> str:
        return f"<effect {self.name} ({self.kind})>"


class StrainEffect(Effect):
    """An elastic energy in the strains (see the module docstring)."""

    kind = "strain"
    #: Rigidities this effect introduces (keys of the model's rigidities).
    rigidities: ClassVar[tuple[Rigidity, ...]] = ()
    #: Rows read from the scene: name -> dotted scene field (or a function of the scene).
    params: ClassVar[dict[str, str | Callable[[Any], Any]]] = {}
    #: Rest-state hooks run in increasing ``rest_order`` (a balance that needs the others last).
    rest_order: ClassVar[int] = 0

    @staticmethod
    def energy(kappa, tau, tau_i):  # pragma: no cover - every strain effect writes its own
        raise NotImplementedError

    @property
    def rows(self) -> tuple[str, ...]:
        """The quantities the energy reads, by name: its arguments after the three strains."""
        return argument_names(type(self).energy)[3:]

    def check_definition(self) -> None:
        super().check_definition()
        if type(self).energy is StrainEffect.energy:
            raise RegistryError(f"strain effect {self.name!r} needs an energy(kappa, tau, tau_i, *rows)")
        if len(argument_names(type(self).energy)) < 3:
            raise RegistryError(f"strain effect {self.name!r}: energy takes (kappa, tau, tau_i, *rows)")

    def rest(self, scene, rest: Quantities, rig: Quantities, effects: list) -> None:
        """Set the rest constants this effect defines (the specification, section 4), in place."""

    def couples(self, ctx: TermContext, kappa, tau, tau_i) -> Couples:
        raise NotImplementedError(f"strain effect {self.name!r} must give its couples")

    def twist_coupled(self, scene) -> bool:
        """Does the energy depend on tau_i other than through tau, in this scene? Without any
        such effect a free end under force control has no helical equilibrium unless K R > 0."""
        return "gi" in strain_derivatives(type(self).energy).outputs

    def param_value(self, name: str, scene) -> Any:
        src = self.params[name]
        if callable(src):
            return src(scene)
        table, field_ = src.split(".", 1)
        return getattr(getattr(scene, table), field_)

    # -- vectorised evaluation (numpy): energy, gradient and Hessian -----------------------------
    def in_strains(self, q, ctx: TermContext):
        """Energy [J/m], gradient (3, ...) and Hessian (3, 3, ...) in q = (kappa, tau, tau_i)."""
        q = np.asarray(q, dtype=float)
        shape = q.shape[1:]
        d = strain_derivatives(type(self).energy)
        vals = [np.asarray(row_value(r, ctx, self), dtype=float) for r in self.rows]
        out = d.evaluate(q[0], q[1], q[2], *vals)
        e, gk, gt, gi, hkk, htt, hii, hkt, hki, hti = (np.broadcast_to(out[o], shape) for o in STRAIN_OUTPUTS)
        g = np.stack([gk, gt, gi])
        H = np.stack([np.stack([hkk, hkt, hki]), np.stack([hkt, htt, hti]), np.stack([hki, hti, hii])])
        return np.array(e), g, H

    def evaluate(self, x, ctx: TermContext):
        """Energy, gradient (3, ...) and Hessian (3, 3, ...) in x = (alpha, l, tau_i)."""
        q, J, k2, t2 = strain_map(np.asarray(x, dtype=float))
        e, gq, hq = self.in_strains(q, ctx)
        g, H = strains_to_helix(gq, hq, J, k2, t2)
        return e, g, H


def row_value(name: str, ctx: TermContext, effect: StrainEffect) -> Any:
    """The value of the quantity ``name`` an effect reads: a rigidity, a rest constant, or one of
    the effect's scene constants (``params``)."""
    if name in ctx.rig:
        return ctx.rig[name]
    if name in ctx.rest:
        return ctx.rest[name]
    if name in effect.params:
        return effect.param_value(name, ctx.scene)
    raise RegistryError(
        f"effect {effect.name!r} reads {name!r}, which is no rigidity, rest constant or "
        f"parameter of the model (rigidities: {', '.join(ctx.rig)}; rest: {', '.join(ctx.rest)})"
    )


class EndLoad(Effect):
    """The potential of an imposed end load (up to a constant), in the helix variables."""

    kind = "end_load"
    #: "axial" (force R [N], tension positive) or "torque" (end torque K [N m]).
    role: ClassVar[str] = ""

    @staticmethod
    def potential(alpha, l, tau_i, load):  # pragma: no cover
        raise NotImplementedError

    def evaluate(self, x, ctx: TermContext):
        """Potential (up to its constant), gradient (3, ...) and Hessian (3, 3, ...) in
        x = (alpha, l, tau_i), vectorised, at the load of ``ctx`` for this role."""
        x = np.asarray(x, dtype=float)
        a, l, ti = x[0], x[1], x[2]
        load = np.broadcast_to(np.asarray(ctx.force if self.role == "axial" else ctx.torque, dtype=float), a.shape)
        e = np.asarray(type(self).potential(a, l, ti, load), dtype=float) + 0.0 * a
        d = load_derivatives(type(self).potential).evaluate(np.cos(a), np.sin(a), 1.0 / l, ti, load)
        v = {k: np.broadcast_to(d[k], a.shape) for k in X_OUTPUTS}
        g = np.stack([v["ga"], v["gl"], v["gi"]])
        H = np.stack(
            [
                np.stack([v["haa"], v["hal"], v["hai"]]),
                np.stack([v["hal"], v["hll"], v["hli"]]),
                np.stack([v["hai"], v["hli"], v["hii"]]),
            ]
        )
        return e, g, H

    def check_definition(self) -> None:
        super().check_definition()
        if self.role not in ("axial", "torque"):
            raise RegistryError(f"end load {self.name!r}: role must be 'axial' or 'torque' (got {self.role!r})")


class Frame(Effect):
    """A change of the helix's free coordinates."""

    kind = "frame"
    locks_internal_twist: ClassVar[bool] = False


class TemperatureLaw(Effect):
    """How the rigidities of the softening groups vary with temperature."""

    kind = "temperature"
    #: The value of ``model.softening_law`` that selects this law.
    law: ClassVar[str] = ""
    #: Is every rigidity monotone in temperature under this law? Then the positivity of the
    #: rigidities is checked at the ends of a scene's temperature range only.
    monotone: ClassVar[bool] = True

    def enabled(self, scene) -> bool:
        return scene.model.softening_law == self.law and bool(scene.model.softening)

    def soften(self, scene, temperature, ref: Quantities, specs: dict[str, Rigidity]) -> Quantities:
        """The rigidities at ``temperature`` [C] from their values at T_ref (``ref``)."""
        return ref


class RestEffect(Effect):
    """A change of the rest constants."""

    kind = "rest"
    rest_order: ClassVar[int] = 100

    def rest(self, scene, rest: Quantities, rig: Quantities, effects: list) -> None:
        """Change the rest constants at T_ref, in place (after every strain effect's own)."""

    def rest_at(self, rest: Quantities, scene, temperature) -> Quantities:
        """The rest constants at ``temperature`` [C]."""
        return rest


class ProtocolEffect(Effect):
    """A property of the test: how recorded strains and forces relate to the muscle's."""

    kind = "protocol"

    def muscle_strain(self, recorded, scene):
        """The muscle's strain at a recorded (clamp) strain."""
        return recorded

    def recorded_strain(self, muscle, scene):
        """The recorded (clamp) strain of a muscle at strain ``muscle``."""
        return muscle

    def recorded_force(self, force, scene):
        """The force the test records when the muscle's equilibrium force is ``force``."""
        return force


class TimeEffect(Effect):
    """A filter of the temperature in time."""

    kind = "time"

    def step(self, T_eff: float, T0: float, T1: float, dt: float, scene) -> float:
        """The filtered temperature after a step of ``dt`` [s] over which the temperature goes
        linearly from T0 to T1, from ``T_eff`` at the step's start."""
        return T1


class StateEffect(Effect):
    """A rest constant that is a state carried in time (the specification, section 16): a
    time-domain stage advances it after each step's equilibrium; a static stage keeps the
    scene's value."""

    kind = "state"
    #: The rest constant this effect carries (a name of the model's rest constants).
    state: ClassVar[str] = ""
    #: What the state relaxes toward: ``"twist"``, the fibre's present twist at each step's
    #: equilibrium, or ``"temperature"``, the fibre's temperature (a structural temperature,
    #: known before any solve).
    follows: ClassVar[str] = "twist"
    #: For a structural temperature: the softening group whose rigidities are evaluated at it
    #: (the other groups' at the fibre's temperature).
    softens: ClassVar[str] = ""

    def advance(self, value, target, temperature, dt, scene):
        """The state after ``dt`` [s] at ``temperature`` [C] held toward ``target`` from
        ``value`` (arrays broadcast)."""
        return value

    def terms(self, scene) -> int:
        """How many values the state is carried as (the terms of a spectrum; the solve sees
        :meth:`effective`)."""
        return 1

    def effective(self, values, scene):
        """The rest constant the equilibrium uses from the state's terms (``values[..., k]``)."""
        return np.asarray(values)[..., 0]

    def advance_path(self, first: float, target, temperature, dt, scene) -> np.ndarray:
        """The state along a path of steps from ``first``: at each step ``k`` the value the
        step's equilibrium uses, then advanced by :meth:`advance` over ``dt[k]`` [s] at
        ``temperature[k]`` [C] toward ``target[k]`` (a non-finite target, a step without an
        equilibrium, keeps the state). One value more than the steps: the state after the last."""
        out = np.empty(len(target) + 1)
        out[0] = first
        for k in range(len(target)):
            ok = np.isfinite(target[k])
            out[k + 1] = self.advance(out[k], target[k], temperature[k], dt[k], scene) if ok else out[k]
        return out


__all__ = [
    "ALL_GROUPS",
    "STRAIN_OUTPUTS",
    "X_OUTPUTS",
    "SceneField",
    "scene_field",
    "Option",
    "Quantities",
    "Rigidity",
    "TermContext",
    "Couples",
    "Effect",
    "StrainEffect",
    "EndLoad",
    "Frame",
    "TemperatureLaw",
    "RestEffect",
    "ProtocolEffect",
    "TimeEffect",
    "StateEffect",
    "row_value",
]


class SectionEffect(Effect):
    """The rod's rigidities from those of its parts (see the module docstring)."""

    kind = "section"

    def section(self, scene, rig: Quantities, specs: dict[str, Rigidity]) -> Quantities:
        """The rod's rigidities from the parts' rigidities ``rig`` (at any temperatures)."""
        return rig


class HeatLoss(Effect):
    """A part of the fibre's heat loss that depends on its temperature (see the module docstring).

    The loss is ``G(T) (T - T_amb)`` with ``G(T)`` the sum of the enabled effects' conductances;
    an effect that ``replaces_convection`` stands for the constant-``h`` convection term, which is
    then left out."""

    kind = "heat_loss"
    #: Does this effect's conductance replace the constant ``h A`` (rather than add to it)?
    replaces_convection: ClassVar[bool] = False

    def conductance(self, scene, area_m2: float, length_m: float, T: float, T_amb: float) -> float:
        """Its conductance [W/K] at fibre temperature ``T`` and ambient ``T_amb`` [C] (``area_m2``
        the fibre's surface, ``length_m`` the convection correlation's length)."""
        return 0.0

    def conductance_of(self, scene, area_m2: float, length_m: float) -> Callable[[float, float], float]:
        """Its conductance [W/K] as a function of ``(T, T_amb)`` [C] for one scene and fibre, what
        every time step calls: :meth:`conductance` with the rest bound, unless an effect gives a
        faster function of the same values (its constants computed once)."""
        return lambda T, T_amb: self.conductance(scene, area_m2, length_m, T, T_amb)
