"""The kernel's constants, from their Python definitions.

The core parameter rows (:data:`CORE`) come first in every kernel's layout, in this order, so
their indices are constants of the static numerics; the rows the effects read follow them. The
status codes are :class:`tcpa.solver.status.Status`'s. numba reads these module globals as
compile-time constants.
"""

import math

from tcpa.solver.status import Status

#: The rows the solver reads, first in every layout and in this order, with meaning and unit.
#: ``ILS`` and ``IES`` are derived per point by the kernel (the packed value is ignored).
CORE_ROWS = {
    "A0": ("as-made helix angle alpha_0", "rad"),
    "L0": ("as-made fibre length per coil / 2 pi, l_0", "m"),
    "T00": ("as-made internal twist tau_00", "rad/m"),
    "LINK0": ("as-made linking rate tau_00 + 1/l_0", "rad/m"),
    "R": ("axial force (force control)", "N"),
    "K": ("end torque (free end)", "N m"),
    "LINK": ("linking rate held by a clamped end", "rad/m"),
    "AFIX": ("helix angle imposed by displacement control", "rad"),
    "LS": ("length scale l_0", "m"),
    "ES": ("energy scale (rigidity scale)/l_0^2", "J/m"),
    "ILS": ("1 / LS, derived per point by the kernel", "1/m"),
    "IES": ("1 / ES, derived per point by the kernel", "m/J"),
}
#: The core rows, in their order.
CORE = tuple(CORE_ROWS)
#: The core rows a caller packs (the derived ones are set by the kernel).
PACKED_CORE = CORE[:-2]
_ROW = {name: i for i, name in enumerate(CORE)}
A0 = _ROW["A0"]
L0 = _ROW["L0"]
T00 = _ROW["T00"]
LINK0 = _ROW["LINK0"]
R = _ROW["R"]
K = _ROW["K"]
LINK = _ROW["LINK"]
AFIX = _ROW["AFIX"]
LS = _ROW["LS"]
ES = _ROW["ES"]
ILS = _ROW["ILS"]
IES = _ROW["IES"]

#: The bit of the run-time effect mask that the frame effect locking the internal twist owns
#: (bit 0, always; the strain effects take the bits after it).
LOCK_BIT = 1

# Status codes.
S_CONVERGED = int(Status.CONVERGED)
S_NO_CONVERGENCE = int(Status.NO_CONVERGENCE)
S_INADMISSIBLE = int(Status.INADMISSIBLE)
S_FOLD = int(Status.FOLD)
S_LIMIT_POINT = int(Status.LIMIT_POINT)
S_STRAIGHTENED = int(Status.STRAIGHTENED)
#: Number of status codes (the width of per-status counts).
N_STATUS = len(Status)

# Classification margins: within STRAIGHT [rad] of pi/2 a helix counts as straightened (every
# equation carries cos(alpha), so a small residual there certifies no helix); an unconverged
# iterate past RUNAWAY l_0 is running off to the straight rod, one below FLAT [rad] to a flat
# ring; scaled eigenvalues are O(1), a zero mode shows as ~1e-16, so STABLE_EPS separates them.
STRAIGHT = 1e-4
RUNAWAY = 100.0
FLAT = 1e-6
STABLE_EPS = 1e-9
# Newton: backtracking on the residual norm (Armijo factor, at most MAX_BACKTRACK halvings), a
# point that has not decreased MAX_STALL times running has stalled; a step moves alpha by at
# most MAX_DALPHA [rad], l by at most MAX_DL of itself downward, the scaled link by MAX_DLINK of
# itself (+0.1), and stops short of alpha = +-pi/2 by 1 - EDGE of the room left; a 2x2 or 3x3
# step by cofactors when the determinant exceeds SINGULAR times the scale, else pivoted.
ARMIJO = 1e-4
MAX_BACKTRACK = 6
MAX_STALL = 3
MAX_DALPHA = 0.3
MAX_DL = 0.5
MAX_DLINK = 0.5
EDGE = 0.9
SINGULAR = 1e-10
# A path carries the Newton correction of a point that met the tolerance at its start when the
# correction moves each coordinate by at most CARRY_MAX of its scale (alpha [rad], y1, y2 + 0.1).
CARRY_MAX = 1e-6
# The secant predictor extrapolates by the step over the previous step, at most MAX_STEP_RATIO.
MAX_STEP_RATIO = 16.0
# The quadratic predictor is used where its weight of the solution before last is at most
# MAX_WEIGHT (even steps: 3), else the secant.
MAX_WEIGHT = 6.0
# The predictor's weights are computed ahead for blocks of PRED_BLOCK points.
PRED_BLOCK = 256
HALF_PI = 0.5 * math.pi
#: Quantities the derivatives give per point (see ``_derivs`` of the template).
NW = 19
