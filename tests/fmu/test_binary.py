"""The packed binary: exactly the FMI 2.0 symbols, no unexpected shared libraries, and a clean
fmutool (fmu-manipulation-toolbox) check."""
import subprocess
import zipfile

import pytest

FMI2_COMMON = """fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate fmi2Reset
fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger fmi2SetBoolean
fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate fmi2SerializedFMUstateSize
fmi2SerializeFMUstate fmi2DeSerializeFMUstate fmi2GetDirectionalDerivative""".split()
FMI2_ME = """fmi2EnterEventMode fmi2NewDiscreteStates fmi2EnterContinuousTimeMode
fmi2CompletedIntegratorStep fmi2SetTime fmi2SetContinuousStates fmi2GetDerivatives
fmi2GetEventIndicators fmi2GetContinuousStates fmi2GetNominalsOfContinuousStates""".split()
FMI2_CS = """fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives fmi2DoStep fmi2CancelStep
fmi2GetStatus fmi2GetRealStatus fmi2GetIntegerStatus fmi2GetBooleanStatus fmi2GetStringStatus""".split()


@pytest.fixture(scope="module")
def shared_object(ies_fmu, tmp_path_factory):
    d = tmp_path_factory.mktemp("ies_fmu")
    with zipfile.ZipFile(ies_fmu) as z:
        names = set(z.namelist())
        assert {"modelDescription.xml", "binaries/linux64/ies.so", "documentation/index.html"} <= names
        z.extractall(d)
    return d / "binaries" / "linux64" / "ies.so"


def test_exported_symbols_are_exactly_the_fmi2_set(shared_object):
    out = subprocess.run(["nm", "-D", "--defined-only", str(shared_object)],
                         capture_output=True, text=True, check=True).stdout
    exported = {line.split()[-1] for line in out.splitlines() if line.strip()}
    assert exported == set(FMI2_COMMON + FMI2_ME + FMI2_CS)


def test_ldd_shows_only_the_c_runtime(shared_object):
    out = subprocess.run(["ldd", str(shared_object)], capture_output=True, text=True, check=True).stdout
    libs = {line.split()[0] for line in out.splitlines() if line.strip()}
    allowed = {"linux-vdso.so.1", "libgcc_s.so.1", "libm.so.6", "libc.so.6", "/lib64/ld-linux-x86-64.so.2"}
    assert libs <= allowed, libs - allowed
    assert "libc.so.6" in libs


def test_fmutool_check_has_no_error(ies_fmu):
    proc = subprocess.run(["fmutool", "-input", str(ies_fmu), "-check"], capture_output=True, text=True)
    text = proc.stdout + proc.stderr
    bad = [line for line in text.splitlines() if "ERROR" in line or "CRITICAL" in line]
    assert not bad, text
    assert "compliant with FMI-2.0" in text


def test_documentation_states_the_policy(ies_fmu):
    with zipfile.ZipFile(ies_fmu) as z:
        html = z.read("documentation/index.html").decode()
    for needle in ("Bad-input policy", "clamp", "fmi2Error", "canSerializeFMUstate", "G_ff", "kg/s", "t_br"):
        assert needle in html
