"""The energy terms of MODEL.md section 2 by their term names: the effects of :mod:`tcpa.effects`."""

from ..effects.base import Effect as EnergyTerm  # noqa: F401
from ..effects.bending import Bending  # noqa: F401
from ..effects.coupling_linear import LinearCoupling  # noqa: F401
from ..effects.coupling_quadratic import QuadraticCoupling  # noqa: F401
from ..effects.torsion_cubic import CubicTorsion  # noqa: F401
from ..effects.torsion_one_phase import OnePhaseTorsion  # noqa: F401
from ..effects.torsion_two_phase import TwoPhaseTorsion  # noqa: F401
from ..effects.work_force import AxialForceWork  # noqa: F401
from ..effects.work_torque import EndTorqueWork  # noqa: F401
