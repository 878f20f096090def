"""End to end: the real ``python -m sitl`` process records a run; read the ``.rrd`` back.

A pymavlink client (loopback, ephemeral port) flies a depth step through a SITL running as fast
as it can with ``--record``, stops it with SIGTERM and checks the file against what the client
saw on the wire. Further runs check SIGINT and ``--duration`` and review a paper scenario run.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pymavlink import mavutil

from ground import review as rv
from tests.sitl.rrd_read import read_column, read_scalars, static_text
from tests.sitl.sitl_client import REPO

pytestmark = pytest.mark.integration

DT_S = 0.01
WALL_S = 20.0  # bound on any single wait and on process exit (s, wall)
EXIT_WALL_S = 5.0
MAX_RPM = 6000.0
RPM = 5000.0
DEPTH_FROM_M, DEPTH_TO_M = 5.0, 15.0
STEP_AFTER_S = 40.0  # the depth step goes out once the client has seen this much sim time
HOLD_AFTER_S = 25.0  # sim time flown after the step before disarming
DEPTH_MATCH_TOL_M = 0.001  # relative_alt is integer mm; samples are at the same instant
TIME_MATCH_TOL_S = 1e-6
STEP_TIME_TOL_S = DT_S + 1e-6  # setpoint change within one step of the echo's time
DEPTH_SETTLE_LIMIT_S = 15.0  # autopilot acceptance: 5 -> 15 m at 5000 rpm settles in 15 s
DEPTH_STEP_TOL_M = 0.1  # from/to of the reviewed step vs. the commanded values
SS_TOL_M = 0.05
GPI, PTGI = 33, 87  # GLOBAL_POSITION_INT, POSITION_TARGET_GLOBAL_INT message ids


def rerun_verify(path: Path) -> subprocess.CompletedProcess[str]:
    exe = Path(sys.executable).parent / "rerun"
    cmd = [str(exe)] if exe.is_file() else [sys.executable, "-m", "rerun_cli"]
    return subprocess.run(
        [*cmd, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=60
    )


def assert_verifies(path: Path) -> None:
    assert path.is_file(), f"want a recording at {path}"
    res = rerun_verify(path)
    assert res.returncode == 0, f"want rerun rrd verify OK got {res.returncode}: {res.stderr}"


# --------------------------------------------------------------------------- the client
class Client:
    """``python -m sitl --speedup max --record PATH`` and a pymavlink link it sends to.

    At max speed the SITL is far ahead of any client, so waits are bounded in wall time and the
    streams are cut down to what the test needs (GLOBAL_POSITION_INT at 10 Hz, HEARTBEAT).
    """

    def __init__(self, record: Path, *extra: str) -> None:
        self.conn = mavutil.mavlink_connection(
            "udpin:127.0.0.1:0", source_system=255, source_component=190
        )
        port = self.conn.port.getsockname()[1]
        env = dict(os.environ, PYTHONPATH=str(REPO))
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "sitl", "--no-params", "--speedup", "max", "--record",
             str(record), "--out", f"udpout:127.0.0.1:{port}", *extra],
            cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        self.t = 0.0  # latest simulated time seen (s)
        self.depth: dict[int, int] = {}  # time_boot_ms -> relative_alt (mm) seen
        self.texts: list[str] = []

    def recv(self) -> Any:
        msg = self.conn.recv_match(blocking=True, timeout=0.2)
        if msg is None or msg.get_type() == "BAD_DATA":
            return None
        kind = msg.get_type()
        if kind == "GLOBAL_POSITION_INT":
            self.depth[msg.time_boot_ms] = msg.relative_alt
        if kind == "STATUSTEXT":
            self.texts.append(msg.text)
        tb = getattr(msg, "time_boot_ms", None)
        if tb is not None:
            self.t = max(self.t, tb / 1000.0)
        return msg

    def wait(self, kind: str, cond: Any = lambda m: True) -> Any:
        end = time.monotonic() + WALL_S
        while time.monotonic() < end:
            msg = self.recv()
            if msg is not None and msg.get_type() == kind and cond(msg):
                return msg
            if self.proc.poll() is not None:
                raise AssertionError(f"sitl exited: {self.proc.stderr.read()[-2000:]}")
        raise AssertionError(f"want {kind} within {WALL_S} s wall, got none (t={self.t:.2f})")

    def command(self, command: int, *params: float) -> int:
        p = [*params, *[0.0] * (7 - len(params))]
        self.conn.mav.command_long_send(self.conn.target_system, 0, command, 0, *p)
        return self.wait("COMMAND_ACK", lambda m: m.command == command).result

    def start(self) -> None:
        hb = self.wait("HEARTBEAT")
        self.conn.target_system = hb.get_srcSystem()
        self.conn.mav.request_data_stream_send(self.conn.target_system, 1, 0, 0, 0)  # all off
        assert self.command(511, GPI, 100_000) == 0, "want GLOBAL_POSITION_INT at 10 Hz"
        assert self.command(511, PTGI, -1) == 0, "want the target echo off (we request it)"

    def sim_until(self, t_s: float) -> None:
        self.wait("GLOBAL_POSITION_INT", lambda m: m.time_boot_ms >= t_s * 1000.0)

    def stop(self, sig: int) -> int:
        self.proc.send_signal(sig)
        try:
            rc = self.proc.wait(timeout=EXIT_WALL_S)
        finally:
            self.close()
        return rc

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self.conn.close()


def depth_step_with_echo(c: Client, depth_m: float) -> float:
    """Send the depth target and a REQUEST_MESSAGE(POSITION_TARGET_GLOBAL_INT) in ONE datagram.

    Both are handled at the same step boundary, so the reply's time_boot_ms is the step at
    which the SITL applied the target (its first recorded row is one step later).
    """
    mav = c.conn.mav
    ts = c.conn.target_system
    depth = mav.set_position_target_global_int_encode(
        0, ts, 1, 6, 0x0DFB, 0, 0, -depth_m, 0, 0, 0, 0, 0, 0, 0, 0
    )
    req = mav.command_long_encode(ts, 0, 512, 0, PTGI, 0, 0, 0, 0, 0, 0)
    c.conn.write(depth.pack(mav) + req.pack(mav))
    echo = c.wait("POSITION_TARGET_GLOBAL_INT")
    return echo.time_boot_ms / 1000.0


@dataclass
class Run:
    path: Path
    t_applied: float  # sim time of the step boundary that applied the depth step (s)
    depth: dict[int, int]
    texts: list[str]
    rc: int
    echo_after: Any = None
    acks: dict[str, int] = field(default_factory=dict)


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """Arm, GUIDED, 5000 rpm, 5 m at t = 0; depth step to 15 m at t >= 40 s; disarm; SIGTERM.

    The SITL starts paused, so the set-up lands at t = 0 however long its round trips take
    (at --speedup max each wall millisecond of them was a simulated second, and a loaded
    machine started the dive late enough not to be steady at 5 m by the step).
    """
    path = tmp_path_factory.mktemp("e2e") / "run.rrd"
    c = Client(path, "--paused")
    try:
        c.start()
        acks = {"arm": c.command(400, 1), "guided": c.command(176, 1, 4)}
        acks["rpm"] = c.command(178, 1, -1, 100.0 * RPM / MAX_RPM)
        c.conn.mav.set_position_target_global_int_send(
            0, c.conn.target_system, 1, 6, 0x0DFB, 0, 0, -DEPTH_FROM_M, 0, 0, 0, 0, 0, 0, 0, 0
        )
        c.conn.mav.param_set_send(c.conn.target_system, 1, b"SIM_PAUSE", 0.0, 2)  # time runs
        c.sim_until(STEP_AFTER_S)
        t_applied = depth_step_with_echo(c, DEPTH_TO_M)
        c.sim_until(t_applied + 1.0)
        c.conn.mav.command_long_send(c.conn.target_system, 0, 512, 0, PTGI, 0, 0, 0, 0, 0, 0)
        echo_after = c.wait("POSITION_TARGET_GLOBAL_INT")
        c.sim_until(t_applied + HOLD_AFTER_S)
        acks["acro"] = c.command(176, 1, 1)  # DENIED with a STATUSTEXT naming the mode
        c.wait("STATUSTEXT")
        acks["disarm"] = c.command(400, 0)
        c.sim_until(c.t + 2.0)
        rc = c.stop(signal.SIGTERM)
    finally:
        c.close()
    return Run(path, t_applied, c.depth, c.texts, rc, echo_after, acks)


def test_commands_accepted_and_exit_0_on_sigterm(run: Run) -> None:
    want = {"arm": 0, "guided": 0, "rpm": 0, "acro": 2, "disarm": 0}
    assert run.acks == want, f"want ACK results {want} got {run.acks}"
    assert run.rc == 0, f"want exit 0 on SIGTERM got {run.rc}"
    assert abs(run.echo_after.alt + DEPTH_TO_M) < 1e-3, f"want echo alt -15 got {run.echo_after}"


def test_file_verifies_after_sigterm(run: Run) -> None:
    assert_verifies(run.path)


def test_depth_series_matches_telemetry(run: Run) -> None:
    t, v = read_scalars(run.path, "/control/depth_m")
    assert len(run.depth) > 300, f"want > 300 GLOBAL_POSITION_INT samples got {len(run.depth)}"
    worst, at = 0.0, 0.0
    for ms, rel_alt in run.depth.items():
        i = int(np.searchsorted(t, ms / 1000.0 - TIME_MATCH_TOL_S))
        assert i < len(t), f"want a recorded row at t={ms / 1000.0} got none"
        assert abs(t[i] - ms / 1000.0) < TIME_MATCH_TOL_S, (
            f"want a recorded row at t={ms / 1000.0} got {t[i]}"
        )
        err = abs(v[i, -1] - (-rel_alt / 1000.0))
        if err > worst:
            worst, at = err, ms / 1000.0
    assert worst <= DEPTH_MATCH_TOL_M, (
        f"want recorded depth = -relative_alt (± {DEPTH_MATCH_TOL_M} m) got {worst:.4f} at t={at}"
    )


def test_depth_step_in_setpoint_and_actual_at_the_right_time(run: Run) -> None:
    t, v = read_scalars(run.path, "/control/depth_m")
    sp, actual = v[:, 0], v[:, 2]
    new = np.flatnonzero(np.isclose(sp, DEPTH_TO_M))
    t_sp = t[new[0]]
    assert abs(t_sp - (run.t_applied + DT_S)) <= STEP_TIME_TOL_S, (
        f"want the setpoint step at t={run.t_applied + DT_S:.2f} (± {STEP_TIME_TOL_S}) got {t_sp}"
    )
    before = (t < t_sp) & (t > t_sp - 5.0)
    assert np.allclose(sp[before], DEPTH_FROM_M), "want 5 m setpoint in the 5 s before the step"
    assert np.all(np.abs(actual[before] - DEPTH_FROM_M) < 0.1), "want steady at 5 m before"
    i10 = np.flatnonzero((t >= t_sp) & (actual > DEPTH_FROM_M + 0.1 * (DEPTH_TO_M - DEPTH_FROM_M)))
    assert len(i10), "want the actual depth to follow the step"
    rise_start = t[i10[0]] - t_sp
    assert 0.0 < rise_start < 5.0, f"want actual at 10 % within 5 s of the step got {rise_start}"
    held = (t > t_sp + DEPTH_SETTLE_LIMIT_S) & np.isfinite(sp)
    assert np.all(np.abs(actual[held] - DEPTH_TO_M) < 0.3), "want 15 m held after settling"


def test_events_and_metadata(run: Run) -> None:
    _, texts = read_column(run.path, "/events", "TextLog:text")
    joined = "\n".join(texts)
    for want in (
        "MAV_CMD_COMPONENT_ARM_DISARM from 255/190 -> ACCEPTED",
        "MAV_CMD_DO_SET_MODE from 255/190 -> ACCEPTED",
        "MAV_CMD_DO_CHANGE_SPEED from 255/190 -> ACCEPTED",
        "MAV_CMD_SET_MESSAGE_INTERVAL from 255/190 -> ACCEPTED",
        "MAV_CMD_REQUEST_MESSAGE from 255/190 -> ACCEPTED",
        "MAV_CMD_DO_SET_MODE from 255/190 -> DENIED",
    ):
        assert want in joined, f"want event {want!r} in {texts}"
    assert run.texts, "want the client to have seen a STATUSTEXT"
    for text in run.texts:
        assert text in texts, f"want STATUSTEXT {text!r} among the events {texts}"
    _, modes = read_column(run.path, "/status/mode", "TextLog:text")
    # armed and GUIDED at the same step (set up while paused): one change of the recorded state
    want_modes = ["mode MANUAL (disarmed)", "mode GUIDED", "mode GUIDED (disarmed)"]
    assert modes == want_modes, f"want {want_modes} got {modes}"
    meta = static_text(run.path, "/run/metadata")
    for want in ("version", "vehicle", "gains", "--record", str(run.path)):
        assert want in meta, f"want {want!r} in the run metadata {meta!r}"


def test_disarmed_has_no_setpoints(run: Run) -> None:
    t, v = read_scalars(run.path, "/control/rpm")
    tm, modes = read_column(run.path, "/status/mode", "TextLog:text")
    t_disarm = tm[modes.index("mode GUIDED (disarmed)")]
    # From the rpm command's own time: at --speedup max a round trip of the client (the
    # GUIDED ACK, then the rpm command) can be seconds of simulated time on a loaded machine.
    te, events = read_column(run.path, "/events", "TextLog:text")
    t_rpm = te[next(i for i, e in enumerate(events) if "MAV_CMD_DO_CHANGE_SPEED" in e)]
    after, armed = t >= t_disarm, (t < t_disarm) & (t > t_rpm + DT_S)
    assert np.all(np.isnan(v[after, 0])), "want no rpm setpoint while disarmed"
    assert np.all(v[after, 1] == 0.0), "want the rpm command 0 while disarmed"
    off = np.flatnonzero(armed & ~np.isclose(v[:, 0], RPM, atol=0.01))
    assert not len(off), (
        f"want the {RPM:g} rpm setpoint (± 0.01) while armed, from t={t_rpm + DT_S:.2f}, got "
        f"{v[off[0], 0]} at t={t[off[0]]:.2f} ({len(off)} rows, the last at t={t[off[-1]]:.2f}); "
        f"events {list(zip(np.round(te, 2).tolist(), events, strict=True))}"
    )


def test_review_shows_the_depth_step(run: Run) -> None:
    steps = rv.review(run.path)
    depth = [s for s in steps if s.channel == "depth" and abs(s.to_value - DEPTH_TO_M) < 1e-6]
    assert len(depth) == 1, f"want one 5 -> 15 m depth step got {steps}"
    s = depth[0]
    assert abs(s.t_step_s - (run.t_applied + DT_S)) <= STEP_TIME_TOL_S, f"got t={s.t_step_s}"
    assert abs(s.from_value - DEPTH_FROM_M) < DEPTH_STEP_TOL_M, f"want from 5 m got {s}"
    assert s.settling_time_s <= DEPTH_SETTLE_LIMIT_S, (
        f"want settling <= {DEPTH_SETTLE_LIMIT_S} s got {s.settling_time_s}"
    )
    assert abs(s.steady_state_error) < SS_TOL_M, f"want ss error < {SS_TOL_M} m got {s}"
    rpm = [s for s in steps if s.channel == "rpm"]
    assert len(rpm) == 1, f"want one rpm step got {rpm}"
    assert abs(rpm[0].to_value - RPM) < 0.01, f"want a 5000 rpm step got {rpm}"
    assert abs(rpm[0].steady_state_error) < 10.0, f"want rpm ss error ~0 got {rpm[0]}"
    assert math.isfinite(rpm[0].settling_time_s), f"want the rpm step settled got {rpm[0]}"


# --------------------------------------------------------------------------- other exits
#: The two ways ``remus-sitl`` writes its file: inline, and in a recording process.
BACK_ENDS = {"inline": [], "process": ["--record-process"]}


@pytest.mark.parametrize("back", list(BACK_ENDS))
def test_file_verifies_after_sigint(tmp_path: Path, back: str) -> None:
    path = tmp_path / "sigint.rrd"
    c = Client(path, *BACK_ENDS[back])
    try:
        c.start()
        c.sim_until(2.0)
        rc = c.stop(signal.SIGINT)
    finally:
        c.close()
    assert rc == 0, f"want exit 0 on SIGINT got {rc}"
    assert_verifies(path)


@pytest.mark.parametrize("back", list(BACK_ENDS))
def test_file_verifies_after_duration(tmp_path: Path, back: str) -> None:
    path = tmp_path / "duration.rrd"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    res = subprocess.run(
        [sys.executable, "-m", "sitl", "--no-params", "--speedup", "max", "--duration", "5",
         "--record", str(path), "--out", "udpout:127.0.0.1:9", *BACK_ENDS[back]],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert res.returncode == 0, f"want exit 0 after --duration got {res.returncode}: {res.stderr}"
    assert_verifies(path)
    t, _ = read_scalars(path, "/control/depth_m")
    assert abs(t[-1] - 5.0) < TIME_MATCH_TOL_S, f"want the last row at t=5 s got {t[-1]}"


# --------------------------------------------------------------------------- paper scenario
#: Reviewed rows of the paper scenario: (channel, from, to); from = None: from the actual value.
PAPER_STEPS = [
    ("rpm", 0.0, 5000.0),
    ("depth", None, 5.0),
    ("heading", 185.0, 0.0),
    ("depth", 5.0, 15.0),
    ("pitch", None, 10.0),
    ("depth", None, 15.0),
    ("heading", 0.0, 90.0),
    ("yaw_rate", None, 5.0),
    ("heading", None, 0.0),
]
#: Autopilot acceptance bounds on settling (s) at 5000 rpm (docs/plant-and-autopilot.md);
#: heading: the 175 deg turn at t=0 starts from rest, the propeller spinning up from 0 at the
#: same step (lock-step lands all of a step's actions together): 17.4 s measured (i13).
SETTLE_LIMIT_S = {"depth": 15.0, "pitch": 4.0, "heading": 18.0, "yaw_rate": 5.0, "rpm": 6.0}
FROM_TOL = {"rpm": 1.0, "depth": 0.1, "heading": 0.5}


#: Wall bound on the spawned paper run (150 s simulated, lock-step) on a slow, loaded machine.
PAPER_RUN_S = 600.0


def test_review_of_a_paper_run_has_a_sensible_row_per_setpoint_change(tmp_path: Path) -> None:
    """``remus-ground run scenarios/paper.toml --spawn --record``: passes, in lock-step, and
    its recording reviews to a sensible row per setpoint change."""
    path = tmp_path / "paper.rrd"
    res = subprocess.run(
        [sys.executable, "-m", "ground", "run", str(REPO / "scenarios/paper.toml"), "--spawn",
         "--record", str(path)],
        cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(REPO)), capture_output=True,
        text=True, timeout=PAPER_RUN_S,
    )  # fmt: skip
    assert res.returncode == 0, f"want the paper scenario to pass: {res.stdout[-3000:]}{res.stderr}"
    assert "paper: all 10 passed" in res.stdout, res.stdout[-3000:]
    assert "note: running free" not in res.stderr, "want lock-step with --spawn"
    assert f"recording: {path}" in res.stdout, res.stdout[-3000:]
    assert path.stat().st_size > 0
    assert_verifies(path)
    steps = rv.review(path)
    got = [(s.channel, s.to_value) for s in steps]
    want = [(ch, to) for ch, _, to in PAPER_STEPS]
    assert [c for c, _ in got] == [c for c, _ in want], f"want rows {want} got {got}"
    for s, (ch, frm, to) in zip(steps, PAPER_STEPS, strict=True):
        row = f"{ch} at t={s.t_step_s:.2f}: {s}"
        assert abs(rv.display_value(s, s.to_value) - to) < 0.01, f"want to {to}: {row}"
        if frm is not None:
            assert abs(rv.display_value(s, s.from_value) - frm) < FROM_TOL[ch], (
                f"want from {frm}: {row}"
            )
        assert math.isfinite(s.rise_time_s), f"want a rise time: {row}"
        assert s.settling_time_s <= SETTLE_LIMIT_S[ch], f"want settled: {row}"
        assert abs(s.steady_state_error) <= s.settling_band, f"want ss error in band: {row}"
        assert s.overshoot_pct < 20.0, f"want bounded overshoot: {row}"
    table = rv.render_table(steps)
    assert "185.00 -> 0.00 deg" in table, f"want the heading shown in [0, 360): {table}"
