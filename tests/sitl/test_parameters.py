"""Parameters and maintenance over UDP: the parameter file, --wipe, SRn_ rates and reboot.

Also the barometer calibration, the log listing, the motor test and ArduPilot's answer to an
unknown REQUEST_MESSAGE. Every parameter file lives in the test's tmp dir.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.sitl.reliability import param, set_param
from tests.sitl.sitl_client import Vehicle, startup_error, vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]

ACCEPTED, FAILED = 0, 4
RATE_TOL = 0.3  # fraction, over a 10 s window
SURFACE_PA = 101325.0
RHO_G = 1030.0 * 9.81


def _rate(v: Vehicle, kind: str, sim_s: float = 10.0) -> float:
    v.drain()
    return len(v.sample(kind, sim_s)) / sim_s


@pytest.mark.slow
def test_parameters_are_kept_between_runs_until_wiped(tmp_path: Path):
    store = tmp_path / "remus.parm"
    with vehicle("--params", str(store), speedup="20") as v:
        v.heartbeat()
        assert param(v, "STAT_BOOTCNT") == 1
        assert set_param(v, "FS_GCS_TIMEOUT", 7.0) == 7.0
        assert set_param(v, "BTN0_FUNCTION", 2, 2) == 2, "button 0 arms/disarms"
        assert set_param(v, "SR0_EXTRA1", 5, 4) == 5
        assert set_param(v, "SIM_SPEEDUP", 20.0) == 20.0  # the command line's: not kept
    assert "FS_GCS_TIMEOUT 7.0" in store.read_text()
    assert "SIM_SPEEDUP" not in store.read_text()
    with vehicle("--params", str(store), speedup="20") as v:
        v.heartbeat()
        assert param(v, "FS_GCS_TIMEOUT") == 7.0
        assert param(v, "BTN0_FUNCTION") == 2
        assert param(v, "STAT_BOOTCNT") == 2
        assert _rate(v, "ATTITUDE") == pytest.approx(5.0, rel=RATE_TOL), "want SR0_EXTRA1 at boot"
    with vehicle("--params", str(store), "--wipe", speedup="20") as v:
        v.heartbeat()
        assert param(v, "FS_GCS_TIMEOUT") == 5.0
        assert param(v, "BTN0_FUNCTION") == 0
    assert not store.exists(), "want --wipe to delete the file (nothing set since)"


def test_reboot_in_place_keeps_the_link_and_the_parameters(tmp_path: Path):
    with vehicle("--params", str(tmp_path / "p.parm"), speedup="20") as v:
        v.heartbeat()
        assert set_param(v, "FS_GCS_TIMEOUT", 9.0) == 9.0
        assert v.arm() == 0
        assert v.command(246, 1) == FAILED, "want reboot refused armed"
        assert v.command(400, 0) == 0
        assert v.command(176, 1, 2) == 0  # ALT_HOLD
        assert v.command(246, 1) == ACCEPTED
        assert v.statustext_containing("rebooted (boot 2)") is not None
        hb = v.wait("HEARTBEAT", sim_s=2.0)
        assert (hb.custom_mode, hb.base_mode & 128) == (19, 0), "want MANUAL, disarmed"
        assert param(v, "FS_GCS_TIMEOUT") == 9.0
        assert param(v, "STAT_BOOTCNT") == 2


def test_calibration_logs_motor_test_and_unknown_requests():
    with vehicle(speedup="20") as v:
        v.heartbeat()
        assert v.command(241, 0, 0, 1) == ACCEPTED
        assert v.statustext_containing("Barometer calibration complete") is not None
        floating = v.wait("GLOBAL_POSITION_INT", sim_s=2.0)
        want = SURFACE_PA + RHO_G * max(0.0, -floating.relative_alt / 1000.0)
        assert param(v, "BARO2_GND_PRESS") == pytest.approx(want, abs=20.0)
        v.drain()  # read the backlog first: the reply's 2 s count from the SITL's now
        v.mav.log_request_list_send(v.conn.target_system, 1, 0, 0xFFFF)
        entry = v.wait("LOG_ENTRY", sim_s=2.0)
        assert (entry.num_logs, entry.last_log_num) == (0, 0), "want 'no logs', at once"
        v.drain()
        v.mav.log_request_data_send(v.conn.target_system, 1, 1, 0, 90)
        assert v.wait("LOG_DATA", sim_s=2.0).count == 0
        assert v.command(512, 9999) == FAILED, "ArduPilot: FAILED for a message it cannot send"
        assert v.command(209, 1, 0, 75.0, 2) == FAILED, "want arming first"
        assert v.arm() == 0
        assert v.command(209, 1, 0, 75.0, 2) == ACCEPTED
        out = v.wait("SERVO_OUTPUT_RAW", lambda m: m.servo3_raw > 1600, sim_s=2.0)
        assert out is not None, "want the propeller turning at 75 % (1700 us)"
        assert v.statustext_containing("Motor test timed out!", sim_s=3.0) is not None
        hb = v.wait("HEARTBEAT", lambda m: not m.base_mode & 128, sim_s=2.0)
        assert hb is not None, "want disarmed when the motor test ends, as ArduSub"


@pytest.mark.parametrize(
    ("content", "where", "message"),
    [
        (None, "missing/p.parm", "directory"),
        ("FS_GCS_TIMEOUT five\n", "p.parm", "p.parm:1: want 'NAME VALUE'"),
    ],
)
def test_a_bad_parameter_file_is_one_line_at_start(tmp_path: Path, content, where, message):
    path = tmp_path / where
    if content is not None:
        path.write_text(content)
    rrd = tmp_path / "run.rrd"
    last = startup_error("--params", str(path), cwd=tmp_path, record=rrd)
    assert message in last
    assert not rrd.exists(), "want no recording opened for a run that cannot start"
