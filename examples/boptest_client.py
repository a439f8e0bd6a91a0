#!/usr/bin/env python3
"""A simple controller of the IES through `ies serve`'s BOPTEST API, beside P1.

Start the server first (`ies serve`, http://127.0.0.1:8000), then:

    python examples/boptest_client.py [--url http://127.0.0.1:8000] [--hours 24]

Three sessions run the same day (Case 1, capacity 0.25, the scenario's seed):

- "battery tracker": this script's controller. Every 5 s step it reads the measured power
  delivered to the grid `P_sl` and the grid's instruction, and moves the battery's power
  reference `P_bar` by half the shortfall (a discrete integral controller, within +-40 kW);
  every other input is left to the test case's baseline, the day-ahead plan.
- "day-ahead plan": no input overwritten (the baseline alone).
- "P1": the scenario's baseline set to the paper's distributed EMPC P1, no input overwritten.

It prints the KPIs of the three side by side (the paper's E_p, E_t, E_e, E_glb and BOPTEST's
core KPIs) and stops its sessions. Only `requests` is needed.
"""
import argparse
import sys
import time

import requests

KPIS = ["E_p", "E_t", "E_e", "E_glb", "tdis_tot", "cost_tot", "ener_tot", "time_rat"]


def payload(r):
    body = r.json()
    if r.status_code != 200:
        sys.exit(f"{r.request.method} {r.url}: {r.status_code} {body.get('message')}")
    return body["payload"]


class Session:
    def __init__(self, url, scenario, step):
        self.url = url
        r = requests.post(f"{url}/testcases/ies/select", timeout=60)
        self.testid = r.json()["testid"]
        payload(requests.put(self.path("scenario"), json=scenario, timeout=60))
        payload(requests.put(self.path("step"), json={"step": step}, timeout=60))
        self.y = payload(requests.put(self.path("initialize"),
                                      json={"start_time": 0, "warmup_period": 0}, timeout=600))

    def path(self, name):
        return f"{self.url}/{name}/{self.testid}"

    def advance(self, u):
        self.y = payload(requests.post(self.path("advance"), json=u, timeout=600))
        return self.y

    def kpi(self):
        return payload(requests.get(self.path("kpi"), timeout=60))

    def stop(self):
        requests.put(f"{self.url}/stop/{self.testid}", timeout=60)


def battery_tracker(y, gain=0.5):
    """The next battery power reference: the last one plus `gain` times the shortfall."""
    shortfall = y["instruction"] - y["P_sl"]
    p_bar = max(-40.0, min(40.0, y["P_bar_u"] + gain * shortfall))
    return {"P_bar_u": p_bar, "P_bar_activate": 1}


def run(url, name, scenario, hours, step, controller=None):
    start = time.monotonic()
    s = Session(url, scenario, step)
    try:
        for _ in range(int(hours * 3600 / step)):
            y = s.advance(controller(s.y) if controller else {})
            if not y:  # the scenario's end
                break
        kpi = s.kpi()
    finally:
        s.stop()
    print(f"  {name}: {hours} h in {time.monotonic() - start:.0f} s", file=sys.stderr)
    return kpi


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--url", default="http://127.0.0.1:8000")
    ap.add_argument("--hours", type=float, default=24.0)
    ap.add_argument("--no-p1", action="store_true", help="leave P1 out (it takes minutes)")
    args = ap.parse_args()
    case = {"case": 1}
    results = {
        "battery tracker": run(args.url, "battery tracker", dict(case, baseline="schedule"),
                               args.hours, 5, battery_tracker),
        "day-ahead plan": run(args.url, "day-ahead plan", dict(case, baseline="schedule"),
                              args.hours, 300),
    }
    if not args.no_p1:
        results["P1"] = run(args.url, "P1", dict(case, baseline="P1"), args.hours, 300)
    names = list(results)
    print(f"{'KPI':<10}" + "".join(f"{n:>18}" for n in names))
    for k in KPIS:
        cells = "".join(
            f"{results[n][k]:>18.4g}" if results[n][k] is not None else f"{'-':>18}"
            for n in names)
        print(f"{k:<10}{cells}")


if __name__ == "__main__":
    main()
