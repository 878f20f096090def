"""Reference models: wrap-around, limits, no overshoot under the acceleration limit."""

import math

import pytest

from autopilot.angles import ssa
from autopilot.reference import ref_step

DT_S = 0.01
ANGLE_TOL_RAD = 1e-9
LIMIT_TOL = 1e-9  # relative slack on rate/acceleration limits


@pytest.mark.parametrize("a", [-10.0, -math.pi, -1.0, 0.0, 1.0, math.pi, 7.5, 100.0])
def test_ssa_range_and_equivalence(a):
    w = ssa(a)
    assert -math.pi <= w < math.pi, f"want [-pi, pi) got {w} for {a}"
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)


def test_heading_reference_turns_the_short_way():
    x, v = math.radians(350.0), 0.0
    target = math.radians(10.0)
    unwrapped = x
    for _ in range(3000):
        r = ref_step(x, v, target, omega=1.5, v_max=0.2, a_max=0.1, dt=DT_S, wrap=True)
        unwrapped += ssa(r.x - x)
        x, v = r.x, r.v
        assert v >= -1e-12, f"want a right turn only got rate {v} rad/s"
        assert -math.pi <= x < math.pi, f"want a wrapped reference got {x}"
    assert unwrapped == pytest.approx(math.radians(370.0), abs=1e-6), (
        f"want 370 deg got {math.degrees(unwrapped)} deg"
    )


@pytest.mark.parametrize(("a_max", "a_min"), [(0.5, 0.5), (0.1, 0.9), (0.9, 0.1)])
def test_step_respects_limits_and_does_not_overshoot(a_max, a_min):
    x = v = 0.0
    v_max, target = 0.3, 2.0
    peak = 0.0
    for k in range(3000):
        r = ref_step(x, v, target, omega=2.0, v_max=v_max, a_max=a_max, a_min=a_min, dt=DT_S)
        assert -a_min * (1 + LIMIT_TOL) <= r.a <= a_max * (1 + LIMIT_TOL), (
            f"want a in [-{a_min}, {a_max}] got {r.a} at t={k * DT_S:.2f}"
        )
        assert abs(r.v) <= v_max * (1 + LIMIT_TOL), f"want |v| <= {v_max} got {r.v}"
        x, v = r.x, r.v
        peak = max(peak, x)
    assert peak <= target + 1e-3, f"want no overshoot of {target} got peak {peak}"
    assert x == pytest.approx(target, abs=1e-4), f"want {target} got {x} at t=30"
