"""The paper's formulations by code: a torsion letter and a coupling digit (the specification, section 2).

``A``: one phase; ``B``: two phases; ``C``: two phases plus the cubic term. ``0``: no coupling;
``1``: first order; ``2``: first and second order. The paper fits A1 ... C2; A0, B0, C0 serve the
isotropic analysis and the contour figure without coupling.
"""

from __future__ import annotations

from tcpa.errors import InputError

#: The six formulations the paper fits, in its order.
ALL_CASES = ("A1", "A2", "B1", "B2", "C1", "C2")
#: Every formulation the model has.
EVERY_CASE = tuple(t + c for t in "ABC" for c in "012")


def check_case(case: str) -> str:
    if not isinstance(case, str) or len(case) != 2 or case[0] not in "ABC" or case[1] not in "012":
        raise InputError(f"fit.case = {case!r}: expected a torsion letter A/B/C and a coupling digit 0/1/2, or 'all'")
    return case


def case_overrides(case: str) -> dict:
    """The scene values that select a formulation."""
    check_case(case)
    return {"model.torsion": case[0], "model.coupling": int(case[1])}


def case_of(scene) -> str:
    """The formulation code of a scene."""
    return f"{scene.model.torsion}{scene.model.coupling}"
