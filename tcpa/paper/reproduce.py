"""The end-to-end reproduction job (``tcpa reproduce``).

``reproduce`` runs every stage on the bundled data (SYNTHETIC, and the REAL isometric
measurements shipped in ``experiments/data``), writes every result into the run folder the
caller names, evaluates each claim of the specification's section 11
(:mod:`tcpa.paper.claims`) and writes the report: a claim that does not reproduce is reported as
such.
"""

from __future__ import annotations

import csv
import math
import os
import time
from datetime import datetime
from pathlib import Path

from tcpa.io.paths import configs_dir, experiments_dir, real_data_dir
from tcpa.paper.claims import (
    claim_active_stroke,
    claim_best_case,
    claim_design,
    claim_existence,
    claim_moduli,
    claim_work_twist,
)
from tcpa.parallel.executors import in_process, started_processes
from tcpa.results.stage import StageResult
from tcpa.scene import load_scene
from tcpa.stages.fit_coupling import fit_coupling
from tcpa.stages.fit_fiber import fit_fiber
from tcpa.stages.simulate_dma import simulate_dma
from tcpa.stages.simulate_isobaric import simulate_isobaric
from tcpa.stages.sweep import sweep
from tcpa.stages.validate import table, validate


def _saved(res: StageResult, path: Path) -> StageResult:
    """``res``, written to ``path`` of the run folder (replacing an earlier run's)."""
    res.save(path, overwrite=True)
    return res


def _paper_figures(run: Path, cfg: Path) -> list[Path]:
    """The paper's figures that the model computes (not a stage's result)."""
    from tcpa.paper.figures import figure_existence, figure_isotropic

    figs = figure_isotropic(load_scene(cfg / "dma.toml"), run)
    figs.append(figure_existence(load_scene(cfg / "dma.toml"), run))
    return figs


def _plots(stage_results) -> list[Path]:
    return [f for figs in _plot_paths([r.path for r in stage_results]) for f in figs]


def _plot_paths(paths: list[Path]) -> list[list[Path]]:
    """The figures of each result file (a worker's task: files in, files out)."""
    from tcpa.plot import plot_result

    return [plot_result(p) for p in paths]


