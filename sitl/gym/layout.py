"""Observation and action layouts of the environments: one definition, plain ints.

Observation (float32): a navigation block, the same in every environment, from what the
vehicle's sensors and navigation filter give (``sitl.ocean``: the estimate, velocities through
the water), then a task block.

    ====  ==================  ================================================  =========
    idx   name                meaning                                           unit
    ====  ==================  ================================================  =========
    0-2   O_U, O_V, O_W       body velocity through the water (FRD)             m/s
    3-5   O_P, O_Q, O_R       body rates (FRD)                                  rad/s
    6     O_DEPTH             depth (down)                                      m
    7-8   O_ROLL, O_PITCH     roll, pitch                                       rad
    9-10  O_SIN_HDG, O_COS..  sine and cosine of the heading (NED)              1
    11    O_RPM               propeller speed / rpm_max                         1
    12-13 O_DS_CMD, O_DR_CMD  stern-plane and rudder commands / fin_max         1
    14    O_N_CMD             propeller command / rpm_max                       1
    15    O_ALTITUDE          DVL altitude over the seafloor (0 without lock)   m
    16    O_BOTTOM_LOCK       1 with DVL bottom lock, else 0                    1
    17    T_DEPTH_ERR         depth - depth reference                           m
    18-19 T_SIN_HDG_ERR, ..   sine and cosine of ssa(heading - reference)       1
    20    T_SPEED_ERR         surge through the water - speed reference         m/s
    ====  ==================  ================================================  =========

WaypointFollowing adds, with positions from the navigation estimate and vectors in the
heading frame (ahead, to starboard):

    ====  ==================  ================================================  =========
    21-22 W_AHEAD, W_STBD     the current waypoint from the vehicle             m
    23-24 W_PREV_AHEAD, ..    the previous waypoint (the leg's start)           m
    25    W_LEFT              waypoints left, including the current one / N     1
    ====  ==================  ================================================  =========

There the depth reference is the current waypoint's depth and the heading reference its
bearing from the vehicle.

Actions (float32, each in [-1, 1]), by the ``action`` option:

* ``"actuators"``: ``[delta_s / fin_max, delta_r / fin_max, n / rpm_max]``, the stern plane
  (+ dives), the rudder (+ turns to port, Prestero's signs) and the propeller (+ ahead):
  MANUAL mode, the autopilot bypassed.
* ``"setpoints"``: the NDI autopilot's inner loops in GUIDED mode: ``[depth, heading, speed]``
  with depth = (a0 + 1) / 2 * depth_max, heading = pi a1 (rad, NED), speed = speed_min +
  (a2 + 1) / 2 (speed_max - speed_min) (m/s through the water).
"""

from __future__ import annotations

(O_U, O_V, O_W, O_P, O_Q, O_R, O_DEPTH, O_ROLL, O_PITCH, O_SIN_HDG, O_COS_HDG, O_RPM,
 O_DS_CMD, O_DR_CMD, O_N_CMD, O_ALTITUDE, O_BOTTOM_LOCK) = range(17)  # fmt: skip
N_NAV = 17
T_DEPTH_ERR, T_SIN_HDG_ERR, T_COS_HDG_ERR, T_SPEED_ERR = range(N_NAV, N_NAV + 4)
N_TRACKING = N_NAV + 4
W_AHEAD, W_STBD, W_PREV_AHEAD, W_PREV_STBD, W_LEFT = range(N_TRACKING, N_TRACKING + 5)
N_WAYPOINT = N_TRACKING + 5

#: Action entries.
A_DEPTH_OR_DS, A_HEADING_OR_DR, A_SPEED_OR_N = 0, 1, 2
N_ACTION = 3

#: Names of every observation entry, for tables and messages.
OBS_NAMES = (
    "u", "v", "w", "p", "q", "r", "depth", "roll", "pitch", "sin_heading", "cos_heading",
    "rpm", "delta_s_cmd", "delta_r_cmd", "n_cmd", "altitude", "bottom_lock", "depth_err",
    "sin_heading_err", "cos_heading_err", "speed_err", "wp_ahead", "wp_starboard",
    "prev_ahead", "prev_starboard", "wp_left",
)  # fmt: skip

#: Bounds of each observation entry (the observation is clipped to them): generous physical
#: limits, so a diverging estimate still gives a valid observation.
OBS_BOUND = (
    10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 1000.0, 3.2, 3.2, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
    1000.0, 1.0, 1000.0, 1.0, 1.0, 10.0, 10_000.0, 10_000.0, 10_000.0, 10_000.0, 1.0,
)  # fmt: skip
#: Entries that are never negative (altitude, bottom lock, waypoints left).
OBS_NONNEGATIVE = (O_ALTITUDE, O_BOTTOM_LOCK, W_LEFT)
