"""Functions an effect's energy may call: each works on numbers, numpy arrays and SymPy symbols
(the symbolic derivation of :mod:`tcpa.effects.symbolic` calls the energy with symbols).

Write ``fn.exp(x)`` rather than ``math.exp(x)`` inside an energy or a helper it calls. Plain
arithmetic (``+ - * / **``) and named numeric constants need nothing.
"""

from __future__ import annotations

import numpy as np

from tcpa.effects.trace import is_traced


def _symbolic(x) -> bool:
    """A SymPy expression, or a value a fit's plan traces (:mod:`tcpa.effects.trace`)?"""
    return type(x).__module__.startswith("sympy") or is_traced(x)


def _make(name: str):
    def f(x):
        if is_traced(x):
            return getattr(x, name)()
        if _symbolic(x):
            import sympy

            return getattr(sympy, name)(x)
        return getattr(np, name)(x)

    f.__name__ = name
    f.__doc__ = f"{name}(x) for numbers, arrays and SymPy expressions."
    return f


exp = _make("exp")
log = _make("log")
sqrt = _make("sqrt")
sin = _make("sin")
cos = _make("cos")
tan = _make("tan")
sinh = _make("sinh")
cosh = _make("cosh")
tanh = _make("tanh")


def number(x):
    """``float(x)``, or ``x`` itself when it is symbolic (a SymPy expression, or a value a fit's
    plan traces through the effects' hooks, :mod:`tcpa.effects.trace`)."""
    return x if _symbolic(x) else float(x)


def values(x):
    """``np.asarray(x, dtype=float)``, or an array of objects when ``x`` is or holds symbolic
    values (:func:`number`)."""
    if type(x) is np.ndarray and (x.dtype == np.float64 or x.dtype == object):  # (the most common)
        return x
    if _symbolic(x):
        return np.asarray(x, dtype=object)
    a = np.asarray(x)
    return a if a.dtype == object else np.asarray(a, dtype=float)


def logistic(x):
    """1 / (1 + exp(x)): a smooth step from 1 (x << 0) to 0 (x >> 0)."""
    return 1 / (1 + exp(x))


__all__ = ["exp", "log", "sqrt", "sin", "cos", "tan", "sinh", "cosh", "tanh", "logistic", "number", "values"]
