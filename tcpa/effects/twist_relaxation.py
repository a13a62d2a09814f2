"""The stored twist that relaxes (the specification, section 16): the laws of the relaxation
time and the reference equations the relaxation effect is held to.

The amorphous rest twist ``tau_0`` relaxes toward the present twist ``tau``,
``d tau_0/dt = (tau - tau_0) / t_r(T)``, with ``t_r`` an Arrhenius law below the glass
transition and WLF above it (continuous at ``T_g``), or one Arrhenius law. Here: the laws, the
exact step of a time stage (``t_r`` constant over a step), and the closed forms of section 16
(free end and held twist at constant temperature, a linear ramp, the recipe's anneal). Every
function takes numbers or arrays that broadcast.
"""

from __future__ import annotations

import math

import numpy as np

from tcpa.effects.base import StateEffect, scene_field

#: The gas constant [J/(mol K)].
R_GAS = 8.314462618
#: Kelvin of 0 C.
KELVIN = 273.15

__all__ = [
    "KELVIN",
    "R_GAS",
    "TwistRelaxation",
    "annealed_twist",
    "free_end_path",
    "arrhenius",
    "free_end_decay",
    "free_end_spectrum",
    "law_spectrum",
    "relaxed_fraction",
    "spectrum_matrices",
    "step_products",
    "held_relaxation",
    "ramp_decay",
    "relaxation_time",
    "relaxed_step",
    "wlf",
]


def arrhenius(T, t_ref, E_a, T_ref):
    """``t_r(T) = t_ref exp[(E_a/R)(1/T_K - 1/T_ref,K)]`` [s]: temperatures in C, ``E_a`` in J/mol."""
    T_K = np.asarray(T, dtype=float) + KELVIN
    return t_ref * np.exp(E_a / R_GAS * (1.0 / T_K - 1.0 / (T_ref + KELVIN)))


def wlf(T, t_g, c_1, c_2, T_g):
    """``log10(t_r(T)/t_g) = -c_1 (T - T_g)/(c_2 + T - T_g)`` [s] (``c_2`` in K)."""
    dT = np.asarray(T, dtype=float) - T_g
    return t_g * 10.0 ** (-c_1 * dT / (c_2 + dT))


def relaxation_time(T, t_ref, E_a, T_ref, T_g=None, c_1=17.44, c_2=51.6):
    """The relaxation time [s] at ``T`` [C]: Arrhenius, or (``T_g`` given) Arrhenius below
    ``T_g`` and WLF above it from the Arrhenius value at ``T_g`` (continuous there). The WLF
    constants default to the "universal" ones (Williams, Landel and Ferry 1955)."""
    t_a = arrhenius(T, t_ref, E_a, T_ref)
    if T_g is None:
        return t_a
    T = np.asarray(T, dtype=float)
    above = wlf(np.maximum(T, T_g), arrhenius(T_g, t_ref, E_a, T_ref), c_1, c_2, T_g)
    return np.where(T > T_g, above, t_a)


def relaxed_step(tau_0, tau, dt, t_r):
    """``tau_0`` after ``dt`` [s] held at the twist ``tau`` with a constant ``t_r`` [s], exactly:
    ``tau + (tau_0 - tau) exp(-dt/t_r)`` (``t_r = inf``: unchanged; ``t_r = 0``: ``tau``)."""
    tau_0, tau, t_r = (np.asarray(v, dtype=float) for v in (tau_0, tau, t_r))
    with np.errstate(divide="ignore"):
        keep = np.where(t_r > 0, np.exp(-np.asarray(dt, dtype=float) / np.where(t_r > 0, t_r, 1.0)), 0.0)
    return np.where(np.isinf(t_r), tau_0, tau + (tau_0 - tau) * keep)


def free_end_decay(m_0, t, t_r, C, C_am):
    """The mismatch ``m = tau_0 - tau_p`` of a free end after ``t`` [s] at constant
    temperature: ``m_0 exp(-t/t_e)``, ``t_e = t_r (C + C_am)/C`` (its stored twist
    ``tau - tau_p = C_am m/(C + C_am)`` decays alike)."""
    return m_0 * np.exp(-np.asarray(t, dtype=float) * C / (np.asarray(t_r, dtype=float) * (C + C_am)))