def _figures(ex, run: Path, cfg: Path, staged: list, pending) -> tuple[list[Path], StageResult]:
    """The paper's figures, then every stage's, then the validation's (saved here when the worker
    is done with it); the worker renders a share of the stages' plots once it is (about half of
    their time: the fit-coupling and design-study results and the real monocoil's normal
    reading, measured 0.5-0.7 s each)."""
    there = [r.path for r in staged if r.stage in ("fit-coupling", "sweep")][:3]
    theirs = ex.submit(_plot_paths, there)
    figs = _paper_figures(run, cfg)
    val = _saved(pending.result(), run / "validate.h5")
    here = [r.path for r in staged if r.path not in there]
    by_path = dict(zip(here, _plot_paths(here), strict=True))
    val_figs = _plots([val])
    by_path.update(zip(there, theirs.result(), strict=True))
    return figs + [f for r in staged for f in by_path[r.path]] + val_figs, val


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
        "## Claims of the paper (the specification, section 11), under both bending-frame readings",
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
    L += [f"| {k} | {v:.5g} | {ff.summary.uncertainty[k]:.2g} |" for k, v in ff.params.items()]
    L += [
        "",
        f"RMSE: torque {ff.rmse['torque_Nm']:.3g} N m, free-end rotation {ff.rmse['rotation_rad']:.3g} rad.",
        "",
        "## fit-coupling (SYNTHETIC DMA data generated with case B2)",
        "",
        "| case | method | objective | wall time [s] | trials | parameters | at bound |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in fc.summary.table:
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
            for r in res.summary.table:
                ps = ", ".join(f"{k.split('.')[-1]}={v:.4g}" for k, v in r["params"].items())
                rm = math.sqrt(r["objective"] / 2)
                L.append(f"| {frame} | {r['case']} | {rm:.4f} | {ps} | {','.join(r['at_bound'])} |")
    if val is not None:
        rows = table(val.summary.fits)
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
        for name, v in val.summary.verdicts.items():
            L += [""] + [f"- {name}, {reading} reading: {text}" for reading, text in v.items()]
    L += ["", "## Figures", ""]
    L += [f"![{p.stem}]({p.name})" for p in figures]
    L += ["", "## Provenance", ""]
    L += [f"- {_provenance_line(p)}" for p in sorted(run.glob("*.h5"))]
    path = run / "report.md"
    path.write_text("\n".join(L) + "\n")
    return path


def _stages(run: Path, cfg: Path, exp: Path, full: bool, say, workers: int = 1) -> dict:
    """Every stage on the bundled data (SYNTHETIC and REAL), written into ``run``; the paper
    route's six studies on ``workers`` processes side by side (where the full protocol runs)."""
    trials = 5000 if full else 60
    say("fit-fiber on SYNTHETIC torsion data ...")
    ff = _saved(fit_fiber(load_scene(cfg / "torsion.toml"), exp / "synthetic-torsion.csv"), run / "fit-fiber.h5")
    say(f"fit-coupling (all six cases, fast route and paper protocol with {trials} trials) on SYNTHETIC DMA data ...")
    dma = load_scene(cfg / "dma.toml")
    fc = _saved(
        fit_coupling(
            dma,
            exp / "synthetic-dma-B2.csv",
            case="all",
            method="compare",
            trials=trials,
            case_workers=workers if full else 1,
        ),
        run / "fit-coupling.h5",
    )
    say("simulate-dma with the best fit ...")
    sd = _saved(simulate_dma(dma, fc.params), run / "simulate-dma.h5")
    say("simulate-isobaric (water table) ...")
    si = _saved(simulate_isobaric(load_scene(cfg / "water.toml")), run / "simulate-isobaric.h5")
    say("sweep (design study) ...")
    grid = (
        {}
        if full
        else {"spring_index": (1.5, 8.0, 14), "pitch_ratio": (1.0, 2.0, 8), "twist": (0.0, 200.0, 9), "loads": 100}
    )
    sw = _saved(sweep(dma, None, **grid), run / "sweep.h5")
    real = None
    data = real_data_dir()
    if data is not None:
        say("fit-coupling of the REAL isometric monocoil data (both bending frames) ...")
        mono = load_scene(cfg / "monocoil.toml")
        real = {
            frame: _saved(
                fit_coupling(
                    mono.with_values({"model.bending_frame": frame}),
                    data / "monocoil-0p74mm-isometric.csv",
                    case="all" if full else "B1",
                    method="fast",
                ),
                run / f"fit-monocoil-{frame}.h5",
            )
            for frame in ("normal", "material")
        }
    return dict(fit_fiber=ff, fit_coupling=fc, dma=sd, isobaric=si, sweep=sw, real=real, grid=grid)


def _validate(full: bool, workers: int) -> StageResult:
    """The validation stage of the run (a worker process's task: its fits on ``workers``
    processes of its own, which take both cores once the other stages are done)."""
    return validate(starts=32 if full else 8, workers=workers)


def _claims(run: Path, cfg: Path, st: dict, full: bool, say) -> list[dict]:
    """The claims of the specification, section 11 under both readings of the rest curvature."""
    claims = [
        claim_moduli(cfg),
        claim_existence(cfg),
        claim_active_stroke(cfg),
        claim_best_case(st["fit_coupling"].summary.table, "SYNTHETIC DMA data generated with B2 (circular)"),
    ]
    if st["real"] is not None and full:
        claims.append(claim_best_case(st["real"]["normal"].summary.table, "REAL isometric monocoil data"))
    claims += [claim_work_twist(st["isobaric"].summary), *claim_design(st["sweep"])]
    for c in claims:
        c["reading"] = "normal"
    # The same model predictions under the material-frame reading (the specification, section 12).
    say("claims under the material-frame reading ...")
    mat = {"model.bending_frame": "material"}
    si_m = _saved(simulate_isobaric(load_scene(cfg / "water.toml", mat)), run / "simulate-isobaric-material.h5")
    sw_m = _saved(sweep(load_scene(cfg / "dma.toml", mat), None, **st["grid"]), run / "sweep-material.h5")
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
        "# Claims of the paper (the specification, section 11)",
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


def reproduce(
    out: str | Path | None = None, *, full: bool = False, overwrite: bool = False, echo=None, workers: int | None = None
) -> dict:
    """Run the stages end to end and evaluate the claims. Quick mode: small trial budgets and
    grids (CI); ``full``: the paper's protocol (5000 trials per case) and the full grids.
    ``workers``: 1 runs everything in this process; more (default: the machine's cores) runs
    the validation on a worker process beside the other stages (the results are the same)."""
    say = echo or (lambda *_: None)
    cfg = configs_dir()
    exp = experiments_dir()
    run = Path(out) if out else Path("runs") / f"reproduce-{datetime.now().strftime('%Y%m%d-%H%M%S')}"
    if run.exists() and any(run.iterdir()) and not overwrite:
        raise FileExistsError(f"{run} exists and is not empty; pass --overwrite to replace its results")
    run.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    # The validation is independent of the other stages: on a second core it runs beside them
    # (a worker process of one kernel thread; its fits are the same on any number of workers).
    n = int(workers or os.cpu_count() or 1)
    with started_processes(1) if n > 1 else in_process() as ex:
        say("validate: every REAL dataset, both readings, three mechanisms (beside the other stages) ...")
        pending = ex.submit(_validate, full, n)
        st = _stages(run, cfg, exp, full, say, n)
        claims = _claims(run, cfg, st, full, say)
        claims_path = _write_claims(run, claims)
        say("figures and report ...")
        real = st["real"]
        staged = [st[k] for k in ("fit_fiber", "fit_coupling", "dma", "isobaric", "sweep")] + (
            [real["normal"], real["material"]] if real else []
        )
        figures, st["validate"] = _figures(ex, run, cfg, staged, pending)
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
    say(f"finished in {results['wall_time_s']:.1f} s -> {run}")
    return results
