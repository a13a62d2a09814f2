"""The paper's claims (the specification, section 11), each computed from the model or from a
stage's result, and judged: a claim that does not reproduce is reported as such. Used by the
reproduction job (:mod:`tcpa.paper.reproduce`), its report and figures, and the tests."""

from __future__ import annotations

import math

import numpy as np

from tcpa.scene import load_scene
from tcpa.scene.cases import ALL_CASES, case_overrides
from tcpa.solver import equilibrium

__all__ = [
    "claim_active_stroke",
    "claim_best_case",
    "claim_design",
    "claim_existence",
    "claim_moduli",
    "claim_work_twist",
]


def _claim(n, text, computed, ok, note=""):
    return {"claim": f"{n}. {text}", "computed": computed, "reproduced": "yes" if ok else "no", "note": note}


def claim_moduli(cfg) -> dict:
    from tcpa.physics.isotropic import thompson_clamped

    a, R = 0.4, 0.5
    cl, K, l = thompson_clamped(load_scene(cfg / "dma.toml"), a, R)
    B, C = cl.material.bending_rigidity, cl.material.torsional_rigidity
    base = equilibrium(cl, 25.0, force=R)

    def ch(**v):
        return equilibrium(cl.with_values({f"material.{k}": x for k, x in v.items()}), 25.0, force=R)

    up_b, down_c, both = (
        ch(bending_rigidity=1.1 * B),
        ch(torsional_rigidity=0.9 * C),
        ch(bending_rigidity=0.9 * B, torsional_rigidity=0.9 * C),
    )
    dz = lambda r: float(np.sin(r.alpha) - np.sin(base.alpha))  # noqa: E731
    ok = (
        dz(up_b) < 0
        and float(up_b.tau_i - base.tau_i) > 0
        and dz(down_c) < 0
        and abs(float(down_c.tau_i - base.tau_i)) < 1e-8 * abs(float(base.tau_i))
        and dz(both) < 0
    )
    txt = (
        f"B+10%: dz/z={dz(up_b) / math.sin(a):+.3f}, dtau_i={float(up_b.tau_i - base.tau_i):+.3g}; "
        f"C-10%: dz/z={dz(down_c) / math.sin(a):+.3f}, dtau_i={float(down_c.tau_i - base.tau_i):+.1e}; "
        f"both-10%: dz/z={dz(both) / math.sin(a):+.3f}"
    )
    return _claim(1, "moduli study: raising B or lowering C shortens the helix; lowering C keeps tau_i", txt, ok)


def claim_existence(cfg, extra=None) -> dict:
    dma = load_scene(cfg / "dma.toml", {"boundary.torsion": "free", **(extra or {})})
    K = np.linspace(-4e-3, 4e-3, 41)[:, None]
    R = np.linspace(-1.0, 1.0, 41)[None, :]
    f0 = equilibrium(dma.with_values({"model.coupling": 0}), 25.0, force=R, torque=K).converged.mean()
    f1 = equilibrium(dma.with_values({"coupling.B_C1": 2e-4}), 25.0, force=R, torque=K).converged.mean()
    return _claim(
        2,
        "without coupling helical equilibria exist only on a curve of (K, R); with coupling on a wide region",
        f"share of a 41x41 (K, R) grid with an equilibrium: {f0:.1%} without, {f1:.1%} with B_C1=2e-4",
        f0 < 0.1 and f1 > 0.5,
    )


def claim_active_stroke(cfg, extra=None) -> dict:
    dma = load_scene(cfg / "dma.toml", extra or {})
    out, ok = [], True
    for c in ALL_CASES:
        sc = dma.with_values({**case_overrides(c), "coupling.B_C2": 1e-8})
        r = equilibrium(sc, np.array([25.0, 62.0]), force=0.5)
        d = float(r.strain[1] - r.strain[0])
        out.append(f"{c} {d:+.3f}")
        ok &= (d < 0) == (c[0] != "A")
    return _claim(
        3,
        "only two-phase cases (B, C) contract when heated; case A elongates",
        "strain change 25->62 C at 0.5 N: " + ", ".join(out),
        ok,
    )


def claim_best_case(fit_table: list[dict], source: str) -> dict:
    obj = {r["case"]: r["objective"] for r in fit_table if r["method"] == "fast"}
    if len(obj) < 6:
        return _claim(4, "case B2 fits best; B close to C; case 2 improves on 1", "not all six cases fitted", False)
    best = min(obj, key=obj.get)
    bc = max(abs(obj["B1"] - obj["C1"]) / obj["B1"], abs(obj["B2"] - obj["C2"]) / obj["B2"])
    imp = all(obj[x + "2"] <= obj[x + "1"] * (1 + 1e-9) for x in "ABC")
    txt = f"{source}: objective " + ", ".join(f"{k}={v:.3g}" for k, v in obj.items()) + f"; best {best}"
    return _claim(
        4,
        "case B2 fits best; B close to C; case 2 improves on 1",
        txt,
        best == "B2" and bc < 0.5 and imp,
        "the paper's DMA data are not available; judged on the data named here",
    )


def claim_work_twist(iso_summary) -> dict:
    wt = iso_summary.work_vs_tau00
    t = sorted(wt)
    w = [wt[k] for k in t]
    ok = all(np.diff(w) > 0)
    return _claim(
        5,
        "work per fibre length grows with the stored energy, i.e. with tau_00",
        "max work [mJ/m] at tau_00 = " + ", ".join(f"{k:g}: {1e3 * v:.3g}" for k, v in zip(t, w, strict=True)),
        ok,
    )


def claim_design(sw) -> list[dict]:
    d = sw.arrays
    w1, SI, TW = d["si_twist"]["max_work"], d["SI"], d["TW"]
    interior = [
        0 < int(np.nanargmax(w1[:, j])) < SI.size - 1
        for j in range(TW.size)
        if np.isfinite(w1[:, j]).any() and TW[j] > 0
    ]
    w2, PD = d["pitch_si"]["max_work"], d["PD"]
    dec = np.nanmean(np.sign(np.diff(w2, axis=0)) < 0)
    st = d["pitch_si"]["stroke_at_max"]
    var_si = float(np.nanmean(np.nanstd(st, axis=1)))  # along SI at fixed P/d
    var_pd = float(np.nanmean(np.nanstd(st, axis=0)))  # along P/d at fixed SI
    return [
        _claim(
            6,
            "at fixed tau_00 the maximum work peaks at an intermediate spring index",
            f"interior maximum in {sum(interior)} of {len(interior)} tau_00 columns (SI {SI[0]:g}..{SI[-1]:g})",
            len(interior) > 0 and sum(interior) > 0.5 * len(interior),
        ),
        _claim(
            6,
            "smaller pitch gives more work",
            f"work falls with P/d in {dec:.0%} of grid steps (P/d {PD[0]:g}..{PD[-1]:g})",
            dec > 0.5,
        ),
        _claim(
            6,
            "the stroke at maximum work depends mainly on SI",
            f"spread of stroke along SI {var_si:.3g}, along P/d {var_pd:.3g}",
            var_si > var_pd,
        ),
    ]
