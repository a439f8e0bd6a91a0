"""ies.fmu through fmpy's low-level FMU2Slave, as a careful user would try it: crafted FMU
states, impossible disturbances and an absurd step are refused at once with fmi2Error (fmpy
raises), never run for minutes or accepted with fmi2OK; and the fault-injection test build
(`cargo xtask fmu --fault-injection`) fails, returns NaN and panics on request, its panic text
going to the FMU logger and nothing to stderr."""
import os
import struct
import subprocess
import sys
import tempfile
import textwrap
import time

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi1 import FMICallException

from fmpy_cleanup import private_tmp_per_test  # noqa: F401 (autouse: extracted FMUs removed)

NX, NU, NZ = 23, 7, 4
HEADER = 8 + 4 * 5
TOLERANCE_FLAG, TOLERANCE, STEP_HINT = HEADER + 8 * 4, HEADER + 8 * 5, HEADER + 8 * 7
X = HEADER + 8 * 8 + 8 * 3
U = X + 8 * NX
W = U + 8 * NU + 4 * NZ


def _started(fmu_path, name="h"):
    md = read_model_description(str(fmu_path))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu_path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    return slave, {v.name: v.valueReference for v in md.modelVariables}


def _edited(blob, offset, value, flag=None):
    b = bytearray(blob)
    if flag is not None:
        b[flag:flag + 8] = struct.pack("<d", 1.0)
    b[offset:offset + 8] = struct.pack("<d", value)
    return bytes(b)


@pytest.mark.parametrize("what,offset,value,flag", [
    ("tolerance 0", TOLERANCE, 0.0, TOLERANCE_FLAG),
    ("negative tolerance", TOLERANCE, -1e-3, TOLERANCE_FLAG),
    ("step-size memory 0", STEP_HINT, 0.0, None),
    ("G_ff = 1.0", U, 1.0, None),
    ("t_a = -1000", W, -1000.0, None),
    ("Q_o = -1e6", W + 24, -1e6, None),
])
def test_a_crafted_state_is_refused_within_a_second(ies_fmu, what, offset, value, flag):
    slave, _ = _started(ies_fmu)
    slave.doStep(0.0, 5.0)
    blob = slave.serializeFMUstate(slave.getFMUstate())
    started = time.monotonic()
    with pytest.raises(FMICallException):
        slave.deSerializeFMUstate(_edited(blob, offset, value, flag))
    assert time.monotonic() - started < 1.0, what
    slave.freeInstance()


def test_a_tiny_step_size_memory_steps_at_once(ies_fmu):
    slave, _ = _started(ies_fmu)
    slave.doStep(0.0, 5.0)
    blob = slave.serializeFMUstate(slave.getFMUstate())
    state = slave.deSerializeFMUstate(_edited(blob, STEP_HINT, 1e-300))
    slave.setFMUstate(state)
    started = time.monotonic()
    slave.doStep(5.0, 5.0)
    assert time.monotonic() - started < 1.0
    slave.freeInstance()


@pytest.mark.parametrize("name,value", [("t_a", -1000.0), ("Q_o", -1e6), ("P_d", -1.0),
                                        ("S_ra", 1e4)])
def test_impossible_disturbances_are_refused(ies_fmu, name, value):
    slave, vr = _started(ies_fmu)
    with pytest.raises(FMICallException):
        slave.setReal([vr[name]], [value])
    slave.freeInstance()


def test_a_step_of_1e9_s_is_refused_at_once(ies_fmu):
    slave, _ = _started(ies_fmu)
    started = time.monotonic()
    with pytest.raises(FMICallException):
        slave.doStep(0.0, 1e9)
    assert time.monotonic() - started < 1.0
    slave.freeInstance()


