"""Temperature softening of the rigidities (MODEL.md section 5): the one place for their laws.

Each softening rigidity varies linearly, ``X(T) = X_ref + zeta_X (T - T_ref)`` for ``X`` in
``{B, C_am, C_3}``; the crystalline rigidity ``C = Lambda C_tot`` is constant and
``C_am(T_ref) = (1 - Lambda) C_tot``. In case A the single rigidity softens as
``C_tot(T) = C + C_am(T)``. Fields: ``material.bending_rigidity_slope`` [N m^2/C],
``material.amorphous_rigidity_slope`` zeta_C [N m^2/C], ``material.cubic_rigidity_slope``
zeta_C3 [N m^3/C], ``material.T_ref`` [C]; ``model.softening`` names which of ``bending``,
``amorphous``, ``cubic`` soften (the others keep their T_ref value).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import Effect


def linear_law(value_ref, slope, dT):
    """``X(T) = X_ref + zeta_X (T - T_ref)``: the temperature law of every softening rigidity."""
    return value_ref + slope * dT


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


def rigidities(scene, temperature) -> Rigidities:
    """Rigidities of the scene at ``temperature`` [C] (any shape) by the laws above."""
    m, soft = scene.material, set(scene.model.softening)
    dt = np.asarray(temperature, dtype=float) - m.T_ref
    zero = 0.0 * dt
    B_ref = m.bending_rigidity if m.bending_rigidity is not None else np.nan
    B = linear_law(B_ref, m.bending_rigidity_slope if "bending" in soft else 0.0, dt) + zero
    C = m.crystallinity * m.torsional_rigidity
    C_am = linear_law((1.0 - m.crystallinity) * m.torsional_rigidity,
                      m.amorphous_rigidity_slope if "amorphous" in soft else 0.0, dt) + zero
    C_3 = linear_law(m.cubic_torsional_rigidity, m.cubic_rigidity_slope if "cubic" in soft else 0.0, dt) + zero
    return Rigidities(B=B, C=C, C_am=C_am, C_tot=C + C_am, C_3=C_3)


class TemperatureSoftening(Effect):
    """The rigidities named in ``model.softening`` soften linearly with temperature."""

    name = "temperature_softening"
    kind = "temperature"
    model_md = "section 5"
    fields = {"material.bending_rigidity_slope": "N m^2/C", "material.amorphous_rigidity_slope": "N m^2/C",
              "material.cubic_rigidity_slope": "N m^3/C", "material.T_ref": "C", "model.softening": "list"}
    internal_twist_explicit = False

    def enabled(self, scene) -> bool:
        return bool(scene.model.softening)

