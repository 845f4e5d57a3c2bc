"""The governor from a measured high idle, the full-throttle part load against a measured table,
and the viscous (thermal) fan drive (issue 28; docs/explanation/engine.md).

Expected values from outside the code: the published rows of
config/engine_tests/nttl1725_varying_power.csv (read here with the csv module), the raw numbers of
config/tractor_t7.yaml (read with yaml), and the formulas written out here:

* Eq. 1 inverted, ``z = (T + k_m T_M) / ((1 + k_m) T_M)``, on the droop line
  ``z = 1 + G1 (w_r - w)`` (full throttle: the request is the rated speed);
* the test conditions: ``T w = P_pto / eta + T_d,nom (w_pto / w_nom) w_pto + P_fan (n / n_r)^3 +
  P_alt + (P_charge + P_standby) (n / n_r)``, the PTO on its 1000 rpm stub;
* the viscous fan: ``f(e) = ((s_min + (s_max - s_min) e) / s_max)^3`` and
  ``de/dt = (e*(P_f) - e) / tau`` (checked against scipy's ODE solver).
"""

import math
import os

import numpy as np
import pytest
import yaml
from bad_tables import assert_refused_in_one_line, published_rows, replace_once
from conftest import SCENARIOS

from tractor_sim_ros.cosim import fast
from tractor_sim_ros.cosim.errors import ConfigError
from tractor_sim_ros.models.auxiliaries import ViscousFanDrive
from tractor_sim_ros.tractor import load_scenario, run_cosimulation
from tractor_sim_ros.tractor.engine import build_engine, fitted_fuel
from tractor_sim_ros.tractor.engine_tests import (
    full_throttle_brake_torque_nm,
    governed_speed_rad_s,
    governor_gain_from_high_idle,
    rated_pto_power_w,
    read_governor_curve,
)

CONFIG = os.path.join(os.path.dirname(__file__), "..", "config")
CURVE_CSV = os.path.join(CONFIG, "engine_tests", "nttl1725_varying_power.csv")
PLOUGH = os.path.join(SCENARIOS, "plough_1d.yaml")
RPM = 2.0 * math.pi / 60.0

#: Regression guards (stored copies of the model's own output, not outside values), rows 1-6:
#: the model's full-throttle speed ratio over the published one minus 1, and the model's fuel
#: ratio (to its full-load fuel at rated speed) over the published one minus 1.
STORED_SPEED_DEVIATIONS = (0.0, -0.0230, -0.0211, -0.0182, -0.0120, 0.0)
STORED_FUEL_DEVIATIONS = (0.0, -0.0183, -0.0246, -0.0605, -0.0747, -0.1313)
#: The governed speed between rated and high idle: within 2.5 % of the published (the droop
#: line is straight, the measured curve rises faster just below full load).
SPEED_BOUND = 0.025
#: Part load, the issue's target: 5 %; met from X ~ 0.67 up, missed below (the model burns less
#: at light load than this 1990s engine, as against the D497 fleet shape): the true bands.
FUEL_BOUND = 0.05
FUEL_MISSED = {"4": (-0.07, -0.05), "5": (-0.09, -0.06), "6": (-0.15, -0.11)}


@pytest.fixture(scope="module")
def raw():
    with open(os.path.join(CONFIG, "tractor_t7.yaml"), encoding="utf-8") as fh:
        return yaml.safe_load(fh)


@pytest.fixture(scope="module")
def published():
    return published_rows(CURVE_CSV)


@pytest.fixture(scope="module")
def model():
    sc = load_scenario(PLOUGH)
    p = sc.params
    e = p["engine"]
    wr = e["rated_speed_rad_s"]
    p_rated = rated_pto_power_w(p["pto"], p["auxiliaries"], wr, e["power_max_w"])
    return p, build_engine(p), fitted_fuel(p)[3], wr, p_rated


def hand_brake_torque_nm(x, w, raw, p_rated_w):
    """The test conditions of the module doc at PTO power X P_pto,r and crank speed w."""
    aux, pto = raw["auxiliaries"], raw["pto"]
    r = w / (raw["engine"]["rated_speed_rpm"] * RPM)
    w_pto = 1000.0 * RPM
    anc_w = 1e3 * (
        aux["fan_power_at_rated_kw"] * r**3
        + aux["alternator_power_kw"]
        + (aux["charge_pump_power_at_rated_kw"] + aux["hydraulic_standby_power_at_rated_kw"]) * r
    )
    p_b = x * p_rated_w / pto["efficiency"] + pto["drag_torque_at_nominal_nm"] * w_pto + anc_w
    return p_b / w


