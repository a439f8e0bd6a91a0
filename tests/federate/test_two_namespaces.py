"""A federation across two network namespaces (tests/federate/two_namespaces.sh): the broker and
the plant federate in one, every agent in the other, reached over a veth pair with their own
addresses, give the in-process per-step CSV (every column but the solve times equal as text).

Needs root (network namespaces); skipped with the reason otherwise. Runs P2 (the upper layer and
the four lower trackers on the other machine) for six simulated minutes.
"""
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
SKIPPED = 77


def test_p2_across_two_namespaces_equals_the_in_process_run(ies_bin, ies_fmu, tmp_path):
    if os.geteuid() != 0:
        pytest.skip("network namespaces need root (ip netns add); CI runs as root")
    if shutil.which("ip") is None:
        pytest.skip("iproute2's ip is not installed")
    out = tmp_path / "two_namespaces"
    env = dict(
        os.environ,
        IES_BIN=str(ies_bin),
        IES_FMU=str(ies_fmu),
        IES_PYTHON=sys.executable,
        RAYON_NUM_THREADS="1",
    )
    r = subprocess.run(
        ["bash", str(HERE / "two_namespaces.sh"), str(out), "P2", "0.1"],
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    if r.returncode == SKIPPED:
        pytest.skip(r.stderr.strip().splitlines()[-1])
    assert r.returncode == 0, f"status {r.returncode}\n{r.stdout}\n{r.stderr}"
    # compare_csv.py's summary line: every compared value equal.
    line = next(l for l in r.stdout.splitlines() if "values equal" in l)
    equal, total = line.split(":")[1].split("values")[0].split(" of ")
    assert int(equal) == int(total) > 73 * 40, line
    assert "roles: plant upper lower1 lower2 lower3 lower4" in r.stderr
    # The plant federate, on the broker's side, wrote `ies run`'s results folder.
    assert (out / "federated" / "study.json").is_file()
