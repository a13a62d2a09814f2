"""Transfer: fit one specimen, predict another of the same fibre (``tcpa validate --fit-on A
--predict B``).

The source is fitted as ``validate`` fits it (a reading, a mechanism, physical bounds). Its
fitted rod rigidities and slopes are turned into the fibre's by the strand factors of its
specimen (:mod:`tcpa.physics.effects.ply`; one for a monocoil). The target is the same fibre made into
its specimen: ``model.ply`` slip or bonded, its own geometry and recorded link. It is predicted
with only the test's own parameters free: the slack, tau_00 where no link is recorded, and
the geometry its specimen did not record. A fibre of another diameter is the same material:
its rigidities scale as d^4 (:func:`to_diameter`).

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

import numpy as np

from tcpa.fitting.fast import fit_fast
from tcpa.physics.effects.ply import ply_factors
from tcpa.solver import equilibrium
from tcpa.solver.status import Status
from tcpa.validation.fits import (
    LOSS_B,
    LOSS_C,
    SLACK_BOUNDS,
    _Objective,
    bounds,
    fit_one,
    mechanism_overrides,
    snarl_twist,
    tau00_from_link,
)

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


def _factors(scene, limit: str) -> tuple[float, float]:
    return ply_factors(scene, limit) if scene.specimen.fibers > 1 else (1.0, 1.0)


def fibre_values(source_scene, fit: dict, limit: str) -> dict[str, float]:
    """The fibre's rigidities, slopes, untwist rate and coupling from a source fit (its rod's
    values over its strand factors)."""
    k_B, k_C = _factors(source_scene, limit)
    p = {q["name"]: q["value"] for q in fit["params"]}
    m = source_scene.material
    B = p.get("material.bending_rigidity", m.bending_rigidity)
    C = p.get("material.torsional_rigidity", m.torsional_rigidity)
    out = {
        "material.bending_rigidity": B / k_B,
        "material.torsional_rigidity": C / k_C,
        "material.bending_rigidity_slope": fit["slopes"].get("material.bending_rigidity_slope", 0.0) / k_B,
        "material.amorphous_rigidity_slope": fit["slopes"].get("material.amorphous_rigidity_slope", 0.0) / k_C,
    }
    if "material.untwist_rate" in p:
        out["material.untwist_rate"] = p["material.untwist_rate"]
    if "coupling.B_C1" in p:
        out["coupling.B_C1"] = p["coupling.B_C1"] / math.sqrt(k_B * k_C)
    return out


#: Fibre values that scale with the fibre's cross-section as d^4 (rigidities [N m^2] and their
#: slopes; the coupling): the same material drawn to another diameter.
_D4 = (
    "material.bending_rigidity",
    "material.torsional_rigidity",
    "material.bending_rigidity_slope",
    "material.amorphous_rigidity_slope",
    "coupling.B_C1",
)


def to_diameter(fibre: dict, source_scene, target_scene) -> tuple[dict, list[str]]:
    """The fibre values of the same material at the target's fibre diameter: rigidities, slopes
    and coupling times ``(d_target / d_source)^4`` (E I and G J of a round fibre); the untwist
    rate is carried unchanged. The note says the factor when it is not 1."""
    d_s = source_scene.specimen.one_fiber_diameter(source_scene.material)
    d_t = target_scene.specimen.one_fiber_diameter(target_scene.material)
    if d_s == d_t:
        return dict(fibre), []
    f = (d_t / d_s) ** 4
    out = {k: (v * f if k in _D4 else v) for k, v in fibre.items()}
    note = (
        f"fibre diameter {d_s * 1e3:g} mm -> {d_t * 1e3:g} mm: rigidities, slopes and B_C1 scaled by "
        f"(d_t/d_s)^4 = {f:.4g}; the untwist rate carried unchanged"
    )
    return out, [note]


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
        k_B, k_C = _factors(scene, limit)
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


def _score(obj, fit, data) -> dict:
    pred, st = obj.predict(fit.params)
    ok = np.isfinite(pred) & np.isin(st, [Status.CONVERGED, Status.FOLD])
    res = pred - data.values
    per_T = {
        f"{t:g}": math.sqrt(float(np.mean(res[data.temperature == t] ** 2)))
        if ok[data.temperature == t].all()
        else math.nan
        for t in np.unique(data.temperature)
    }
    rmse = math.sqrt(float(np.mean(res**2))) if ok.all() else math.nan
    return {"rmse_N": rmse, "rmse_per_T": per_T, "prediction": pred, "status": st, "params": dict(fit.params)}


def predict(target, data, mechanism: str, reading: str, names=(), *, starts: int = 16, seed: int = 0) -> dict:
    """The target's prediction with only the test's parameters (and ``names``) fitted."""
    free = _free(target, list(names), mechanism, reading)
    obj = _Objective(target, data, free)
    return _score(obj, fit_fast(obj, seed=seed, starts=starts), data)


def ladder(target, data, mechanism: str, reading: str, *, starts: int = 16, seed: int = 0) -> list[dict]:
    """Free one more parameter at a time (:data:`LADDER`, those the mechanism and reading have)
    until the prediction is within :data:`LADDER_TARGET_N`; every rung's score."""
    box = bounds(target, mechanism, reading)
    order = [n for n in LADDER if n in box]
    rungs, freed = [], []
    first = predict(target, data, mechanism, reading, starts=starts, seed=seed)
    rungs.append({"freed": [], **first})
    for n in order:
        if rungs[-1]["rmse_N"] <= LADDER_TARGET_N:
            break
        freed.append(n)
        rungs.append(
            {"freed": list(freed), **predict(target, data, mechanism, reading, freed, starts=starts, seed=seed)}
        )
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
    src_fit: dict | None = None,
    direct: dict | None = None,
) -> dict:
    """Fit ``source`` (a RealDataset), predict ``target`` from its fibre under ``limit``; the
    direct fit of the target beside it, and the ladder. ``src_fit`` and ``direct``: those fits
    when the caller has them already (:func:`tcpa.validation.fits.fit_one` of this mechanism and
    reading; they do not depend on the limit)."""
    if src_fit is None:
        src_fit = fit_one(source, source.scene, src_data, mechanism, reading, starts=starts, seed=seed)
    fibre, scaled = to_diameter(fibre_values(source.scene, src_fit, limit), source.scene, target.scene)
    tgt, notes = target_scene(target.scene, fibre, mechanism, reading, limit)
    notes = scaled + notes
    if direct is None:
        direct = fit_one(target, target.scene, dst_data, mechanism, reading, starts=starts, seed=seed)
    rungs = ladder(tgt, dst_data, mechanism, reading, starts=starts, seed=seed)
    return {
        "source": source.name,
        "target": target.name,
        "mechanism": mechanism,
        "reading": reading,
        "limit": limit,
        "fibre": fibre,
        "notes": notes,
        "source_rmse_N": src_fit["rmse_N"],
        "direct": direct,
        "rungs": rungs,
        "freed": rungs[-1]["freed"],
        "met": rungs[-1]["rmse_N"] <= LADDER_TARGET_N,
    }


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
