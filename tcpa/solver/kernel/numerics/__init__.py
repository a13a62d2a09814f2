"""The kernel's numerics as code: compiled functions that do not depend on the effects.

Each module is importable and tested on its own; the generated kernel
(:mod:`tcpa.solver.kernel.build`) imports them, and what it generates from the effects is only
the parameter rows, the strain effects' derivatives and the end loads' adds
(``template.py.tmpl``). The per-point driver that calls the generated derivatives is
:mod:`tcpa.solver.kernel.driver`.

================  ==================================================================
module            what it holds
================  ==================================================================
``jit``           the compile options every kernel function shares
``constants``     the core parameter rows, the status codes, margins and solver constants
``views``         array views without a reference count (the hot loop's arrays)
``linalg``        the free directions, the Newton step, the pivoted solve
``eigen``         the smallest eigenvalue of the free Hessian (1x1, 2x2, 3x3)
``predictor``     the start of a point: the path predictor and its weights
``point``         one point's parameters, chain rule, scaling, balance norms, outputs
``classify``      the status of a solve, and along a path
================  ==================================================================

Functions compiled with :data:`~tcpa.solver.kernel.numerics.jit.INNER` have no Python wrapper
(compiled code calls them); tests call them through a small compiled harness."""