def held_relaxation(tau_0, tau, t, t_r):
    """``tau_0`` after ``t`` [s] clamped at ``tau`` at constant temperature (section 16)."""
    return relaxed_step(tau_0, tau, t, t_r)


def _arrhenius_integral(T_K, a):
    """``integral dT exp(-a/T) = T exp(-a/T) - a E_1(a/T)`` (kelvin)."""
    from scipy.special import exp1

    return T_K * np.exp(-a / T_K) - a * exp1(a / T_K)


def ramp_decay(m_0, T_0, T_1, rate, t_ref, E_a, T_ref, k: float = 1.0):
    """The mismatch after a linear ramp from ``T_0`` to ``T_1`` [C] at ``rate`` [K/s] with one
    Arrhenius law and constant rigidities: ``m_0 exp(-I e^{a/T_ref,K}/(rate k t_ref))``,
    ``a = E_a/R``, ``I`` the Arrhenius integral between the two temperatures; ``k`` is
    ``(C + C_am)/C`` for a free end, 1 for a held twist (section 16)."""
    a = E_a / R_GAS
    I = _arrhenius_integral(np.asarray(T_1, dtype=float) + KELVIN, a) - _arrhenius_integral(
        np.asarray(T_0, dtype=float) + KELVIN, a
    )
    return m_0 * np.exp(-I * np.exp(a / (T_ref + KELVIN)) / (rate * k * t_ref))


def annealed_twist(tau_ins, tau_p, t_a, t_r_anneal, C, C_am):
    """The stored twist ``tau_00`` a recipe's anneal leaves: twisted to ``tau_ins`` from rest at
    ``tau_p``, held there ``t_a`` [s] at the anneal's relaxation time ``t_r_anneal`` [s], then
    cooled and released (``C``, ``C_am`` at the release temperature):
    ``(1 - exp(-t_a/t_r)) C_am (tau_ins - tau_p)/(C + C_am)``."""
    relaxed = 1.0 - np.exp(-np.asarray(t_a, dtype=float) / np.asarray(t_r_anneal, dtype=float))
    return relaxed * C_am * (np.asarray(tau_ins, dtype=float) - tau_p) / (C + C_am)


def free_end_path(m_0, time, C, C_am, t_r):
    """The mismatch ``m = tau_0 - tau_p`` of a free end carried along a record in time: at each
    sample the two-phase balance (no cubic term, no coupling), then ``m`` advanced over each
    interval at the interval's start values of ``C_am`` and ``t_r`` (arrays over the samples),
    exactly for those constants, ``m <- m exp(-dt C/((C + C_am) t_r))`` (section 16; the
    free-end closed form step by step, so a constant temperature is the closed form itself).
    ``t_r = inf`` keeps ``m``."""
    time = np.asarray(time, dtype=float)
    C_am = np.broadcast_to(np.asarray(C_am, dtype=float), time.shape)
    t_r = np.broadcast_to(np.asarray(t_r, dtype=float), time.shape)
    dt = np.diff(time)
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.where(np.isinf(t_r[:-1]), 0.0, C / ((C + C_am[:-1]) * t_r[:-1]))
    return m_0 * np.exp(-np.concatenate([[0.0], np.cumsum(rate * dt)]))


