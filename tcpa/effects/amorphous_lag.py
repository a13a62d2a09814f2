"""The amorphous modulus lags the temperature on the relaxation's shift (the specification,
section 16, "the heating rate").

The amorphous group's rigidities relax toward their equilibrium value at the present temperature
in ``t_m(T) = t_m,ref a_T(T)``, ``a_T = t_r(T)/t_r(T_r,ref)`` the shift of the stored twist's
relaxation law (:func:`tcpa.effects.twist_relaxation.relaxation_time`: Arrhenius, WLF above its
transition) and ``t_m,ref`` = ``model.amorphous_lag`` [s] at ``material.relaxation_temperature``.
Under the linear law that is a structural temperature ``T_am``, ``dT_am/dt = (T - T_am)/t_m(T)``,
at which the amorphous group is evaluated, the other groups at ``T``: a state carried in time
that follows the temperature. Only the softening lags: as the fibre cools below ``T_am`` the
phase stiffens at once (``T_am = T``), where a lag at the cold ``T`` would freeze it soft.
``model.amorphous_lag = 0`` is section 5.
"""

from __future__ import annotations

import numpy as np

from tcpa.effects.base import StateEffect, scene_field
from tcpa.effects.softening_lag import lag_step
from tcpa.effects.twist_relaxation import relaxation_time

__all__ = ["AmorphousLag", "lag_time", "structural_path"]


def lag_time(T, t_m, t_ref, E_a, T_ref, T_g=None):
    """``t_m(T) = t_m a_T(T)`` [s] at ``T`` [C]: ``t_m`` [s] at ``T_ref`` on the shift
    ``a_T = t_r(T)/t_r(T_ref)`` of the relaxation law (``t_ref`` [s] at ``T_ref``, ``E_a``
    [J/mol], WLF above ``T_g``)."""
    return t_m * relaxation_time(T, t_ref, E_a, T_ref, T_g) / t_ref


def structural_path(T_start: float, T, dt, t_m, one_sided: bool = False) -> np.ndarray:
    """The structural temperature along a path from ``T_start``: over each step ``k`` the fibre's
    temperature linear from ``T[k]`` to ``T[k + 1]`` (held after the last), the exact step of the
    lag at ``t_m[k]`` [s] (the step's start value); one value more than the steps. ``one_sided``:
    never above the fibre's temperature at the step's end (the phase stiffens at once as it
    cools; only its softening lags)."""
    T = np.asarray(T, dtype=float)
    t_m = np.asarray(t_m, dtype=float)
    out = [float(T_start)]
    for k in range(T.size):
        T1 = T[k + 1] if k + 1 < T.size else T[k]
        x = lag_step(out[-1], float(T[k]), float(T1), float(dt[k]), float(t_m[k]))
        out.append(min(x, float(T1)) if one_sided else x)
    return np.asarray(out)


class AmorphousLag(StateEffect):
    """The amorphous rigidities lag the temperature in t_m(T), on the relaxation's shift."""

    name = "amorphous_lag"
    order = 170
    specification = "section 16 (the heating rate: the amorphous modulus on the same shift)"
    state = "T_amorphous"
    follows = "temperature"
    softens = "amorphous"
    fields = (
        scene_field(
            "model.amorphous_lag",
            float,
            0.0,
            "s",
            "lag t_m of the amorphous rigidities toward their value at the present temperature, at "
            "material.relaxation_temperature, on the relaxation law's shift; 0: none (the "
            "specification, section 16)",
            ge=0,
        ),
    )

    def enabled(self, scene) -> bool:
        return scene.model.amorphous_lag > 0 and "amorphous" in scene.model.softening

    def time_at(self, scene, temperature):
        """``t_m`` [s] at ``temperature`` [C]."""
        m = scene.material
        return lag_time(temperature, scene.model.amorphous_lag, m.relaxation_time, m.relaxation_energy,
                        m.relaxation_temperature, m.relaxation_glass_temperature)  # fmt: skip

    def advance(self, value, target, temperature, dt, scene):
        # ``temperature`` and ``target``: the fibre's at the step's start and end; only the softening lags.
        t_m = float(self.time_at(scene, temperature))
        return min(lag_step(float(value), float(temperature), float(target), float(dt), t_m), float(target))

    def advance_path(self, first, target, temperature, dt, scene):
        # target and temperature are the fibre's temperatures at the steps.
        T = np.asarray(temperature, dtype=float)
        return structural_path(first, T, dt, np.broadcast_to(self.time_at(scene, T), T.shape), one_sided=True)
