"""Recording what the effects' hooks compute, to replay it as one generated function.

A :class:`Traced` value stands for a scene value (a fit's free parameter). Every operation on it
(``+ - * / **``, ``abs``, the functions of :mod:`tcpa.effects.fn` and numpy's on arrays of
them) appends one line to the :class:`Tape` and returns a new traced value: evaluating the
effects' hooks (reference rigidities, temperature laws, section factors, rest constants) on a
scene whose free values are traced records exactly the operations they make, in the order they
make them, with every other value a constant. :meth:`Tape.function` then writes them as the
source of one plain Python function of the free values and compiles it, keeping only the lines
its outputs need: its results are the hooks' own, bit for bit, as the same IEEE operations run
in the same order (a constant is written as the shortest text that reads back to its bits).

A hook that branches on a traced value (a comparison, ``bool``, ``float``) cannot be recorded:
it raises :class:`NotTraceable`, and the caller runs the hooks as they are.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["NotTraceable", "Tape", "Traced", "is_traced"]


class NotTraceable(TypeError):
    """A hook asked a traced value for a number (a branch, a float, a comparison)."""


_FUNCTIONS = {
    "exp": "math.exp",
    "log": "math.log",
    "sqrt": "math.sqrt",
    "sin": "math.sin",
    "cos": "math.cos",
    "tan": "math.tan",
    "sinh": "math.sinh",
    "cosh": "math.cosh",
    "tanh": "math.tanh",
    "arcsin": "math.asin",
    "arccos": "math.acos",
    "arctan": "math.atan",
    "expm1": "math.expm1",
    "log1p": "math.log1p",
}


def _text(x) -> str:
    """A value as source text: a traced value's name, a number as the shortest text that reads
    back to its bits."""
    if isinstance(x, Traced):
        return x.name
    if isinstance(x, bool) or not isinstance(x, (int, float)) and not hasattr(x, "__float__"):
        raise NotTraceable(f"{x!r}: not a number")
    v = float(x)
    if math.isnan(v):
        return "math.nan"
    if math.isinf(v):
        return "math.inf" if v > 0 else "-math.inf"
    return repr(v)


class Tape:
    """The lines recorded from the traced values it made (see the module docstring)."""

    def __init__(self):
        self.lines: list[tuple[str, str, tuple[str, ...]]] = []  # (name, expression, names read)
        self.inputs: list[str] = []

    def input(self, name: str) -> Traced:
        """A new free value (an argument of the generated function)."""
        t = Traced(self, f"x{len(self.inputs)}")
        self.inputs.append(t.name)
        return t

    def record(self, expr: str, reads: tuple[str, ...]) -> Traced:
        t = Traced(self, f"t{len(self.lines)}")
        self.lines.append((t.name, expr, reads))
        return t

    def function(self, outputs: Sequence, name: str = "rows"):
        """A function of the free values (in the order they were made) returning the values of
        ``outputs`` (traced values or constants) as a tuple of floats; with its source text."""
        wanted = {o.name for o in outputs if isinstance(o, Traced)}
        keep = []
        for line in reversed(self.lines):  # backward: the lines the outputs read
            if line[0] in wanted:
                keep.append(line)
                wanted.update(r for r in line[2] if r.startswith("t"))
        body = [f"    {n} = {e}" for n, e, _ in reversed(keep)]
        ret = ", ".join(_text(o) for o in outputs)
        src = (
            f"def {name}({', '.join(self.inputs)}):\n"
            + "\n".join(body)
            + f"\n    return ({ret}{',' if outputs else ''})\n"
        )
        ns: dict = {"math": math}
        exec(compile(src, f"<tcpa traced {name}>", "exec"), ns)
        return ns[name], src


def is_traced(x) -> bool:
    return isinstance(x, Traced)


def _binary(symbol: str):
    """A traced value's operator ``symbol`` and its reflected form (operands in their order)."""
    fmt = "{} " + symbol + " {}"

    def op(self, o):
        return self._op(fmt, self, o)

    def rop(self, o):
        return self._op(fmt, o, self)

    return op, rop


class Traced:
    """A traced value (see the module docstring)."""

    __slots__ = ("name", "tape")

    def __init__(self, tape: Tape, name: str):
        self.tape, self.name = tape, name

    def _op(self, fmt: str, *args):
        if any(isinstance(a, np.ndarray) for a in args):
            return NotImplemented  # numpy applies the operation elementwise
        reads = tuple(a.name for a in args if isinstance(a, Traced))
        return self.tape.record(fmt.format(*(_text(a) for a in args)), reads)

    __add__, __radd__ = _binary("+")
    __sub__, __rsub__ = _binary("-")
    __mul__, __rmul__ = _binary("*")
    __truediv__, __rtruediv__ = _binary("/")

    def __pow__(self, o):
        if o == 2:  # numpy squares a float array by one product: so does the replay
            return self._op("{} * {}", self, self)
        return self._op("{} ** {}", self, o)

    def __rpow__(self, o):
        return self._op("{} ** {}", o, self)

    def __neg__(self):
        return self._op("-{}", self)

    def __pos__(self):
        return self

    def __abs__(self):
        return self._op("abs({})", self)

    def absolute(self):
        return abs(self)

    def __getattr__(self, name: str):
        f = _FUNCTIONS.get(name)
        if f is None:
            raise AttributeError(name)
        return lambda: self._op(f + "({})", self)

    def _refuse(self, *_):
        raise NotTraceable("a hook branches on a fit's free value: it cannot be recorded")

    __bool__ = __float__ = __int__ = __index__ = _refuse
    __lt__ = __le__ = __gt__ = __ge__ = _refuse

    def __eq__(self, o):  # pragma: no cover - a branch
        self._refuse()

    __hash__ = None  # type: ignore[assignment]
