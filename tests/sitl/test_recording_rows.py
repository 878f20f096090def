"""The engine's own rows (``sitl.recording.rows``) against its steps one by one (``record_packed``).

At the full rate the engine writes each step's row into the recorder's block itself (the
compiled step writes it where the step ends; disarmed steps, faults and an ocean write it with
``put_row``) and the recorder takes the block every few hundred steps or when a send is due.
One flight (``recorded_flight``: mode changes, setpoint steps, a motor test, disarms) is
recorded both ways, in still water and in an ocean, with file chunks of 3 s (the buffer is
emptied and carried over many times, the block drained at odd row counts): both files must
hold the same rows, every entity, every value, at the same simulated times.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sitl.core import simulation
from sitl.recording import Recorder, RecorderConfig
from sitl.recording import rows as rows_module
from sitl.recording import writer as writer_module
from sitl.recording.rows import BLOCK_ROWS, ROW_WIDTH, StepRows
from tests.sitl.recorded_flight import fly, same_rows
from tests.sitl.rrd_read import read_scalars
from tests.sitl.sim_harness import Harness

CHUNK_SIM_S = 3.0
OCEANS = {"still": None, "ocean": "coastal_survey"}


class OneByOne:
    """A recorder the engine can only hand its steps one by one (``record_packed``)."""

    def __init__(self, recorder: Recorder) -> None:
        self._r = recorder
        for name in ("record_packed", "event", "mission", "environment", "navigation", "close"):
            setattr(self, name, getattr(recorder, name))


def _open(path: Path) -> Recorder:
    return Recorder.open(path, metadata={"test": "rows"}, config=RecorderConfig())


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, Path]]:
    """(rows, one by one) recordings of the flight in each water of ``OCEANS``."""
    d = tmp_path_factory.mktemp("rows")
    mp = pytest.MonkeyPatch()
    mp.setattr(writer_module, "FILE_CHUNK_SIM_S", CHUNK_SIM_S)
    out = {}
    try:
        for name, env in OCEANS.items():
            rows_path, single_path = d / f"rows-{name}.rrd", d / f"single-{name}.rrd"
            h = Harness(environment=env, seed=3)
            fly(h, _open(rows_path))
            assert h.core._rows is not None, "want the engine to write its rows itself"
            h = Harness(environment=env, seed=3)
            fly(h, OneByOne(_open(single_path)))
            assert h.core._rows is None, "want the steps handed over one by one"
            out[name] = (rows_path, single_path)
    finally:
        mp.undo()
    return out


@pytest.mark.parametrize("water", list(OCEANS))
def test_rows_record_what_single_steps_record(
    files: dict[str, tuple[Path, Path]], water: str
) -> None:
    rows, single = files[water]
    same_rows(rows, single, water)


@pytest.mark.parametrize("water", list(OCEANS))
def test_every_step_is_in_the_file(files: dict[str, tuple[Path, Path]], water: str) -> None:
    """The comparison compares something: a row for every step to the last, close included."""
    t, depth = read_scalars(files[water][0], "/control/depth_m")
    want = np.arange(round(t[0] / 0.01), 2301) * 0.01
    assert len(t) == len(want), f"want {len(want)} rows (every step to t=23.00) got {len(t)}"
    assert np.allclose(t, want, atol=1e-9), f"want every step's time got {t[:3]}...{t[-3:]}"
    dive = np.ptp(depth[:, 2])
    assert dive > 0.3, f"want the dive (> 0.3 m) in the actual depth got {dive:.2f} m"


def _rows(drains: list[tuple[Any, ...]]) -> StepRows:
    rows = StepRows(lambda: drains.append(rows.take()))
    rows.due_ns = 2**62
    return rows


def test_a_block_is_taken_at_its_cap_with_its_changes(monkeypatch: pytest.MonkeyPatch) -> None:
    drains: list[tuple[Any, ...]] = []
    rows = _rows(drains)
    rows.cap = 3
    sp_a, sp_b, cmd = object(), object(), object()
    clock = iter(range(1000, 1010))
    monkeypatch.setattr(rows_module, "_now_ns", lambda: next(clock))
    for i, (sp, c) in enumerate([(sp_a, None), (sp_a, None), (sp_b, cmd), (sp_b, cmd)]):
        rows.data[rows.n] = i
        rows.put(i * 0.01, c, sp, "GUIDED", True)
    assert len(drains) == 1, f"want one drain at the cap of 3 rows got {len(drains)}"
    n, t, wall, values, cmds, changes = drains[0]
    assert (n, t, wall) == (3, [0.0, 0.01, 0.02], [1000, 1001, 1002]), f"got {(n, t, wall)}"
    assert values.shape == (3, ROW_WIDTH), f"want 3 rows of {ROW_WIDTH} got {values.shape}"
    assert list(values[:, 0]) == [0, 1, 2], f"want each row's values got {values[:, 0]}"
    assert cmds == [(2, cmd)], f"want the command change at row 2 got {cmds}"
    assert changes == [(0, sp_a, "GUIDED", True), (2, sp_b, "GUIDED", True)], f"got {changes}"
    assert rows.n == 1, f"want the fourth row alone in the block got n={rows.n}"
    assert (rows.cmds, rows.changes) == ([], []), (
        f"want no change at the fourth row got {rows.cmds} {rows.changes}"
    )


def test_a_block_is_taken_when_a_send_is_due(monkeypatch: pytest.MonkeyPatch) -> None:
    drains: list[tuple[Any, ...]] = []
    rows = _rows(drains)
    rows.due_ns = 1005
    clock = iter(range(1000, 1000 + BLOCK_ROWS))
    monkeypatch.setattr(rows_module, "_now_ns", lambda: next(clock))
    for i in range(BLOCK_ROWS):
        rows.put(i * 0.01, None, None, "MANUAL", False)
        if drains:
            break
    got = [d[0] for d in drains]
    assert got == [6], f"want the block taken at the row of wall 1005 (6 rows) got {got}"


def test_a_closed_recorder_costs_the_steps_no_drains(tmp_path: Path) -> None:
    """Closed (by its owner, or after a failed send) the block is no longer due every step."""
    rec = _open(tmp_path / "closed.rrd")
    sim = simulation(recorder=rec)
    sim.step(10)
    rec.close()
    rows = rec.step_rows() or sim._rows
    assert rows is not None, "want the engine's block"
    drains = [0]
    real = rows.drain

    def counted() -> None:
        drains[0] += 1
        real()

    rows.drain = counted
    sim.step(BLOCK_ROWS * 3)
    assert drains[0] <= 4, f"want a drain at most every {BLOCK_ROWS} steps got {drains[0]} in 768"
    t, _ = read_scalars(tmp_path / "closed.rrd", "/control/depth_m")
    assert t[-1] == pytest.approx(0.1), f"want the file to end at the close (t=0.10) got {t[-1]}"


def test_a_step_handed_over_between_the_engines_rows_keeps_its_place(tmp_path: Path) -> None:
    rec = _open(tmp_path / "mixed.rrd")
    sim = simulation(recorder=rec)
    sim.step(100)
    rec.record_packed(sim.t + 0.005, sim.s.copy(), sim._st.copy(), sim.command, sim.setpoint,
                      sim.mode, sim.armed)  # fmt: skip
    sim.step(100)
    rec.close()
    t, _ = read_scalars(tmp_path / "mixed.rrd", "/control/depth_m")
    want = sorted([k * 0.01 for k in range(201)] + [1.005])
    assert len(t) == len(want), f"want {len(want)} rows got {len(t)}"
    assert np.allclose(t, want, atol=1e-9), f"want the rows in time order got {t[98:104]}"
