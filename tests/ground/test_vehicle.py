from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from typing import Any

import pytest

from ground.conditions import Near, NearAngle
from ground.errors import CommandDenied, ConnectError, WaitTimeout
from ground.spawn import spawn_sitl
from ground.vehicle import REMUS_MAX_RPM, Vehicle
from tests.ground.fake_vehicle import FakeVehicle

DEPTH_TOL_M = 0.05
ANGLE_TOL_DEG = 0.5
RATE_TOL_DEG_S = 0.1
CONNECT_BOUND_S = 10.0  # wall: a 0.5 s connect timeout, plus closing the link, on a slow machine
GCS_BEAT_WAIT_S = 10.0  # wall: the first GCS HEARTBEAT (1 Hz of wall time)
RPM_TOL = 0.01


def test_connect_reads_identity_and_sim_time(fake):
    vehicle, _fv = fake
    assert (vehicle.target_system, vehicle.target_component) == (1, 1)
    assert vehicle.telemetry.mode == "MANUAL"
    t0 = vehicle.time_boot_s
    tel = vehicle.sleep(2.0)
    assert tel.time_boot_s >= t0 + 2.0, f"want t >= {t0 + 2:.2f} got {tel.time_boot_s:.2f}"


def test_sleep_counts_from_the_vehicles_time_when_it_has_not_said_it_yet():
    """Connected to a vehicle 500 s into its run whose HEARTBEAT came first: sleep(5) ends at
    >= 505 s, not at its first timed message (at about 501.5 s: time_boot_s read 0.0)."""
    vehicle = Vehicle.listen("udpin:127.0.0.1:0", ack_timeout_s=1.5)
    assert vehicle.local_port
    fv = FakeVehicle(vehicle.local_port, sim_rate=1.0)
    fv.t = 500.0
    fv.timed_after_wall = time.monotonic() + 1.5  # wall: the HEARTBEAT alone for a while
    with fv:
        try:
            vehicle.wait(timeout_s=5)
            tel = vehicle.sleep(5.0)
        finally:
            vehicle.close()
    assert tel.time_boot_s >= 505.0, f"want t >= 505.00 (500 + 5) got {tel.time_boot_s:.2f}"


def test_gcs_heartbeat_is_sent(fake):
    _vehicle, fv = fake
    deadline = time.monotonic() + GCS_BEAT_WAIT_S
    while time.monotonic() < deadline:
        beats = [m for m in fv.received if m.get_type() == "HEARTBEAT"]
        if beats:
            break
        time.sleep(0.1)
    assert beats, f"want a GCS HEARTBEAT within {GCS_BEAT_WAIT_S:g} s got none"
    assert beats[0].type == 6
    assert beats[0].get_srcSystem() == 255


def test_arm_mode_and_setpoints_are_confirmed(fake):
    vehicle, fv = fake
    vehicle.arm()
    vehicle.set_mode("GUIDED")
    tel = vehicle.telemetry
    assert tel.armed
    assert tel.mode == "GUIDED"
    vehicle.set_depth(10.0)
    assert fv.depth_ref == pytest.approx(10.0)
    vehicle.wait_until(depth_m=Near(10.0, tol=DEPTH_TOL_M), timeout_s=20)
    vehicle.set_pitch(5.0)
    vehicle.wait_until(pitch_deg=Near(5.0, tol=ANGLE_TOL_DEG), timeout_s=20)
    vehicle.set_heading(350.0)
    vehicle.wait_until(heading_deg=NearAngle(350.0, tol_deg=ANGLE_TOL_DEG), timeout_s=30)
    vehicle.set_yaw_rate(4.0)
    vehicle.wait_until(yaw_rate_deg_s=Near(4.0, tol=RATE_TOL_DEG_S), timeout_s=20, hold_s=1.0)
    vehicle.set_speed(1.5)
    vehicle.disarm()
    assert not vehicle.telemetry.armed


def test_refused_command_raises_with_statustext(fake):
    vehicle, _ = fake
    with pytest.raises(CommandDenied, match=r"DENIED.*Heading change refused"):
        vehicle.set_heading(90.0)  # not GUIDED
    with pytest.raises(ValueError, match="unknown mode 'FLY'"):
        vehicle.set_mode("FLY")
    with pytest.raises(CommandDenied, match="UNSUPPORTED"):
        vehicle.command(31000)


