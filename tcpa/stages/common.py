"""What every stage shares: the result record and output-path handling."""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

RUNS = Path("runs")


def default_output(stage: str) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return RUNS / f"{stage}-{stamp}.h5"


def output_path(out, overwrite: bool, stage: str) -> Path:
    """The result path of a stage (default under runs/), refused before any work when it
    exists and ``overwrite`` is off."""
    from ..results import ResultExistsError

    out = Path(out) if out is not None else default_output(stage)
    if out.exists() and not overwrite:
        raise ResultExistsError(f"{out} exists; pass --force (overwrite=True) to replace it")
    return out


@dataclass
class StageResult:
    """What a stage returns: fitted ``params`` (dotted scene names), ``prediction`` of the
    measured quantity per data row (file order), ``rmse``, ``status``, and the HDF5 ``path``."""

    stage: str
    status: str
    path: Path | None = None
    params: dict[str, float] = field(default_factory=dict)
    prediction: np.ndarray | None = None
    rmse: float | dict[str, float] = float("nan")
    summary: dict[str, Any] = field(default_factory=dict)
    details: dict[str, Any] = field(default_factory=dict)


def apply_params(scene, params: dict[str, float] | None):
    """The scene with fitted parameters (dotted names) applied; unchanged if none."""
    return scene.with_values(params) if params else scene
