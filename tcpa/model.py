"""The model a scene calls for: rest constants (derived once), rigidities at a temperature, and
the energy assembled from exactly the terms the scene names (MODEL.md sections 2, 4, 5)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .effects import effects_for
from .effects.base import Effect
from .effects.softening import Rigidities, rigidities
from .scene import Scene, SceneError


@dataclass(frozen=True)
class RestConstants:
    """Constants of the as-made rest state (MODEL.md section 4), fixed at the reference temperature.

    kappa_p, tau_p, tau_0, tau_c, tau_i1 [1/m]; alpha_0 [rad]; l_0 [m]; tau_00 [rad/m];
    link_0 = tau_00 + 1/l_0, the as-made linking rate [rad/m].
    """

    alpha_0: float | np.ndarray
    l_0: float | np.ndarray
    tau_00: float | np.ndarray
    kappa_p: float | np.ndarray
    tau_p: float | np.ndarray
    tau_0: float | np.ndarray
    tau_c: float | np.ndarray
    tau_i1: float | np.ndarray
    link_0: float | np.ndarray

    def take(self, idx) -> "RestConstants":
        return RestConstants(*(np.asarray(getattr(self, f))[idx] for f in self.__dataclass_fields__))

    def broadcast(self, n: int) -> "RestConstants":
        """Every constant as an array of n points (read-only views where it is one value)."""
        return RestConstants(*(np.broadcast_to(np.asarray(getattr(self, f), dtype=float), (n,))
                               for f in self.__dataclass_fields__))


@dataclass
class Model:
    """A scene turned into numbers: rest constants, the effects it calls for (from the registry
    of :mod:`tcpa.effects`), their temperature laws, and the compiled kernel of that effect set."""

    scene: Scene
    rest: RestConstants
    effects: list[Effect]
    length_scale: float = field(init=False)
    energy_scale: float = field(init=False)

    def __post_init__(self) -> None:
        m = self.scene.material
        # Scales for the solver: lengths in units of l_0, energies per length in (B + C_tot)/l_0^2.
        self.length_scale = self.rest.l_0
        self.energy_scale = (m.bending_rigidity + m.torsional_rigidity) / self.rest.l_0**2
        self._kernel = None

    @property
    def terms(self) -> list[Effect]:
        """The elastic (strain) effects, in assembly order: the energy-term interface."""
        return [e for e in self.effects if e.kind == "strain"]

    @property
    def term_names(self) -> list[str]:
        return [t.name for t in self.terms]

    @property
    def effect_names(self) -> list[str]:
        """Every effect this model uses, by name (recorded in each result's provenance)."""
        return [e.name for e in self.effects]

    @property
    def material_frame(self) -> bool:
        return any(e.kind == "frame" for e in self.effects)

    @property
    def kernel(self):
        """The compiled kernel of the registered effects (built once per effect universe)."""
        if self._kernel is None:
            from .kernel import kernel_for

            self._kernel = kernel_for()
        return self._kernel

    @property
    def kernel_mask(self) -> int:
        """The bits of this model's effects in its kernel: exactly these are evaluated."""
        return self.kernel.mask(self.effects)

    def twist_coupled(self) -> bool:
        """Does the energy depend on tau_i other than through tau (a bend-twist coupling)?"""
        return any(e.twist_coupled(self.scene) for e in self.effects if e.kind == "strain")

    def rest_at(self, rest: RestConstants, temperature) -> RestConstants:
        """The rest constants at ``temperature`` [C]: ``rest`` changed by every effect of kind
        ``"rest"`` the scene calls for (e.g. thermal untwist); ``rest`` itself when there is none."""
        for e in self.effects:
            if e.kind == "rest":
                rest = e.rest_at(rest, self.scene, temperature)
        return rest

    def rigidities(self, temperature: np.ndarray | float) -> Rigidities:
        """Rigidities at ``temperature`` [C] by the laws of :mod:`tcpa.effects.softening`."""
        return rigidities(self.scene, temperature)


def rest_constants(scene: Scene, alpha_0=None, l_0=None, tau_00=None) -> RestConstants:
    """Derive the rest constants of MODEL.md section 4 (or the straight rest of ``model.rest``).

    ``alpha_0`` [rad], ``l_0`` [m], ``tau_00`` [rad/m] replace the scene's as-made helix when
    given (arrays broadcast: one rest state per point, as a design sweep needs).
    """
    a_s, l_s = scene.rest_helix()
    alpha_0 = a_s if alpha_0 is None else alpha_0
    l_0 = l_s if l_0 is None else l_0
    tau_00 = scene.geometry.initial_internal_twist if tau_00 is None else tau_00
    mat, eff = scene.material, scene.model
    if eff.rest == "straight":
        # An isotropic rod straight and untwisted at rest (the paper's isotropic analysis).
        zero = 0.0 * (alpha_0 + l_0 + tau_00)
        return RestConstants(alpha_0, l_0, tau_00, zero, zero, zero, zero, tau_00, tau_00 + 1.0 / l_0)
    kappa_p = np.cos(alpha_0) / l_0
    tau_p = np.sin(alpha_0) / l_0
    tau_r = tau_00 + tau_p
    tau_c = tau_r if eff.cubic_center == "rest" else 0.0 * tau_r
    if eff.torsion == "A":
        tau_0 = tau_r
    else:
        C = mat.crystallinity * mat.torsional_rigidity
        C_am = (1.0 - mat.crystallinity) * mat.torsional_rigidity
        C_3 = mat.cubic_torsional_rigidity if eff.torsion == "C" else 0.0
        tau_0 = tau_r + (C * tau_00 + C_3 * (tau_r - tau_c) ** 2) / C_am
    return RestConstants(alpha_0, l_0, tau_00, kappa_p, tau_p, tau_0, tau_c, tau_00, tau_00 + 1.0 / l_0)


def build_model(scene: Scene) -> Model:
    """Assemble the model from exactly the effects the scene calls for (the registry, filtered)."""
    if scene.material.bending_rigidity is None:
        raise SceneError("material.bending_rigidity is required for a coiled muscle (it is not set)")
    return Model(scene=scene, rest=rest_constants(scene), effects=effects_for(scene))
