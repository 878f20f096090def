"""The recording written by a process of its own (``sitl.recording.process``, ``child``).

The same flight (``recorded_flight``) recorded inline and by a recording process must leave
the same rows in the file, in still water and in an ocean (events, the mission, the current
and the navigation go through the pipe too), and decimated to 10 Hz. A SITL killed with
SIGKILL loses only what it had not handed over; a recording process that cannot open its
file, or dies, turns the recording off with one logged line while the run goes on; the
loop's process never loads rerun.
"""

from __future__ import annotations

import logging
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from sitl.recording import Recorder, RecorderConfig
from sitl.recording.process import HEADER, OFF_EXIT, child_env, frame, frames, rows_frame
from sitl.recording.rows import StepRows
from tests.sitl.recorded_flight import fly, same_rows
from tests.sitl.rrd_read import read_scalar
from tests.sitl.sim_harness import Harness
from tests.sitl.test_recording import SUBPROCESS_TIMEOUT_S, verify

#: (water, recording rate Hz or None for every step) of the flights recorded both ways.
FLIGHTS = {"still": (None, None), "ocean": ("coastal_survey", None), "still 10 Hz": (None, 10.0)}
DT_S = 0.01
ROOT = Path(__file__).resolve().parents[2]
#: Wall seconds a recording process has to finish its file once its SITL is gone (a bound,
#: not a measurement: it takes well under a second on a slow machine).
FINISH_BOUND_S = 60.0


def _open(path: Path, *, process: bool, hz: float | None = None) -> Recorder:
    return Recorder.open(path, metadata={"test": "process"},
                         config=RecorderConfig(process=process, record_hz=hz))  # fmt: skip


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, Path]]:
    """(by a recording process, inline) recordings of each flight of ``FLIGHTS``."""
    d = tmp_path_factory.mktemp("process")
    out = {}
    for i, (name, (env, hz)) in enumerate(FLIGHTS.items()):
        paths = d / f"process-{i}.rrd", d / f"inline-{i}.rrd"
        for path, process in zip(paths, (True, False), strict=True):
            fly(Harness(environment=env, seed=3), _open(path, process=process, hz=hz))
        out[name] = paths
    return out


@pytest.mark.parametrize("flight", list(FLIGHTS))
def test_a_recording_process_writes_what_an_inline_one_writes(
    files: dict[str, tuple[Path, Path]], flight: str
) -> None:
    got, want = files[flight]
    res = verify(got)
    assert res.returncode == 0, f"want verify rc 0 got {res.returncode}: {res.stderr[-500:]}"
    same_rows(got, want, flight)
    t, _ = read_scalar(got, "/control/depth_m/actual")
    assert round(t[-1] / DT_S) >= 2299, f"want rows to the close (t = 23 s) got t = {t[-1]}"


def test_frames_round_trip_and_wait_for_their_end() -> None:
    msgs = [("rows", 2, [0.0, 0.01], np.arange(6.0).reshape(2, 3)), ("close",)]
    buf = bytearray(b"".join(frame(m) for m in msgs))
    cut = bytearray(buf[:-3])
    got = list(frames(cut))
    assert [m[0] for m in got] == ["rows"], f"want the whole frame only got {got}"
    assert len(cut) == len(frame(msgs[1])) - 3, "want the cut frame left in the buffer"
    whole = list(frames(buf))
    np.testing.assert_array_equal(whole[0][3], msgs[0][3])
    assert whole[1] == ("close",), f"want both frames got {whole}"
    assert not buf, f"want nothing left got {len(buf)} bytes"


#: What the recording process does with a block of rows, up to handing it to its writer.
CHILD_READS = textwrap.dedent("""
    import pickle, sys
    from sitl.recording import child  # noqa: F401 (the recording process's own imports)
    from sitl.recording.writer import Writer  # noqa: F401
    head = pickle.loads(sys.stdin.buffer.read())
    print("numba" in sys.modules, "sitl.vehicle" in sys.modules, head[4][0][2])
""")


