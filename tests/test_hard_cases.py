"""Hard cases: the solver and the stages driven into the corners. Each returns a finite
answer or a per-point status that names the problem, with bounded work: never a crash, a hang
or a silent NaN."""

import math

import numpy as np
import pytest
from conftest import CONFIGS
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import tcpa
from tcpa import Status

MAX_WORK = 50 + 40 * 16  # Newton iterations + the continuation fallback's budget, per point


def assert_sane(r, tol=tcpa.DEFAULT_TOL):
    """Converged points are finite and below tolerance; failed points say why and carry NaN."""
    ok = r.converged
    assert set(np.unique(r.status)) <= {int(s) for s in Status}
    assert np.all(ok == np.isin(r.status, [Status.CONVERGED, Status.FOLD]))
    # Computed quantities: finite where converged, NaN where not (an imposed load is an input).
    computed = [r.alpha, r.l, r.tau_i, r.min_eigenvalue, r.strain, r.force, r.torque]
    for a in computed:
        assert not np.any(np.isnan(a[ok]))
    for a in computed[:4]:
        assert np.all(np.isnan(a[~ok]))
    assert np.all(r.residual[ok] < tol)
    assert np.all((r.alpha[ok] > 0) & (r.alpha[ok] < math.pi / 2) & (r.l[ok] > 0))
    assert np.all(r.iterations <= MAX_WORK)


@pytest.fixture
def dma():
    return tcpa.load_scene(CONFIGS / "dma.toml")


def test_helix_closing_and_straightening(dma):
    # Closing: a nearly flat coil (alpha_0 = 1e-3 rad) pushed further shut by compression.
    flat = dma.with_values({"geometry.helix_angle": 1e-3})
    r = tcpa.equilibrium(flat, 25.0, force=-np.geomspace(1e-6, 10.0, 15))
    assert_sane(r)
    assert (r.status == Status.INADMISSIBLE).any()  # the helix closes: said so
    # Straightening: tension up to 100 N on the clamped DMA muscle; and a nearly straight coil.
    r = tcpa.equilibrium(dma, np.array([[25.0], [62.0]]), force=np.geomspace(1e-3, 100.0, 30))
    assert_sane(r)
    steep = dma.with_values({"geometry.helix_angle": math.pi / 2 - 1e-3})
    assert_sane(tcpa.equilibrium(steep, 25.0, force=np.linspace(0, 5, 11)))


def test_amorphous_rigidity_near_zero(dma):
    # C_am(T) = 0.7 * 5.5e-5 - 7e-7 (T - 25) vanishes at 80 C; go to within 0.01 C of it.
    sc = dma.with_values({"temperatures.actuation": 79.99})
    r = tcpa.equilibrium(sc, np.array([62.0, 75.0, 79.0, 79.9, 79.99]), force=0.5)
    assert_sane(r)
    assert r.converged[:3].all()
    with pytest.raises(tcpa.SceneError, match="amorphous rigidity"):
        dma.with_values({"temperatures.actuation": 80.01})


def test_free_end_without_coupling_under_tension_says_no_helix(dma):
    sc = dma.with_values({"boundary.torsion": "free", "coupling.B_C1": 0.0})
    r = tcpa.equilibrium(sc, 25.0, force=np.geomspace(1e-9, 100, 12))
    assert_sane(r)
    assert np.all(r.status == Status.NO_HELICAL_EQUILIBRIUM)


@pytest.mark.parametrize("torsion", ["free", "clamped"])
def test_coupling_from_tiny_to_the_positive_definite_limit(dma, torsion):
    limit = math.sqrt(dma.material.bending_rigidity * dma.material.torsional_rigidity)
    for bc1 in (1e-12, -1e-12, 1e-6, 0.5 * limit, (1 - 1e-6) * limit, -(1 - 1e-9) * limit):
        sc = dma.with_values({"boundary.torsion": torsion, "coupling.B_C1": bc1})
        r = tcpa.equilibrium(sc, np.array([[25.0], [62.0]]), force=np.geomspace(1e-9, 10, 12))
        assert_sane(r)
        assert r.converged[0, 0]  # the unloaded rest is always found


