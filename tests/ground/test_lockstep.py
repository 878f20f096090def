"""ground/lockstep.py: a paused remus-sitl stepped by the client, against the real process.

The fixture's ``sitl_lockstep`` marker starts the SITL ``--paused`` and puts the Vehicle in
lock-step, the way a user's deterministic test does.
"""

from __future__ import annotations

import dataclasses

import pytest

from ground import Above, Near, WaitTimeout
from ground.errors import TelemetryLost
from ground.spawn import spawn_sitl
from ground.telemetry import Telemetry
from ground.vehicle import Vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(300), pytest.mark.sitl_lockstep]

DT_S = 0.01
TIME_TOL_S = 1e-9  # times are whole milliseconds: exact


def _fly(vehicle: Vehicle) -> list[Telemetry]:
    """Commands at exact times, then every sample up to t=3 s (as the program reads them).

    The first entry is the telemetry right after the commands at t=0.5 s.
    """
    vehicle.arm()
    vehicle.set_mode("GUIDED")
    vehicle.set_rpm(1500)
    vehicle.sleep_until(0.5)
    vehicle.set_depth(2.0)
    vehicle.set_heading(45.0)
    samples = [vehicle.telemetry]
    lock = vehicle._lockstep
    assert lock is not None
    while (tel := lock.next(3000)) is not None:
        samples.append(tel)
    return samples


def test_step_and_sleep_stop_time_exactly_where_asked(sitl):
    assert sitl.is_lockstep
    t0 = sitl.sim_time_s()
    assert sitl.step(25) == pytest.approx(t0 + 0.25, abs=TIME_TOL_S)
    assert sitl.sim_time_s() == pytest.approx(t0 + 0.25, abs=TIME_TOL_S), "want time stopped"
    sitl.sleep(1.37)
    got = sitl.sim_time_s()
    assert got == pytest.approx(t0 + 1.62, abs=TIME_TOL_S), f"want t={t0 + 1.62:.2f} got {got}"
    assert sitl.time_boot_s == pytest.approx(got, abs=TIME_TOL_S)


@pytest.mark.sitl_lockstep(chunk_s=0.4)
def test_commands_land_at_the_step_where_time_stands(sitl):
    samples = _fly(sitl)
    first = next(t for t in samples if t.depth_target_m == 2.0)
    assert first.time_boot_s == pytest.approx(0.5, abs=TIME_TOL_S), (
        f"want the depth target in force from t=0.50 s got from t={first.time_boot_s:.2f} s"
    )
    before = [t for t in samples if t.time_boot_s < 0.5 - TIME_TOL_S]
    assert all(t.depth_target_m != 2.0 for t in before), "want no trace of it before"
    assert all(t.armed and t.mode == "GUIDED" for t in samples), "want armed GUIDED throughout"


def test_every_sample_is_read_in_order(sitl):
    samples = _fly(sitl)
    times = [round(t.time_boot_s * 1000) for t in samples[1:]]
    assert times == sorted(times), "want samples in time order"
    missing = sorted(set(range(600, 3001, 100)) - set(times))  # ATTITUDE and VFR_HUD: 10 Hz
    assert not missing, f"want a sample at every 0.1 s got none at {missing} ms"
    assert times[-1] == 3000, f"want the last sample at t=3.000 s got {times[-1]} ms"


def test_a_wait_never_runs_the_vehicle_past_its_budget(sitl):
    t0 = sitl.sim_time_s()
    with pytest.raises(WaitTimeout, match=rf"got .* at t={t0 + 2.0:.2f} s \(budget 2 s"):
        sitl.wait_until(depth_m=Near(50.0, tol=0.1), timeout_s=2.0)
    got = sitl.sim_time_s()
    assert got == pytest.approx(t0 + 2.0, abs=TIME_TOL_S), f"want t={t0 + 2:.2f} got t={got}"


def test_the_same_program_reads_the_same_samples_at_any_speedup_and_chunk():
    runs = []
    for speedup, chunk_s in (("max", 1.0), ("4", 0.3)):
        sim = spawn_sitl(speedup=speedup, lockstep=True)
        try:
            sim.vehicle.pause(chunk_s=chunk_s)
            runs.append([dataclasses.astuple(t) for t in _fly(sim.vehicle)])
        finally:
            sim.stop()
    fast, slow = runs
    assert len(fast) == len(slow), f"want {len(fast)} samples got {len(slow)}"
    for a, b in zip(fast, slow, strict=True):
        assert a == b, f"want {a} got {b} at t={a[0]:.2f} s"


def test_lost_telemetry_stops_the_run_rather_than_give_another_result(sitl):
    sitl.step(10)
    sitl._link.lost += 1  # as if the receive buffer had overflowed during the next chunk
    with pytest.raises(TelemetryLost, match=r"1 telemetry message\(s\) .* lost by t="):
        sitl.step(10)


def test_after_a_wait_the_next_command_and_its_wait_start_at_the_vehicles_time(sitl):
    sitl.arm()
    sitl.set_mode("GUIDED")
    sitl.set_rpm(1500)
    tel = sitl.wait_until(speed_m_s=Above(0.3), timeout_s=30)  # may end inside a chunk
    sitl.set_depth(3.0)
    now = sitl.time_boot_s
    assert now >= tel.time_boot_s
    assert sitl.sim_time_s() == pytest.approx(now, abs=TIME_TOL_S), (
        "want the program at the vehicle"
    )
    assert sitl.telemetry.depth_target_m == 3.0, "want the depth target in force where time stands"
    with pytest.raises(WaitTimeout, match=rf"\(budget 0\.5 s from t={now:.2f} s\)"):
        sitl.wait_until(depth_m=Near(3.0, tol=0.01), timeout_s=0.5)
