"""next_tick: the first step at or after k on a period's grid, phase-locked to k = 0."""

from __future__ import annotations

import pytest

from sitl.vehicle.ticks import next_tick


@pytest.mark.parametrize("every", [1, 3, 10, 33, 100])
def test_next_tick_is_the_first_multiple_at_or_after_k(every: int) -> None:
    for k in range(0, 5 * every + 2):
        got = next_tick(k, every)
        want = min(j for j in range(k, k + every + 1) if j % every == 0)
        assert got == want, f"want {want} got {got} for k={k}, every={every}"
