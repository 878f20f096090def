"""Shutdown and start-up: signals end the run cleanly; bad start-up input is one clear line."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import time

import pytest

from tests.sitl.reliability import free_udp_port, rerun_cli
from tests.sitl.sitl_client import REPO

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

EXIT_WALL_S = 2.0
START_WALL_S = 30.0
ENV = dict(os.environ, PYTHONPATH=str(REPO))


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP, "lifeline"])
def test_signal_exits_0_within_2s_releases_ports_and_completes_the_recording(sig, tmp_path):
    """Ctrl-C, kill, a closed terminal, and (--lifeline) its parent's pipe closing."""
    port = free_udp_port()
    rrd = tmp_path / "run.rrd"
    lifeline = ["--lifeline"] if sig == "lifeline" else []
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs:
        gcs.bind(("127.0.0.1", 0))
        gcs.settimeout(START_WALL_S)
        proc = subprocess.Popen(
            [sys.executable, "-m", "sitl", "--no-params", "--speedup", "20", "--record", str(rrd),
             "--out", f"udpin:127.0.0.1:{port}",
             "--out", f"udpout:127.0.0.1:{gcs.getsockname()[1]}", *lifeline],
            cwd=REPO, env=ENV, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
        )  # fmt: skip
        try:
            gcs.recvfrom(65535)  # up and sending
            time.sleep(1.0)  # ~20 simulated seconds recorded
            assert proc.poll() is None, "want it running while its input is open"
            t0 = time.monotonic()
            if isinstance(sig, str):
                proc.stdin.close()  # what the kernel does when the parent dies
            else:
                proc.send_signal(sig)
            rc = proc.wait(timeout=10)
            took = time.monotonic() - t0
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert rc == 0, f"want exit code 0 got {rc}: {proc.stderr.read().decode()[-500:]}"
    assert took < EXIT_WALL_S, f"want exit within {EXIT_WALL_S} s got {took:.2f} s"
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as again:
        again.bind(("127.0.0.1", port))  # the udpin port is free at once
    verify = subprocess.run([*rerun_cli(), "rrd", "verify", str(rrd)], capture_output=True,
                            text=True, timeout=60)  # fmt: skip
    assert verify.returncode == 0, f"rerun rrd verify failed: {verify.stdout} {verify.stderr}"
    assert rrd.stat().st_size > 10_000, f"want a real recording got {rrd.stat().st_size} bytes"


def _start(*args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "sitl", "--no-params", "--duration", "1", *args]
    return subprocess.run(
        cmd, cwd=REPO, env=ENV, capture_output=True, text=True, timeout=START_WALL_S
    )


def _one_line_error(p: subprocess.CompletedProcess, needle: str) -> None:
    assert p.returncode != 0, f"want a non-zero exit got {p.returncode}"
    assert "Traceback" not in p.stderr, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if "error" in ln.lower()]
    assert len(lines) == 1, f"want one error line got {lines}"
    assert needle in lines[0], f"want {needle!r} in {lines[0]!r}"


def test_port_in_use(tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        p = _start("--no-record", "--out", f"udpin:127.0.0.1:{s.getsockname()[1]}")
    _one_line_error(p, "already in use")


def _vehicle_file(tmp_path, key: str, value: str) -> str:
    src = (REPO / "sitl" / "plant" / "data" / "remus100.toml").read_text()
    bad, n = re.subn(rf"^{key} = \{{ value = [-0-9.e]+", f"{key} = {{ value = {value}", src,
                     flags=re.M)  # fmt: skip
    assert n == 1
    path = tmp_path / f"{key}.toml"
    path.write_text(bad)
    return str(path)


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda d: str(d / "missing.toml"), "cannot read vehicle file"),
        (lambda d: (d / "x.toml").write_text("[mass\nW = 1") and str(d / "x.toml"), "TOML"),
        (lambda d: _vehicle_file(d, "W", "nan"), "W"),
        (lambda d: _vehicle_file(d, "X_uu", "1.62"), "vehicle model unusable"),
    ],
    ids=["missing", "not-toml", "nan-weight", "thrusting-drag"],
)
def test_bad_vehicle_file(tmp_path, make, needle):
    rrd = tmp_path / "run.rrd"
    _one_line_error(_start("--record", str(rrd), "--vehicle", make(tmp_path)), needle)
    assert not rrd.exists(), "want no recording of a run that never started"


def test_unwritable_recording_path(tmp_path):
    (tmp_path / "ro").mkdir()
    (tmp_path / "ro").chmod(0o500)
    try:
        target = tmp_path / "ro" / "x.rrd" if os.geteuid() != 0 else tmp_path / "no" / "x.rrd"
        _one_line_error(_start("--record", str(target)), "cannot record")
    finally:
        (tmp_path / "ro").chmod(0o700)


@pytest.mark.parametrize("args", [("--out", "tcp:1.2.3.4:5"), ("--signing-key", "")])
def test_bad_arguments_are_usage_errors(args):
    p = _start("--no-record", *args)
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr, p.stderr
    assert p.stderr.strip().splitlines()[-1].startswith("remus-sitl: error: argument")
