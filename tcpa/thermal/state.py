"""The states a scene's effects carry in time along a run (the specification, section 16).

A state effect (:class:`~tcpa.effects.base.StateEffect`, e.g. the relaxing stored twist) makes one
rest constant a state: at each step the load's equilibrium at that step's state and temperature,
then the state advanced over the step toward what the equilibrium gives (the fibre's present
twist). Step ``k + 1``'s state depends only on step ``k``'s, so the path has one solution; it is
found by sweeps, each solving every step of a window in one call of the load's (vectorised,
warm-started) solve at the previous sweep's states, then advancing the states from the window's
first one. The steps whose states did not move (by :data:`STATE_TOL` of the twist scale) are
their own solution and are kept, at least the window's first, whose state is exact; the next
window starts after them, from the advanced states. A structural temperature (a state that
follows the fibre's temperature, e.g. the amorphous modulus's lag) needs no equilibrium: its path
is computed first and passed to every solve. Without a state effect a run is one solve of the
load, as before.
"""

from __future__ import annotations

import numpy as np

from tcpa.physics.model import Model, build_model
from tcpa.thermal.loads import Load

__all__ = ["MIN_WINDOW", "STATE_TOL", "carry", "twist_scale"]

#: The smallest window a sweep solves after one that did not converge.
MIN_WINDOW = 16
#: The sweeps stop when no state moves by more than this fraction of :func:`twist_scale`.
STATE_TOL = 1e-10


def twist_scale(model: Model) -> float:
    """The twist scale [rad/m] the states are converged against: the largest of the carried
    states' magnitudes, ``|tau_p|`` and ``1/l_0``."""
    rest = model.rest
    values = [abs(float(rest[k])) for k in model.twist_states]
    values += [abs(float(rest.get("tau_p", 0.0))), abs(float(1.0 / rest.l_0))]
    return max(v for v in values if np.isfinite(v)) or 1.0


def _shifts(model: Model, T_eff: np.ndarray) -> dict[str, np.ndarray]:
    """How the scene's rest effects shift each carried state at the temperatures ``T_eff``
    (e.g. the thermal untwist): the state at the reference temperature relaxes so that the
    shifted one moves toward the present twist."""
    rest = model.rest
    shifted = model.rest_at(type(rest)(rest), T_eff)
    return {
        k: np.broadcast_to(np.asarray(shifted[k], dtype=float) - float(rest[k]), T_eff.shape)
        for k in model.twist_states
    }


def _path(e, first, target, T, dt, scene) -> np.ndarray:
    """An effect's states along steps from ``first`` (one value per term), as (steps + 1, terms)."""
    out = e.advance_path(first if first.size > 1 else float(first[0]), target, T, dt, scene)
    return np.asarray(out, dtype=float).reshape(len(target) + 1, -1)


def _advance(effects, first: dict, twist, T, t, shift, scene) -> dict[str, np.ndarray]:
    """The states along a window from its ``first`` ones, each advanced over the step after it
    toward the step's present twist (a step without an equilibrium keeps its state), and the
    state after the window's last step (``t`` has one more time than ``twist``); (steps + 1,
    terms) per state."""
    dt = np.diff(t)
    return {e.state: _path(e, first[e.state], twist - shift[e.state], T, dt, scene) for e in effects}


def _predict(effects, guess, new, twist, ahead: slice, T, t_next, shift, scene) -> None:
    """Guesses of the states at the steps ``ahead`` of a sweep's window: each relaxed from the
    window's last state toward its last present twist, held (the closed form of a held twist)."""
    finite = np.flatnonzero(np.isfinite(twist))
    if not finite.size:
        return
    last = float(twist[finite[-1]])
    dt = np.diff(t_next[ahead.start : ahead.stop + 1])
    for e in effects:
        k = e.state
        guess[k][ahead] = _path(e, new[k][-1], last - shift[k][ahead], T[ahead], dt, scene)[:-1]


