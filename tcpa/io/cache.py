"""The folder where generated code is kept between processes: the compiled kernels (and numba's
compiled code beside them) and the generated derivatives of the effects' energies.

``$TCPA_KERNEL_CACHE`` if set, else ``~/.cache/tcpa/kernels``, else a folder of the system's
temporary directory named for the user. What is kept there is code this process imports (numba
loads its index files, which are pickles), so a folder is used only if it is safe, as ssh and pip
require of theirs: owned by the user and writable by nobody else (no group or other write bit),
and not a symbolic link; a folder this module creates is made with mode 0700. A folder that fails
is not used, and a one-line warning says why. ``$NUMBA_CACHE_DIR``, when set, is held to the same
rule (when it fails, numba caches beside the kernel instead).
"""

from __future__ import annotations

import os
import stat
import tempfile
import warnings
from pathlib import Path

from tcpa.errors import CacheWarning


def _uid() -> int | None:
    return os.getuid() if hasattr(os, "getuid") else None


def unsafe_reason(folder: Path) -> str | None:
    """Why ``folder`` must not hold code this process imports, or None if it may."""
    try:
        st = os.lstat(folder)
    except OSError as exc:
        return f"cannot be read ({exc.strerror})"
    if stat.S_ISLNK(st.st_mode):
        return "is a symbolic link"
    if not stat.S_ISDIR(st.st_mode):
        return "is not a folder"
    uid = _uid()
    if uid is not None and st.st_uid != uid:
        return f"is owned by user id {st.st_uid}, not by this user ({uid})"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"is writable by group or others (mode {stat.S_IMODE(st.st_mode):o})"
    if not os.access(folder, os.W_OK | os.X_OK):
        return "is not writable"
    return None


def _make(folder: Path) -> None:
    """Create ``folder`` (mode 0700) and its missing parents (mode 0700 too, as far as it goes)."""
    missing = []
    p = folder
    while not p.exists() and p != p.parent:
        missing.append(p)
        p = p.parent
    for q in reversed(missing):
        q.mkdir(mode=0o700, exist_ok=True)


def _candidates() -> list[Path]:
    env = os.environ.get("TCPA_KERNEL_CACHE")
    out = [Path(env)] if env else []
    return out + [
        Path.home() / ".cache" / "tcpa" / "kernels",
        Path(tempfile.gettempdir()) / f"tcpa-kernels-{_uid() if _uid() is not None else 0}",
    ]


def cache_dir() -> Path:
    """Where generated kernels, numba's compiled code of them and generated derivatives are kept:
    the first candidate folder that is (or is made) safe (see the module)."""
    refused = []
    for c in _candidates():
        try:
            _make(c)
        except OSError as exc:
            refused.append(f"{c}: cannot be made ({exc.strerror or exc})")
            continue
        why = unsafe_reason(c)
        if why is None:
            return c
        refused.append(f"{c}: {why}")
        warnings.warn(f"tcpa: not using the cache folder {c}: it {why}", CacheWarning, stacklevel=2)
    raise OSError(
        "no safe folder for the compiled kernels (" + "; ".join(refused) + "); set TCPA_KERNEL_CACHE "
        "to a folder of your own that only you can write"
    )


def check_numba_cache(kernel_dir: Path) -> None:
    """Hold numba's cache folder to the same rule: ``$NUMBA_CACHE_DIR`` if set and safe, else
    numba caches beside the kernel (``kernel_dir/__pycache__``, checked too: a folder that fails
    there is an error, since the kernel cannot be cached safely)."""
    import numba

    env = os.environ.get("NUMBA_CACHE_DIR")
    if env:
        why = unsafe_reason(Path(env)) if Path(env).exists() else None
        if why is not None:
            warnings.warn(
                f"tcpa: not using NUMBA_CACHE_DIR={env}: it {why}; numba caches beside the kernel instead",
                CacheWarning,
                stacklevel=2,
            )
            numba.config.CACHE_DIR = ""
        else:
            return
    pyc = kernel_dir / "__pycache__"
    if pyc.exists():
        why = unsafe_reason(pyc)
        if why is not None:
            raise OSError(f"{pyc}: numba's cache of the kernels {why}; remove it (it is rebuilt)")


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder, renamed into place."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
