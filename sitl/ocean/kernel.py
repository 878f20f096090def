"""The ocean's per-step kernel: contact, current, sensors on their rates, navigation. Compiled.

One call per plant step (``ocean_step``), after the plant has advanced the true state to
t = k dt, in this fixed order:

1. ages of the held readings grow by dt;
2. the seafloor under the vehicle and the bottom-contact projection of the state (in place);
3. the current's Gauss-Markov variation steps and the water velocity at (z, t) is evaluated;
   it is held over the next plant step;
4. each fitted sensor samples if k is a multiple of its period (depth, AHRS, compass, DVL,
   GPS, USBL ping), a USBL fix in flight is delivered when due;
5. the navigation filter dead-reckons and takes the fixes (``sitl.ocean.navigation``);
6. the estimate and its health and event bits are written to ``est``: the plant's 15-entry
   layout with u, v, w through the water (what the autopilot should measure), then the
   uncertainty, current, altitude, health and events.

With perfect sensors (no ``[sensors]``) steps 4-5 are skipped and the estimate is the truth.
The kernel returns a bit mask of the noise streams to refill before the next call.
"""

from __future__ import annotations

import math

from autopilot.jit import kernel
from autopilot.state import I_DR, I_DS, I_N, I_P, I_PHI, I_PSI, I_THETA, I_U, I_X, I_Y, I_Z, N_STATE
from sitl.ocean.contact import project_on_floor
from sitl.ocean.current import P_GM_ON, current_ned, step_variation
from sitl.ocean.frames import ned_to_body, rotation
from sitl.ocean.layout import (
    AGES,
    DVL_BOTTOM,
    DVL_NONE,
    DVL_WATER,
    E_ALTITUDE,
    E_CURRENT,
    E_EVENTS,
    E_HEALTH,
    E_POS_SD,
    H_AHRS,
    H_COMPASS,
    H_DEPTH,
    H_DVL_BOTTOM,
    H_DVL_WATER,
    H_GPS,
    H_USBL,
    N_STREAMS,
    Q_AHRS_PERIOD,
    Q_COMPASS_PERIOD,
    Q_DEPTH_PERIOD,
    Q_DT,
    Q_DVL_PERIOD,
    Q_GPS_PERIOD,
    Q_GPS_SD,
    Q_HALF_LENGTH,
    Q_IS_PERFECT,
    Q_NAV_Q_BT,
    Q_NAV_Q_HDG,
    Q_NAV_Q_RPM,
    Q_NAV_Q_WT,
    Q_NAV_R_C,
    Q_OFF_CURRENT,
    Q_OFF_FLOOR,
    Q_RADIUS,
    Q_RPM_GAIN,
    Q_STALE,
    Q_USBL_PERIOD,
    R_CURRENT,
    V_CONTACT,
    V_CONTACT_ONSET,
    V_DVL_SAMPLE,
    V_GPS_FIX,
    V_USBL_FIX,
    V_USBL_PING,
    W_AHRS_AGE,
    W_ALT,
    W_ATT,
    W_CURRENT,
    W_CURSOR,
    W_DEPTH,
    W_DEPTH_AGE,
    W_DVL_AGE,
    W_DVL_MODE,
    W_FLOOR,
    W_GM,
    W_GPS_AGE,
    W_GPS_FIX,
    W_GPS_POS,
    W_HAS_WT,
    W_HDG,
    W_HDG_AGE,
    W_IN_CONTACT,
    W_NAV_P,
    W_NAV_SNAP,
    W_NAV_X,
    W_RATES,
    W_USBL_AGE,
    W_USBL_FIX,
    W_USBL_PENDING,
    W_USBL_SD,
    W_USBL_T_DUE,
    W_VBT,
    W_VWT,
    WIDTHS,
)  # fmt: skip
from sitl.ocean.navigation import nav_fix, nav_predict, nav_update, ned_velocity, systematic_var
from sitl.ocean.seafloor import seafloor_depth, seafloor_slope
from sitl.ocean.sensors.ahrs import sample_ahrs
from sitl.ocean.sensors.common import draw
from sitl.ocean.sensors.compass import sample_compass
from sitl.ocean.sensors.depth import sample_depth
from sitl.ocean.sensors.dvl import sample_dvl
from sitl.ocean.sensors.gps import sample_gps
from sitl.ocean.sensors.usbl import sample_usbl

