"""Figures of the fits: the torsion test, the coupling fit, the bootstrap, the thermal
identification, validation on real data and transfer between specimens."""

from __future__ import annotations

import numpy as np

from tcpa.physics import fiber
from tcpa.plot import style
from tcpa.plot.style import plt

__all__ = ["FIGURES"]


def _params(f) -> dict:
    """The fitted values of a result (numbers as floats, model options as text)."""
    out = {}
    for k, v in f["params"].attrs.items():
        out[k] = style.plain(v) if isinstance(v, (str, bytes)) else float(v)
    return out


def _free_end_record(f, path):
    """A free-end record: rotation against temperature per branch (data and fit, and each
    predicted fibre with its prediction and direct fit), the drift per cycle, and the loops."""
    from tcpa.fitting import cycles as cy

    r = f["record"]
    T, rot = f["data/temperature"][()], f["data/rotation"][()]
    rows, obs, mod = r["rows"][()], r["observed"][()], r["model"][()]
    lab = style.data_label(f, "torsion")
    out = []
    panels = [k for k in r if k.startswith("predict_")]
    fig, axes = plt.subplots(1, 1 + len(panels), figsize=(6.4 * (1 + len(panels)) * 0.8, 4.6), squeeze=False)
    ax = axes[0, 0]
    ax.plot(T[rows], obs, ".", ms=2, alpha=0.5, label=f"{lab} (zeroed: {style.plain(r.attrs.get('zero', ''))})")
    order = np.argsort(T[rows], kind="stable")
    ax.plot(T[rows][order], mod[order], "-", lw=1.0, color="k", label="fit")
    ax.set(xlabel="temperature [C]", ylabel="free-end rotation [rad]", title="fitted fibre, per branch")
    ax.legend(fontsize=7)
    for ax, k in zip(axes[0, 1:], panels, strict=True):
        g = r[k]
        Tb = g["temperature"][()]
        o = np.argsort(Tb, kind="stable")
        ax.plot(Tb, g["observed"][()], ".", ms=2, alpha=0.5, label="data")
        ax.plot(
            Tb[o], g["prediction"][()][o], "-", lw=1.2, label=f"predicted ({g.attrs['pct_of_range']:.3g} % of range)"
        )
        ax.plot(Tb[o], g["direct"][()][o], "--", lw=1.0, label="its direct fit")
        ax.set(xlabel="temperature [C]", title=f"{style.plain(g.attrs['name'])}: predicted from the fit")
        ax.legend(fontsize=7)
    out.append(style.save(fig, style.stem(path, "free-rotation-branches")))
    if "drift_cycle" in r and r["drift_cycle"].size:
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        ax.bar(r["drift_cycle"][()], r["drift_rad"][()])
        ax.set(xlabel="cycle", ylabel="permanent rotation left [rad]", title="drift per cycle (cycle 1: training)")
        out.append(style.save(fig, style.stem(path, "drift")))
    if "branch_start" in r and r["branch_start"].size:
        parts = [
            cy.Branch(int(c), style.plain(kd), np.arange(a, b + 1))
            for c, kd, a, b in zip(
                r["branch_cycle"][()], r["branch_kind"][()], r["branch_start"][()], r["branch_stop"][()], strict=True
            )
        ]
        z = cy.zeroed(rot, T, parts)
        fig, ax = plt.subplots(figsize=(6.4, 4.6))
        cmap = plt.get_cmap("viridis")
        n = max(b.cycle for b in parts)
        for b in parts:
            colour = cmap((b.cycle - 1) / max(n - 1, 1))
            label = f"cycle {b.cycle}" if b.kind == "heating" else None
            ax.plot(T[b.rows], z[b.rows], "-" if b.kind == "heating" else "--", lw=0.8, color=colour, label=label)
        ax.set(xlabel="temperature [C]", ylabel="rotation from the branch's cold start [rad]",
               title="heating (solid) against cooling (dashed)")  # fmt: skip
        ax.legend(fontsize=7)
        out.append(style.save(fig, style.stem(path, "loops")))
    return out


