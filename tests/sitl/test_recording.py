"""Tests of sitl/recording.py: write short recordings, read them back with RrdReader + pyarrow."""

from __future__ import annotations

import dataclasses
import math
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

import autopilot as ap
from autopilot import ActuatorCommand, AutopilotState, PitchMode, Setpoint, YawMode
from sitl.plant import I_DS, load_vehicle
from sitl.recording import (
    POSE_RATE_HZ,
    NullRecorder,
    Recorder,
    RecordingError,
    default_recording_path,
)
from tests.sitl.rrd_read import read_column, read_rows, read_scalar, read_static

DT_S = 0.01
DURATION_S = 12.0
STEP_T_S = 3.0  # stern-plane command step time (s)
STEP_DS_RAD = math.radians(5.0)
STEP_DR_RAD = math.radians(3.0)  # a turn, so the vehicle rolls and the pose has all 3 angles
DEPTH_SP_M = (2.0, 4.0)  # depth setpoint before / after STEP_T_S (plotted, not controlled)
TIME_TOL_S = 1e-6
VALUE_TOL = 1e-9
SERVO_RESPONSE_S = 0.5  # applied fin reaches 90 % of a 5 deg step within this (lag 0.05 s)
SUBPROCESS_TIMEOUT_S = 60.0
POSITION_TOL_M = 1e-5  # the 3D scene stores float32 positions


def ap_state(**fields: float) -> AutopilotState:
    """A real autopilot state at rest with some reference fields set."""
    return dataclasses.replace(ap.initial_state(np.zeros(15)), **fields)


def rerun_cli() -> list[str]:
    exe = Path(sys.executable).parent / "rerun"
    if exe.is_file():
        return [str(exe)]
    found = shutil.which("rerun")
    return [found] if found else [sys.executable, "-m", "rerun_cli"]


def verify(path: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*rerun_cli(), "rrd", "verify", str(path)],
        capture_output=True,
        text=True,
        timeout=SUBPROCESS_TIMEOUT_S,
        check=False,
    )


@dataclass
class Run:
    path: Path
    t: np.ndarray
    states: np.ndarray  # rows recorded, in order
    events: list[tuple[float, str, str]]


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """12 s open loop: stern-plane and rudder steps at 3 s; depth setpoint 2 -> 4 m at 3 s."""
    path = tmp_path_factory.mktemp("rec") / "run.rrd"
    rr.set_strict_mode(True)  # invalid data raises instead of being dropped with a warning
    model = load_vehicle()
    s = model.initial_state(depth_m=3.0, u_m_s=1.5)
    rec = Recorder.open(path, metadata={"vehicle file": "remus100.toml", "command line": "x|y"})
    events = [
        (0.0, "ARMED", "INFO"),
        (STEP_T_S, "COMMAND_LONG 178 -> ACCEPTED", "INFO"),
        (5.0, "failsafe: test", "WARNING"),
    ]
    ts, states = [], []
    for k in range(round(DURATION_S / DT_S)):
        t = k * DT_S
        after = k >= round(STEP_T_S / DT_S)
        sp = Setpoint(
            pitch_mode=PitchMode.DEPTH,
            depth=DEPTH_SP_M[after],
            yaw_mode=YawMode.HEADING,
            heading=math.radians(350.0),
            rpm=1500.0,
        )
        cmd = ActuatorCommand(
            delta_s=STEP_DS_RAD if after else 0.0, delta_r=STEP_DR_RAD if after else 0.0, n=1500.0
        )
        s = model.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S)
        rec.record(
            t,
            state=s,
            command=cmd,
            setpoint=sp,
            ap_state=ap_state(z_d=sp.depth, n_cmd=1500.0),
            mode="GUIDED" if after else "ALT_HOLD",
        )
        ts.append(t)
        states.append(s)
        for te, text, level in events:
            if abs(te - t) < DT_S / 2:
                rec.event(t, text, level=level)
    rec.close()
    rr.set_strict_mode(False)
    return Run(path=path, t=np.array(ts), states=np.array(states), events=events)


