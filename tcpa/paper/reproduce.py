"""The end-to-end reproduction job (``tcpa reproduce``).

``reproduce`` runs every stage on the bundled data (and on the real
isometric data of ``../shared/data`` when it is present), then evaluates each claim of MODEL.md
section 11 and writes the table: a claim that does not reproduce is reported as such.
"""

from __future__ import annotations

import csv
import math
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from tcpa.io.paths import configs_dir, experiments_dir, real_data_dir
from tcpa.scene import load_scene
from tcpa.scene.cases import ALL_CASES, case_overrides
from tcpa.solver import equilibrium
from tcpa.stages.fit_coupling import fit_coupling
from tcpa.stages.fit_fiber import fit_fiber
from tcpa.stages.simulate import simulate_dma, simulate_isobaric
from tcpa.stages.sweep import sweep
from tcpa.stages.validate import table, validate

# --- claims of MODEL.md section 11 ------------------------------------------------------------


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


def claim_work_twist(iso_summary: dict) -> dict:
    wt = iso_summary["work_vs_tau00"]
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
    d = sw.details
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


def _figures(run: Path, cfg: Path, stage_results) -> list[Path]:
    from tcpa.plot.figures import figure_existence, figure_isotropic, plot_result

    figs = figure_isotropic(load_scene(cfg / "dma.toml"), run)
    figs.append(figure_existence(load_scene(cfg / "dma.toml"), run))
    for r in stage_results:
        figs += plot_result(r.path)
    return figs


def _provenance_line(path: Path) -> str:
    import h5py

    with h5py.File(path, "r") as f:
        a = f.attrs
        return (
            f"`{path.name}`: {a['kind']}, tcpa {a['tcpa_version']}, commit {str(a['git_commit'])[:10]}"
            f"{' (dirty)' if a['git_dirty'] else ''}, {a['created_utc']}, "
            f"scene sha256 {str(a.get('scene_sha256', ''))[:12]}, "
            f"data sha256 {str(a.get('data_sha256', '-'))[:80]}, wall time {float(a['wall_time_s']):.2f} s"
        )


