"""Figures (matplotlib, headless): what the paper draws, from result files.

``plot_result(path)`` writes PNG figures next to a result and returns their paths. Axes carry
quantities and units; data and model are told apart (markers against lines); SYNTHETIC data
says so in the legend; unstable equilibria are drawn with open markers and dotted lines.
"""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from tcpa.errors import InputError
from tcpa.io.results import open_result  # noqa: E402
from tcpa.physics import fiber  # noqa: E402
from tcpa.scene import scene_from_toml  # noqa: E402
from tcpa.solver import Status  # noqa: E402

COLORS = {"A1": "tab:gray", "A2": "tab:brown", "B1": "tab:blue", "B2": "tab:green", "C1": "tab:orange", "C2": "tab:red"}


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _data_label(f: h5py.File, name: str) -> str:
    """'data' or 'SYNTHETIC data', from the input file's own header (or its name)."""
    p = f.attrs.get(f"input_{name}_path", "")
    p = p.decode() if isinstance(p, bytes) else str(p)
    synthetic = "synthetic" in Path(p).name.lower()
    try:
        with open(p) as fh:
            synthetic |= "SYNTHETIC" in fh.readline()
    except OSError:
        pass
    return "SYNTHETIC data" if synthetic else "data (measured)"


def _scene(f):
    return scene_from_toml(f.attrs["scene_toml"])


def plot_result(path: str | Path) -> list[Path]:
    path = Path(path)
    with open_result(path) as f:
        kind = f.attrs.get("kind", "")
        kind = kind.decode() if isinstance(kind, bytes) else str(kind)
        fn = {
            "fit-fiber": _fit_fiber,
            "fit-coupling": _fit_coupling,
            "simulate-dma": _simulate_dma,
            "simulate-isobaric": _simulate_isobaric,
            "sweep": _sweep,
            "bootstrap": _bootstrap,
            "validate": _validate,
            "validate-transfer": _validate_transfer,
            "design": _design,
            "simulate-actuation": _actuation,
            "fit-thermal": _fit_thermal,
        }.get(kind)
        if fn is None:
            raise InputError(f"{path}: no figures for result kind {kind!r}")
        return fn(f, path)


def _stem(path: Path, name: str) -> Path:
    return path.with_name(f"{path.stem}-{name}.png")


def _fit_fiber(f, path):
    sc = _scene(f).with_values({k: float(v) for k, v in f["params"].attrs.items()})
    p = fiber.StraightFiber(sc)
    L = sc.torsion_test.length
    test = f["data/test"].asstr()[()]
    T, rot, K = f["data/temperature"][()], f["data/rotation"][()], f["data/torque"][()]
    lab = _data_label(f, "torsion")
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
    out.append(_save(fig, _stem(path, "torque-rotation")))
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
    out.append(_save(fig, _stem(path, "free-rotation")))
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
    out.append(_save(fig, _stem(path, "torque-temperature")))
    return out


def _fit_coupling(f, path):
    sc = _scene(f)
    T, e, F = f["data/temperature"][()], f["data/strain"][()], f["data/force"][()]
    measured = f.attrs["measured"] if "measured" in f.attrs else "strain"
    measured = measured.decode() if isinstance(measured, bytes) else str(measured)
    area = sc.fiber_area
    lab = _data_label(f, "tensile")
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
            ax.plot(x, y, "-", color=COLORS.get(c), lw=1.2, label=f"model {c}")
    for ax, t in zip(axes[0], states, strict=True):
        rows = T == t
        ax.plot(e[rows], F[rows] / area / 1e6, "ko", ms=4, label=lab)
        ax.set(xlabel="strain [-]", ylabel="stress (force / fibre cross-section) [MPa]", title=f"{t:g} C")
        ax.legend(fontsize=7)
    out.append(_save(fig, _stem(path, "stress-strain")))
    fig, ax = plt.subplots(figsize=(6, 4))
    cs = list(errs)
    ax.bar(cs, [errs[c] for c in cs], color=[COLORS.get(c, "k") for c in cs])
    ax.set_yscale("log")
    ax.set(
        xlabel="formulation (torsion case + coupling order) [-]",
        ylabel=f"sum over states of MSE of {measured} [{'-' if measured == 'strain' else 'N^2'}]",
        title=f"fit error per case ({lab})",
    )
    out.append(_save(fig, _stem(path, "case-errors")))
    return out


