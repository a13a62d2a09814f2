"""Array views without a reference count, for the kernel's hot loop.

Passing an array to a compiled function or binding it to a name costs an atomic reference
count, which numba does not prune inside the Newton loop: those counts would take most of a
serial solve's time. ``unowned`` gives a view with a NULL meminfo and parent, which costs
none; the caller keeps the owner alive while the view is in use (:func:`keep`).
"""

from numba import njit
from numba.core import cgutils
from numba.extending import intrinsic

from tcpa.solver.kernel.numerics.jit import INNER


def _view(context, builder, aryty, value):
    """The array ``value`` of type ``aryty`` with a NULL meminfo and parent (codegen of
    ``unowned``)."""
    src = context.make_array(aryty)(context, builder, value=value)
    out = context.make_array(aryty)(context, builder)
    out.meminfo = cgutils.get_null_value(out.meminfo.type)
    out.parent = cgutils.get_null_value(out.parent.type)
    out.nitems = src.nitems
    out.itemsize = src.itemsize
    out.data = src.data
    out.shape = src.shape
    out.strides = src.strides
    return out._getvalue()


@intrinsic
def unowned(typingctx, arr):
    """A view of ``arr`` that holds no reference (a NULL meminfo): the caller keeps ``arr`` alive
    while the view is in use (:func:`keep`)."""
    return arr(arr), lambda context, builder, sig, args: _view(context, builder, arr, args[0])


@intrinsic
def unowned_all(typingctx, arrays):
    """``unowned`` of each array of a tuple (the caller's arrays, alive for the call)."""

    def codegen(context, builder, sig, args):
        views = [_view(context, builder, t, builder.extract_value(args[0], i)) for i, t in enumerate(arrays.types)]
        return context.make_tuple(builder, arrays, views)

    return arrays(arrays), codegen


@njit(**INNER)
def keep(*args):
    """Nothing: a use that keeps its arguments (the owners of ``unowned`` views) alive until
    the call."""
    return None