def carry(scene, load: Load, t: np.ndarray, T: np.ndarray, T_eff: np.ndarray, model: Model | None = None) -> dict:
    """The load's response along a run whose effects carry states in time.

    Parameters
    ----------
    scene : Scene
        The muscle.
    load : Load
        What it works against.
    t : array
        Times [s] of the steps.
    T : array
        The fibre's temperature [C] at each step (the relaxation's).
    T_eff : array
        The temperature the rigidities see at each step [C].
    model : Model, optional
        The scene's model, when the caller has it.

    Returns
    -------
    dict
        The load's outputs (strain, force, status, stability, twist) at every step; with state
        effects also ``rest_state`` (each carried state [rad/m] at every step, the value the
        step's equilibrium used) and ``state_sweeps`` (the solves it took).
    """
    model = build_model(scene) if model is None else model
    if not model.state_effects:
        return load.solve(scene, T_eff)
    t, T, T_eff = (np.asarray(v, dtype=float) for v in (t, T, T_eff))
    n = T_eff.size
    t_next = np.append(t, t[-1]) if n else t  # the state after the last step: no time passes
    # A structural temperature follows the fibre's: its whole path first, from equilibrium at the start.
    known = {
        e.state: e.advance_path(float(T[0]), T, T, np.diff(t_next), model.scene)[:-1]
        for e in model.state_effects
        if e.follows == "temperature" and n
    }
    if not model.twist_states:
        out = load.solve(scene, T_eff, rest_state=known)
        out["rest_state"] = known
        out["state_sweeps"] = 1
        return out
    tol = STATE_TOL * twist_scale(model)
    shift = _shifts(model, T_eff)
    effects = [e for e in model.state_effects if e.follows == "twist"]
    sc = model.scene
    # Each state per term of its spectrum (one term: one column), every term from the scene's value.
    guess = {e.state: np.full((n, e.terms(sc)), float(model.rest[e.state])) for e in effects}
    states = {k: v.copy() for k, v in guess.items()}
    pieces: list[dict] = []
    i0, width, sweeps = 0, n, 0
    while i0 < n:
        i1 = min(n, i0 + width)
        win = slice(i0, i1)
        s = {k: v[win].copy() for k, v in guess.items()}
        used = {e.state: e.effective(s[e.state], sc) for e in effects}
        m = load.solve(scene, T_eff[win], rest_state={**used, **{k: v[win] for k, v in known.items()}})
        sweeps += 1
        new = _advance(effects, {k: v[0] for k, v in s.items()}, m["twist"], T[win], t_next[i0 : i1 + 1],
                       {k: v[win] for k, v in shift.items()}, sc)  # fmt: skip
        moved = np.max([np.max(np.abs(new[k][:-1] - s[k]), axis=1) for k in s], axis=0)
        off = np.flatnonzero(~(moved <= tol))
        p = int(off[0]) if off.size else i1 - i0  # steps whose states are their own: at least the first
        pieces.append({k: v[:p] for k, v in m.items()})
        for k in guess:
            states[k][i0 : i0 + p] = s[k][:p]
            guess[k][win] = new[k][:-1]  # the next sweep starts from these
            if i0 + p < n:
                guess[k][i0 + p] = new[k][p]  # exact: from an accepted step
        width = min(n, 2 * width) if p == i1 - i0 else max(MIN_WINDOW, 2 * p)
        ahead = slice(i1, min(n, i0 + p + width))
        if ahead.start < ahead.stop:  # steps not yet solved: held at the last twist (section 16)
            _predict(effects, guess, new, m["twist"], ahead, T, t_next, shift, sc)
        i0 += p
    carried = {e.state: e.effective(states[e.state], sc) for e in effects}
    out = {k: np.concatenate([piece[k] for piece in pieces]) for k in pieces[0]} if pieces else load.solve(scene, T_eff)
    out["rest_state"] = {**carried, **known}
    out["state_sweeps"] = sweeps
    return out
