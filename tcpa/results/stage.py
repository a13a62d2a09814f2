"""What every stage shares: the result record (:class:`~tcpa.results.stage.StageResult`) with its
typed summary (:class:`~tcpa.results.stage.Summary`), the output-path rules, fitted parameters
applied.

A stage function computes and returns a :class:`StageResult`; it takes no output path and no
provenance of the command that called it. The caller writes the result where it wants it
(:meth:`StageResult.save`, which adds the command line and the caller's inputs to the
provenance); the command line checks the output path before the work
(:func:`output_path`)."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any, Generic, TypeVar

import numpy as np

from tcpa.errors import ResultExistsError
from tcpa.results.files import write_result

RUNS = Path("runs")


def default_output(stage: str) -> Path:
    """``runs/<stage>-<date>-<time>.h5``; a second call in the same second gets ``-2``, ``-3``...
    (the name is checked for an existing result and for one this process handed out already)."""
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    k = 1
    while True:
        out = RUNS / (f"{stage}-{stamp}.h5" if k == 1 else f"{stage}-{stamp}-{k}.h5")
        if out not in _HANDED_OUT and not out.exists() and not Path(str(out) + ".partial.h5").exists():
            _HANDED_OUT.add(out)
            return out
        k += 1


_HANDED_OUT: set[Path] = set()


def output_path(out, overwrite: bool) -> Path | None:
    """The result path a stage will write (None: write nothing), refused before any work when it
    exists and ``overwrite`` is off, or cannot be written."""
    if out is None:
        return None
    out = Path(out)
    check_writable(out)
    if out.exists() and not overwrite:
        raise ResultExistsError(f"{out} exists; pass --overwrite (overwrite=True) to replace it")
    return out


def check_writable(out: Path) -> None:
    """Refuse, before any work, an output that is a folder or lies in a folder this process
    cannot write (the nearest existing ancestor is checked when the folder is still to be made)."""
    if out.is_dir():
        raise IsADirectoryError(f"{out}: is a folder; name a result file (e.g. {out / 'result.h5'})")
    parent = out.parent if str(out.parent) else Path(".")
    probe = parent
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise NotADirectoryError(f"{out}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise PermissionError(f"{out}: the folder {probe} is not writable")


class Row(Mapping):
    """A typed row of a summary's table: a dataclass whose fields are its columns (units in the
    names), read by attribute (``row.objective``) or, as a mapping, by column name
    (``row["objective"]``, ``dict(row)``, a table printed or written column by column). A field
    named after a Python keyword ends in ``_``; its column does not (``from_`` is "from"). A
    field declared with :func:`columns` holds a mapping of columns named by the data (one per
    temperature, per baseline): they stand in its place, in their order."""

    def _columns(self) -> dict[str, tuple[str, str | None]]:
        """Column name -> (field name, key in it or None), in the fields' order."""
        cls = type(self)
        fixed = cls.__dict__.get("_fixed_columns")
        if fixed is None:
            fixed = tuple(
                (f.name, bool(f.metadata.get("columns")))
                for f in dataclasses.fields(cls)  # type: ignore[arg-type]
            )
            cls._fixed_columns = fixed  # type: ignore[attr-defined]
        out: dict[str, tuple[str, str | None]] = {}
        for name, spread in fixed:
            if spread:
                out.update({k: (name, k) for k in getattr(self, name)})
            else:
                out[name.rstrip("_")] = (name, None)
        return out

    def __getitem__(self, key: str) -> Any:
        where = self._columns().get(key)
        if where is None:
            raise KeyError(key)
        name, inner = where
        v = getattr(self, name)
        return v if inner is None else v[inner]

    def __iter__(self):
        return iter(self._columns())

    def __len__(self) -> int:
        return len(self._columns())


def columns() -> Any:
    """A :class:`Row` field of columns named by the data (a ``dict``, default empty): each of its
    entries is a column of the row, in its place."""
    return field(default_factory=dict, metadata={"columns": True})


