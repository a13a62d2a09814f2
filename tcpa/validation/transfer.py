"""Transfer: fit one specimen, predict another of the same fibre (``tcpa validate --fit-on A
--predict B``).

The source is fitted as ``validate`` fits it (a reading, a mechanism, physical bounds). Its
fitted rod rigidities and slopes are turned into the fibre's by the strand factors of its
specimen (:mod:`tcpa.validation.ply`; one for a monocoil). The target is the same fibre made into
its specimen: ``model.ply`` slip or bonded, its own geometry and recorded link. It is predicted
with only the test's own parameters free: the slack, tau_00 where no link is recorded, and
the geometry its specimen did not record. A fibre of another diameter is the same material:
its rigidities scale as d^4 (:func:`tcpa.validation.ply.to_diameter`).

The *ladder* then frees one more fibre parameter at a time, in a stated order (the untwist
rate, the amorphous softening, the bending softening, the torsional rigidity, the bending
rigidity, the coupling), until the prediction is within a threshold (0.5 N). The parameters
that had to be freed are the ones the model does not carry from one specimen to the other as
material properties: that list is the finding.

The coupling constant B_C1 (normal reading) scales with ``sqrt(k_B k_C)`` (it couples bending and
twist); the untwist rate is the fibre's and carries over unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tcpa.fitting.fast import fit_fast
from tcpa.solver import equilibrium
from tcpa.validation.bounds import (
    LOSS_B,
    LOSS_C,
    SLACK_BOUNDS,
    LossObjective,
    bounds,
    mechanism_overrides,
    snarl_twist,
    tau00_from_link,
)
from tcpa.validation.ply import fibre_values, rod_factors, to_diameter
from tcpa.validation.scoring import Score, ValidationFit, fit_one, score

__all__ = [
    "LADDER",
    "LADDER_TARGET_N",
    "Rung",
    "Transfer",
    "isobaric_prediction",
    "ladder",
    "predict",
    "predicted_rungs",
    "transfer",
]

#: The order in which the ladder frees fibre parameters.
LADDER = (
    "material.untwist_rate",
    LOSS_C,
    LOSS_B,
    "material.torsional_rigidity",
    "material.bending_rigidity",
    "coupling.B_C1",
)
#: The ladder stops when the prediction's RMSE is within this [N].
LADDER_TARGET_N = 0.5


@dataclass
class Rung:
    """One rung of the ladder: the fibre parameters ``freed`` on the target, and its score."""

    freed: list[str]
    score: Score


@dataclass
class Transfer:
    """A source fitted and a target predicted from its fibre under a slip ``limit``: the fibre's
    values, the notes on what was scaled or limited, the source's RMSE, the target's direct fit,
    the ladder's rungs, what the last rung freed and whether it met :data:`LADDER_TARGET_N`."""

    source: str
    target: str
    mechanism: str
    reading: str
    limit: str
    fibre: dict[str, float]
    notes: list[str]
    source_rmse_N: float
    direct: ValidationFit
    rungs: list[Rung]

    @property
    def freed(self) -> list[str]:
        return self.rungs[-1].freed

    @property
    def met(self) -> bool:
        return self.rungs[-1].score.rmse_N <= LADDER_TARGET_N


def _within_range(scene, fibre: dict) -> tuple[dict, list[str]]:
    """The fibre's slopes, limited where the linear law, carried from the source's hottest
    temperature to the target's, would take more than 95 % of a rigidity (the notes say which)."""
    out, notes = dict(fibre), []
    span = max(scene.temperatures.actuation, scene.temperatures.low) - scene.material.T_ref
    cryst = scene.material.crystallinity
    for slope, rig, share in (
        ("material.bending_rigidity_slope", "material.bending_rigidity", 1.0),
        ("material.amorphous_rigidity_slope", "material.torsional_rigidity", 1.0 - cryst),
    ):
        X = out[rig] * share
        if out[slope] * span < -0.95 * X:
            notes.append(f"{slope} limited to a 95 % loss at {span + scene.material.T_ref:g} C (linear extrapolation)")
            out[slope] = -0.95 * X / span
    return out, notes


def target_scene(scene, fibre: dict, mechanism: str, reading: str, limit: str):
    """The target specimen made of that fibre (``model.ply`` = ``limit`` for a ply), and the
    notes on what had to be limited to stay in the material's range."""
    over = mechanism_overrides(mechanism, reading)
    fibre, notes = _within_range(scene, fibre)
    over.update(fibre)
    if "coupling.B_C1" in fibre:
        k_B, k_C = rod_factors(scene, limit)
        over["coupling.B_C1"] = fibre["coupling.B_C1"] * math.sqrt(k_B * k_C)  # not a rigidity the section scales
    if scene.specimen.fibers > 1:
        over["model.ply"] = limit
    tau00 = tau00_from_link(scene)
    if tau00 is not None:
        over["geometry.initial_internal_twist"] = tau00
    return scene.with_values(over), notes


