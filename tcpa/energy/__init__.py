"""Energy terms of the helix and their assembly."""

from .base import EnergyTerm, StrainTerm, TermContext, strain_map, strains_to_helix
from .terms import (AxialForceWork, Bending, CubicTorsion, EndTorqueWork, LinearCoupling,
                    OnePhaseTorsion, QuadraticCoupling, TwoPhaseTorsion)

__all__ = ["EnergyTerm", "StrainTerm", "TermContext", "strain_map", "strains_to_helix",
           "AxialForceWork", "Bending", "CubicTorsion", "EndTorqueWork", "LinearCoupling",
           "OnePhaseTorsion", "QuadraticCoupling", "TwoPhaseTorsion"]
