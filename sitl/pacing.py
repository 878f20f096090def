"""How fast simulated time may run: the speed-up and client-driven lock-step.

Pure data shared by the run loop (``sitl.loop``, which sleeps accordingly) and the parameters
that change it at run time (SIM_SPEEDUP, SIM_PAUSE, SIM_STEP). Simulated time itself is the
core's ``k * dt``; this only says when the loop may run the next step.
"""

from __future__ import annotations

import math


class Pacing:
    """Speed-up (1 real time, math.inf as fast as possible) and lock-step state."""

    __slots__ = ("paused", "speedup", "step_budget")

    def __init__(self, *, speedup: float = 1.0, paused: bool = False) -> None:
        self.speedup = speedup
        self.paused = paused
        #: Steps still to run while paused (SIM_STEP adds to it).
        self.step_budget = 0

    @property
    def runnable(self) -> bool:
        """Whether simulated time may advance now (not paused, or steps left to run)."""
        return not self.paused or self.step_budget > 0

    def set_speedup(self, value: float) -> None:
        """SIM_SPEEDUP: <= 0 means as fast as possible."""
        self.speedup = math.inf if value <= 0.0 else value

    def set_paused(self, paused: bool) -> None:
        """SIM_PAUSE: stop or release simulated time (drops any steps still to run)."""
        self.paused, self.step_budget = paused, 0

    def add_steps(self, steps: int) -> str | None:
        """SIM_STEP: run this many more steps while paused; the reason if refused."""
        if not self.paused:
            return "SIM_STEP needs SIM_PAUSE = 1 (lock-step)"
        self.step_budget += steps  # adds: a client that asks again loses no steps
        return None

    def stepped(self, n: int = 1) -> None:
        """``n`` steps ran (they use the budget while paused)."""
        if self.paused and self.step_budget > 0:
            self.step_budget -= min(n, self.step_budget)

    def steps_allowed(self, n: int) -> int:
        """How many of ``n`` steps may run now without a stop (the budget, while paused)."""
        return min(n, self.step_budget) if self.paused else n
