"""An independent check of the uniform-helix readings with a Cosserat-rod engine (PyElastica).

Optional: ``pip install tcpa[cosserat]``. A discretised rod whose stress-free shape is the
scene's as-made helix (single phase, case A0; rest curvature and twist taken from the helix
itself, so the rest state is stress-free) is held at one end, pulled axially at the other
(both ends clamped against rotation, the pulled end free to move along the axis only), and
relaxed with linear damping to static equilibrium. The strain of the middle coils and of the
whole rod are compared with the two uniform-helix readings of the specification, section 12:
``bending_frame = "normal"`` (the paper's) and ``"material"`` (internal twist locked).

Convergence is checked in elements per coil and in the stretch/shear stiffness factor (the rod
must approach the inextensible, unshearable limit the uniform helix assumes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tcpa.scene import scene_from_toml


@dataclass
class CosseratRun:
    force_N: float
    elements_per_coil: int
    shear_factor: float
    coils: int
    strain_middle: float
    strain_whole: float
    final_time_s: float
    steps: int
    residual_velocity: float


def _helix(n_coils: int, epc: int, alpha0: float, l0: float):
    """Nodes (3, n+1) and Frenet directors (3, 3, n) of the helix (internal twist zero)."""
    n = n_coils * epc
    a, b = l0 * math.cos(alpha0), l0 * math.sin(alpha0)
    th_nodes = np.linspace(0.0, 2 * math.pi * n_coils, n + 1)
    pos = np.stack([a * np.cos(th_nodes), a * np.sin(th_nodes), b * th_nodes])
    th = 0.5 * (th_nodes[1:] + th_nodes[:-1])
    # Tangent of each element along its chord (what the rod computes from the nodes); the
    # normal points to the axis (the principal normal), made orthogonal to the chord.
    t = np.diff(pos, axis=1)
    t /= np.linalg.norm(t, axis=0)
    nrm = np.stack([-np.cos(th), -np.sin(th), np.zeros_like(th)])
    nrm -= np.sum(nrm * t, axis=0) * t
    nrm /= np.linalg.norm(nrm, axis=0)
    bn = np.cross(t.T, nrm.T).T
    # PyElastica's directors: rows d1, d2, d3 (d3 the tangent) per element.
    D = np.empty((3, 3, n))
    D[0], D[1], D[2] = nrm, bn, t
    return pos, D


def run_cosserat(
    scene,
    force_N: float,
    *,
    coils: int = 10,
    elements_per_coil: int = 16,
    shear_factor: float = 1.0,
    final_time: float = 0.03,
    damping: float = 3000.0,
    dt: float | None = None,
    cfl: float = 0.3,
    middle: tuple[int, int] | None = None,
) -> CosseratRun:
    """Relax the clamped helix under ``force_N`` and return the strains (middle coils, whole)."""
    import elastica as ea

    alpha0, l0 = scene.rest_helix()
    m = scene.material
    r = m.fiber_diameter / 2
    E = m.bending_rigidity / (math.pi * r**4 / 4)
    G = m.torsional_rigidity / (math.pi * r**4 / 2)
    n = coils * elements_per_coil
    pos, D = _helix(coils, elements_per_coil, alpha0, l0)
    length = float(np.sum(np.linalg.norm(np.diff(pos, axis=1), axis=0)))
    dl = length / n
    if dt is None:
        c = math.sqrt(E * shear_factor / m.density)
        dt = cfl * dl / c

    class Sim(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
        pass

    sim = Sim()
    rod = ea.CosseratRod.straight_rod(
        n,
        pos[:, 0],
        np.array([0.0, 0.0, 1.0]),
        D[0, :, 0],
        length,
        r,
        m.density,
        youngs_modulus=E,
        shear_modulus=G,
        position=pos,
        directors=D,
    )
    rod.shear_matrix *= shear_factor
    # Stress-free helix: the rest strains are the helix's own.
    rod.compute_internal_forces_and_torques(np.float64(0.0))
    rod.rest_kappa[:] = rod.kappa
    rod.rest_sigma[:] = rod.sigma
    sim.append(rod)
    sim.constrain(rod).using(ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,))
    sim.constrain(rod).using(
        ea.GeneralConstraint,
        constrained_position_idx=(-1,),
        constrained_director_idx=(-1,),
        translational_constraint_selector=np.array([True, True, False]),
        rotational_constraint_selector=np.array([True, True, True]),
    )
    sim.add_forcing_to(rod).using(
        ea.EndpointForces, start_force=np.zeros(3), end_force=np.array([0.0, 0.0, force_N]), ramp_up_time=final_time / 3
    )
    sim.dampen(rod).using(ea.AnalyticalLinearDamper, uniform_damping_constant=damping, time_step=dt)
    sim.finalize()
    steps = int(math.ceil(final_time / dt))
    ea.integrate(ea.PositionVerlet(), sim, final_time, steps, progress_bar=False)
    z0, z = pos[2], rod.position_collection[2]
    i0, i1 = middle or ((coils // 2 - 2) * elements_per_coil, (coils // 2 + 2) * elements_per_coil)
    strain_mid = (z[i1] - z[i0]) / (z0[i1] - z0[i0]) - 1.0
    strain_all = (z[-1] - z[0]) / (z0[-1] - z0[0]) - 1.0
    vres = float(np.max(np.abs(rod.velocity_collection)))
    return CosseratRun(
        force_N, elements_per_coil, shear_factor, coils, float(strain_mid), float(strain_all), final_time, steps, vres
    )


def uniform_helix_strains(scene, forces) -> dict[str, np.ndarray]:
    """Strains of the two readings (clamped, case A0, T_ref) under ``forces`` [N]."""
    from tcpa.solver import equilibrium

    out = {}
    for frame in ("normal", "material"):
        sc = scene.with_values({"model.bending_frame": frame, "boundary.torsion": "clamped", "boundary.axial": "force"})
        r = equilibrium(sc, sc.material.T_ref, force=np.asarray(forces, dtype=float))
        out[frame] = r.strain
    return out


def check_scene(scene):
    """The scene of the check: single phase, no coupling (case A0), tau_00 = 0, clamped."""
    return scene.with_values(
        {
            "model.torsion": "A",
            "model.coupling": 0,
            "geometry.initial_internal_twist": 0.0,
            "boundary.torsion": "clamped",
            "boundary.axial": "force",
            "model.softening": [],
        }
    )


def check(
    scene,
    forces=(0.1, 0.25, 0.5, 0.75, 1.0),
    *,
    coils: int = 10,
    elements_per_coil: int = 32,
    shear_factor: float = 10.0,
    convergence_force: float = 0.5,
    epc_levels=(8, 16, 32),
    shear_levels=(1.0, 10.0, 100.0),
    final_time: float = 0.012,
    workers: int = 2,
) -> dict:
    """The comparison table (loads, three strains) at ``elements_per_coil`` and ``shear_factor``,
    and the convergence runs at ``convergence_force``: other resolutions at that stiffness, other
    stiffnesses at that resolution."""
    from concurrent.futures import ProcessPoolExecutor

    sc = check_scene(scene)
    jobs = [
        dict(force_N=f, coils=coils, elements_per_coil=elements_per_coil, shear_factor=shear_factor) for f in forces
    ]
    jobs += [
        dict(force_N=convergence_force, coils=coils, elements_per_coil=e, shear_factor=shear_factor)
        for e in epc_levels
        if e != elements_per_coil
    ]
    jobs += [
        dict(force_N=convergence_force, coils=coils, elements_per_coil=elements_per_coil, shear_factor=s)
        for s in shear_levels
        if s != shear_factor
    ]
    with ProcessPoolExecutor(workers) as ex:
        runs = list(ex.map(_job, [(sc.to_toml(), j, final_time) for j in jobs]))
    uh = uniform_helix_strains(sc, [r.force_N for r in runs])
    rows = [
        dict(
            force_N=r.force_N,
            elements_per_coil=r.elements_per_coil,
            shear_factor=r.shear_factor,
            cosserat_middle=r.strain_middle,
            cosserat_whole=r.strain_whole,
            uniform_material=float(uh["material"][k]),
            uniform_normal=float(uh["normal"][k]),
            middle_vs_material=r.strain_middle / float(uh["material"][k]) - 1.0,
            normal_over_material=float(uh["normal"][k] / uh["material"][k]),
            steps=r.steps,
            residual_velocity=r.residual_velocity,
        )
        for k, r in enumerate(runs)
    ]
    return {"rows": rows}


def _job(args):
    toml, kw, final_time = args
    return run_cosserat(scene_from_toml(toml), final_time=final_time, **kw)
