"""The fixed open-loop run behind the golden trajectory (shared by the test and the regenerator)."""

import math

import numpy as np

from sitl.plant import VehicleModel

DT_S = 0.01
DURATION_S = 30.0
SAMPLE_EVERY = 50  # steps: one row each 0.5 s


def fin_schedule(t: float) -> tuple[float, float, float]:
    """Stern-plane and rudder steps at 1500 rpm (rad, rad, rpm)."""
    delta_s = (
        math.radians(5.0) if 10.0 <= t < 12.0 else (math.radians(-3.0) if 12.0 <= t < 14.0 else 0.0)
    )
    delta_r = math.radians(5.0) if 20.0 <= t < 22.0 else 0.0
    return delta_s, delta_r, 1500.0


def rollout(model: VehicleModel) -> np.ndarray:
    """Rows [t, 15 states] every 0.5 s of the open-loop run from 5 m depth at 1.5 m/s."""
    s = model.initial_state(depth_m=5.0, u_m_s=1.5)
    rows = [np.concatenate(([0.0], s))]
    for i in range(round(DURATION_S / DT_S)):
        s = model.step(s, fin_schedule(i * DT_S), DT_S)
        if (i + 1) % SAMPLE_EVERY == 0:
            rows.append(np.concatenate(([(i + 1) * DT_S], s)))
    return np.array(rows)
