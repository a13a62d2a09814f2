"""The model a scene calls for: rest constants (derived once), rigidities at a temperature, and
the energy assembled from exactly the terms the scene names (MODEL.md sections 2, 4, 5)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .energy import terms as T
from .energy.base import EnergyTerm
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


@dataclass(frozen=True)
class Rigidities:
    """Rigidities at the requested temperatures (arrays broadcasting with the points).

    B, C, C_am, C_tot [N m^2]; C_3 [N m^3]. ``C`` is the constant crystalline part.
    """

    B: np.ndarray
    C: float
    C_am: np.ndarray
    C_tot: np.ndarray
    C_3: np.ndarray


@dataclass
class Model:
    """A scene turned into numbers: rest constants, temperature laws, and the energy terms."""

    scene: Scene
    rest: RestConstants
    terms: list[EnergyTerm]
    length_scale: float = field(init=False)
    energy_scale: float = field(init=False)

    def __post_init__(self) -> None:
        m = self.scene.material
        # Scales for the solver: lengths in units of l_0, energies per length in (B + C_tot)/l_0^2.
        self.length_scale = self.rest.l_0
        self.energy_scale = (m.bending_rigidity + m.torsional_rigidity) / self.rest.l_0**2

    @property
    def term_names(self) -> list[str]:
        return [t.name for t in self.terms]

    def rigidities(self, temperature: np.ndarray | float) -> Rigidities:
        """Rigidities at ``temperature`` [C] by the linear laws of MODEL.md section 5."""
        m, soft = self.scene.material, set(self.scene.model.softening)
        dt = np.asarray(temperature, dtype=float) - m.T_ref
        B = m.bending_rigidity + (m.bending_rigidity_slope * dt if "bending" in soft else 0.0 * dt)
        C = m.crystallinity * m.torsional_rigidity
        C_am = (1.0 - m.crystallinity) * m.torsional_rigidity + (
            m.amorphous_rigidity_slope * dt if "amorphous" in soft else 0.0 * dt
        )
        C_3 = m.cubic_torsional_rigidity + (m.cubic_rigidity_slope * dt if "cubic" in soft else 0.0 * dt)
        return Rigidities(B=B, C=C, C_am=C_am, C_tot=C + C_am, C_3=C_3)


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
    """Assemble the energy from exactly the effects the scene names (work terms are the solver's)."""
    if scene.material.bending_rigidity is None:
        raise SceneError("material.bending_rigidity is required for a coiled muscle (it is not set)")
    rest = rest_constants(scene)
    eff = scene.model
    terms: list[EnergyTerm] = [T.Bending()]
    if eff.torsion == "A":
        terms.append(T.OnePhaseTorsion())
    else:
        terms.append(T.TwoPhaseTorsion())
        if eff.torsion == "C":
            terms.append(T.CubicTorsion())
    if eff.coupling >= 1:
        terms.append(T.LinearCoupling())
    if eff.coupling == 2:
        terms.append(T.QuadraticCoupling())
    return Model(scene=scene, rest=rest, terms=terms)
