"""The compiled kernel: generated from the registered effects, compiled by numba, with the effects
a scene calls for chosen by one bit mask.

From the registry of :mod:`tcpa.effects` (its strain and frame effects: the *universe*) this
module writes a Python module that holds

- the parameter layout: the core rows the solver reads (:data:`tcpa.effects.rows.CORE`), then
  the rows the effects read, numbered in that order;
- each strain effect's ``formula``, copied from its module, and ``_elastic_q``, their sum, each
  under its bit of a run-time ``mask`` (only the outputs each effect declares are added): an
  effect whose bit is off is never evaluated, and its parameter rows are never read;
- ``MATERIAL_BIT``, the bit of the frame effect that locks the internal twist;
- the load-work formulas of :mod:`tcpa.effects.work_force` and :mod:`tcpa.effects.work_torque`;
- the solver body of :mod:`tcpa._kernel_body`: ``solve``, damped Newton per point in parallel
  over chunks of points (or of load paths, warm-started), with each point's status, stability
  and reactions computed where its solve ends.

The module is written once per distinct source text to a cache folder (``$TCPA_KERNEL_CACHE``,
else ``~/.cache/tcpa/kernels``), named by the hash of its text, and imported; numba caches its
compiled code beside it, so later processes (runs, worker processes) load it instead of compiling
(a first compilation takes some ten to twenty seconds). One kernel serves every scene of the
built-in effects; registering another effect makes a new universe, hence one more kernel.
Boundary conditions (force or displacement control, free or clamped end) are run-time arguments.
"""

from __future__ import annotations

import ast
import hashlib
import importlib.util
import inspect
import os
import sys
import tempfile
import textwrap
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Sequence

from .effects.base import STRAIN_OUTPUTS, Effect
from .effects.rows import CORE

_MARKER = "# ---- BODY ----\n"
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
    """The compiled functions of one effect universe (see the solver body for their arguments);
    :meth:`mask` gives the bit mask of the effects a model calls for."""

    def __init__(self, effects: tuple[str, ...], layout: Layout, bits: dict[str, int], rows_of: dict[str, tuple],
                 module: ModuleType, path: Path):
        self.effects, self.layout, self.bits, self.module, self.path = effects, layout, bits, module, path
        self.rows_of = rows_of
        self.solve = module.solve
        self.derivatives = module.derivatives
        self.elastic_x = module.elastic_x

    def mask(self, effects: Sequence[Effect]) -> int:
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


def _function_source(fn, new_name: str) -> str:
    """The source of a plain formula function, renamed and compiled inline."""
    try:
        src = textwrap.dedent(inspect.getsource(fn))
    except (OSError, TypeError) as exc:
        raise ValueError(f"formula {fn!r}: its source is not available ({exc}); define it in a .py file") from None
    tree = ast.parse(src)
    node = tree.body[0]
    if not isinstance(node, ast.FunctionDef):
        raise ValueError(f"formula {fn!r}: expected a plain 'def' function")
    node.name = new_name
    node.decorator_list = []
    return '@njit(inline="always", **_opts)\n' + ast.unparse(node) + "\n"


def _layout(strain: Sequence[Effect]) -> Layout:
    names = list(CORE)
    for e in strain:
        for r in e.rows:
            if r not in names:
                names.append(r)
    return Layout(tuple(names))


