"""The plant kernel and the autopilot's control law composed in compiled code.

One implementation of each: the control law is ``autopilot.law.control_law`` (the same
function ``autopilot.step`` calls), and it inverts the model through the plant's own
``sitl.plant.kernel.affine_kernel`` evaluated with the *inversion* model's coefficient vector
(a deliberately wrong model is the same kernel with other coefficients). This module only
wires them, so that a whole control step, or a whole vehicle step (autopilot + RK4 plant
step with an ocean current), is one compiled call without Python in between:

* ``control_step``: probe rows of the inversion model + control law (the autopilot step);
* ``vehicle_step``: guard, ``control_step`` when due, the plant's RK4 step, guard;
* ``batch_step``: ``vehicle_step`` for K vehicles x n steps (``sitl.core.batch`` is its API).

Vectors use the layouts of ``autopilot.state`` (15-entry plant state) and
``autopilot.layout`` (setpoint, controller state, gains, probe rows). Every array argument
is C-contiguous float64; gains and coefficient vectors are read-only (as
``Gains.vector`` and ``VehicleModel.coeffs`` are), so these calls reuse the plant's and the
law's compiled specialisations instead of compiling new ones.

Faults are return codes, not exceptions, so that one vehicle of a batch cannot stop the
others: ``FAULT_PITCH`` (|theta| at or beyond ``PITCH_LIMIT_RAD``, before or after the step,
``AttitudeSingularityError`` in ``VehicleModel.step``) and ``FAULT_NONFINITE``
(``NonFiniteStateError``). A faulted vehicle's state is left as it was before the step.
"""

from __future__ import annotations

import math
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.inversion import thrust_probe
from autopilot.jit import jitable, kernel, prange
from autopilot.law import control_law, wants_thrust
from autopilot.layout import A_DELTA_R_CMD, A_DELTA_S_CMD, A_N_CMD, N_AP, N_PROBES
from autopilot.state import I_N, I_PSI, I_THETA, I_U, N_RIGID, N_STATE
from sitl.ocean.kernel import ocean_step
from sitl.ocean.layout import E_EVENTS, V_CONTACT_ONSET, W_CURRENT
from sitl.plant.kernel import affine_kernel, propeller_thrust, rk4_work
from sitl.plant.model import PITCH_LIMIT_RAD
from sitl.vehicle.energy import log_tick, quiet_tick

Vec: TypeAlias = npt.NDArray[np.float64]

#: Fault codes of ``vehicle_step`` and ``sitl.core.batch.VehicleBatch.fault``.
FAULT_NONE, FAULT_PITCH, FAULT_NONFINITE = 0, 1, 2
#: What each fault code means (index = code), for messages.
FAULT_TEXT = (
    "no fault",
    "pitch reached the +-80 deg guard of the zyx Euler kinematics",
    "a state entry became non-finite",
)


@kernel
def pitch_fault(theta: float) -> int:
    """The fault code of a pitch angle (rad): the checks of ``VehicleModel.step``.

    ``FAULT_NONE`` where the plant's equations hold (also the compiled telemetry's IMU test).
    """
    if not math.isfinite(theta):
        return FAULT_NONFINITE
    if not abs(theta) < PITCH_LIMIT_RAD:
        return FAULT_PITCH
    return FAULT_NONE


@kernel
def control_step(x, sp, g, st, c, dt, probes, out):  # type: ignore[no-untyped-def]
    """One autopilot step inverting the model of coefficient vector ``c``.

    Equal to ``autopilot.step`` with ``model=VehicleModel`` of those coefficients (tested):
    the same probe rows (``affine_kernel``), the same ``control_law``.

    Args:
        x: Measured 15-entry state.
        sp: Packed setpoint (``autopilot.layout``).
        g: Packed gains (read-only).
        st: Packed controller state of the previous step.
        c: Coefficient vector of the model the autopilot inverts (read-only).
        dt: Control step (s), > 0.
        probes: Scratch for the probe rows (4 x 12).
        out: Packed next controller state; its A_*_CMD entries are the command.

    Returns:
        ``FAULT_NONE``, or the fault code of x (then ``out`` is not written).
    """
    code = pitch_fault(x[I_THETA])
    if code != FAULT_NONE:
        return code
    with_thrust = wants_thrust(sp)
    n_probe = thrust_probe(x[I_N]) if with_thrust else 0.0
    affine_kernel(x, n_probe, with_thrust, c, probes)
    control_law(x, probes, sp, g, st, dt, out)
    return FAULT_NONE


Work: TypeAlias = tuple[Vec, Vec, Vec, Vec]


def new_work() -> Work:
    """Scratch for ``vehicle_step``: probe rows 4 x 12, plant and controller states, RK4."""
    return np.empty((N_PROBES, N_RIGID)), np.empty(N_STATE), np.empty(N_AP), np.empty((5, N_STATE))


