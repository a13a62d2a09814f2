"""The material-frame reading of the rest curvature (MODEL.md section 12).

Fields: ``model.bending_frame = "material"``. The rest curvature is set in the material, so a
uniform helix is an equilibrium only with the internal twist held at its as-made value
(``tau_i = tau_00``): the free coordinates are ``alpha`` and ``l`` (and with a clamped end ``l``
stays ``l_0`` as well). It contributes no energy; it changes which coordinates the kernel
solves for (a compile-time choice of the kernel, :mod:`tcpa.kernel`), and the first-order
coupling then vanishes identically.
"""

from __future__ import annotations

from .base import Effect


class MaterialFrame(Effect):
    """Internal twist locked at tau_00 (rest curvature fixed in the material frame)."""

    name = "material_frame"
    kind = "frame"
    model_md = "section 12"
    fields = {"model.bending_frame": "material"}
    internal_twist_explicit = False
    locks_internal_twist = True

    def enabled(self, scene) -> bool:
        return scene.model.bending_frame == "material"