def _free(target, names: list[str], mechanism: str, reading: str) -> dict[str, tuple[float, float]]:
    """Bounds of the target's free parameters: the slack, tau_00 without a link, and ``names``
    (a factor-3 box around the transferred values, as validate's bounds)."""
    free = {"protocol.slack": SLACK_BOUNDS}
    if target.specimen.link is None:
        free["geometry.initial_internal_twist"] = (0.0, snarl_twist(target))
    free.update(target.specimen.not_recorded)  # the target's own unrecorded geometry
    box = bounds(target, mechanism, reading)
    for n in names:
        if n in box:
            free[n] = box[n]
    return free


def predict(target, data, mechanism: str, reading: str, names=(), *, starts: int = 16, seed: int = 0) -> Score:
    """The target's prediction with only the test's parameters (and ``names``) fitted."""
    free = _free(target, list(names), mechanism, reading)
    obj = LossObjective(target, data, free)
    return score(obj, fit_fast(obj, seed=seed, starts=starts).params, data)


def ladder(target, data, mechanism: str, reading: str, *, starts: int = 16, seed: int = 0) -> list[Rung]:
    """Free one more parameter at a time (:data:`LADDER`, those the mechanism and reading have)
    until the prediction is within :data:`LADDER_TARGET_N`; every rung's score."""
    box = bounds(target, mechanism, reading)
    order = [n for n in LADDER if n in box]
    rungs, freed = [], []
    rungs.append(Rung([], predict(target, data, mechanism, reading, starts=starts, seed=seed)))
    for n in order:
        if rungs[-1].score.rmse_N <= LADDER_TARGET_N:
            break
        freed.append(n)
        rungs.append(Rung(list(freed), predict(target, data, mechanism, reading, freed, starts=starts, seed=seed)))
    return rungs


def transfer(
    source,
    target,
    src_data,
    dst_data,
    mechanism: str,
    reading: str,
    limit: str,
    *,
    starts=16,
    seed=0,
    src_fit: ValidationFit | None = None,
    direct: ValidationFit | None = None,
) -> Transfer:
    """Fit ``source`` (a RealDataset), predict ``target`` from its fibre under ``limit``; the
    direct fit of the target beside it, and the ladder. ``src_fit`` and ``direct``: those fits
    when the caller has them already (:func:`tcpa.validation.scoring.fit_one` of this mechanism and
    reading; they do not depend on the limit)."""
    if src_fit is None:
        src_fit = fit_one(source, source.scene, src_data, mechanism, reading, starts=starts, seed=seed)
    if direct is None:
        direct = fit_one(target, target.scene, dst_data, mechanism, reading, starts=starts, seed=seed)
    fibre, notes, rungs = predicted_rungs(source, target, dst_data, mechanism, reading, limit, src_fit, starts, seed)
    return Transfer(source.name, target.name, mechanism, reading, limit, fibre, notes, src_fit.rmse_N, direct, rungs)


def predicted_rungs(
    source, target, dst_data, mechanism: str, reading: str, limit: str, src_fit: ValidationFit, starts=16, seed=0
) -> tuple[dict, list[str], list[Rung]]:
    """The part of :func:`transfer` after the source's fit and apart from the target's direct fit:
    the fibre the source's fit ``src_fit`` gives under ``limit`` (scaled to the target's
    diameter), the notes on it, and the ladder of the target predicted from it."""
    fibre, scaled = to_diameter(
        fibre_values(source.scene, src_fit.values, src_fit.slopes, limit), source.scene, target.scene
    )
    tgt, notes = target_scene(target.scene, fibre, mechanism, reading, limit)
    return fibre, scaled + notes, ladder(tgt, dst_data, mechanism, reading, starts=starts, seed=seed)


def solid_strain(scene) -> float:
    """The strain at which the coil's turns touch (its solid length, turns x the coiled rod's
    diameter, over the muscle's rest length): the model has no contact of turns, so a predicted
    strain below it is not a length the muscle can reach."""
    alpha_0, _ = scene.rest_helix()
    turns = scene.geometry.fiber_length * math.cos(alpha_0) / (2 * math.pi * scene.geometry.coil_radius)
    return turns * scene.material.fiber_diameter / scene.muscle_length - 1.0


def isobaric_prediction(scene, loads) -> dict:
    """Strain against load at both test temperatures of a fitted isometric scene (force control),
    and the actuation strain: the stroke the isometric fit predicts for an isobaric test."""
    sc = scene.with_values({"boundary.axial": "force"})
    T = np.array([[sc.temperatures.low], [sc.temperatures.actuation]])
    r = equilibrium(sc, T, force=np.asarray(loads, float), path_axis="force")
    solid = solid_strain(sc)
    return {
        "load_N": np.asarray(loads, float),
        "strain_low": r.strain[0],
        "strain_hot": r.strain[1],
        "status": r.status,
        "solid_strain": solid,
        "below_solid": (r.strain < solid).any(axis=0),
    }