#: Health bits of perfect sensors: everything valid, today's behaviour.
ALL_HEALTHY = H_DEPTH | H_AHRS | H_COMPASS | H_DVL_BOTTOM | H_DVL_WATER | H_GPS | H_USBL
_MAX_WIDTH = max(WIDTHS)


@kernel
def _due(ps, key, k):  # type: ignore[no-untyped-def]
    period = int(ps[key])
    return period > 0 and k % period == 0


@kernel
def _fresh(ps, world, age_key, period_key):  # type: ignore[no-untyped-def]
    """A reading is valid while younger than Q_STALE of its sensor's periods."""
    period = ps[period_key]
    return period > 0.0 and world[age_key] <= ps[Q_STALE] * period * ps[Q_DT] + 1e-9


@kernel
def _contact(ps, pf, world, s):  # type: ignore[no-untyped-def]
    floor = seafloor_depth(pf, s[I_X], s[I_Y])
    world[W_FLOOR] = floor
    events = 0
    if math.isfinite(floor):
        dn, de = seafloor_slope(pf, s[I_X], s[I_Y])
        if project_on_floor(s, floor, dn, de, ps[Q_RADIUS], ps[Q_HALF_LENGTH]) > 0.0:
            events = V_CONTACT if world[W_IN_CONTACT] != 0.0 else V_CONTACT | V_CONTACT_ONSET
            world[W_IN_CONTACT] = 1.0
        else:
            world[W_IN_CONTACT] = 0.0
    return events


@kernel
def _current(pc, world, s, k, t, noise):  # type: ignore[no-untyped-def]
    gm = world[W_GM : W_GM + 2]
    if k > 0 and pc[P_GM_ON] != 0.0:
        c = draw(world, R_CURRENT, 2)
        step_variation(pc, gm, noise[R_CURRENT, c], noise[R_CURRENT, c + 1])
    current_ned(pc, gm, s[I_Z], t, world[W_FLOOR], world[W_CURRENT : W_CURRENT + 3])


@kernel
def _sense(ps, world, s, k, t, noise):  # type: ignore[no-untyped-def]
    """Sample the sensors that are due; returns the event bits (DVL ping, GPS, USBL fix)."""
    events = 0
    if _due(ps, Q_DEPTH_PERIOD, k):
        sample_depth(ps, world, s, noise)
    if _due(ps, Q_AHRS_PERIOD, k):
        sample_ahrs(ps, world, s, noise)
    if _due(ps, Q_COMPASS_PERIOD, k):
        sample_compass(ps, world, s, noise)
    if _due(ps, Q_DVL_PERIOD, k):
        vc = world[W_CURRENT : W_CURRENT + 3]
        if sample_dvl(ps, world, s, vc, world[W_FLOOR], noise) >= 0:
            events |= V_DVL_SAMPLE
    if _due(ps, Q_GPS_PERIOD, k) and sample_gps(ps, world, s, noise):
        events |= V_GPS_FIX
    if _due(ps, Q_USBL_PERIOD, k) and sample_usbl(ps, world, s, t, noise):
        events |= V_USBL_PING
    if world[W_USBL_PENDING] != 0.0 and t >= world[W_USBL_T_DUE] - 1e-9:
        world[W_USBL_PENDING], world[W_USBL_AGE] = 0.0, 0.0
        events |= V_USBL_FIX
    return events


