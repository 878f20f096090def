"""The recorded steps not yet in the file: the recorder's buffer, pure numpy (no rerun).

Per row: its simulated time, wall clock (ns), 15-entry plant state and packed controller state
(``autopilot.layout``), joined as bytes a block of rows at a time (``add_block``: the rows the
engine, or the recorder for a step handed over, wrote into ``sitl.recording.rows``). The
command is recorded where it changes (None: the one the row's controller state holds), and
so are the setpoint, the mode and arming; ``columns`` decodes it all, vectorised, for a send
(``columns.buffered_rows``, ``setpoint_columns``).
"""

from __future__ import annotations

from typing import Any

from autopilot.state import N_STATE
from sitl.recording.columns import buffered_rows, setpoint_columns


class RowBuffer:
    """The rows of one file chunk so far, and the values in force at its last row.

    Attributes:
        n: Rows buffered.
        cmd, sp: The command (None: the one the controller state holds) and the setpoint
            (None when disarmed) of the latest row.
        row_sp, row_cmd: The setpoint and command in force at row 0.
        cmds: (row, command) where the command changed.
        changes: (row, setpoint, mode name, armed) where one of them changed.
    """

    __slots__ = ("changes", "cmd", "cmds", "ctl_bytes", "n", "row_cmd", "row_sp", "sp",
                 "state_bytes", "t", "wall")  # fmt: skip

    def __init__(self) -> None:
        """An empty buffer."""
        self.cmd: Any = None
        self.sp: Any = None
        self.restart(sp=None, cmd=None)

    def restart(self, *, sp: Any, cmd: Any) -> None:
        """Empty, with setpoint ``sp`` and command ``cmd`` in force at row 0."""
        self.t: list[float] = []
        self.wall: list[int] = []
        self.state_bytes, self.ctl_bytes = bytearray(), bytearray()
        self.n = 0
        self.row_sp: Any = sp
        self.row_cmd: Any = cmd
        self.changes: list[tuple[int, Any, str, bool]] = []
        self.cmds: list[tuple[int, Any]] = []

    def add_block(
        self, n: int, t: list[float], wall: list[int], values: Any, cmds: list[Any],
        changes: list[Any],
    ) -> None:  # fmt: skip
        """A block of ``n`` rows (``StepRows.take``), its changes at their rows."""
        base = self.n
        self.t += t
        self.wall += wall
        self.state_bytes += values[:, :N_STATE].tobytes()
        self.ctl_bytes += values[:, N_STATE:].tobytes()
        for i, cmd in cmds:
            if i < n:
                self.cmds.append((base + i, cmd))
                self.cmd = cmd
        for i, sp, mode, armed in changes:
            if i < n:
                self.changes.append((base + i, sp, mode, armed))
                self.sp = sp
        self.n = base + n

    def columns(self, w0_ns: int) -> dict[str, Any]:
        """The buffer decoded for a send (``batch.Buffered``'s fields); wall clocks from w0."""
        n = self.n
        rows, state = buffered_rows(self.t[:n], self.wall[:n], self.state_bytes, self.ctl_bytes,
                                    self.row_cmd, self.cmds, w0_ns=w0_ns)  # fmt: skip
        sp = setpoint_columns(self.row_sp, self.changes, n)
        return {"rows": rows, "state": state, "changes": self.changes, "sp": sp, "w0_ns": w0_ns}
