"""The paper's isotropic analysis: a rod straight and untwisted at rest (case A0)."""

from __future__ import annotations

import math

from tcpa.physics.model import rest_constants


def isotropic_scene(scene):
    """The scene's rod as the isotropic analysis takes it: case A0, straight rest, no softening."""
    return scene.with_values(
        {
            "model.rest": "straight",
            "model.torsion": "A",
            "model.coupling": 0,
            "model.softening": [],
            "boundary.torsion": "free",
        }
    )


def thompson_clamped(scene, alpha: float = 0.4, force: float = 0.5):
    """The isotropic rod clamped at the linking rate of Thompson's helix with helix angle
    ``alpha`` [rad] under ``force`` [N] (the specification, section 9). Returns (scene, K [N m], l [m])."""
    sc = isotropic_scene(scene)
    B, C = sc.material.bending_rigidity, sc.material.torsional_rigidity
    K = math.sqrt(B * force) * (1 + math.sin(alpha))
    l = B * (1 + math.sin(alpha)) / K
    link = K / C - math.sin(alpha) / l + 1 / l
    rot = sc.geometry.fiber_length * (link - rest_constants(sc).link_0)
    return sc.with_values({"boundary.torsion": "clamped", "boundary.end_rotation": rot}), K, l