@kernel
def _dead_reckon(ps, world, s, k):  # type: ignore[no-untyped-def]
    """Propagate the filter with the best velocity; returns the DVL mode used."""
    phi, theta, psi = world[W_ATT], world[W_ATT + 1], world[W_HDG]
    mode = int(world[W_DVL_MODE]) if _fresh(ps, world, W_DVL_AGE, Q_DVL_PERIOD) else DVL_NONE
    if mode == DVL_BOTTOM:
        vb, q, uses_c = world[W_VBT : W_VBT + 3], ps[Q_NAV_Q_BT], False
    elif mode == DVL_WATER:
        vb, q, uses_c = world[W_VWT : W_VWT + 3], ps[Q_NAV_Q_WT], True
    else:
        vb = world[W_VBT : W_VBT + 3].copy()
        vb[0], vb[1], vb[2] = ps[Q_RPM_GAIN] * s[I_N], 0.0, 0.0
        q, uses_c = ps[Q_NAV_Q_RPM], True
    if k > 0:
        speed2 = vb[0] * vb[0] + vb[1] * vb[1] + vb[2] * vb[2]
        v_ned = ned_velocity(phi, theta, psi, vb)
        nav_predict(ps, world, v_ned, q + ps[Q_NAV_Q_HDG] * speed2, uses_c)
    return mode


@kernel
def _fixes(ps, world, events):  # type: ignore[no-untyped-def]
    """The filter's updates of this step: current, GPS, a USBL fix that has arrived.

    A USBL fix is compared with the estimate saved at its ping; corrections made between the
    ping and its arrival move that saved estimate too, so none is applied twice.
    """
    x = W_NAV_X
    if events & V_USBL_PING:  # the estimate at the ping, after this step's dead reckoning
        world[W_NAV_SNAP], world[W_NAV_SNAP + 1] = world[x], world[x + 1]
    n0, e0 = world[x], world[x + 1]
    fresh_bt = (events & V_DVL_SAMPLE) != 0 and world[W_DVL_MODE] == DVL_BOTTOM
    fresh_bt = fresh_bt and world[W_HAS_WT] != 0.0
    if fresh_bt:
        d = world[W_VBT : W_VBT + 3] - world[W_VWT : W_VWT + 3]
        cn, ce = ned_velocity(world[W_ATT], world[W_ATT + 1], world[W_HDG], d)
        nav_update(world, 2, cn - world[x + 2], ce - world[x + 3], ps[Q_NAV_R_C])
    if events & V_GPS_FIX:
        y0, y1 = world[W_GPS_POS] - world[x], world[W_GPS_POS + 1] - world[x + 1]
        nav_fix(ps, world, y0, y1, ps[Q_GPS_SD] ** 2)
    world[W_NAV_SNAP] += world[x] - n0
    world[W_NAV_SNAP + 1] += world[x + 1] - e0
    if events & V_USBL_FIX:
        y0 = world[W_USBL_FIX] - world[W_NAV_SNAP]
        y1 = world[W_USBL_FIX + 1] - world[W_NAV_SNAP + 1]
        nav_fix(ps, world, y0, y1, world[W_USBL_SD] ** 2)


@kernel
def _health(ps, world, mode):  # type: ignore[no-untyped-def]
    h = 0
    h |= H_DEPTH if _fresh(ps, world, W_DEPTH_AGE, Q_DEPTH_PERIOD) else 0
    h |= H_AHRS if _fresh(ps, world, W_AHRS_AGE, Q_AHRS_PERIOD) else 0
    h |= H_COMPASS if _fresh(ps, world, W_HDG_AGE, Q_COMPASS_PERIOD) else 0
    h |= H_DVL_BOTTOM if mode == DVL_BOTTOM else 0
    dvl_ok = _fresh(ps, world, W_DVL_AGE, Q_DVL_PERIOD)
    h |= H_DVL_WATER if dvl_ok and world[W_HAS_WT] != 0.0 and mode != DVL_NONE else 0
    gps_ok = _fresh(ps, world, W_GPS_AGE, Q_GPS_PERIOD) and world[W_GPS_FIX] != 0.0
    h |= H_GPS if gps_ok else 0
    h |= H_USBL if _fresh(ps, world, W_USBL_AGE, Q_USBL_PERIOD) else 0
    return h


