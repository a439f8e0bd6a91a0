"""compare_snapshots.py: wall-clock times are left out of the comparison, everything else counts."""

import json

from compare_snapshots import compare_csvs, compare_exports, is_timing


def snapshot(root, solve_ms, cost, solve_time, power):
    (root / "bench").mkdir(parents=True)
    doc = {"kind": "fast1", "time_s": 600.0, "solution": {"solve_ms": solve_ms, "plan": {"cost": cost}}}
    (root / "bench" / "fast1.json").write_text(json.dumps(doc))
    run = root / "run" / "seed_1"
    run.mkdir(parents=True)
    (run / "P1.csv").write_text(f"time,P_sl,solve_time_s:slow\n0,{power},{solve_time}\n")


def test_timings_are_ignored_and_values_are_not(tmp_path):
    snapshot(tmp_path / "a", 12.5, -3.25, 0.41, 350.0)
    snapshot(tmp_path / "b", 19.0, -3.25, 0.57, 350.0)
    snapshot(tmp_path / "c", 12.5, -3.5, 0.41, 350.5)
    assert compare_exports(tmp_path / "a", tmp_path / "b", set()) == 0
    assert compare_csvs(tmp_path / "a", tmp_path / "b") == 0
    assert compare_exports(tmp_path / "a", tmp_path / "c", set()) == 1
    assert compare_exports(tmp_path / "a", tmp_path / "c", {"fast1"}) == 0
    assert compare_csvs(tmp_path / "a", tmp_path / "c") == 1


def test_timing_names():
    for name in ["solve_ms", "solve_time_s:fast1", "wall_time_s", "elapsed_ms"]:
        assert is_timing(name), name
    for name in ["time_s", "time", "P_sl", "sqp_iterations", "t_ms_ref"]:
        assert not is_timing(name), name