def test_depth_series_matches_recorded_states(run: Run) -> None:
    t, depth = read_scalar(run.path, "/control/depth_m/actual")
    assert len(t) == len(run.t), f"want {len(run.t)} rows got {len(t)}"
    dt_err = np.abs(t - run.t).max()
    assert dt_err < TIME_TOL_S, f"want sim_time = k*dt (± {TIME_TOL_S} s) got error {dt_err}"
    err = np.abs(depth - run.states[:, 8])
    i = int(err.argmax())
    assert err[i] < VALUE_TOL, f"want depth {run.states[i, 8]} got {depth[i]} at t={t[i]:.2f}"


def test_commanded_step_in_command_and_applied_at_step_time(run: Run) -> None:
    t, cmd = read_scalar(run.path, "/control/stern_plane_deg/command")
    ta, applied = read_scalar(run.path, "/control/stern_plane_deg/applied")
    k = int(np.flatnonzero(cmd > 0)[0])
    assert abs(t[k] - STEP_T_S) < TIME_TOL_S, f"want command step at t={STEP_T_S} got {t[k]}"
    assert abs(cmd[k] - 5.0) < VALUE_TOL, f"want 5 deg got {cmd[k]} at t={t[k]}"
    assert np.all(applied[ta < STEP_T_S] == 0.0), "applied fin moved before the command"
    reached = ta[applied >= 0.9 * 5.0]
    assert len(reached), "applied fin never reached 90 % of the step"
    lag = reached[0] - STEP_T_S
    assert 0 < lag < SERVO_RESPONSE_S, f"want 0 < lag < {SERVO_RESPONSE_S} s got {lag}"
    np.testing.assert_allclose(applied, np.degrees(run.states[:, I_DS]), atol=VALUE_TOL)


def test_depth_setpoint_and_desired_step_at_the_right_time(run: Run) -> None:
    for leaf in ("setpoint", "desired"):
        t, v = read_scalar(run.path, f"/control/depth_m/{leaf}")
        before, after = v[t < STEP_T_S - TIME_TOL_S], v[t >= STEP_T_S - TIME_TOL_S]
        assert np.all(before == DEPTH_SP_M[0]), f"{leaf}: want {DEPTH_SP_M[0]} before the step"
        assert np.all(after == DEPTH_SP_M[1]), f"{leaf}: want {DEPTH_SP_M[1]} from t={STEP_T_S}"


def test_inactive_channels_are_nan_and_units_are_human(run: Run) -> None:
    _, pitch_sp = read_scalar(run.path, "/control/pitch_deg/setpoint")  # DEPTH mode: no pitch sp
    assert np.all(np.isnan(pitch_sp)), "want NaN pitch setpoint in DEPTH mode"
    _, heading_sp = read_scalar(run.path, "/control/heading_deg/setpoint")
    assert np.allclose(heading_sp, 350.0), f"want 350 deg got {heading_sp[:3]}"
    _, speed_sp = read_scalar(run.path, "/control/speed_m_s/setpoint")  # RPM mode
    assert np.all(np.isnan(speed_sp)), "want NaN speed setpoint in RPM mode"
    _, pitch = read_scalar(run.path, "/control/pitch_deg/actual")
    np.testing.assert_allclose(pitch, np.degrees(run.states[:, 10]), atol=VALUE_TOL)


def test_events_and_mode_changes_are_present(run: Run) -> None:
    t, texts = read_column(run.path, "/events", "TextLog:text")
    _, levels = read_column(run.path, "/events", "TextLog:level")
    got = [(round(float(a), 2), b, c) for a, b, c in zip(t, texts, levels, strict=True)]
    want = [(te, text, "WARN" if lv == "WARNING" else lv) for te, text, lv in run.events]
    assert got == want, f"want {want} got {got}"
    tm, modes = read_column(run.path, "/status/mode", "TextLog:text")
    assert modes == ["mode ALT_HOLD", "mode GUIDED"], f"got {modes}"
    assert abs(tm[1] - STEP_T_S) < TIME_TOL_S, f"want mode change at t={STEP_T_S} got {tm[1]}"


