"""What every figure shares: a headless matplotlib, the case colours, where a figure is saved,
and how data are labelled (SYNTHETIC said so, from the input file's own header)."""

from __future__ import annotations

from pathlib import Path

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from tcpa.scene import scene_from_toml  # noqa: E402

__all__ = ["COLORS", "data_label", "plain", "plt", "save", "scene_of", "stem"]

COLORS = {"A1": "tab:gray", "A2": "tab:brown", "B1": "tab:blue", "B2": "tab:green", "C1": "tab:orange", "C2": "tab:red"}


def save(fig, path: Path) -> Path:
    """Write ``fig`` as a PNG at ``path`` and close it."""
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def stem(path: Path, name: str) -> Path:
    """The figure ``name`` of the result at ``path``: ``<result>-<name>.png`` beside it."""
    return path.with_name(f"{path.stem}-{name}.png")


def data_label(f: h5py.File, name: str) -> str:
    """'data' or 'SYNTHETIC data', from the input file's own header (or its name)."""
    p = plain(f.attrs.get(f"input_{name}_path", ""))
    synthetic = "synthetic" in Path(p).name.lower()
    try:
        with open(p) as fh:
            synthetic |= "SYNTHETIC" in fh.readline()
    except OSError:
        pass
    return "SYNTHETIC data" if synthetic else "data (measured)"


def scene_of(f):
    """The scene a result was made with."""
    return scene_from_toml(f.attrs["scene_toml"])


def plain(v) -> str:
    """An HDF5 text attribute as text."""
    return v.decode() if isinstance(v, bytes) else str(v)
