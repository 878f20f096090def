"""sitl/core/engine.py: the reboot restarts the vehicle's computer, not the ocean, headless."""

from __future__ import annotations

import pytest

from autopilot.state import I_N, I_X, I_Z
from sitl.core import Mode, simulation

DEPTH_TOL_M = 0.05


def test_reboot_restarts_the_computer_not_the_ocean():
    sim = simulation()
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(2000)
    sim.set_depth(5.0)
    sim.step(2000)
    before = sim.state
    used = sim.energy.state.used_ah
    k = sim.k
    sim.reboot()
    assert (sim.mode, sim.armed) == (Mode.MANUAL, False)
    assert sim.k == k, "the clock runs on"
    assert sim.state[I_X] == before[I_X], "the vehicle stays where it is"
    assert sim.state[I_Z] == pytest.approx(before[I_Z], abs=DEPTH_TOL_M)
    assert sim.energy.state.used_ah == used, "the battery is not recharged"
    assert sim.state[I_N] == before[I_N]
    sim.step(300)
    assert sim.command.n == 0.0
