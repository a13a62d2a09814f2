"""The compiled kernel: generated from the registered effects, compiled by numba, with the effects
a scene calls for chosen by one bit mask.

From the registry of :mod:`tcpa.physics.effects` (its strain effects, its frame effect and its end loads:
the *universe*) this module fills the template ``tcpa/solver/kernel/template.py.tmpl``:

- the parameter layout: the core rows the solver reads (:data:`CORE`), then the rows the strain
  effects read, numbered in that order;
- each strain effect's derivatives, generated from its energy (:mod:`tcpa.physics.effects.symbolic`),
  and ``_elastic_q``, their sum, each under its bit of a run-time ``mask``: the kernel holds every
  registered effect, and an effect whose bit is off is never evaluated (its rows never read);
- ``LOCK_BIT``, the bit of the frame effect that locks the internal twist;
- the adds of the end loads' generated derivatives, found by their declared roles;
- the solver of the template: ``_run_range``, damped Newton per point over a range of points
  (or of load paths, warm-started), with each point's status, stability and reactions computed
  where its solve ends; :meth:`Kernel.solve` runs it on chunks over threads (:mod:`tcpa.solver.kernel.chunks`).

The module is written once per distinct text to a cache folder (``$TCPA_KERNEL_CACHE``, else
``~/.cache/tcpa/kernels``), named by the hash of its text, compared with the text before it is
imported, and numba caches its compiled code beside it, so later processes load it instead of
compiling. Registering another effect makes a new universe, hence one more kernel. Boundary
conditions (force or displacement control, free or clamped end) are run-time arguments.
"""

from __future__ import annotations

import hashlib
import importlib.resources
import importlib.util
import math
import re
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Iterator, Sequence

import numpy as np

from tcpa.io.cache import cache_dir, check_numba_cache, write_atomic
from tcpa.solver.kernel.chunks import run_chunked
from tcpa.physics.effects.base import STRAIN_OUTPUTS, X_OUTPUTS, EndLoad, Frame, StrainEffect
from tcpa.physics.effects.symbolic import load_derivatives, strain_derivatives
from tcpa.errors import RegistryError
from tcpa.physics.registry import EFFECTS, version
from tcpa.solver.status import N_STATUS

#: The rows the solver body reads, always present, first and in this order.
CORE = ("A0", "L0", "T00", "LINK0", "R", "K", "LINK", "AFIX", "LS", "ES")
#: Meaning and unit of each core row.
CORE_ROWS = {
    "A0": ("as-made helix angle alpha_0", "rad"),
    "L0": ("as-made fibre length per coil / 2 pi, l_0", "m"),
    "T00": ("as-made internal twist tau_00", "rad/m"),
    "LINK0": ("as-made linking rate tau_00 + 1/l_0", "rad/m"),
    "R": ("axial force (force control)", "N"),
    "K": ("end torque (free end)", "N m"),
    "LINK": ("linking rate held by a clamped end", "rad/m"),
    "AFIX": ("helix angle imposed by displacement control", "rad"),
    "LS": ("length scale l_0", "m"),
    "ES": ("energy scale (rigidity scale)/l_0^2", "J/m"),
}
#: Local names in the template's ``_derivs`` of the helix-variable derivatives of a load.
_X_LOCALS = dict(zip(X_OUTPUTS, ("ga", "gl", "gti", "haa", "hll", "hii", "hal", "hai", "hli")))
_KERNELS: dict[str, "Kernel"] = {}
_BY_VERSION: dict[int, "Kernel"] = {}  # the registry's kernel, by registry version


@dataclass(frozen=True)
class Layout:
    """Names of the parameter rows of one kernel, in order."""

    names: tuple[str, ...]

    def index(self, name: str) -> int:
        return self.names.index(name)

    @property
    def size(self) -> int:
        return len(self.names)


