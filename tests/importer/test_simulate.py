"""`ies simulate` (our FMI 2.0 importer, fmi-import) against `fmpy simulate` on foreign FMUs,
and the importer's errors on deliberately broken FMUs.

The foreign FMU is built here with pythonfmu from decay_model.py. Its binary does not link
libpython: inside a Python process (fmpy) the interpreter is already there, but a Rust process
must preload libpython (LD_PRELOAD, so its symbols are global; without it the importer reports
"undefined symbol: _Py_NoneStruct"). PYTHONHOME and PYTHONPATH tell the embedded interpreter
where its standard library and packages are, so the run does not depend on the prefix libpython
was built with. `python_env` computes all three from the interpreter running pytest.
"""
import csv
import math
import os
import pathlib
import shutil
import subprocess
import sys
import sysconfig
import zipfile

import pytest
from fmpy_cleanup import private_tmp_per_test  # noqa: F401 (autouse: extracted FMUs removed)

HERE = pathlib.Path(__file__).resolve().parent
VENV_BIN = pathlib.Path(sys.executable).parent


@pytest.fixture(scope="session")
def python_env():
    """Environment for running a pythonfmu FMU in a non-Python process."""
    libdir = sysconfig.get_config_var("LIBDIR")
    soname = sysconfig.get_config_var("INSTSONAME")
    libpython = pathlib.Path(libdir) / soname
    assert libpython.is_file(), f"shared libpython not found at {libpython}"
    site_packages = sysconfig.get_paths()["purelib"]
    env = dict(os.environ)
    env["LD_PRELOAD"] = str(libpython)
    env["PYTHONHOME"] = sys.base_prefix
    env["PYTHONPATH"] = site_packages
    return env


@pytest.fixture(scope="session")
def decay_fmu(tmp_path_factory):
    out = tmp_path_factory.mktemp("pythonfmu")
    subprocess.run(
        [str(VENV_BIN / "pythonfmu"), "build", "-f", str(HERE / "decay_model.py"),
         "--handle-state", "--serialize-state", "-d", str(out)],
        check=True, capture_output=True,
    )
    fmu = out / "Decay.fmu"
    assert fmu.is_file()
    return fmu


def run_ies(ies_bin, env, fmu, *args, check=True):
    proc = subprocess.run([str(ies_bin), "simulate", str(fmu), *map(str, args)],
                          env=env, capture_output=True, text=True, timeout=300)
    if check:
        assert proc.returncode == 0, f"ies simulate failed:\n{proc.stderr}"
    return proc


# `fmpy simulate`, as its console script runs it, but ended with os._exit once it returned: a
# pythonfmu FMU's library stays loaded until exit (NODELETE) and its exit-time code corrupts the
# heap when the ordinary exit handlers run it, which aborted fmpy now and then after its output
# was written ("corrupted double-linked list", SIGABRT; as `ies simulate` avoids with _exit).
FMPY_MAIN = """
import os, sys
from fmpy.cli import main
sys.argv = ["fmpy"] + sys.argv[1:]
try:
    code = main() or 0
except SystemExit as e:
    code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
sys.stdout.flush()
sys.stderr.flush()
os._exit(code)
"""


