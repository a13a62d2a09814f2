"""predict: a muscle predicted from its fibre's datasheet and its recipe, before any fit.

The a priori scene (:mod:`tcpa.validation.apriori`: every rigidity, slope and rest value from
``[specimen]``, no coupling, no slack) and the curves of the scene's protocol with it: held
lengths (``boundary.axial = "displacement"``: force against strain at both temperatures, as
``simulate-isometric``) or held forces (the DMA protocol, as ``simulate-dma``). No data is
read. The table says which field each value came from.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

from tcpa.results.stage import StageResult, Summary
from tcpa.validation.apriori import APrioriRow, a_priori

__all__ = ["PredictSummary", "predict"]


@dataclass
class PredictSummary(Summary):
    """The a priori values with the field each came from, the protocol simulated, what it
    gives (the protocol stage's summary as a dict) and the notes."""

    rows: list[APrioriRow]
    protocol: str
    result: dict
    notes: list[str] = field(default_factory=list)


def predict(scene, fiber: dict | None = None) -> StageResult[PredictSummary]:
    """The a priori scene of ``scene`` and its protocol's curves, nothing fitted (module docstring).

    Parameters
    ----------
    scene : Scene
        A muscle with a ``[specimen]`` table: its datasheet (modulus curve or glass transition,
        crystallinity) and recipe.
    fiber : dict, optional
        A fibre fit's parameters holding its relaxation law (``tcpa.results.files.fitted_params``
        of a ``fit-fiber`` result that relaxes): the stored twist is then what the recipe's
        anneal (``specimen.anneal_temperature``, ``anneal_time``) leaves.

    Returns
    -------
    StageResult[PredictSummary]
        The a priori scene's values with the field each came from, and the curves of its
        protocol (isometric or isobaric); the first line says what the prediction rests on.

    Raises
    ------
    SceneError
        A scene without the datasheet the a priori scene needs (a modulus, the recorded link or
        inserted twist).
    """
    law = None
    if fiber is not None:
        from tcpa.stages.anneal import fiber_law

        law = fiber_law(fiber)
    ap = a_priori(scene, relaxation=law)
    res: StageResult[Any]
    if scene.boundary.axial == "displacement":
        from tcpa.stages.simulate_isometric import simulate_isometric

        protocol, res = "isometric", simulate_isometric(ap.scene)
    else:
        from tcpa.stages.simulate_dma import simulate_dma

        protocol, res = "dma", simulate_dma(ap.scene)
    content = dict(res.content)
    content["apriori"] = {
        "values": {r["quantity"]: r["value"] for r in ap.rows},
        "sources": {r["quantity"]: r["from"] for r in ap.rows},
        "notes": "; ".join(ap.notes),
        "protocol": protocol,
        "scene_toml": ap.scene.to_toml(),
    }
    summary = PredictSummary(ap.rows, protocol, res.summary.as_dict(), list(ap.notes))
    parts = {f.name: getattr(res, f.name) for f in fields(res) if f.init}
    parts.update(
        stage="predict",
        summary=summary,
        params=ap.values(),
        content=content,
        caveat="a priori: nothing fitted" + (f"; {ap.notes[0]}" if ap.notes else ""),
        provenance={**res.provenance, "scene": scene},
    )
    return StageResult(**parts)
