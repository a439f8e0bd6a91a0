"""The default scenario file, read by Python's own TOML parser and checked against the
construction scenarios/README.md documents (independent of the Rust loader)."""
import math
import tomllib

import numpy as np
import pytest


@pytest.fixture(scope="module")
def day(workspace_root):
    with open(workspace_root / "scenarios" / "hot-summer-day.toml", "rb") as f:
        return tomllib.load(f)


def test_design_hour_is_the_plant_nominal_point(day):
    h = day["scenario"]["design_hour"]
    da = day["day_ahead"]
    assert (da["t_a"][h], da["s_ra"][h], da["p_d"][h], da["q_o"][h]) == (30.0, 995.2, 57.5, 65.0)


def test_ambient_temperature_follows_the_documented_cosine_day(day):
    tmin, t_design = 22.5, 30.0
    rise = (1 - math.cos(math.pi * 7 / 10)) / 2
    tmax = tmin + (t_design - tmin) / rise

    def ta(h):
        if 5.5 <= h <= 15.5:
            f = (1 - math.cos(math.pi * (h - 5.5) / 10)) / 2
        else:
            f = (1 + math.cos(math.pi * ((h - 15.5) % 24) / 14)) / 2
        return tmin + (tmax - tmin) * f

    want = [ta(h + 0.5) for h in range(24)]
    np.testing.assert_allclose(day["day_ahead"]["t_a"], want, atol=0.006)


def test_irradiance_follows_the_documented_clear_sky_shape(day):
    sr, ss = 4.85, 19.95
    shape = [max(0.0, math.sin(math.pi * (h + 0.5 - sr) / (ss - sr))) ** 1.25
             if sr < h + 0.5 < ss else 0.0 for h in range(24)]
    k = 995.2 / shape[12]
    np.testing.assert_allclose(day["day_ahead"]["s_ra"], [k * s for s in shape], atol=0.006)
    assert 8.5 < sum(day["day_ahead"]["s_ra"]) / 1000 < 9.3  # kWh/m2 over the day


def test_prices_are_a_plausible_ontario_summer_day(day):
    p = np.array(day["prices"]["p_se"])
    assert p.shape == (24,)
    assert int(p.argmin()) in (3, 4, 5) and int(p.argmax()) in (16, 17, 18)
    assert 15 < p.mean() < 35  # HOEP: 2020 monthly means 11-19, Q1 2021 about 22, 2020-24 mean 29
    pr = day["prices"]
    assert (pr["p_mg"], pr["p_f"], pr["p_cm_factor"], pr["p_pn_factor"]) == (80.0, 0.2, 1.5, 1.5)


def test_xi_shape_and_comfort_band_are_well_formed(day):
    xi = np.array(day["day_ahead"]["xi_shape"])
    assert xi.shape == (24,) and np.all(np.abs(xi) <= 1)
    c = day["comfort"]
    assert c["occupied_hours"] == [8, 19]
    assert c["unoccupied"][0] <= c["occupied"][0] < c["occupied"][1] <= c["unoccupied"][1]
