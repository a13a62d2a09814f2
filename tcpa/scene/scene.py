"""Scenes: a muscle and a test, read from TOML (:func:`~tcpa.scene.scene.load_scene`) and validated.

A scene holds the tables of :mod:`tcpa.scene.tables`; :func:`scene_class` builds them with the
fields of the registered effects (rebuilt when an effect is registered). Every effect is named
explicitly; cross-field rules are checked in validators that never rewrite another field.
"""

from __future__ import annotations

import copy
import hashlib
import math
import re
import tomllib
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
import tomli_w
from pydantic import Field, ValidationError, create_model, model_validator

from tcpa.effects import assembly, registry
from tcpa.effects.base import ALL_GROUPS, Option, SceneField
from tcpa.errors import RegistryError, SceneError
from tcpa.io.paths import read_text, scene_file
from tcpa.scene.tables import (
    _ALPHA_MARGIN,
    _L0_RANGE,
    _TABLES,
    Actuation,
    Boundary,
    Coupling,
    DataReading,
    Design,
    Fit,
    Geometry,
    Material,
    ModelEffects,
    Protocol,
    Specimen,
    Sweep,
    Temperatures,
    TorsionTest,
    _drop_none,
    _set_dotted,
    _Table,
)

#: Per scene class, the dotted names :meth:`Scene.with_fitted` has found to be fields, split
#: into (table, field) (a fit sets the same few names at every evaluation).
_FITTED_KEYS: dict[type, dict[str, tuple[str, str]]] = {}


