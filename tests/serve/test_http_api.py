"""`ies serve` through a real HTTP client (requests) on 127.0.0.1: BOPTEST's paths, bodies and
replies, bad input refused with a message that names it (the session unharmed), isolated
sessions, idle expiry, memory after many ended sessions, CORS and the OpenAPI description.
Every loop is bounded; the server is stopped at the end of the module."""
import json
import math
import time

import pytest
import requests

TIMEOUT = 120


def select(url):
    r = requests.post(f"{url}/testcases/ies/select", timeout=TIMEOUT)
    assert r.status_code == 200, r.text
    return r.json()["testid"]


def ok(r):
    assert r.status_code == 200, r.text
    body = r.json()
    assert set(body) == {"status", "message", "payload"}
    assert body["status"] == 200
    return body["payload"]


def refused(r, status, *words):
    assert r.status_code == status, r.text
    body = r.json()
    assert body["status"] == status and body["payload"] is None
    for w in words:
        assert w in body["message"], body["message"]
    return body["message"]


def test_metadata_and_an_episode(server):
    url = server.url
    tid = select(url)
    u = lambda p: f"{url}/{p}/{tid}"
    assert ok(requests.get(u("name"), timeout=TIMEOUT)) == {"name": "ies"}
    assert ok(requests.get(u("version"), timeout=TIMEOUT))["version"]
    inputs = ok(requests.get(u("inputs"), timeout=TIMEOUT))
    assert {"P_bar_u", "P_bar_activate", "z_fc_u", "G_ff_u"} <= set(inputs)
    assert inputs["P_bar_u"]["Minimum"] == -40 and inputs["P_bar_u"]["Maximum"] == 40
    meas = ok(requests.get(u("measurements"), timeout=TIMEOUT))
    assert {"P_sl", "t_br", "C_soc", "xi", "instruction", "t_a"} <= set(meas)
    points = ok(requests.get(u("forecast_points"), timeout=TIMEOUT))
    assert {"t_a", "P_d", "xi", "baseline", "p_se", "LowerSetp"} <= set(points)
    assert ok(requests.get(u("step"), timeout=TIMEOUT)) == 5
    assert ok(requests.put(u("step"), json={"step": 60}, timeout=TIMEOUT)) == {"step": 60}
    scenario = ok(requests.get(u("scenario"), timeout=TIMEOUT))
    assert scenario["capacity"] == 0.25 and scenario["baseline"] == "schedule"

    y0 = ok(requests.put(u("initialize"), json={"start_time": 3600, "warmup_period": 600},
                         timeout=TIMEOUT))
    assert y0["time"] == 3600 and "P_sl" in y0
    free = ok(requests.post(u("advance"), json={}, timeout=TIMEOUT))
    assert free["time"] == 3660 and free["P_bar_activate"] == 0
    y = ok(requests.post(u("advance"), json={"P_bar_u": 12.5, "P_bar_activate": 1},
                         timeout=TIMEOUT))
    assert y["time"] == 3720 and y["P_bar_u"] == 12.5 and y["P_bar_activate"] == 1

    fc = ok(requests.put(u("forecast"), json={"point_names": ["t_a", "baseline"],
                                                "horizon": 3600, "interval": 900},
                         timeout=TIMEOUT))
    assert fc["time"] == [3720 + 900 * i for i in range(5)]
    assert len(fc["t_a"]) == 5 and all(math.isfinite(v) for v in fc["baseline"])

    res = ok(requests.put(u("results"), json={"point_names": ["P_sl", "P_bar_u"],
                                                "start_time": 3600, "final_time": 3720},
                          timeout=TIMEOUT))
    # 5 s samples from 3600 to 3720 inclusive.
    assert res["time"][0] == 3600 and res["time"][-1] == 3720 and len(res["time"]) == 25
    assert res["P_bar_u"][-1] == 12.5

    kpi = ok(requests.get(u("kpi"), timeout=TIMEOUT))
    for k in ("E_p", "E_t", "E_e", "E_glb", "tdis_tot", "cost_tot", "ener_tot", "time_rat"):
        assert isinstance(kpi[k], float), (k, kpi)
    assert kpi["emis_tot"] is None
    assert kpi["E_glb"] == pytest.approx(0.05 * kpi["E_p"] + 3.5 * kpi["E_t"] - 10 * kpi["E_e"])
    assert kpi["cost_tot"] == pytest.approx(-kpi["E_e"])

    page = requests.get(u("page"), timeout=TIMEOUT)
    assert page.status_code == 200 and page.text.startswith("<!DOCTYPE html>")
    assert ok(requests.put(f"{url}/stop/{tid}", timeout=TIMEOUT)) is None
    refused(requests.get(u("name"), timeout=TIMEOUT), 404, tid)