@kernel
def _estimate(ps, world, s, mode, est):  # type: ignore[no-untyped-def]
    """Write the navigation estimate in the plant's state layout plus its extras.

    u, v, w are the body velocity through the water, what the autopilot's NDI inverts: the
    water track itself, the bottom track minus the estimated current, or the rpm speed.
    """
    x = W_NAV_X
    if mode == DVL_BOTTOM:
        r = rotation(world[W_ATT], world[W_ATT + 1], world[W_HDG])
        cn, ce = world[x + 2], world[x + 3]
        est[I_U] = world[W_VBT] - (r[0] * cn + r[3] * ce)  # minus R^T c
        est[I_U + 1] = world[W_VBT + 1] - (r[1] * cn + r[4] * ce)
        est[I_U + 2] = world[W_VBT + 2] - (r[2] * cn + r[5] * ce)
    elif mode == DVL_WATER:
        for i in range(3):
            est[I_U + i] = world[W_VWT + i]
    else:
        est[I_U], est[I_U + 1], est[I_U + 2] = ps[Q_RPM_GAIN] * s[I_N], 0.0, 0.0
    for i in range(3):
        est[I_P + i] = world[W_RATES + i]
    est[I_X], est[I_Y], est[I_Z] = world[x], world[x + 1], world[W_DEPTH]
    est[I_PHI], est[I_THETA], est[I_PSI] = world[W_ATT], world[W_ATT + 1], world[W_HDG]
    est[I_DS], est[I_DR], est[I_N] = s[I_DS], s[I_DR], s[I_N]  # actuator feedback is known
    extra = systematic_var(ps, world)
    est[E_POS_SD] = math.sqrt(world[W_NAV_P] + world[W_NAV_P + 5] + 2.0 * extra)
    est[E_CURRENT], est[E_CURRENT + 1] = world[x + 2], world[x + 3]
    est[E_ALTITUDE] = world[W_ALT] if mode == DVL_BOTTOM else math.nan


@kernel
def _perfect(world, s, est):  # type: ignore[no-untyped-def]
    """The truth, with the body velocity through the water (exactly s in still water)."""
    for i in range(N_STATE):
        est[i] = s[i]
    vc = world[W_CURRENT : W_CURRENT + 3]
    if vc[0] != 0.0 or vc[1] != 0.0 or vc[2] != 0.0:
        uc, vcb, wc = ned_to_body(s, vc[0], vc[1], vc[2])
        est[I_U], est[I_U + 1], est[I_U + 2] = s[I_U] - uc, s[I_U + 1] - vcb, s[I_U + 2] - wc
    est[E_POS_SD] = 0.0
    est[E_CURRENT], est[E_CURRENT + 1] = world[W_CURRENT], world[W_CURRENT + 1]
    floor = world[W_FLOOR]
    est[E_ALTITUDE] = floor - s[I_Z] if math.isfinite(floor) else math.nan
    est[E_HEALTH] = ALL_HEALTHY


@kernel
def ocean_step(ps, world, s, k, noise, est):  # type: ignore[no-untyped-def]
    """Advance the ocean to t = k dt around a true plant state (see the module docstring).

    Args:
        ps: Parameters (``layout.Q_*`` and the current and seafloor blocks), read-only.
        world: Ocean state (``layout.W_*``), advanced in place.
        s: True 15-entry plant state at t, projected onto the seafloor in place.
        k: Step index (t = k dt); 0 for the initial sample.
        noise: Noise matrix (one row per stream), read only.
        est: Output estimate (``layout.N_EST`` float64).

    Returns:
        Bit mask of the noise streams to refill before the next call.
    """
    dt = ps[Q_DT]
    t = k * dt
    if k > 0:
        for key in AGES:
            world[key] += dt
    events = _contact(ps, ps[int(ps[Q_OFF_FLOOR]) :], world, s)
    _current(ps[int(ps[Q_OFF_CURRENT]) :], world, s, k, t, noise)
    if ps[Q_IS_PERFECT] != 0.0:
        _perfect(world, s, est)
    else:
        events |= _sense(ps, world, s, k, t, noise)
        mode = _dead_reckon(ps, world, s, k)
        _fixes(ps, world, events)
        _estimate(ps, world, s, mode, est)
        est[E_HEALTH] = _health(ps, world, mode)
    est[E_EVENTS] = events
    limit = noise.shape[1] - _MAX_WIDTH
    mask = 0
    for i in range(N_STREAMS):
        if world[W_CURSOR + i] > limit:
            mask |= 1 << i
    return mask
