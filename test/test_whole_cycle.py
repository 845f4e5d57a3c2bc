"""Whole 320 s plough cycle, co-simulated: sanity of every signal and plausibility of the results.

Plausible ranges (issue text): fuel 20-40 L/h, driveline efficiency 75-85 %, distance 450-650 m,
mean slip 3-15 %.
"""

import os

import numpy as np
import pytest

from conftest import SCENARIOS
from tractor_sim_ros.core.runner import run_cosimulation
from tractor_sim_ros.core.scenario import load_scenario


@pytest.fixture(scope="module", params=["plough_1d.yaml", "plough_1d_brixius.yaml"])
def run(request):
    scenario = load_scenario(os.path.join(SCENARIOS, request.param))
    return scenario, run_cosimulation(scenario)


def test_no_nan_and_bounded_states(run):
    scenario, out = run
    s = out.series
    for name, column in s.items():
        if name.startswith("mobility") and scenario.variants["tyre_soil"] == "tyre.simplified_pacejka":
            continue   # the Pacejka wheel has no mobility number (NaN by design)
        assert np.all(np.isfinite(column)), f"{name} has non-finite values"
    z = s["injection_fraction"]
    assert z.min() >= 0.0 and z.max() <= 1.0
    eng = scenario.params["engine"]
    w = s["engine_speed_rad_s"]
    assert w.min() >= eng["min_speed_rad_s"] and w.max() <= eng["max_speed_rad_s"]
    assert s["t_s"][-1] == pytest.approx(320.0)
    assert np.all(np.diff(s["position_m"]) >= 0.0)


def test_results_plausible(run):
    _, out = run
    r = out.results
    assert 20.0 <= r["fuel_l_per_h"] <= 40.0, r
    assert 0.75 <= r["driveline_efficiency"] <= 0.85, r
    assert 450.0 <= r["distance_m"] <= 650.0, r
    for key in ("slip_front_mean", "slip_rear_mean"):
        assert 0.03 <= r[key] <= 0.15, (key, r)


def test_front_lead_gives_more_front_slip(run):
    """With 2 % front lead the rigid 4WD makes the front wheels slip more than the rear."""
    _, out = run
    assert out.results["slip_front_mean"] > out.results["slip_rear_mean"]


def test_repeatable(run):
    scenario, out = run
    again = run_cosimulation(scenario)
    for name in ("engine_speed_rad_s", "vehicle_speed_m_s", "fuel_rate_kg_s"):
        assert np.array_equal(out.series[name], again.series[name])
