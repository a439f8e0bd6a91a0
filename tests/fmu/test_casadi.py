"""CasADi's FMU import (DaeBuilder, Model Exchange) uses ies.fmu: the right-hand side at the
nominal point is an equilibrium and CasADi's Jacobians, which it takes from
fmi2GetDirectionalDerivative and the published ModelStructure, equal the spec's partials
(plant-model.md section 6.2)."""
import zipfile

import numpy as np
import pytest

ca = pytest.importorskip("casadi")


@pytest.fixture(scope="module")
def dae(ies_fmu, tmp_path_factory):
    d = tmp_path_factory.mktemp("ies_casadi")
    with zipfile.ZipFile(ies_fmu) as z:
        z.extractall(d)
    return ca.DaeBuilder("ies", str(d))


def test_casadi_imports_the_model_exchange_interface(dae):
    xs, us = dae.x(), dae.u()
    assert len(xs) == 23 and xs[0] == "I_f" and xs[-1] == "t_br"
    assert us == ["G_ff", "G_fm", "G_ab", "N_ec", "G_ec", "G_stu", "P_bar", "t_a", "S_ra", "P_d", "Q_o"]
    f = dae.create("f", ["x", "u"], ["ode"])
    x0 = np.array([dae.start(n) for n in xs], dtype=float)
    u0 = np.array([dae.start(n) for n in us], dtype=float)
    ode = np.array(f(x0, u0)).ravel()
    assert np.max(np.abs(ode) / np.maximum(np.abs(x0), 1.0)) < 1e-10
    jac = f.factory("J", ["x", "u"], ["jac:ode:x", "jac:ode:u"])
    a, b = (np.array(m) for m in jac(x0, u0))
    ix = {n: i for i, n in enumerate(xs)}
    iu = {n: i for i, n in enumerate(us)}
    expected_a = {("I_f", "I_f"): -1.25, ("I_f", "G_H2"): 1331, ("G_H2", "G_H2"): -0.2,
                  ("P_mtf", "P_mtf"): -0.05, ("t_c", "t_c"): -0.8333, ("I_ba", "I_ba"): -1.25,
                  ("t_br", "t_re"): -2.766e-4, ("t_br", "t_br"): -7.904e-5}
    for (row, col), value in expected_a.items():
        assert a[ix[row], ix[col]] == pytest.approx(value, rel=2e-3), (row, col)
    expected_b = {("G_H2", "G_ff"): 37.4, ("P_mtf", "G_fm"): 875, ("I_ba", "P_bar"): 3.287,
                  ("t_br", "t_a"): 7.904e-5, ("C_sth", "G_stu"): 50.16}
    for (row, col), value in expected_b.items():
        assert b[ix[row], iu[col]] == pytest.approx(value, rel=2e-3), (row, col)
    # Exact zeros where the model has no dependency (spec: u_f acts only on fast states).
    assert b[ix["t_br"], iu["G_ff"]] == 0.0
    assert a[ix["C_soc"], ix["t_br"]] == 0.0