def run_fmpy(fmu, *args):
    proc = subprocess.run([str(VENV_BIN / "python"), "-c", FMPY_MAIN, "simulate", str(fmu),
                           *map(str, args)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f"fmpy simulate failed:\n{proc.stderr}"
    return proc


def read_table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def assert_same_table(ours, theirs, tol=1e-12):
    head_a, rows_a = read_table(ours)
    head_b, rows_b = read_table(theirs)
    assert head_a == head_b
    assert len(rows_a) == len(rows_b), f"{len(rows_a)} rows vs fmpy's {len(rows_b)}"
    for i, (ra, rb) in enumerate(zip(rows_a, rows_b)):
        for name, a, b in zip(head_a, ra, rb):
            if b in ("True", "False"):
                assert a == b, f"row {i} {name}: {a} vs {b}"
            else:
                fa, fb = float(a), float(b)
                assert math.isclose(fa, fb, rel_tol=tol, abs_tol=tol), f"row {i} {name}: {a} vs {b}"
    return head_a, rows_a


def write_inputs(path):
    # u ramps, jumps at t = 0.5 (repeated time = event), bias and on change off the 0.1 grid.
    rows = [
        ("time", "u", "bias", "on"),
        (0.0, 0.0, 0, 1),
        (0.5, 2.0, 0, 1),
        (0.5, -1.0, 0, 1),
        (0.73, 0.5, 3, 1),
        (1.25, 1.5, 3, 0),
        (1.6, 1.5, -2, 1),
        (2.0, 4.0, -2, 1),
    ]
    with open(path, "w", newline="") as f:
        csv.writer(f).writerows(rows)


def test_foreign_fmu_with_inputs_matches_fmpy(ies_bin, python_env, decay_fmu, tmp_path):
    inputs = tmp_path / "inputs.csv"
    write_inputs(inputs)
    ours, theirs = tmp_path / "ies.csv", tmp_path / "fmpy.csv"
    run_ies(ies_bin, python_env, decay_fmu, "--start", 0, "--stop", 2.2, "--step", 0.1,
            "--input", inputs, "--set", "tau=0.7", "--set", "gain=1.5", "--output", ours)
    run_fmpy(decay_fmu, "--start-time", 0, "--stop-time", 2.2, "--output-interval", 0.1,
             "--input-file", inputs, "--start-values", "tau", "0.7", "gain", "1.5",
             "--output-file", theirs)
    head, rows = assert_same_table(ours, theirs)
    assert head == ["time", "x", "n", "active"]
    times = [float(r[0]) for r in rows]
    # Events of the discrete inputs (0.73, 1.25, 1.6) are extra communication points.
    for t_event in (0.73, 1.25, 1.6):
        assert any(math.isclose(t, t_event) for t in times), t_event
    assert math.isclose(times[-1], 2.2)
    # The Boolean input really switched the model off between 1.25 and 1.6.
    off = [r for r in rows if 1.3 < float(r[0]) < 1.6]
    assert off and all(r[3] == "False" for r in off)


def test_foreign_fmu_default_experiment_matches_fmpy(ies_bin, python_env, decay_fmu, tmp_path):
    # No DefaultExperiment in pythonfmu's XML: start 0, stop 1, fmpy's auto interval (0.002).
    ours, theirs = tmp_path / "ies.csv", tmp_path / "fmpy.csv"
    run_ies(ies_bin, python_env, decay_fmu, "--set", "label=hello world", "--output", ours)
    run_fmpy(decay_fmu, "--start-values", "label", "hello world", "--output-file", theirs)
    _, rows = assert_same_table(ours, theirs)
    assert len(rows) == 501
    assert math.isclose(float(rows[-1][0]), 1.0)
    x = [float(r[1]) for r in rows]
    assert x[0] == 1.0 and all(b < a for a, b in zip(x, x[1:]))  # free decay towards u = 0


def test_long_run_to_stdout(ies_bin, python_env, decay_fmu, tmp_path):
    """Every row, and exit status 0: pythonfmu's library stays loaded until exit (it is marked
    NODELETE for its unique symbols) and its exit-time code corrupts the heap when run by the
    ordinary exit handlers, so `ies simulate` ends without them once the FMU is freed."""
    proc = run_ies(ies_bin, python_env, decay_fmu, "--stop", 50, "--step", 0.01)
    lines = proc.stdout.strip().splitlines()
    assert lines[0] == '"time","x","n","active"'
    assert len(lines) == 1 + 5001
    last = lines[-1].split(",")
    assert float(last[0]) == 50.0 and last[2] == "5000"


def make_zip(path, entries):
    with zipfile.ZipFile(path, "w") as z:
        for name, data in entries.items():
            z.writestr(name, data)
    return path


@pytest.fixture(scope="session")
def decay_parts(decay_fmu):
    with zipfile.ZipFile(decay_fmu) as z:
        return {n: z.read(n) for n in z.namelist()}


def broken_cases(decay_parts, tmp_path):
    xml = decay_parts["modelDescription.xml"].decode()
    no_md = {k: v for k, v in decay_parts.items() if k != "modelDescription.xml"}
    no_bin = {k: v for k, v in decay_parts.items() if not k.startswith("binaries/linux64/")}

    empty_so = tmp_path / "empty.so"
    src = tmp_path / "empty.c"
    src.write_text("int not_an_fmi_function(void) { return 0; }\n")
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(empty_so), str(src)], check=True)
    no_symbols = dict(decay_parts)
    no_symbols["binaries/linux64/Decay.so"] = empty_so.read_bytes()

    (tmp_path / "not-a-zip.fmu").write_text("plain text")
    return {
        "missing.fmu": (None, "FMU file not found"),
        "not-a-zip.fmu": (None, "is not a valid FMU archive"),
        "no-md.fmu": (no_md, "no modelDescription.xml"),
        "malformed.fmu": (dict(decay_parts, **{"modelDescription.xml": xml[: len(xml) // 2]}), "malformed modelDescription.xml"),
        "v3.fmu": (dict(decay_parts, **{"modelDescription.xml": xml.replace('fmiVersion="2.0"', 'fmiVersion="3.0"')}), 'unsupported FMI version "3.0"'),
        "me.fmu": (dict(decay_parts, **{"modelDescription.xml": xml.replace("<CoSimulation", "<ModelExchange")}), "does not support Co-Simulation"),
        "no-binary.fmu": (no_bin, "no binary for this platform"),
        "no-symbols.fmu": (no_symbols, "does not export fmi2"),
    }


def test_broken_fmus_give_clear_errors(ies_bin, python_env, decay_parts, tmp_path):
    for name, (entries, message) in broken_cases(decay_parts, tmp_path).items():
        path = tmp_path / name
        if entries is not None:
            make_zip(path, entries)
        proc = run_ies(ies_bin, python_env, path, check=False)
        assert proc.returncode != 0, name
        assert message in proc.stderr, f"{name}: {proc.stderr}"
        assert "panicked" not in proc.stderr, f"{name}: {proc.stderr}"


def test_bad_arguments_give_clear_errors(ies_bin, python_env, decay_fmu, tmp_path):
    proc = run_ies(ies_bin, python_env, decay_fmu, "--set", "nope=1", check=False)
    assert proc.returncode != 0 and 'unknown variable "nope"' in proc.stderr
    proc = run_ies(ies_bin, python_env, decay_fmu, "--set", "bias=1.5", check=False)
    assert proc.returncode != 0 and "not a valid Integer value" in proc.stderr
    proc = run_ies(ies_bin, python_env, decay_fmu, "--set", "tau", check=False)
    assert proc.returncode != 0 and "expected NAME=VALUE" in proc.stderr
    bad = tmp_path / "bad.csv"
    bad.write_text("time,u\n0,1\nx,2\n")
    proc = run_ies(ies_bin, python_env, decay_fmu, "--input", bad, check=False)
    assert proc.returncode != 0 and "line 3" in proc.stderr


def test_ies_fmu_matches_fmpy(ies_bin, ies_fmu, tmp_path):
    """The project's own plant FMU: one hour in 60 s steps with two ramped Real inputs."""
    from fmpy import read_model_description

    md = read_model_description(str(ies_fmu))
    real_inputs = [v for v in md.modelVariables
                   if v.causality == "input" and v.type == "Real" and v.start not in (None, "")]
    assert len(real_inputs) >= 2
    driven = real_inputs[:2]
    inputs = tmp_path / "inputs.csv"
    with open(inputs, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time"] + [v.name for v in driven])
        for t, scale in ((0.0, 1.0), (1800.0, 0.9), (3600.0, 1.05)):
            w.writerow([t] + [float(v.start) * scale for v in driven])
    ours, theirs = tmp_path / "ies.csv", tmp_path / "fmpy.csv"
    run_ies(ies_bin, dict(os.environ), ies_fmu, "--start", 0, "--stop", 3600, "--step", 60,
            "--input", inputs, "--output", ours)
    run_fmpy(ies_fmu, "--start-time", 0, "--stop-time", 3600, "--output-interval", 60,
             "--input-file", inputs, "--output-file", theirs)
    head, rows = assert_same_table(ours, theirs)
    assert len(rows) == 61
    assert len(head) == 1 + sum(1 for v in md.modelVariables
                                if v.causality == "output" and v.type in ("Real", "Integer", "Boolean", "Enumeration"))
    assert rows[0][1:] != rows[-1][1:], "the plant moved"


def test_ies_simulate_reports_each_error_once_and_no_clean_up_error(ies_bin, ies_fmu, tmp_path):
    """`--set` of a calculated output fails before anything is instantiated (no spurious
    "fmi2Terminate: illegal call sequence" first); a fractional value for an Integer input is
    refused with its line (it was truncated to 0); every message is printed once."""
    env = dict(os.environ)
    proc = run_ies(ies_bin, env, ies_fmu, "--set", "P_sl=3", "--stop", 10, check=False)
    assert proc.returncode != 0
    assert 'the start value of "P_sl" cannot be set' in proc.stderr, proc.stderr
    assert "fmi2Terminate" not in proc.stderr and "illegal call sequence" not in proc.stderr, proc.stderr
    assert proc.stderr.count("cannot be set") == 1, proc.stderr

    inputs = tmp_path / "z.csv"
    inputs.write_text("time,z_fc\n0,1\n5,0.5\n10,1\n")
    proc = run_ies(ies_bin, env, ies_fmu, "--input", inputs, "--stop", 10, "--step", 5,
                   check=False)
    assert proc.returncode != 0
    assert 'line 3: column "z_fc": 0.5 is not a whole number' in proc.stderr, proc.stderr

    # An error with a cause: the cause appears once, as the cause.
    missing = tmp_path / "missing.csv"
    proc = run_ies(ies_bin, env, ies_fmu, "--input", missing, check=False)
    assert proc.returncode != 0
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == len(set(lines)), proc.stderr