def test_the_recording_process_reads_a_block_without_numba_or_the_vehicle() -> None:
    h = Harness()
    h.command(400, 1)  # armed: a setpoint and a command in force
    sim = h.core
    block = StepRows(lambda: None)  # the engine's block, as the SITL hands it over
    block.put(0.0, sim.command, sim.logic.current_setpoint(), sim.mode, True, wall_ns=0)
    parts = rows_frame(*block.take())
    pickled = parts[0][HEADER.size :]
    done = subprocess.run([sys.executable, "-c", CHILD_READS], input=pickled,
                          capture_output=True, timeout=SUBPROCESS_TIMEOUT_S,
                          env=child_env())  # fmt: skip
    assert done.returncode == 0, done.stderr.decode()
    assert done.stdout.decode().split() == ["False", "False", sim.mode.name], (
        "want the block read without numba (0.3 s, 50 MiB) or sitl.vehicle, its mode by name; "
        f"got {done.stdout.decode()!r}"
    )


KILLED = textwrap.dedent("""
    import sys, time, numpy as np
    from pathlib import Path
    from types import SimpleNamespace as NS  # noqa: N814
    from sitl.recording import Recorder, RecorderConfig
    rec = Recorder.open(Path(sys.argv[1]), metadata={"test": "killed"},
                        config=RecorderConfig(process=True))
    cmd, ap = NS(delta_s=0.0, delta_r=0.0, n=0.0), NS(z_d=0.0, theta_d=0.0, psi_d=0.0, r_d=0.0)
    s = np.zeros(15)
    rec.event(0.0, "before the kill")
    for k in range(int(sys.argv[2])):
        s[8] = 0.001 * k
        rec.record(k * 0.01, state=s, command=cmd, setpoint=None, ap_state=ap, mode="MANUAL")
    print(rec._back._proc.pid, "rerun" in sys.modules, flush=True)
    time.sleep(600)
""")


def _opened(path: Path) -> bool:
    """Whether rerun has written the file's header (the open checks the file, writing zeros)."""
    try:
        with path.open("rb") as f:
            return f.read(4) == b"RRF2"
    except FileNotFoundError:
        return False


def _gone(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] == "Z"  # a zombie has finished
    except FileNotFoundError:
        return True


