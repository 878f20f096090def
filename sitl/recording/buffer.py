"""The recorded steps not yet in the file: the recorder's buffer, pure numpy (no rerun).

Per row: its simulated time, wall clock (ns), 15-entry plant state and packed controller state
(``autopilot.layout``). Rows given one by one (``put``) are kept as the step's own arrays, not
copied, until ``pack`` joins their bytes to the buffer's (every ``PACK_ROWS`` rows, while they
are still in the CPU's cache); a block the engine wrote itself (``sitl.recording.rows``) joins
as bytes at once (``add_block``). The command is recorded where it changes (None: the one the
row's controller state holds), and so are the setpoint, the mode and arming; ``columns``
decodes it all, vectorised, for a send (``columns.buffered_rows``, ``setpoint_columns``).
"""

from __future__ import annotations

from typing import Any

from autopilot.state import N_STATE
from sitl.recording.columns import buffered_rows, setpoint_columns

#: Rows kept as the step's own arrays before their bytes join the buffer's (while they are
#: still in the CPU's cache, and so that their memory is reused for the next steps' arrays).
PACK_ROWS = 256


class RowBuffer:
    """The rows of one file chunk so far, and the values in force at its last row.

    Attributes:
        n: Rows buffered.
        due_n: The row count at which the recorder looks again (packs, maybe sends).
        cmd, sp, mode, armed: The command (None: the one the controller state holds),
            setpoint (None when disarmed), mode (as given) and arming of the latest row.
        row_sp, row_cmd: The setpoint and command in force at row 0.
        cmds: (row, command) where the command changed.
        changes: (row, setpoint, mode name, armed) where one of them changed.
    """

    __slots__ = ("armed", "changes", "cmd", "cmds", "ctl", "ctl_bytes", "due_n", "full_n",
                 "mode", "n", "row_cmd", "row_sp", "sp", "state", "state_bytes", "t",
                 "wall")  # fmt: skip

    def __init__(self, full_n: int) -> None:
        """An empty buffer that holds a file chunk at ``full_n`` rows."""
        self.full_n = full_n
        self.cmd: Any = None
        self.sp: Any = None
        self.mode: Any = None
        self.armed = True
        self.restart(sp=None, cmd=None)

    def restart(self, *, sp: Any, cmd: Any) -> None:
        """Empty, with setpoint ``sp`` and command ``cmd`` in force at row 0."""
        self.t: list[float] = []
        self.wall: list[int] = []
        self.state: list[Any] = []  # the steps' own float64 arrays (buffers ``join`` takes)
        self.ctl: list[Any] = []
        self.state_bytes, self.ctl_bytes = bytearray(), bytearray()
        self.n = 0
        self.due_n = min(PACK_ROWS, self.full_n)
        self.row_sp: Any = sp
        self.row_cmd: Any = cmd
        self.changes: list[tuple[int, Any, str, bool]] = []
        self.cmds: list[tuple[int, Any]] = []

    def put(
        self, t: float, wall_ns: int, state: Any, ctl: Any, command: Any, setpoint: Any,
        mode: Any, armed: bool,
    ) -> None:  # fmt: skip
        """One step, its arrays kept by reference (setpoint None when disarmed)."""
        n = self.n
        self.t.append(t)
        self.wall.append(wall_ns)
        self.state.append(state)
        self.ctl.append(ctl)
        if command is not self.cmd:
            self.cmds.append((n, command))
            self.cmd = command
        if setpoint is not self.sp or mode is not self.mode or armed is not self.armed:
            self.changes.append((n, setpoint, mode if isinstance(mode, str) else mode.name,
                                 armed))  # fmt: skip
            self.sp, self.mode, self.armed = setpoint, mode, armed
        self.n = n + 1

    def add_block(
        self, n: int, t: list[float], wall: list[int], values: Any, cmds: list[Any],
        changes: list[Any],
    ) -> None:  # fmt: skip
        """A block of ``n`` rows (``StepRows.take``): the rows ``put`` of each would give."""
        self.pack()  # rows given one by one before these stay in front of them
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
                self.changes.append((base + i, sp, mode if isinstance(mode, str) else mode.name,
                                     armed))  # fmt: skip
                self.sp, self.mode, self.armed = sp, mode, armed
        self.n = base + n

    def pack(self) -> None:
        """The rows still held as arrays to bytes (``columns.buffered_rows`` reads those)."""
        states, ctls = self.state, self.ctl
        self.state, self.ctl = [], []
        self.state_bytes += b"".join(states)
        self.ctl_bytes += b"".join(ctls)

    def columns(self, w0_ns: int) -> dict[str, Any]:
        """The buffer decoded for a send (``batch.Buffered``'s fields); wall clocks from w0."""
        self.pack()
        n = self.n
        rows, state = buffered_rows(self.t[:n], self.wall[:n], self.state_bytes, self.ctl_bytes,
                                    self.row_cmd, self.cmds, w0_ns=w0_ns)  # fmt: skip
        sp = setpoint_columns(self.row_sp, self.changes, n)
        return {"rows": rows, "state": state, "changes": self.changes, "sp": sp, "w0_ns": w0_ns}