@kernel
def vehicle_step(s, sp, g, st, ci, cp, vc, dt, dt_ctl, work):  # type: ignore[no-untyped-def]
    """``measured_vehicle_step`` with the autopilot measuring the true state (perfect sensors)."""
    return measured_vehicle_step(s, s, sp, g, st, ci, cp, vc, dt, dt_ctl, work)


@kernel
def measured_vehicle_step(s, x, sp, g, st, ci, cp, vc, dt, dt_ctl, work):  # type: ignore[no-untyped-def]
    """One vehicle step in place: the autopilot (when ``dt_ctl`` > 0), then one RK4 step.

    The plant is driven by the command held in ``st`` (A_*_CMD): an autopilot that runs at
    a lower rate than the physics holds its last output in between. The autopilot sees ``x``,
    what the vehicle measures (its navigation estimate, velocities through the water); the
    plant integrates the true state ``s``.

    Args:
        s: Plant state (15), advanced in place.
        x: Measured state (15) the autopilot works from (``s`` itself with perfect sensors).
        sp: Packed setpoint.
        g: Packed gains (read-only).
        st: Packed controller state, advanced in place when the autopilot runs.
        ci: Coefficients of the model the autopilot inverts (read-only).
        cp: Coefficients of the plant (read-only).
        vc: Water velocity over the step (3, NED, m/s).
        dt: Plant step (s).
        dt_ctl: Control step (s) when the autopilot runs this step, else 0.
        work: Scratch from ``new_work()``.

    Returns:
        ``FAULT_NONE``, or a fault code; on a fault ``s`` and ``st`` are unchanged.
    """
    probes, s_new, st_new, rk4 = work
    if dt_ctl > 0.0:
        code = control_step(x, sp, g, st, ci, dt_ctl, probes, st_new)
    else:
        code = pitch_fault(s[I_THETA])
        _copy(st, st_new)
    if code != FAULT_NONE:
        return code
    cmd = (st_new[A_DELTA_S_CMD], st_new[A_DELTA_R_CMD], st_new[A_N_CMD])
    code = _plant_step(s, cmd, cp, vc, dt, s_new, rk4)
    if code != FAULT_NONE:
        return code
    _copy(st_new, st)
    return FAULT_NONE


@kernel
def _plant_step(s, cmd, cp, vc, dt, s_new, rk4):  # type: ignore[no-untyped-def]
    """The RK4 step of ``s`` under ``cmd`` into ``s`` (through ``s_new``), unless it faults.

    The checks after ``VehicleModel.step``'s integration: a non-finite state, the pitch
    guard. On a fault ``s`` is unchanged.
    """
    total = rk4_work(s, cmd, cp, vc, dt, s_new, rk4)
    if not math.isfinite(total):
        return FAULT_NONFINITE
    code = pitch_fault(s_new[I_THETA])
    if code != FAULT_NONE:
        return code
    _copy(s_new, s)
    return FAULT_NONE


@kernel
def measured_vehicle_step_row(s, x, sp, g, st, ci, cp, vc, dt, dt_ctl, work, rows, i):  # type: ignore[no-untyped-def]
    """``measured_vehicle_step``, then, unless it faulted, ``put_row(rows, i, s, st)``.

    The recorded row of the step written where the step ends, without a call of its own
    (``sitl.recording.rows``: the engine records every step).
    """
    code = measured_vehicle_step(s, x, sp, g, st, ci, cp, vc, dt, dt_ctl, work)
    if code == FAULT_NONE:
        put_row(rows, i, s, st)
    return code


@kernel
def drift_step(s, cp, vc, dt, work):  # type: ignore[no-untyped-def]
    """One RK4 step of the plant alone with no command, in place: a disarmed vehicle.

    What ``VehicleModel.step(s, (0, 0, 0), dt, vc)`` gives, with its faults as codes (the
    pitch guard before and after, a non-finite state); on a fault ``s`` is unchanged.
    """
    _, s_new, _, rk4 = work
    code = pitch_fault(s[I_THETA])
    if code != FAULT_NONE:
        return code
    return _plant_step(s, (0.0, 0.0, 0.0), cp, vc, dt, s_new, rk4)


@kernel
def held_step(s, x, sp, g, st, ci, cp, vc, dt, dt_ctl, work, armed):  # type: ignore[no-untyped-def]
    """A steady step: ``measured_vehicle_step`` when ``armed``, else ``drift_step``.

    Disarmed, the controller state ``st`` is left as it is (the engine drives no command).
    """
    if armed:
        return measured_vehicle_step(s, x, sp, g, st, ci, cp, vc, dt, dt_ctl, work)
    return drift_step(s, cp, vc, dt, work)