def spectrum_matrices(a, t_r, dt, weights, ratios) -> np.ndarray:
    """The exact steps ``exp(A dt/t_r)`` of the spectrum's mismatches at a free end (section 16,
    "a spectrum of two terms"), ``A = Lambda^-1 (a 1 w^T - I)``, one per interval: ``a`` =
    ``C_am/(C + C_am)``, ``t_r`` [s] and ``dt`` [s] arrays over the intervals (``t_r = inf``: the
    identity); ``weights`` and ``ratios`` the terms' ``w_k`` and ``lambda_k``. Returns
    ``(n, K, K)``."""
    from scipy.linalg import expm

    w = np.asarray(weights, dtype=float)
    lam = np.asarray(ratios, dtype=float)
    a, t_r, dt = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, t_r, dt)))
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.where(np.isinf(t_r), 0.0, dt / t_r)
    A = (a[:, None, None] * np.ones((1, w.size, 1)) * w[None, None, :] - np.eye(w.size)[None]) / lam[None, :, None]
    M = A * rate[:, None, None]
    if w.size != 2:
        return expm(M)
    # Two terms: the exponential from the real eigenvalues mu_1,2 = s +- q (A is similar to a
    # symmetric matrix), [e^mu1 (M - mu2 I) - e^mu2 (M - mu1 I)] / (mu1 - mu2), and its limit
    # e^s (I + M - s I) where the two meet.
    s_ = 0.5 * (M[:, 0, 0] + M[:, 1, 1])
    q = np.sqrt(np.maximum(0.25 * (M[:, 0, 0] - M[:, 1, 1]) ** 2 + M[:, 0, 1] * M[:, 1, 0], 0.0))
    mu1, mu2 = s_ + q, s_ - q
    eye = np.eye(2)[None]
    close = q <= 1e-9 * np.maximum(np.abs(s_), 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        split = (np.exp(mu1)[:, None, None] * (M - mu2[:, None, None] * eye)
                 - np.exp(mu2)[:, None, None] * (M - mu1[:, None, None] * eye)) / (2.0 * q)[:, None, None]  # fmt: skip
    met = np.exp(s_)[:, None, None] * (eye + M - s_[:, None, None] * eye)
    return np.where(close[:, None, None], met, split)


def step_products(E: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every product of a sequence of 2x2 steps ``E`` (n, 2, 2) up to each step, ``P_k = E_k
    E_(k-1) ⋯ E_0``, as its four entries (each (n,)): by recursive doubling (``P_k <- P_k P_(k-s)`` for
    ``s = 1, 2, 4, ...``), log2(n) array operations instead of n products in a loop. The
    products associate differently from the loop's, within a few ulps times log2(n) of it."""
    a, b, c, d = (np.array(E[:, i, j]) for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)))
    s = 1
    while s < a.size:
        a0, b0, c0, d0 = a[:-s], b[:-s], c[:-s], d[:-s]
        a1, b1, c1, d1 = a[s:], b[s:], c[s:], d[s:]
        a[s:], b[s:], c[s:], d[s:] = (a1 * a0 + b1 * c0, a1 * b0 + b1 * d0, c1 * a0 + d1 * c0, c1 * b0 + d1 * d0)
        s *= 2
    return a, b, c, d


def free_end_spectrum(m_0, time, C, C_am, t_r, weights, ratios) -> np.ndarray:
    """The mismatch ``M = sum_k w_k m_k`` of a free end carried along a record with a spectrum
    of relaxation times (``lambda_k t_r``; section 16): every term from ``m_0``, each interval
    stepped exactly at its start values of ``C_am`` and ``t_r`` (:func:`spectrum_matrices`)."""
    time = np.asarray(time, dtype=float)
    C_am = np.broadcast_to(np.asarray(C_am, dtype=float), time.shape)
    t_r = np.broadcast_to(np.asarray(t_r, dtype=float), time.shape)
    w = np.asarray(weights, dtype=float)
    E = spectrum_matrices(C_am[:-1] / (C + C_am[:-1]), t_r[:-1], np.diff(time), w, ratios)
    m = np.full(w.size, float(m_0))
    out = np.empty(time.size)
    out[0] = w @ m
    if w.size == 2:  # two terms: every sample's product of the steps before it, at once
        p11, p12, p21, p22 = step_products(E)
        out[1:] = float(m_0) * (w[0] * (p11 + p12) + w[1] * (p21 + p22))
        return out
    for k in range(E.shape[0]):
        m = E[k] @ m
        out[k + 1] = w @ m
    return out


#: The fields of the spectrum's second term (section 16): its weight and its time ratio.
SPECTRUM = ("material.relaxation_weight_2", "material.relaxation_ratio_2")


