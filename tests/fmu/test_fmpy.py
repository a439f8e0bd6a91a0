"""ies.fmu through fmpy, an independent FMI importer: validation, a 24 h simulation driven by an
input file, FMU-state rollback and serialization, and Model Exchange integrated by CVode
against our Co-Simulation stepping."""
import math
import subprocess
import sys

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu
from fmpy_cleanup import private_tmp_per_test  # noqa: F401 (autouse: extracted FMUs removed)

PY = sys.executable
STATES = ["I_f", "G_H2", "p_O2", "p_H2O", "p_H2", "P_mtf", "t_abf", "t_abw", "t_abt", "t_c",
          "t_cs", "t_cwm", "t_e", "t_es", "t_ewm", "v_cap", "C_soc", "I_ba", "C_sot", "C_stc",
          "C_sth", "t_re", "t_br"]


def test_fmpy_validate_reports_no_problem(ies_fmu):
    assert validate_fmu(str(ies_fmu)) == []
    out = subprocess.run([PY, "-m", "fmpy", "validate", str(ies_fmu)],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "No problems found" in out.stdout


def test_fmpy_simulates_24_h_with_an_input_file(ies_fmu, tmp_path):
    # Hourly day profiles (sun, ambient temperature, battery dispatch, storage mode), held
    # between rows by fmpy's input interpolation.
    hours = np.arange(0, 25)
    t = hours * 3600.0
    s_ra = np.clip(900.0 * np.sin(np.pi * (hours - 5) / 15.0), 0.0, None) * ((hours >= 5) & (hours <= 20))
    t_a = 30.0 + 3.0 * np.sin(2 * np.pi * (hours - 9) / 24.0)
    p_bar = np.where((hours >= 16) & (hours < 20), 20.0, np.where(hours < 6, -15.0, 0.0))
    g_stu = np.where((hours >= 12) & (hours < 16), 0.5, 0.0)
    z_st = np.where(hours >= 12, 1, 0)
    csv = tmp_path / "input.csv"
    with csv.open("w") as f:
        f.write("time,S_ra,t_a,P_bar,G_stu,z_st\n")
        for row in zip(t, s_ra, t_a, p_bar, g_stu, z_st):
            f.write(",".join(str(v) for v in row[:-1]) + f",{int(row[-1])}\n")
    out_csv = tmp_path / "out.csv"
    # Every output (the states and the calculated quantities), to check their declared ranges.
    md = read_model_description(str(ies_fmu))
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    proc = subprocess.run(
        [PY, "-m", "fmpy", "simulate", str(ies_fmu), "--input-file", str(csv),
         "--stop-time", "86400", "--output-interval", "5", "--output-file", str(out_csv),
         "--output-variables", *[v.name for v in outputs], "S_ra"],
        capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    res = np.genfromtxt(out_csv, delimiter=",", names=True)
    assert res["time"][-1] == pytest.approx(86400.0)
    assert len(res) == 86400 // 5 + 1
    for name in ("P_sl", "t_br", "C_soc", "C_sot", "P_pv"):
        assert np.all(np.isfinite(res[name])), name
    # The inputs reached the plant: no PV at night, PV at noon; the battery charged at night.
    night = res["time"] < 4 * 3600
    noon = np.abs(res["time"] - 12.5 * 3600) < 600
    assert np.all(res["P_pv"][night] == 0.0)
    assert np.all(res["P_pv"][noon] > 30.0)
    assert res["C_soc"][res["time"] == 6 * 3600][0] > res["C_soc"][0] + 0.05
    assert 15.0 < res["t_br"].min() and res["t_br"].max() < 35.0
    # Every output stays within the physical range the modelDescription declares for it.
    assert len(outputs) == 23 + 1 + 28
    for v in outputs:
        lo, hi = float(v.min), float(v.max)
        values = res[v.name]
        assert np.all(np.isfinite(values)), v.name
        assert lo <= values.min() and values.max() <= hi, (v.name, values.min(), values.max(), lo, hi)


def _slave(fmu_path, name="s"):
    md = read_model_description(str(fmu_path))
    unzip = extract(str(fmu_path))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return slave, vr


def test_get_set_state_and_serialize_round_trip_give_identical_results(ies_fmu):
    slave, vr = _slave(ies_fmu)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    states = [vr[n] for n in STATES] + [vr["P_sl"]]
    t = 0.0
    for _ in range(10):
        slave.doStep(t, 5.0)
        t += 5.0
    saved = slave.getFMUstate()

    def continue_run(t0):
        slave.setReal([vr["P_bar"], vr["G_fm"]], [25.0, 6.2e-3])
        slave.setInteger([vr["z_st"]], [0])
        tt = t0
        for h in (5.0, 5.0, 2.5, 7.5):
            slave.doStep(tt, h)
            tt += h
        return slave.getReal(states)

    first = continue_run(t)
    slave.setFMUstate(saved)
    second = continue_run(t)
    assert first == second
    blob = slave.serializeFMUstate(saved)
    restored = slave.deSerializeFMUstate(blob)
    slave.setFMUstate(restored)
    third = continue_run(t)
    assert first == third
    slave.freeFMUstate(saved)
    slave.freeFMUstate(restored)
    slave.terminate()
    slave.freeInstance()


def test_model_exchange_with_cvode_agrees_with_co_simulation(ies_fmu):
    common = dict(stop_time=600.0, output_interval=5.0, output=STATES,
                  start_values={"P_bar": 15.0, "G_fm": 6.0e-3, "S_ra": 600.0})
    cs = simulate_fmu(str(ies_fmu), fmi_type="CoSimulation", **common)
    me = simulate_fmu(str(ies_fmu), fmi_type="ModelExchange", solver="CVode",
                      relative_tolerance=1e-10, **common)
    for name in STATES:
        a, b = cs[name][-1], me[name][-1]
        scale = max(abs(a), 1.0 if name not in ("v_cap",) else 0.01)
        assert abs(a - b) <= 1e-5 * scale, f"{name}: CS {a} vs ME/CVode {b}"
    # The run moved away from the start values.
    assert abs(cs["I_ba"][-1]) > 10.0