def _simulate_dma(f, path):
    T = f["temperature"][()]
    stress = f["stress"][()] / 1e6
    e = f["strain"][()]
    stable = f["stable"][()]
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for i, (t, c) in enumerate(zip(T, ("tab:blue", "tab:red"), strict=True)):
        ax.plot(e[i], stress, "-", color=c, lw=1.2, label=f"model, {t:g} C")
        ax.plot(e[i][stable[i]], stress[stable[i]], "o", ms=3, color=c, label="stable equilibrium" if i == 0 else None)
        un = ~stable[i] & np.isfinite(e[i])
        if un.any():
            ax.plot(e[i][un], stress[un], "o", ms=4, mfc="none", color=c, label="unstable equilibrium")
    ax.set(
        xlabel="strain [-]",
        ylabel="stress (force / fibre cross-section) [MPa]",
        title=f"DMA: free stroke {float(f.attrs['free_stroke_strain']):.3f}, blocked force "
        f"{float(f.attrs['blocked_force_N']):.3g} N, stiffness ratio {float(f.attrs['stiffness_ratio_hot_cold']):.2f}",
    )
    ax.legend(fontsize=8)
    return [_save(fig, _stem(path, "stress-strain"))]


def _simulate_isobaric(f, path):
    stress = f["stress"][()] / 1e6
    out = []
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.4))
    stable = f["stable"][()]
    for key, c, lab in (
        ("strain_low", "tab:blue", "low temperature"),
        ("strain_act", "tab:red", "actuation temperature"),
    ):
        ax[0].plot(stress, f[key][()], "-", color=c, label=f"model, {lab}")
    un = ~stable
    if un.any():
        ax[0].plot(stress[un], f["strain_low"][()][un], "o", mfc="none", color="k", ms=4, label="unstable equilibrium")
    ax[0].set(xlabel="stress [MPa]", ylabel="strain [-]", title="isobaric test: strain")
    ax[0].legend(fontsize=8)
    ax[1].plot(stress, f["actuation_strain"][()], "-", color="tab:purple", label="model")
    ax[1].set(xlabel="stress [MPa]", ylabel="actuation strain (contraction positive) [-]", title="actuation strain")
    ax[1].legend(fontsize=8)
    out.append(_save(fig, _stem(path, "strain-stress")))
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    tw = f["twist/tau_00"][()]
    W = f["twist/work_per_length"][()]
    load = f["load"][()]
    cmap = plt.get_cmap("viridis")
    for k, t in enumerate(tw):
        ax.plot(load, W[k] * 1e3, "-", color=cmap(k / max(len(tw) - 1, 1)), label=f"tau_00 = {t:g} rad/m")
    ax.set(
        xlabel="load [N]",
        ylabel="work per fibre length [mJ/m]",
        title="work against load and initial internal twist (model)",
    )
    ax.legend(fontsize=7)
    out.append(_save(fig, _stem(path, "work-twist")))
    return out


def _bootstrap(f, path):
    """One histogram per fitted parameter: the resamples, the full-data fit, the 95 % interval."""
    names = list(f["parameter_names"].asstr()[()])
    P = f["resample_params"][()]
    ok = f["resample_converged"][()]
    lab = _data_label(f, "tensile")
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
    return [_save(fig, _stem(path, "bootstrap"))]