class Scene(_Table):
    """A whole scene. ``geometry`` may be absent only for a straight-fibre torsion scene."""

    section: ClassVar[str] = "scene"
    material: Material
    geometry: Geometry | None = None
    coupling: Coupling = Field(default_factory=Coupling)
    model: ModelEffects = Field(default_factory=ModelEffects)
    boundary: Boundary = Field(default_factory=Boundary)
    temperatures: Temperatures = Field(default_factory=Temperatures)
    torsion_test: TorsionTest = Field(default_factory=TorsionTest)
    fit: Fit = Field(default_factory=Fit)
    protocol: Protocol = Field(default_factory=Protocol)
    specimen: Specimen = Field(default_factory=Specimen)
    data: DataReading = Field(default_factory=DataReading)
    sweep: Sweep = Field(default_factory=Sweep)
    design: Design = Field(default_factory=Design)
    actuation: Actuation = Field(default_factory=Actuation)

    @model_validator(mode="after")
    def _effects_rules(self) -> Scene:
        """The rules that span effects (known softening groups, each effect's own rules, every
        rigidity positive over the temperature range): :func:`tcpa.effects.assembly.check_scene`."""
        assembly.check_scene(self)
        return self

    @model_validator(mode="after")
    def _helix_in_range(self) -> Scene:
        """The as-made helix must be one the solver can represent in floating point: refuse,
        naming the fields, helix angles within 1e-6 rad of 0 or pi/2 and coils whose fibre length
        per turn is outside 1e-3 .. 1e6 fibre diameters (their energies under- or overflow)."""
        g = self.geometry
        if g is None:
            return self
        form = (
            "geometry.helix_angle, geometry.fiber_length_per_coil"
            if g.helix_angle is not None
            else "geometry.spring_index, geometry.pitch_ratio"
            if g.spring_index is not None
            else "geometry.coil_radius, geometry.coils_per_length"
        )
        with np.errstate(all="ignore"):
            alpha, l0 = g.rest_helix(self.material.fiber_diameter)
        d = self.material.fiber_diameter
        if not (math.isfinite(alpha) and _ALPHA_MARGIN <= alpha <= math.pi / 2 - _ALPHA_MARGIN):
            raise ValueError(
                f"{form}: the as-made helix angle is {alpha:.6g} rad, within {_ALPHA_MARGIN:g} rad "
                "of a flat ring (0) or a straight rod (pi/2): not a coil the model can represent"
            )
        ratio = l0 / d
        if not (math.isfinite(ratio) and _L0_RANGE[0] <= ratio <= _L0_RANGE[1]):
            raise ValueError(
                f"{form}: the fibre length per turn / 2 pi is l_0 = {l0:.6g} m, {ratio:.3g} fibre "
                f"diameters; it must be within {_L0_RANGE[0]:g} .. {_L0_RANGE[1]:g} diameters "
                "(outside, the helix's energies under- or overflow)"
            )
        if not math.isfinite(g.initial_internal_twist * l0):
            raise ValueError(
                f"geometry.initial_internal_twist = {g.initial_internal_twist!r}: too large for l_0 = {l0:g} m"
            )
        return self

    @property
    def temperature_range(self) -> tuple[float, float]:
        ts = (self.material.T_ref, self.temperatures.low, self.temperatures.actuation)
        return min(ts), max(ts)

    def rest_helix(self) -> tuple[float, float]:
        """As-made ``(alpha_0 [rad], l_0 [m])``; a clear error if the scene has no geometry."""
        if self.geometry is None:
            raise SceneError("this stage needs a coiled muscle: the scene has no [geometry] table")
        return self.geometry.rest_helix(self.material.fiber_diameter)

    @property
    def fiber_area(self) -> float:
        """Cross-section of the fibre, pi d^2 / 4 [m^2] (the stress scale)."""
        return math.pi * self.material.fiber_diameter**2 / 4.0

    @property
    def coil(self) -> Geometry:
        """The ``[geometry]`` table of a coiled muscle (a clear error if the scene has none)."""
        if self.geometry is None:
            raise SceneError("this stage needs a coiled muscle: the scene has no [geometry] table")
        return self.geometry

    @property
    def muscle_length(self) -> float:
        """Length of the muscle at rest, S sin(alpha_0) [m]."""
        return self.coil.fiber_length * math.sin(self.rest_helix()[0])

    def __reduce__(self):
        # The class is built from the registered effects: rebuild from the text, not by reference.
        return (scene_from_toml, (self.to_toml(),))

    def to_toml(self) -> str:
        """The resolved scene as TOML text (``None`` fields left out)."""
        return tomli_w.dumps(_drop_none(self.model_dump(mode="json")))

    def sha256(self) -> str:
        return hashlib.sha256(self.to_toml().encode()).hexdigest()

    def with_fitted(self, values: dict[str, Any], check: bool = True) -> Scene:
        """A new scene with dotted-path values of existing fields replaced, checked by the rules
        that span effects (the rigidities positive over the range, ...; unless ``check`` is
        off) but not revalidated field by field: the fast path of a fit, whose values stay
        within their bounds. Raises ValueError naming the rule that fails."""
        tables: dict[str, dict] = {}
        known = _FITTED_KEYS.setdefault(type(self), {})
        for key, v in values.items():
            split = known.get(key)
            if split is None:
                table, name = key.split(".", 1)
                if table not in _TABLES or name not in type(getattr(self, table)).model_fields:
                    raise SceneError(f"{key!r}: no such scene field")
                split = known[key] = (table, name)
            tables.setdefault(split[0], {})[split[1]] = v
        new = self.model_copy(update={t: getattr(self, t).model_copy(update=u) for t, u in tables.items()})
        if check:
            assembly.check_scene(new)
        return new

    def value(self, key: str) -> Any:
        """The value of a dotted scene name (``"material.bending_rigidity"``)."""
        table, name = key.split(".", 1)
        part = getattr(self, table, None)
        if part is None or name not in type(part).model_fields:
            raise SceneError(f"{key!r}: no such scene field")
        return getattr(part, name)

    def with_values(self, values: dict[str, Any]) -> Scene:
        """A new, validated scene with dotted-path values replaced (this scene is unchanged)."""
        data = self.model_dump(mode="python")
        for key, value in values.items():
            _set_dotted(data, key, value)
        return _validate(data, source="overrides")


def _field_definition(f: SceneField):
    desc = f.description + (f" [{f.unit}]" if f.unit and f.unit != "-" else (" [-]" if f.unit == "-" else ""))
    if f.default == ALL_GROUPS:
        return (f.type, Field(default_factory=lambda: list(assembly.softening_groups()), description=desc))
    if isinstance(f.default, (list, dict)):
        d = f.default
        return (f.type, Field(default_factory=lambda: copy.deepcopy(d), description=desc, **dict(f.constraints)))
    return (f.type, Field(f.default, description=desc, **dict(f.constraints)))


def _table_definitions(fields) -> dict[str, dict[str, tuple]]:
    """Per table: the pydantic field definitions of the declared fields and options (options of
    one path merge into one closed list of values)."""
    plain: dict[str, SceneField] = {}
    options: dict[str, list[Option]] = {}
    for f in fields:
        if f.table not in _TABLES:
            raise RegistryError(f"scene field {f.path!r}: no table [{f.table}] (tables: {', '.join(_TABLES)})")
        if isinstance(f, Option):
            options.setdefault(f.path, []).append(f)
        elif plain.setdefault(f.path, f) != f:
            raise RegistryError(f"scene field {f.path!r} is declared twice, differently: {plain[f.path]} and {f}")
    out: dict[str, dict[str, tuple]] = {t: {} for t in _TABLES}
    for f in plain.values():
        out[f.table][f.name] = _field_definition(f)
    for path, opts in options.items():
        values = list(dict.fromkeys(o.value for o in opts))
        defaults = {o.value for o in opts if o.default}
        if len(defaults) != 1:
            raise RegistryError(f"scene option {path!r} needs exactly one default value (declared: {sorted(defaults)})")
        desc = "; ".join(f"{o.value!r}: {o.description}" for o in opts)
        out[opts[0].table][opts[0].name] = (Literal[tuple(values)], Field(defaults.pop(), description=desc))
    return out


