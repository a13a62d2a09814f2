"""The energy-term interface of the effects (kept for code written against it).

The formulas live in :mod:`tcpa.effects`, one module per effect; each strain effect gives its
energy, gradient and Hessian in the strains (``in_strains``) and in the helix variables
(``evaluate``), vectorised. This package re-exports them under their term names.
"""

from ..effects.base import Effect as EnergyTerm
from ..effects.base import TermContext
from ..effects.strains import strain_map, strains_to_helix
from .terms import (AxialForceWork, Bending, CubicTorsion, EndTorqueWork, LinearCoupling,
                    OnePhaseTorsion, QuadraticCoupling, TwoPhaseTorsion)

StrainTerm = EnergyTerm

__all__ = ["EnergyTerm", "StrainTerm", "TermContext", "strain_map", "strains_to_helix",
           "AxialForceWork", "Bending", "CubicTorsion", "EndTorqueWork", "LinearCoupling",
           "OnePhaseTorsion", "QuadraticCoupling", "TwoPhaseTorsion"]