def test_the_single_test_case_paths_and_form_bodies(server):
    url = server.url
    assert ok(requests.get(f"{url}/name", timeout=TIMEOUT)) == {"name": "ies"}
    ok(requests.put(f"{url}/initialize", data={"start_time": 0, "warmup_period": 0},
                    timeout=TIMEOUT))
    y = ok(requests.post(f"{url}/advance", data={"P_bar_u": "-3", "P_bar_activate": "1"},
                         timeout=TIMEOUT))
    assert y["time"] == 5 and y["P_bar_u"] == -3
    res = ok(requests.put(f"{url}/results",
                          data={"point_names": ["P_sl", "t_br"], "start_time": "-inf",
                                "final_time": "inf"}, timeout=TIMEOUT))
    assert res["time"] == [0, 5] and len(res["t_br"]) == 2


def test_bad_input_is_refused_and_the_session_unharmed(server):
    url = server.url
    tid = select(url)
    u = lambda p: f"{url}/{p}/{tid}"
    # Before /initialize.
    refused(requests.post(u("advance"), json={}, timeout=TIMEOUT), 409, "not initialized")
    refused(requests.get(u("kpi"), timeout=TIMEOUT), 409, "initialize")
    ok(requests.put(u("initialize"), json={"start_time": 0}, timeout=TIMEOUT))
    before = ok(requests.post(u("advance"), json={}, timeout=TIMEOUT))
    headers = {"Content-Type": "application/json"}
    cases = [
        (requests.post(u("advance"), data='{"P_bar_u": 1,', headers=headers), 400,
         ["malformed JSON"]),
        (requests.post(u("advance"), data='{"P_bar_u": NaN, "P_bar_activate": 1}',
                       headers=headers), 400, ["malformed JSON", "NaN"]),
        (requests.post(u("advance"), data={"P_bar_u": "nan", "P_bar_activate": "1"}), 400,
         ["P_bar_u", "finite"]),
        (requests.post(u("advance"), json={"P_bat_u": 1, "P_bat_activate": 1}), 400,
         ["unknown input", "P_bat"]),
        (requests.post(u("advance"), json={"P_bar_u": 400, "P_bar_activate": 1}), 400,
         ["P_bar_u", "outside its range", "-40", "40"]),
        (requests.post(u("advance"), json={"z_fc_u": 0.5, "z_fc_activate": 1}), 400,
         ["z_fc_u", "not an integer"]),
        (requests.post(u("advance"), json={"P_bar_u": 1, "P_bar_activate": 3}), 400,
         ["activation flag"]),
        (requests.post(u("advance"), json=[1, 2]), 400, ["JSON object"]),
        (requests.put(u("step"), json={"step": 7}), 400, ["multiple of the 5 s"]),
        (requests.put(u("step"), json={"stepp": 5}), 400, ["unknown field", "stepp"]),
        (requests.put(u("initialize"), json={"start_time": 90000}), 400, ["start_time"]),
        (requests.put(u("initialize"), json={"start_time": 60, "warmup_period": 120}), 400,
         ["warmup_period", "00:00"]),
        (requests.put(u("forecast"), json={"point_names": ["nope"], "horizon": 60,
                                           "interval": 5}), 400, ["unknown forecast point"]),
        (requests.put(u("results"), json={"point_names": ["nope"]}), 400, ["unknown point"]),
        (requests.put(u("scenario"), json={"capacity": 2}), 400, ["capacity", "outside"]),
        (requests.put(u("scenario"), json={"baseline": "P7"}), 400, ["P7"]),
        (requests.get(f"{url}/advance/{tid}"), 405, ["method"]),
        (requests.post(f"{url}/advance/not-a-test", json={}), 404, ["not-a-test"]),
        (requests.post(f"{url}/testcases/bestest_air/select"), 404, ["bestest_air"]),
        (requests.put(f"{url}/stop/not-a-test"), 404, ["not-a-test"]),
    ]
    for r, status, words in cases:
        refused(r, status, *words)
    # The session went on where it was.
    after = ok(requests.post(u("advance"), json={}, timeout=TIMEOUT))
    assert after["time"] == before["time"] + 5
    assert ok(requests.get(u("step"), timeout=TIMEOUT)) == 5
    ok(requests.put(f"{url}/stop/{tid}", timeout=TIMEOUT))


