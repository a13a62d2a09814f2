"""What an effect is: one piece of physics a scene can call for, in one module.

An effect holds, together:

- ``fields``: the scene fields it reads, with their units;
- :meth:`Effect.enabled`: when the scene switches it on;
- ``rows`` and ``provides``: the kernel parameters its formula reads, and how the values of
  parameters that no other part supplies are computed (e.g. a new rigidity);
- ``formula``: its energy per fibre length and derivatives, a plain Python function of scalars
  that is compiled into the kernel of every effect set that names it (and, being elementwise
  arithmetic, also works on numpy arrays for the vectorised interface);
- :meth:`Effect.couples`: its contribution to the balance equations of MODEL.md section 3,
  written from the printed equations (the reference solver sums these, independently of
  ``formula``);
- ``model_md``: the MODEL.md section it implements.

Kinds (``kind``):

``"strain"``
    An elastic energy in the strains ``q = (kappa, tau, tau_i)`` (curvature, total twist,
    internal twist). ``formula(k, t, i, *rows)`` returns ``(e, g_k, g_t, g_i, h_kk, h_tt, h_ii,
    h_kt, h_ki, h_ti)``; ``outputs`` names the entries that can be non-zero (the kernel adds
    only these).
``"load"``
    The potential of an imposed end load (axial force, end torque): always compiled in, switched
    at run time by the boundary condition.
``"frame"``
    A change of the helix's free coordinates (the material-frame reading locks ``tau_i``).
``"temperature"``
    A law for how parameters change with temperature (evaluated outside the kernel).
``"rest"``
    A change of the rest constants with temperature (``rest_at(rest, scene, T)``), applied
    wherever the model needs the rest state at a temperature (:meth:`tcpa.model.Model.rest_at`).
``"protocol"``
    A property of the test rather than of the muscle (e.g. slack in the clamps), applied where
    predictions are compared with data.

The formula must use only its arguments, ``math`` and literal numbers: its source is copied into
the generated kernel module (see :mod:`tcpa.kernel`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, ClassVar

import numpy as np

#: The ten outputs of a strain formula, in order.
STRAIN_OUTPUTS = ("e", "gk", "gt", "gi", "hkk", "htt", "hii", "hkt", "hki", "hti")


@dataclass(frozen=True)
class TermContext:
    """What an effect may read when evaluated outside the kernel: rigidities at the points'
    temperatures, rest constants, the coupling table, the loads (force R [N], torque K [N m]),
    and the scene and temperatures [C] (for parameters an effect provides itself)."""

    rig: Any
    rest: Any
    coupling: Any
    force: Any = 0.0
    torque: Any = 0.0
    scene: Any = None
    temperature: Any = None


@dataclass(frozen=True)
class Couples:
    """An effect's part of the balance equations: the bending couple ``M = dU/dkappa``, the
    torsional couple ``T = dU/dtau`` and the explicit internal-twist part ``dU/dtau_i`` [N m]."""

    M: Any = 0.0
    T: Any = 0.0
    twist: Any = 0.0


class Effect:
    """Base of every effect (see the module docstring for what each attribute means)."""

    name: ClassVar[str] = "effect"
    kind: ClassVar[str] = "strain"
    model_md: ClassVar[str] = ""
    fields: ClassVar[dict[str, str]] = {}
    rows: ClassVar[tuple[str, ...]] = ()
    provides: ClassVar[dict[str, Callable[[TermContext], Any]]] = {}
    outputs: ClassVar[tuple[str, ...]] = STRAIN_OUTPUTS
    #: Does the energy depend on tau_i other than through tau (bend-twist coupling)? Without any
    #: such effect, a free end under force control has no helical equilibrium unless K R > 0.
    #: Unknown effects are taken to (so the shortcut is never wrongly applied).
    internal_twist_explicit: ClassVar[bool] = True

    formula: ClassVar[Callable[..., tuple] | None] = None

    def enabled(self, scene) -> bool:
        """Whether the scene calls for this effect (by default: when ``[model] extra`` names it)."""
        return self.name in getattr(scene.model, "extra", ())

    def twist_coupled(self, scene) -> bool:
        """Whether, in this scene, the energy depends on tau_i explicitly (see above)."""
        return self.internal_twist_explicit

    def couples(self, ctx: TermContext, kappa, tau, tau_i) -> Couples:
        """This effect's part of the section-3 equations at the strains given. A strain effect
        writes its own; the others add no couple (loads enter the equations explicitly, rest and
        temperature effects act through the rest constants and rigidities)."""
        if self.kind == "strain":
            raise NotImplementedError(f"strain effect {self.name!r} must give its couples")
        return Couples()

    # -- the vectorised energy-term interface (strain effects) ---------------------------------
    def row_values(self, ctx: TermContext) -> list:
        from .rows import value

        return [value(r, ctx) for r in self.rows]

    def in_strains(self, q, ctx: TermContext):
        """Energy [J/m], gradient (3, ...) and Hessian (3, 3, ...) in q, vectorised."""
        q = np.asarray(q, dtype=float)
        shape = q.shape[1:]
        out = type(self).formula(q[0], q[1], q[2], *(np.asarray(v, dtype=float) for v in self.row_values(ctx)))
        out = [np.broadcast_to(np.asarray(o, dtype=float), shape) for o in out]
        e, gk, gt, gi, hkk, htt, hii, hkt, hki, hti = out
        g = np.stack([gk, gt, gi])
        H = np.stack([np.stack([hkk, hkt, hki]), np.stack([hkt, htt, hti]), np.stack([hki, hti, hii])])
        return np.array(e), g, H

    def evaluate(self, x, ctx: TermContext):
        """Energy, gradient (3, ...) and Hessian (3, 3, ...) in x = (alpha, l, tau_i)."""
        from .strains import strain_map, strains_to_helix

        q, J, k2, t2 = strain_map(np.asarray(x, dtype=float))
        e, gq, hq = self.in_strains(q, ctx)
        g, H = strains_to_helix(gq, hq, J, k2, t2)
        return e, g, H

    def __repr__(self) -> str:
        return f"<effect {self.name} ({self.kind})>"
