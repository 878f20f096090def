"""The engine's recorded steps as rows it writes itself: state and controller state, compiled.

Recording every physics step through a Python call that kept each step's own arrays cost the
SITL more than its messages did (issue 17): two calls per step, two arrays kept alive per
step, and their memory new to the CPU's caches every step. ``StepRows`` is a small block of
rows the engine fills directly: the compiled vehicle step writes row ``n`` (the 15-entry
plant state, then the ``N_AP`` packed controller state, ``ROW_WIDTH`` floats) as it ends, a
step that ran no compiled step (disarmed, a fault, the ocean moving the hull) writes it with
``sitl.core.compiled.put_row``, and ``put`` adds the row's times and what changed at it (the
command when the controller state does not hold it, the setpoint, the mode, arming). Every
``cap`` rows, or when the recorder's next send is due in wall time, the recorder takes the
block (``drain``) into its buffer. A step handed to ``Recorder.record_packed`` is written
into the same block (a numpy copy of its arrays, then ``put``), so the file is the same
either way (``tests/sitl/test_recording_rows.py``).

One writer: the thread stepping the engine. The recorder drains from that thread (``put``
calls it) or from ``close``; the rows below ``n`` are always complete.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from autopilot.layout import N_AP
from autopilot.state import N_STATE

#: Floats per row: the plant state, then the packed controller state.
ROW_WIDTH = N_STATE + N_AP
#: Rows a block holds (the recorder drains it at ``cap`` <= this).
BLOCK_ROWS = 256
_now_ns = time.time_ns


class StepRows:
    """A block of recorded steps: their values in ``data``, their times and changes in lists.

    Attributes:
        data: ``BLOCK_ROWS`` x ``ROW_WIDTH`` floats; rows below ``n`` are recorded steps.
        n: Rows filled.
        cap: The block is drained when ``n`` reaches this (set by the recorder).
        due_ns: ...or when a row's wall clock reaches this (ns; the recorder's next send).
        t: Each row's simulated time (s). wall: Each row's wall clock (ns).
        cmds: (row, command) where the command changed: an ``ActuatorCommand``, or None for
            the one the row's controller state holds.
        changes: (row, setpoint or None when disarmed, mode name, armed) where one of them
            changed.
        cmd, sp, mode, armed: The values of the latest row (what a change is measured from).
    """

    __slots__ = ("armed", "cap", "changes", "cmd", "cmds", "data", "drain", "due_ns", "mode",
                 "n", "sp", "t", "wall")  # fmt: skip

    def __init__(self, drain: Callable[[], None]) -> None:
        """An empty block; ``drain`` (the recorder's) empties it into the recorder's buffer."""
        self.data: npt.NDArray[np.float64] = np.zeros((BLOCK_ROWS, ROW_WIDTH))
        self.n, self.cap, self.due_ns = 0, BLOCK_ROWS, 0
        self.t: list[float] = []
        self.wall: list[int] = []
        self.cmds: list[tuple[int, Any]] = []
        self.changes: list[tuple[int, Any, str, bool]] = []
        self.cmd: Any = None
        self.sp: Any = None
        self.mode: Any = None
        self.armed = True
        self.drain = drain

    def put(
        self, t: float, cmd: Any, sp: Any, mode: Any, armed: bool, *, wall_ns: int | None = None
    ) -> None:
        """Row ``n`` (its values already in ``data``) is the step at ``t``: keep it.

        Args:
            t: Simulated time (s).
            cmd: The command sent to the plant when the row's controller state does not hold
                it (disarmed, a motor test), else None.
            sp: The setpoint in force (None while disarmed: no channel is in force).
            mode: The active mode (its ``name`` is recorded).
            armed: Whether the vehicle is armed.
            wall_ns: The row's wall clock (ns); None: read now.
        """
        i = self.n
        self.t.append(t)
        if wall_ns is None:
            wall_ns = _now_ns()
        self.wall.append(wall_ns)
        self._note(i, cmd, sp, mode, armed)
        self.n = i = i + 1
        if i >= self.cap or wall_ns >= self.due_ns:
            self.drain()

    def put_run(self, t: list[float], cmd: Any, sp: Any, mode: Any, armed: bool) -> None:
        """Keep rows ``n`` to ``n + len(t) - 1`` (values in ``data``), steps at the times ``t``.

        The steps have one command, setpoint, mode and arming; each is kept as ``put`` would
        keep it, with the wall clock read once for all of them (a block of steady steps,
        ``Engine._steady``).
        """
        i, count = self.n, len(t)
        wall_ns = _now_ns()
        self.t += t
        self.wall += [wall_ns] * count
        self._note(i, cmd, sp, mode, armed)
        self.n = i = i + count
        if i >= self.cap or wall_ns >= self.due_ns:
            self.drain()

    def _note(self, i: int, cmd: Any, sp: Any, mode: Any, armed: bool) -> None:
        """What changed at row ``i`` against the row before it (``cmds``, ``changes``)."""
        if cmd is not self.cmd:
            self.cmds.append((i, cmd))
            self.cmd = cmd
        if sp is not self.sp or mode is not self.mode or armed is not self.armed:
            # the mode's name: all a recording keeps (and no vehicle import for the child)
            self.changes.append((i, sp, getattr(mode, "name", mode), armed))
            self.sp, self.mode, self.armed = sp, mode, armed

    def take(self) -> tuple[int, list[float], list[int], npt.NDArray[np.float64], list[Any],
                            list[Any]]:  # fmt: skip
        """Empty the block: (rows, their times, wall clocks, values copied, cmds, changes)."""
        n, t, wall, cmds, changes = self.n, self.t, self.wall, self.cmds, self.changes
        self.t, self.wall, self.cmds, self.changes = [], [], [], []
        values = self.data[:n].copy()
        self.n = 0
        return n, t[:n], wall[:n], values, cmds, changes