def test_sessions_are_isolated(server):
    url = server.url
    a, b = select(url), select(url)
    for tid, start in ((a, 0), (b, 7200)):
        ok(requests.put(f"{url}/initialize/{tid}", json={"start_time": start}, timeout=TIMEOUT))
    for _ in range(3):
        ya = ok(requests.post(f"{url}/advance/{a}",
                              json={"P_bar_u": 40, "P_bar_activate": 1}, timeout=TIMEOUT))
    yb = ok(requests.post(f"{url}/advance/{b}", json={}, timeout=TIMEOUT))
    assert ya["time"] == 15 and yb["time"] == 7205
    assert ya["P_bar_u"] == 40 and yb["P_bar_activate"] == 0
    for tid in (a, b):
        ok(requests.put(f"{url}/stop/{tid}", timeout=TIMEOUT))


def test_idle_sessions_expire(short_idle_server):
    url = short_idle_server.url
    tid = select(url)
    ok(requests.get(f"{url}/name/{tid}", timeout=TIMEOUT))
    # Idle for longer than the server's 3 s (its reaper looks every 0.75 s).
    time.sleep(5)
    refused(requests.get(f"{url}/name/{tid}", timeout=TIMEOUT), 404, "expired")


def test_memory_does_not_grow_with_ended_sessions(server):
    url = server.url

    def one_session():
        tid = select(url)
        ok(requests.put(f"{url}/initialize/{tid}", json={"start_time": 0}, timeout=TIMEOUT))
        ok(requests.put(f"{url}/step/{tid}", json={"step": 300}, timeout=TIMEOUT))
        for _ in range(4):  # 20 minutes, 240 samples recorded
            ok(requests.post(f"{url}/advance/{tid}", json={}, timeout=TIMEOUT))
        ok(requests.put(f"{url}/stop/{tid}", timeout=TIMEOUT))

    for _ in range(5):
        one_session()
    warm = server.rss_kib()
    for _ in range(30):
        one_session()
    grown = server.rss_kib() - warm
    # Each session holds its own FMU copy and results while it runs; 30 kept alive would
    # hold well over 30 MiB. Allocator slack stays far below that.
    assert grown < 12 * 1024, f"resident memory grew by {grown} KiB over 30 ended sessions"


def test_cors_and_openapi(server, workspace_root):
    url = server.url
    r = requests.get(f"{url}/name", headers={"Origin": "http://example.test"}, timeout=TIMEOUT)
    assert r.headers.get("access-control-allow-origin") == "*"
    pre = requests.options(f"{url}/advance", headers={
        "Origin": "http://example.test", "Access-Control-Request-Method": "POST",
        "Access-Control-Request-Headers": "content-type"}, timeout=TIMEOUT)
    allowed = pre.headers.get("access-control-allow-methods", "")
    assert pre.status_code == 200 and (allowed == "*" or "POST" in allowed), pre.headers
    served = requests.get(f"{url}/openapi.json", timeout=TIMEOUT).json()
    committed = json.loads((workspace_root / "serve" / "openapi.json").read_text())
    assert served == committed
    # Every path the description names answers (not the server's 404 for unknown paths).
    for path, methods in committed["paths"].items():
        concrete = path.replace("{testcase}", "ies").replace("{testid}", "default")
        for method in methods:
            if (method, path) in {("post", "/testcases/{testcase}/select"),
                                  ("put", "/stop/{testid}")}:
                continue
            body = None if method == "get" else {}
            r = requests.request(method.upper(), f"{url}{concrete}", json=body, timeout=TIMEOUT)
            assert r.status_code != 404 or "no such path" not in r.text, (method, path)
            assert r.status_code != 405, (method, path, r.text)
