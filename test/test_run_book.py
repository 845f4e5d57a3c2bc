"""The conductor's bookkeeping of a hold-mode run (nodes.run_book.RunBook), without ROS: the one
line for a free-running controller gone silent, and what it adds when the plant's own
participants stopped answering as well.

Expected strings written out by hand from the set-up: step H = 0.01 s; the TCU's last command
stamped 3.98 s arrives while the plant is at tick 398 (t = 3.98 s); tick 399 takes it fresh,
tick 400 holds it (one held tick, 0.01 s); the run stops at tick 400 (t = 4 s). That is the line
test_ros_hold_failure's SIGKILLed controller once left under load, when the plant had stalled
too (the conductor's shared-memory port blocked by the killed writer) and the line did not say so."""

from tractor_sim_ros.nodes.run_book import RunBook


def _book() -> RunBook:
    book = RunBook(("engine", "tcu", "cvt"), (1,), 0.01, "hold")
    book.command(1, 3.98, 398, 100.0)
    book.held(1, True)  # tick 399: the fresh command
    book.held(1, False)  # tick 400: held (a miss)
    return book


SILENT = (
    "tcu sent no command for 2.02 s of wall time (timeout 2 s, deadline policy hold): its last command "
    "(stamped t = 3.98 s, reached the plant at t = 3.98 s); the plant ran 0.01 s (1 ticks) on its held "
    "command, to t = 4 s"
)


def test_a_silent_controller_is_named_with_its_last_command_and_the_held_stretch():
    assert _book().silent_message(1, 2.02, 2.0, 400) == SILENT
    # a plant that answers (no stall given, or nobody missing) adds nothing
    assert _book().silent_message(1, 2.02, 2.0, 400, ([], 2.02)) == SILENT


def test_a_plant_that_stalled_as_well_is_said():
    """The held stretch is short (1 tick for a 2 s timeout) because the plant stopped too: its
    participants that have not answered t = 4.01 s (tick 401 = tick 400 + 1) are named, with the
    wall time the tick has waited."""
    line = _book().silent_message(1, 2.02, 2.0, 400, (["engine", "cvt"], 2.02))
    assert line == SILENT + "; the plant stalled there too: no state of t = 4.01 s for 2.02 s from: engine, cvt"