def _fit_fiber(f, path):
    if "record" in f:
        return _free_end_record(f, path)
    sc = style.scene_of(f).with_values(_params(f))
    p = fiber.StraightFiber(sc)
    L = sc.torsion_test.length
    test = f["data/test"].asstr()[()]
    T, rot, K = f["data/temperature"][()], f["data/rotation"][()], f["data/torque"][()]
    lab = style.data_label(f, "torsion")
    out = []
    fixed = test == "fixed_end"
    temps = sorted(set(T[fixed]))
    cmap = plt.get_cmap("coolwarm")
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for k, t in enumerate(temps):
        c = cmap(k / max(len(temps) - 1, 1))
        m = fixed & (T == t)
        ax.plot(rot[m], K[m] * 1e3, "o", ms=3.5, color=c, label=f"{lab}, {t:g} C" if k == 0 else f"{t:g} C")
        om = np.linspace(rot[m].min(), rot[m].max(), 100)
        ax.plot(om, p.torque(om, L, t) * 1e3, "-", color=c, lw=1.2)
    ax.plot([], [], "k-", label="model (fit)")
    ax.set(
        xlabel="end rotation Omega [rad]",
        ylabel="reaction torque K [mN m]",
        title=f"fibre torsion test (L = {L * 1e3:g} mm)",
    )
    ax.legend(fontsize=7, ncol=2)
    out.append(style.save(fig, style.stem(path, "torque-rotation")))
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    free = ~fixed
    if free.any():
        ax.plot(T[free], rot[free], "o", label=lab)
    T_ref = sc.material.T_ref
    Tm = np.linspace(min(T.min(), T_ref), T.max(), 100)
    r_m, ok = p.free_rotation(L, Tm)
    ax.plot(Tm[ok], r_m[ok], "-", label="model (fit)")
    ax.set(
        xlabel="temperature [C]",
        ylabel="free-end rotation [rad]",
        title="free-end rotation when heated (negative: untwist)",
    )
    ax.legend(fontsize=8)
    out.append(style.save(fig, style.stem(path, "free-rotation")))
    # Torque against temperature at the largest imposed rotation: microstructure vs expansion.
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    om = float(np.max(rot[fixed])) if fixed.any() else 1.0
    m = fixed & np.isclose(rot, om)
    ax.plot(T[m], K[m] * 1e3, "o", label=f"{lab} (Omega = {om:.3g} rad)")
    ax.plot(Tm, p.torque(om, L, Tm) * 1e3, "-", label="two-phase microstructure model")
    beta = 8e-5  # linear thermal expansion of nylon [1/C], for the swelling comparator
    ax.plot(
        Tm,
        fiber.expansion_torque(om, L, Tm, sc.material.torsional_rigidity, p.tau_00, beta, T_ref) * 1e3,
        "--",
        label=f"expansion model (C = GJ, r ~ 1 + {beta:g} dT)",
    )
    ax.set(
        xlabel="temperature [C]",
        ylabel="reaction torque K [mN m]",
        title="torque against temperature at fixed rotation",
    )
    ax.legend(fontsize=8)
    out.append(style.save(fig, style.stem(path, "torque-temperature")))
    return out


def _fit_coupling(f, path):
    sc = style.scene_of(f)
    T, e, F = f["data/temperature"][()], f["data/strain"][()], f["data/force"][()]
    measured = f.attrs["measured"] if "measured" in f.attrs else "strain"
    measured = measured.decode() if isinstance(measured, bytes) else str(measured)
    area = sc.fiber_area
    lab = style.data_label(f, "tensile")
    states = list(dict.fromkeys(T.tolist()))
    out = []
    fig, axes = plt.subplots(1, len(states), figsize=(5.2 * len(states), 4.4), squeeze=False)
    errs = {}
    for c in f["cases"]:
        g = f["cases"][c]
        m = g.attrs["best_method"] if "best_method" in g.attrs else list(g)[0]
        m = m.decode() if isinstance(m, bytes) else str(m)
        errs[c] = float(g[m].attrs["objective"])
        pred = g[m]["prediction"][()]
        for ax, t in zip(axes[0], states, strict=True):
            rows = np.flatnonzero(T == t)
            o = rows[np.argsort(F[rows] if measured == "strain" else e[rows])]
            x, y = (pred[o], F[o] / area / 1e6) if measured == "strain" else (e[o], pred[o] / area / 1e6)
            ax.plot(x, y, "-", color=style.COLORS.get(c), lw=1.2, label=f"model {c}")
    for ax, t in zip(axes[0], states, strict=True):
        rows = T == t
        ax.plot(e[rows], F[rows] / area / 1e6, "ko", ms=4, label=lab)
        ax.set(xlabel="strain [-]", ylabel="stress (force / fibre cross-section) [MPa]", title=f"{t:g} C")
        ax.legend(fontsize=7)
    out.append(style.save(fig, style.stem(path, "stress-strain")))
    fig, ax = plt.subplots(figsize=(6, 4))
    cs = list(errs)
    ax.bar(cs, [errs[c] for c in cs], color=[style.COLORS.get(c, "k") for c in cs])
    ax.set_yscale("log")
    ax.set(
        xlabel="formulation (torsion case + coupling order) [-]",
        ylabel=f"sum over states of MSE of {measured} [{'-' if measured == 'strain' else 'N^2'}]",
        title=f"fit error per case ({lab})",
    )
    out.append(style.save(fig, style.stem(path, "case-errors")))
    return out


