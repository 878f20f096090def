"""Live view (sitl/recording/live.py, target.py, options.py): the recording streams to a viewer.

The "viewer" is a rerun gRPC server the test starts on 127.0.0.1 at an ephemeral port
(``rerun --serve-grpc --save``): what it receives is written to a file and compared with the
SITL's own recording. ``--view`` is tested with a ``rerun`` on PATH that records its command
line and runs such a server instead of a window. Every process is stopped by its own pid.
"""

from __future__ import annotations

import logging
import os
import re
import signal
import socket
import stat
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from sitl.cli import build_parser as build_sitl_parser
from sitl.recording import (
    LiveTarget,
    Recorder,
    RecorderConfig,
    check_arguments,
    connect_target,
    view_target,
)
from sitl.recording.live import viewer_command
from sitl.recording.options import add_arguments
from tests.sitl.rrd_read import read_scalars, rows_by_entity
from tests.sitl.sitl_client import REPO

RERUN = Path(sys.executable).parent / "rerun"
SCRIPT = [
    {"t": 0.1, "type": "COMMAND_LONG", "command": 400, "param1": 1},
    {"t": 0.2, "type": "COMMAND_LONG", "command": 176, "param1": 1, "param2": 4},
    {"t": 0.3, "type": "COMMAND_LONG", "command": 178, "param1": 1, "param2": -1, "param3": 25},
    {"t": 0.4, "type": "SET_POSITION_TARGET_GLOBAL_INT", "coordinate_frame": 6,
     "type_mask": 0x0DFB, "alt": -5.0},
]  # fmt: skip
DT_S = 0.01
WALL_S = 60.0  # bound on any single wait (s, wall): a server start, a SITL run, a file settling
SETTLE_S = 1.0  # the server's file is complete once its size held this long (s, wall)
#: The SITL must not stall when the viewer goes away: the largest wall-clock gap between two
#: recorded steps after the kill (at 10x, a step takes 1 ms of wall time).
STALL_LIMIT_S = 2.0
LIVE_LINE = re.compile(r"live view off: (.*); the recording continues in the file")


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def stop(proc: subprocess.Popen[bytes]) -> None:
    """Stop a process group we started (the rerun wrapper and its binary) and reap it."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def wait_for(predicate: object, what: str) -> None:
    end = time.monotonic() + WALL_S
    while not predicate():  # type: ignore[operator]
        if time.monotonic() > end:
            raise AssertionError(f"want {what} within {WALL_S} s wall")
        time.sleep(0.05)


class Server:
    """``rerun --serve-grpc --bind 127.0.0.1 --port P --save OUT``, started for one test."""

    def __init__(self, out: Path, port: int) -> None:
        self.out, self.port, self.log = out, port, out.with_suffix(".log")
        with self.log.open("wb") as f:
            self.proc = subprocess.Popen(
                [str(RERUN), "--serve-grpc", "--bind", "127.0.0.1", "--port", str(port),
                 "--save", str(out)], stdout=f, stderr=subprocess.STDOUT, start_new_session=True,
            )  # fmt: skip
        wait_for(lambda: "Listening for gRPC" in self.log.read_text(errors="replace"),
                 f"a rerun gRPC server on 127.0.0.1:{port}")  # fmt: skip

    def settled(self) -> Path:
        """Wait until the saved file stops growing, stop the server, return the file."""
        settle(self.out)
        stop(self.proc)
        return self.out


def settle(path: Path) -> None:
    """Wait until a file a server writes exists and its size held for ``SETTLE_S``."""
    sizes: list[tuple[float, int]] = []

    def still() -> bool:
        size = path.stat().st_size if path.exists() else -1
        sizes.append((time.monotonic(), size))
        held = {s for t, s in sizes if t > sizes[-1][0] - SETTLE_S}
        return size > 0 and sizes[0][0] < sizes[-1][0] - SETTLE_S and len(held) == 1

    wait_for(still, f"{path} to stop growing")


@pytest.fixture
def server(tmp_path: Path) -> Iterator[Server]:
    srv = Server(tmp_path / "received.rrd", free_port())
    try:
        yield srv
    finally:
        stop(srv.proc)


def run_sitl(tmp_path: Path, *args: str, env: dict[str, str] | None = None) -> tuple[int, str]:
    """``python -m sitl`` with the script, to completion; (exit code, stderr)."""
    import json

    script = tmp_path / "fly.json"
    script.write_text(json.dumps(SCRIPT))
    proc = subprocess.run(
        [sys.executable, "-m", "sitl", "--no-params", "--script", str(script), "--out",
         "udpout:127.0.0.1:9", *args], cwd=REPO, capture_output=True, text=True, timeout=WALL_S * 2,
        env=env or dict(os.environ, PYTHONPATH=str(REPO)),
    )  # fmt: skip
    return proc.returncode, proc.stderr


#: The two ways ``remus-sitl`` writes its file: inline, and in a recording process (which
#: then also feeds the viewer).
BACK_ENDS = {"inline": [], "process": ["--record-process"]}


@pytest.mark.integration
@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:RRD file has no footer")
@pytest.mark.parametrize("back", list(BACK_ENDS))
def test_the_viewer_receives_what_the_file_holds(tmp_path: Path, server: Server, back: str) -> None:
    path = tmp_path / "run.rrd"
    rc, err = run_sitl(tmp_path, "--speedup", "20", "--duration", "20", "--record", str(path),
                       "--connect", str(server.port), *BACK_ENDS[back])  # fmt: skip
    assert rc == 0, f"want exit 0 got {rc}: {err[-1500:]}"
    assert not LIVE_LINE.search(err), f"want the live view kept got: {err[-800:]}"
    got, want = rows_by_entity(server.settled()), rows_by_entity(path)
    assert set(got) == set(want), f"entities differ: {sorted(set(got) ^ set(want))}"
    for entity, rows in want.items():
        assert got[entity] == rows, f"{entity}: want {len(rows)} rows got {len(got[entity])}"
    t, _ = read_scalars(path, "/control/depth_m")
    assert len(t) == 2001, f"want 2001 rows (t = 0 to 20 s) got {len(t)}"
    assert abs(t[-1] - 20.0) < 1e-6, f"want the series to t=20 s got {t[-1]}"


@pytest.mark.integration
@pytest.mark.slow
@pytest.mark.parametrize("back", list(BACK_ENDS))
def test_a_viewer_going_away_neither_stalls_the_sitl_nor_truncates_the_file(
    tmp_path: Path, server: Server, back: str
) -> None:
    path = tmp_path / "run.rrd"
    script = tmp_path / "fly.json"
    import json

    script.write_text(json.dumps(SCRIPT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "sitl", "--no-params", "--script", str(script), "--out",
         "udpout:127.0.0.1:9", "--speedup", "10", "--duration", "40", "--record", str(path),
         "--connect", str(server.port), *BACK_ENDS[back]], cwd=REPO, stderr=subprocess.PIPE,
         text=True,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
    )  # fmt: skip
    try:
        wait_for(lambda: server.out.exists() and server.out.stat().st_size > 100_000,
                 "the server to receive the first batches")  # fmt: skip
        os.killpg(server.proc.pid, signal.SIGKILL)
        killed_at = time.time()
        _, err = proc.communicate(timeout=WALL_S * 2)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, f"want exit 0 got {proc.returncode}: {err[-1500:]}"
    lines = LIVE_LINE.findall(err)
    assert len(lines) == 1, f"want one live-view line got {lines}: {err[-800:]}"
    assert "went away" in lines[0], f"want 'went away' got {lines[0]!r}"
    assert "re_grpc_client" not in err, f"want no rerun gRPC noise: {err[-800:]}"
    t, _ = read_scalars(path, "/control/depth_m")
    want_t = np.arange(0, 4001) * DT_S  # t = 0 (the state before the first step) to 40 s
    assert len(t) == len(want_t), f"want {len(want_t)} rows got {len(t)}"
    assert np.allclose(t, want_t), "want every step's sim time"
    from rerun.chunk import RrdReader

    wall = []
    for ch in RrdReader(path).stream().filter(content="/control/depth_m", is_static=False):
        wall.append(ch.to_record_batch().column("wall_time").cast("int64").to_numpy() / 1e9)
    w = np.sort(np.concatenate(wall))
    after = w[w > killed_at - 0.5]
    gap = float(np.diff(after).max()) if len(after) > 1 else 0.0
    assert len(after) > 100, f"want the run to go on after the kill: {len(after)} steps"
    assert gap < STALL_LIMIT_S, f"want no stall (< {STALL_LIMIT_S} s) got a {gap:.2f} s gap"


@pytest.mark.integration
@pytest.mark.filterwarnings("ignore:RRD file has no footer")
def test_a_stream_closed_before_its_first_delivery_still_delivers(
    server: Server, caplog: pytest.LogCaptureFixture
) -> None:
    """A run that ends before its live view delivered anything (a recording process's start
    can take longer than a short run): the close waits for the viewer, which gets the data."""
    import rerun as rr

    from sitl.recording.live import LiveStream

    target = LiveTarget(url=f"rerun+http://127.0.0.1:{server.port}/proxy", spawn=False)
    with caplog.at_level(logging.INFO, logger="sitl.recording"):

        def setup(rec: object) -> None:
            rec.log("/probe", rr.TextLog("setup"), static=True)  # type: ignore[attr-defined]

        live = LiveStream(target, ids=("remus-sitl-test", "closed-at-once"), setup=setup)
        live.close()
    lost = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    assert not lost, f"want the live view kept got {lost}"
    got = rows_by_entity(server.settled())
    assert "/probe" in got, f"want the setup delivered got {sorted(got)}"


def _shim(directory: Path, port: int, out: Path) -> Path:
    """A ``rerun`` that logs its arguments and its ignored signals and serves gRPC instead of
    opening a window."""
    directory.mkdir()
    shim = directory / "rerun"
    shim.write_text(
        f'#!/bin/sh\necho "$@" > {directory}/args\necho $$ > {directory}/pid\n'
        f"grep SigIgn /proc/$$/status > {directory}/ignored\n"
        f"exec {RERUN} --serve-grpc --bind 127.0.0.1 --port {port} --save {out}\n"
    )
    shim.chmod(shim.stat().st_mode | stat.S_IXUSR)
    return shim


@pytest.mark.integration
@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:RRD file has no footer")
@pytest.mark.parametrize("back", list(BACK_ENDS))
def test_view_starts_a_loopback_viewer_from_path_and_streams_to_it(
    tmp_path: Path, back: str
) -> None:
    port, received, path = free_port(), tmp_path / "received.rrd", tmp_path / "run.rrd"
    shim_dir = tmp_path / "bin"
    _shim(shim_dir, port, received)
    env = dict(os.environ, PYTHONPATH=str(REPO), PATH=f"{shim_dir}:{os.environ['PATH']}")
    try:
        rc, err = run_sitl(tmp_path, "--speedup", "20", "--duration", "10", "--record",
                           str(path), "--view", str(port), *BACK_ENDS[back], env=env)  # fmt: skip
        assert rc == 0, f"want exit 0 got {rc}: {err[-1500:]}"
        args = (shim_dir / "args").read_text().split()
        assert args == ["--port", str(port), "--bind", "127.0.0.1", "--expect-data-soon"], args
        # a viewer that Ctrl-C, SIGTERM or a closed terminal ends, whoever started it
        ignored = int((shim_dir / "ignored").read_text().split()[1], 16)
        closing = sum(1 << (s - 1) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP))
        assert not ignored & closing, f"want SIGINT, SIGTERM, SIGHUP not ignored got {ignored:#x}"
        assert not LIVE_LINE.search(err), f"want the live view kept got: {err[-800:]}"
        settle(received)
    finally:
        pid_file = shim_dir / "pid"
        if pid_file.exists():
            os.killpg(int(pid_file.read_text()), signal.SIGTERM)  # the viewer the SITL started
    got, want = rows_by_entity(received), rows_by_entity(path)
    assert got == want, f"entities differ: {sorted(k for k in want if got.get(k) != want[k])}"


def test_no_viewer_found_is_one_line_and_the_file_is_complete(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    from autopilot import ActuatorCommand
    from tests.sitl.test_recording import ap_state

    target = LiveTarget(url="rerun+http://127.0.0.1:1/proxy", spawn=True,
                        viewer=str(tmp_path / "no-such-rerun"))  # fmt: skip
    with caplog.at_level(logging.INFO, logger="sitl.recording"):
        rec = Recorder.open(tmp_path / "r.rrd", metadata={}, config=RecorderConfig(live=target))
        cmd = ActuatorCommand(delta_s=0.0, delta_r=0.0, n=0.0)
        for k in range(300):
            rec.record(k * DT_S, state=np.zeros(15), command=cmd, setpoint=None,
                       ap_state=ap_state(), mode="MANUAL")  # fmt: skip
        rec.close()
    warnings = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    assert len(warnings) == 1, f"want one warning got {warnings}"
    assert "no rerun viewer found" in warnings[0], warnings[0]
    t, _ = read_scalars(tmp_path / "r.rrd", "/control/depth_m")
    assert len(t) == 300, f"want 300 rows got {len(t)}"


@pytest.mark.integration
@pytest.mark.slow
def test_an_unreachable_viewer_is_one_line_and_the_run_is_complete(tmp_path: Path) -> None:
    path = tmp_path / "run.rrd"
    rc, err = run_sitl(tmp_path, "--speedup", "max", "--duration", "5", "--record", str(path),
                       "--connect", str(free_port()))  # fmt: skip
    assert rc == 0, f"want exit 0 got {rc}: {err[-1500:]}"
    lines = LIVE_LINE.findall(err)
    assert len(lines) == 1, f"want one live-view line got {lines}: {err[-800:]}"
    assert "no viewer accepted" in lines[0], f"got {lines[0]!r}"
    t, _ = read_scalars(path, "/control/depth_m")
    assert len(t) == 501, f"want 501 rows (t = 0 to 5 s) got {len(t)}"


@pytest.mark.parametrize(
    ("text", "url"),
    [
        ("9877", "rerun+http://127.0.0.1:9877/proxy"),
        ("viewer.lan:9000", "rerun+http://viewer.lan:9000/proxy"),
        ("rerun+https://example.org:443/proxy", "rerun+https://example.org:443/proxy"),
        ("rerun://10.0.0.2:9876/proxy", "rerun://10.0.0.2:9876/proxy"),
    ],
)
def test_connect_urls(text: str, url: str) -> None:
    target = connect_target(text)
    assert target.url == url, f"want {url} got {target.url}"
    assert not target.spawn, "--connect must not start a viewer"


@pytest.mark.parametrize("text", ["http://x:1/proxy", "x:99999", "rerun+http://h:1/other", ""])
def test_bad_connect_urls_say_what_is_wanted(text: str) -> None:
    with pytest.raises(ValueError, match="want rerun\\+http://HOST:PORT/proxy"):
        connect_target(text)


def test_view_is_loopback_only() -> None:
    target = view_target(9999)
    assert target.url == "rerun+http://127.0.0.1:9999/proxy", target.url
    assert target.spawn, "--view starts the viewer"
    cmd = viewer_command("rerun", 9999)
    assert cmd[cmd.index("--bind") + 1] == "127.0.0.1", f"want a loopback bind got {cmd}"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--view", "0"], "want a port 1..65535"),
        (["--connect", "nowhere"], "want rerun+http"),
        (["--record-hz", "-3"], "want a rate in Hz > 0"),
        (["--view", "--connect", "9000"], "not allowed with argument"),
        (["--no-record", "--view"], "need a recording"),
        (["--no-record", "--record-process"], "need a recording"),
    ],
)
def test_bad_flags_are_one_usage_line(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    import argparse

    p = argparse.ArgumentParser(prog="remus-sitl")
    p.add_argument("--no-record", action="store_true")
    add_arguments(p)
    with pytest.raises(SystemExit) as exc:
        check_arguments(p, p.parse_args(argv))
    assert exc.value.code == 2, f"want usage exit 2 got {exc.value.code}"
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert message in err, f"want {message!r} got {err!r}"


@pytest.mark.parametrize(
    ("argv", "sitl_args"),
    [
        ([], []),
        (["--view"], ["--view"]),
        (["--view", "9000", "--record-hz", "10"], ["--view", "9000", "--record-hz", "10"]),
        (["--connect", "viewer.lan:9876"], ["--connect", "viewer.lan:9876"]),
        (["--view", "--record-process"], ["--view", "--record-process"]),
    ],
)
def test_remus_ground_run_passes_the_flags_to_the_spawned_sitl(
    argv: list[str], sitl_args: list[str]
) -> None:
    from ground import cli

    args = cli.build_parser().parse_args(["run", "x.toml", "--spawn", *argv])
    assert cli._live_args(args) == sitl_args, f"want {sitl_args} got {cli._live_args(args)}"
    build_sitl_parser().parse_args(sitl_args)  # what ground passes, the SITL accepts


def test_remus_ground_run_live_flags_need_spawn(capsys: pytest.CaptureFixture[str]) -> None:
    from ground import cli

    code = cli.main(["run", str(REPO / "scenarios" / "paper.toml"), "--view"])
    err = capsys.readouterr().err.strip()
    assert code != 0, "want a failure without --spawn"
    want = (
        "remus-ground: error: --view, --connect, --record-hz and --record-process go with --spawn"
    )
    assert err == want, f"want {want!r} got {err!r}"
