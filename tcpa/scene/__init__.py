"""Scenes: the material table, geometry, model effects, boundary conditions, test protocols.

A scene is read from a TOML file with :func:`~tcpa.scene.scene.load_scene` (a file, or a bundled scene by name);
:mod:`.tables` holds the tables every scene has, :mod:`.scene` the :class:`~tcpa.scene.scene.Scene` built with the
fields of the registered effects, its loading and overrides; :mod:`.cases` the paper's six
formulations by code.
"""

from tcpa.errors import SceneError
from tcpa.scene.scene import Scene, field_unit, load_scene, parse_override, scene_class, scene_from_toml

__all__ = ["Scene", "SceneError", "field_unit", "load_scene", "parse_override", "scene_class", "scene_from_toml"]