class Kernel:
    """The compiled functions of one effect universe (see the template for their arguments);
    :meth:`mask` gives the bit mask of the effects a model calls for."""

    def __init__(
        self,
        effects: tuple[str, ...],
        layout: Layout,
        bits: dict[str, int],
        rows_of: dict[str, tuple],
        module: ModuleType,
        path: Path,
    ):
        self.effects, self.layout, self.bits, self.module, self.path = effects, layout, bits, module, path
        self.rows_of = rows_of
        self.derivatives = module.derivatives

    def solve(self, n_steps: int, warm: bool, given: bool, *args) -> None:
        """Equilibria of n points in groups of ``n_steps``, in place on the outputs: the template's
        ``_run_range`` on chunks of the points (of whole groups when ``warm``) over the kernel's
        threads (:func:`tcpa.solver.kernel.chunks.run_chunked`). ``args``: the parameters PC, PG, GR, PS, SR, PV,
        VI; pre, ga, force_control, clamped, mask, tol, max_iter, stop; the outputs Y, ALPHA, ...,
        STABLE; COUNTS, whose row c chunk c counts its statuses in. See ``_run_range`` for each."""
        params, scalars, arrays, COUNTS = args[:7], args[7:15], args[15:-1], args[-1]
        f = self.module._run_range
        run_chunked(
            arrays[9].shape[0],
            n_steps,
            warm,
            COUNTS.shape[0],
            lambda c, lo, hi: f(lo, hi, n_steps, warm, given, params, *scalars, arrays, COUNTS[c]),
        )

    def compile(self) -> None:
        """Compile ``_run_range`` and ``_free_set`` for the argument types :meth:`solve` and the
        solver pass (or load them from numba's cache), on no points: the one signature of each."""
        e = np.empty
        i8, i1 = np.int64, np.int8
        params = (e(0), e((0, 1)), e(0, i8), e((0, 1)), e(0, i8), e((0, 0)), e(0, i8))
        outs = (e((3, 0)), *(e(0) for _ in range(7)), e(0, i8), e(0, i1), e(0), e(0, i1), e(0, np.bool_))
        self.module._free_set(False, False, 0)
        # pre, ga, force_control, clamped, mask, tol, max_iter, stop (see :meth:`solve`)
        scalars = (e(0, i1), math.nan, False, False, 0, 1e-10, 1, 0)
        self.module._run_range(0, 0, 1, False, False, params, *scalars, outs, np.zeros(N_STATUS, i8))

    def floor(self, n_steps: int, *args) -> None:
        """The per-point floor of :meth:`solve` (``tcpa benchmark``): the template's
        ``_floor_range`` on chunks of independent points over the same threads. ``args``: the
        parameters PC, ..., VI; force_control, clamped, mask; the outputs ALPHA, ..., STABLE;
        COUNTS (its rows bound the chunks). Compiled only when called."""
        params, flags, arrays, COUNTS = args[:7], args[7:10], args[10:-1], args[-1]
        f = self.module._floor_range
        run_chunked(
            arrays[8].shape[0],
            n_steps,
            False,
            COUNTS.shape[0],
            lambda c, lo, hi: f(lo, hi, n_steps, params, *flags, arrays),
        )

    def mask(self, effects: Sequence) -> int:
        """The bit mask of ``effects`` (those of them the kernel evaluates)."""
        m = 0
        for e in effects:
            m |= self.bits.get(e.name, 0)
        return m

    def rows_read(self, mask: int) -> set[str]:
        """The parameter rows the effects of ``mask`` read (with the core rows)."""
        out = set(CORE)
        for name, bit in self.bits.items():
            if mask & bit:
                out |= set(self.rows_of.get(name, ()))
        return out

    def __repr__(self) -> str:
        return f"<kernel of {', '.join(self.effects)} at {self.path}>"


