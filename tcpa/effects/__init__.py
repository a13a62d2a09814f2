"""The effects the model is assembled from: one module per effect (see :mod:`.base`).

=========================  ===========  ===============================================
effect                     kind         MODEL.md
=========================  ===========  ===============================================
``bending``                strain       section 2, U_B
``torsion_one_phase``      strain       section 2, U_T case A
``torsion_two_phase``      strain       section 2, U_T cases B, C; sections 4, 5
``torsion_cubic``          strain       section 2, U_T case C; section 6.1
``coupling_linear``        strain       section 2, U_C case 1
``coupling_quadratic``     strain       section 2, U_C case 2
``work_force``             load         section 2, W_R; section 7
``work_torque``            load         section 2, W_K; section 7
``temperature_softening``  temperature  section 5
``softening_lag``          time         section 13 (heating-rate dependence)
``thermal_untwist``        rest         section 13 (Haines et al. 2014)
``material_frame``         frame        section 12
``slack``                  protocol     (test protocol: rest-length offset)
=========================  ===========  ===============================================
"""

from . import registry
from .base import Couples, Effect, TermContext
from .bending import Bending
from .coupling_linear import LinearCoupling
from .coupling_quadratic import QuadraticCoupling
from .material_frame import MaterialFrame
from .registry import effects_for, register, registered, unregister
from .slack import Slack
from .softening import Rigidities, TemperatureSoftening, rigidities
from .softening_lag import SofteningLag
from .thermal_untwist import ThermalUntwist
from .torsion_cubic import CubicTorsion
from .torsion_one_phase import OnePhaseTorsion
from .torsion_two_phase import TwoPhaseTorsion
from .work_force import AxialForceWork
from .work_torque import EndTorqueWork

for _cls in (Bending, OnePhaseTorsion, TwoPhaseTorsion, CubicTorsion, LinearCoupling, QuadraticCoupling,
             AxialForceWork, EndTorqueWork, TemperatureSoftening, SofteningLag, ThermalUntwist, MaterialFrame, Slack):
    if _cls.name not in registry.names():
        registry.register(_cls)

__all__ = ["Effect", "TermContext", "Couples", "Rigidities", "rigidities", "register", "registered",
           "unregister", "effects_for", "registry", "Bending", "OnePhaseTorsion", "TwoPhaseTorsion",
           "CubicTorsion", "LinearCoupling", "QuadraticCoupling", "AxialForceWork", "EndTorqueWork",
           "TemperatureSoftening", "SofteningLag", "ThermalUntwist", "MaterialFrame", "Slack"]