def _actuation(f, path):
    """Temperature (and the lagged one) and strain or force against time; the sine sweep."""
    t = f["time"][()]
    fig, ax = plt.subplots(2, 1, figsize=(6.6, 5.6), sharex=True)
    ax[0].plot(t, f["temperature"][()], label="fibre")
    if not np.allclose(f["temperature_eff"][()], f["temperature"][()]):
        ax[0].plot(t, f["temperature_eff"][()], "--", label="followed by the rigidities (lag)")
    ax[0].set(ylabel="temperature [C]", title="actuation in time (model)")
    ax[0].legend(fontsize=8)
    key = (
        "measured"
        if "measured" in f
        else (
            "strain"
            if np.isfinite(f["strain"][()]).any() and not np.allclose(f["strain"][()], f["strain"][0])
            else "force"
        )
    )
    ax[1].plot(t, f[key][()], label=key)
    if "target" in f:
        ax[1].plot(t, f["target"][()], "k:", label="target")
    ax[1].set(xlabel="time [s]", ylabel=f"{key} [{f[key].attrs.get('units', '')}]")
    ax[1].legend(fontsize=8)
    out = [_save(fig, _stem(path, "time"))]
    if "frequency_response" in f:
        g = f["frequency_response"]
        fig, ax = plt.subplots(figsize=(6.0, 4.0))
        ax.loglog(g["frequency"][()], g["amplitude"][()], "o-")
        ax.set(xlabel="frequency [Hz]", ylabel="response amplitude", title="sine sweep of the heat input")
        out.append(_save(fig, _stem(path, "frequency")))
    return out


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
        q = _plain_attr(g.attrs["quantity"])
        y = g[f"data_{q}"][()]
        if f"data_std_{q}" in g:
            s = g[f"data_std_{q}"][()]
            ax.fill_between(t, y - s, y + s, color="0.8", label="data +- 1 sd")
        ax.plot(t, y, color="0.3", lw=0.8, label="data")
        ax.plot(t, g[f"model_{q}"][()], "C0", label="model")
        if f"linear_{q}" in g:
            ax.plot(t, g[f"linear_{q}"][()], "C3--", label="linear baseline")
        role = _plain_attr(g.attrs["role"])
        ax.set(ylabel=f"{q} [{g[f'data_{q}'].attrs.get('units', '')}]", title=f"{_plain_attr(g.attrs['run'])}: {role}")
        ax.title.set_fontsize(8)
        levels.append(float(np.max(g["input"][()])))
        for k in taus:
            w, who = k.split("_")
            taus[k].append(float(g.attrs.get(f"tau_{w}_{who}_s", np.nan)))
    axes[0, 0].legend(fontsize=7)
    axes[-1, 0].set(xlabel="time [s]")
    out = [_save(fig, _stem(path, "runs"))]
    fig, ax = plt.subplots(figsize=(5.6, 3.8))
    order = np.argsort(levels)
    lv = np.array(levels)[order]
    for k, style in (("heat_data", "o-"), ("cool_data", "s-"), ("heat_model", "o--"), ("cool_model", "s--")):
        ax.plot(lv, np.array(taus[k])[order], style, label=k.replace("_", ", "))
    ax.set(xlabel="input level", ylabel="time constant [s]", title="heating and cooling time constants")
    ax.legend(fontsize=8)
    out.append(_save(fig, _stem(path, "time-constants")))
    return out


