"""One in-process flight for recording tests: mode changes, setpoint steps off the grid, a motor
test (a command the controller state does not hold), its time-out disarm, a re-arm, a disarm.

``fly(h, recorder)`` flies it on a ``Harness`` with the recorder given to the core, and closes
the recorder at t = 23 s. The same flight is deterministic (simulated time, no sockets), so two
recordings of it differ only in their wall clock.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from tests.sitl.rrd_read import rows_by_entity
from tests.sitl.sim_harness import Harness

DT_S = 0.01
ARM, MODE, YAW, SPEED = 400, 176, 115, 178
GUIDED, MANUAL = 4, 19
#: The motor test's start (s) and the depth steps (s), for the tests that look for them.
MOTOR_TEST_AT_S = 12.345
DEPTH_STEPS_AT_S = (2.35, 9.14)
#: Mode texts the flight leaves in ``/status/mode`` (an arm and a mode change between the same
#: two steps give one change).
MODE_TEXTS = ["mode MANUAL (disarmed)", "mode GUIDED", "mode GUIDED (disarmed)", "mode MANUAL",
              "mode GUIDED", "mode GUIDED (disarmed)"]  # fmt: skip


def _run_to(h: Harness, t_s: float) -> None:
    while h.sim.t < t_s - 1e-9:
        h.sim.step()


def _depth_target(h: Harness, depth_m: float) -> None:
    h.feed(
        mavlink.MAVLink_set_position_target_global_int_message(
            0, 1, 1, 6, 0x0DFB, 0, 0, -depth_m, 0, 0, 0, 0, 0, 0, 0, 0
        )
    )


def fly(h: Harness, recorder: Any) -> None:
    """The flight, recorded by ``recorder`` (closed at its end)."""
    h.core.recorder = recorder
    _run_to(h, 0.57)  # disarmed, MANUAL
    assert h.command(ARM, 1).result == 0
    assert h.command(MODE, 1, GUIDED).result == 0
    assert h.command(SPEED, 1, -1, 25).result == 0
    _run_to(h, 2.34)
    _depth_target(h, 5.0)
    _run_to(h, 7.77)
    assert h.command(YAW, 90.0).result == 0
    _run_to(h, 9.13)
    _depth_target(h, 2.5)
    _run_to(h, MOTOR_TEST_AT_S)
    h.core.recorder.event(h.core.t, "test event")
    assert h.core.motor_test(1, 800.0).ok  # the propeller alone: not the vector's command
    _run_to(h, 13.5)  # the test times out after 0.5 s and disarms
    assert not h.core.armed, "want the motor test's time-out to disarm"
    assert h.command(ARM, 1).result == 0
    assert h.command(MODE, 1, MANUAL).result == 0
    _run_to(h, 15.01)
    assert h.command(MODE, 1, GUIDED).result == 0
    _depth_target(h, 4.0)
    _run_to(h, 21.07)
    assert h.command(ARM, 0).result == 0
    _run_to(h, 23.0)
    h.core.recorder.close()


def without_wall_time(path: Path) -> dict[str, list[str]]:
    """Every entity's rows of a file, sorted, without the wall clock (which runs differ in)."""
    out = {}
    for entity, rows in rows_by_entity(path).items():
        kept = []
        for row in rows:
            fields = json.loads(row)
            fields.pop("wall_time", None)
            kept.append(json.dumps(fields, sort_keys=True))
        out[entity] = sorted(kept)
    return out


def same_rows(got_path: Path, want_path: Path, what: str) -> None:
    """Assert two files hold the same rows (every entity, every value, same simulated times)."""
    got, want = without_wall_time(got_path), without_wall_time(want_path)
    assert sorted(got) == sorted(want), f"{what}: want entities {sorted(want)} got {sorted(got)}"
    for entity, rows in want.items():
        have = got[entity]
        diff = [r for r in have if r not in set(rows)][:1] + [r for r in rows if r not in have][:1]
        assert have == rows, (
            f"{what} {entity}: want {len(rows)} rows got {len(have)}; first differing rows {diff}"
        )