def test_pose_is_logged_at_10_hz_with_unit_quaternions(run: Run) -> None:
    t, q = read_column(run.path, "/world/vehicle/body", "Transform3D:quaternion")
    want_rows = round(DURATION_S * 10)
    assert abs(len(t) - want_rows) <= 1, f"want {want_rows} (± 1) pose rows got {len(t)}"
    tp, pos = read_column(run.path, "/world/vehicle", "Transform3D:translation")
    np.testing.assert_array_equal(tp, t, err_msg="position and attitude rows differ in time")
    i = int(np.argmin(np.abs(run.t - tp[-1])))
    err = np.abs(np.array(pos[-1]) - run.states[i, 6:9]).max()
    assert err < POSITION_TOL_M, f"want position {run.states[i, 6:9]} got {pos[-1]} at t={tp[-1]}"
    quats = np.array(q)
    assert np.allclose(np.linalg.norm(quats, axis=1), 1.0), "want unit quaternions"
    i = int(np.argmin(np.abs(run.t - t[-1])))
    phi, theta, psi = run.states[i, 9:12]
    rot_x = np.array([np.cos(theta) * np.cos(psi), np.cos(theta) * np.sin(psi), -np.sin(theta)])
    cf, sf, ct, st, cp, sp = (
        np.cos(phi),
        np.sin(phi),
        np.cos(theta),
        np.sin(theta),
        np.cos(psi),
        np.sin(psi),
    )
    rot_z = np.array([cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct])
    x, y, z, w = quats[-1]  # body x and z axes rotated by q must equal the zyx-Euler ones
    got_x = np.array([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)])
    got_z = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
    assert np.allclose(got_x, rot_x, atol=1e-6), f"want {rot_x} got {got_x} at t={t[-1]}"
    assert np.allclose(got_z, rot_z, atol=1e-6), f"want {rot_z} got {got_z} at t={t[-1]}"
    assert abs(phi) > 1e-4, f"roll too small to test the quaternion's roll part: {phi}"


def test_blueprint_and_metadata_are_stored(run: Run) -> None:
    reader = RrdReader(run.path)
    assert len(reader.blueprints()) == 1, f"want one blueprint got {reader.blueprints()}"
    docs = [
        text
        for ch in reader.stream().filter(content="/run/metadata", is_static=True)
        for row in ch.to_record_batch().column("TextDocument:text").to_pylist()
        for text in row
    ]
    assert len(docs) == 1, f"want one metadata document got {docs}"
    assert "| vehicle file | remus100.toml |" in docs[0], f"vehicle file missing: {docs[0]!r}"
    assert r"x\|y" in docs[0], f"command line not escaped: {docs[0]!r}"


def test_file_passes_rrd_verify(run: Run) -> None:
    res = verify(run.path)
    assert res.returncode == 0, f"want rc 0 got {res.returncode}: {res.stderr[-500:]}"


def test_close_is_idempotent_and_record_after_close_is_ignored(tmp_path: Path) -> None:
    rec = Recorder.open(tmp_path / "c.rrd", metadata={})
    cmd = ActuatorCommand(delta_s=0.0, delta_r=0.0, n=0.0)
    rec.record(0.0, state=np.zeros(15), command=cmd, setpoint=None, ap_state=ap_state(), mode="M")
    rec.close()
    rec.close()
    rec.record(0.01, state=np.zeros(15), command=cmd, setpoint=None, ap_state=ap_state(), mode="M")
    rec.event(0.01, "late")
    t, _ = read_scalar(tmp_path / "c.rrd", "/control/depth_m/actual")
    assert list(t) == [0.0], f"want one row at t=0 got {t}"


def test_null_recorder_accepts_the_same_calls() -> None:
    rec = NullRecorder()
    cmd = ActuatorCommand(delta_s=0.0, delta_r=0.0, n=0.0)
    assert (
        rec.record(
            0.0, state=np.zeros(15), command=cmd, setpoint=None, ap_state=ap_state(), mode="M"
        )
        is None
    )
    rec.event(0.0, "x", level="WARN")
    rec.close()


def test_default_recording_path_is_timestamped() -> None:
    p = default_recording_path(datetime(2025, 1, 2, 3, 4, 5), directory=Path("runs"))
    assert p == Path("runs/remus-20250102T030405.rrd"), f"got {p}"


@pytest.mark.parametrize(
    ("where", "message"),
    [
        ("missing/dir/run.rrd", "does not exist"),
        ("/proc/remus-test.rrd", "cannot record to"),
        ("isdir", "is a directory"),
    ],
)
def test_unwritable_path_raises_recording_error(tmp_path: Path, where: str, message: str) -> None:
    (tmp_path / "isdir").mkdir()
    path = Path(where) if where.startswith("/") else tmp_path / where
    with pytest.raises(RecordingError, match=message):
        Recorder.open(path, metadata={})


