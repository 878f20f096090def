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

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from autopilot.layout import unpack_state
from sitl.recording import Recorder, RecorderConfig
from sitl.recording import writer as writer_module
from tests.sitl.recorded_flight import (
    DEPTH_STEPS_AT_S,
    DT_S,
    MODE_TEXTS,
    MOTOR_TEST_AT_S,
    fly,
    same_rows,
)
from tests.sitl.rrd_read import read_column, read_scalars
from tests.sitl.sim_harness import Harness

CHUNK_SIM_S = 3.0  # file chunks of 3 s of simulation: the buffer empties ~30 times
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
        if name == "step_rows":  # the steps come one by one (``record_packed``)
            raise AttributeError(name)

        def call(*args: Any, **kwargs: Any) -> None:
            for r in (*self.packed, *self.valued):
                getattr(r, name)(*args, **kwargs)

        return call


def _open(path: Path, hz: float | None) -> Recorder:
    return Recorder.open(path, metadata={"test": "packed"}, config=RecorderConfig(record_hz=hz))


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, Path]]:
    """(packed, valued) recording of one flight at each rate of ``RATES``."""
    d = tmp_path_factory.mktemp("packed")
    mp = pytest.MonkeyPatch()
    mp.setattr(writer_module, "FILE_CHUNK_SIM_S", CHUNK_SIM_S)
    try:
        paths = {k: (d / f"packed-{k}.rrd", d / f"valued-{k}.rrd") for k in RATES}
        recs = {k: tuple(_open(p, RATES[k]) for p in pair) for k, pair in paths.items()}
        h = Harness()
        fly(h, Both(h.core, [r[0] for r in recs.values()], [r[1] for r in recs.values()]))
    finally:
        mp.undo()
    return paths


@pytest.mark.parametrize("rate", list(RATES))
def test_packed_steps_record_what_their_values_record(
    files: dict[str, tuple[Path, Path]], rate: str
) -> None:
    packed, valued = files[rate]
    same_rows(packed, valued, rate)


@pytest.mark.parametrize("rate", list(RATES))
def test_the_flight_is_in_the_file(files: dict[str, tuple[Path, Path]], rate: str) -> None:
    """The comparison above compares something: the motor test, the disarms, the steps."""
    path = files[rate][0]
    t, rpm = read_scalars(path, "/control/rpm")
    test = (t > MOTOR_TEST_AT_S + 2 * DT_S) & (t < 12.8)
    assert len(t[test]), "want rows during the motor test"
    assert np.all(rpm[test, 1] == 800.0), (
        f"want the 800 rpm motor test command at t=12.37..12.8 got {rpm[test, 1][:3]}"
    )
    _, modes = read_column(path, "/status/mode", "TextLog:text")
    assert modes == MODE_TEXTS, f"want {MODE_TEXTS} got {modes}"
    td, depth = read_scalars(path, "/control/depth_m")
    steps = td[1:][np.diff(np.nan_to_num(depth[:, 0], nan=-1.0)) != 0.0]
    for at in DEPTH_STEPS_AT_S:
        assert np.any(np.abs(steps - at) < 1e-6), f"want a depth step at t={at} got {steps}"
    assert not math.isnan(depth[-1, 2]), "want the last row's actual depth"
