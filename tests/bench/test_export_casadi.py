"""An EMPC instance exported by `ies bench --export` is the same NLP for CasADi + IPOPT on
ies.fmu as for our engine: IPOPT, started from the exported initial guess, reaches the engine's
optimal cost to 1e-6 relative (fast agent 1 of Table 3, N = 4)."""
import copy
import json
import subprocess

import pytest

pytest.importorskip("casadi")

import casadi_ipopt  # noqa: E402  (tests/bench is on sys.path through this file's directory)


@pytest.fixture(scope="module")
def instance(ies_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("bench_export")
    subprocess.run(
        [str(ies_bin), "bench", "--export", str(out), "--kinds", "fast1", "--horizon", "4"],
        check=True,
        capture_output=True,
    )
    return json.loads((out / "fast1.json").read_text())


@pytest.fixture(scope="module")
def plant(ies_fmu):
    return casadi_ipopt.Plant(ies_fmu)


def test_ipopt_reaches_the_engines_optimum(instance, plant):
    assert instance["format"] == casadi_ipopt.FORMAT
    assert instance["solution"]["status"] == "Converged"
    assert instance["model"]["states"] == [0, 1, 2, 3, 4, 15, 17]
    result = casadi_ipopt.solve(instance, plant, repeats=1)
    assert result["success"], result["status"]
    # The optimum is well below the guess, so agreeing on it is not agreeing on the start.
    assert result["cost"] < instance["guess"]["cost"] - 1.0
    assert result["cost_rel_diff"] < 1e-6, (result["cost"], instance["solution"]["plan"]["cost"])


def test_the_comparison_sees_a_different_nlp(instance, plant):
    # Tightening the rate limits changes the optimum: the check is not blind to the NLP.
    other = copy.deepcopy(instance)
    for r in other["rate_limits"]:
        r["min"], r["max"] = 0.1 * r["min"], 0.1 * r["max"]
    result = casadi_ipopt.solve(other, plant, repeats=1)
    assert result["cost_rel_diff"] > 1e-4


def test_mismatched_variables_are_refused(instance, plant):
    other = copy.deepcopy(instance)
    other["variables"]["x"][0] = "not_a_state"
    with pytest.raises(ValueError, match="FMU states"):
        casadi_ipopt.Nlp(other, plant)