def _layout(strain: Sequence[StrainEffect]) -> Layout:
    names = list(CORE)
    for e in strain:
        for r in e.rows:
            if r in CORE:
                raise RegistryError(f"effect {e.name!r} reads a row named {r!r}, a name the solver keeps for itself")
            if r not in names:
                names.append(r)
    return Layout(tuple(names))


def _strain_source(strain: Sequence[StrainEffect]) -> str:
    """The generated derivative functions of the strain effects and ``_elastic_q``, their sum
    under the mask (only the outputs that are not identically zero are added)."""
    src = ""
    calls = []
    for j, e in enumerate(strain):
        d = strain_derivatives(type(e).energy)
        outs = tuple(o for o in d.outputs if o != "e")
        body = [b for b in d.body if not b.startswith("e = ")]
        src += (
            f"# {e.name}: tcpa effect, MODEL.md {e.model_md}\n@njit(forceinline=True, **_inner)\n"
            f"def _f{j}({', '.join(d.args)}):\n"
            + "".join(f"    {b}\n" for b in body)
            + f"    return ({', '.join(outs)}{',' if len(outs) == 1 else ''})\n\n\n"
        )
        args = ", ".join(f"p[ROW_{r}]" for r in e.rows)
        calls.append(f"    if mask & BIT_{e.name.upper()}:")
        if outs:
            calls.append(f"        r = _f{j}(k, t, i, {args})")
            calls.append("        " + "; ".join(f"{o} += r[{n}]" for n, o in enumerate(outs)))
        else:
            calls.append("        pass")
    grads = STRAIN_OUTPUTS[1:]
    src += (
        "@njit(forceinline=True, **_inner)\n"
        "def _elastic_q(k, t, i, p, mask):\n"
        '    """Sum of the strain effects whose bit is in mask: (gk, gt, gi, hkk, htt, hii, hkt, hki, hti)."""\n'
        + "".join(f"    {o} = 0.0\n" for o in grads)
        + "\n".join(calls)
        + "\n"
        f"    return {', '.join(grads)}\n"
    )
    return src


def _load_adds(load: EndLoad | None, row: str) -> str:
    """Lines of ``_derivs`` that add an end load's generated derivatives in x to the elastic
    ones (``pass`` without such a load): its load is the parameter row ``row``."""
    if load is None:
        return "        pass"
    d = load_derivatives(type(load).potential)
    sub = {"load": f"p[{row}]", **{o: f"w_{o}" for o in X_OUTPUTS}}
    lines = [f"        # {load.name}: tcpa end load (role {load.role}), MODEL.md {load.model_md}"]
    for b in d.body:
        lhs, rhs = b.split(" = ", 1)
        for old, new in sub.items():
            rhs = _rename(rhs, old, new)
        rhs = re.sub(r"(?<!\w)_x(\d+)", rf"_{load.role}_x\1", rhs)
        lhs = re.sub(r"^_x(\d+)$", rf"_{load.role}_x\1", sub.get(lhs, lhs))
        lines.append(f"        {lhs} = {rhs}")
    lines += [f"        {_X_LOCALS[o]} += w_{o}" for o in d.outputs]
    return "\n".join(lines)


def _rename(expr: str, old: str, new: str) -> str:
    """``expr`` with the name ``old`` (a whole identifier, not an attribute) replaced."""
    return re.sub(rf"(?<![\w.]){re.escape(old)}(?!\w)", new, expr)


