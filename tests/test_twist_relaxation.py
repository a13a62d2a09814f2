"""The stored twist's relaxation (the specification, section 16): its laws and closed forms,
each against an independent integration of ``d tau_0/dt = (tau - tau_0)/t_r(T)``
(scipy's solve_ivp, tight tolerances) or the law's own definition."""

import math

import numpy as np
import pytest
from conftest import CONFIGS
from scipy.integrate import solve_ivp

import tcpa
from tcpa.effects import twist_relaxation as R

C, C_AM = 1.65e-5, 3.85e-5  # crystalline and amorphous rigidities [N m^2] (Lambda = 0.3 of 5.5e-5)
TAU_P = 120.0  # the helix's torsion [rad/m]
LAW = dict(t_ref=1.0e5, E_a=6.0e4, T_ref=25.0)  # about a day at 25 C, two minutes at 140 C


def free_end_rate(t, y, T_of):
    """The free end's balance at every instant: tau = (C tau_p + C_am tau_0)/(C + C_am)."""
    tau_0 = y[0]
    tau = (C * TAU_P + C_AM * tau_0) / (C + C_AM)
    return [(tau - tau_0) / float(R.relaxation_time(T_of(t), **LAW))]


def test_the_arrhenius_law_is_its_reference_at_t_ref_and_falls_with_temperature():
    assert R.arrhenius(25.0, **LAW) == pytest.approx(LAW["t_ref"], rel=1e-15)
    T = np.linspace(20, 160, 50)
    t = R.arrhenius(T, **LAW)
    assert np.all(np.diff(t) < 0)
    # Its definition, in kelvin: ln t_r is linear in 1/T with slope E_a/R.
    slope = np.polyfit(1 / (T + 273.15), np.log(t), 1)[0]
    assert slope == pytest.approx(LAW["E_a"] / R.R_GAS, rel=1e-10)


def test_wlf_takes_over_above_the_glass_transition_continuously():
    Tg = 60.0
    below = R.relaxation_time(np.array([40.0, 59.999]), T_g=Tg, **LAW)
    np.testing.assert_allclose(below, R.arrhenius(np.array([40.0, 59.999]), **LAW), rtol=1e-15)
    t_g = R.arrhenius(Tg, **LAW)
    at = R.relaxation_time(np.array([Tg - 1e-9, Tg + 1e-9]), T_g=Tg, **LAW)
    np.testing.assert_allclose(at, t_g, rtol=1e-8)
    # WLF's definition: log10(t/t_g) = -17.44 dT / (51.6 + dT).
    T = 90.0
    assert math.log10(float(R.relaxation_time(T, T_g=Tg, **LAW)) / t_g) == pytest.approx(
        -17.44 * 30 / (51.6 + 30), rel=1e-12
    )


def test_the_free_end_decays_exponentially_at_constant_temperature():
    T = 95.0
    t_r = float(R.relaxation_time(T, **LAW))
    m0 = 80.0
    t = np.linspace(0, 5 * t_r, 11)
    sol = solve_ivp(free_end_rate, (0, t[-1]), [TAU_P + m0], t_eval=t, rtol=1e-12, atol=1e-12, args=(lambda s: T,))
    np.testing.assert_allclose(sol.y[0] - TAU_P, R.free_end_decay(m0, t, t_r, C, C_AM), rtol=1e-8, atol=1e-9)
    # The stored twist a free end shows decays with the same time constant (C + C_am)/C t_r.
    tau = (C * TAU_P + C_AM * sol.y[0]) / (C + C_AM)
    np.testing.assert_allclose(tau - TAU_P, C_AM * R.free_end_decay(m0, t, t_r, C, C_AM) / (C + C_AM), rtol=1e-8)