def test_ignored_setpoint_raises_with_reason(fake):
    vehicle, _ = fake
    with pytest.raises(CommandDenied, match=r"not confirmed.*Depth target ignored in MANUAL"):
        vehicle.set_depth(5.0)


def test_non_finite_setpoint_is_rejected_locally(fake):
    vehicle, _ = fake
    with pytest.raises(ValueError, match="finite"):
        vehicle.set_depth(float("nan"))


def test_wait_until_failure_reads_want_got_at_t(fake):
    vehicle, _ = fake
    with pytest.raises(WaitTimeout, match=r"want depth_m 50 \(± 0.1\) got 0 at t=\d+\.\d\d s"):
        vehicle.wait_until(depth_m=Near(50.0, tol=0.1), timeout_s=1.0)
    with pytest.raises(WaitTimeout, match="want deep got t="):
        vehicle.wait_until(lambda t: (t.depth_m or 0) > 5, timeout_s=0.5, want="deep")
    with pytest.raises(ValueError, match="unknown telemetry field 'depth'"):
        vehicle.wait_until(depth=1.0, timeout_s=1.0)


def test_connect_timeout_names_the_url():
    start = time.monotonic()
    probe = Vehicle.listen("udpin:127.0.0.1:0")
    port = probe.local_port
    probe.close()
    with pytest.raises(ConnectError, match=rf"no vehicle heartbeat on udpin:127\.0\.0\.1:{port} "):
        Vehicle.connect(f"udpin:127.0.0.1:{port}", timeout_s=0.5)
    assert time.monotonic() - start < CONNECT_BOUND_S


def test_mission_upload_download_roundtrip(fake, tmp_path):
    vehicle, fv = fake
    src = tmp_path / "m.waypoints"
    src.write_text(
        "QGC WPL 110\n"
        "0\t1\t0\t16\t0\t0\t0\t0\t33.810313\t-118.393867\t0\t1\n"
        "1\t0\t3\t16\t0\t0\t0\t0\t33.811\t-118.393\t-5\t1\n"
        "2\t0\t3\t21\t0\t0\t0\t0\t0\t0\t0\t1\n"
    )
    assert vehicle.upload_mission(src) == 3
    assert [m.seq for m in fv.mission] == [0, 1, 2]
    assert fv.mission[1].x == round(33.811 * 1e7)
    assert fv.mission[1].z == pytest.approx(-5)
    out = tmp_path / "back.waypoints"
    assert vehicle.download_mission(out) == 3
    lines = out.read_text().splitlines()
    assert lines[0] == "QGC WPL 110"
    assert len(lines) == 4
    assert "33.811000" in lines[2]
    vehicle.arm()
    vehicle.start_mission()
    vehicle.wait_until(mode="AUTO", timeout_s=5)


def test_plan_files_upload_and_download(fake, tmp_path):
    """A QGC plan goes up as QGC sends it and comes back as a plan (the suffix decides)."""
    from pathlib import Path

    from ground.plan_file import read_plan

    vehicle, fv = fake
    plan = Path(__file__).resolve().parents[2] / "ground" / "data" / "survey.plan"
    assert vehicle.upload_mission(plan) == 8
    assert [(m.seq, m.command) for m in fv.mission] == [
        (0, 16), (1, 178), (2, 16), (3, 16), (4, 16), (5, 16), (6, 16), (7, 21)]  # fmt: skip
    assert fv.mission[2].x == round(41.52489932 * 1e7)
    out = tmp_path / "back.plan"
    assert vehicle.download_mission(out) == 8
    back = read_plan(out)
    assert [(m.command, round(m.x * 1e7), m.z) for m in back] == [
        (m.command, m.x, m.z) for m in fv.mission]  # fmt: skip


def test_signing_key_signs_outgoing_packets():
    key = bytes(range(32))
    vehicle = Vehicle.listen("udpin:127.0.0.1:0", ack_timeout_s=1.5)
    with FakeVehicle(vehicle.local_port) as fv:
        fv.conn.setup_signing(key, sign_outgoing=True)
        try:
            vehicle.wait(timeout_s=5, signing_key=key)
            vehicle.set_mode("GUIDED")  # needs the ACK: the fake's signed replies verify
            signing = fv.conn.mav.signing
            assert signing.goodsig_count > 0
            assert signing.badsig_count == 0
            assert signing.unsigned_count == 0
        finally:
            vehicle.close()
    with pytest.raises(ValueError, match="signing_key must be 32 bytes"):
        Vehicle.connect("udpin:127.0.0.1:0", timeout_s=5, signing_key=b"short")


