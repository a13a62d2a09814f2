"""Where the bundled scenes (``configs/``) and data (``experiments/``) of the project are."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def configs_dir() -> Path:
    """The folder of the bundled scenes: ``./configs`` when run from the project folder, else
    the one beside the installed package's source tree."""
    for base in (Path.cwd(), ROOT):
        if (base / "configs" / "dma.toml").exists():
            return base / "configs"
    raise FileNotFoundError("configs/dma.toml not found: run from the project folder")


def experiments_dir() -> Path:
    """The folder of the bundled data (``experiments/``, beside ``configs/``)."""
    return configs_dir().parent / "experiments"


def bundled_scene(name: str) -> Path:
    """The path of a bundled scene by file name, e.g. ``bundled_scene("dma.toml")``."""
    p = configs_dir() / name
    if not p.exists():
        raise FileNotFoundError(f"{name}: no such bundled scene in {configs_dir()}")
    return p