def generate(universe: Sequence[Effect]) -> tuple[str, Layout, dict[str, int]]:
    """The source text of the kernel module of the effects ``universe``, its layout and the bit
    of each effect."""
    from .effects import registry

    strain = [e for e in universe if e.kind == "strain"]
    frames = [e for e in universe if e.kind == "frame" and getattr(e, "locks_internal_twist", False)]
    if len(frames) > 1:
        raise ValueError(f"more than one frame effect registered: {[e.name for e in frames]}")
    bits = {e.name: 1 << j for j, e in enumerate(strain + frames)}
    layout = _layout(strain)
    body = (Path(__file__).with_name("_kernel_body.py")).read_text()
    body = body[body.index(_MARKER) + len(_MARKER):]
    lines = [
        f'"""Generated by tcpa.kernel: the kernel of the effects {", ".join(bits) or "(none)"}.',
        "",
        'Do not edit: the file is rewritten from the effects\' modules and tcpa/_kernel_body.py."""',
        "",
        "import math",
        "",
        "import numpy as np",
        "from numba import njit, prange",
        "",
        '_opts = dict(cache=True, fastmath={"contract", "arcp", "reassoc"}, nogil=True, error_model="numpy")',
        "",
        "# Parameter rows.",
        *(f"{n} = {i}" for i, n in enumerate(layout.names)),
        f"NP = {layout.size}",
        "# Effect bits of the run-time mask.",
        *(f"BIT_{n.upper()} = {b}" for n, b in bits.items()),
        f"MATERIAL_BIT = {bits[frames[0].name] if frames else 0}",
        "",
    ]
    src = "\n".join(lines) + "\n\n"
    for j, e in enumerate(strain):
        src += f"# {e.name}: tcpa effect, MODEL.md {e.model_md}\n" + _function_source(type(e).formula, f"_f{j}") + "\n\n"
    acc = "\n".join(f"    {o} = 0.0" for o in STRAIN_OUTPUTS)
    calls = []
    for j, e in enumerate(strain):
        bad = [o for o in e.outputs if o not in STRAIN_OUTPUTS]
        if bad:
            raise ValueError(f"effect {e.name!r}: unknown outputs {bad} (known: {STRAIN_OUTPUTS})")
        args = ", ".join(f"p[{r}]" for r in e.rows)
        calls.append(f"    if mask & BIT_{e.name.upper()}:")
        calls.append(f"        r = _f{j}(k, t, i, {args})")
        calls.append("        " + "; ".join(f"{o} += r[{STRAIN_OUTPUTS.index(o)}]" for o in e.outputs))
    src += ('@njit(inline="always", **_opts)\n'
            "def _elastic_q(k, t, i, p, mask):\n"
            '    """Sum of the strain effects whose bit is in mask: (e, gk, gt, gi, hkk, htt, hii, hkt, hki, hti)."""\n'
            f"{acc}\n" + "\n".join(calls) + "\n"
            f"    return {', '.join(STRAIN_OUTPUTS)}\n\n\n")
    src += _function_source(type(registry.get("work_force")).formula, "_work_force") + "\n\n"
    src += _function_source(type(registry.get("work_torque")).formula, "_work_torque") + "\n\n"
    src += body
    return src, layout, bits


def cache_dir() -> Path:
    """Where generated kernels (and numba's compiled code of them) are kept."""
    env = os.environ.get("TCPA_KERNEL_CACHE")
    cands = [Path(env)] if env else []
    cands += [Path.home() / ".cache" / "tcpa" / "kernels",
              Path(tempfile.gettempdir()) / f"tcpa-kernels-{os.getuid() if hasattr(os, 'getuid') else 0}"]
    for c in cands:
        try:
            c.mkdir(parents=True, exist_ok=True)
            if os.access(c, os.W_OK):
                return c
        except OSError:
            continue
    raise OSError("no writable folder for the compiled kernels (set TCPA_KERNEL_CACHE)")


def universe() -> list[Effect]:
    """The registered effects a kernel is built from (strain and frame effects)."""
    from .effects import registry

    return [e for e in registry.all_effects() if e.kind in ("strain", "frame")]


def kernel_for(effects: Sequence[Effect] | None = None) -> Kernel:
    """The kernel of an effect universe (default: the registry's), generated, imported and
    cached on first use."""
    from .effects import registry

    if effects is None:
        k = _BY_VERSION.get(registry.version())
        if k is not None:
            return k
        k = kernel_for(universe())
        _BY_VERSION[registry.version()] = k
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
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{name}.", suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            f.write(src)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    k = Kernel(tuple(bits), layout, bits, {e.name: tuple(e.rows) for e in effects}, module, path)
    _KERNELS[key] = k
    return k