def _plain_attr(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def _design(f, path):
    """The designs that meet the target: work against actuated stiffness (the Pareto front in
    colour by the twist to store, the recommended design starred), and tau_00* over (SI, P/d)."""
    meets, front = f["meets_target"][()], f["pareto"][()]
    w, k, tw = f["work_per_length"][()] * 1e3, f["stiffness_act"][()], f["tau_00"][()]
    SI, PD = f["spring_index"][()], f["pitch_ratio"][()]
    out = []
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    ax.scatter(w[meets & ~front], k[meets & ~front], s=8, color="0.75", label="meets the target")
    sc = ax.scatter(w[front], k[front], s=18, c=tw[front], cmap="viridis", label="Pareto front")
    fig.colorbar(sc, ax=ax, label="tau_00 to store [rad/m]")
    if "recommended" in f:
        r = f["recommended"].attrs
        ax.plot(r["predicted_work_per_length"] * 1e3, r["predicted_stiffness_act"], "r*", ms=14, label="recommended")
    t = f.attrs.get("scene_toml", "")
    ax.set(
        xlabel="work per fibre length [mJ/m]",
        ylabel="stiffness when actuated [N per unit strain]",
        title="designs meeting the stroke at the load (model)",
    )
    ax.legend(fontsize=8)
    out.append(_save(fig, _stem(path, "pareto")))
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    cs = ax.contourf(PD, SI, np.where(meets, tw, np.nan), levels=20, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="tau_00* giving the stroke [rad/m]")
    if "recommended" in f:
        ax.plot(f["recommended"].attrs["pitch_ratio"], f["recommended"].attrs["spring_index"], "r*", ms=14)
    ax.set(xlabel="pitch ratio P/d [-]", ylabel="spring index SI [-]", title="twist that meets the target")
    out.append(_save(fig, _stem(path, "twist-map")))
    del t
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
            ax.set(xlabel="strain (clamp reference) [-]", ylabel="force [N]", title=f"{name}: {reading} reading")
            ax.legend(fontsize=7)
        out.append(_save(fig, _stem(path, name)))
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
    return [_save(fig, _stem(path, "transfer"))]


def _sweep(f, path):
    out = []
    SI, PD, TW = f["spring_index"][()], f["pitch_ratio"][()], f["tau_00"][()]
    g1, g2 = f["si_twist"], f["pitch_si"]
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    v, w = g1["stored_energy"][()], g1["max_work"][()]
    sc = ax.scatter(
        v.ravel() * 1e3, w.ravel() * 1e3, c=np.broadcast_to(TW[None, :], w.shape).ravel(), s=8, cmap="viridis"
    )
    fig.colorbar(sc, ax=ax, label="tau_00 [rad/m]")
    ax.set(
        xlabel="stored energy per fibre length [mJ/m]",
        ylabel="maximum work per fibre length [mJ/m]",
        title="work against stored energy (model)",
    )
    out.append(_save(fig, _stem(path, "work-energy")))
    for name, g, x, y, xl, yl in (
        ("si-twist", g1, TW, SI, "tau_00 [rad/m]", "spring index SI [-]"),
        ("pitch-si", g2, SI, PD, "spring index SI [-]", "pitch ratio P/d [-]"),
    ):
        fig, ax = plt.subplots(figsize=(6.4, 4.6))
        W = np.ma.masked_invalid(g["max_work"][()] * 1e3)
        cs = ax.contourf(x, y, W, levels=20, cmap="magma")
        fig.colorbar(cs, ax=ax, label="maximum work per fibre length [mJ/m]")
        bad = g["status"][()] != Status.CONVERGED
        if bad.any():
            X, Y = np.meshgrid(x, y)
            ax.plot(X[bad], Y[bad], "x", color="c", ms=4, label="no equilibrium (status recorded)")
            ax.legend(fontsize=7)
        ax.set(xlabel=xl, ylabel=yl, title=f"maximum work over ({yl.split(' [')[0]}, {xl.split(' [')[0]})")
        out.append(_save(fig, _stem(path, f"max-work-{name}")))
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    cs = ax.contourf(SI, PD, np.ma.masked_invalid(g2["stroke_at_max"][()]), levels=20, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="actuation strain at maximum work [-]")
    ax.set(xlabel="spring index SI [-]", ylabel="pitch ratio P/d [-]", title="stroke at maximum work")
    out.append(_save(fig, _stem(path, "stroke-pitch-si")))
    return out


# --- figures computed on the spot (the isotropic analysis, existence maps) ---------------------


def figure_isotropic(scene_dma, out_dir: Path) -> list[Path]:
    """Thompson's parameter against helix angle; stroke, torque and internal twist against the
    change of rigidities (B only, C only, both) for the clamped isotropic rod (model)."""
    from tcpa.solver import equilibrium

    out = []
    a = np.linspace(0.01, math.pi / 2 - 0.01, 200)
    fig, ax = plt.subplots(figsize=(6, 4.2))
    ax.plot(a, (1 + np.sin(a)) / 2, "-")
    ax.set(
        xlabel="helix angle alpha [rad]",
        ylabel="pi_1 = K / (2 sqrt(B R)) [-]",
        title="Thompson's relation (isotropic rod)",
    )
    out.append(_save(fig, out_dir / "isotropic-thompson.png"))
    from tcpa.physics.isotropic import thompson_clamped

    R = 0.5
    cl, _, _ = thompson_clamped(scene_dma, 0.4, R)
    B, C = cl.material.bending_rigidity, cl.material.torsional_rigidity
    base = equilibrium(cl, 25.0, force=R)
    ch = np.linspace(-0.3, 0.3, 25)
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))
    for lab, fb, fc in (("B changes", 1, 0), ("C changes", 0, 1), ("B and C change", 1, 1)):
        rs = [
            equilibrium(
                cl.with_values(
                    {"material.bending_rigidity": B * (1 + fb * x), "material.torsional_rigidity": C * (1 + fc * x)}
                ),
                25.0,
                force=R,
            )
            for x in ch
        ]
        stroke = [float(np.sin(r.alpha) / np.sin(base.alpha) - 1) for r in rs]
        ax[0].plot(ch * 100, stroke, label=lab)
        ax[1].plot(ch * 100, [float(r.torque) * 1e3 for r in rs], label=lab)
        ax[2].plot(ch * 100, [float(r.tau_i) for r in rs], label=lab)
    for k, yl in enumerate(("stroke (helix length change) [-]", "reaction torque [mN m]", "internal twist [rad/m]")):
        ax[k].axvspan(-30, 0, color="orange", alpha=0.1)
        ax[k].set(xlabel="change of rigidity [%]", ylabel=yl)
        ax[k].legend(fontsize=8)
    ax[1].set_title("moduli study: clamped isotropic rod at fixed load (model; orange: softening)")
    out.append(_save(fig, out_dir / "isotropic-moduli.png"))
    return out


