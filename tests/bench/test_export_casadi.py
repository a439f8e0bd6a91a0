"""An EMPC instance exported by `ies bench --export` is the same NLP for CasADi + IPOPT on
ies.fmu as for our engine: IPOPT, started from the exported initial guess, reaches the engine's
optimal cost to 1e-6 relative (fast agent 1 of Table 3, N = 4; the supervisory upper layer,
N = 1)."""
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


def test_pinned_inputs_are_constants_of_the_nlp(instance, plant):
    # An input pinned by its bounds (a unit that is off) is not a variable: IPOPT's finite
    # differences of the FMU's derivatives cannot step it out of range.
    other = copy.deepcopy(instance)
    n, i = other["horizon"], 0
    pinned = [u[i] for u in other["guess"]["u"]]
    for k in range(n):
        other["u_min"][k][i] = other["u_max"][k][i] = pinned[k]
    full, reduced = casadi_ipopt.Nlp(instance, plant), casadi_ipopt.Nlp(other, plant)
    assert full.w.numel() - reduced.w.numel() == n
    result = casadi_ipopt.solve_with(other, plant, repeats=1, hessian="exact")
    assert result["success"], result["status"]
    assert [u[i] for u in result["u"]] == pinned
    assert len(result["u"][0]) == len(instance["u_min"][0])


def test_the_hessian_policies(instance, plant):
    auto = casadi_ipopt.solve_with(instance, plant, repeats=1, hessian="auto")
    assert auto["hessian"] == "exact" and auto["success"] and auto["tried"] == []
    fastest = casadi_ipopt.solve_with(instance, plant, repeats=1, hessian="fastest")
    assert fastest["success"]
    (other,) = fastest["tried"]
    assert {fastest["hessian"], other["hessian"]} == {"exact", "limited-memory"}
    if other["success"]:
        assert fastest["median_ms"] <= other["median_ms"]
    for r in (auto, fastest):
        assert r["cost_rel_diff"] < 1e-6, (r["cost"], instance["solution"]["plan"]["cost"])
    with pytest.raises(ValueError, match="Hessian"):
        casadi_ipopt.solve_with(instance, plant, repeats=1, hessian="newton")


def test_mismatched_variables_are_refused(instance, plant):
    other = copy.deepcopy(instance)
    other["variables"]["x"][0] = "not_a_state"
    with pytest.raises(ValueError, match="FMU states"):
        casadi_ipopt.Nlp(other, plant)


@pytest.fixture(scope="module")
def layer_instances(ies_bin, tmp_path_factory):
    """The upper layer and the slow EMPC at N = 1 from the cold guess (one export: one
    day-ahead plan)."""
    out = tmp_path_factory.mktemp("bench_export_layers")
    subprocess.run(
        [str(ies_bin), "bench", "--export", str(out), "--kinds", "upper_cold,slow_cold",
         "--horizon", "1"],
        check=True,
        capture_output=True,
    )
    return {k: json.loads((out / f"{k}_cold.json").read_text()) for k in ("upper", "slow")}


@pytest.fixture(scope="module")
def run_instances(ies_bin, ies_fmu, tmp_path_factory):
    """The upper layer's call of a P2 closed loop and the slow EMPC's call of a P1 closed loop
    (through ies.fmu, ten minutes before the instance), N = 2, each with its controller's warm
    start, at 11:30. On the default day (the nominal export committed in every hour) IPOPT
    fails on some of these instances at 12:30, 13:30, 14:30 and 15:30 (measured): at 12:30 the
    storage flow G_stu converges onto its lower bound 0, the backward stencil of CasADi's finite
    differences steps below it, the FMU clamps that with fmi2Warning, which CasADi takes as a
    failed evaluation (the exact Hessian ends with Invalid_Number_Detected), and the
    limited-memory Hessian stops at its 1000 iterations on the slow EMPC; casadi_ipopt.py
    describes both limitations. At 10:30 and 11:30 all four solves reach the engine's optimum."""
    out = tmp_path_factory.mktemp("bench_export_runs")
    subprocess.run(
        [str(ies_bin), "bench", "--export", str(out), "--kinds", "upper,slow", "--horizon", "2",
         "--time", "41400", "--fmu", str(ies_fmu)],
        check=True,
        capture_output=True,
    )
    return {k: json.loads((out / f"{k}.json").read_text()) for k in ("upper", "slow")}


