"""tcpa: mechanics of twisted and coiled polymer actuators (artificial muscles).

Scenes describe a muscle and a test; :func:`equilibrium` solves the uniform-helix model of
MODEL.md for any loads and temperatures; the stages fit, simulate and sweep, writing HDF5
results with provenance.
"""

from tcpa._version import __version__
from tcpa.errors import DataError, ResultExistsError, ResultFileError, SceneError
from tcpa.io.paths import example_path
from tcpa.physics.model import Model, build_model, rest_constants
from tcpa.scene import Scene, load_scene
from tcpa.solver import DEFAULT_TOL, EquilibriumResult, equilibrium
from tcpa.solver.status import Status
from tcpa.stages.simulate import simulate_dma, simulate_isobaric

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
    "bootstrap": "stages.bootstrap",
}


def __getattr__(name: str):
    if name in _LAZY:
        from importlib import import_module

        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'tcpa' has no attribute {name!r}")


__all__ = [
    "fit_fiber",
    "fit_coupling",
    "simulate_dma",
    "simulate_isobaric",
    "sweep",
    *_LAZY,
    "example_path",
    "__version__",
    "Scene",
    "SceneError",
    "DataError",
    "ResultFileError",
    "ResultExistsError",
    "load_scene",
    "Model",
    "build_model",
    "rest_constants",
    "equilibrium",
    "EquilibriumResult",
    "Status",
    "DEFAULT_TOL",
]
