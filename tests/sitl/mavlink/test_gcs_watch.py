"""sitl/mavlink/gcs_watch.py: the GCS failsafe on simulated time, headless (no sockets)."""

from __future__ import annotations

from sitl.core import Mode, Notice, simulation
from sitl.mavlink.gcs_watch import GCS_FAILSAFE, GcsWatch
from sitl.vehicle.failsafe import GcsAction, GcsFailsafe
from sitl.vehicle.settings import Settings

TIMEOUT_S = 2.0


def _texts(sim) -> list[str]:
    return [e.text for e in sim.take_events() if isinstance(e, Notice)]


def test_silence_triggers_the_action_and_a_heartbeat_clears_it() -> None:
    fs = GcsFailsafe(action=GcsAction.SURFACE, timeout_s=TIMEOUT_S, sim_clock=True)
    sim = simulation(settings=Settings(gcs_failsafe=fs))
    watch = GcsWatch()
    sim.arm()
    sim.set_mode("GUIDED")
    watch.heard(wall_now=0.0, t=sim.t)
    sim.take_events()
    sim.step(round(TIMEOUT_S / 2 / sim.dt))
    watch.check(sim, wall_now=1e9, gcs_sysid=lambda: 255)  # wall time is not what counts
    assert GCS_FAILSAFE not in sim.failsafes, f"want no failsafe yet at t={sim.t:.2f}"
    sim.step(round(TIMEOUT_S / sim.dt))
    watch.check(sim, wall_now=1e9, gcs_sysid=lambda: 255)
    texts = _texts(sim)
    assert GCS_FAILSAFE in sim.failsafes, f"want the failsafe at t={sim.t:.2f} got {texts}"
    assert any("MYGCS: 255, heartbeat lost" in t for t in texts), f"got {texts}"
    assert sim.mode is Mode.SURFACE, f"want SURFACE got {sim.mode} at t={sim.t:.2f}"
    watch.heard(wall_now=1e9, t=sim.t)
    watch.check(sim, wall_now=1e9, gcs_sysid=lambda: 255)
    assert GCS_FAILSAFE not in sim.failsafes, "want the failsafe cleared by a heartbeat"
    assert "GCS Failsafe Cleared" in _texts(sim)


def test_before_any_heartbeat_nothing_triggers() -> None:
    fs = GcsFailsafe(action=GcsAction.DISARM, timeout_s=TIMEOUT_S, sim_clock=True)
    sim = simulation(settings=Settings(gcs_failsafe=fs))
    watch = GcsWatch()
    sim.arm()
    sim.step(round(3 * TIMEOUT_S / sim.dt))
    watch.check(sim, wall_now=0.0, gcs_sysid=lambda: 255)
    assert sim.armed, f"want armed: no ground station was ever heard (t={sim.t:.2f})"
    watch.heard(wall_now=0.0, t=sim.t)
    watch.forget()  # a reboot: wait for a heartbeat again
    sim.step(round(3 * TIMEOUT_S / sim.dt))
    watch.check(sim, wall_now=0.0, gcs_sysid=lambda: 255)
    assert sim.armed, f"want armed after forget (t={sim.t:.2f})"
