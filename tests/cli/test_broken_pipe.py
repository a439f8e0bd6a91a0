"""Every subcommand's output into a closed pipe: exit 0, nothing on stderr; and failures name
the step that failed.

The pipe's read end is closed before the child writes, so its first write to stdout fails with
EPIPE whatever the size of its output (with `| head -1` a small output could fit into the pipe
buffer before head exits, and the test would prove nothing).
"""
import os
import subprocess

import pytest


def into_closed_pipe(cmd):
    r, w = os.pipe()
    os.close(r)
    try:
        proc = subprocess.run(cmd, stdout=w, stderr=subprocess.PIPE, timeout=600)
    finally:
        os.close(w)
    return proc


@pytest.mark.parametrize("args", [
    ["decompose", "--json"],
    ["decompose"],
    ["model", "--json"],
    ["model"],
    ["schedule", "--case", "1", "--json"],
    ["schedule", "--case", "2"],
])
def test_closed_stdout_exits_quietly(ies_bin, args):
    proc = into_closed_pipe([str(ies_bin), *args])
    assert proc.returncode == 0, proc.stderr.decode()
    assert proc.stderr == b""


def test_simulate_into_closed_pipe(ies_bin, ies_fmu):
    proc = into_closed_pipe([str(ies_bin), "simulate", str(ies_fmu), "--stop", "60"])
    assert proc.returncode == 0, proc.stderr.decode()
    assert proc.stderr == b""


def test_decompose_json_head_exits_zero(ies_bin):
    proc = subprocess.run(["bash", "-c", f"set -o pipefail; '{ies_bin}' decompose --json | head -1"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0
    assert proc.stdout.strip() == "{"
    assert proc.stderr == ""


def test_errors_name_the_failed_step(ies_bin, tmp_path):
    missing = tmp_path / "missing.json"
    proc = subprocess.run([str(ies_bin), "decompose", "--graph", str(missing)],
                          capture_output=True, text=True)
    assert proc.returncode != 0
    assert f"error: reading the graph file {missing}" in proc.stderr
    bad = tmp_path / "bad.json"
    bad.write_text('{"nodes": [], "edges": [')
    proc = subprocess.run([str(ies_bin), "decompose", "--graph", str(bad)],
                          capture_output=True, text=True)
    assert f"error: parsing the graph file {bad}" in proc.stderr
    proc = subprocess.run([str(ies_bin), "schedule", "--case", "3"], capture_output=True, text=True)
    assert proc.returncode != 0
    assert "choosing the case's capacity" in proc.stderr