def _bootstrap(f, path):
    """One histogram per fitted parameter: the resamples, the full-data fit, the 95 % interval."""
    names = list(f["parameter_names"].asstr()[()])
    P = f["resample_params"][()]
    ok = f["resample_converged"][()]
    lab = style.data_label(f, "tensile")
    fig, axes = plt.subplots(1, len(names), figsize=(4.6 * len(names), 3.8), squeeze=False)
    for j, (ax, n) in enumerate(zip(axes[0], names, strict=True)):
        st = f["stats"][n.replace(".", "__")].attrs
        ax.hist(P[ok, j], bins=max(5, min(30, int(ok.sum()) // 3)), color="0.7", label=f"resamples ({int(ok.sum())})")
        ax.axvline(st["full_data"], color="k", label="fit to all data")
        for q in ("p2_5", "p97_5"):
            ax.axvline(st[q], color="C0", ls="--", label="2.5-97.5 %" if q == "p2_5" else None)
        unit = {
            "geometry.initial_internal_twist": "rad/m",
            "coupling.B_C1": "N m^2",
            "coupling.B_C2": "N m^3",
            "coupling.tau_i2": "rad/m",
        }.get(n, "scene units")
        ax.set(xlabel=f"{n} [{unit}]", ylabel="resamples", title=f"case {f.attrs['case']}, {lab}")
        ax.legend(fontsize=7)
    return [style.save(fig, style.stem(path, "bootstrap"))]


def _fit_thermal(f, path):
    """Per run: the data (with its standard-deviation band), the model and the linear baseline;
    then the heating and cooling time constants of data and model against the input level."""
    runs = f["runs"]
    names = sorted(runs, key=lambda n: (n.split("_")[0] != "fit", float(np.max(runs[n]["input"][()]))))
    fig, axes = plt.subplots(len(names), 1, figsize=(6.6, 2.2 * len(names) + 0.6), sharex=True, squeeze=False)
    levels, taus = [], {k: [] for k in ("heat_data", "cool_data", "heat_model", "cool_model")}
    for ax, name in zip(axes[:, 0], names, strict=True):
        g = runs[name]
        t = g["time"][()]
        q = style.plain(g.attrs["quantity"])
        y = g[f"data_{q}"][()]
        if f"data_std_{q}" in g:
            s = g[f"data_std_{q}"][()]
            ax.fill_between(t, y - s, y + s, color="0.8", label="data +- 1 sd")
        ax.plot(t, y, color="0.3", lw=0.8, label="data")
        ax.plot(t, g[f"model_{q}"][()], "C0", label="model")
        for key, style_, label in (
            ("first_order", "C3--", "first-order baseline"),
            ("two_tau", "C2:", "two-tau baseline"),
        ):
            if f"{key}_{q}" in g:
                ax.plot(t, g[f"{key}_{q}"][()], style_, label=label)
        role = style.plain(g.attrs["role"])
        ax.set(ylabel=f"{q} [{g[f'data_{q}'].attrs.get('units', '')}]", title=f"{style.plain(g.attrs['run'])}: {role}")
        ax.title.set_fontsize(8)
        levels.append(float(np.max(g["input"][()])))
        for k in taus:
            w, who = k.split("_")
            taus[k].append(float(g.attrs.get(f"tau_{w}_{who}_s", np.nan)))
    axes[0, 0].legend(fontsize=7)
    axes[-1, 0].set(xlabel="time [s]")
    out = [style.save(fig, style.stem(path, "runs"))]
    fig, ax = plt.subplots(figsize=(5.6, 3.8))
    order = np.argsort(levels)
    lv = np.array(levels)[order]
    for k, fmt in (("heat_data", "o-"), ("cool_data", "s-"), ("heat_model", "o--"), ("cool_model", "s--")):
        ax.plot(lv, np.array(taus[k])[order], fmt, label=k.replace("_", ", "))
    ax.set(xlabel="input level", ylabel="time constant [s]", title="heating and cooling time constants")
    ax.legend(fontsize=8)
    out.append(style.save(fig, style.stem(path, "time-constants")))
    return out


def _validate(f, path):
    """Per REAL dataset: force against strain per temperature, the data and each mechanism's fit,
    one panel per reading (failed points are left out and said so in the legend)."""
    out = []
    styles = {"microstructure": "-", "untwist": "--", "both": ":"}
    for name in f:
        g = f[name]
        if "data" not in g:
            continue
        T, e, F = (g["data"][k][()] for k in ("temperature", "strain", "force"))
        readings = [r for r in ("normal", "material") if r in g]
        fig, axes = plt.subplots(1, len(readings), figsize=(5.6 * len(readings), 4.2), squeeze=False)
        for ax, reading in zip(axes[0], readings, strict=True):
            for j, t in enumerate(np.unique(T)):
                rows = np.flatnonzero(T == t)
                rows = rows[np.argsort(e[rows])]
                ax.plot(e[rows], F[rows], "o", color=f"C{j}", ms=4, label=f"REAL data, {t:g} C" if True else None)
                for mech, ls in styles.items():
                    if mech not in g[reading]:
                        continue
                    h = g[reading][mech]
                    pred = h["prediction"][()][rows]
                    ok = np.isfinite(pred)
                    lab = f"{mech} (RMSE {h.attrs['rmse_N']:.3g} N)" if j == 0 else None
                    if j == 0 and not ok.all():
                        lab += f", {int((~ok).sum())} failed"
                    ax.plot(e[rows][ok], pred[ok], ls, color=f"C{j}", label=lab)
            if "apriori" in g and reading == "normal":
                a = g["apriori"]
                pred = a["prediction"][()]
                for j, t in enumerate(np.unique(T)):
                    rows = np.flatnonzero(T == t)
                    rows = rows[np.argsort(e[rows])]
                    lab = f"a priori, nothing fitted (RMSE {a.attrs['a_priori_N']:.3g} N)" if j == 0 else None
                    ax.plot(e[rows], pred[rows], "-.", color=f"C{j}", alpha=0.7, label=lab)
            ax.set(xlabel="strain (clamp reference) [-]", ylabel="force [N]", title=f"{name}: {reading} reading")
            ax.legend(fontsize=7)
        out.append(style.save(fig, style.stem(path, name)))
    return out


def _validate_transfer(f, path):
    """Per reading and slip limit: the target's REAL data per temperature, its direct fit, the
    prediction transferred from the source's fibre (slack only) and the ladder's last rung."""
    groups = [k for k in f if "rung_0" in f[k]]
    fig, axes = plt.subplots(1, len(groups), figsize=(5.2 * len(groups), 4.2), squeeze=False)
    for ax, key in zip(axes[0], groups, strict=True):
        g = f[key]
        T, e, F = (g["data"][k][()] for k in ("temperature", "strain", "force"))
        rungs = sorted((k for k in g if k.startswith("rung_")), key=lambda k: int(k.split("_")[1]))
        curves = [("direct_prediction", ":", f"direct fit ({g.attrs['direct_rmse_N']:.3g} N)")]
        curves.append((f"{rungs[0]}/prediction", "-", f"transferred ({g[rungs[0]].attrs['rmse_N']:.3g} N)"))
        if len(rungs) > 1:
            last = g[rungs[-1]]
            freed = str(last.attrs["freed"]).replace("material.", "").replace("softening.", "")
            curves.append((f"{rungs[-1]}/prediction", "--", f"freed {freed} ({last.attrs['rmse_N']:.3g} N)"))
        for j, t in enumerate(np.unique(T)):
            rows = np.flatnonzero(T == t)
            rows = rows[np.argsort(e[rows])]
            ax.plot(e[rows], F[rows], "o", color=f"C{j}", ms=4, label=f"REAL data, {t:g} C")
            for name, ls, lab in curves:
                pred = g[name][()][rows]
                ok = np.isfinite(pred)
                ax.plot(e[rows][ok], pred[ok], ls, color=f"C{j}", label=lab if j == 0 else None)
        ax.set(xlabel="strain (clamp reference) [-]", ylabel="force [N]", title=key.replace("_", " reading, "))
        ax.legend(fontsize=6)
    return [style.save(fig, style.stem(path, "transfer"))]


#: The figures of each result kind this module draws.
FIGURES = {
    "fit-fiber": _fit_fiber,
    "fit-coupling": _fit_coupling,
    "bootstrap": _bootstrap,
    "fit-thermal": _fit_thermal,
    "validate": _validate,
    "validate-transfer": _validate_transfer,
}