@pytest.mark.parametrize("hessian", ["exact", "limited-memory"])
@pytest.mark.parametrize("kind", ["upper", "slow"])
def test_ipopt_from_a_closed_loops_warm_start_reaches_the_engines_optimum(
        run_instances, plant, kind, hessian):
    inst = run_instances[kind]
    assert inst["guess_kind"] == "warm start"
    assert inst["solution"]["status"] == "Converged"
    guess = inst["guess"]
    # The warm start is the controller's shifted plan, not the applied input held.
    held = [min(max(v, lo), hi) for v, lo, hi in zip(inst["u_prev"], inst["u_min"][0], inst["u_max"][0])]
    assert any(abs(a - b) > 1e-6 for a, b in zip(guess["u"][-1], held)), (guess["u"], held)
    assert guess["x"][0] == inst["x0"]
    nlp = casadi_ipopt.Nlp(inst, plant)
    at = float(casadi_ipopt.ca.Function("f", [nlp.w], [nlp.f])(nlp.w0))
    assert at == pytest.approx(guess["cost"], rel=1e-9)
    result = casadi_ipopt.solve(inst, plant, repeats=1, hessian=hessian, tol=1e-8)
    assert result["success"], result["status"]
    assert result["cost_rel_diff"] < 1e-6, (result["cost"], inst["solution"]["plan"]["cost"])


def test_ipopt_reaches_the_upper_layers_optimum(layer_instances, plant):
    """The supervisory upper layer (whole plant, y_sp as an auxiliary decision bounded by the
    comfort band, J_2 = alpha_2 (t_br - y_sp)^2), N = 1: IPOPT from the exported guess reaches
    the engine's cost. The problem is flat (both solvers need hundreds of iterations): at
    IPOPT's tolerance 1e-7 (about 400 iterations, seconds) the costs agree to 1e-8; at 1e-6
    IPOPT stops 2e-6 above the engine's optimum."""
    inst = layer_instances["upper"]
    assert inst["model"]["aux"] == ["y_sp"]
    assert len(inst["model"]["states"]) == 23 and len(inst["model"]["inputs"]) == 7
    assert len(inst["u_min"][0]) == 8
    band = (inst["u_min"][0][7], inst["u_max"][0][7])
    assert any(s.get("minus", {}) and s["minus"]["kind"] == "aux" for s in inst["costs"][0]["squares"])
    result = casadi_ipopt.solve(inst, plant, repeats=1, tol=1e-7)
    assert result["success"], result["status"]
    assert result["cost"] < inst["guess"]["cost"] - 0.1
    assert result["cost_rel_diff"] < 1e-6, (result["cost"], inst["solution"]["plan"]["cost"])
    y_sp = result["u"][0][7]
    assert band[0] - 1e-6 <= y_sp <= band[1] + 1e-6
    # The objective reads the set-point: without it in the comfort square, the same point
    # costs alpha_2 t_br^2 more (about 10 * 22^2).
    other = copy.deepcopy(inst)
    for s in other["costs"][0]["squares"]:
        s.pop("minus", None)
    nlp, dropped = casadi_ipopt.Nlp(inst, plant), casadi_ipopt.Nlp(other, plant)
    at = lambda n: float(casadi_ipopt.ca.Function("f", [n.w], [n.f])(n.w0))  # noqa: E731
    assert at(nlp) == pytest.approx(inst["guess"]["cost"], rel=1e-9)
    assert at(dropped) - at(nlp) > 1000.0


def test_ipopt_reaches_the_slow_empcs_optimum(layer_instances, plant):
    """The slow EMPC (eq. 11): five slow states by RK4, the other 18 as algebraic NLP variables
    at steady state (11c, the FMU's own derivatives), N = 1: IPOPT from the exported guess
    reaches the engine's cost."""
    inst = layer_instances["slow"]
    model = inst["model"]
    assert model["type"] == "steady_state_rk4"
    assert model["states"] == [16, 18, 19, 20, 22] and len(model["algebraic"]) == 18
    nlp = casadi_ipopt.Nlp(inst, plant)
    at = lambda n, w: float(casadi_ipopt.ca.Function("f", [n.w], [n.f])(w))  # noqa: E731
    g = casadi_ipopt.ca.Function("g", [nlp.w], [nlp.g])
    # At the guess, the exported algebraic states solve the FMU's steady-state equations and
    # the costs agree: the same model and objective on both sides.
    assert at(nlp, nlp.w0) == pytest.approx(inst["guess"]["cost"], rel=1e-9)
    steady = g(nlp.w0).full().ravel()[:18]
    assert max(abs(steady)) < 1e-6, steady
    result = casadi_ipopt.solve(inst, plant, repeats=1, tol=1e-6)
    assert result["success"], result["status"]
    assert result["cost"] < inst["guess"]["cost"] - 1.0
    assert result["cost_rel_diff"] < 1e-6, (result["cost"], inst["solution"]["plan"]["cost"])
