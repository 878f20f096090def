"""Helpers of the ocean tests: environments from TOML text, kinematic truth, seeded runs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from autopilot.state import I_PSI, I_U, I_X, I_Y, I_Z, N_STATE
from sitl.ocean import Ocean, OceanRun, load_environment
from sitl.ocean.environment import Environment
from sitl.plant import load_params

DT_S = 0.01

#: Noise-free required sensors; tests override or add sections with ``sensors_toml``.
QUIET = {
    "depth": {"rate_hz": 10.0, "noise_sd_m": 0.0},
    "ahrs": {"rate_hz": 50.0, "attitude_sd_deg": 0.0, "rate_sd_deg_s": 0.0},
    "compass": {"rate_hz": 10.0, "noise_sd_deg": 0.0},
}
DVL = {
    "rate_hz": 5.0, "bottom_min_altitude_m": 0.5, "bottom_max_altitude_m": 30.0,
    "water_min_altitude_m": 3.0, "bottom_sd_m_s": 0.0, "water_sd_m_s": 0.0,
}  # fmt: skip
GPS = {"rate_hz": 1.0, "horizontal_sd_m": 0.0, "time_to_fix_s": 20.0, "antenna_height_m": 0.12}


def sensors_toml(**sections: dict[str, float]) -> str:
    """``[sensors.*]`` tables: the quiet required three, updated or extended by ``sections``."""
    merged = {name: dict(values) for name, values in QUIET.items()}
    for name, values in sections.items():
        merged.setdefault(name, {}).update(values)
    return "".join(
        f"[sensors.{name}]\n" + "".join(f"{k} = {v!r}\n" for k, v in values.items())
        for name, values in merged.items()
    )


QUIET_SENSORS = sensors_toml()


def environment(tmp_path: Path, text: str, name: str = "env.toml") -> Environment:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return load_environment(path)


def ocean(env: Environment, dt: float = DT_S) -> Ocean:
    return Ocean(environment=env, vehicle=load_params(), dt=dt)


def state(*, north=0.0, east=0.0, depth=10.0, heading=0.0, u=1.5) -> np.ndarray:
    s = np.zeros(N_STATE)
    s[I_X], s[I_Y], s[I_Z], s[I_PSI], s[I_U] = north, east, depth, heading, u
    return s


def glide(
    run: OceanRun, s: np.ndarray, n: int, *, rise_m_s: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Fly a level, constant-velocity truth for n steps; returns (truth, estimate) histories."""
    dt = run.ocean.dt
    psi, u = s[I_PSI], s[I_U]
    truth, est = np.empty((n, N_STATE)), np.empty((n, run.estimate.size))
    for k in range(n):
        s = s.copy()
        s[I_X] += u * math.cos(psi) * dt
        s[I_Y] += u * math.sin(psi) * dt
        s[I_Z] -= rise_m_s * dt
        run.step(s)
        truth[k], est[k] = s, run.estimate
    return truth, est
