"""A node (or a conductor before its t0) that took another run's /clock tick is refused once that
run's wiring has come, naming the run, or after WIRING_WAIT_S with the tick alone
(nodes/participant.py ForeignTick) — and at WIRING_WAIT_S it first looks once more, so that a
wiring that came while its process was busy (not spinning) still names the run. Plain objects, no
ROS: the watch is anything with ``.others`` (run id -> wiring), as the conductor is."""

import types

import pytest

from tractor_sim_ros.nodes import participant
from tractor_sim_ros.nodes.participant import BUSY_MARK, WIRING_WAIT_S, ForeignTick, RunRefused

WIRING = {"run_id": "r0123456789a", "scenario": "plough_1d", "conductor_pid": "42", "host": "vm"}


@pytest.fixture(autouse=True)
def domain(monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "20")


def _tick(monkeypatch, prefix=None):
    monkeypatch.setattr(participant.time, "monotonic", lambda: 100.0)  # the tick taken at 100 s
    watch = types.SimpleNamespace(others={})
    tick = ForeignTick("tcu", watch, 5.59) if prefix is None else ForeignTick("this run", watch, 5.59, prefix)
    return watch, tick


def test_before_the_wait_it_asks_to_be_polled_again_within_20_ms(monkeypatch):
    _watch, tick = _tick(monkeypatch)
    assert tick.due(100.0) == pytest.approx(100.02)
    assert tick.due(100.0 + WIRING_WAIT_S - 0.01) == pytest.approx(100.0 + WIRING_WAIT_S)


def test_the_wiring_seen_names_the_run_at_once(monkeypatch):
    watch, tick = _tick(monkeypatch)
    watch.others["r0123456789a"] = WIRING
    with pytest.raises(RunRefused) as refused:
        tick.due(100.1)
    assert str(refused.value).startswith(f"tcu: {BUSY_MARK} 20: run r0123456789a of scenario plough_1d")


def test_at_the_wait_one_more_look_then_the_tick_alone(monkeypatch):
    _watch, tick = _tick(monkeypatch)
    late = 100.0 + WIRING_WAIT_S + 3.0  # the process did not poll for 3 s (a busy start-up)
    assert tick.due(late) == late  # look once more now: the loop takes what has come
    with pytest.raises(RunRefused) as refused:
        tick.due(late)
    assert str(refused.value) == (
        f"tcu: {BUSY_MARK} 20: its /clock is at t = 5.59 s while tcu has not joined it (its wiring not "
        "seen yet); give this run a domain of its own: tractor-sim launch --domain-id 21 (or ROS_DOMAIN_ID=21)"
    )


def test_a_wiring_taken_in_the_last_look_names_the_run(monkeypatch):
    watch, tick = _tick(monkeypatch)
    late = 100.0 + WIRING_WAIT_S + 3.0
    assert tick.due(late) == late
    watch.others["r0123456789a"] = WIRING  # what the loop took in that look
    with pytest.raises(RunRefused, match="run r0123456789a of scenario plough_1d"):
        tick.due(late)


def test_the_conductors_line_has_no_name_before_it(monkeypatch):
    _watch, tick = _tick(monkeypatch, prefix="")
    late = 100.0 + WIRING_WAIT_S
    tick.due(late)
    with pytest.raises(RunRefused) as refused:
        tick.due(late)
    assert str(refused.value).startswith(f"{BUSY_MARK} 20: its /clock is at t = 5.59 s while this run has not")