def figure_existence(scene_dma, out_dir: Path, n: int = 61) -> Path:
    """Helix angle over (K, R) without and with coupling; the region with no helix in white."""
    from tcpa.solver import equilibrium

    free = scene_dma.with_values({"boundary.torsion": "free"})
    K = np.linspace(-4e-3, 4e-3, n)
    R = np.linspace(-1.0, 1.0, n)
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.6))
    for k, (lab, sc) in enumerate(
        (
            ("without coupling (B0)", free.with_values({"model.coupling": 0})),
            ("with coupling (B1, B_C1 = 2e-4 N m^2)", free.with_values({"coupling.B_C1": 2e-4})),
        )
    ):
        r = equilibrium(sc, 25.0, force=R[None, :], torque=K[:, None])
        A = np.ma.masked_invalid(r.alpha)
        if A.count() > 3:
            cs = ax[k].pcolormesh(R, K * 1e3, A, cmap="viridis", shading="auto")
            fig.colorbar(cs, ax=ax[k], label="helix angle alpha [rad]")
        ok = r.converged
        if ok.mean() < 0.5:  # mark the few points that have a helix
            ax[k].plot(
                np.broadcast_to(R[None, :], ok.shape)[ok],
                np.broadcast_to(K[:, None] * 1e3, ok.shape)[ok],
                ".",
                ms=2,
                color="k",
                label="equilibrium found",
            )
            ax[k].legend(fontsize=7, loc="upper left")
        ax[k].set(xlabel="axial force R [N]", ylabel="end torque K [mN m]")
        ax[k].set_title(f"{lab}\nequilibria at {ok.mean():.0%} of points (white: none)", fontsize=10)
    return _save(fig, out_dir / "existence-K-R.png")
