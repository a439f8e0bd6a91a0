"""Replays a closed-loop run of `ies run` through FMPy and compares the plant trajectories.

The harness holds every input over [t_k, t_k+1) (zero-order hold at the 5 s communication
points). This script rebuilds exactly that input from the run's CSV (the columns named as the
FMU's inputs u, z and w), as an FMPy input array in which every value appears twice, at the
start and at the end of its interval: FMPy then sees a step at each t_k and, in
co-simulation, applies the value after the step (`after_event`), never an interpolation.
`simulate_fmu` runs the same FMU on the same communication grid, and every state, P_sl and
unit quantity it records is compared with the harness's value at the same time.

Usage (the full day is the documented command):

    ies run --problems schedule --out results/case1       # or P1..P4
    python tests/harness/replay_fmpy.py target/fmu/ies.fmu results/case1/schedule.csv

Prints the worst relative error per variable group and exits non-zero above --rtol (1e-9).
"""
import argparse
import sys

import numpy as np
from fmpy import read_model_description, simulate_fmu

#: Relative error floor: |a - b| / max(|a|, |b|, FLOOR) (values that are zero in both).
FLOOR = 1e-12


def read_run(csv_path):
    """The run's CSV as a structured array (column names kept as written)."""
    return np.genfromtxt(csv_path, delimiter=",", names=True, deletechars="", dtype=float,
                         encoding="utf-8")


def input_signals(run, md):
    """The step-wise input array: rows (t_k, v_k) and (t_k+1, v_k) for every interval."""
    names = [v.name for v in md.modelVariables if v.causality == "input"]
    missing = [n for n in names if n not in run.dtype.names]
    if missing:
        raise SystemExit(f"the run's CSV lacks the FMU inputs {missing}")
    types = {v.name: v.type for v in md.modelVariables}
    t = run["time"]
    n = len(t) - 1  # the last record has no action of its own
    dtype = [("time", np.float64)] + [
        (name, np.int32 if types[name] == "Integer" else np.float64) for name in names
    ]
    signals = np.zeros(2 * n, dtype=dtype)
    signals["time"][0::2] = t[:-1]
    signals["time"][1::2] = t[1:]
    for name in names:
        v = run[name][:-1]
        if types[name] == "Integer":
            v = np.rint(v).astype(np.int32)
        signals[name][0::2] = v
        signals[name][1::2] = v
    return signals, names


def compared_variables(run, md):
    """Outputs of the FMU that the run recorded: states, P_sl, unit quantities."""
    return [v.name for v in md.modelVariables
            if v.causality == "output" and v.name in run.dtype.names]


def replay(fmu_path, csv_path):
    """Replays the run; returns (times, {name: (harness, fmpy)})."""
    md = read_model_description(fmu_path)
    run = read_run(csv_path)
    signals, _ = input_signals(run, md)
    outputs = compared_variables(run, md)
    t = run["time"]
    step = float(t[1] - t[0])
    result = simulate_fmu(
        fmu_path,
        fmi_type="CoSimulation",
        start_time=float(t[0]),
        stop_time=float(t[-1]),
        output_interval=step,
        input=signals,
        output=outputs,
    )
    if len(result) != len(t) or np.max(np.abs(result["time"] - t)) > 1e-9 * max(1.0, t[-1]):
        raise SystemExit(f"FMPy's grid ({len(result)} points) is not the run's ({len(t)})")
    return t, {name: (run[name], result[name]) for name in outputs}


def relative_errors(pairs, start=0):
    """Worst relative error per variable from record `start` on."""
    worst = {}
    for name, (a, b) in pairs.items():
        a, b = a[start:], b[start:]
        scale = np.maximum(np.maximum(np.abs(a), np.abs(b)), FLOOR)
        worst[name] = float(np.max(np.abs(a - b) / scale))
    return worst


def state_names(fmu_path):
    """The FMU's outputs that publish the plant's states x1..x23."""
    md = read_model_description(fmu_path)
    return {v.name for v in md.modelVariables
            if v.causality == "output" and (v.description or "").startswith("State x")}


def compare(fmu_path, csv_path):
    """Worst relative error per variable: states over every record, the other outputs from
    t_1 on (the first record is read before the harness set any input, so its algebraic
    outputs are the FMU's start values, while FMPy applies the inputs at initialization)."""
    t, pairs = replay(fmu_path, csv_path)
    states = state_names(fmu_path)
    worst = relative_errors({k: v for k, v in pairs.items() if k in states}, start=0)
    worst.update(relative_errors({k: v for k, v in pairs.items() if k not in states}, start=1))
    return t, worst, states


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fmu", help="ies.fmu")
    parser.add_argument("csv", help="a run's time series (<controller>.csv of `ies run`)")
    parser.add_argument("--rtol", type=float, default=1e-9)
    args = parser.parse_args(argv)
    t, worst, states = compare(args.fmu, args.csv)
    print(f"{len(t)} points, {t[0]:g} s to {t[-1]:g} s, {len(worst)} variables compared "
          f"({len(states)} states)")
    for group, names in (("states", states), ("outputs", set(worst) - states)):
        name, err = max(((n, worst[n]) for n in names), key=lambda kv: kv[1])
        print(f"worst relative error, {group}: {err:.3e} ({name})")
    err = max(worst.values())
    if err > args.rtol:
        print(f"FAIL: above {args.rtol:g}", file=sys.stderr)
        return 1
    print(f"OK: within {args.rtol:g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
