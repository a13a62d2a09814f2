"""Scenes: the material table, geometry, model effects, boundary conditions and temperatures.

A scene is read from a TOML file with :func:`load_scene`. Every table forbids unknown fields
and suggests the closest valid name; every effect is named explicitly; cross-field rules are
checked in validators that never rewrite another field. All quantities are SI unless the field
says otherwise (temperatures in degrees Celsius).
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import math
import tomllib
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
import tomli_w
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator


class SceneError(ValueError):
    """A scene that cannot be used, with a message naming the field, the value and the reason."""


class _Table(BaseModel):
    """Base of every scene table: unknown fields are refused with the closest valid name."""

    model_config = ConfigDict(extra="forbid", validate_assignment=False)

    @model_validator(mode="before")
    @classmethod
    def _refuse_unknown(cls, data: Any) -> Any:
        if isinstance(data, dict):
            known = set(cls.model_fields)
            for key in data:
                if key not in known:
                    close = difflib.get_close_matches(str(key), sorted(known), n=3, cutoff=0.5)
                    hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
                    raise ValueError(
                        f"unknown field {key!r} in [{cls.section}]{hint} "
                        f"(valid: {', '.join(sorted(known))})"
                    )
        return data

    section: ClassVar[str] = "scene"


def _check_grid(v: tuple[float, float, int], name: str, min_count: int) -> tuple[float, float, int]:
    """A (low, high, count) grid: finite ends and at least ``min_count`` points."""
    lo, hi, n = v
    if n < min_count:
        raise ValueError(f"{name} = {list(v)!r}: the count must be >= {min_count} (a grid with too few points)")
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"{name} = {list(v)!r}: the range must be finite")
    return v


def _finite(name: str, value: float | None) -> float | None:
    if value is not None and not math.isfinite(value):
        raise ValueError(f"{name} = {value!r} is not a finite number")
    return value


class Material(_Table):
    """A material table of the paper. Rigidities in N m^2 (cubic in N m^3), slopes per degree C."""

    section: ClassVar[str] = "material"
    source: str = Field("", description="which table of which paper (or lab) these values come from")
    T_ref: float = Field(25.0, description="reference temperature of the table [C]")
    fiber_diameter: float = Field(1.0e-3, gt=0, description="fibre diameter d [m]")
    density: float = Field(1000.0, gt=0, description="fibre density [kg/m^3]")
    bending_rigidity: float | None = Field(None, gt=0, description="bending rigidity B at T_ref [N m^2]")
    torsional_rigidity: float = Field(..., gt=0, description="total linear torsional rigidity C_tot at T_ref [N m^2]")
    crystallinity: float = Field(0.3, ge=0, lt=1, description="crystalline fraction Lambda: C = Lambda C_tot [-]")
    cubic_torsional_rigidity: float = Field(0.0, description="second-order torsional rigidity C_3 at T_ref [N m^3]")
    bending_rigidity_slope: float = Field(0.0, description="dB/dT [N m^2 / C]")
    amorphous_rigidity_slope: float = Field(0.0, description="zeta_C = dC_am/dT [N m^2 / C]")
    cubic_rigidity_slope: float = Field(0.0, description="zeta_C3 = dC_3/dT [N m^3 / C]")
    untwist_rate: float = Field(0.0, description="thermal untwist u: shift of the stress-free twist per degree [rad/m / C] (model.thermal_untwist)")

    @field_validator("*", mode="after")
    @classmethod
    def _check_finite(cls, v: Any, info: Any) -> Any:
        if isinstance(v, float):
            _finite(f"material.{info.field_name}", v)
        return v


class Geometry(_Table):
    """The as-made rest helix, in exactly one of three forms, plus the fibre length and tau_00."""

    section: ClassVar[str] = "geometry"
    helix_angle: float | None = Field(None, gt=0, lt=math.pi / 2, description="alpha_0 [rad]")
    fiber_length_per_coil: float | None = Field(None, gt=0, description="l_0, fibre length of one turn / 2 pi [m]")
    spring_index: float | None = Field(None, gt=0, description="SI = D/d, mean coil diameter over fibre diameter [-]")
    pitch_ratio: float | None = Field(None, gt=0, description="P/d, pitch over fibre diameter [-]")
    coil_radius: float | None = Field(None, gt=0, description="coil radius a to the fibre centre line [m]")
    coils_per_length: float | None = Field(None, gt=0, description="coils per muscle length n [1/m]")
    fiber_length: float = Field(0.4, gt=0, description="fibre length S [m]")
    initial_internal_twist: float = Field(0.0, description="tau_00, the as-made internal twist [rad/m]")

    @field_validator("*", mode="after")
    @classmethod
    def _check_finite(cls, v: Any, info: Any) -> Any:
        if isinstance(v, float):
            _finite(f"geometry.{info.field_name}", v)
        return v

    @model_validator(mode="after")
    def _one_form(self) -> "Geometry":
        forms = {
            "helix_angle + fiber_length_per_coil": (self.helix_angle, self.fiber_length_per_coil),
            "spring_index + pitch_ratio": (self.spring_index, self.pitch_ratio),
            "coil_radius + coils_per_length": (self.coil_radius, self.coils_per_length),
        }
        complete = [k for k, (a, b) in forms.items() if a is not None and b is not None]
        partial = [k for k, (a, b) in forms.items() if (a is None) != (b is None)]
        if partial:
            raise ValueError(f"geometry form '{partial[0]}' is incomplete: give both fields")
        if len(complete) != 1:
            raise ValueError(
                "geometry needs exactly one rest-helix form, one of: "
                + "; ".join(forms) + f" (got {len(complete)})"
            )
        return self

    def rest_helix(self, fiber_diameter: float) -> tuple[float, float]:
        """The as-made ``(alpha_0 [rad], l_0 [m])`` from whichever form the scene gives."""
        if self.helix_angle is not None:
            return float(self.helix_angle), float(self.fiber_length_per_coil)
        if self.spring_index is not None:
            a = self.spring_index * fiber_diameter / 2.0
            b = self.pitch_ratio * fiber_diameter / (2.0 * math.pi)
        else:
            a = float(self.coil_radius)
            b = 1.0 / (2.0 * math.pi * self.coils_per_length)
        return math.atan2(b, a), math.hypot(a, b)


class Coupling(_Table):
    """Bend-twist coupling constants: B_C1 [N m^2], B_C2 [N m^3], tau_i2 [rad/m]."""

    section: ClassVar[str] = "coupling"
    B_C1: float = Field(0.0, description="first-order bend-twist coupling [N m^2]")
    B_C2: float = Field(0.0, description="second-order bend-twist coupling [N m^3]")
    tau_i2: float = Field(0.0, description="internal-twist centre of the second-order coupling [rad/m]")

    @field_validator("*", mode="after")
    @classmethod
    def _check_finite(cls, v: Any, info: Any) -> Any:
        return _finite(f"coupling.{info.field_name}", v)


SOFTENING = ("bending", "amorphous", "cubic")
_ALPHA_MARGIN = 1e-6  # [rad] an as-made helix angle this close to 0 or pi/2 is refused
_L0_RANGE = (1e-3, 1e6)  # l_0 / d range of an as-made helix


class ModelEffects(_Table):
    """Which physics the scene calls for; every effect is named, none is inferred."""

    section: ClassVar[str] = "model"
    torsion: Literal["A", "B", "C"] = Field("B", description="A one phase; B two phases; C two phases + cubic")
    coupling: Literal[0, 1, 2] = Field(1, description="bend-twist coupling order: 0 none, 1, 2")
    cubic_center: Literal["rest", "zero"] = Field("rest", description="centre of the cubic term: rest total twist, or zero (appendix)")
    softening: list[Literal["bending", "amorphous", "cubic"]] = Field(
        default_factory=lambda: list(SOFTENING), description="rigidities that vary with temperature"
    )
    rest: Literal["as_made", "straight"] = Field("as_made", description="rest constants: as-made helix, or straight untwisted rod")
    bending_frame: Literal["normal", "material"] = Field(
        "normal", description="rest curvature turning with the normal (paper) or fixed in the material frame"
    )
    thermal_untwist: bool = Field(False, description="heating shifts the stress-free twists by material.untwist_rate (MODEL.md section 13)")
    slack: bool = Field(False, description="the muscle's rest length is offset from the clamp length by protocol.slack (no compression when slack)")
    softening_lag: float = Field(0.0, ge=0, description="relaxation time t_r of the softening rigidities toward their value at the current temperature [s]; 0: none (MODEL.md section 13)")
    extra: list[str] = Field(default_factory=list, description="further effects by registered name (tcpa.effects.register)")

    @field_validator("softening")
    @classmethod
    def _unique(cls, v: list[str]) -> list[str]:
        if len(set(v)) != len(v):
            raise ValueError(f"model.softening = {v!r} names an effect twice")
        return v


class Boundary(_Table):
    """End conditions: axial force or displacement control; torsionally free or clamped."""

    section: ClassVar[str] = "boundary"
    axial: Literal["force", "displacement"] = Field("force", description="which axial quantity is imposed")
    torsion: Literal["free", "clamped"] = Field("clamped", description="free end (torque given) or clamped (rotation held)")
    torque: float = Field(0.0, description="end torque K on a free end [N m]")
    end_rotation: float = Field(0.0, description="end rotation imposed on a clamped end, from the as-made state [rad]")

    @field_validator("torque", "end_rotation")
    @classmethod
    def _f(cls, v: float, info: Any) -> float:
        return _finite(f"boundary.{info.field_name}", v)


class Temperatures(_Table):
    """The two temperatures of a test [C]."""

    section: ClassVar[str] = "temperatures"
    low: float = Field(25.0, description="passive (low) temperature [C]")
    actuation: float = Field(62.0, description="actuation temperature [C]")

    @field_validator("low", "actuation")
    @classmethod
    def _f(cls, v: float, info: Any) -> float:
        return _finite(f"temperatures.{info.field_name}", v)


class TorsionTest(_Table):
    """The torsion test of the straight twisted fibre."""

    section: ClassVar[str] = "torsion_test"
    length: float = Field(0.1, gt=0, description="test length L of the straight fibre [m]")
    initial_internal_twist: float = Field(50.0, description="tau_00 of the straight fibre [rad/m]")


class Fit(_Table):
    """What a fit frees, and how it searches."""

    section: ClassVar[str] = "fit"
    free: dict[str, tuple[float, float]] = Field(default_factory=dict, description="dotted scene name -> [low, high] bounds")
    case: str = Field("B1", description="formulation: torsion letter + coupling digit (A1 ... C2), or 'all'")
    trials: int = Field(5000, gt=0, description="optuna trials (paper protocol)")
    seed: int = Field(0, description="random seed; the same seed repeats a fit")
    method: Literal["paper", "fast"] = Field("fast", description="paper: TPE + Hyperband; fast: multistart + least squares")
    starts: int = Field(24, gt=0, description="multistart points of the fast route")

    @field_validator("free")
    @classmethod
    def _bounds(cls, v: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
        for k, (lo, hi) in v.items():
            if not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
                raise ValueError(f"fit.free.{k} = [{lo}, {hi}]: bounds must be finite with low < high")
        return v


class Protocol(_Table):
    """Loads of a simulated test (N or strain, as the axial boundary condition says)."""

    section: ClassVar[str] = "protocol"
    preload: float = Field(0.01, ge=0, description="preload of the free-contraction step [N]")
    max_force: float = Field(2.0, gt=0, description="top of the tensile ramp [N]")
    max_strain: float = Field(0.3, gt=0, description="top of a displacement ramp [-]")
    points: int = Field(41, ge=2, description="points of a ramp")
    loads: list[float] = Field(default_factory=list, description="isobaric loads [N]; empty: a ramp to max_force")
    twists: list[float] = Field(default_factory=list, description="tau_00 values for work against tau_00 [rad/m]")
    slack: float = Field(0.0, gt=-0.5, lt=0.5, description="rest length of the muscle over the clamp length at zero strain, minus 1 [-] (model.slack)")


class Sweep(_Table):
    """Grids of the design study."""

    section: ClassVar[str] = "sweep"
    spring_index: tuple[float, float, int] = Field((1.5, 8.0, 50), description="SI range and count")
    pitch_ratio: tuple[float, float, int] = Field((1.0, 2.0, 50), description="P/d range and count")
    twist: tuple[float, float, int] = Field((0.0, 200.0, 50), description="tau_00 range [rad/m] and count")
    pitch_ratio_fixed: float = Field(1.1, gt=0, description="P/d of the (SI, tau_00) map")
    twist_fixed: float = Field(50.0, description="tau_00 of the (P/d, SI) map [rad/m]")
    loads: int = Field(100, ge=2, description="loads scanned per geometry (geometric spacing from max_force/1000)")
    max_force: float = Field(2.0, gt=0, description="largest load scanned [N]")

    @field_validator("spring_index", "pitch_ratio", "twist")
    @classmethod
    def _grid(cls, v: tuple[float, float, int], info: Any) -> tuple[float, float, int]:
        return _check_grid(v, f"sweep.{info.field_name}", min_count=1)


class Design(_Table):
    """A design task (``tcpa design``): a stroke at a load, a temperature limit, the ranges."""

    section: ClassVar[str] = "design"
    stroke: float = Field(0.1, gt=0, description="required actuation strain, contraction positive [-]")
    load: float = Field(1.0, gt=0, description="load the muscle lifts [N]")
    max_temperature: float = Field(62.0, description="highest actuation temperature allowed [C]")
    spring_index: tuple[float, float, int] = Field((1.5, 8.0, 27), description="SI range and count")
    pitch_ratio: tuple[float, float, int] = Field((1.0, 2.0, 21), description="P/d range and count")
    twist: tuple[float, float, int] = Field((0.0, 300.0, 31), description="tau_00 range [rad/m] and count (scanned)")
    muscle_length: float | None = Field(None, gt=0, description="muscle length at rest [m] (default: the scene's)")
    objective: Literal["work", "stiffness", "fiber_length", "twist"] = Field("work", description="what the recommended design maximises (fibre length and twist: minimises)")

    @field_validator("spring_index", "pitch_ratio", "twist")
    @classmethod
    def _grid(cls, v: tuple[float, float, int], info: Any) -> tuple[float, float, int]:
        _check_grid(v, f"design.{info.field_name}", min_count=2)
        if not v[0] < v[1]:
            raise ValueError(f"design.{info.field_name} = {list(v)!r}: need low < high")
        return v


class Actuation(_Table):
    """Actuation in time (``tcpa simulate-actuation``): the heat input, the lumped thermal model
    of the fibre, the load, and an optional controller."""

    section: ClassVar[str] = "actuation"
    input: Literal["current", "voltage", "power", "bath", "temperature"] = Field(
        "current", description="what drives the heating: current [A], voltage [V], power [W], bath temperature [C], or a prescribed fibre temperature [C]")
    profile: Literal["step", "square", "ramp", "sine", "csv"] = Field("step", description="shape of the input in time")
    amplitude: float = Field(0.5, description="input level (A, V, W or C as input says; for ramp: its rate per second)")
    offset: float = Field(0.0, description="input level before the step / around which the sine swings")
    t_on: float = Field(0.0, ge=0, description="time the step starts [s]")
    t_off: float | None = Field(None, description="time the step ends [s] (none: stays on)")
    period: float = Field(2.0, gt=0, description="period of square and sine inputs [s]")
    duty: float = Field(0.5, gt=0, le=1, description="duty cycle of a square input [-]")
    csv: str | None = Field(None, description="CSV with time_s and current_A / voltage_V / power_W / temperature_C")
    duration: float = Field(10.0, gt=0, description="simulated time [s]")
    steps: int = Field(10000, ge=2, description="time steps")
    ambient: float = Field(25.0, description="ambient (air or bath before the step) temperature [C]")
    specific_heat: float = Field(1700.0, gt=0, description="specific heat of the fibre [J/(kg K)] (nylon 6,6 about 1.7 kJ/(kg K))")
    h: float | None = Field(None, gt=0, description="heat-transfer coefficient [W/(m^2 K)]; none: natural convection in air (Churchill-Chu, coil outer diameter)")
    convection_dT: float = Field(40.0, gt=0, description="temperature difference at which the natural-convection h is evaluated [C]")
    bath_h: float = Field(2000.0, gt=0, description="heat-transfer coefficient in a bath [W/(m^2 K)]")
    resistance_per_length: float = Field(20.0, gt=0, description="electrical resistance per fibre length at the ambient temperature [ohm/m]")
    resistance_coefficient: float = Field(0.0, description="temperature coefficient of the resistance beta [1/C]")
    load: Literal["isobaric", "spring", "isometric"] = Field("isobaric", description="what the muscle works against")
    force: float = Field(0.5, description="constant load, or the spring's preload [N]")
    spring_rate: float = Field(100.0, ge=0, description="spring rate [N/m] (load = spring)")
    strain: float = Field(0.0, description="held strain (load = isometric) [-]")
    max_temperature: float = Field(150.0, description="fibre temperature the controller never exceeds [C] (well below nylon 6,6's annealing, ~180 C, and melting, ~260 C)")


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
    sweep: Sweep = Field(default_factory=Sweep)
    design: Design = Field(default_factory=Design)
    actuation: Actuation = Field(default_factory=Actuation)

    @model_validator(mode="after")
    def _rigidities_positive(self) -> "Scene":
        for name, value, temp in self.rigidities_over_range():
            if value <= 0:
                raise ValueError(
                    f"{name} = {value:.4g} at {temp:g} C is not positive: the temperature range "
                    f"[{self.temperature_range[0]:g}, {self.temperature_range[1]:g}] C of this scene "
                    "would make it non-positive (check its slope or the temperatures)"
                )
        return self

    @model_validator(mode="after")
    def _helix_in_range(self) -> "Scene":
        """The as-made helix must be one the solver can represent in floating point: refuse,
        naming the fields, helix angles within 1e-6 rad of 0 or pi/2 and coils whose fibre length
        per turn is outside 1e-3 .. 1e6 fibre diameters (their energies under- or overflow)."""
        g = self.geometry
        if g is None:
            return self
        form = ("geometry.helix_angle, geometry.fiber_length_per_coil" if g.helix_angle is not None else
                "geometry.spring_index, geometry.pitch_ratio" if g.spring_index is not None else
                "geometry.coil_radius, geometry.coils_per_length")
        with np.errstate(all="ignore"):
            alpha, l0 = g.rest_helix(self.material.fiber_diameter)
        d = self.material.fiber_diameter
        if not (math.isfinite(alpha) and _ALPHA_MARGIN <= alpha <= math.pi / 2 - _ALPHA_MARGIN):
            raise ValueError(f"{form}: the as-made helix angle is {alpha:.6g} rad, within {_ALPHA_MARGIN:g} rad "
                             "of a flat ring (0) or a straight rod (pi/2): not a coil the model can represent")
        ratio = l0 / d
        if not (math.isfinite(ratio) and _L0_RANGE[0] <= ratio <= _L0_RANGE[1]):
            raise ValueError(f"{form}: the fibre length per turn / 2 pi is l_0 = {l0:.6g} m, {ratio:.3g} fibre "
                             f"diameters; it must be within {_L0_RANGE[0]:g} .. {_L0_RANGE[1]:g} diameters "
                             "(outside, the helix's energies under- or overflow)")
        if not math.isfinite(self.geometry.initial_internal_twist * l0):
            raise ValueError(f"geometry.initial_internal_twist = {g.initial_internal_twist!r}: too large for l_0 = {l0:g} m")
        return self

    @property
    def temperature_range(self) -> tuple[float, float]:
        ts = (self.material.T_ref, self.temperatures.low, self.temperatures.actuation)
        return min(ts), max(ts)

    def rigidities_over_range(self) -> list[tuple[str, float, float]]:
        """(name, value, temperature) at both ends of the temperature range, for the checks
        (by the temperature laws of :mod:`tcpa.effects.softening`)."""
        from .effects.softening import rigidities

        out = []
        for t in self.temperature_range:
            rig = rigidities(self, t)
            if self.material.bending_rigidity is not None:
                out.append(("material.bending_rigidity (B)", float(rig.B), t))
            if self.model.torsion != "A":
                out.append(("amorphous rigidity C_am (material.torsional_rigidity, amorphous_rigidity_slope)",
                            float(rig.C_am), t))
            else:
                out.append(("torsional rigidity C_tot (material.torsional_rigidity, amorphous_rigidity_slope)",
                            float(rig.C_tot), t))
        return out

    def rest_helix(self) -> tuple[float, float]:
        """As-made ``(alpha_0 [rad], l_0 [m])``; a clear error if the scene has no geometry."""
        if self.geometry is None:
            raise SceneError("this stage needs a coiled muscle: the scene has no [geometry] table")
        return self.geometry.rest_helix(self.material.fiber_diameter)

    def to_toml(self) -> str:
        """The resolved scene as TOML text (``None`` fields left out)."""
        return tomli_w.dumps(_drop_none(self.model_dump(mode="json")))

    def sha256(self) -> str:
        return hashlib.sha256(self.to_toml().encode()).hexdigest()

    def with_values(self, values: dict[str, Any]) -> "Scene":
        """A new, validated scene with dotted-path values replaced (this scene is unchanged)."""
        data = self.model_dump(mode="python")
        for key, value in values.items():
            _set_dotted(data, key, value)
        return _validate(data, source="overrides")


def _drop_none(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _drop_none(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, list):
        return [_drop_none(v) for v in obj]
    return obj


def _set_dotted(data: dict, key: str, value: Any) -> None:
    parts = key.split(".")
    node = data
    for i, part in enumerate(parts[:-1]):
        if node.get(part) is None:
            if i == 0 and part in Scene.model_fields:  # a table the file leaves at its defaults
                node[part] = {}
            else:
                raise SceneError(f"override {key!r}: no table {part!r} in the scene")
        node = node[part]
        if not isinstance(node, dict):
            raise SceneError(f"override {key!r}: {part!r} is not a table")
    node[parts[-1]] = value


def parse_override(text: str) -> tuple[str, Any]:
    """Parse one ``--set dotted.name=value`` (value read as TOML, else as a bare string)."""
    if "=" not in text:
        raise SceneError(f"--set {text!r}: expected dotted.name=value")
    key, raw = text.split("=", 1)
    key, raw = key.strip(), raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def _validate(data: dict, source: str) -> Scene:
    try:
        return Scene.model_validate(data)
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


def read_text(path: Path, what: str, error: type[Exception]) -> str:
    """A UTF-8 text file (a byte-order mark is read, not kept), or ``error`` with one line that
    names the file and why it cannot be read (``what``: "scene", "data", ...)."""
    try:
        return path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise error(f"{path}: no such {what} file") from None
    except IsADirectoryError:
        raise error(f"{path}: is a folder, not a {what} file") from None
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not a UTF-8 text file (byte {exc.start}: {exc.reason})") from None
    except OSError as exc:
        raise error(f"{path}: cannot be read: {exc.strerror or exc}") from None


def load_scene(path: str | Path, overrides: dict[str, Any] | None = None) -> Scene:
    """Read a scene TOML file, apply dotted-path ``overrides``, validate, and return it.

    ``overrides`` maps dotted names to values, e.g. ``{"model.torsion": "A",
    "coupling.B_C1": -1e-5}``; the CLI takes the same as repeated ``--set name=value``.
    Raises :class:`SceneError` naming the field, the value and the reason.
    """
    path = Path(path)
    text = read_text(path, "scene", SceneError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: not valid TOML: {exc}") from None
    data = copy.deepcopy(data)
    for key, value in (overrides or {}).items():
        _set_dotted(data, key, value)
    return _validate(data, source=str(path))