def test_loads_over_eleven_decades_and_zero_twist(dma):
    for tw in (0.0, 50.0):
        sc = dma.with_values({"geometry.initial_internal_twist": tw})
        r = tcpa.equilibrium(sc, np.array([[25.0], [62.0]]), force=np.geomspace(1e-9, 100.0, 45), path_axis=1)
        assert_sane(r)
        assert r.converged[:, :30].all()
    # tau_00 = 0 in case A: nothing drives contraction; heating never shortens.
    a = dma.with_values({"geometry.initial_internal_twist": 0.0, "model.torsion": "A"})
    r = tcpa.equilibrium(a, np.array([25.0, 62.0]), force=0.5)
    assert r.strain[1] >= r.strain[0]


@pytest.mark.parametrize("d_mm", [0.1, 0.3, 1.0, 3.0])
def test_thin_and_thick_fibres(dma, d_mm):
    s = d_mm  # geometry scales with d, rigidities with d^4, twists with 1/d
    sc = dma.with_values(
        {
            "material.fiber_diameter": 1e-3 * s,
            "material.bending_rigidity": 2.42e-4 * s**4,
            "material.torsional_rigidity": 5.5e-5 * s**4,
            "material.cubic_torsional_rigidity": 1.65e-7 * s**5,
            "material.bending_rigidity_slope": -3.1e-7 * s**4,
            "material.amorphous_rigidity_slope": -7e-7 * s**4,
            "material.cubic_rigidity_slope": -2.1e-9 * s**5,
            "geometry.fiber_length_per_coil": 1.4e-3 * s,
            "geometry.initial_internal_twist": 50.0 / s,
            "coupling.B_C1": 1e-5 * s**4,
        }
    )
    F = np.linspace(0, 2, 11) * s**2  # the same stress
    r = tcpa.equilibrium(sc, np.array([[25.0], [62.0]]), force=F)
    assert_sane(r)
    assert r.converged.all()
    ref = tcpa.equilibrium(dma, np.array([[25.0], [62.0]]), force=np.linspace(0, 2, 11))
    np.testing.assert_allclose(r.strain, ref.strain, rtol=1e-7, atol=1e-9)  # geometric similarity


def test_a_path_through_a_fold_is_reported(dma):
    # Second-order coupling with these constants folds back near 0.4 N (a limit load).
    sc = dma.with_values(
        {
            "model.coupling": 2,
            "geometry.initial_internal_twist": 94.28,
            "coupling.B_C1": -5.241e-4,
            "coupling.B_C2": -1.355e-7,
            "coupling.tau_i2": -499.7,
        }
    )
    F = np.linspace(0, 2, 41)
    r = tcpa.equilibrium(sc, 25.0, force=F, path_axis=0)
    assert_sane(r)
    first_bad = int(np.argmax(~r.converged))
    assert 0 < first_bad < F.size
    assert r.status[first_bad] == Status.LIMIT_POINT
    # Nothing past the fold is passed off as the same branch.
    assert np.all(np.isin(r.status[first_bad:], [Status.LIMIT_POINT, Status.FOLD]))


@pytest.mark.parametrize("reading", [1e-10, 0.1])
def test_a_path_that_toggles_between_two_readings_is_no_fold(dma, reading):
    """A recorded temperature that toggles between two readings (a sensor's last digit, or the
    rounding of a held state) makes the path's last three inputs hold two equal values: there is
    no quadratic predictor through them, and the path must take the secant, not a NaN start that
    it would report as a limit point and folds (status 6, then 5)."""
    T = 60.0 + reading * np.array([1, 1, 1, -1, -1, 1, 1, -1, 1, -1, 1, 1, -1, -1, -1, 1, -1, 1, 1, 1], float)
    F = np.full(T.size, 0.5)
    r = tcpa.equilibrium(dma, T, force=F, path_axis=0, fallback=False)
    assert_sane(r)
    assert np.all(r.status == Status.CONVERGED)
    alone = tcpa.equilibrium(dma, T, force=F)  # every point from the as-made rest
    np.testing.assert_allclose(r.strain, alone.strain, rtol=1e-8)  # both to the solver's tolerance


