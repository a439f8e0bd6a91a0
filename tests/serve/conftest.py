"""A live `ies serve` on 127.0.0.1 (a free port), stopped at the end of the module."""
import re
import subprocess
import threading

import pytest


class LiveServer:
    def __init__(self, proc, url):
        self.proc = proc
        self.url = url

    def rss_kib(self):
        """Resident memory of the server process, KiB (Linux /proc)."""
        with open(f"/proc/{self.proc.pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
        raise RuntimeError("no VmRSS")


def start_server(ies_bin, ies_fmu, *extra):
    proc = subprocess.Popen(
        [str(ies_bin), "serve", "--addr", "127.0.0.1:0", "--fmu", str(ies_fmu), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    found = {}

    def read_first_line():
        line = proc.stdout.readline()
        m = re.search(r"http://127\.0\.0\.1:\d+", line)
        if m:
            found["url"] = m.group(0)

    t = threading.Thread(target=read_first_line, daemon=True)
    t.start()
    t.join(timeout=120)
    if "url" not in found:
        proc.kill()
        _, err = proc.communicate(timeout=10)
        raise RuntimeError(f"ies serve did not start: {err}")
    return LiveServer(proc, found["url"])


def stop_server(server):
    server.proc.terminate()
    try:
        server.proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        server.proc.kill()
        server.proc.wait(timeout=10)


@pytest.fixture(scope="module")
def server(ies_bin, ies_fmu):
    s = start_server(ies_bin, ies_fmu, "--idle-timeout", "120", "--max-sessions", "8")
    yield s
    stop_server(s)


@pytest.fixture(scope="module")
def short_idle_server(ies_bin, ies_fmu):
    """A server whose sessions expire after 3 s idle."""
    s = start_server(ies_bin, ies_fmu, "--idle-timeout", "3")
    yield s
    stop_server(s)


@pytest.fixture(scope="session")
def plotly_installed(workspace_root):
    path = workspace_root / "web" / "node_modules" / "plotly.js-basic-dist-min"
    assert path.is_dir(), "web/node_modules is missing: run bash tests/setup-system.sh"
    return path