def test_full_disk_raises_recording_error_and_leaves_no_file(tmp_path: Path) -> None:
    path = tmp_path / "full.rrd"
    with pytest.raises(RecordingError, match="MiB free"):
        Recorder.open(path, metadata={}, min_free_bytes=2**62)
    assert not path.exists(), "probe file left behind"


CHILD = textwrap.dedent("""
    import signal, sys, numpy as np
    from pathlib import Path
    from types import SimpleNamespace as NS
    from sitl.recording import Recorder, RecorderConfig
    rec = Recorder.open(Path(sys.argv[1]), metadata={"test": "sigterm"},
                        config=RecorderConfig(process=sys.argv[2] == "process"))
    def finish(signum, frame):
        rec.close()
        print(k, flush=True)  # steps recorded (the one being recorded may be in or out)
        sys.exit(128 + signum)
    signal.signal(signal.SIGTERM, finish)
    cmd, ap = NS(delta_s=0.0, delta_r=0.0, n=0.0), NS(z_d=0.0, theta_d=0.0, psi_d=0.0, r_d=0.0)
    s = np.zeros(15)
    k = 0
    while True:
        s[8] = 0.001 * k
        rec.record(k * 0.01, state=s, command=cmd, setpoint=None, ap_state=ap, mode="MANUAL")
        k += 1
        if k == 500:
            print("ready", flush=True)
""")


@pytest.mark.parametrize("back", ["inline", "process"])
def test_sigterm_with_close_handler_leaves_a_verified_file(tmp_path: Path, back: str) -> None:
    path = tmp_path / "term.rrd"
    root = Path(__file__).resolve().parents[2]
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(path), back],
        cwd=root,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "ready", "child did not start"
        time.sleep(0.3)  # several capacity flushes at this rate: SIGTERM may land in one
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(timeout=SUBPROCESS_TIMEOUT_S)
        recorded = int(proc.stdout.readline())
    finally:
        proc.kill()
    assert rc == 128 + signal.SIGTERM, f"want rc {128 + signal.SIGTERM} got {rc}"
    res = verify(path)
    assert res.returncode == 0, f"want verify rc 0 got {res.returncode}: {res.stderr[-500:]}"
    t, depth = read_scalar(path, "/control/depth_m/actual")
    steps = np.unique(np.round(t / DT_S)).astype(int)
    assert steps[0] == 0, f"want the rows from step 0 got {steps[0]}"
    assert recorded - 1 <= len(steps) <= recorded + 1, (
        f"want every recorded step ({recorded}) got {len(steps)} up to step {steps[-1]}"
    )
    assert steps[-1] == len(steps) - 1, f"want no gap: {len(steps)} steps up to {steps[-1]}"
    assert np.allclose(depth, 0.1 * t), "depth rows do not match what the child recorded"


#: The first and the last scene entity a flush sends.
SCENE_FIRST_LAST = (
    ("/world/vehicle", "Transform3D:translation"),
    ("/world/trajectory", "Points3D:positions"),
)


class _CloseInSend:
    """The file sink, with ``close`` called after its n-th column batch: as a SIGTERM handler
    that closes the recording would run when the signal lands in the middle of a flush."""

    def __init__(self, file: Any, recorder: Any, after: int) -> None:
        self.file, self.recorder, self.after, self.sent = file, recorder, after, 0
        self.rec = file.rec

    def send(self, entity: str, indexes: Any, columns: Any) -> None:
        self.file.send(entity, indexes, columns)
        self.sent += 1
        if self.sent == self.after:
            self.recorder.close()

    def send_row(self, entity: str, indexes: Any, archetype: Any) -> None:
        self.file.send_row(entity, indexes, archetype)


