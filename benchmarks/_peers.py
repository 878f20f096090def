"""Peers measured beside our figures (not benchmarks themselves).

* ``NumpyNDI``: a straightforward numpy implementation of Prestero's REMUS 100 model (the
  same combined equations, numpy arrays, ``M_inv @ tau``, rotation matrices built per call,
  RK4 on the 12 rigid-body states with first-order actuators) and an NDI depth/heading
  autopilot (f and g by three model evaluations, pitch and yaw-rate loops inverted, depth
  and heading outer loops). No numba: what one writes first, in an afternoon.
* Fossen's Python Vehicle Simulator ``remus100`` (its dynamics, Euler attitude and its own
  depth/heading autopilot), run from a copy outside this repository: set
  ``PVS_PATH`` to the fetched repository (or its ``src``); the row is skipped without it.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from sitl.plant import VehicleModel


class NumpyNDI:
    """Prestero's model + an NDI depth/heading autopilot, in plain numpy."""

    def __init__(self, model: VehicleModel, gains: Any) -> None:
        p = model.params
        self.h, self.p, self.M_inv, self.g = dict(p.hydro), p, np.array(model.M_inv), gains
        self.kt = p.thrust_ref / p.rpm_ref**2

    def derivatives(self, x: np.ndarray, ds: float, dr: float, n: float) -> np.ndarray:
        h, p = self.h, self.p
        u, v, w, pp, q, r = x[:6]
        th = x[10]
        m, W, B = p.m, p.W, p.B
        xg, yg, zg = p.r_g
        xb, yb, zb = p.r_b
        s, c = np.sin(x[9:12]), np.cos(x[9:12])
        tau = np.array([
            -(W - B) * s[1] + h["X_uu"] * u * abs(u) + (h["X_wq"] - m) * w * q
            + (h["X_qq"] + m * xg) * q * q + (h["X_vr"] + m) * v * r
            + (h["X_rr"] + m * xg) * r * r
            - m * yg * pp * q - m * zg * pp * r + self.kt * n * abs(n),
            (W - B) * c[1] * s[0] + h["Y_vv"] * v * abs(v) + h["Y_rr"] * r * abs(r)
            + h["Y_uv"] * u * v + (h["Y_wp"] + m) * w * pp + (h["Y_ur"] - m) * u * r
            - m * zg * q * r
            + (h["Y_pq"] - m * xg) * pp * q + h["Y_uudr"] * u * u * dr,
            (W - B) * c[1] * c[0] + h["Z_ww"] * w * abs(w) + h["Z_qq"] * q * abs(q)
            + h["Z_uw"] * u * w + (h["Z_uq"] + m) * u * q + (h["Z_vp"] - m) * v * pp
            + m * zg * (pp * pp + q * q)
            + (h["Z_rp"] - m * xg) * r * pp + h["Z_uuds"] * u * u * ds,
            -(yg * W - yb * B) * c[1] * c[0] - (zg * W - zb * B) * c[1] * s[0]
            + h["K_pp"] * pp * abs(pp) - (p.Izz - p.Iyy) * q * r - m * zg * w * pp + m * zg * u * r,
            -(zg * W - zb * B) * s[1] - (xg * W - xb * B) * c[1] * c[0] + h["M_ww"] * w * abs(w)
            + h["M_qq"] * q * abs(q) + (h["M_rp"] - (p.Ixx - p.Izz)) * r * pp + m * zg * v * r
            - m * zg * w * q + (h["M_uq"] - m * xg) * u * q + h["M_uw"] * u * w
            + (h["M_vp"] + m * xg) * v * pp + h["M_uuds"] * u * u * ds,
            -(xg * W - xb * B) * c[1] * s[0] - (yg * W - yb * B) * s[1] + h["N_vv"] * v * abs(v)
            + h["N_rr"] * r * abs(r) + h["N_uv"] * u * v + (h["N_pq"] - (p.Iyy - p.Ixx)) * pp * q
            + (h["N_wp"] - m * xg) * w * pp + (h["N_ur"] + m * xg) * u * r
            + h["N_uudr"] * u * u * dr,
        ])  # fmt: skip
        J1 = np.array([
            [c[2] * c[1], -s[2] * c[0] + c[2] * s[1] * s[0], s[2] * s[0] + c[2] * c[0] * s[1]],
            [s[2] * c[1], c[2] * c[0] + s[0] * s[1] * s[2], -c[2] * s[0] + s[1] * s[2] * c[0]],
            [-s[1], c[1] * s[0], c[1] * c[0]],
        ])  # fmt: skip
        J2 = np.array([[1.0, s[0] * np.tan(th), c[0] * np.tan(th)], [0.0, c[0], -s[0]],
                       [0.0, s[0] / c[1], c[0] / c[1]]])  # fmt: skip
        return np.concatenate([self.M_inv @ tau, J1 @ x[:3], J2 @ x[3:6]])

    def step(self, x: np.ndarray, act: np.ndarray, cmd: np.ndarray, dt: float) -> tuple:
        """RK4 of the rigid body with the actuators held, then first-order actuators."""
        ds, dr, n = act
        k1 = self.derivatives(x, ds, dr, n)
        k2 = self.derivatives(x + 0.5 * dt * k1, ds, dr, n)
        k3 = self.derivatives(x + 0.5 * dt * k2, ds, dr, n)
        k4 = self.derivatives(x + dt * k3, ds, dr, n)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        fmax = self.p.fin_max
        act = act + dt * (np.clip(cmd, [-fmax, -fmax, -6000.0], [fmax, fmax, 6000.0]) - act) / 0.1
        return x, act

    def autopilot(self, x: np.ndarray, act: np.ndarray, ref: tuple, dt: float) -> np.ndarray:
        """NDI: depth -> pitch reference -> pitch loop; heading -> yaw rate -> yaw-rate loop."""
        g, (z_ref, psi_ref, n_ref) = self.g, ref
        f = self.derivatives(x, 0.0, 0.0, act[2])
        g_s = self.derivatives(x, 1.0, 0.0, act[2]) - f
        g_r = self.derivatives(x, 0.0, 1.0, act[2]) - f
        V = max(np.linalg.norm(x[:3]), g.speed_min)
        k = np.clip(V / g.speed_ref, g.sched_min, 1.0)  # poles scaled with speed
        sin_ref = np.clip(k * g.depth_k1 * (x[8] - z_ref) / V, -0.5, 0.5)
        theta_ref = np.clip(np.arcsin(sin_ref), -g.pitch_max, g.pitch_max)
        e_th = x[10] - theta_ref
        acc = -k * g.pitch_k1 * f[10] - k * k * g.pitch_k2 * e_th
        ds = (acc - (f[4] + g_r[4] * act[1])) / min(g_s[4], -g.g_min)
        e_psi = (x[11] - psi_ref + math.pi) % (2 * math.pi) - math.pi
        r_ref = np.clip(-k * g.heading_k1 * e_psi, -g.yaw_rate_max, g.yaw_rate_max)
        acc_r = -k * g.yaw_rate_k1 * (x[5] - r_ref)
        dr = (acc_r - (f[5] + g_s[5] * act[0])) / min(g_r[5], -g.g_min)
        return np.array([ds, dr, n_ref])


