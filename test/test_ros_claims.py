"""Claims of the docs (docs/how-to/ros.md, docs/reference/speed.md) about `tractor-sim launch` that
no other test covers: the pacing figures of
--rtf, the default bag location, --startup-timeout, --domain-id. (The Brixius tyre through the
nodes, bit-identical to its run: test_variant_combinations.py's launched cover.)

No test assumes how long start-up or a tick takes: each waits for the command to end (deadlines
far above any machine's start-up), and timing is only compared against what the run reports.
Every rclpy process inherits ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (conftest); the launcher
sets it for its nodes as well.
"""

import json
import os
import re
import subprocess
from pathlib import Path

import pytest
from conftest import ROOT

pytestmark = pytest.mark.ros

import shared_launches  # noqa: E402
from test_ros_lockstep import PY, SCENARIO, _env, _pids, procs  # noqa: E402,F401  (procs: the fixture)

DEADLINE_S = 120.0


def _launch(procs, scenario, *args, cwd=ROOT, env=None):
    """`tractor-sim launch SCENARIO ARGS` in ``cwd``; its nodes are killed at teardown."""
    p = subprocess.Popen(
        [PY, "-m", "tractor_sim_ros.cli", "launch", scenario, *args],
        cwd=cwd,
        env=env or _env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    procs.procs.append(p)
    out, err = p.communicate(timeout=DEADLINE_S)
    procs.node_pids += _pids(err)
    return p.returncode, out, err


# ----------------------------------------------------------------------------- --rtf
def test_rtf_run_reports_pacing_and_is_never_faster(paced_plough_run):
    """`--rtf 2 --duration 16` (the session's paced run, shared_launches: the claim holds for any
    factor and duration): paced at START_RTF until the parameter probe has its answers, then at
    rtf 2 (`ros2 param set /tractor/conductor rtf 2`, re-anchored at the last tick published:
    nodes/conductor.py set_rtf; set before t0, the whole run is at 2). The JSON has the pacing
    errors, and the stretch at rtf 2 took at least its cycle time / rtf of wall time (ticks are
    never published before they are due)."""
    rtf, duration = 2.0, 16.0
    assert (shared_launches.RTF, shared_launches.DURATION_S) == (rtf, duration)
    assert shared_launches.START_RTF < rtf  # the stretch before the change is slower, never faster
    assert paced_plough_run["rc"] == 0, paced_plough_run["err"]
    res = paced_plough_run["results"]
    assert res["rtf_target"] == rtf and res["ticks"] == 1600  # 16 s / 10 ms
    # the probe's change: to rtf 2 (twice if the first response was lost and it asked again), none
    # if it came before t0. The rest is anchored at the last: tick t_a, published w_a after t0;
    # t_k is due at w_a + (t_k - t_a) / rtf
    changes = res["rtf_changes"]
    assert all(c["rtf"] == rtf for c in changes), changes
    t_a, w_a = (changes[-1]["t_s"], changes[-1]["anchor_wall_s"]) if changes else (0.0, 0.0)
    assert all(0.0 <= c["anchor_wall_s"] <= c["wall_s"] for c in changes), changes  # anchored before asked
    # at least half the run at rtf 2, so the figures are of a real stretch: the probe answered
    # within 8 s of the cycle, 32 s of wall at START_RTF after t0 (started before the launch it
    # answered before t0 in 5 runs, 3 of them on one core beside a busy loop; started only after
    # the first tick, 3.8 s after t0)
    assert t_a <= duration / 2, changes
    paced_s = (duration - t_a) / rtf  # the wall time the stretch at rtf 2 is owed
    for key in ("pacing_error_max_s", "pacing_error_mean_s", "pacing_error_end_s"):
        assert isinstance(res[key], float), key
    assert res["wall_s"] - w_a >= paced_s - 1e-6  # never faster than asked
    assert res["real_time_factor"] <= rtf * (1 + 1e-6)
    assert res["pacing_error_end_s"] == pytest.approx(res["wall_s"] - w_a - paced_s, abs=1e-9)
    assert res["pacing_error_end_s"] >= -1e-6
    # a tick is published when due or late, never early: every error is >= 0, so mean <= max
    assert -1e-6 <= res["pacing_error_mean_s"] <= res["pacing_error_max_s"] + 1e-12
    print(f"rtf changes {changes}; wall {res['wall_s']:.3f} s")


# ----------------------------------------------------------------------------- --bag without PATH
def test_bag_without_path_goes_to_bags_scenario_timestamp(views_every_4_ticks_bag_run, tmp_path):
    """`launch --bag` (no PATH) records into bags/<scenario>-<YYYYmmdd-HHMMSS>/ under the working
    directory, says where, and `tractor-sim report` reads that bag. The session's composed 1 s
    run with `--bag` last (shared_launches: with `--views 4` for test_ros_views, which changes the
    views' rate only, not where the bag goes nor what the report reads)."""
    run = views_every_4_ticks_bag_run
    rc, err, cwd = run["rc"], run["err"], Path(run["cwd"])
    assert rc == 0, err
    made = os.listdir(cwd / "bags")
    assert len(made) == 1 and re.fullmatch(r"plough_1d-\d{8}-\d{6}", made[0]), made
    bag = cwd / "bags" / made[0]
    assert (bag / "metadata.yaml").is_file()
    assert f"tractor-sim: bag: {bag}" in err
    live = json.loads(Path(run["json"]).read_text())
    assert live["bag"] == str(bag)
    from tractor_sim_ros.cli import main

    assert main(["report", str(bag), "--json", str(tmp_path / "rep.json")]) == 0
    rep = json.loads((tmp_path / "rep.json").read_text())
    assert rep["complete"] is True and rep["scenario"] == "plough_1d"
    for key in (
        "fuel_l_per_h",
        "driveline_efficiency",
        "distance_m",
        "slip_front_mean",
        "slip_rear_mean",
        "duration_s",
    ):
        assert rep[key] == pytest.approx(live[key], rel=1e-9), key


# ----------------------------------------------------------------------------- --startup-timeout
def test_startup_timeout_names_the_node_that_is_not_ready(procs):
    """`--without tcu` and nobody provides one: after --startup-timeout the run stops with exit 1,
    the conductor names tcu as the participant that never appeared (the nodes waiting for tcu's
    topic wait a little longer, so none of them is blamed), and no bystander is blamed for the stop."""
    # long enough for every started node to come up on a slow, busy machine (on one core beside
    # another test run the engine took over 3 s): only the node that was never started is named
    rc, _out, err = _launch(procs, SCENARIO, "--without", "tcu", "--startup-timeout", "12", "--duration", "1")
    assert rc == 1, err
    assert re.search(r"not ready after 12 s: never appeared: tcu \(no node publishes /tractor/tcu/state", err), err
    assert "participant cvt" not in err and "participant engine" not in err, err
    assert "first tick" not in err
    assert "died during start-up" not in err, err  # nobody died: tcu never came
    assert err.strip().splitlines()[-1].startswith("tractor-sim: error: "), err


# ----------------------------------------------------------------------------- the roll call
def test_a_short_launch_on_a_free_domain_does_not_wait_out_the_roll_call():
    """A 0.1 s launch on a domain nobody else is on (this group's: its tests run one after
    another) ends as soon as its nodes have ended: its roll call stops once the census shows
    that nobody can answer it (launcher.DomainWatch, docs/how-to/ros.md), not at the end of its
    window. The window here is WINDOW_S, far above any machine's start-up (a loaded machine's
    1-7 s), so that the run ending before it is the rule's doing, whatever the load; the default
    window (ROLL_CALL_S) is the same code with 3.5 s. The launch as ``tractor-sim launch`` makes
    it (cli.launch: the roll call first, then the launcher), in this process."""
    import time

    from tractor_sim_ros.launcher import Launcher, RollCall
    from tractor_sim_ros.nodes.launch_plan import RunRequest, new_run_id

    window_s = 60.0
    domain = int(os.environ["ROS_DOMAIN_ID"])
    run_id = new_run_id()
    t = time.monotonic()
    roll_call = RollCall(domain, run_id, wait_s=window_s)
    request = RunRequest(SCENARIO, duration_s=0.1, run_id=run_id)
    lines: list[str] = []
    try:
        out = Launcher(request, domain_id=domain, quiet=True, log=lines.append, roll_call=roll_call).run()
    finally:
        roll_call.stop()
    took_s = time.monotonic() - t
    assert out.code == 0 and out.results["status"] == "ok", (out.message, lines)
    assert out.results["ticks"] == 10  # 0.1 s of 10 ms ticks (config/scenarios/plough_1d.yaml)
    assert roll_call.watch.moot and roll_call.watch.strangers == [], roll_call.watch.strangers
    assert roll_call.refusal == "" and roll_call.error == ""
    # nobody but this run was ever on the domain: the roll call asked the census only, with no
    # DDS participant of its own (launcher.RollCall._census_only)
    assert not roll_call.asked_dds and roll_call.shm == set()
    assert took_s < window_s / 2, took_s
    # its conductor's claim of the domain (nodes.census.write_claim) went with its run
    from tractor_sim_ros.nodes.census import claim_path

    assert out.pids and not [p for p in out.pids.values() if os.path.exists(claim_path(domain, p))], out.pids


# ----------------------------------------------------------------------------- --domain-id
def test_domain_id_reaches_every_node(procs, tmp_path):
    domain = str(200 + os.getpid() % 30)  # not this test process's domain (conftest: 40..89)
    assert domain != os.environ["ROS_DOMAIN_ID"]
    rc, _out, err = procs.launch(
        "--duration", "1", "--quiet", "--domain-id", domain, "--json", str(tmp_path / "r.json")
    )
    assert rc == 0, err
    seen = json.loads((tmp_path / "r.json").read_text())["child_environment"]
    assert len(seen) == 7, seen
    assert {e["ROS_DOMAIN_ID"] for e in seen.values()} == {domain}
    assert {e["ROS_AUTOMATIC_DISCOVERY_RANGE"] for e in seen.values()} == {"LOCALHOST"}