def test_a_path_that_turns_back_with_even_steps_is_no_fold(dma):
    """Heated then cooled by equal steps: the point after the turn has the last three inputs
    T_k, T_k + d, T_k, and takes the secant (it had a NaN start: a limit point, then folds)."""
    T = np.concatenate([np.linspace(25, 55, 16), np.linspace(55, 25, 16)[1:]])
    r = tcpa.equilibrium(dma, T, force=np.full(T.size, 0.5), path_axis=0, fallback=False)
    assert_sane(r)
    assert np.all(r.status == Status.CONVERGED)
    np.testing.assert_allclose(r.strain[16:], r.strain[14::-1], rtol=1e-8)  # the same states back


def test_nonfinite_and_wrongly_signed_inputs(dma):
    r = tcpa.equilibrium(dma, np.array([25.0, np.nan, 25.0, np.inf]), force=np.array([0.1, 0.1, np.nan, 0.1]))
    assert_sane(r)
    assert list(r.status) == [Status.CONVERGED, Status.NONFINITE_INPUT, Status.NONFINITE_INPUT, Status.NONFINITE_INPUT]
    disp = dma.with_values({"boundary.axial": "displacement"})
    r = tcpa.equilibrium(disp, 25.0, strain=np.array([0.1, -1.5, 5.0]))
    assert_sane(r)
    assert list(r.status[1:]) == [Status.INADMISSIBLE, Status.INADMISSIBLE]
    for field, value in (
        ("material.density", -1.0),
        ("material.fiber_diameter", -1e-3),
        ("geometry.fiber_length", 0.0),
        ("material.crystallinity", 1.2),
        ("material.bending_rigidity", float("inf")),
    ):
        with pytest.raises(tcpa.SceneError, match=field.split(".")[1]):
            dma.with_values({field: value})


def _in_mm(sc):
    """The same scene in millimetres (N, mm): lengths x1e3, rigidities x1e6 (N mm^2), cubic x1e9."""
    m, g, c = sc.material, sc.geometry, sc.coupling
    return sc.with_values(
        {
            "material.fiber_diameter": m.fiber_diameter * 1e3,
            "material.bending_rigidity": m.bending_rigidity * 1e6,
            "material.torsional_rigidity": m.torsional_rigidity * 1e6,
            "material.cubic_torsional_rigidity": m.cubic_torsional_rigidity * 1e9,
            "material.bending_rigidity_slope": m.bending_rigidity_slope * 1e6,
            "material.amorphous_rigidity_slope": m.amorphous_rigidity_slope * 1e6,
            "material.cubic_rigidity_slope": m.cubic_rigidity_slope * 1e9,
            "geometry.fiber_length_per_coil": g.fiber_length_per_coil * 1e3,
            "geometry.fiber_length": g.fiber_length * 1e3,
            "geometry.initial_internal_twist": g.initial_internal_twist * 1e-3,
            "coupling.B_C1": c.B_C1 * 1e6,
            "coupling.B_C2": c.B_C2 * 1e9,
            "coupling.tau_i2": c.tau_i2 * 1e-3,
            "boundary.torque": sc.boundary.torque * 1e3,
            "material.density": m.density * 1e-9,
        }
    )


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    torsion=st.sampled_from("ABC"),
    coupling=st.sampled_from([1, 2]),
    bc=st.sampled_from(["free", "clamped"]),
    axial=st.sampled_from(["force", "displacement"]),
    frame=st.sampled_from(["normal", "material"]),
    tau00=st.floats(0.0, 150.0),
    alpha0=st.floats(0.15, 0.6),
    T=st.floats(25.0, 62.0),
    load=st.floats(0.0, 1.0),
)
def test_generated_scenes_are_sane_and_unit_free(torsion, coupling, bc, axial, frame, tau00, alpha0, T, load):
    dma = tcpa.load_scene(CONFIGS / "dma.toml")
    sc = dma.with_values(
        {
            "model.torsion": torsion,
            "model.coupling": coupling,
            "boundary.torsion": bc,
            "boundary.axial": axial,
            "model.bending_frame": frame,
            "geometry.initial_internal_twist": tau00,
            "geometry.helix_angle": alpha0,
            "coupling.B_C1": 2e-4 if bc == "free" else 1e-5,
            "coupling.B_C2": 1e-8,
            "coupling.tau_i2": 10.0,
        }
    )
    kw = {"force": load} if axial == "force" else {"strain": 0.3 * load}
    r = tcpa.equilibrium(sc, T, **kw)
    assert_sane(r)
    mm = tcpa.equilibrium(_in_mm(sc), T, **kw)
    assert mm.status == r.status
    if r.converged:
        assert mm.alpha == pytest.approx(float(r.alpha), abs=1e-9)
        assert mm.l == pytest.approx(float(r.l) * 1e3, rel=1e-8)
        assert mm.strain == pytest.approx(float(r.strain), abs=1e-9)
        assert mm.force == pytest.approx(float(r.force), rel=1e-7, abs=1e-9)
        assert mm.torque == pytest.approx(float(r.torque) * 1e3, rel=1e-6, abs=1e-9)
        assert mm.stable == r.stable