def generate(universe: Sequence) -> tuple[str, Layout, dict[str, int]]:
    """The source text of the kernel module of the effects ``universe``, its layout and the bit
    of each effect."""
    strain = [e for e in universe if isinstance(e, StrainEffect)]
    frames = [e for e in universe if isinstance(e, Frame) and e.locks_internal_twist]
    if len(frames) > 1:
        raise RegistryError(f"more than one frame effect locks the internal twist: {[e.name for e in frames]}")
    loads = {}
    for e in universe:
        if isinstance(e, EndLoad):
            if e.role in loads:
                raise RegistryError(f"two end loads of role {e.role!r}: {loads[e.role].name}, {e.name}")
            loads[e.role] = e
    bits = {e.name: 1 << j for j, e in enumerate(strain + frames)}
    layout = _layout(strain)
    rows = "\n".join(f"{n} = {i}" if n in CORE else f"ROW_{n} = {i}" for i, n in enumerate(layout.names))
    rows += f"\nNP = {layout.size}"
    bit_lines = "\n".join(f"BIT_{n.upper()} = {b}" for n, b in bits.items())
    bit_lines += f"\nLOCK_BIT = {bits[frames[0].name] if frames else 0}"
    text = importlib.resources.files("tcpa.solver.kernel").joinpath("template.py.tmpl").read_text(encoding="utf-8")
    text = text[text.index('"""Generated') :]  # the template's own comment is not part of a kernel
    fill = {
        "{{EFFECTS}}": ", ".join(bits) or "(none)",
        "{{ROWS}}": rows,
        "{{BITS}}": bit_lines,
        "{{STRAIN}}": _strain_source(strain),
        "{{ADD_AXIAL}}": _load_adds(loads.get("axial"), "R"),
        "{{ADD_TORQUE}}": _load_adds(loads.get("torque"), "K"),
    }
    for slot, value in fill.items():
        if slot not in text:
            raise RegistryError(f"kernel template: slot {slot} missing")
        text = text.replace(slot, value)
    return text, layout, bits


def compiled(path: Path) -> bool:
    """Whether numba's cache holds the compiled ``_run_range`` of the kernel module at ``path``."""
    import numba

    where = [path.parent / "__pycache__"] + ([Path(numba.config.CACHE_DIR)] if numba.config.CACHE_DIR else [])
    return any(any(w.rglob(f"{path.stem}._run_range-*.nbi")) for w in where if w.exists())


def universe() -> list:
    """The registered effects a kernel is built from (strain, frame and end-load effects)."""
    return [e for e in EFFECTS.all() if isinstance(e, (StrainEffect, Frame, EndLoad))]


def kernel_for(effects: Sequence | None = None) -> Kernel:
    """The kernel of an effect universe (default: the registry's), generated, imported and
    cached on first use."""
    if effects is None:
        k = _BY_VERSION.get(version())
        if k is None:
            k = _BY_VERSION[version()] = kernel_for(universe())
        return k
    effects = list(effects)
    src, layout, bits = generate(effects)
    key = hashlib.sha256(src.encode()).hexdigest()[:20]
    k = _KERNELS.get(key)
    if k is not None:
        return k
    name = f"tcpa_kernel_{key}"
    path = cache_dir() / f"{name}.py"
    if not path.exists() or path.read_text() != src:
        write_atomic(path, src)
    check_numba_cache(path.parent)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)  # (numba compiles on the first call, not here)
    rows_of = {e.name: tuple(e.rows) for e in effects if isinstance(e, StrainEffect)}
    k = Kernel(tuple(bits), layout, bits, rows_of, module, path)
    if not compiled(path):
        with compile_lock(path):  # one process of a machine compiles, the others wait and load
            if not compiled(path):
                print(
                    f"tcpa: compiling the solver kernel ({len(bits)} effects) for this machine: about 10 s, once "
                    f"per machine and effect set (cached in {path.parent})",
                    file=sys.stderr,
                    flush=True,
                )
            k.compile()
    _KERNELS[key] = k
    return k


@contextmanager
def compile_lock(path: Path) -> Iterator[None]:
    """An exclusive lock on ``path``'s ``.lock`` file for as long as the context lasts: processes
    of one machine that start together with an empty cache (Dask workers on a fresh node) compile
    the kernel once, the others wait for it and load numba's cache. Without ``fcntl`` (Windows) no
    lock is taken: processes may then compile side by side (each result is the same)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - platform
        yield
        return
    with open(path.with_suffix(".lock"), "a") as f:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)