def fossen_remus(dt: float) -> tuple[Any, Any] | str:
    """A stepping closure over Fossen's remus100 + its autopilot, or why it is unavailable."""
    root = os.environ.get("PVS_PATH")
    if not root:
        return "set PVS_PATH to a copy of cybergalactic/PythonVehicleSimulator"
    src = Path(root) / "src" if (Path(root) / "src").is_dir() else Path(root)
    if not (src / "python_vehicle_simulator").is_dir():
        return f"PVS_PATH={root}: no python_vehicle_simulator package there"
    sys.path.insert(0, str(src))
    from python_vehicle_simulator.lib.gnc import attitudeEuler
    from python_vehicle_simulator.vehicles.remus100 import remus100

    vehicle = remus100("depthHeadingAutopilot", 30.0, 50.0, 1525.0, 0.5, 170.0)
    state = {"eta": np.zeros(6), "nu": vehicle.nu.copy(), "u": vehicle.u_actual.copy()}

    def run(n: int) -> None:
        eta, nu, u_act = state["eta"], state["nu"], state["u"]
        for _ in range(n):
            u_ctl = vehicle.depthHeadingAutopilot(eta, nu, dt)
            nu, u_act = vehicle.dynamics(eta, nu, u_act, u_ctl, dt)
            eta = attitudeEuler(eta, nu, dt)
        state.update(eta=eta, nu=nu, u=u_act)

    return run, state