def test_stages_survive_hard_scenes(tmp_path, dma):
    # A sweep over geometries that include closing and straight coils records every geometry.
    r = tcpa.sweep(
        dma, None, spring_index=(0.2, 30.0, 6), pitch_ratio=(0.05, 20.0, 5), twist=(0.0, 400.0, 4), loads=10
    ).saved(tmp_path / "sw.h5")
    import h5py

    with h5py.File(r.path) as f:
        for g in ("si_twist", "pitch_si"):
            w, s = f[f"{g}/max_work"][()], f[f"{g}/status"][()]
            assert np.all(np.isfinite(w) == (s == Status.CONVERGED))


def test_a_helix_near_pi_over_2_is_judged_on_its_own_terms():
    """A generated scene (tcpa fuzz, seed 1, case 2191) whose equilibrium lies 2e-4 rad from a
    straight rod under a large load: there the force equation's load term is R l cos(alpha), and
    a scale of |R| l would be 1/cos(alpha) too lenient. Judged on the equation's own terms, the
    returned helix satisfies the reference equations to the solver's tolerance."""
    from tcpa.io.paths import bundled_scene
    from tcpa.testing.reference import balance_residual
    from tcpa.testing.scenegen import RngDraw, generate

    case = generate(RngDraw(np.random.default_rng([1, 2191])))
    sc = tcpa.load_scene(bundled_scene("dma.toml"), case.overrides)
    m = tcpa.build_model(sc)
    kw = dict(force=case.load) if sc.boundary.axial == "force" else dict(strain=case.load)
    r = tcpa.equilibrium(
        m, case.temperature, torque=case.torque, end_rotation=case.end_rotation, path_axis=case.path_axis, **kw
    )
    a, l, ti = (float(np.ravel(v)[0]) for v in (r.alpha, r.l, r.tau_i))
    F, K, T = (float(np.ravel(np.broadcast_to(v, r.status.shape))[0]) for v in (r.force, r.torque, r.temperature))
    assert np.ravel(r.status)[0] == Status.CONVERGED and math.pi / 2 - a < 1e-3
    res = balance_residual(m, T, a, l, ti, force=F, torque=K)
    assert res <= r.tol and float(np.ravel(r.residual)[0]) == pytest.approx(res, rel=1e-3, abs=1e-13)
