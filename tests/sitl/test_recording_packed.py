"""``Recorder.record_packed`` (the engine's vectors) against ``Recorder.record`` (its values).

One in-process flight is recorded twice at each rate: once as the engine records it now (its
own state and packed controller-state arrays, kept by reference, the command only when the
vector does not hold it), once from the values the engine used to hand over (a copy of the
state, ``Simulation.command``, the unpacked controller state, the mode's name). The flight has
mode changes, setpoint steps off the grid, a motor test (a command the vector does not hold),
its time-out disarm, a re-arm and file chunks of a few seconds (the buffer is emptied and
carried over many times). Both files must hold the same rows: every entity, every value, at
the same simulated times (only the wall clock differs).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.layout import unpack_state
from sitl.recording import Recorder, RecorderConfig
from sitl.recording import recorder as recorder_module
from tests.sitl.rrd_read import read_column, read_scalars, rows_by_entity
from tests.sitl.sim_harness import Harness

DT_S = 0.01
CHUNK_SIM_S = 3.0  # file chunks of 3 s of simulation: the buffer empties ~30 times
ARM, MODE, YAW, SPEED = 400, 176, 115, 178
GUIDED, MANUAL = 4, 19
RATES = {"full": None, "10hz": 10.0}


class Both:
    """The engine's recorder: each packed step to ``packed``, its values to ``valued``."""

    def __init__(self, sim: Any, packed: list[Recorder], valued: list[Recorder]) -> None:
        self.sim, self.packed, self.valued = sim, packed, valued

    def record_packed(self, t: float, state: Any, ctl: Any, command: Any, setpoint: Any,
                      mode: Any, armed: bool) -> None:  # fmt: skip
        for r in self.packed:
            r.record_packed(t, state, ctl, command, setpoint, mode, armed)
        refs = unpack_state(ctl.copy())  # what the engine's view of its vector read
        for r in self.valued:
            r.record(t, state=state.copy(), command=self.sim.command, setpoint=setpoint,
                     ap_state=refs, mode=mode.name, armed=armed)  # fmt: skip

    def __getattr__(self, name: str) -> Any:
        def call(*args: Any, **kwargs: Any) -> None:
            for r in (*self.packed, *self.valued):
                getattr(r, name)(*args, **kwargs)

        return call


def _open(path: Path, hz: float | None) -> Recorder:
    return Recorder.open(path, metadata={"test": "packed"}, config=RecorderConfig(record_hz=hz))


def _run_to(h: Harness, t_s: float) -> None:
    while h.sim.t < t_s - 1e-9:
        h.sim.step()


def _depth_target(h: Harness, depth_m: float) -> None:
    h.feed(
        mavlink.MAVLink_set_position_target_global_int_message(
            0, 1, 1, 6, 0x0DFB, 0, 0, -depth_m, 0, 0, 0, 0, 0, 0, 0, 0
        )
    )


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, Path]]:
    """(packed, valued) recording of one flight at each rate of ``RATES``."""
    d = tmp_path_factory.mktemp("packed")
    mp = pytest.MonkeyPatch()
    mp.setattr(recorder_module, "FILE_CHUNK_SIM_S", CHUNK_SIM_S)
    try:
        paths = {k: (d / f"packed-{k}.rrd", d / f"valued-{k}.rrd") for k in RATES}
        recs = {k: tuple(_open(p, RATES[k]) for p in pair) for k, pair in paths.items()}
        h = Harness()
        h.core.recorder = Both(h.core, [r[0] for r in recs.values()],
                               [r[1] for r in recs.values()])  # fmt: skip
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
        _run_to(h, 12.345)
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
        for pair in recs.values():
            for r in pair:
                r.close()
    finally:
        mp.undo()
    return paths


def _without_wall_time(path: Path) -> dict[str, list[str]]:
    out = {}
    for entity, rows in rows_by_entity(path).items():
        kept = []
        for row in rows:
            fields = json.loads(row)
            fields.pop("wall_time", None)
            kept.append(json.dumps(fields, sort_keys=True))
        out[entity] = sorted(kept)
    return out


@pytest.mark.parametrize("rate", list(RATES))
def test_packed_steps_record_what_their_values_record(
    files: dict[str, tuple[Path, Path]], rate: str
) -> None:
    packed, valued = (_without_wall_time(p) for p in files[rate])
    assert sorted(packed) == sorted(valued), f"want the same entities got {sorted(packed)}"
    for entity, rows in valued.items():
        got = packed[entity]
        diff = [r for r in got if r not in set(rows)][:1] + [r for r in rows if r not in got][:1]
        assert got == rows, (
            f"{rate} {entity}: want {len(rows)} rows as recorded from the values, got {len(got)};"
            f" first differing rows {diff}"
        )


@pytest.mark.parametrize("rate", list(RATES))
def test_the_flight_is_in_the_file(files: dict[str, tuple[Path, Path]], rate: str) -> None:
    """The comparison above compares something: the motor test, the disarms, the steps."""
    path = files[rate][0]
    t, rpm = read_scalars(path, "/control/rpm")
    test = (t > 12.345 + 2 * DT_S) & (t < 12.8)
    assert len(t[test]), "want rows during the motor test"
    assert np.all(rpm[test, 1] == 800.0), (
        f"want the 800 rpm motor test command at t=12.37..12.8 got {rpm[test, 1][:3]}"
    )
    _, modes = read_column(path, "/status/mode", "TextLog:text")
    # (an arm and a mode change between the same two steps give one change)
    want = ["mode MANUAL (disarmed)", "mode GUIDED", "mode GUIDED (disarmed)", "mode MANUAL",
            "mode GUIDED", "mode GUIDED (disarmed)"]  # fmt: skip
    assert modes == want, f"want {want} got {modes}"
    td, depth = read_scalars(path, "/control/depth_m")
    steps = td[1:][np.diff(np.nan_to_num(depth[:, 0], nan=-1.0)) != 0.0]
    for at in (2.35, 9.14):
        assert np.any(np.abs(steps - at) < 1e-6), f"want a depth step at t={at} got {steps}"
    assert not math.isnan(depth[-1, 2]), "want the last row's actual depth"