def _model_exchange(fmu_path, messages):
    """An instance of the Model Exchange interface in continuous-time mode; the FMU's log
    messages are appended to `messages`."""
    from fmpy.fmi2 import FMU2Model, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
    from fmpy import calloc, free

    md = read_model_description(str(fmu_path))
    model = FMU2Model(guid=md.guid, unzipDirectory=extract(str(fmu_path)),
                      modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")

    def log(env, name, status, category, message):
        messages.append(message.decode())

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    model._keep = callbacks  # alive as long as the instance
    model.instantiate(callbacks=callbacks)
    model.setupExperiment(startTime=0.0)
    model.enterInitializationMode()
    model.exitInitializationMode()
    model.enterContinuousTimeMode()
    return model


def test_model_exchange_states_outside_their_physical_range_are_refused(ies_fmu):
    messages = []
    model = _model_exchange(ies_fmu, messages)
    import ctypes
    import numpy as np
    from fmpy.fmi2 import fmi2Real

    x = np.zeros(NX)
    ptr = x.ctypes.data_as(ctypes.POINTER(fmi2Real))
    model.getContinuousStates(ptr, NX)
    t_br = x[22]
    # A state inside its range is accepted ...
    x[22] = t_br + 0.5
    model.setContinuousStates(ptr, NX)
    x[22] = 0.0
    model.getContinuousStates(ptr, NX)
    assert x[22] == pytest.approx(t_br + 0.5)
    # ... one outside it (t_br = -1000 degC, below -60 degC) is refused with the state's name,
    # as a Co-Simulation step or a restored state would be.
    x[22] = -1000.0
    with pytest.raises(FMICallException):
        model.setContinuousStates(ptr, NX)
    assert any("fmi2SetContinuousStates" in m and "t_br = -1000" in m for m in messages), messages
    model.freeInstance()


def test_extracted_folders_are_removed_after_a_test(ies_fmu):
    from fmpy_cleanup import private_tmp

    outside = tempfile.gettempdir()
    with private_tmp() as folder:
        unzip = extract(str(ies_fmu))
        assert os.path.commonpath([unzip, folder]) == folder
        assert os.path.isfile(os.path.join(unzip, "modelDescription.xml"))
    assert not os.path.exists(unzip) and not os.path.exists(folder)
    assert tempfile.gettempdir() == outside


@pytest.fixture(scope="session")
def fault_fmu(workspace_root, target_dir):
    """The fault-injection test build, `target/fmu/ies-fault-injection.fmu`."""
    subprocess.run(["cargo", "xtask", "fmu", "--fault-injection"], cwd=workspace_root,
                   check=True, stdout=subprocess.DEVNULL)
    path = target_dir / "fmu" / "ies-fault-injection.fmu"
    assert path.is_file()
    return path


_DRIVER = textwrap.dedent("""
    import math, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi1 import FMICallException
    path = sys.argv[1]
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="f")
    s.instantiate()  # fmpy's default logger prints the FMU's messages to stdout
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    t, outcome = 0.0, "completed"
    for _ in range(4):
        try:
            s.doStep(t, 5.0)
        except FMICallException as e:
            outcome = f"status {e.status} at t = {t}"
            break
        t += 5.0
        if math.isnan(s.getReal([vr["P_sl"]])[0]):
            outcome = f"NaN at t = {t}"
            break
    print(outcome)
""")


def _drive(fault_fmu, fault):
    env = dict(os.environ, IES_FMU_FAULT=fault)
    return subprocess.run([sys.executable, "-c", _DRIVER, str(fault_fmu)], env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("fault,outcome", [
    ("", "completed"),
    ("discard@10", "status 2 at t = 10.0"),
    ("error@10", "status 3 at t = 10.0"),
    ("nan@10", "NaN at t = 10.0"),
    ("panic@5", "status 3 at t = 5.0"),
])
def test_the_fault_injection_build_fails_on_request(fault_fmu, fault, outcome):
    out = _drive(fault_fmu, fault)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert lines[-1] == outcome, out.stdout + out.stderr
    if fault.startswith(("discard", "error", "panic")):
        assert "injected fault" in out.stdout, out.stdout
    if fault.startswith("panic"):
        assert "[ERROR]" in out.stdout and "internal error (panic:" in out.stdout, out.stdout
    # The FMU never writes to stderr, not even Rust's panic message.
    assert out.stderr == "", out.stderr


def test_the_production_fmu_ignores_the_fault_variable(ies_fmu):
    out = _drive(ies_fmu, "error@10")
    assert out.stdout.strip().splitlines()[-1] == "completed", out.stdout + out.stderr


def test_a_bad_fault_specification_fails_instantiation(fault_fmu):
    out = _drive(fault_fmu, "explode@10")
    assert out.returncode != 0
    assert "IES_FMU_FAULT=\"explode@10\" is not a fault" in out.stdout, out.stdout + out.stderr
