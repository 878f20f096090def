"""Index layout of the ocean's compiled per-step arrays: one definition, plain ints.

Three float64 vectors carry everything the per-step kernel (``sitl.ocean.kernel``) touches,
so one compiled call per plant step does the current, the contact check, the sensors and the
navigation filter:

* ``ps`` (parameters, read-only): sensor and navigation constants (``Q_*`` below), followed by
  the variable-length current and seafloor parameter blocks at offsets ``Q_OFF_CURRENT`` and
  ``Q_OFF_FLOOR``.
* ``world`` (the ocean's state, owned by the run): the current's variation, each sensor's own
  state (biases, Gauss-Markov errors, GPS time above water, a USBL fix in flight), the latest
  reading of every sensor with its age, the navigation filter, and the noise-stream cursors
  (``W_*``).
* ``est`` (output of each step): the navigation estimate in the 15-entry state layout of
  ``autopilot.state`` followed by its uncertainty, health bits and events (``E_*``).

Sensor periods are whole plant steps; a period of 0 means the sensor is not fitted.
"""

from __future__ import annotations

from autopilot.state import N_STATE

# ----------------------------------------------------------------------------- noise streams
#: Noise stream rows, one per model, keyed by name for the seeds (``sitl.ocean.noise``).
STREAMS = ("current", "depth", "ahrs", "compass", "dvl", "gps", "usbl")
R_CURRENT, R_DEPTH, R_AHRS, R_COMPASS, R_DVL, R_GPS, R_USBL = range(7)
#: Standard normals each model draws per sample (always, valid or not: fixed consumption).
WIDTHS = (2, 2, 9, 2, 8, 3, 4)
N_STREAMS = len(STREAMS)

# ----------------------------------------------------------------------------- parameters
Q_DT = 0
Q_IS_PERFECT = 1  # 1: no sensors modelled, the estimate is the truth
Q_OFF_CURRENT, Q_OFF_FLOOR = 2, 3
Q_RADIUS, Q_HALF_LENGTH = 4, 5
Q_STALE = 6  # a reading older than Q_STALE periods is invalid
# depth sensor
Q_DEPTH_PERIOD, Q_DEPTH_SD, Q_DEPTH_DROP, Q_RHO_RATIO, Q_RHO_G, Q_P_ATM = range(7, 13)
# AHRS
Q_AHRS_PERIOD, Q_ATT_SD, Q_RATE_SD, Q_BIAS_WALK, Q_AHRS_DROP = range(13, 18)
# compass
Q_COMPASS_PERIOD, Q_HDG_SD, Q_DEV_AMP, Q_DEV_PHASE, Q_COMPASS_DROP = range(18, 23)
# DVL
(Q_DVL_PERIOD, Q_BT_MIN, Q_BT_MAX, Q_WT_MIN, Q_DVL_MIN_DEPTH, Q_BT_SD, Q_WT_SD, Q_ALT_SD,
 Q_DVL_DROP) = range(23, 32)  # fmt: skip
# GPS
Q_GPS_PERIOD, Q_GPS_PHI, Q_GPS_Q, Q_GPS_TTFF, Q_ANTENNA, Q_GPS_DROP, Q_GPS_SD = range(32, 39)
# USBL
(Q_USBL_PERIOD, Q_TX_N, Q_TX_E, Q_TX_D, Q_USBL_SD0, Q_USBL_SD_FRAC, Q_USBL_LATENCY,
 Q_SOUND_SPEED, Q_USBL_RANGE, Q_USBL_DROP) = range(39, 49)  # fmt: skip
# navigation filter
(Q_NAV_Q_BT, Q_NAV_Q_WT, Q_NAV_Q_RPM, Q_NAV_Q_HDG, Q_NAV_SYS2, Q_NAV_Q_C, Q_NAV_R_C,
 Q_RPM_GAIN, Q_NAV_P0, Q_NAV_C0) = range(49, 59)  # fmt: skip
N_FIXED_PARAMS = 59

# ----------------------------------------------------------------------------- world state
W_GM = 0  # 2: current variation (speed m/s, direction rad)
W_CURRENT = 2  # 3: water velocity for the next plant step (NED, m/s)
W_FLOOR = 5  # seafloor depth under the vehicle (m, down)
W_IN_CONTACT = 6  # 1 while the hull rests on the floor
W_DEPTH_BIAS = 7
W_GYRO_BIAS = 8  # 3 (rad/s, body)
W_ATT_BIAS = 11  # 2: roll, pitch (rad)
W_HDG_BIAS = 13
W_DVL_SCALE = 14  # scale-factor error (fraction)
W_GPS_ERR = 15  # 2: Gauss-Markov position error (m, north/east)
W_GPS_ABOVE = 17  # time the antenna has been out of the water (s)
(W_USBL_PENDING, W_USBL_T_DUE, W_USBL_FIX, W_USBL_SD) = (18, 19, 20, 23)  # fix: 3 (NED m)
# latest readings (held between samples) and the time since the last valid one (s)
W_DEPTH, W_PRESSURE, W_DEPTH_AGE = 24, 25, 26
W_ATT, W_RATES, W_AHRS_AGE = 27, 29, 32  # att: roll, pitch; rates: p q r
W_HDG, W_HDG_AGE = 33, 34
W_DVL_MODE, W_VBT, W_VWT, W_HAS_WT, W_ALT, W_DVL_AGE = 35, 36, 39, 42, 43, 44
W_GPS_FIX, W_GPS_POS, W_GPS_AGE = 45, 46, 48
W_USBL_AGE = 49
#: The ages of the held readings: they grow by dt each step and start at +inf (no reading).
AGES = (W_DEPTH_AGE, W_AHRS_AGE, W_HDG_AGE, W_DVL_AGE, W_GPS_AGE, W_USBL_AGE)
# navigation filter: x = [north, east, current north, current east], P row-major 4x4
W_NAV_X, W_NAV_P = 50, 54
W_NAV_SNAP = 70  # 2: position estimate when the USBL last pinged
W_NAV_DIST = 72  # distance travelled since the last absolute fix (m)
W_CURSOR = 73  # N_STREAMS noise cursors
N_WORLD = W_CURSOR + N_STREAMS

#: DVL modes (W_DVL_MODE).
DVL_NONE, DVL_WATER, DVL_BOTTOM = 0, 1, 2

# ----------------------------------------------------------------------------- estimate
E_POS_SD = N_STATE  # horizontal 1-sigma position uncertainty (m, radial)
E_CURRENT = N_STATE + 1  # 2: estimated water velocity (NED, m/s)
E_ALTITUDE = N_STATE + 3  # DVL altitude (m), nan without bottom lock
E_HEALTH = N_STATE + 4  # health bits (H_*) as a float
E_EVENTS = N_STATE + 5  # event bits (V_*) of this step
N_EST = N_STATE + 6

# health bits: which sensors are valid now
H_DEPTH, H_AHRS, H_COMPASS = 1, 2, 4
H_DVL_BOTTOM, H_DVL_WATER, H_GPS, H_USBL = 8, 16, 32, 64
# event bits: what happened this step
V_CONTACT, V_CONTACT_ONSET, V_GPS_FIX, V_USBL_FIX, V_DVL_SAMPLE, V_USBL_PING = 1, 2, 4, 8, 16, 32
