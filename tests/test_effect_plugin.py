"""An effect written outside the package: registered without editing tcpa/, it is compiled into
the kernel and into the reference equations. An extra bending rigidity dB must give exactly the
scene with B + dB, under all four boundary conditions."""

import numpy as np
import pytest

import tcpa
from tcpa.effects import Couples, Effect, registered
from tcpa.model import build_model
from tcpa.reference import balance_residual

from conftest import CONFIGS

DB = 7.5e-5  # [N m^2]


def extra_bending_formula(k, t, i, dB, kappa_p):
    dk = k - kappa_p
    return 0.5 * dB * dk * dk, dB * dk, 0.0, 0.0, dB, 0.0, 0.0, 0.0, 0.0, 0.0


class ExtraBending(Effect):
    """U = 1/2 dB (kappa - kappa_p)^2: a second bending rigidity."""

    name = "extra_bending"
    kind = "strain"
    model_md = "(test) section 2, U_B with B -> dB"
    fields = {}
    rows = ("DB", "KP")
    provides = {"DB": lambda ctx: DB}
    outputs = ("e", "gk", "hkk")
    internal_twist_explicit = False
    formula = staticmethod(extra_bending_formula)

    def couples(self, ctx, kappa, tau, tau_i):
        return Couples(M=DB * (kappa - ctx.rest.kappa_p))


@pytest.fixture
def plugin():
    with registered(ExtraBending) as eff:
        yield eff


@pytest.mark.parametrize("axial", ["force", "displacement"])
@pytest.mark.parametrize("end", ["free", "clamped"])
def test_extra_bending_equals_a_stiffer_bending_rigidity(plugin, axial, end):
    base = {"boundary.axial": axial, "boundary.torsion": end, "coupling.B_C1": 2e-4, "model.softening": ["amorphous"]}
    sc = tcpa.load_scene(CONFIGS / "dma.toml", {**base, "model.extra": ["extra_bending"]})
    B = sc.material.bending_rigidity
    ref = tcpa.load_scene(CONFIGS / "dma.toml", {**base, "material.bending_rigidity": B + DB})
    m = build_model(sc)
    assert "extra_bending" in m.effect_names and "extra_bending" in m.term_names
    assert "DB" in m.kernel.layout.names
    T = np.array([[25.0], [62.0]])
    kw = dict(force=np.linspace(0.0, 1.5, 7)) if axial == "force" else dict(strain=np.linspace(0.0, 0.15, 7))
    a = tcpa.equilibrium(m, T, **kw, tol=1e-13)
    b = tcpa.equilibrium(ref, T, **kw, tol=1e-13)
    assert a.converged.all() and b.converged.all()
    for q in ("alpha", "l", "tau_i", "strain", "force", "torque"):
        np.testing.assert_allclose(getattr(a, q), getattr(b, q), rtol=1e-10, atol=1e-12, err_msg=q)
    # The reference equations see the plugin too (its couples), and hold at its solution.
    for j in range(7):
        assert balance_residual(m, 62.0, a.alpha[1, j], a.l[1, j], a.tau_i[1, j], force=a.force[1, j],
                                torque=a.torque[1, j]) < 1e-9


def test_a_plugin_that_no_scene_names_changes_nothing(plugin):
    sc = tcpa.load_scene(CONFIGS / "dma.toml")
    assert "extra_bending" not in build_model(sc).effect_names


def test_an_unregistered_effect_is_a_scene_error():
    sc = tcpa.load_scene(CONFIGS / "dma.toml", {"model.extra": ["no_such_effect"]})
    with pytest.raises(tcpa.SceneError, match="no_such_effect"):
        build_model(sc)
