"""tcpa: mechanics of twisted and coiled polymer actuators (artificial muscles).

Scenes describe a muscle and a test (:func:`~tcpa.scene.scene.load_scene`);
:func:`~tcpa.solver.api.equilibrium` solves the uniform-helix model of the specification
(``docs/specification.md``) for any loads and temperatures; the stages fit, simulate and sweep,
each returning a :class:`~tcpa.io.outputs.StageResult` that the caller writes (HDF5 with
provenance) where it wants it."""

from tcpa._version import __version__
from tcpa.errors import DataError, InputError, ResultExistsError, ResultFileError, SceneError, TcpaError
from tcpa.io.outputs import StageResult
from tcpa.io.paths import example_path
from tcpa.physics.model import Model, build_model, rest_constants
from tcpa.scene import Scene, load_scene
from tcpa.solver import DEFAULT_TOL, EquilibriumResult, Status, equilibrium
from tcpa.stages.simulate_dma import simulate_dma
from tcpa.stages.simulate_isobaric import simulate_isobaric

#: Stages imported when first used (``tcpa.design``), so ``import tcpa`` stays light (the fits
#: bring scipy.optimize and scipy.stats, about 0.6 s).
_LAZY = {
    "fit_coupling": "stages.fit_coupling",
    "fit_fiber": "stages.fit_fiber",
    "sweep": "stages.sweep",
    "simulate_isometric": "stages.simulate_isometric",
    "simulate_actuation": "stages.actuation",
    "fit_thermal": "stages.fit_thermal",
    "design": "stages.design",
    "validate": "stages.validate",
    "validate_transfer": "stages.validate_transfer",
    "bootstrap": "stages.bootstrap",
    "predict": "stages.predict",
}


def __getattr__(name: str):
    if name in _LAZY:
        from importlib import import_module

        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'tcpa' has no attribute {name!r}")


__all__ = [
    "DEFAULT_TOL",
    "DataError",
    "EquilibriumResult",
    "InputError",
    "Model",
    "ResultExistsError",
    "ResultFileError",
    "Scene",
    "SceneError",
    "StageResult",
    "Status",
    "TcpaError",
    "__version__",
    "build_model",
    "equilibrium",
    "example_path",
    "load_scene",
    "rest_constants",
    "simulate_dma",
    "simulate_isobaric",
    *_LAZY,
]
