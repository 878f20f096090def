"""Synthetic recordings for the review tests: rows of a vehicle in GUIDED, signals as given."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

import autopilot as ap
from autopilot import ActuatorCommand, PitchMode, Setpoint, YawMode
from autopilot.state import I_DS, I_N, I_PSI, I_U, I_Z
from sitl.recording import Recorder

#: The controller state the rows carry (its depth reference and rpm command set per row).
REST = ap.initial_state(np.zeros(15))
RPM = 1500.0


def record_guided(
    rec: Recorder, t: float, *, depth_m: float, depth_sp_m: float, heading_deg: float = 0.0,
    heading_sp_deg: float = 0.0, stern_deg: float = 0.0,
) -> None:  # fmt: skip
    """One row at ``t``: 1.5 m/s at 1500 rpm in GUIDED, depth and heading holding setpoints.

    The stern plane (deg) is both the fin's state and its command; the rudder stays at 0.
    """
    s = np.zeros(15)
    s[I_U], s[I_Z], s[I_N] = 1.5, depth_m, RPM
    s[I_PSI], s[I_DS] = math.radians(heading_deg % 360.0), math.radians(stern_deg)
    sp = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING, depth=depth_sp_m,
                  heading=math.radians(heading_sp_deg), rpm=RPM)  # fmt: skip
    rec.record(t, state=s, command=ActuatorCommand(delta_s=s[I_DS], delta_r=0.0, n=RPM),
               setpoint=sp, ap_state=dataclasses.replace(REST, z_d=depth_sp_m, n_cmd=RPM),
               mode="GUIDED")  # fmt: skip