#: ``steady_steps``'s ``ticks``: the 10 Hz period in steps (0: the block ends before a tick,
#: which the engine runs in Python), then what the call did: the ticks it ran, and the step
#: of the last one (-1: none).
T_EVERY, T_RAN, T_LAST_K = 0, 1, 2
N_TICKS = 3


@jitable
def surge_through_water(s: Any, vc: Any) -> float:
    """The surge speed through the water (m/s): u minus the current vc (NED) along the hull."""
    th, psi = s[I_THETA], s[I_PSI]
    along = math.cos(th) * (math.cos(psi) * vc[0] + math.sin(psi) * vc[1]) - math.sin(th) * vc[2]
    return float(s[I_U] - along)


@jitable
def _instant(ticks: Any, q: Any, s: Any, cp: Any, vc: Any, k: int) -> bool:
    """After the step to k: its 10 Hz instant's battery tick if it is one (``steady_steps``).

    False where the tick would do more (``quiet_tick``): left to the engine, ``q`` as it was.
    """
    every = ticks[T_EVERY]
    if every <= 0 or k % every != 0:
        return True
    if not quiet_tick(q, propeller_thrust(cp, s[I_N]), surge_through_water(s, vc)):
        return False
    log_tick(q, ticks[T_RAN], k)
    ticks[T_RAN] += 1
    ticks[T_LAST_K] = k
    return True


@kernel
def steady_steps(s, x, sp, g, st, ci, cp, vc, dt, every, k0, m, work, rows, n0, armed, ticks, q):  # type: ignore[no-untyped-def]
    """Up to ``m`` steps in place with one setpoint, from step ``k0``; steps run.

    The steps ``Engine`` would run one by one while nothing but the plant and the autopilot
    changes (``Engine._steady``): armed (``armed`` nonzero), each is ``measured_vehicle_step``
    with the vehicle measuring the true state (``x``, scratch of 15, takes the state before
    each step, as the engine's step reads it), the autopilot running on the steps k with
    k % every == 0 with dt * every; disarmed, the plant alone with no command
    (``drift_step``). For ``n0`` >= 0, row ``n0 + j`` of ``rows`` is written after step j
    (``measured_vehicle_step_row``). It stops before a step that faults, which leaves ``s``
    and ``st`` as they were before it: the engine runs that step itself and reports it.

    With ``ticks[T_EVERY]`` > 0 the block runs through the 10 Hz instants (the steps k with
    k % that == 0) whose checks would change nothing but the battery (the engine judged
    the other checks quiet for the whole block): after such a step and its row, the pack
    ``q`` draws the period's energy (``sitl.vehicle.energy.quiet_tick``, at the thrust and
    speed through the water the engine's tick reads). A tick that would do more (the pack
    empty, a failsafe threshold crossed) ends the block after its step, its tick not run:
    the engine runs it. ``ticks[T_RAN]`` and ``ticks[T_LAST_K]`` say which ticks ran here,
    and ``q``'s tick log (``sitl.vehicle.energy.log_tick``) the step and pack of each.

    Returns:
        The steps run (``m``, or fewer before a fault or after a tick left to the engine).
    """
    ticks[T_RAN], ticks[T_LAST_K] = 0, -1
    for j in range(m):
        k = k0 + j
        dt_ctl = dt * every if k % every == 0 else 0.0
        _copy(s, x)
        if held_step(s, x, sp, g, st, ci, cp, vc, dt, dt_ctl, work, armed) != FAULT_NONE:
            return j
        if n0 >= 0:
            put_row(rows, n0 + j, s, st)
        if not _instant(ticks, q, s, cp, vc, k + 1):
            return j + 1
    return m