class Summary:
    """The base of a stage's typed summary: a dataclass of named quantities (units in the
    names), with :meth:`~tcpa.results.stage.Summary.as_dict` for tables and JSON."""

    def as_dict(self) -> dict[str, Any]:
        """The fields by name, nested dataclasses as dicts."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}  # type: ignore[arg-type]

    def scalars(self) -> dict[str, Any]:
        """The fields that are numbers or text (the rows of a summary table)."""
        return {k: v for k, v in self.as_dict().items() if isinstance(v, (int, float, str, np.generic))}


def _plain(v: Any) -> Any:
    if isinstance(v, Row):
        return {k: _plain(x) for k, x in v.items()}
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return {f.name: _plain(getattr(v, f.name)) for f in dataclasses.fields(v)}
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


# The summary type of a stage's result.
_S = TypeVar("_S", bound="Summary | None")


@dataclass
class StageResult(Generic[_S]):
    """What a stage returns: fitted ``params`` (dotted scene names), ``prediction`` of the
    measured quantity per data row (file order), ``rmse``, ``status``, its typed ``summary``
    (a :class:`Summary` of the stage), the named ``arrays`` it computed, and the HDF5 ``path``
    once saved.

    What failed travels with it: ``failures`` (reason -> count) among ``total`` ``unit`` (steps,
    points, data rows, fits). A ``kind = "single"`` stage computes one trajectory or one fit, so
    any failure makes the result partial; a ``"map"`` stage computes a grid, where points without
    an equilibrium are part of the answer (they are counted per status). ``warnings``: what the
    stage noticed and said (each also issued as a warning)."""

    stage: str
    status: str
    summary: _S = None  # type: ignore[assignment]  # (a result built by hand may have none)
    params: dict[str, Any] = field(default_factory=dict)
    prediction: np.ndarray | None = None
    rmse: float | dict[str, float] = float("nan")
    arrays: dict[str, Any] = field(default_factory=dict)
    failures: dict[str, int] = field(default_factory=dict)
    total: int = 0
    unit: str = "points"
    kind: str = "single"
    warnings: list[str] = field(default_factory=list)
    #: What is not a failure but not "ok" either, said on the first line instead of "ok": load
    #: points of a map without an equilibrium, fitted parameters at their bounds.
    caveat: str = ""
    #: What the first line states beside "ok" or "done" (measured facts that are not failures,
    #: e.g. a fit's comparison with its baselines).
    facts: str = ""
    #: What :meth:`save` writes: the datasets, groups and attributes, and the provenance
    #: arguments of :func:`tcpa.results.files.write_result` (scene, inputs, seed, wall time).
    content: dict[str, Any] = field(default_factory=dict, repr=False)
    provenance: dict[str, Any] = field(default_factory=dict, repr=False)
    #: Text files written beside the result (suffix -> text), e.g. a fitted scene.
    sidecars: dict[str, str] = field(default_factory=dict, repr=False)
    #: Files the result makes obsolete (a sweep's checkpoint): removed by :meth:`save` once the
    #: result is written, never before.
    obsolete: list[Path] = field(default_factory=list, repr=False)
    path: Path | None = None

    def save(
        self, path: str | Path, overwrite: bool = False, *, command: str | None = None, inputs: dict | None = None
    ) -> Path:
        """Write the result (HDF5 with provenance, atomically; an existing file only with
        ``overwrite``) and its sidecar files; ``command``: the command line that made it,
        ``inputs``: more input files to name in its provenance. Returns the path, also kept in
        ``path``."""
        prov = dict(self.provenance)
        if command is not None:
            prov["command"] = command
        if inputs:
            prov["inputs"] = {**(prov.get("inputs") or {}), **inputs}
        self.path = write_result(path, self.stage, self.content, overwrite=overwrite, **prov)
        for suffix, text in self.sidecars.items():
            side = self.path.with_suffix(suffix)
            if not side.exists() or overwrite:
                tmp = side.with_name(f".{side.name}.tmp")
                tmp.write_text(text)
                tmp.replace(side)
        for f in self.obsolete:
            Path(f).unlink(missing_ok=True)
        return self.path

    def saved(self, path: str | Path, overwrite: bool = False, **provenance) -> StageResult[_S]:
        """This result, written to ``path`` first (:meth:`save`): ``res = stage(...).saved(path)``."""
        self.save(path, overwrite, **provenance)
        return self

    def sidecar_path(self, suffix: str) -> Path | None:
        """Where the sidecar of ``suffix`` was written (None before :meth:`save`)."""
        return self.path.with_suffix(suffix) if self.path is not None and suffix in self.sidecars else None

    @property
    def failed(self) -> int:
        """How many of the ``total`` failed."""
        return int(sum(self.failures.values()))

    @property
    def clean(self) -> bool:
        """Nothing failed and nothing to say: the first line is ``ok``."""
        return self.failed == 0 and not self.caveat

    @property
    def partial(self) -> bool:
        """A single trajectory or fit of which some part failed."""
        return self.kind == "single" and self.failed > 0

    def first_line(self) -> str:
        """What happened, on one line, in the words of :data:`FIRST_LINE_WORDS`: ``ok`` (every
        point, step or data row converged and nothing is to be said), ``done`` (everything asked
        was computed, with findings to read: a map's points without an equilibrium, parameters
        at their bounds, a target no design meets) or ``FAILED`` (some steps, points or rows of
        one trajectory or fit failed: the result is partial), then the counts and reasons."""
        where = f" -> {self.path}" if self.path is not None else ""
        inner = f"; {self.caveat}" if self.caveat else ""
        facts = f"; {self.facts}" if self.facts else ""
        why = "; ".join(f"{n} {reason}" for reason, n in sorted(self.failures.items(), key=lambda kv: -kv[1]))
        if not self.failed and not inner:
            return f"{self.stage}: ok ({self.total} {self.unit}{facts}){where}"
        if self.kind == "map":
            ok = self.total - self.failed
            said = f": {why}" if why else ""
            return (
                f"{self.stage}: done ({ok} of {self.total} {self.unit} with an equilibrium{said}{facts}){inner}{where}"
            )
        if not self.failed:
            return f"{self.stage}: done ({self.total} {self.unit}{facts}){inner}{where}"
        return f"{self.stage}: FAILED ({self.failed} of {self.total} {self.unit}: {why}{facts}){inner}{where}"


#: The words a first line begins with, after the stage's name (docs/cli.md defines each).
FIRST_LINE_WORDS = ("ok", "done", "FAILED")
#: A first line, as a regular expression: the stage, a word of :data:`FIRST_LINE_WORDS`, the
#: counts in parentheses (and facts after a semicolon), the findings, and the file after an
#: arrow.
FIRST_LINE = r"^(?P<stage>[a-z][a-z-]*): (?P<word>ok|done|FAILED) \((?P<counts>.*)\)(?P<rest>.*?)( -> (?P<path>\S.*))?$"


def apply_params(scene, params: dict[str, float] | None):
    """The scene with fitted parameters (dotted names) applied; unchanged if none."""
    return scene.with_values(params) if params else scene