def test_a_killed_sitl_loses_only_what_it_had_not_handed_over(tmp_path: Path) -> None:
    path, steps = tmp_path / "killed.rrd", 2000
    proc = subprocess.Popen([sys.executable, "-c", KILLED, str(path), str(steps)], cwd=ROOT,
                            env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
                            stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        assert proc.stdout is not None
        pid_text, rerun_loaded = proc.stdout.readline().split()
        child = int(pid_text)
        group = os.getpgid(child)  # a Ctrl-C in a terminal reaches the SITL's group only
        assert group != os.getpgid(proc.pid), "want the recording process in its own group"
        deadline = time.monotonic() + FINISH_BOUND_S
        while not _opened(path) and time.monotonic() < deadline:  # rerun wrote its header
            time.sleep(0.05)
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            os.kill(child, sig)  # the SITL ends the recording, not a signal
        proc.kill()
        proc.wait(timeout=SUBPROCESS_TIMEOUT_S)
        deadline = time.monotonic() + FINISH_BOUND_S
        while not _gone(child) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _gone(child), f"want the recording process to finish within {FINISH_BOUND_S} s"
    finally:
        proc.kill()
    assert rerun_loaded == "False", "want rerun loaded by the recording process only"
    res = verify(path)
    assert res.returncode == 0, f"want verify rc 0 got {res.returncode}: {res.stderr[-500:]}"
    t, depth = read_scalar(path, "/control/depth_m/actual")
    k = np.round(t / DT_S).astype(int)
    handed = steps - steps % 256  # whole blocks of 256 rows were handed over
    assert handed <= len(k) <= steps, f"want {handed}..{steps} rows got {len(k)}"
    np.testing.assert_array_equal(k, np.arange(len(k)), err_msg="want every row from step 0")
    np.testing.assert_allclose(depth, 0.001 * k, atol=1e-9, err_msg="want the rows' values")


def test_a_recording_process_that_cannot_write_says_so_and_the_run_goes_on(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    sub = tmp_path / "gone"
    sub.mkdir()
    with caplog.at_level(logging.INFO, logger="sitl.recording"):
        rec = _open(sub / "x.rrd", process=True)
        shutil.rmtree(sub)  # before the child opens it: rerun cannot create the file
        h = Harness(seed=1)
        h.core.recorder = rec
        for _ in range(1000):
            h.sim.step()
        proc = rec._back._proc  # type: ignore[union-attr]
        try:  # it ends once rerun has failed: a bound, not a measurement
            code = proc.wait(timeout=FINISH_BOUND_S)
        except subprocess.TimeoutExpired:
            pytest.fail(f"want the recording process ended within {FINISH_BOUND_S:.0f} s of "
                        f"rerun failing; still running at t={h.sim.t:.2f}")  # fmt: skip
        for _ in range(1000):  # the next hand-over finds it gone
            h.sim.step()
        handed = rec.step_rows()
        rec.close()
    errors = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
    assert len(errors) == 1, f"want one line logged here got {errors}"
    assert "recording off: cannot record to" in errors[0], (
        f"want the recording process's reason got {errors}"
    )
    assert code == OFF_EXIT, f"want exit code {OFF_EXIT} (rerun could not open) got {code}"
    assert handed is None, f"want no rows handed over any more at t={h.sim.t:.2f}"
    assert h.sim.t == pytest.approx(20.0), f"want the run to go on: want t 20 s got {h.sim.t}"


def test_a_recording_process_that_dies_turns_the_recording_off(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    rec = _open(tmp_path / "died.rrd", process=True)
    back = rec._back
    os.kill(back._proc.pid, signal.SIGKILL)  # type: ignore[union-attr]
    back._proc.wait(timeout=SUBPROCESS_TIMEOUT_S)  # type: ignore[union-attr]
    h = Harness(seed=1)
    h.core.recorder = rec
    with caplog.at_level(logging.INFO, logger="sitl.recording"):
        for _ in range(1000):  # blocks handed over to a process that is gone
            h.sim.step()
        rec.event(h.sim.t, "after the end")
        rec.close()
    errors = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
    assert len(errors) == 1, f"want one error line got {errors}"
    assert "recording off: the recording process ended" in errors[0], (
        f"want the line to say the recording process ended got {errors}"
    )
    assert h.sim.t == pytest.approx(10.0), f"want the run to go on: want t 10 s got {h.sim.t}"
    assert rec.step_rows() is None, "want the engine's rows no longer handed over"


@pytest.mark.parametrize(("argv", "process"), [([], False), (["--record-process"], True)])
def test_the_sitl_records_in_a_process_when_told(argv: list[str], process: bool) -> None:
    from sitl.cli import build_parser
    from sitl.plant.model import load_vehicle
    from sitl.recording import config_from_args

    model = load_vehicle()
    config = config_from_args(build_parser().parse_args(argv), model=model, dt=DT_S)
    assert config.process is process, f"want process {process} for {argv} got {config.process}"


def test_a_closing_signal_during_a_hand_over_loses_no_row(tmp_path: Path) -> None:
    """SIGTERM while a block is on its way to the child: its handler's close comes after it.

    The signal arrives at the worst moment, between the recorder's take of the block and the
    frame's write (inside ``rows_frame``); held there, the handler finds the block on the pipe.
    """
    from types import SimpleNamespace as NS  # noqa: N814

    from sitl.recording import process

    path = tmp_path / "signal.rrd"
    rec = _open(path, process=True)
    closed_at: list[int] = []
    real = process.rows_frame
    k = 0

    def signalled(*args, **kwargs):  # type: ignore[no-untyped-def]
        if not closed_at and k > 1000:
            os.kill(os.getpid(), signal.SIGTERM)
        return real(*args, **kwargs)

    def finish(signum, frame):  # type: ignore[no-untyped-def]
        closed_at.append(k)
        rec.close()

    old = signal.signal(signal.SIGTERM, finish)
    process.rows_frame = signalled
    try:
        cmd, ap = NS(delta_s=0.0, delta_r=0.0, n=0.0), NS(z_d=0.0, theta_d=0.0, psi_d=0.0, r_d=0.0)
        s = np.zeros(15)
        while not closed_at and k < 100_000:
            s[8] = 0.001 * k
            rec.record(k * DT_S, state=s, command=cmd, setpoint=None, ap_state=ap,
                       mode="MANUAL")  # fmt: skip
            k += 1
    finally:
        process.rows_frame = real
        signal.signal(signal.SIGTERM, old)
        rec.close()
    assert closed_at, "want the signal handled"
    t, _ = read_scalar(path, "/control/depth_m/actual")
    steps = np.unique(np.round(t / DT_S)).astype(int)
    assert len(steps) >= closed_at[0], (
        f"want every step recorded before the signal ({closed_at[0]}) got {len(steps)}"
    )
