"""`ies model --json` checked with independent tools (numpy) and the paper's tables."""
import json
import subprocess

import numpy as np
import pytest


@pytest.fixture(scope="module")
def report(ies_bin):
    out = subprocess.run([ies_bin, "model", "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


TABLE_1 = {
    "P_pv": 44, "P_fc": 40, "P_mt": 80, "P_cp": 12.6, "P_pmp": 13.9, "Q_ab": 75, "Q_ec": 50,
    "Q_sl": 125, "t_ab": 7, "t_ec": 7, "t_sl": 7, "t_cp": 7, "t_re": 12, "t_hp": 12, "P_sl": 80,
}


def test_nominal_point_is_table_1(report):
    nominal = report["nominal"]
    for name, value in TABLE_1.items():
        assert nominal[name] == pytest.approx(value, rel=1e-3), name
    assert abs(nominal["P_ba"]) < 1e-9 and abs(nominal["Q_st"]) < 1e-9


def matrix(report, name):
    m = report["jacobian"][name]
    return np.array(m["data"]), m["rows"], m["columns"]


def test_eigen_time_constants_agree_with_numpy(report):
    """Participation-factor time constants recomputed with numpy's eigensolver."""
    a, rows, _ = matrix(report, "A")
    active = [j for j in range(a.shape[1]) if np.any(a[:, j] != 0.0)]
    sub = a[np.ix_(active, active)]
    lam, v = np.linalg.eig(sub)
    w = np.linalg.inv(v)  # rows are left eigenvectors, w @ v = I
    participation = np.abs(v * w.T)
    for r, i in enumerate(active):
        k = int(np.argmax(participation[r]))
        expected = -1.0 / lam[k].real
        got = report["time_constants"][rows[i]]["eigen"]
        assert got == pytest.approx(expected, rel=1e-6), rows[i]


# Typical magnitudes of zero-nominal variables (spec section 6.1).
TYPICAL = {"P_mtf": 10, "t_abf": 1, "t_abw": 1, "t_abt": 1, "v_cap": 0.01, "I_ba": 50,
           "G_stu": 1, "P_bar": 40}


def scaled(report, name):
    m, rows, cols = matrix(report, name)
    nominal = report["nominal"]
    s = np.array([TYPICAL[c] if c in TYPICAL else abs(nominal[c]) or 1.0 for c in cols])
    return np.abs(m) * s, rows


def test_nominal_sparsity_has_the_specs_65_edges(report):
    """Spec section 6.2: 31 off-diagonal entries in A, 18 in B, 9 in C, 7 in D at the nominal
    point, with the scaled relative threshold of section 6.1 over whole rows of [A B], [C D]."""
    counts = {}
    for left, right in (("A", "B"), ("C", "D")):
        l, rows = scaled(report, left)
        r, _ = scaled(report, right)
        top = np.maximum(l.max(axis=1), r.max(axis=1))[:, None]
        l_edges = l > 1e-6 * top
        if left == "A":
            np.fill_diagonal(l_edges, False)
        counts[left] = int(l_edges.sum())
        counts[right] = int((r > 1e-6 * top).sum())
    assert counts == {"A": 31, "B": 18, "C": 9, "D": 7}