def _report(run: Path, claims, ff, fc, real, figures, full: bool, wall: float, val=None) -> Path:
    L = [
        f"# tcpa reproduction report ({'full' if full else 'quick'} mode)",
        "",
        "Every stage ran on the bundled data: SYNTHETIC data made by the model (labelled so) and, where",
        "present, the REAL isometric measurements shipped in `experiments/data`. A claim that does not",
        "reproduce is reported as such.",
        "",
        f"Wall time: {wall:.1f} s.",
        "",
        "## Claims of the paper (MODEL.md section 11), under both bending-frame readings",
        "",
        "| reading | claim | computed | reproduced |",
        "|---|---|---|---|",
    ]
    L += [
        f"| {c['reading']} | {c['claim']} | {c['computed']}{' (' + c['note'] + ')' if c['note'] else ''} "
        f"| {c['reproduced']} |"
        for c in claims
    ]
    L += [
        "",
        "## fit-fiber (SYNTHETIC torsion data)",
        "",
        "| parameter | fitted | uncertainty (1 sigma) |",
        "|---|---|---|",
    ]
    L += [f"| {k} | {v:.5g} | {ff.summary['uncertainty'][k]:.2g} |" for k, v in ff.params.items()]
    L += [
        "",
        f"RMSE: torque {ff.rmse['torque_Nm']:.3g} N m, free-end rotation {ff.rmse['rotation_rad']:.3g} rad.",
        "",
        "## fit-coupling (SYNTHETIC DMA data generated with case B2)",
        "",
        "| case | method | objective | wall time [s] | trials | parameters | at bound |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in fc.summary["table"]:
        ps = ", ".join(f"{k.split('.')[-1]}={v:.4g}" for k, v in r["params"].items())
        L.append(
            f"| {r['case']} | {r['method']} | {r['objective']:.4g} | {r['wall_time_s']:.2f} | {r['trials']} | {ps} "
            f"| {','.join(r['at_bound'])} |"
        )
    if real:
        L += [
            "",
            "## REAL isometric monocoil data: both bending-frame readings",
            "",
            "| reading | case | RMSE, sqrt(mean state MSE) [N] | parameters | at bound |",
            "|---|---|---|---|---|",
        ]
        for frame, res in real.items():
            for r in res.summary["table"]:
                ps = ", ".join(f"{k.split('.')[-1]}={v:.4g}" for k, v in r["params"].items())
                rm = math.sqrt(r["objective"] / 2)
                L.append(f"| {frame} | {r['case']} | {rm:.4f} | {ps} | {','.join(r['at_bound'])} |")
    if val is not None:
        rows = table(val.summary["rows"])
        L += [
            "",
            "## REAL data: validation (both readings, three mechanisms, physical bounds)",
            "",
            "| " + " | ".join(rows[0]) + " |",
            "|" + "---|" * len(rows[0]),
        ]
        L += [
            "| " + " | ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in r.values()) + " |" for r in rows
        ]
        for name, v in val.summary["verdicts"].items():
            L += [""] + [f"- {name}, {reading} reading: {text}" for reading, text in v.items()]
    L += ["", "## Figures", ""]
    L += [f"![{p.stem}]({p.name})" for p in figures]
    L += ["", "## Provenance", ""]
    L += [f"- {_provenance_line(p)}" for p in sorted(run.glob("*.h5"))]
    path = run / "report.md"
    path.write_text("\n".join(L) + "\n")
    return path


def _stages(run: Path, cfg: Path, exp: Path, full: bool, say) -> dict:
    """Every stage on the bundled data (SYNTHETIC and REAL), written into ``run``."""
    trials = 5000 if full else 60
    say("fit-fiber on SYNTHETIC torsion data ...")
    ff = fit_fiber(
        load_scene(cfg / "torsion.toml"), exp / "synthetic-torsion.csv", run / "fit-fiber.h5", overwrite=True
    )
    say(f"fit-coupling (all six cases, fast route and paper protocol with {trials} trials) on SYNTHETIC DMA data ...")
    dma = load_scene(cfg / "dma.toml")
    fc = fit_coupling(
        dma,
        exp / "synthetic-dma-B2.csv",
        run / "fit-coupling.h5",
        case="all",
        method="compare",
        trials=trials,
        overwrite=True,
    )
    say("simulate-dma with the best fit ...")
    sd = simulate_dma(dma, fc.params, run / "simulate-dma.h5", overwrite=True)
    say("simulate-isobaric (water table) ...")
    si = simulate_isobaric(load_scene(cfg / "water.toml"), None, run / "simulate-isobaric.h5", overwrite=True)
    say("sweep (design study) ...")
    grid = (
        {}
        if full
        else {"spring_index": (1.5, 8.0, 14), "pitch_ratio": (1.0, 2.0, 8), "twist": (0.0, 200.0, 9), "loads": 100}
    )
    sw = sweep(dma, None, run / "sweep.h5", overwrite=True, **grid)
    real = None
    data = real_data_dir()
    if data is not None:
        say("fit-coupling of the REAL isometric monocoil data (both bending frames) ...")
        mono = load_scene(cfg / "monocoil.toml")
        real = {
            frame: fit_coupling(
                mono.with_values({"model.bending_frame": frame}),
                data / "monocoil-0p74mm-isometric.csv",
                run / f"fit-monocoil-{frame}.h5",
                case="all" if full else "B1",
                method="fast",
                overwrite=True,
            )
            for frame in ("normal", "material")
        }
    say("validate: every REAL dataset, both readings, three mechanisms ...")
    val = validate(run / "validate.h5", starts=32 if full else 8, overwrite=True)
    return dict(fit_fiber=ff, fit_coupling=fc, dma=sd, isobaric=si, sweep=sw, real=real, validate=val, grid=grid)


def _claims(run: Path, cfg: Path, st: dict, full: bool, say) -> list[dict]:
    """The claims of MODEL.md section 11 under both readings of the rest curvature."""
    claims = [
        claim_moduli(cfg),
        claim_existence(cfg),
        claim_active_stroke(cfg),
        claim_best_case(st["fit_coupling"].summary["table"], "SYNTHETIC DMA data generated with B2 (circular)"),
    ]
    if st["real"] is not None and full:
        claims.append(claim_best_case(st["real"]["normal"].summary["table"], "REAL isometric monocoil data"))
    claims += [claim_work_twist(st["isobaric"].summary), *claim_design(st["sweep"])]
    for c in claims:
        c["reading"] = "normal"
    # The same model predictions under the material-frame reading (MODEL.md section 12).
    say("claims under the material-frame reading ...")
    mat = {"model.bending_frame": "material"}
    si_m = simulate_isobaric(
        load_scene(cfg / "water.toml", mat), None, run / "simulate-isobaric-material.h5", overwrite=True
    )
    sw_m = sweep(load_scene(cfg / "dma.toml", mat), None, run / "sweep-material.h5", overwrite=True, **st["grid"])
    c1 = dict(claims[0], note="a rod straight at rest: the paper's bending term is exact, both readings coincide")
    more = [
        c1,
        claim_existence(cfg, mat),
        claim_active_stroke(cfg, mat),
        claim_work_twist(si_m.summary),
        *claim_design(sw_m),
    ]
    for c in more:
        c["reading"] = "material"
    return claims + more


def _write_claims(run: Path, claims: list[dict]) -> Path:
    claims_path = run / "claims.csv"
    with open(claims_path, "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=["reading", "claim", "computed", "reproduced", "note"])
        wr.writeheader()
        wr.writerows(claims)
    lines = [
        "# Claims of the paper (MODEL.md section 11)",
        "",
        "| reading | claim | computed | reproduced |",
        "|---|---|---|---|",
    ]
    lines += [
        f"| {c['reading']} | {c['claim']} | {c['computed']}{' (' + c['note'] + ')' if c['note'] else ''} "
        f"| {c['reproduced']} |"
        for c in claims
    ]
    (run / "claims.md").write_text("\n".join(lines) + "\n")
    return claims_path


def reproduce(out: str | Path | None = None, *, full: bool = False, overwrite: bool = False, echo=None) -> dict:
    """Run the stages end to end and evaluate the claims. Quick mode: small trial budgets and
    grids (CI); ``full``: the paper's protocol (5000 trials per case) and the full grids."""
    say = echo or (lambda *_: None)
    cfg = configs_dir()
    exp = experiments_dir()
    run = Path(out) if out else Path("runs") / f"reproduce-{datetime.now().strftime('%Y%m%d-%H%M%S')}"
    if run.exists() and any(run.iterdir()) and not overwrite:
        raise FileExistsError(f"{run} exists and is not empty; pass --overwrite to replace its results")
    run.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    st = _stages(run, cfg, exp, full, say)
    claims = _claims(run, cfg, st, full, say)
    claims_path = _write_claims(run, claims)
    say("figures and report ...")
    real = st["real"]
    figures = _figures(
        run,
        cfg,
        [st[k] for k in ("fit_fiber", "fit_coupling", "dma", "isobaric", "sweep", "validate")]
        + ([real["normal"], real["material"]] if real else []),
    )
    report = _report(
        run, claims, st["fit_fiber"], st["fit_coupling"], real, figures, full, time.perf_counter() - t0, st["validate"]
    )
    st.pop("grid")
    stage_results = [v for k, v in st.items() if k != "real" and v is not None] + list((real or {}).values())
    results = {
        "stages": stage_results,
        "run": run,
        "figures": figures,
        "report": report,
        "claims": claims,
        "claims_path": claims_path,
        **st,
        "wall_time_s": time.perf_counter() - t0,
    }
    say(f"done in {results['wall_time_s']:.1f} s -> {run}")
    return results