def test_a_held_twist_relaxes_with_t_r_and_the_step_is_exact():
    t_r, tau, tau0 = 40.0, 300.0, 200.0
    sol = solve_ivp(lambda t, y: [(tau - y[0]) / t_r], (0, 100), [tau0], t_eval=[37.0, 100.0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(R.held_relaxation(tau0, tau, np.array([37.0, 100.0]), t_r), sol.y[0], rtol=1e-10)
    # Steps compose: two steps of dt equal one of 2 dt (the exact step of a time stage).
    once = R.relaxed_step(tau0, tau, 2 * 7.5, t_r)
    twice = R.relaxed_step(R.relaxed_step(tau0, tau, 7.5, t_r), tau, 7.5, t_r)
    assert twice == pytest.approx(once, rel=1e-14)


def test_the_limits_are_the_elastic_model_and_the_fully_relaxed_state():
    tau0, tau = np.array([210.0, -35.0]), np.array([160.0, 12.0])
    assert np.array_equal(R.relaxed_step(tau0, tau, 1e6, np.inf), tau0)  # t_r -> infinity: unchanged, exactly
    np.testing.assert_array_equal(R.relaxed_step(tau0, tau, 1e-3, 0.0), tau)  # t_r -> 0: the present twist
    assert np.max(np.abs(R.relaxed_step(tau0, tau, 1.0, 1e15) - tau0)) < 1e-12 * np.max(np.abs(tau0))


@pytest.mark.parametrize("k_free", [True, False])
def test_a_linear_ramp_has_the_closed_form_of_the_arrhenius_integral(k_free):
    T0, T1, rate = 25.0, 140.0, 0.4  # K/s, as the free-end records' cycles
    k = (C + C_AM) / C if k_free else 1.0

    def rate_of(t, y):
        return [-y[0] / (k * float(R.arrhenius(T0 + rate * t, **LAW)))]

    sol = solve_ivp(rate_of, (0, (T1 - T0) / rate), [1.0], rtol=1e-12, atol=1e-14, method="LSODA")
    closed = float(R.ramp_decay(1.0, T0, T1, rate, **LAW, k=k))
    assert 0.01 < closed < 0.99  # a ramp that relaxes part of the mismatch: the test can fail
    assert closed == pytest.approx(sol.y[0, -1], rel=1e-7)


def test_the_anneal_keeps_what_the_held_relaxation_and_the_release_give():
    tau_ins, t_a, T_a = 900.0, 1800.0, 150.0
    t_r = float(R.relaxation_time(T_a, **LAW))
    tau0 = R.held_relaxation(TAU_P, tau_ins, t_a, t_r)  # held at the inserted twist
    released = (C * TAU_P + C_AM * tau0) / (C + C_AM)  # then free, cold: the phases balance
    assert float(R.annealed_twist(tau_ins, TAU_P, t_a, t_r, C, C_AM)) == pytest.approx(released - TAU_P, rel=1e-12)
    # never the whole inserted twist: at most the amorphous share (1 - Lambda) of it
    assert released - TAU_P < (1 - 0.3) * (tau_ins - TAU_P) + 1e-9


# -- the state carried in time at a free end (StraightFiber.relaxing_rotation) ----------------


def _fibre(**over):

    return tcpa.load_scene(CONFIGS / "fiber-free-end.toml", {"model.twist_relaxation": True, **over})


def _rig(scene, T):
    from tcpa.physics.fiber import StraightFiber

    f = StraightFiber(scene)
    from tcpa.effects.assembly import rigidities_at

    rig = rigidities_at(scene, f.effects, np.asarray(T, dtype=float), f.ref)
    return f, float(rig["C"]), float(rig["C_am"])


def test_a_free_end_at_constant_temperature_decays_as_its_closed_form():
    sc = _fibre(**{"material.relaxation_time": 500.0, "material.relaxation_temperature": 90.0})
    f, C, C_am = _rig(sc, 90.0)
    L, t = sc.torsion_test.length, np.linspace(0.0, 3000.0, 601)
    rot, ok = f.relaxing_rotation(L, t, np.full(t.shape, 90.0))
    m = R.free_end_decay(float(f.rest["tau_0"]), t, 500.0, C, C_am)
    assert ok.all() and np.max(np.abs(rot - (C_am * m / (C + C_am) - f.tau_00) * L)) <= 1e-12 * np.ptp(rot)


def test_its_limits_are_the_elastic_model_and_the_fully_relaxed_fibre():
    from tcpa.physics.fiber import StraightFiber

    t = np.linspace(0.0, 2000.0, 401)
    T = 25.0 + 75.0 * np.abs(np.sin(t / 300.0))
    slow = _fibre(**{"material.relaxation_time": 1e300})
    L = slow.torsion_test.length
    elastic, _ = StraightFiber(slow).free_rotation(L, T)
    relaxing, _ = StraightFiber(slow).relaxing_rotation(L, t, T)
    assert np.max(np.abs(relaxing - elastic)) <= 1e-12 * np.max(np.abs(elastic))  # t_r -> inf
    fast = _fibre(**{"material.relaxation_time": 1e-9})
    done, _ = StraightFiber(fast).relaxing_rotation(L, t, T)
    # t_r -> 0: after the first interval the free end rests at tau_p = 0: no stored twist.
    assert done[0] == 0.0 and np.allclose(done[1:], -fast.torsion_test.initial_internal_twist * L, rtol=1e-12)


def test_a_linear_ramp_without_softening_relaxes_by_the_exponential_integral():
    sc = _fibre(**{"material.amorphous_rigidity_slope": 0.0, "material.relaxation_time": 60.0})
    f, C, C_am = _rig(sc, 25.0)
    rate, L = 0.05, sc.torsion_test.length
    t = np.linspace(0.0, 75.0 / rate, 150001)  # 25 -> 100 C; steps of 0.01 s (first order in the step)
    rot, _ = f.relaxing_rotation(L, t, 25.0 + rate * t)
    m_end = (rot[-1] / L + f.tau_00) * (C + C_am) / C_am
    m_0 = float(f.rest["tau_0"])
    closed = R.ramp_decay(m_0, 25.0, 100.0, rate, 60.0, 2.0e5, 100.0, k=(C + C_am) / C)
    assert m_end == pytest.approx(closed, rel=1e-4)
    assert closed < 0.6 * m_0  # the ramp relaxes a good part of it: the test is not trivial


def test_a_relaxing_free_end_with_the_cubic_term_is_refused():
    from tcpa.errors import SceneError
    from tcpa.physics.fiber import StraightFiber

    sc = _fibre(**{"model.torsion": "C", "material.cubic_torsional_rigidity": 1e-8})
    with pytest.raises(SceneError, match="two-phase torsion alone; the scene adds torsion_cubic"):
        StraightFiber(sc).relaxing_rotation(sc.torsion_test.length, np.arange(3.0), np.full(3, 50.0))


# -- a spectrum of two terms (section 16) ---------------------------------------------------------


def test_the_spectrum_step_is_the_matrix_exponential():
    from scipy.linalg import expm

    rng = np.random.default_rng(3)
    a, t_r, dt = rng.uniform(0, 0.99, 500), 10 ** rng.uniform(-1, 5, 500), rng.uniform(0, 5, 500)
    for lam in (0.001, 0.03, 0.5, 1.0):
        E = R.spectrum_matrices(a, t_r, dt, (0.6, 0.4), (1.0, lam))
        A = (a[:, None, None] * np.array([[0.6, 0.4], [0.6, 0.4]])[None] - np.eye(2)[None]) / np.array([1.0, lam])[
            None, :, None
        ]
        np.testing.assert_allclose(E, expm(A * (dt / t_r)[:, None, None]), rtol=0, atol=1e-12)


@pytest.mark.parametrize("w_2,lam", [(0.0, 0.03), (0.4, 1.0)])
def test_a_spectrum_that_is_one_term_is_the_one_term_path(w_2, lam):
    t = np.linspace(0, 3000, 1501)
    T = 25 + 70 * np.minimum(t / 200, 1)
    C, C_am = 1.0e-5, 2.0e-5 * (1 - (T - 25) / 200)
    t_r = R.relaxation_time(T, 800.0, 2e5, 100.0)
    one = R.free_end_path(7.0, t, C, C_am, t_r)
    two = R.free_end_spectrum(7.0, t, C, C_am, t_r, (1 - w_2, w_2), (1.0, lam))
    np.testing.assert_allclose(two, one, rtol=1e-12, atol=1e-12)


def test_two_terms_at_constant_temperature_solve_their_odes():
    """Independent: the two populations' ODEs at a free end, integrated by solve_ivp."""
    C, C_am, t_r, w, lam, m_0 = 1.0e-5, 2.5e-5, 50.0, (0.55, 0.45), (1.0, 0.05), 9.0
    a = C_am / (C + C_am)
    t = np.linspace(0, 400, 81)
    M = R.free_end_spectrum(m_0, t, C, C_am, t_r, w, lam)

    def rhs(_, m):
        total = w[0] * m[0] + w[1] * m[1]
        return [(a * total - m[0]) / (lam[0] * t_r), (a * total - m[1]) / (lam[1] * t_r)]

    ode = solve_ivp(rhs, (0, 400), [m_0, m_0], t_eval=t, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(M, w[0] * ode.y[0] + w[1] * ode.y[1], rtol=1e-8, atol=1e-10)
    assert M[-1] < 0.2 * m_0  # both terms relaxed far


def test_a_held_twist_relaxes_each_term_on_its_own():
    I = 0.7  # integral of dt/t_r over the anneal
    assert R.relaxed_fraction(I, (0.6, 0.4), (1.0, 0.1)) == pytest.approx(
        0.6 * (1 - math.exp(-I)) + 0.4 * (1 - math.exp(-I / 0.1)), rel=1e-14
    )
    assert R.relaxed_fraction(I) == pytest.approx(1 - math.exp(-I), rel=1e-14)


def test_the_steps_products_are_the_loops():
    """The recursive doubling of tcpa.effects.twist_relaxation.step_products against the plain
    loop of 2x2 products (an independent computation), on random contraction steps."""
    rng = np.random.default_rng(5)
    for n in (1, 2, 3, 7, 64, 1000, 3861):
        a, t_r, dt = rng.uniform(0, 0.99, n), 10 ** rng.uniform(-1, 5, n), rng.uniform(0, 5, n)
        E = R.spectrum_matrices(a, t_r, dt, (0.6, 0.4), (1.0, 0.03))
        P, want = np.eye(2), np.empty((n, 2, 2))
        for k in range(n):
            P = E[k] @ P
            want[k] = P
        got = np.stack([np.stack(R.step_products(E)[:2], -1), np.stack(R.step_products(E)[2:], -1)], -2)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