@pytest.mark.parametrize("after", [1, 12, 14])  # in a series, in the scene, the last
def test_a_close_inside_a_flush_finishes_it(tmp_path: Path, after: int) -> None:
    path = tmp_path / "reentrant.rrd"
    rec = Recorder.open(path, metadata={})
    stream = rec._back._ready(wait=True)  # open the rerun side now, to wrap its file sink
    stream.file = _CloseInSend(stream.file, rec, after)
    cmd, refs, s = ActuatorCommand(delta_s=0.0, delta_r=0.0, n=0.0), ap_state(), np.zeros(15)
    k = 0
    while not rec._closed:  # the capacity flush closes it
        s[8] = 0.001 * k
        rec.record(k * DT_S, state=s, command=cmd, setpoint=None, ap_state=refs, mode="MANUAL")
        k += 1
    t, _ = read_scalar(path, "/control/depth_m/actual")
    steps = np.unique(np.round(t / DT_S)).astype(int)
    np.testing.assert_array_equal(steps, np.arange(k), err_msg="want every recorded step")
    roll_t, _ = read_scalar(path, "/control/roll_deg/actual")  # sent before the interruption
    assert len(roll_t) == k, (
        f"want the {k} roll rows once (a finished flush not redone) got {len(roll_t)}"
    )
    want_pose = math.floor((k - 1) * DT_S * POSE_RATE_HZ + 1e-6) + 1
    for entity, component in SCENE_FIRST_LAST:
        pose_t, _ = read_rows(path, entity, component)
        got = len(np.unique(pose_t))
        assert got == want_pose, f"{entity}: want {want_pose} scene rows got {got}"
    mode_t, _ = read_rows(path, "/status/mode", "TextLog:text")
    assert len(mode_t) >= 1, "want the mode text of the interrupted flush"


def test_fin_rotations_follow_the_plant_sign_convention() -> None:
    """+delta_s: stern-plane trailing edge down (+z, nose-down moment); +delta_r: rudder
    trailing edge to port (-y, turn to port). Body FRD; trailing edge at -x of each fin."""
    from sitl.recording.scene import fin_quats

    q = fin_quats(np.array([math.radians(10.0)]), np.array([math.radians(10.0)]))[0]

    def rotate(qi: np.ndarray, v: np.ndarray) -> np.ndarray:
        u, w = qi[:3], qi[3]
        return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)

    trailing = np.array([-1.0, 0.0, 0.0])
    for i in (0, 1):
        assert rotate(q[i], trailing)[2] > 0.1, f"want stern plane {i} trailing edge down"
    for i in (2, 3):
        assert rotate(q[i], trailing)[1] < -0.1, f"want rudder {i} trailing edge to port"


LAZY_CHILD = textwrap.dedent("""
    import sys, numpy as np
    from pathlib import Path
    from types import SimpleNamespace as NS
    from sitl.recording import Recorder
    rec = Recorder.open(Path(sys.argv[1]), metadata={"test": "lazy"})
    cmd, ap = NS(delta_s=0.0, delta_r=0.0, n=0.0), NS(z_d=0.0, theta_d=0.0, psi_d=0.0, r_d=0.0)
    rec.environment(seafloor=30.0)
    rec.event(0.0, "before rerun")
    rec.record(0.0, state=np.zeros(15), command=cmd, setpoint=None, ap_state=ap, mode="MANUAL")
    print("rerun" in sys.modules, flush=True)
    for k in range(1, 5):
        rec.record(k * 0.01, state=np.full(15, k * 0.1), command=cmd, setpoint=None,
                   ap_state=ap, mode="MANUAL")
    rec.close()
    print("rerun" in sys.modules, flush=True)
""")


def test_rerun_loads_after_the_first_step_and_nothing_before_it_is_lost(tmp_path: Path) -> None:
    path = tmp_path / "lazy.rrd"
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", LAZY_CHILD, str(path)], cwd=root,
                         env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
                         capture_output=True, text=True, timeout=SUBPROCESS_TIMEOUT_S)  # fmt: skip
    assert out.returncode == 0, f"want exit 0 got {out.returncode}: {out.stderr[-800:]}"
    before, after = out.stdout.split()
    assert before == "False", "want rerun not imported by open and the step at t = 0"
    assert after == "True", "want rerun imported once the recording went on"
    t, depth = read_scalar(path, "/control/depth_m/actual")
    np.testing.assert_allclose(t, np.arange(5) * DT_S, atol=TIME_TOL_S, err_msg="want t = 0 on")
    np.testing.assert_allclose(depth, np.arange(5) * 0.1, atol=VALUE_TOL)
    _, texts = read_column(path, "/events", "TextLog:text")
    assert "before rerun" in str(texts), f"want the event queued before rerun got {texts}"
    centers = read_static(path, "/world/follow/seafloor", "Boxes3D:centers")
    assert centers[0][2] == 30.0, f"want the seafloor queued before rerun at 30 m got {centers}"
