"""The model a scene calls for: the effects it names, asked for everything the physics needs.

:class:`Model` holds the scene's effects (from the registry, :mod:`tcpa.effects`) and asks them:
the rigidities at a temperature (the strain effects declare them, the temperature law softens
them), the rest constants (derived once at the reference temperature, the specification, section 4, and
changed with temperature by the rest effects), the free coordinates (frame effects), how a test
records a prediction (protocol effects) and how the rigidities follow the temperature in time
(time effects). Nothing outside the effects reads a scene's model switches.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tcpa.effects import assembly, fn
from tcpa.effects.base import (
    EndLoad,
    Frame,
    ProtocolEffect,
    Quantities,
    RestEffect,
    StateEffect,
    StrainEffect,
    TemperatureLaw,
    TimeEffect,
)
from tcpa.errors import SceneError
from tcpa.scene import Scene

#: Rest constants of the as-made helix itself (the specification, section 4); the effects add theirs.
GEOMETRIC_REST = ("alpha_0", "l_0", "tau_00", "link_0", "kappa_p", "tau_p", "tau_r")


#: Temperature arrays of at most this many points have their rigidities remembered
#: (:meth:`Model.rigidities`).
_REMEMBER_BELOW = 4096


@dataclass
class Model:
    """A scene turned into numbers: its effects, their reference rigidities and rest constants,
    and the compiled kernel of the registered effects (a bit mask selects this model's)."""

    scene: Scene
    effects: list
    rest: Quantities = field(init=False)

    def __post_init__(self) -> None:
        # The parts' rigidities at T_ref (the scene's values: a ply's fibres'), and the rod's.
        self.part_rigidities = assembly.reference_rigidities(self.scene, self.effects)
        self.reference_rigidities = assembly.section_rigidities(self.scene, self.effects, self.part_rigidities)
        self.rest = rest_constants(self.scene, effects=self.effects, ref=self.reference_rigidities)
        self._by_kind: dict[type, list] = {}
        self._rigidities_of: tuple | None = None  # (key of the last temperatures, their rigidities)

    # -- the effects by kind -----------------------------------------------------------------
    def _of(self, kind: type) -> list:
        """The effects of ``kind``, in assembly order (kept per kind: a model's effects are fixed)."""
        out = self._by_kind.get(kind)
        if out is None:
            out = self._by_kind[kind] = [e for e in self.effects if isinstance(e, kind)]
        return out

    @property
    def strain_effects(self) -> list[StrainEffect]:
        """The elastic (strain) effects, in assembly order."""
        return self._of(StrainEffect)

    @property
    def locks_internal_twist(self) -> bool:
        """Is the internal twist locked at tau_00 (a frame effect, the specification, section 12)?"""
        return any(e.locks_internal_twist for e in self._of(Frame))

    material_frame = locks_internal_twist

    @property
    def state_effects(self) -> list[StateEffect]:
        """The effects whose rest constant a time stage carries (section 16)."""
        return self._of(StateEffect)

    @property
    def state_names(self) -> tuple[str, ...]:
        """The rest constants the scene's state effects carry in time."""
        return tuple(e.state for e in self.state_effects)

    @property
    def twist_states(self) -> tuple[str, ...]:
        """The carried states that relax toward the present twist (the others follow the
        temperature)."""
        return tuple(e.state for e in self.state_effects if e.follows == "twist")

    def end_load(self, role: str) -> EndLoad | None:
        """The enabled end load of ``role`` ("axial", "torque"), if any."""
        return next((e for e in self._of(EndLoad) if e.role == role), None)

    # -- numbers the effects give --------------------------------------------------------------
    @property
    def rigidity_scale(self) -> float:
        """Sum of the reference rigidities in N m^2 (B + C_tot for the paper's cases) [N m^2]:
        the moment scale of the balance equations is this over l_0 (computed once per model)."""
        held = self.__dict__.get("_rigidity_scale")
        if held is None:
            specs = assembly.rigidity_specs(self.effects)
            ref = self.reference_rigidities
            held = self._rigidity_scale = fn.number(sum(abs(ref[n]) for n, r in specs.items() if r.unit == "N m^2"))
        return held

    def energy_scale(self, l_0=None):
        """Energy scale per fibre length, rigidity scale / l_0^2 [J/m]."""
        l_0 = self.rest.l_0 if l_0 is None else l_0
        return self.rigidity_scale / np.asarray(l_0, dtype=float) ** 2

    def rigidities(self, temperature, rest: Quantities | None = None) -> Quantities:
        """Rigidities at ``temperature`` [C] (any shape), by the scene's temperature law; a
        softening group whose structural temperature ``rest`` holds (a state carried in time,
        :class:`~tcpa.effects.base.StateEffect` with ``softens``) at that temperature instead.
        The last temperatures asked are remembered (a solve asks for its statuses and its rows
        at the same ones); each call gets its own mapping."""
        rig = self._rigidities(temperature)
        for e in self.state_effects if rest is not None else ():
            if e.softens and e.state in rest:
                T_s = np.asarray(rest[e.state], dtype=float)
                at = assembly.rigidities_at(self.scene, self.effects, T_s, self.part_rigidities)
                for name, spec in assembly.rigidity_specs(self.effects).items():
                    if spec.group == e.softens:
                        rig[name] = np.asarray(at[name]) + 0.0 * np.asarray(rig[name])
        return rig

    def _rigidities(self, temperature) -> Quantities:
        T = np.asarray(temperature, dtype=float)
        key = (T.shape, T.tobytes()) if T.size <= _REMEMBER_BELOW else None
        last = self._rigidities_of
        if key is not None and last is not None and last[0] == key:
            return Quantities(last[1])
        rig = assembly.rigidities_at(self.scene, self.effects, T, self.part_rigidities)
        if key is not None:
            self._rigidities_of = (key, rig)
        return Quantities(rig)

    def outside_range(self, temperature) -> np.ndarray:
        """Where a rigidity that must be positive is not, at ``temperature`` [C] (any shape): the
        material's range, point by point (a time path may leave the scene's temperature range)."""
        rig = self.rigidities(temperature)
        out = np.zeros(np.shape(temperature), dtype=bool)
        for name, spec in assembly.rigidity_specs(self.effects).items():
            if spec.positive:
                out = out | ~(np.asarray(rig[name]) > 0)
        return out

    def material_range(self, lo: float = -273.15, hi: float = 1000.0) -> tuple[float, float]:
        """The temperatures [C] around T_ref between which every rigidity that must be positive is
        (bisected to 1e-6 C within ``lo`` .. ``hi``)."""
        T_ref = self.scene.material.T_ref

        def edge(a: float, b: float) -> float:  # a inside, b maybe outside
            if not bool(self.outside_range(np.array(b))):
                return b
            for _ in range(60):
                m = 0.5 * (a + b)
                a, b = (m, b) if not bool(self.outside_range(np.array(m))) else (a, m)
                if abs(b - a) < 1e-6:
                    break
            return a

        return edge(T_ref, lo), edge(T_ref, hi)

    def rest_at(self, rest: Quantities, temperature) -> Quantities:
        """The rest constants at ``temperature`` [C]: ``rest`` changed by every rest effect the
        scene calls for (e.g. thermal untwist); ``rest`` itself when there is none."""
        for e in self._of(RestEffect):
            rest = e.rest_at(rest, self.scene, temperature)
        return rest

    def twist_coupled(self) -> bool:
        """Does the energy depend on tau_i other than through tau (a bend-twist coupling)?"""
        return any(e.twist_coupled(self.scene) for e in self.strain_effects)

    @property
    def softens(self) -> bool:
        """Does any rigidity vary with temperature?"""
        return any(isinstance(e, TemperatureLaw) for e in self.effects)

    # -- what a test records ---------------------------------------------------------------------
    def muscle_strain(self, recorded):
        """The muscle's strain at a recorded (clamp) strain (protocol effects, e.g. slack)."""
        return muscle_strain(self._of(ProtocolEffect), self.scene, recorded)

    def recorded_strain(self, muscle):
        """The recorded strain of a muscle at strain ``muscle``."""
        return recorded_strain(self._of(ProtocolEffect), self.scene, muscle)

    def recorded_force(self, force):
        """The force a test records when the muscle's equilibrium force is ``force``."""
        return recorded_force(self._of(ProtocolEffect), self.scene, force)

    # -- temperature in time ---------------------------------------------------------------------
    def temperature_step(self, T_eff: float, T0: float, T1: float, dt: float) -> float:
        """The temperature the rigidities see after a step of ``dt`` [s] over which the fibre's
        goes linearly from T0 to T1 (time effects; T1 itself when there is none)."""
        out = T1
        for e in self._of(TimeEffect):
            out = e.step(T_eff, T0, T1, dt, self.scene)
        return out

    def effective_temperature(self, T, t, T_start: float | None = None) -> np.ndarray:
        """The temperature the rigidities see at every time ``t`` [s] of the fibre's path ``T``."""
        T = np.asarray(T, dtype=float)
        if not self._of(TimeEffect):
            return T.copy()
        out = np.empty_like(T)
        out[0] = T[0] if T_start is None else T_start
        for i in range(1, T.size):
            out[i] = self.temperature_step(out[i - 1], T[i - 1], T[i], t[i] - t[i - 1])
        return out


def muscle_strain(protocols: list, scene, recorded):
    """The muscle's strain at a recorded (clamp) strain under the protocol effects ``protocols``."""
    for e in protocols:
        recorded = e.muscle_strain(recorded, scene)
    return recorded


def recorded_strain(protocols: list, scene, muscle):
    """The recorded strain of a muscle at strain ``muscle`` under ``protocols``."""
    for e in reversed(protocols):
        muscle = e.recorded_strain(muscle, scene)
    return muscle


def recorded_force(protocols: list, scene, force):
    """The force a test records under ``protocols`` when the muscle's equilibrium force is
    ``force``."""
    for e in protocols:
        force = e.recorded_force(force, scene)
    return force


def rest_constants(
    scene: Scene, alpha_0=None, l_0=None, tau_00=None, effects: list | None = None, ref: Quantities | None = None
) -> Quantities:
    """The rest constants of the specification, section 4, at the reference temperature.

    The as-made helix gives ``alpha_0`` [rad], ``l_0`` [m], ``tau_00`` [rad/m], the linking rate
    ``link_0``, the curvature ``kappa_p``, the torsion ``tau_p`` and the total twist
    ``tau_r = tau_00 + tau_p``; each effect then sets the constants it defines (``tau_0``,
    ``tau_c``, ``tau_i1``, ...).

    Parameters
    ----------
    scene : Scene
        The scene.
    alpha_0, l_0, tau_00 : float or array, optional
        An as-made helix [rad, m, rad/m] that replaces the scene's (arrays broadcast: one rest
        state per point, as a design sweep needs).
    effects : list, optional
        The enabled effects (default: those the scene calls for).
    ref : Quantities, optional
        The rigidities at the reference temperature (default: computed from the scene).

    Returns
    -------
    Quantities
        The named rest constants (attribute access: ``rc.tau_0``).

    Raises
    ------
    SceneError
        A coiled muscle's geometry that is not set.
    """
    if alpha_0 is None or l_0 is None:
        a_s, l_s = scene.rest_helix()
        alpha_0 = a_s if alpha_0 is None else alpha_0
        l_0 = l_s if l_0 is None else l_0
    tau_00 = scene.geometry.initial_internal_twist if tau_00 is None else tau_00
    with np.errstate(divide="ignore", invalid="ignore"):  # a straight fibre: l_0 = inf
        kappa_p = np.cos(alpha_0) / l_0
        tau_p = np.sin(alpha_0) / l_0
        rest = Quantities(
            alpha_0=alpha_0,
            l_0=l_0,
            tau_00=tau_00,
            link_0=tau_00 + 1.0 / l_0,
            kappa_p=kappa_p,
            tau_p=tau_p,
            tau_r=tau_00 + tau_p,
        )
    effects = assembly.enabled_effects(scene) if effects is None else effects
    if ref is None:
        ref = assembly.section_rigidities(scene, effects, assembly.reference_rigidities(scene, effects))
    for e in assembly.rest_hooks(effects):
        e.rest(scene, rest, ref, effects)
    return rest


def build_model(scene: Scene, effects: list | None = None) -> Model:
    """Assemble the model from exactly the effects the scene calls for.

    Parameters
    ----------
    scene : Scene
        The scene (a coiled muscle needs its ``[geometry]``).
    effects : list, optional
        The enabled effects, when the caller has them from
        :func:`~tcpa.effects.assembly.check_scene` (default: the registry, filtered by
        the scene).

    Returns
    -------
    Model
        The model of the scene: its effects, rigidities, temperature laws and rest constants.

    Raises
    ------
    SceneError
        A coiled muscle's geometry that is not set.
    """
    effects = assembly.enabled_effects(scene) if effects is None else effects
    if any(r.reference(scene) is None for r in assembly.rigidity_specs(effects).values()):
        missing = [r.source for r in assembly.rigidity_specs(effects).values() if r.reference(scene) is None]
        raise SceneError(f"{', '.join(missing)}: required for a coiled muscle (not set)")
    return Model(scene=scene, effects=effects)
