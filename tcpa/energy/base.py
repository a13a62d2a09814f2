"""The energy-term interface (see :mod:`tcpa.effects.base`, where it is defined)."""

from ..effects.base import Effect as EnergyTerm  # noqa: F401
from ..effects.base import TermContext  # noqa: F401
from ..effects.strains import strain_map, strains_to_helix  # noqa: F401

StrainTerm = EnergyTerm
