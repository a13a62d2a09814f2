"""What a muscle works against in time: one class per load, each with its solve, the quantity it
lets change (what the test records) and its work.

A load is solved at every time step at the temperature the rigidities see, warm-started along
the time path (the same equilibrium solver as the static stages):

- :class:`Isobaric`: a constant force ``actuation.force`` [N]; the strain changes.
- :class:`Spring`: a spring of rate ``actuation.spring_rate`` [N/m] with preload
  ``actuation.force`` at the ambient temperature: the force rises as the muscle contracts,
  ``F = F_0 + k L (e_ref - e)``; both change.
- :class:`Isometric`: the length held at ``actuation.strain``; the force changes.

A scene names its load by ``actuation.load``; a caller may pass any :class:`Load` object instead
(``simulate_actuation(scene, load=...)``). Other packages register loads through the entry-point
group ``tcpa.loads`` or with :meth:`~tcpa.effects.registry.Registry.register`; a load may
declare scene fields of its own (``fields``, in the ``[actuation]`` table), as effects do."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from tcpa.effects.base import SceneField, scene_field
from tcpa.effects.registry import LOADS
from tcpa.errors import RegistryError, SceneError
from tcpa.solver import Status, equilibrium

#: Tolerance of the spring's force balance, relative to ``max(1 N, |preload|)``.
SPRING_TOL = 1e-10
SPRING_ITERATIONS = 40


class Load:
    """Base of every load (the do-nothing version is not a load: subclasses give ``solve``)."""

    name: ClassVar[str] = "load"
    kind: ClassVar[str] = "load"
    #: What the test records of this load: "strain" (the muscle moves) or "force" (it is held).
    recorded: ClassVar[str] = "strain"
    fields: ClassVar[tuple[SceneField, ...]] = ()

    def check_definition(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise RegistryError(f"load name {self.name!r}: must be an identifier")
        if self.recorded not in ("strain", "force"):
            raise RegistryError(f"load {self.name!r}: recorded must be 'strain' or 'force' (got {self.recorded!r})")

    def solve(self, scene, T_eff: np.ndarray, path: bool = True, rest_state: dict | None = None) -> dict:
        """Strain, force, status, stability and the fibre's total twist [rad/m] at each
        temperature [C] of ``T_eff`` (a time path: each step warm-started from the previous one
        when ``path``); ``rest_state``: the rest constants the scene's state effects carry, per
        step (pass it on to :func:`~tcpa.solver.api.equilibrium`)."""
        raise NotImplementedError

    def work(self, strain: np.ndarray, force: np.ndarray, muscle_length: float) -> float:
        """Mechanical work [J] over one cycle of these strains and forces: mean force times the
        stroke (zero for a load that does not move)."""
        if self.recorded == "force":
            return 0.0
        return float(np.nanmean(force) * muscle_length * (np.nanmax(strain) - np.nanmin(strain)))

    def __repr__(self) -> str:
        return f"<load {self.name}>"


def _path_axis(T_eff: np.ndarray, path: bool):
    return 0 if path and T_eff.size > 1 else None


def force_controlled(scene):
    return scene.with_values({"boundary.axial": "force"})


class Isobaric(Load):
    """A constant force ``actuation.force`` [N] (or ``force`` given here)."""

    name = "isobaric"
    recorded = "strain"

    def __init__(self, force: float | None = None):
        self.force = force

    def level(self, scene) -> float:
        return scene.actuation.force if self.force is None else float(self.force)

    def solve(self, scene, T_eff, path=True, rest_state=None):
        F = self.level(scene)
        r = equilibrium(
            force_controlled(scene),
            T_eff,
            force=np.full(T_eff.size, F),
            path_axis=_path_axis(T_eff, path),
            rest_state=rest_state,
        )
        return {
            "strain": r.strain,
            "force": np.where(r.converged, F, np.nan),
            "status": r.status,
            "stable": r.stable,
            "twist": r.twist,
        }


class Isometric(Load):
    """The length held at ``actuation.strain`` (or ``strain`` given here), or, with
    ``actuation.pretension`` [N], at the length where the force at the ambient temperature is
    that pretension (a muscle hung with a small weight, then clamped); the force is out."""

    name = "isometric"
    recorded = "force"
    fields = (
        scene_field(
            "actuation.pretension",
            float | None,
            None,
            "N",
            "force at the ambient temperature at which the length is held (load = isometric; "
            "instead of actuation.strain)",
            ge=0,
        ),
    )

    def __init__(self, strain: float | None = None):
        self.strain = strain

    def held_strain(self, scene) -> float:
        """The strain the length is held at."""
        a = scene.actuation
        if self.strain is not None:
            return float(self.strain)
        if a.pretension is None:
            return a.strain
        r = equilibrium(force_controlled(scene), a.ambient, force=a.pretension)
        if not r.converged:
            raise SceneError(
                f"actuation.pretension = {a.pretension:g} N: no equilibrium under it at the ambient "
                f"{a.ambient:g} C ({r.statuses.item().name})"
            )
        return float(r.strain)

    def solve(self, scene, T_eff, path=True, rest_state=None):
        e = self.held_strain(scene)
        sc = scene.with_values({"boundary.axial": "displacement"})
        r = equilibrium(
            sc, T_eff, strain=np.full(T_eff.size, e), path_axis=_path_axis(T_eff, path), rest_state=rest_state
        )
        return {
            "strain": np.where(r.converged, e, np.nan),
            "force": r.force,
            "status": r.status,
            "stable": r.stable,
            "twist": r.twist,
        }


class Spring(Load):
    """A spring of rate ``actuation.spring_rate`` [N/m] preloaded to ``actuation.force`` at the
    ambient temperature: ``F = F_0 + k L (e_ref - e)``, e_ref the strain under F_0 there."""

    name = "spring"
    recorded = "strain"

    def solve(self, scene, T_eff, path=True, rest_state=None):
        a = scene.actuation
        sc = force_controlled(scene)
        e_ref = float(equilibrium(sc, a.ambient, force=a.force).strain)
        kL = a.spring_rate * scene.muscle_length

        def balance(F):
            r = equilibrium(sc, T_eff, force=F, rest_state=rest_state)
            return F - a.force - kL * (e_ref - r.strain), r

        # Secant iteration on the force balance of every step at once.
        F0 = np.full(T_eff.size, a.force)
        F1 = F0 * 1.05 + 1e-6
        g0, _ = balance(F0)
        g1, r = balance(F1)
        scale = max(1.0, abs(a.force))
        for _ in range(SPRING_ITERATIONS):
            with np.errstate(invalid="ignore", divide="ignore"):
                F2 = np.where(g1 != g0, F1 - g1 * (F1 - F0) / (g1 - g0), F1)
            F0, g0, F1 = F1, g1, F2
            g1, r = balance(F1)
            if np.nanmax(np.abs(g1)) <= SPRING_TOL * scale:
                break
        ok = r.converged & (np.abs(g1) <= 100 * SPRING_TOL * scale)
        st = np.where(ok, r.status, np.where(r.converged, Status.NO_CONVERGENCE, r.status)).astype(np.int8)
        return {
            "strain": np.where(ok, r.strain, np.nan),
            "force": np.where(ok, F1, np.nan),
            "status": st,
            "stable": r.stable & ok,
            "twist": np.where(ok, r.twist, np.nan),
        }


for _cls in (Isobaric, Spring, Isometric):
    if _cls.name not in LOADS._parts:
        LOADS.register(_cls)

register = LOADS.register
unregister = LOADS.unregister
registered = LOADS.registered


def resolve(scene, load: Load | None = None) -> Load:
    """The load of a time-domain run: ``load`` if given, else the one ``actuation.load`` names."""
    if load is not None:
        if not isinstance(load, Load):
            raise TypeError(f"load = {load!r}: not a tcpa load (subclass tcpa.thermal.loads.Load)")
        return load
    name = scene.actuation.load
    if name not in LOADS:
        raise SceneError(f"actuation.load = {name!r}: no such load (registered: {', '.join(LOADS.names())})")
    return LOADS.get(name)