@contextlib.contextmanager
def _fake_with(*, max_rpm: float | None = None, **options: Any) -> Iterator[tuple[Vehicle, Any]]:
    vehicle = Vehicle.listen("udpin:127.0.0.1:0", ack_timeout_s=1.5, max_rpm=max_rpm)
    assert vehicle.local_port
    with FakeVehicle(vehicle.local_port, **options) as fv:
        try:
            vehicle.wait(timeout_s=5)
            yield vehicle, fv
        finally:
            vehicle.close()


def test_set_pitch_needs_the_echoed_setpoint_not_a_moving_reference():
    # sim_rate 1: the fake's lagging pitch cannot reach 10 deg within the 1.5 s ACK timeout
    with _fake_with(sim_rate=1.0, echo_smoothed_pitch=True) as (vehicle, _fv):
        vehicle.set_mode("GUIDED")
        with pytest.raises(CommandDenied, match="pitch 10 deg: not confirmed by ATTITUDE_TARGET"):
            vehicle.set_pitch(10.0)


def test_max_rpm_is_read_from_rpm_max_at_connect():
    with _fake_with(rpm_max_param=4000.0) as (vehicle, fv):
        assert vehicle.max_rpm == 4000.0
        vehicle.set_mode("GUIDED")
        vehicle.set_rpm(2000.0)  # 50 % on the wire
        assert fv.rpm_ref == pytest.approx(2000.0, abs=RPM_TOL)
        with pytest.raises(ValueError, match=r"outside \+-4000"):
            vehicle.set_rpm(4500.0)


def test_max_rpm_falls_back_without_the_parameter_and_explicit_value_wins():
    with _fake_with(rpm_max_param=None) as (vehicle, _fv):
        assert vehicle.max_rpm == REMUS_MAX_RPM
    with _fake_with(max_rpm=5000.0, rpm_max_param=4000.0) as (vehicle, fv):
        assert vehicle.max_rpm == 5000.0
        assert not [m for m in fv.received if m.get_type() == "PARAM_REQUEST_READ"]


def _dip(fv: FakeVehicle) -> float:
    """Push the fake's depth to 12 m from 2 s to 5 s of its simulated time from now."""
    now = fv.t
    fv.disturb(from_s=now + 2.0, to_s=now + 5.0, depth_m=12.0)
    return now


def test_a_break_restarts_the_hold_within_the_budget(fake):
    # "settles by T": the hold may start again after a break, as long as it starts by T.
    vehicle, fv = fake
    fv.depth_ref = fv.depth = 10.0
    vehicle.wait_until(depth_m=Near(10.0, tol=0.2), timeout_s=5)
    t0 = _dip(fv)
    tel = vehicle.wait_until(depth_m=Near(10.0, tol=0.2), timeout_s=30, hold_s=5.0)
    assert tel.time_boot_s - t0 > 10.0, (
        f"want the hold restarted after the dip (done after t={t0 + 10:.1f} s) "
        f"got done at t={tel.time_boot_s:.2f} s"
    )


def test_a_break_after_the_budget_fails_and_says_when_it_was_lost(fake):
    vehicle, fv = fake
    fv.depth_ref = fv.depth = 10.0
    vehicle.wait_until(depth_m=Near(10.0, tol=0.2), timeout_s=5)
    _dip(fv)
    with pytest.raises(
        WaitTimeout, match=r"want depth_m 10 \(± 0\.2\) got .* at t=.* \(held from t="
    ):
        vehicle.wait_until(depth_m=Near(10.0, tol=0.2), timeout_s=4.0, hold_s=5.0)