@kernel
def steady_ocean_steps(s, sp, g, st, ci, cp, dt, every, k0, m, work, rows, n0, sea, out, armed, ticks, q):  # type: ignore[no-untyped-def]  # noqa: E501  # fmt: skip
    """``steady_steps`` in an ocean: each step the vehicle step, then ``ocean_step``.

    The arguments are ``steady_steps``'s but for ``sea`` = (ps, world, noise, est, x, vc,
    ko0): the ocean's parameters (read-only), state, noise (read-only) and estimate
    (``sitl.ocean.OceanRun``), scratch for the measurement (15) and the current (3), and the
    ocean's step index before the call; and ``out``, two int64s. The autopilot measures the
    ocean's estimate and the plant moves in its current (copied into the scratch before
    each step, as the engine reads them); after the plant step ``ocean_step`` advances the
    ocean around the true state (contact, current, sensors, navigation) and the row is
    written. A step whose ocean step asks for fresh noise or reports a contact onset ends
    the call with its row unwritten and ``out`` = (its refill mask, 1): the engine finishes
    that step (``Engine._steady``). A fault ends it before the faulting step, as
    ``steady_steps`` does, with ``out[1]`` = 0. The 10 Hz instants as in ``steady_steps``
    (``ticks``, ``q``), the speed through the water in the ocean's current after the step
    (what the engine's tick reads); a step left to the engine has its tick left too.

    Returns:
        The steps run, a step left to finish included.
    """
    ps, world, noise, est, x, vc, ko0 = sea
    out[0], out[1] = 0, 0
    ticks[T_RAN], ticks[T_LAST_K] = 0, -1
    for j in range(m):
        k = k0 + j
        dt_ctl = dt * every if k % every == 0 else 0.0
        copy_n(est, x, N_STATE)
        copy_n(world[W_CURRENT:], vc, 3)
        if held_step(s, x, sp, g, st, ci, cp, vc, dt, dt_ctl, work, armed) != FAULT_NONE:
            return j
        mask = ocean_step(ps, world, s, ko0 + j + 1, noise, est)
        if mask != 0 or int(est[E_EVENTS]) & V_CONTACT_ONSET:
            out[0], out[1] = mask, 1
            return j + 1
        if n0 >= 0:
            put_row(rows, n0 + j, s, st)
        if not _instant(ticks, q, s, cp, world[W_CURRENT : W_CURRENT + 3], k + 1):
            return j + 1
    return m


@kernel
def put_row(rows, i, s, st):  # type: ignore[no-untyped-def]
    """Row ``i`` of a recording block (``sitl.recording.rows``): the state, then ``st``."""
    n = s.shape[0]
    _copy(s, rows[i, :n])
    _copy(st, rows[i, n : n + st.shape[0]])


@kernel
def copy_n(src, dst, n):  # type: ignore[no-untyped-def]
    """dst[:n] = src[:n] as a plain loop.

    Numba's slice assignment goes through its general broadcasting path: about 1 us per
    vehicle step for these 15 and 22 floats.
    """
    for j in range(n):
        dst[j] = src[j]


@kernel
def _copy(src, dst):  # type: ignore[no-untyped-def]
    """dst[:] = src for 1-D arrays of one length (``copy_n`` of the whole length)."""
    copy_n(src, dst, src.shape[0])


#: ``new_work`` compiled, for scratch made inside compiled loops (one per thread).
_new_batch_work = kernel(new_work)


@kernel
def _run_vehicle(i, arrays, coeffs, dt, every, steps, work):  # type: ignore[no-untyped-def]
    """``steps`` vehicle steps of vehicle (row) ``i`` of a batch; see ``batch_step``."""
    S, SP, ST, VC, K_, FAULT = arrays
    G, CI, CP = coeffs
    if FAULT[i] != FAULT_NONE:
        return
    s, sp, st, vc, g, ci, cp = S[i], SP[i], ST[i], VC[i], G[i], CI[i], CP[i]
    dt_ctl = dt * every
    for _ in range(steps):
        run = dt_ctl if K_[i] % every == 0 else 0.0
        code = vehicle_step(s, sp, g, st, ci, cp, vc, dt, run, work)
        if code != FAULT_NONE:
            FAULT[i] = code
            break
        K_[i] += 1


@kernel
def batch_step(arrays, coeffs, dt, every, steps):  # type: ignore[no-untyped-def]
    """``steps`` vehicle steps of each of K vehicles (rows), skipping faulted ones.

    Args:
        arrays: (S, SP, ST, VC, K_, FAULT): plant states (K x 15), packed setpoints
            (K x N_SETPOINT), packed controller states (K x N_AP), water velocities
            (K x 3, NED m/s), steps since reset (K, int64) and fault codes (K, int64);
            S, ST, K_ and FAULT are advanced in place.
        coeffs: (G, CI, CP): packed gains (K x N_GAINS), inversion-model and plant
            coefficients (K x N_COEFFS), all read-only.
        dt: Plant step (s).
        every: The autopilot runs on the steps k with k % every == 0, with dt * every.
        steps: Steps to run (>= 0).
    """
    work = _new_batch_work()
    for i in range(arrays[0].shape[0]):
        _run_vehicle(i, arrays, coeffs, dt, every, steps, work)


@kernel(parallel=True)
def batch_step_threads(arrays, coeffs, dt, every, steps):  # type: ignore[no-untyped-def]
    """``batch_step`` with the vehicles spread over numba's threads (``numba.set_num_threads``).

    Vehicles are independent (no sum or shared scratch across them: each gets its own), so
    every vehicle's result is the same bits as ``batch_step``'s, whatever the thread count.
    """
    for i in prange(arrays[0].shape[0]):
        _run_vehicle(i, arrays, coeffs, dt, every, steps, _new_batch_work())
