"""Softening lag (MODEL.md section 13): the heating rate changes the softening.

Each softening rigidity ``X`` (B, C_am, C_3) relaxes toward its equilibrium value at the current
temperature, ``dX/dt = (X_eq(T) - X)/t_r``. Every law ``X_eq`` is linear in T (section 5), so the
rigidities at any time are their laws at one lagged temperature ``T_eff`` with
``dT_eff/dt = (T - T_eff)/t_r`` (:func:`tcpa.thermal.lagged`); time-domain stages solve each step
at ``T_eff``. ``t_r = 0`` is section 5. For a ramp at rate r over dT the fraction of the
equilibrium softening reached at its end is ``f = 1 - x (1 - exp(-1/x))``, ``x = r t_r / dT``.

Fields: ``model.softening_lag`` t_r [s]. A static stage (a DMA ramp, an isobaric test) is at
equilibrium by definition and ignores it. With thermal untwist also on, the untwist follows
``T_eff`` too (one temperature per step).
"""

from __future__ import annotations

from .base import Effect


class SofteningLag(Effect):
    """The softening rigidities lag the temperature with relaxation time t_r."""

    name = "softening_lag"
    kind = "time"
    model_md = "section 13 (softening lag)"
    fields = {"model.softening_lag": "s"}
    internal_twist_explicit = False

    def enabled(self, scene) -> bool:
        return scene.model.softening_lag > 0

