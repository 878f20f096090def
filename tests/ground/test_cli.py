from __future__ import annotations

import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from ground.cli import main
from tests.ground.fake_vehicle import FakeVehicle

ROOT = Path(__file__).resolve().parents[2]


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def served() -> Iterator[tuple[str, FakeVehicle]]:
    """A fake vehicle sending to a free port; the CLI listens there (udpin)."""
    port = _free_udp_port()
    with FakeVehicle(port) as fv:
        yield f"udpin:127.0.0.1:{port}", fv


@pytest.fixture
def url(served: tuple[str, FakeVehicle]) -> str:
    return served[0]


@pytest.fixture
def fake_vehicle(served: tuple[str, FakeVehicle]) -> FakeVehicle:
    return served[1]


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_status_prints_telemetry(url, capsys):
    code, out, err = run(capsys, "--url", url, "status")
    assert code == 0, err
    assert "mode      MANUAL (disarmed)" in out
    assert "depth     0.00 m" in out


def test_commands_in_sequence(url, capsys):
    steps = [
        (("arm",), "armed"),
        (("mode", "guided"), "mode GUIDED"),
        (("depth", "3"), "depth 3 m accepted"),
        (("heading", "45"), "heading 45 deg accepted"),
        (("yaw-rate", "-2.5"), "yaw rate -2.5 deg/s accepted"),
        (("pitch", "4"), "pitch 4 deg accepted"),
        (("speed", "1.5"), "speed 1.5 m/s accepted"),
        (("rpm", "1500"), "rpm 1500 accepted"),
        (("disarm",), "disarmed"),
    ]
    for argv, want in steps:
        code, out, err = run(capsys, "--url", url, *argv)
        assert code == 0, f"want exit 0 for {argv} got {code}: {err}"
        assert want in out, f"want {want!r} got {out!r}"


def test_watch_runs_for_a_while(url, capsys):
    code, out, _ = run(capsys, "--url", url, "watch", "--for", "0.6")
    assert code == 0
    assert out.count("\x1b[H\x1b[2J") >= 2


def test_refusal_is_one_line(url, capsys):
    run(capsys, "--url", url, "mode", "MANUAL")
    code, _out, err = run(capsys, "--url", url, "heading", "90")
    assert code == 1
    assert err.count("\n") == 1
    assert err.startswith("remus-ground: error: heading 90 deg refused (DENIED)")


def test_bad_mode_and_bad_value(url, capsys):
    code, _, err = run(capsys, "--url", url, "mode", "FLY")
    assert code == 1
    assert "unknown mode 'FLY'" in err
    assert err.count("\n") == 1
    with pytest.raises(SystemExit) as exc:
        main(["--url", url, "depth", "deep"])
    assert exc.value.code == 2
    assert "not a number: 'deep'" in capsys.readouterr().err


def test_no_vehicle_is_one_line_subprocess():
    port = _free_udp_port()
    proc = subprocess.run(
        [sys.executable, "-m", "ground", "--url", f"udpin:127.0.0.1:{port}", "--timeout", "0.5",
         "status"],
        capture_output=True, text=True, timeout=300, cwd=ROOT, env={"PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    assert proc.returncode == 1
    assert (
        proc.stderr
        == f"remus-ground: error: no vehicle heartbeat on udpin:127.0.0.1:{port} within 0.5 s\n"
    )
    assert "Traceback" not in proc.stderr


def test_bad_url_is_one_line(capsys):
    code, _, err = run(capsys, "--url", "udpin:nonsense", "status")
    assert code == 1
    assert err.startswith("remus-ground: error: cannot open udpin:nonsense")


def test_mission_commands(url, capsys, tmp_path):
    src = tmp_path / "m.waypoints"
    src.write_text(
        "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t33.81\t-118.39\t0\t1\n"
        "1\t0\t3\t16\t0\t0\t0\t0\t33.811\t-118.39\t-5\t1\n"
    )
    assert run(capsys, "--url", url, "mission", "upload", str(src))[:2] == (
        0, f"uploaded 2 items from {src}\n",
    )  # fmt: skip
    back = tmp_path / "back.waypoints"
    code, _out, _ = run(capsys, "--url", url, "mission", "download", str(back))
    assert code == 0
    assert back.read_text().count("\n") == 3
    code, _, err = run(capsys, "--url", url, "mission", "upload", str(tmp_path / "missing"))
    assert code == 1
    assert "No such file" in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (("mission", "upload", "{d}/missing"),
         "{d}/missing: [Errno 2] No such file or directory: '{d}/missing'"),
        (("mission", "upload", "{d}/junk"),
         "{d}/junk: Unsupported waypoint format 'not a mission'"),
        (("mission", "download", "{d}/no/x.waypoints"),
         "cannot download to {d}/no/x.waypoints: directory {d}/no does not exist"),
    ],
)  # fmt: skip
def test_a_bad_mission_file_fails_before_waiting_for_a_vehicle(capsys, tmp_path, argv, message):
    (tmp_path / "junk").write_text("not a mission\n")
    port = _free_udp_port()  # nobody sends there: a wait would take the whole --timeout
    argv = tuple(a.format(d=tmp_path) for a in argv)
    code, _, err = run(capsys, "--url", f"udpin:127.0.0.1:{port}", "--timeout", "600", *argv)
    assert code == 1
    assert err == f"remus-ground: error: {message.format(d=tmp_path)}\n"


@pytest.mark.parametrize("argv", [("--timeout", "-1", "status"), ("watch", "--for", "0")])
def test_a_wait_that_is_not_positive_is_a_usage_error(capsys, argv):
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    assert exc.value.code == 2
    assert "want a number > 0, got" in capsys.readouterr().err


def test_goto_sends_do_reposition_and_says_where(url, capsys, fake_vehicle):
    assert run(capsys, "--url", url, "mode", "manual")[0] == 0
    code, _, err = run(capsys, "--url", url, "goto", "41.5243", "-70.671", "5")
    assert code == 1
    assert err.strip() == ("remus-ground: error: goto 41.5243000, -70.6710000 at 5 m refused "
                           "(DENIED): DO_REPOSITION refused: GUIDED only"), err  # fmt: skip
    assert run(capsys, "--url", url, "mode", "guided")[0] == 0
    code, out, err = run(capsys, "--url", url, "goto", "41.5243", "-70.671", "5", "--speed", "1.2")
    assert code == 0, err
    assert out.strip() == "goto 41.5243000, -70.6710000 at 5 m accepted"
    m = fake_vehicle.goto
    assert (m.frame, m.x, m.y, m.z) == (6, 415243000, -706710000, -5.0), m
    assert (m.param1, m.param2, m.param3) == pytest.approx((1.2, 0.0, 0.0)), m  # float32


@pytest.mark.parametrize(("argv", "message"), [
    (("goto", "95", "0", "5"), "goto: lat/lon 95, 0 outside +-90 / +-180 deg"),
    (("goto", "41", "-70", "-1"), "goto: depth_m must be >= 0 (positive down), got -1"),
])  # fmt: skip
def test_goto_refuses_a_bad_point_in_one_line(url, capsys, argv, message):
    code, _, err = run(capsys, "--url", url, *argv)
    assert code == 1
    assert err.strip() == f"remus-ground: error: {message}", err