# ----------------------------------------------------------------------------- the published table
@pytest.mark.check
def test_the_table_reads_as_published(published):
    rows = read_governor_curve(CURVE_CSV)
    assert len(rows) == len(published) == 6
    rated = next(r for r in published if r["use"] == "rated")
    for row, got in zip(published, rows):
        assert got.source == row["source"] and "1725" in got.source
        assert got.pto_power_ratio == float(row["pto_power_kw"]) / float(rated["pto_power_kw"])
        assert got.engine_speed_ratio == float(row["engine_speed_rpm"]) / float(rated["engine_speed_rpm"])
        assert got.relative_fuel == float(row["fuel_l_per_h"]) / float(rated["fuel_l_per_h"])
    # the high idle: 2267 / 2100 rpm = 1.0795
    assert rows[-1].use == "high_idle" and rows[-1].engine_speed_ratio == pytest.approx(2267 / 2100, rel=1e-12)


# ----------------------------------------------------------------------------- the governor
@pytest.mark.check
def test_the_droop_is_derived_from_the_measured_high_idle(model, raw):
    """The file's G1 is the one that puts the model's no-load full-throttle speed (test
    conditions, X = 0.77 / 86.47) at 1.0795 x rated; there Eq. 1 inverted lies on the droop line
    (by hand, from the raw numbers)."""
    p, eng, _m, wr, p_rated = model
    rows = read_governor_curve(CURVE_CSV)
    hi = rows[-1]
    g1 = governor_gain_from_high_idle(eng, hi, p["pto"], p["auxiliaries"], wr, p_rated)
    assert raw["engine"]["governor_static_gain_s_per_rad"] == pytest.approx(g1, abs=5e-5)  # 0.0485 to 3 figures
    w = hi.engine_speed_ratio * wr
    flt = raw["engine"]["full_load_torque"]
    t_max = float(np.interp(w / RPM, flt["speed_rpm"], flt["torque_nm"]))
    k_m = raw["engine"]["motoring_torque_fraction"]
    t = hand_brake_torque_nm(hi.pto_power_ratio, w, raw, p_rated)
    z = (t + k_m * t_max) / ((1.0 + k_m) * t_max)
    assert z == pytest.approx(1.0 + g1 * (wr - w), abs=1e-9)
    assert full_throttle_brake_torque_nm(hi.pto_power_ratio, w, p["pto"], p["auxiliaries"], wr, p_rated) == (
        pytest.approx(t, rel=1e-12)
    )


@pytest.mark.check
def test_the_governed_speed_against_the_published_rows(model):
    """Rows 2-5, not used to derive G1: the model's speed within 2.5 % of the published."""
    p, eng, _m, wr, p_rated = model
    for i, row in enumerate(read_governor_curve(CURVE_CSV)):
        w = governed_speed_rad_s(eng, row.pto_power_ratio, p["pto"], p["auxiliaries"], wr, p_rated)
        dev = w / wr / row.engine_speed_ratio - 1.0
        assert abs(dev) <= SPEED_BOUND, (row.row, dev)
        assert dev == pytest.approx(STORED_SPEED_DEVIATIONS[i], abs=1e-3)  # regression guard


@pytest.mark.check
def test_the_full_throttle_part_load_against_the_published_rows(model):
    """The fuel at each row's PTO power and the model's governed speed, over the model's at full
    load and rated speed, against the published ratio: within 5 % from X = 0.67 up; the true
    deviation below (FUEL_MISSED)."""
    p, eng, fuel, wr, p_rated = model
    ref_t = full_throttle_brake_torque_nm(1.0, wr, p["pto"], p["auxiliaries"], wr, p_rated)
    ref = fuel.fuel_rate_kg_s(wr, ref_t * wr)
    for i, row in enumerate(read_governor_curve(CURVE_CSV)):
        w = governed_speed_rad_s(eng, row.pto_power_ratio, p["pto"], p["auxiliaries"], wr, p_rated)
        t = full_throttle_brake_torque_nm(row.pto_power_ratio, w, p["pto"], p["auxiliaries"], wr, p_rated)
        dev = fuel.fuel_rate_kg_s(w, t * w) / ref / row.relative_fuel - 1.0
        if row.row in FUEL_MISSED:
            lo, hi = FUEL_MISSED[row.row]
            assert lo < dev < hi, (row.row, dev)
        else:
            assert abs(dev) <= FUEL_BOUND, (row.row, dev)
        assert dev == pytest.approx(STORED_FUEL_DEVIATIONS[i], abs=1e-3)  # regression guard


