"""The compile options every kernel function shares.

``OPTS``: cached on disk; the fast-math flags ``contract`` (fused multiply-add), ``arcp``
(division by a reciprocal) and ``reassoc`` (reassociation), which move results by rounding only;
the GIL released (the chunks run on threads); numpy's error model (a division by zero gives inf
or NaN, which the solver classifies, instead of raising). ``INNER``: the same, for functions only
compiled code calls: without the wrappers that let Python and C call them, each of which numba
would compile too (about 30 ms of the first compile per function).
"""

#: The options of the kernel's entry points (with Python wrappers).
OPTS = dict(cache=True, fastmath={"contract", "arcp", "reassoc"}, nogil=True, error_model="numpy")
#: The options of the functions only compiled code calls.
INNER = dict(OPTS, no_cpython_wrapper=True, no_cfunc_wrapper=True)