_CLASSES: dict[int, type] = {}


def scene_class() -> type[Scene]:
    """The scene model of the registered effects (built once per registry version)."""
    v = registry.version()
    cls = _CLASSES.get(v)
    if cls is not None:
        return cls
    defs = _table_definitions(assembly.scene_fields())
    tables = {
        # (the fields are the effects' declarations, known only at run time)
        name: create_model(base.__name__, __base__=base, __module__=__name__, **defs[name])  # type: ignore[call-overload]
        if defs[name]
        else base
        for name, base in _TABLES.items()
    }
    top = {
        name: (t | None, None)
        if name == "geometry"
        else ((t, ...) if name == "material" else (t, Field(default_factory=t)))
        for name, t in tables.items()
    }
    cls = create_model("Scene", __base__=Scene, __module__=__name__, **top)  # type: ignore[call-overload]
    _CLASSES.clear()
    _CLASSES[v] = cls
    return cls


def scene_from_toml(text: str) -> Scene:
    """A scene from its TOML text (as written by :meth:`Scene.to_toml`)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"scene text: not valid TOML: {exc}") from None
    return _validate(data, source="scene text")


def field_unit(path: str) -> str:
    """The unit of a dotted scene field, from its declaration (an effect's, or a table's
    description ``[...]``); "" when it has none or is not a field."""
    for f in assembly.scene_fields():
        if isinstance(f, SceneField) and f.path == path:
            return f.unit
    table, _, name = path.partition(".")
    info = _TABLES[table].model_fields.get(name) if table in _TABLES else None
    desc = (info.description or "") if info is not None else ""
    units = [u for u in re.findall(r"\[([^\]]+)\]", desc) if "," not in u]  # "[J/(kg K)]", not "[low, high]"
    return units[-1] if units else ""


def parse_override(text: str) -> tuple[str, Any]:
    """Parse one ``--set dotted.name=value`` (value read as TOML, else as a bare string;
    ``none`` or ``null`` unsets an optional value, which TOML cannot write)."""
    if "=" not in text:
        raise SceneError(f"--set {text!r}: expected dotted.name=value")
    key, raw = text.split("=", 1)
    key, raw = key.strip(), raw.strip()
    if raw.lower() in ("none", "null"):
        return key, None
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def _validate(data: dict, source: str) -> Scene:
    try:
        return scene_class().model_validate(data)
    except ValidationError as exc:
        parts = []
        for err in exc.errors():
            loc = ".".join(str(p) for p in err["loc"] if p not in ("function-after",))
            msg = err["msg"].removeprefix("Value error, ")
            value = err.get("input")
            shown = "" if isinstance(value, dict) or err["type"] == "value_error" else f" = {value!r}"
            # Cross-field rules name their fields in the message; a table-level rule names its table.
            parts.append(f"{loc}{shown}: {msg}" if loc else msg)
        raise SceneError(f"{source}: " + "; ".join(parts)) from None


def load_scene(path: str | Path, overrides: dict[str, Any] | None = None) -> Scene:
    """Read a scene TOML file (or a bundled scene by name), apply overrides, validate it.

    Parameters
    ----------
    path : str or Path
        A scene file, or the name of a bundled scene (``"dma"``; ``tcpa scenes`` lists them).
    overrides : dict, optional
        Dotted names to values, e.g. ``{"model.torsion": "A", "coupling.B_C1": -1e-5}``; the
        command line takes the same as repeated ``--set name=value``.

    Returns
    -------
    Scene
        The validated scene (the rules that span effects checked too).

    Raises
    ------
    SceneError
        A file that is not valid TOML, or a field, value or rule that fails: the message names
        the field, the value and the reason.
    FileNotFoundError
        No such file (:class:`~tcpa.errors.NotFoundError`: and no bundled scene of that name).
    """
    path = scene_file(path)
    text = read_text(path, "scene", SceneError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: not valid TOML: {exc}") from None
    data = copy.deepcopy(data)
    for key, value in (overrides or {}).items():
        _set_dotted(data, key, value)
    return _validate(data, source=str(path))