@pytest.mark.check
@pytest.mark.parametrize(
    "edit, needles",
    [
        (replace_once(",fuel_l_per_h,", ",fuel,"), ("missing column 'fuel_l_per_h'",)),
        (replace_once("3,57.76,2202,", "3,57.76,2160,"), ("data row 3, column engine_speed_rpm", "speed rises")),
        (replace_once("5,19.59,2257,11.81,validation,", "5,19.59,2257,11.81,high_idle,"), ("2 rows of use high_idle",)),
        (replace_once("4,38.81,2233,16.18,validation,", "4,38.81,2233,16.18,idle,"), ("data row 4, column use",)),
        (replace_once("2,76.12,2170,23.95,", "2,76.12,2170,n/a,"), ("data row 2, column fuel_l_per_h", "not a number")),
    ],
)
def test_bad_governor_rows(tmp_path, edit, needles):
    """Bad input is one line naming the file, the row and the column (ConfigError: exit 2)."""
    assert_refused_in_one_line(tmp_path, CURVE_CSV, edit, read_governor_curve, needles)


# ----------------------------------------------------------------------------- the viscous fan
DRIVE = ViscousFanDrive(0.33, 0.75, 100e3, 300e3, 60.0)


@pytest.mark.check
def test_the_fan_drive_by_hand():
    assert DRIVE.power_factor(1.0) == pytest.approx(1.0, rel=1e-15)
    assert DRIVE.power_factor(0.0) == pytest.approx((0.33 / 0.75) ** 3, rel=1e-14)  # 0.0852
    assert DRIVE.power_factor(0.5) == pytest.approx(((0.33 + 0.21) / 0.75) ** 3, rel=1e-14)
    assert DRIVE.target_engagement(50e3) == 0.0 and DRIVE.target_engagement(400e3) == 1.0
    assert DRIVE.target_engagement(250e3) == pytest.approx(0.75, rel=1e-14)


@pytest.mark.check
def test_the_engagement_solves_its_ode():
    """Against scipy's solve_ivp of de/dt = (e* - e) / tau at a held fuel power."""
    from scipy.integrate import solve_ivp

    sol = solve_ivp(lambda t, e: (0.75 - e) / 60.0, (0.0, 45.0), [0.2], rtol=1e-11, atol=1e-13)
    assert DRIVE.advance(0.2, 250e3, 45.0) == pytest.approx(sol.y[0, -1], abs=1e-9)
    # two half steps are one step (the exact solution), and it tends to e*
    assert DRIVE.advance(DRIVE.advance(0.9, 150e3, 10.0), 150e3, 10.0) == pytest.approx(
        DRIVE.advance(0.9, 150e3, 20.0), abs=1e-15
    )
    assert DRIVE.advance(0.9, 150e3, 1e4) == pytest.approx(0.25, abs=1e-12)


@pytest.fixture(scope="module")
def viscous_runs():
    """The 320 s plough cycle with the viscous fan, compiled and Python (and the fixed fan)."""
    out = {}
    previous = fast.MODE
    try:
        for compiled in (True, False):
            fast.MODE = "compiled" if compiled else "python"
            out[compiled] = run_cosimulation(load_scenario(PLOUGH, overrides={"auxiliaries.fan_drive": "viscous"}))
        fast.MODE = "compiled"
        out["fixed"] = run_cosimulation(load_scenario(PLOUGH))
    finally:
        fast.MODE = previous
    return out


