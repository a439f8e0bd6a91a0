"""`ies run` through the FMU, replayed through FMPy: the same plant trajectory to 1e-9.

A one-hour run of the day-ahead plan (the full day: see replay_fmpy.py's docstring).
"""
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import replay_fmpy  # noqa: E402


@pytest.fixture(scope="module")
def one_hour_run(ies_bin, ies_fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    subprocess.run(
        [str(ies_bin), "run", "--problems", "schedule", "--hours", "1",
         "--fmu", str(ies_fmu), "--out", str(out)],
        check=True,
        stderr=subprocess.DEVNULL,
    )
    # The one realization's folder: <out>/seed_<seed>.
    (realization,) = out.glob("seed_*")
    return realization


def test_replay_matches_the_harness(one_hour_run, ies_fmu):
    t, worst, states = replay_fmpy.compare(str(ies_fmu), str(one_hour_run / "schedule.csv"))
    assert len(t) == 721 and t[-1] == 3600.0
    assert len(states) == 23
    assert "P_sl" in worst and "t_br" in worst
    bad = {k: v for k, v in worst.items() if v > 1e-9}
    assert not bad, f"FMPy vs harness above 1e-9 relative: {bad}"


def test_the_comparison_sees_a_one_step_input_shift(one_hour_run, ies_fmu):
    """Inputs applied one step late (a wrong hold) must fail the 1e-9 check."""
    md = replay_fmpy.read_model_description(str(ies_fmu))
    run = replay_fmpy.read_run(one_hour_run / "schedule.csv")
    late = run.copy()
    for v in md.modelVariables:
        if v.causality == "input":
            late[v.name][1:] = run[v.name][:-1]
    signals, _ = replay_fmpy.input_signals(late, md)
    outputs = ["t_br", "C_soc", "P_sl"]
    result = replay_fmpy.simulate_fmu(
        str(ies_fmu), fmi_type="CoSimulation", start_time=0.0, stop_time=3600.0,
        output_interval=5.0, input=signals, output=outputs)
    worst = replay_fmpy.relative_errors(
        {n: (run[n], result[n]) for n in outputs}, start=1)
    assert max(worst.values()) > 1e-6, worst


def test_summary_of_the_run(one_hour_run):
    s = json.loads((one_hour_run / "summary.json").read_text())
    p = s["problems"]["schedule"]
    assert s["case"] == 1 and s["capacity"] == 0.25 and s["hours"] == 1.0
    # E_glb is the paper's combination of the three indices.
    assert p["E_glb"] == pytest.approx(0.05 * p["E_p"] + 3.5 * p["E_t"] - 10 * p["E_e"])
    # E_p is the sum of |P_sl - instruction| over the samples after t0.
    run = replay_fmpy.read_run(one_hour_run / "schedule.csv")
    e_p = np.sum(np.abs(run["P_sl"][1:] - run["instruction"][1:]))
    assert p["E_p"] == pytest.approx(e_p, rel=1e-12)
