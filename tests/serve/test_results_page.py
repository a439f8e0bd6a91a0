"""The results pages in headless Chromium (Debian's, driven by playwright-core): an `ies run`
folder's index.html (plotly.js beside it, opened from disk) and a served session's page
(plotly.js inside it, opened from the live server). Each must draw every figure with its
lines, log no console error, and leave a screenshot."""
import json
import shutil
import subprocess

import pytest
import requests

CHECK = "check_page.mjs"


def check_page(workspace_root, url, tmp_path, name):
    node = shutil.which("node")
    assert node, "node is missing (tests/setup-system.sh installs npm and node)"
    profile = tmp_path / f"{name}-profile"
    profile.mkdir()
    shot = tmp_path / f"{name}.png"
    out = subprocess.run(
        [node, str(workspace_root / "tests" / "serve" / CHECK), url, str(shot), str(profile)],
        capture_output=True, text=True, timeout=180, check=True,
    ).stdout
    seen = json.loads(out.strip().splitlines()[-1])
    assert shot.stat().st_size > 20_000, "the screenshot is (nearly) blank"
    return seen


def test_ies_run_folder_page(ies_bin, ies_fmu, workspace_root, tmp_path, plotly_installed):
    out = tmp_path / "case1"
    subprocess.run(
        [str(ies_bin), "run", "--case", "1", "--problems", "schedule", "--hours", "0.25",
         "--out", str(out), "--fmu", str(ies_fmu)],
        check=True, timeout=600, capture_output=True,
    )
    # The realization's folder <out>/seed_<seed> (the study folder holds the statistics).
    (realization,) = out.glob("seed_*")
    page = realization / "index.html"
    assert page.is_file() and (realization / "plotly-basic.min.js").is_file()
    html = page.read_text()
    assert "Performance indices" in html and "<h2>Settings</h2>" in html
    seen = check_page(workspace_root, page.as_uri(), tmp_path, "run")
    assert seen["errors"] == []
    assert seen["figures"] == 5 and seen["drawn"] == 5
    # Every line of every figure (schedule and its references) is drawn.
    assert seen["traces"] >= 5 + 4


def test_served_session_page(server, workspace_root, tmp_path, plotly_installed):
    url = server.url
    tid = requests.post(f"{url}/testcases/ies/select", timeout=60).json()["testid"]
    requests.put(f"{url}/initialize/{tid}", json={"start_time": 0}, timeout=60).raise_for_status()
    requests.put(f"{url}/step/{tid}", json={"step": 60}, timeout=60).raise_for_status()
    for _ in range(10):
        requests.post(f"{url}/advance/{tid}", json={"P_bar_u": 8, "P_bar_activate": 1},
                      timeout=60).raise_for_status()
    try:
        seen = check_page(workspace_root, f"{url}/page/{tid}", tmp_path, "session")
    finally:
        requests.put(f"{url}/stop/{tid}", timeout=60)
    assert seen["errors"] == []
    assert seen["figures"] == 4 and seen["drawn"] == 4 and seen["traces"] >= 6
    assert seen["title"] == "ies serve: session results"


@pytest.fixture(autouse=True)
def _keep_screenshots(tmp_path, request):
    """Screenshots stay in pytest's tmp folder (printed, for a person to look at)."""
    yield
    for png in tmp_path.glob("*.png"):
        print(f"screenshot: {png}")
