"""A published BOPTEST client runs an episode against `ies serve`, unchanged.

The client is `volttron-lib-boptest-integration` (PyPI, version pinned in
tests/requirements-boptest.txt), VOLTTRON's wrapper of BOPTEST's REST API:
`BopTestSimIntegrationLocal(url=...)` with the calls of its documented workflow
(`Interface.run_workflow`: name, inputs, measurements, step, initialize, step, advance loop,
KPIs, results) and its forecast calls. It sends form bodies (`requests.put(url, data=...)`),
as BOPTEST's first clients do. Its `Interface` class hard-codes BOPTEST's old address
(0.0.0.0:5000), so the workflow's calls are made here in its order on a client built with
the server's address, as the client's own docstrings show."""
import importlib.metadata
import math

from boptest_integration.boptest_integration import BopTestSimIntegrationLocal


def test_volttron_boptest_client_runs_an_episode(server):
    version = importlib.metadata.version("volttron-lib-boptest-integration")
    print(f"client: volttron-lib-boptest-integration {version}")
    bp = BopTestSimIntegrationLocal(url=server.url)

    assert bp.get_name() == "ies"
    inputs = bp.get_inputs(keys_only=False)
    measurements = bp.get_measurements(keys_only=False)
    assert "P_bar_u" in inputs and "P_sl" in measurements
    assert bp.get_step() == 5

    start_time, length, step = 6 * 3600, 3600, 300
    res = bp.put_initialize(start_time=start_time, warmup_period=900)
    assert res["time"] == start_time
    assert bp.put_step(step=step).status_code == 200

    # A rule-based controller through the client: discharge the battery by the shortfall
    # against the grid's instruction, every other input left to the day-ahead plan.
    u = {"P_bar_u": 0.0, "P_bar_activate": 1}
    times = []
    for _ in range(int(length / step)):
        y = bp.post_advance(data=u)
        if not y:
            break
        times.append(y["time"])
        shortfall = y["instruction"] - y["P_sl"]
        u = {"P_bar_u": max(-40.0, min(40.0, y["P_bar_u"] + 0.5 * shortfall)),
             "P_bar_activate": 1}
    assert times == [start_time + step * (k + 1) for k in range(int(length / step))]
    assert bp.retrieve_time_info()["current_time"] == start_time + length

    kpi = bp.get_kpi()
    assert all(math.isfinite(kpi[k]) for k in ("E_p", "E_t", "E_e", "E_glb", "tdis_tot",
                                                "cost_tot", "ener_tot", "time_rat"))
    points = list(measurements.keys()) + list(inputs.keys())
    res = bp.put_results(point_names=points, start_time=start_time,
                         final_time=start_time + length)
    assert res["status"] == 200
    payload = res["payload"]
    assert len(payload["time"]) == length // 5 + 1
    assert set(points) <= set(payload)

    names = list(bp.get_forecast_points())
    fc = bp.put_forecast(point_names=names, horizon=3600, interval=600)
    assert len(fc["time"]) == 7 and set(names) <= set(fc)
