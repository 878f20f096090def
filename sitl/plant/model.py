"""The REMUS 100 plant: a vehicle model built from data, pure functions of state and input.

REMUS 100 (Prestero 2001 configuration): L = 1.33 m, D = 0.191 m, W = 299 N, B = 306 N,
CG 1.96 cm below the CB, fins limited to +-13.6 deg. Body FRD with the origin at the CB;
world NED with z = depth. Equations: paper Eqs. 1-31 in Prestero's combined form
(Prestero 2001, ch. 3), plus one addition, a water surface
that reduces buoyancy as the hull emerges (``kernel.submerged_fraction``).

References:
    T. Prestero, Verification of a Six-Degree of Freedom Simulation Model for the REMUS
    AUV, MIT/WHOI, 2001. B. B. Kaya & C. Hajiyev, 6-DOF Nonlinear Dynamic Modeling and
    Control of Autonomous Underwater Vehicle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.state import I_PSI, I_THETA, I_U, I_Z
from sitl.plant import kernel as k
from sitl.plant.params import VehicleParams, load_params

Vec: TypeAlias = npt.NDArray[np.float64]

#: Beyond this pitch the zyx Euler kinematics are too close to their singularity (rad).
PITCH_LIMIT_RAD = math.radians(80.0)
#: No current (NED, m/s): the default water velocity of ``derivatives`` and ``step``. Not
#: flagged read-only: numba compiles a second specialisation for read-only arrays.
STILL_WATER: Vec = np.zeros(3)


class PlantFault(RuntimeError):  # noqa: N818 (a fault, raised as an error subclass family)
    """The plant cannot go on: the state left the domain where the model is valid."""


class AttitudeSingularityError(PlantFault):
    """Pitch reached the zyx Euler singularity guard (|theta| >= 80 deg)."""


class NonFiniteStateError(PlantFault):
    """A state entry became NaN or infinite."""


def _mass_matrix(p: VehicleParams) -> Vec:
    """Combined rigid-body + added-mass matrix (Prestero; reference file section 2)."""
    h, m = p.hydro, p.m
    xg, yg, zg = p.r_g
    return np.array(
        [
            [m - h["X_udot"], 0.0, 0.0, 0.0, m * zg, -m * yg],
            [0.0, m - h["Y_vdot"], 0.0, -m * zg, 0.0, m * xg - h["Y_rdot"]],
            [0.0, 0.0, m - h["Z_wdot"], m * yg, -m * xg - h["Z_qdot"], 0.0],
            [0.0, -m * zg, m * yg, p.Ixx - h["K_pdot"], 0.0, 0.0],
            [m * zg, 0.0, -m * xg - h["M_wdot"], 0.0, p.Iyy - h["M_qdot"], 0.0],
            [-m * yg, m * xg - h["N_vdot"], 0.0, 0.0, 0.0, p.Izz - h["N_rdot"]],
        ]
    )


def _pack(p: VehicleParams, M_inv: Vec) -> Vec:
    """Pack the parameters into the coefficient vector the compiled kernel reads."""
    c = np.zeros(k.N_COEFFS)
    h = p.hydro
    c[k.C_M], c[k.C_W], c[k.C_B] = p.m, p.W, p.B
    c[k.C_XG : k.C_ZG + 1] = p.r_g
    c[k.C_XB : k.C_ZB + 1] = p.r_b
    c[k.C_IXX], c[k.C_IYY], c[k.C_IZZ] = p.Ixx, p.Iyy, p.Izz
    names = {
        k.C_XUU: "X_uu", k.C_XWQ: "X_wq", k.C_XQQ: "X_qq", k.C_XVR: "X_vr", k.C_XRR: "X_rr",
        k.C_YVV: "Y_vv", k.C_YRR: "Y_rr", k.C_YUV: "Y_uv", k.C_YUR: "Y_ur", k.C_YWP: "Y_wp",
        k.C_YPQ: "Y_pq", k.C_YUUDR: "Y_uudr",
        k.C_ZWW: "Z_ww", k.C_ZQQ: "Z_qq", k.C_ZUW: "Z_uw", k.C_ZUQ: "Z_uq", k.C_ZVP: "Z_vp",
        k.C_ZRP: "Z_rp", k.C_ZUUDS: "Z_uuds", k.C_KPP: "K_pp",
        k.C_MWW: "M_ww", k.C_MQQ: "M_qq", k.C_MUW: "M_uw", k.C_MUQ: "M_uq", k.C_MVP: "M_vp",
        k.C_MRP: "M_rp", k.C_MUUDS: "M_uuds",
        k.C_NVV: "N_vv", k.C_NRR: "N_rr", k.C_NUV: "N_uv", k.C_NPQ: "N_pq", k.C_NWP: "N_wp",
        k.C_NUR: "N_ur", k.C_NUUDR: "N_uudr",
    }  # fmt: skip
    for index, name in names.items():
        c[index] = h[name]
    c[k.C_KT] = p.thrust_ref / p.rpm_ref**2
    c[k.C_KQ] = p.torque_ref / p.rpm_ref**2 if p.torque_enabled else 0.0
    c[k.C_RADIUS] = p.diameter / 2.0
    c[k.C_FIN_MAX], c[k.C_FIN_RATE], c[k.C_FIN_TAU] = p.fin_max, p.fin_rate_max, p.fin_time_constant
    c[k.C_RPM_MAX], c[k.C_ENGINE_TAU] = p.max_rpm, p.engine_time_constant
    c[k.C_MINV : k.C_MINV + 36] = M_inv.ravel()
    return c


@dataclass(frozen=True, eq=False)
class VehicleModel:
    """A vehicle's equations of motion: immutable, built once from its parameters.

    Attributes:
        params: The vehicle data (SI, radians).
        mass_matrix: Combined rigid-body + added-mass matrix M (6x6), nu_dot = M^-1 tau.
        M_inv: Its inverse.
        coeffs: Packed coefficient vector for the compiled kernel (read-only).
    """

    params: VehicleParams
    mass_matrix: Vec = field(init=False)
    M_inv: Vec = field(init=False)
    coeffs: Vec = field(init=False, repr=False)

    def __post_init__(self) -> None:
        M = _mass_matrix(self.params)
        M_inv: Vec = np.linalg.inv(M).astype(np.float64)
        c = _pack(self.params, M_inv)
        for a in (M, M_inv, c):
            a.setflags(write=False)
        object.__setattr__(self, "mass_matrix", M)
        object.__setattr__(self, "M_inv", M_inv)
        object.__setattr__(self, "coeffs", c)

    def derivatives(
        self, x: Sequence[float] | Vec, u: Sequence[float], current_ned: Vec | None = None
    ) -> Vec:
        """Prestero's ``xdot = remus(x, ui)``.

        Args:
            x: Rigid-body state [u, v, w, p, q, r, x_n, y_e, z_d, phi, theta, psi]: body
                velocities over ground (m/s, rad/s, FRD), NED position (m), zyx Euler angles
                (rad). Extra trailing entries (actuator states) are ignored.
            u: Applied actuators (delta_s rad, delta_r rad, n rpm), fins already saturated.
            current_ned: Water velocity (m/s, NED), or None for still water.

        Returns:
            A new 12-vector x_dot.

        Raises:
            AttitudeSingularityError: |theta| at or beyond the 80 deg guard.
        """
        xs = np.asarray(x, dtype=np.float64)
        if xs.shape[0] < k.N_RIGID:
            raise ValueError(f"state needs {k.N_RIGID} entries, got {xs.shape[0]}")
        _check_pitch(float(xs[I_THETA]))
        out = np.empty(k.N_RIGID)
        vc = STILL_WATER if current_ned is None else np.asarray(current_ned, dtype=np.float64)
        k.derivatives_kernel(xs, float(u[0]), float(u[1]), float(u[2]), self.coeffs, vc, out)
        return out

    def affine_probe(self, x: Vec, n_probe: float | None = None) -> Vec:
        """``derivatives`` at the autopilot's probe inputs, in one compiled call.

        Equal to, row by row: ``derivatives(x, (0, 0, n0))`` with n0 = x[I_N],
        ``derivatives(x, (1, 0, n0))`` and ``derivatives(x, (0, 1, n0))`` minus that row, and
        (if ``n_probe`` is given) ``derivatives(x, (0, 0, n_probe))`` minus it; the fourth row
        is zeros otherwise. The optional fast path of ``autopilot.inversion.InversionModel``.

        Args:
            x: Full state (at least 15 entries; x[I_N] is the propeller speed, rpm).
            n_probe: Probe propeller speed (rpm) for the thrust row, or None.

        Returns:
            A new 4 x 12 array: drift, stern-plane column, rudder column, thrust difference.

        Raises:
            AttitudeSingularityError: |theta| at or beyond the 80 deg guard.
        """
        xs = np.asarray(x, dtype=np.float64)
        if xs.shape[0] < k.N_STATE:
            raise ValueError(f"state needs {k.N_STATE} entries, got {xs.shape[0]}")
        _check_pitch(float(xs[I_THETA]))
        out = np.zeros((4, k.N_RIGID))
        with_thrust = n_probe is not None
        k.affine_kernel(xs, float(n_probe or 0.0), with_thrust, self.coeffs, out)
        return out

    def step(self, s: Vec, cmd: Sequence[float], dt: float, current_ned: Vec | None = None) -> Vec:
        """Advance the full 15-entry state (rigid body + actuators) by one RK4 step.

        Args:
            s: Full state (layout in ``autopilot.state``); not modified.
            cmd: Actuator commands (delta_s rad, delta_r rad, n rpm); the fins saturate at
                the vehicle's limit and slew at its rate limit, the engine lags.
            dt: Step (s).
            current_ned: Water velocity over the step (m/s, NED, 3 floats), or None for
                still water (bit-identical to a zero current).

        Returns:
            A new full state at t + dt.

        Raises:
            AttitudeSingularityError: |theta| at or beyond the guard, before or after.
            NonFiniteStateError: the step produced NaN or inf.
        """
        _check_pitch(float(s[I_THETA]))
        out = np.empty(k.N_STATE)
        vc = STILL_WATER if current_ned is None else current_ned
        total = k.rk4_kernel(
            s, float(cmd[0]), float(cmd[1]), float(cmd[2]), self.coeffs, vc, dt, out
        )
        if not math.isfinite(total):
            bad = [i for i in range(k.N_STATE) if not math.isfinite(out[i])]
            raise NonFiniteStateError(f"state entries {bad} became non-finite")
        _check_pitch(float(out[I_THETA]))
        return out

    def applied_fins(self, s: Vec) -> tuple[float, float]:
        """Fin angles (delta_s, delta_r) in rad that act on the hull for a full state."""
        fmax = self.params.fin_max
        return (
            min(fmax, max(-fmax, float(s[k.I_DS]))),
            min(fmax, max(-fmax, float(s[k.I_DR]))),
        )

    def floating_depth(self) -> float:
        """Depth of the CB (m) at which the vehicle floats at rest (buoyancy equals weight)."""
        p = self.params
        if p.W >= p.B:
            return math.inf
        lo, hi = -p.diameter / 2.0, p.diameter / 2.0
        for _ in range(60):  # bisection on the submerged fraction
            mid = 0.5 * (lo + hi)
            if p.B * k.submerged_fraction(mid, p.diameter / 2.0) < p.W:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    def initial_state(
        self, *, depth_m: float | None = None, heading_rad: float = 0.0, u_m_s: float = 0.0
    ) -> Vec:
        """A full state at rest (or moving straight ahead at u), level.

        Args:
            depth_m: CB depth (m); None floats the vehicle at the surface.
            heading_rad: Heading psi (rad, NED).
            u_m_s: Surge speed (m/s); the propeller starts at the rpm that sustains it.

        Returns:
            A new 15-entry state.
        """
        s = np.zeros(k.N_STATE)
        s[I_U] = u_m_s
        s[I_Z] = self.floating_depth() if depth_m is None else depth_m
        s[I_PSI] = heading_rad
        s[k.I_N] = self.rpm_for_speed(u_m_s)
        return s

    def propeller_thrust(self, n_rpm: float) -> float:
        """Propeller thrust (N, body x, + ahead) at a propeller speed (rpm): the kernel's law."""
        return k.propeller_thrust(self.coeffs, n_rpm)

    def rpm_for_speed(self, u_m_s: float) -> float:
        """Propeller rpm whose thrust balances axial drag at a steady surge speed (m/s)."""
        drag = -self.params.hydro["X_uu"] * u_m_s * abs(u_m_s)
        kt = self.params.thrust_ref / self.params.rpm_ref**2
        return math.copysign(math.sqrt(abs(drag) / kt), u_m_s)

    def speed_for_rpm(self, n_rpm: float) -> float:
        """Steady surge speed (m/s) that a propeller speed (rpm) sustains in straight flight."""
        kt = self.params.thrust_ref / self.params.rpm_ref**2
        return math.copysign(math.sqrt(kt * n_rpm * n_rpm / -self.params.hydro["X_uu"]), n_rpm)


def _check_pitch(theta: float) -> None:
    if not math.isfinite(theta):
        raise NonFiniteStateError(f"pitch is {theta}")
    if not abs(theta) < PITCH_LIMIT_RAD:
        raise AttitudeSingularityError(
            f"pitch {math.degrees(theta):.1f} deg reached the +-80 deg guard of the zyx Euler "
            "kinematics (singular at +-90 deg); the state is no longer trustworthy"
        )


def load_vehicle(path: str | Path | None = None) -> VehicleModel:
    """The model of a vehicle file (default: the shipped REMUS 100).

    Args:
        path: TOML vehicle file, or None.

    Returns:
        The vehicle model.

    Raises:
        VehicleFileError: the file is malformed (the message gives the key path).
    """
    return VehicleModel(load_params(path))
