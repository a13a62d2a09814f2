"""anneal: the stored twist a recipe's anneal leaves (the specification, section 16).

The twisted and coiled fibre is held at its twist ``tau_ins - tau_p`` (the link the coiling
kept, less the helix's share: the a priori ``tau_00 = 2 pi link - 1/l_0``) through the anneal's
program of temperatures, while the amorphous rest twist relaxes toward it at ``1/t_r(T)`` (the
exact held step, interval by interval at each interval's start temperature); cooled and
released at ``T_ref``, the two phases balance at the retained stored twist

    tau_00 = (1 - exp(-sum dt / t_r(T))) C_am(T_ref) (tau_ins - tau_p) / (C + C_am(T_ref)),

the coil scene's ``geometry.initial_internal_twist``. The relaxation law is the scene's
(``material.relaxation_*``) or a fibre fit's of the same material (``fiber``: a ``fit-fiber``
result whose chosen mechanism relaxes).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from tcpa.effects.assembly import enabled_effects, reference_rigidities, rigidities_at
from tcpa.effects.twist_relaxation import SPECTRUM, law_spectrum, relaxation_time, relaxed_fraction
from tcpa.errors import InputError, SceneError
from tcpa.results.stage import StageResult, Summary

__all__ = ["AnnealSummary", "anneal", "fiber_law", "relaxation_law"]

#: The relaxation law's fields a fibre fit carries to the coil (and its glass transition, when
#: the law is WLF above one).
LAW = ("material.relaxation_time", "material.relaxation_temperature", "material.relaxation_energy")
GLASS = "material.relaxation_glass_temperature"


@dataclass
class AnnealSummary(Summary):
    """The twist held through the anneal and where it came from, the fraction of it the
    amorphous phase relaxed to, the retained stored twist (and the scene's own beside it), the
    relaxation time at the anneal's top temperature and where the law came from."""

    held_twist_rad_per_m: float
    held_from: str
    relaxed_fraction: float
    retained_twist_rad_per_m: float
    scene_twist_rad_per_m: float
    top_C: float
    relaxation_time_at_top_s: float
    law_from: str
    notes: list[str] = field(default_factory=list)


def fiber_law(fiber: dict) -> dict[str, float]:
    """The relaxation law of a fibre fit's parameters.

    Parameters
    ----------
    fiber : dict
        A fibre fit's parameters (``tcpa.results.files.fitted_params`` of a ``fit-fiber``
        result).

    Returns
    -------
    dict
        ``material.relaxation_time``, ``relaxation_temperature``, ``relaxation_energy`` and
        ``relaxation_glass_temperature`` (None: one Arrhenius law).

    Raises
    ------
    InputError
        A fit whose chosen mechanism does not relax.
    """
    missing = [n for n in LAW if n not in fiber]
    if missing or not fiber.get("model.twist_relaxation", False):
        raise InputError(f"fiber: its fit holds no relaxation law (missing {', '.join(missing) or 'the switch'})")
    out: dict = {n: float(fiber[n]) for n in LAW}
    out[GLASS] = float(fiber[GLASS]) if fiber.get(GLASS) is not None else None
    out.update({n: float(fiber[n]) for n in SPECTRUM if fiber.get(n) is not None})
    return out


def relaxation_law(scene, fiber: dict | None = None) -> tuple[dict, str]:
    """The relaxation law of a fibre fit's parameters when given, else the scene's own.

    Parameters
    ----------
    scene : Scene
        Its ``material.relaxation_*`` and spectrum fields are the law without ``fiber``.
    fiber : dict, optional
        A fibre fit's parameters (:func:`fiber_law`).

    Returns
    -------
    tuple of (dict, str)
        The law's fields by dotted name, and where they came from.

    Raises
    ------
    InputError
        A fibre fit whose chosen mechanism does not relax.
    """
    if fiber is not None:
        return fiber_law(fiber), "the fibre fit"
    law: dict = {n: float(getattr(scene.material, n.split(".", 1)[1])) for n in (*LAW, *SPECTRUM)}
    law[GLASS] = scene.material.relaxation_glass_temperature
    return law, "the scene's material.relaxation_*"


def _program(temperature, time_s, program) -> tuple[np.ndarray, np.ndarray]:
    """(times [s], temperatures [C]) of the anneal: one hold, or the recipe's own table."""
    if program is not None:
        t, T = (np.asarray(c, dtype=float) for c in zip(*program, strict=True))
        if t.size < 2 or not np.all(np.diff(t) > 0):
            raise InputError(f"program: {t.size} rows; its times must increase over at least two rows")
        return t, T
    if temperature is None or time_s is None or not time_s > 0:
        raise InputError(f"temperature = {temperature}, time = {time_s}: give both (a hold), or a program")
    return np.array([0.0, float(time_s)]), np.array([float(temperature)] * 2)


def anneal(scene, *, temperature=None, time_s=None, program=None, fiber=None) -> StageResult[AnnealSummary]:
    """The stored twist a recipe's anneal leaves (module docstring).

    Parameters
    ----------
    scene : Scene
        The coil, with its recipe (``[specimen] link`` or ``inserted_twist``; else its own
        ``geometry.initial_internal_twist`` is taken as the twist held).
    temperature, time_s : float, optional
        One hold: the anneal's temperature [C] and its duration [s].
    program : sequence of (time [s], temperature [C]), optional
        The recipe's own table instead of one hold.
    fiber : dict, optional
        A fibre fit's parameters (``tcpa.results.files.fitted_params``) holding the relaxation
        law; else the scene's ``material.relaxation_*``.

    Returns
    -------
    StageResult[AnnealSummary]
        The retained stored twist as ``params["geometry.initial_internal_twist"]``, to apply to
        the coil scene (``--params``).

    Raises
    ------
    InputError
        Neither a hold nor a program, or a fibre result without the relaxation law.
    """
    from tcpa.validation.apriori import held_twist

    t0 = time.perf_counter()
    t, T = _program(temperature, time_s, program)
    law, law_from = relaxation_law(scene, fiber)
    t_r = relaxation_time(T, law["material.relaxation_time"], law["material.relaxation_energy"],
                          law["material.relaxation_temperature"], law.get(GLASS))  # fmt: skip
    relaxed = relaxed_fraction(float(np.sum(np.diff(t) / t_r[:-1])), *law_spectrum(law))
    try:
        held, held_from = held_twist(scene)
    except SceneError:  # no recipe link: the scene's own stored twist is what was held
        held, held_from = scene.geometry.initial_internal_twist, "geometry.initial_internal_twist (no recipe link)"
    effects = enabled_effects(scene)
    rig = rigidities_at(scene, effects, np.asarray(scene.material.T_ref), reference_rigidities(scene, effects))
    C, C_am = float(rig["C"]), float(rig["C_am"])
    retained = relaxed * C_am * held / (C + C_am)
    notes = []
    if T.max() > law["material.relaxation_temperature"] + 1e-9:
        notes.append(
            f"t_r at {T.max():g} C is extrapolated by the Arrhenius law from its reference at "
            f"{law['material.relaxation_temperature']:g} C"
        )
    summary = AnnealSummary(held, held_from, relaxed, retained, scene.geometry.initial_internal_twist, float(T.max()),
                            float(np.min(t_r)), law_from, notes)  # fmt: skip
    facts = (
        f"retained tau_00 = {retained:.4g} rad/m, {100 * retained / held:.3g} % of the {held:.4g} held; "
        f"relaxed {100 * relaxed:.3g} % (t_r {float(np.min(t_r)):.3g} s at {T.max():g} C, {law_from})"
    )
    params = {"geometry.initial_internal_twist": retained}
    given = {k: v for k, v in law.items() if v is not None}
    content = {"params": params, "law": given, "program": {"time_s": t, "temperature_C": T}}
    prov = dict(scene=scene, inputs={}, wall_time_s=time.perf_counter() - t0)
    return StageResult("anneal", "converged", summary, params=params, total=1, unit="anneal",
                       caveat="; ".join(notes), facts=facts, content=content, provenance=prov)  # fmt: skip
