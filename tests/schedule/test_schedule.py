"""`ies schedule --case N --json`: the day-ahead plan's keys and sane values."""
import json
import math
import subprocess


def schedule(ies_bin, *args):
    proc = subprocess.run([str(ies_bin), "schedule", *map(str, args)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return proc


def test_case_1_plan_has_the_keys_and_sane_values(ies_bin, tmp_path):
    png = tmp_path / "plan.png"
    plan = json.loads(schedule(ies_bin, "--case", "1", "--json", "--plot", png).stdout)
    assert plan["case"] == 1 and plan["capacity"] == 0.25
    for key in ["baseline_kw", "z", "soc_ref", "sot_ref"]:
        assert len(plan[key]) == 24, key
    assert all(math.isfinite(v) and v >= 0.0 for v in plan["baseline_kw"])
    assert all(len(z) == 4 and set(z) <= {0, 1} for z in plan["z"])
    assert plan["z_names"] == ["z_fc", "z_ma", "z_ec", "z_st"]
    for key in ["soc_ref", "sot_ref"]:
        assert all(0.0 <= v <= 1.0 for v in plan[key]), key
    # The hourly inputs the plan was made on, and the seed's realization beside them.
    for key in ["t_a", "s_ra", "p_d", "q_o", "xi_day_ahead", "p_se", "p_cm", "comfort_band"]:
        assert len(plan["inputs"][key]) == 24, key
    assert all(abs(x) <= 0.25 + 1e-12 for x in plan["inputs"]["xi_day_ahead"])
    assert len(plan["realized"]["t_a"]) == 24
    # The MILP's figures.
    assert math.isfinite(plan["objective"])
    assert 0.0 <= plan["mip_gap"] <= 1e-2
    assert plan["solve_ms"] > 0.0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_case_2_offers_no_capacity_and_seed_changes_only_the_realization(ies_bin):
    a = json.loads(schedule(ies_bin, "--case", "2", "--json", "--seed", "1").stdout)
    b = json.loads(schedule(ies_bin, "--case", "2", "--json", "--seed", "2").stdout)
    assert a["capacity"] == 0.0
    assert all(x == 0.0 for x in a["inputs"]["xi_day_ahead"])
    assert a["baseline_kw"] == b["baseline_kw"] and a["z"] == b["z"]
    assert a["realized"]["t_a"] != b["realized"]["t_a"]


def test_case_3_needs_a_capacity_of_its_sweep(ies_bin):
    plan = json.loads(schedule(ies_bin, "--case", "3", "--capacity", "0.15", "--json").stdout)
    assert plan["capacity"] == 0.15
    proc = subprocess.run([str(ies_bin), "schedule", "--case", "3", "--capacity", "0.12"],
                          capture_output=True, text=True)
    assert proc.returncode != 0 and "runs capacities" in proc.stderr
