"""sitl/pacing.py: the lock-step budget bounds a block of steps and is used up exactly."""

from __future__ import annotations

from sitl.pacing import Pacing
from tests.sitl.sim_harness import Harness


def test_a_block_never_runs_past_the_lock_step_budget():
    pacing = Pacing(paused=True)
    assert pacing.add_steps(7) is None
    assert pacing.steps_allowed(50) == 7, "want the budget to bound a block"
    pacing.stepped(5)
    assert (pacing.step_budget, pacing.runnable) == (2, True)
    pacing.stepped(5)
    assert (pacing.step_budget, pacing.runnable) == (0, False), "want the budget used, not < 0"
    assert Pacing().steps_allowed(50) == 50, "want no bound when not paused"


def test_the_vehicle_in_lock_step_runs_exactly_its_budget_in_blocks():
    h = Harness()
    h.sim.pacing.set_paused(True)
    h.sim.pacing.add_steps(125)
    calls = 0
    while h.sim.pacing.runnable:
        h.sim.step(50)
        calls += 1
    assert h.core.k == 125, f"want 125 steps got {h.core.k}"
    assert calls < 125, f"want blocks of several steps got {calls} calls"
