"""examples/boptest_client.py against a live server, on a short window (the example runs a day
by default): its controller, the day-ahead plan and P1, KPIs printed side by side."""
import subprocess
import sys


def test_the_python_example_prints_kpis_beside_p1(server, workspace_root):
    out = subprocess.run(
        [sys.executable, str(workspace_root / "examples" / "boptest_client.py"),
         "--url", server.url, "--hours", "0.25"],
        capture_output=True, text=True, timeout=900, check=True,
    ).stdout
    lines = out.strip().splitlines()
    assert lines[0].split() == ["KPI", "battery", "tracker", "day-ahead", "plan", "P1"]
    rows = {line.split()[0]: line.split()[1:] for line in lines[1:]}
    for k in ("E_p", "E_t", "E_e", "E_glb", "tdis_tot", "cost_tot", "ener_tot", "time_rat"):
        assert len(rows[k]) == 3 and all(float(v) == float(v) for v in rows[k]), rows[k]