@pytest.mark.integration
def test_goto_is_confirmed_by_its_echo_and_telemetry_starts_from_the_new_distance():
    sim = spawn_sitl(lockstep=True)
    try:
        v = sim.vehicle
        v.arm()
        v.set_mode("GUIDED")
        assert v.telemetry.wp_dist_m in (None, 0.0), "want no distance before a goto"
        done = v.goto_offset(40.0, 0.0, 3.0)
        tel = v.telemetry
    finally:
        sim.stop()
    assert done.confirmed, done
    assert done.by == "POSITION_TARGET_GLOBAL_INT"
    assert tel.wp_dist_m == pytest.approx(40.0, abs=2.0), (
        f"want 40 (± 2) m to go right after the goto got {tel.wp_dist_m} at t={tel.time_boot_s} s"
    )


@pytest.mark.integration
def test_plan_with_ardusub_items_goes_to_the_sitl_and_back(tmp_path):
    """A QGC plan using the items ArduSub flies beyond waypoints: accepted, read back the same."""
    import json

    from ground.plan_file import read_plan

    def item(command: int, *params: float, frame: int = 2) -> dict[str, Any]:
        return {"type": "SimpleItem", "command": command, "frame": frame, "autoContinue": True,
                "doJumpId": 10 + command, "params": list(params)}  # fmt: skip

    items = [item(178, 0, 1.2, -1, 0, 0, 0, 0),
             item(16, 0, 0, 0, 0, 33.8105, -118.39, -4, frame=3),
             item(93, 5, -1, -1, -1, 0, 0, 0), item(177, 16 + 10, 1, 0, 0, 0, 0, 0),
             item(114, 20, 0, 0, 0, 0, 0, 0), item(179, 1, 0, 0, 0, 0, 0, 0),
             item(82, 0, 0, 0, 0, 33.811, -118.39, -4, frame=3),
             item(20, 0, 0, 0, 0, 0, 0, 0)]  # fmt: skip
    fence = {"polygons": [{"inclusion": True, "polygon": [[33.809, -118.391], [33.812, -118.391],
                                                        [33.812, -118.389]]}]}  # fmt: skip
    doc = {"fileType": "Plan", "version": 1, "geoFence": fence, "mission": {
        "version": 2, "items": items, "plannedHomePosition": [33.81, -118.39, 0]}}  # fmt: skip
    src = tmp_path / "dive.plan"
    src.write_text(json.dumps(doc))
    sim = spawn_sitl(lockstep=True)
    try:
        assert sim.vehicle.upload_mission(src) == 9
        assert sim.vehicle.download_mission(tmp_path / "back.plan") == 9
    finally:
        sim.stop()
    sent, back = read_plan(src), read_plan(tmp_path / "back.plan")
    saved = json.loads((tmp_path / "back.plan").read_text())["geoFence"]["polygons"]
    assert [[round(c, 7) for c in p] for p in saved[0]["polygon"]] == fence["polygons"][0][
        "polygon"
    ]
    assert [m.command for m in back] == [16, 178, 16, 93, 177, 114, 179, 82, 20]
    assert back[4].param1 == 2.0, "want DO_JUMP to item 2 (the waypoint)"
    for a, b in zip(sent[1:], back[1:], strict=True):
        assert (b.param1, b.param2, b.z) == pytest.approx((a.param1, a.param2, a.z)), a.seq
        assert abs(a.x - b.x) < 1e-7, f"item {a.seq}: want lat {a.x} got {b.x}"


@pytest.mark.integration
def test_a_fence_breach_reaches_the_telemetry_in_lockstep():
    """FENCE_STATUS through the ground library: a scenario can check a mission kept inside."""
    sim = spawn_sitl(lockstep=True)
    try:
        v = sim.vehicle
        for name, value in (("FENCE_TYPE", 2), ("FENCE_RADIUS", 30), ("FENCE_ENABLE", 1)):
            assert v.set_param(name, value) == value
        tel = v.wait_until(fence_breached=False, timeout_s=10)
        assert tel.fence_breaches == 0, f"want no breach at the start at t={tel.time_boot_s} s"
        v.arm()
        v.set_mode("GUIDED")
        v.set_depth(3.0)
        v.set_speed(1.5)
        tel = v.wait_until(fence_breached=True, timeout_s=90)
        assert tel.fence_breaches == 1, f"want one breach at t={tel.time_boot_s} s"
        assert 20.0 < tel.time_boot_s < 60.0, f"want 30 m at 1.5 m/s, not t={tel.time_boot_s} s"
    finally:
        sim.stop()
