"""Benchmark (not a test): 24 h of the plant at 5 s communication steps driven by fmpy.

Run by `cargo xtask bench-fmu`, or directly:
    .venv/bin/python tests/fmu/bench_fmpy.py target/fmu/ies.fmu [stop_time] [step]
The inputs follow the same profile as the Rust driver in xtask/src/bench.rs.
"""
import math
import shutil
import sys
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def input_at(start, i, is_disturbance, t):
    period = 86400.0 if is_disturbance else 3600.0
    s = math.sin(2.0 * math.pi * t / period + i)
    if start == 0.0:
        return 0.2 * abs(s) * (20.0 if i == 6 else 1.0)
    return start * (1.0 + 0.05 * s)


def main():
    fmu = sys.argv[1]
    stop_time = float(sys.argv[2]) if len(sys.argv) > 2 else 86400.0
    step = float(sys.argv[3]) if len(sys.argv) > 3 else 5.0
    md = read_model_description(fmu)
    inputs = []
    n_u = 0
    for v in md.modelVariables:
        if v.causality == "input" and v.type == "Real":
            is_dist = v.valueReference >= 7
            idx = v.valueReference - 7 if is_dist else v.valueReference
            inputs.append((v.valueReference, float(v.start), idx, is_dist))
            n_u += 1
    outputs = [v.valueReference for v in md.modelVariables
               if v.causality == "output" and (100 <= v.valueReference < 123 or v.valueReference == 200)]
    unzipdir = extract(fmu)
    try:
        started = time.perf_counter()
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0, stopTime=stop_time)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        vrs = [i[0] for i in inputs]
        steps = int(round(stop_time / step))
        y = None
        for k in range(steps):
            t = k * step
            slave.setReal(vrs, [input_at(s, i, d, t) for (_, s, i, d) in inputs])
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=step)
            y = slave.getReal(outputs)
        slave.terminate()
        slave.freeInstance()
        elapsed = time.perf_counter() - started
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    print(f"fmpy (FMU2Slave): {steps} steps of {step} s ({stop_time / 3600} h simulated) in {elapsed:.3f} s wall; "
          f"final t_br = {y[-2]:.4f} degC, P_sl = {y[-1]:.3f} kW")


if __name__ == "__main__":
    main()
