"""The waits of a working day: whole commands timed in fresh interpreters, this tree against
another one (an earlier commit's checkout) in one session, rounds interleaved.

Each row is one command as a user types it (``tcpa --help``, a cached stage, ``validate``, a
transfer, ``fit-thermal --mechanisms all``, the PID command, ``reproduce``, the first command
with empty caches), run with ``python -m tcpa_cli.main`` in a new process: its wall time is what
the user waits for, the interpreter's start and the imports included. With ``against`` (the
root of another checkout: its ``tcpa/`` and ``cli/`` folders) the same command runs on that
code in the same environment, alternating with this tree's round by round, so that a slow
phase of a shared machine moves both sides alike; the ratio is this tree's best over the
other's best.

The commands write their results into a temporary folder; a command that fails is reported
with its exit code and the end of its error output, never as a time.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from tcpa.io.paths import configs_dir, experiments_dir

__all__ = ["COMMANDS", "Command", "command_rows"]


@dataclass(frozen=True)
class Command:
    """One timed command: its ``name`` in the table, its arguments after ``tcpa`` (``{out}``
    stands for the temporary folder, ``{configs}`` and ``{experiments}`` for the bundled
    scenes and data), whether it runs with empty kernel caches (``cold``), whether the quick
    table runs it, and the target the waits were set against [s] (None: a ratio, below)."""

    name: str
    args: tuple[str, ...]
    quick: bool = False
    cold: bool = False
    target_s: float | None = None
    note: str = ""


_PID = (
    "simulate-actuation",
    "dma",
    *("--set", "temperatures.actuation=78", "--set", "actuation.max_temperature=75", "--set", "actuation.h=20"),
    *("--set", "actuation.duration=200", "--set", "actuation.steps=10000", "--set", "actuation.force=0.5"),
    *("--set", "model.softening_lag=3", "--control", "pid", "--on", "strain", "--target", "0.1124619307"),
    *("--kp", "20", "--ki", "2", "--kd", "1", "-o", "{out}/pid.h5", "--overwrite"),
)
_JOULE = "{{experiments}}/synthetic-joule-isometric-0p{}W.csv"

#: The rows of the table, in its order.
COMMANDS: tuple[Command, ...] = (
    Command("tcpa --help", ("--help",), quick=True, target_s=0.3),
    Command("tcpa scenes", ("scenes",), quick=True),
    Command("tcpa doctor", ("doctor",), quick=True),
    Command(
        "simulate-dma dma (cached kernel)",
        ("simulate-dma", "dma", "-o", "{out}/dma.h5", "--overwrite"),
        quick=True,
        target_s=0.6,
        note="target: the stage's fixed cost",
    ),
    Command(
        "simulate-dma dma, empty caches",
        ("simulate-dma", "dma", "-o", "{out}/dma-cold.h5", "--overwrite"),
        cold=True,
        target_s=5.0,
    ),
    Command("validate", ("validate", "-o", "{out}/validate.h5", "--overwrite"), target_s=6.0),
    Command(
        "validate, the supercoil transfer",
        (
            "validate",
            *("--fit-on", "monocoil-0p74mm", "--predict", "supercoil-3ply-0p74mm"),
            *("-o", "{out}/transfer.h5", "--overwrite"),
        ),
        target_s=6.0,
    ),
    Command(
        "fit-thermal, 4 SYNTHETIC Joule runs, --mechanisms all",
        (
            "fit-thermal",
            "{configs}/joule.toml",
            *("--data", _JOULE.format(3), "--predict", _JOULE.format(1), "--predict", _JOULE.format(2)),
            *("--predict", _JOULE.format(4), "--mechanisms", "all", "-o", "{out}/joule.h5", "--overwrite"),
        ),
        target_s=8.0,
    ),
    Command("simulate-actuation, PID, 10,000 steps", _PID, note="target: at most twice its loop"),
    Command("reproduce (quick)", ("reproduce", "--out", "{out}/reproduce", "--overwrite", "--quiet"), target_s=15.0),
)


def _argv(c: Command, out: Path) -> list[str]:
    subs = {"out": str(out), "configs": str(configs_dir()), "experiments": str(experiments_dir())}
    return [a.format(**subs) if "{" in a else a for a in c.args]


def _source_path(root: Path, tmp: Path) -> Path:
    """A folder that imports ``tcpa`` and ``tcpa_cli`` from the checkout ``root`` (its ``tcpa``
    and ``cli`` folders, linked)."""
    for need in ("tcpa", "cli"):
        if not (root / need / "__init__.py").is_file():
            raise FileNotFoundError(f"{root}: not a tcpa checkout (no {need}/__init__.py)")
    pp = tmp / "against-path"
    pp.mkdir(exist_ok=True)
    for name, target in (("tcpa", root / "tcpa"), ("tcpa_cli", root / "cli")):
        link = pp / name
        if not link.exists():
            link.symlink_to(target.resolve(), target_is_directory=True)
    return pp


def _run_once(c: Command, env: dict, tmp: Path, side: str) -> tuple[float, str]:
    """One run of ``c``: (wall time [s], "" or what failed). It runs in ``tmp``: ``python -m``
    puts the working folder first on the path, and a checkout's own ``tcpa`` folder there would
    be imported by either side."""
    out = tmp / side
    out.mkdir(exist_ok=True)
    env = dict(env)
    if c.cold:
        cold = Path(tempfile.mkdtemp(dir=tmp, prefix=f"cold-{side}-"))
        env.update(TCPA_KERNEL_CACHE=str(cold / "kernels"), NUMBA_CACHE_DIR=str(cold / "numba"))
    t0 = time.perf_counter()
    r = subprocess.run(
        [sys.executable, "-m", "tcpa_cli.main", *_argv(c, out)], env=env, capture_output=True, text=True, cwd=tmp
    )
    wall = time.perf_counter() - t0
    return wall, "" if r.returncode == 0 else f"exit {r.returncode}: {r.stderr.strip()[-300:]}"


def command_rows(quick: bool = False, against: str | Path | None = None, rounds: int = 2) -> list[dict]:
    """One row per command of :data:`COMMANDS` (the quick ones only when ``quick``): this tree's
    wall time per round and best, and with ``against`` the other checkout's, interleaved round
    by round, and the ratio of the bests (this / other)."""
    chosen = [c for c in COMMANDS if c.quick or not quick]
    rows = []
    with tempfile.TemporaryDirectory(prefix="tcpa-commands-") as tmp_s:
        tmp = Path(tmp_s)
        envs = {"this": {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}}
        if against is not None:
            envs["other"] = {**envs["this"], "PYTHONPATH": str(_source_path(Path(against), tmp))}
        for env in envs.values():  # each tree's kernel compiled or loaded once, not timed
            subprocess.run(
                [sys.executable, "-m", "tcpa_cli.main", "doctor", "--warm"], env=env, capture_output=True, cwd=tmp
            )
        for c in chosen:
            times: dict[str, list[float]] = {side: [] for side in envs}
            failed: dict[str, str] = {}
            for _ in range(max(1, int(rounds))):
                for side, env in envs.items():
                    wall, why = _run_once(c, env, tmp, side)
                    if why:
                        failed[side] = why
                    else:
                        times[side].append(wall)
            rows.append(_row(c, times, failed))
    return rows


def _row(c: Command, times: dict[str, list[float]], failed: dict[str, str]) -> dict:
    row: dict = {"command": c.name}
    for side, ts in times.items():
        row[f"{side}_s"] = ", ".join(f"{t:.2f}" for t in ts) if ts else "failed"
        row[f"{side}_best_s"] = min(ts) if ts and side not in failed else float("nan")
    if "other" in times:
        a, b = row["this_best_s"], row["other_best_s"]
        row["this/other"] = a / b if not (math.isnan(a) or math.isnan(b)) else math.nan
    row["target_s"] = c.target_s if c.target_s is not None else float("nan")
    row["note"] = "; ".join(filter(None, [c.note, *(f"{s} failed: {w}" for s, w in failed.items())]))
    return row
