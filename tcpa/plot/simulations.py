"""Figures of the simulations: the DMA and isobaric tests, actuation in time, design and the
sweep."""

from __future__ import annotations

import numpy as np

from tcpa.plot import style
from tcpa.plot.style import plt
from tcpa.solver import Status

__all__ = ["FIGURES"]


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
    return [style.save(fig, style.stem(path, "stress-strain"))]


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
    out.append(style.save(fig, style.stem(path, "strain-stress")))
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
    out.append(style.save(fig, style.stem(path, "work-twist")))
    return out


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
    out = [style.save(fig, style.stem(path, "time"))]
    if "frequency_response" in f:
        g = f["frequency_response"]
        fig, ax = plt.subplots(figsize=(6.0, 4.0))
        ax.loglog(g["frequency"][()], g["amplitude"][()], "o-")
        ax.set(xlabel="frequency [Hz]", ylabel="response amplitude", title="sine sweep of the heat input")
        out.append(style.save(fig, style.stem(path, "frequency")))
    return out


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
    out.append(style.save(fig, style.stem(path, "pareto")))
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    cs = ax.contourf(PD, SI, np.where(meets, tw, np.nan), levels=20, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="tau_00* giving the stroke [rad/m]")
    if "recommended" in f:
        ax.plot(f["recommended"].attrs["pitch_ratio"], f["recommended"].attrs["spring_index"], "r*", ms=14)
    ax.set(xlabel="pitch ratio P/d [-]", ylabel="spring index SI [-]", title="twist that meets the target")
    out.append(style.save(fig, style.stem(path, "twist-map")))
    del t
    return out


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
    out.append(style.save(fig, style.stem(path, "work-energy")))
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
        out.append(style.save(fig, style.stem(path, f"max-work-{name}")))
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    cs = ax.contourf(SI, PD, np.ma.masked_invalid(g2["stroke_at_max"][()]), levels=20, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="actuation strain at maximum work [-]")
    ax.set(xlabel="spring index SI [-]", ylabel="pitch ratio P/d [-]", title="stroke at maximum work")
    out.append(style.save(fig, style.stem(path, "stroke-pitch-si")))
    return out


# --- figures computed on the spot (the isotropic analysis, existence maps) ---------------------


def _isometric(f, path, title="held lengths"):
    """Force against strain at both temperatures (passive and heated)."""
    T, e, F = f["temperature"][()], f["strain"][()], f["force"][()]
    fig, ax = plt.subplots(figsize=(5.6, 4.2))
    for j, t in enumerate(T):
        ax.plot(e, F[j], "-o", ms=3, color=f"C{j}", label=f"{t:g} C")
    ax.set(xlabel="strain (clamp reference) [-]", ylabel="force [N]", title=title)
    ax.legend(fontsize=7)
    return [style.save(fig, style.stem(path, "isometric"))]


def _predict(f, path):
    """The a priori prediction (nothing fitted) of the scene's protocol."""
    if style.plain(f["apriori"].attrs["protocol"]) == "isometric":
        return _isometric(f, path, "a priori, nothing fitted: held lengths")
    return _simulate_dma(f, path)


#: The figures of each result kind this module draws.
FIGURES = {
    "simulate-isometric": _isometric,
    "predict": _predict,
    "simulate-dma": _simulate_dma,
    "simulate-isobaric": _simulate_isobaric,
    "simulate-actuation": _actuation,
    "design": _design,
    "sweep": _sweep,
}