def law_spectrum(law: dict) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The terms' weights and time ratios of a relaxation law given as scene values (one term
    when ``material.relaxation_weight_2`` is absent or 0)."""
    w_2 = float(law.get(SPECTRUM[0]) or 0.0)
    if w_2 == 0:
        return (1.0,), (1.0,)
    return (1.0 - w_2, w_2), (1.0, float(law.get(SPECTRUM[1], 0.1)))


def relaxed_fraction(integral, weights=(1.0,), ratios=(1.0,)) -> float:
    """The fraction of a held twist's mismatch a spectrum relaxes over a history whose
    ``integral dt/t_r`` is ``integral``: ``sum_k w_k (1 - exp(-integral/lambda_k))``
    (section 16, each term on its own at a held twist)."""
    return float(sum(-w * math.expm1(-float(integral) / lam) for w, lam in zip(weights, ratios, strict=True)))


class TwistRelaxation(StateEffect):
    """The amorphous rest twist relaxes toward the present twist (section 16)."""

    name = "twist_relaxation"
    order = 160
    specification = "section 16 (the stored twist relaxes)"
    state = "tau_0"
    fields = (
        scene_field(
            "model.twist_relaxation",
            bool,
            False,
            "",
            "the amorphous rest twist relaxes toward the present twist in time (the specification, "
            "section 16); off: the elastic model",
        ),
        scene_field(
            "material.relaxation_time",
            float,
            1000.0,
            "s",
            "relaxation time t_r of the amorphous rest twist at material.relaxation_temperature "
            "(model.twist_relaxation)",
            gt=0,
        ),
        scene_field(
            "material.relaxation_temperature",
            float,
            100.0,
            "C",
            "temperature at which material.relaxation_time is given",
        ),
        scene_field(
            "material.relaxation_energy",
            float,
            2.0e5,
            "J/mol",
            "activation energy E_a of the relaxation time's Arrhenius law",
            gt=0,
        ),
        scene_field(
            "material.relaxation_glass_temperature",
            float | None,
            None,
            "C",
            "above it the relaxation time follows WLF (the universal constants 17.44 and 51.6 K) from "
            "the Arrhenius value there; none: one Arrhenius law",
        ),
        scene_field(
            "material.relaxation_weight_2",
            float,
            0.0,
            "-",
            "weight w_2 of the second term of the relaxation's spectrum (the amorphous share it holds); 0: one term",
            ge=0,
            lt=1,
        ),
        scene_field(
            "material.relaxation_ratio_2",
            float,
            0.1,
            "-",
            "the second term's relaxation time over the first's, lambda_2 (material.relaxation_weight_2 > 0)",
            gt=0,
        ),
    )

    def enabled(self, scene) -> bool:
        return bool(scene.model.twist_relaxation) and scene.model.torsion in ("B", "C")

    def spectrum(self, scene) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """The terms' weights ``w_k`` and time ratios ``lambda_k`` (one term: ``(1,), (1,)``)."""
        m = scene.material
        return law_spectrum({SPECTRUM[0]: m.relaxation_weight_2, SPECTRUM[1]: m.relaxation_ratio_2})

    def time_at(self, scene, temperature):
        """``t_r`` [s] at ``temperature`` [C]: Arrhenius, and WLF above
        ``material.relaxation_glass_temperature`` when it is given."""
        m = scene.material
        return relaxation_time(temperature, m.relaxation_time, m.relaxation_energy, m.relaxation_temperature,
                               m.relaxation_glass_temperature)  # fmt: skip

    def advance(self, value, target, temperature, dt, scene):
        return relaxed_step(value, target, dt, self.time_at(scene, temperature))

    def terms(self, scene) -> int:
        return len(self.spectrum(scene)[0])

    def effective(self, values, scene):
        # The populations' couple is one phase's at the weighted rest twist (section 16).
        return np.asarray(values) @ np.asarray(self.spectrum(scene)[0])

    def advance_path(self, first, target, temperature, dt, scene):
        # Each term's exact step at a constant t_r, s <- e s + (1 - e) tau, e = exp(-dt/(lambda t_r)).
        weights, ratios = self.spectrum(scene)
        t_r = np.broadcast_to(self.time_at(scene, temperature), np.shape(target))
        first = np.broadcast_to(np.asarray(first, dtype=float), (len(ratios),))
        finite = np.isfinite(target)
        tau = np.where(finite, target, 0.0).tolist()
        dt = np.asarray(dt, dtype=float)
        cols = []
        for lam, s0 in zip(ratios, first.tolist(), strict=True):
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                keep = np.where(np.isinf(t_r) | (dt == 0), 1.0, np.exp(-dt / (lam * t_r)))
            keep = np.where(finite, keep, 1.0).tolist()
            out = [s0]
            for e, x in zip(keep, tau, strict=True):
                out.append(e * out[-1] + (1.0 - e) * x)
            cols.append(out)
        return np.asarray(cols[0]) if len(cols) == 1 else np.asarray(cols).T
