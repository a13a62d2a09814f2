"""The paper's figures that come from the model alone: the isotropic analysis (Thompson's
helices) and where helical equilibria exist."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from tcpa.plot import style
from tcpa.plot.style import plt

__all__ = ["figure_existence", "figure_isotropic"]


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
    out.append(style.save(fig, out_dir / "isotropic-thompson.png"))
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
    out.append(style.save(fig, out_dir / "isotropic-moduli.png"))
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
    return style.save(fig, out_dir / "existence-K-R.png")