def test_the_viscous_fan_in_the_plough_cycle(viscous_runs, raw):
    """The audit closes; the fan's energy is the hand recurrence over the logged fuel and speed;
    a part-loaded engine's fan slips, so it takes less than the fixed fan; the compiled kernel
    gives the Python step's numbers."""
    co, py, fixed = viscous_runs[True], viscous_runs[False], viscous_runs["fixed"]
    r = co.results
    assert abs(r["energy_balance_residual"]) < 1e-4
    for name in co.series:
        a, b = np.asarray(co.series[name], dtype=float), np.asarray(py.series[name], dtype=float)
        assert np.allclose(a, b, rtol=1e-12, atol=0.0, equal_nan=True), name
    aux, e = raw["auxiliaries"], raw["engine"]
    s_min, s_max = aux["fan_slip_ratio_disengaged"], aux["fan_slip_ratio_engaged"]
    lhv = e["fuel_lower_heating_value_mj_per_kg"] * 1e6
    sc = load_scenario(PLOUGH)
    eng = build_engine(sc.params)
    wr = e["rated_speed_rpm"] * RPM
    rated_fuel_w = eng.fuel_rate_kg_s(wr, eng.full_load_torque(wr), 1.0) * lhv
    lo = aux["fan_engagement_low_fuel_fraction"] * rated_fuel_w
    hi = aux["fan_engagement_high_fuel_fraction"] * rated_fuel_w
    t, w, q = co.series["t_s"], co.series["engine_speed_rad_s"], co.series["fuel_rate_kg_s"]
    h = float(t[1] - t[0])
    p_fan, tau = aux["fan_power_at_rated_kw"] * 1e3, aux["fan_engagement_time_constant_s"]
    eng_e, fan = aux["fan_engagement_initial"], np.zeros_like(t)
    for k in range(1, len(t)):
        # the step from t_(k-1): the fan at the engagement so far and the speed of t_(k-1) (speed
        # in, outputs of t_k), then the engagement follows that step's fuel power (logged at t_k)
        fan[k] = ((s_min + (s_max - s_min) * eng_e) / s_max) ** 3 * p_fan * (w[k - 1] / wr) ** 3
        target = min(max((q[k] * lhv - lo) / (hi - lo), 0.0), 1.0)
        eng_e = target + (eng_e - target) * math.exp(-h / tau)
    assert np.allclose(co.series["loss_fan_w"][1:], fan[1:], rtol=1e-6)
    assert r["energy_loss_fan_j"] < 0.95 * fixed.results["energy_loss_fan_j"]
    assert r["fuel_l_per_h"] < fixed.results["fuel_l_per_h"]


@pytest.mark.check
def test_the_fit_does_not_depend_on_the_fan_drive():
    """The test points were measured at full load, the fan engaged: the fit is the same."""
    a = fitted_fuel(load_scenario(PLOUGH).params)[2]
    b = fitted_fuel(load_scenario(PLOUGH, overrides={"auxiliaries.fan_drive": "viscous"}).params)[2]
    assert a.indicated_efficiency == b.indicated_efficiency and a.fmep_b_pa_s_per_m == b.fmep_b_pa_s_per_m


@pytest.mark.check
@pytest.mark.parametrize(
    "overrides, key",
    [
        ({"auxiliaries.fan_slip_ratio_disengaged": 0.8}, "auxiliaries.fan_slip_ratio_disengaged"),
        ({"auxiliaries.fan_engagement_low_fuel_fraction": 0.9}, "auxiliaries.fan_engagement_low_fuel_fraction"),
    ],
)
def test_a_bad_fan_drive_is_one_line(overrides, key):
    with pytest.raises(ConfigError) as err:
        load_scenario(PLOUGH, overrides={"auxiliaries.fan_drive": "viscous", **overrides})
    msg = str(err.value)
    assert "\n" not in msg and key in msg, msg


@pytest.mark.check
def test_the_docs_table_is_the_model(model):
    """docs/explanation/engine.md's governor table: every published row as in the CSV, the model's
    speed and fuel ratios as computed here (4 decimals)."""
    p, eng, fuel, wr, p_rated = model
    page = os.path.join(os.path.dirname(__file__), "..", "docs", "explanation", "engine.md")
    with open(page, encoding="utf-8") as fh:
        uses = ("| rated |", "| validation |", "| high_idle |")
        # the rows of this table: "| <row number> | <use> | ..."
        lines = [ln for ln in fh if any(ln.startswith(f"| {k} {u}") for k in range(1, 10) for u in uses)]
    rows = read_governor_curve(CURVE_CSV)
    assert len(lines) == len(rows)
    ref_t = full_throttle_brake_torque_nm(1.0, wr, p["pto"], p["auxiliaries"], wr, p_rated)
    ref = fuel.fuel_rate_kg_s(wr, ref_t * wr)
    for ln, row in zip(lines, rows):
        cells = [c.strip() for c in ln.strip().strip("|").split("|")]
        assert cells[0] == row.row and cells[1] == row.use
        assert float(cells[2]) == row.pto_power_kw and float(cells[4]) == row.engine_speed_rpm
        assert float(cells[8]) == row.fuel_l_per_h
        w = governed_speed_rad_s(eng, row.pto_power_ratio, p["pto"], p["auxiliaries"], wr, p_rated)
        t = full_throttle_brake_torque_nm(row.pto_power_ratio, w, p["pto"], p["auxiliaries"], wr, p_rated)
        assert float(cells[5]) == pytest.approx(row.engine_speed_ratio, abs=5e-5)
        assert float(cells[6]) == pytest.approx(w / wr, abs=5e-5)
        assert float(cells[9]) == pytest.approx(row.relative_fuel, abs=5e-5)
        assert float(cells[10]) == pytest.approx(fuel.fuel_rate_kg_s(w, t * w) / ref, abs=5e-5)
