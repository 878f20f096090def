"""K vehicles of one vehicle file stepped together: autopilot + plant in one compiled call.

For Monte-Carlo campaigns (thousands of headless runs) and vector environments for learning
(K vehicles, actions as fin/rpm commands or setpoints of the NDI loops, single resets).
Each vehicle has its own plant state, setpoint, controller state, ocean current, plant
coefficients and inversion-model coefficients (dispersed hydrodynamics, mass, single
coefficients: any ``VehicleModel`` of the same vehicle file), and optionally its own gains.
Per vehicle-step it runs exactly ``sitl.core.compiled.vehicle_step``: the same compiled plant
kernel and control law as one vehicle (``autopilot.step`` + ``VehicleModel.step``), so
K vehicles equal K single runs (tested to 1e-12).

Layout: one array per quantity, vehicles along axis 0 (Gymnasium's batch-first convention);
each row is the vector the single-vehicle kernels take, so no copy or second specialisation
is needed. Write the arrays in place between steps:

    ==================  ============  =====================================================
    attribute           shape         meaning
    ==================  ============  =====================================================
    ``state``           K x 15        plant state, ``autopilot.state`` I_* columns
    ``setpoint``        K x 11        packed setpoints, ``autopilot.layout`` SP_* columns
                                      (modes as codes: PITCH_DEPTH, YAW_HEADING, ...)
    ``ap_state``        K x 22        packed controller states, A_* columns
    ``current``         K x 3         water velocity, NED (m/s)
    ``steps``           K (int64)     plant steps since the vehicle's reset
    ``fault``           K (int64)     0, or ``FAULT_PITCH`` / ``FAULT_NONFINITE``
    ==================  ============  =====================================================

Modes without AUTO: pitch MANUAL (``SP_DELTA_S`` stern plane, rad) / PITCH / DEPTH; yaw
MANUAL (``SP_DELTA_R`` rudder, rad) / YAW_RATE / HEADING; speed RPM / SPEED. Manual modes
pass fin and rpm commands through (clamped), which is how an agent acts on the actuators.

A vehicle that faults (the pitch guard or a non-finite state, as ``VehicleModel.step``
raises them) keeps its last good state, gets its code in ``fault`` and is skipped until
``reset``; the others go on. Example::

    batch = VehicleBatch([model] * 256, gains=load_gains(), dt=0.01)
    batch.setpoint[:] = pack_setpoint(Setpoint(pitch_mode=PitchMode.DEPTH, depth=10.0))
    batch.step(1000)                      # 10 s for all 256, one compiled call
    done = batch.fault != 0
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.gains import Gains
from autopilot.law import initial_state_into
from autopilot.layout import (
    A_DELTA_R_CMD,
    A_DELTA_S_CMD,
    A_N_CMD,
    G_FIN_MAX,
    N_AP,
    N_SETPOINT,
    pack_setpoint,
)  # fmt: skip
from autopilot.state import N_STATE
from autopilot.types import Setpoint
from sitl.core.compiled import FAULT_NONE, FAULT_TEXT, batch_step, batch_step_threads
from sitl.plant.kernel import C_FIN_MAX
from sitl.plant.model import VehicleModel

Vec: TypeAlias = npt.NDArray[np.float64]
Index: TypeAlias = int | slice | Sequence[int] | npt.NDArray[np.integer]

__all__ = ["VehicleBatch"]


def _is_count(n: object) -> bool:
    return isinstance(n, int | np.integer) and not isinstance(n, bool)


def _frozen(a: Vec) -> Vec:
    """A read-only view of a (writable) array: what the compiled kernels are specialised for."""
    v = a.view()
    v.setflags(write=False)
    return v


class VehicleBatch:
    """K vehicles (same vehicle file), each with its own state, setpoint and model factors.

    Attributes:
        state, setpoint, ap_state, current, steps, fault: The per-vehicle arrays (table in
            the module docstring); write them in place between steps.
        dt: Plant step (s). control_every: The autopilot runs every this many plant steps,
            with a control step of ``dt * control_every`` (as the SITL's divisor).
    """

    def __init__(
        self, plants: Sequence[VehicleModel], *, gains: Gains | Sequence[Gains], dt: float,
        inversions: Sequence[VehicleModel] | None = None, control_every: int = 1,
        threads: bool = False,
    ) -> None:  # fmt: skip
        """Build the batch; every vehicle starts floating at rest, autopilot in MANUAL.

        Args:
            plants: The true vehicle of each of the K vehicles.
            gains: Autopilot gains for all, or one per vehicle; ``fin_max`` is set to each
                plant's fin limit (as the SITL does).
            dt: Plant step (s), > 0.
            inversions: The model each autopilot inverts; None for its own plant (a
                perfect model). A dispersed plant with the nominal inversion model is the
                usual robustness study.
            control_every: Plant steps per autopilot step (>= 1).
            threads: Spread the vehicles over numba's threads (all cores, or
                ``numba.set_num_threads(n)``); every vehicle's result is the same bits as
                on one thread. The threaded kernel compiles on its first use (once per
                install, about as long again as the single-threaded one).

        Raises:
            ValueError: no vehicles, mismatched lengths, bad dt or control_every.
        """
        k = len(plants)
        inv = plants if inversions is None else inversions
        gl = [gains] * k if isinstance(gains, Gains) else list(gains)
        if k == 0 or len(inv) != k or len(gl) != k:
            raise ValueError(
                f"want K >= 1 plants and as many inversion models and gains, got "
                f"{k}, {len(inv)}, {len(gl)}"
            )
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt: want a finite step > 0 s, got {dt}")
        if (
            isinstance(control_every, bool)
            or not isinstance(control_every, int)
            or control_every < 1
        ):
            raise ValueError(f"control_every: want an integer >= 1, got {control_every!r}")
        self.dt, self.control_every = float(dt), control_every
        self._kernel = batch_step_threads if threads else batch_step
        self._cp = np.array([p.coeffs for p in plants])
        self._ci = np.array([m.coeffs for m in inv])
        self._g = np.array([g.vector for g in gl])
        self._g[:, G_FIN_MAX] = self._cp[:, C_FIN_MAX]
        self._coeffs = (_frozen(self._g), _frozen(self._ci), _frozen(self._cp))
        self.state = np.array([p.initial_state() for p in plants])
        self.setpoint = np.zeros((k, N_SETPOINT))  # MANUAL, RPM, zero commands
        self.ap_state = np.empty((k, N_AP))
        self.current = np.zeros((k, 3))
        self.steps = np.zeros(k, dtype=np.int64)
        self.fault = np.zeros(k, dtype=np.int64)
        for i in range(k):
            initial_state_into(self.state[i], self.ap_state[i])

    def __len__(self) -> int:
        """K, the number of vehicles."""
        return int(self.state.shape[0])

    def step(self, n: int = 1) -> None:
        """Advance every vehicle that has no fault by n plant steps, in one compiled call.

        Args:
            n: Plant steps (>= 0).

        Raises:
            ValueError: n is not a non-negative integer, or an array lost its shape or type.
        """
        if not _is_count(n) or n < 0:
            raise ValueError(f"n: want an integer >= 0 steps, got {n!r}")
        self._check_arrays()
        arrays = (self.state, self.setpoint, self.ap_state, self.current, self.steps, self.fault)
        self._kernel(arrays, self._coeffs, self.dt, int(self.control_every), int(n))

    def reset(
        self, index: Index, state: Vec | None = None, *, plant: VehicleModel | None = None,
        inversion: VehicleModel | None = None, gains: Gains | None = None,
    ) -> None:  # fmt: skip
        """Restart some vehicles: new state (and model factors), bumpless autopilot, no fault.

        Args:
            index: Vehicle(s) to reset (int, slice, indices or boolean mask).
            state: 15-entry plant state (or one per selected vehicle); None keeps the
                current state (e.g. after writing ``batch.state`` yourself).
            plant: New true vehicle for these vehicles (e.g. a new dispersion), or None.
            inversion: New model for their autopilots, or None.
            gains: New gains for them, or None (``fin_max`` follows the plant).

        Raises:
            ValueError: a state of the wrong shape or with non-finite entries.
        """
        if plant is not None:
            self._cp[index] = plant.coeffs
        if inversion is not None:
            self._ci[index] = inversion.coeffs
        if gains is not None:
            self._g[index] = gains.vector
        self._g[index, G_FIN_MAX] = self._cp[index, C_FIN_MAX]
        if state is not None:
            s = np.asarray(state, dtype=np.float64)
            if s.shape[-1] != N_STATE or not np.all(np.isfinite(s)):
                raise ValueError(f"state: want finite {N_STATE}-entry states, got {s!r}")
            self.state[index] = s
        for i in np.arange(len(self))[index].reshape(-1):
            initial_state_into(self.state[i], self.ap_state[i])
        self.steps[index] = 0
        self.fault[index] = FAULT_NONE

    def set_setpoint(self, index: Index, sp: Setpoint) -> None:
        """Write one ``Setpoint`` (modes and values) into the selected vehicles' rows."""
        self.setpoint[index] = pack_setpoint(sp)

    @property
    def command(self) -> Vec:
        """The actuator commands now acting, K x 3: (delta_s rad, delta_r rad, n rpm); a copy."""
        return self.ap_state[:, [A_DELTA_S_CMD, A_DELTA_R_CMD, A_N_CMD]]

    @property
    def time(self) -> Vec:
        """Simulated time since each vehicle's reset (s), steps * dt."""
        t: Vec = self.steps.astype(np.float64) * self.dt
        return t

    def fault_messages(self) -> dict[int, str]:
        """Vehicle index -> what went wrong, for the vehicles that have a fault."""
        return {int(i): FAULT_TEXT[int(self.fault[i])] for i in np.flatnonzero(self.fault)}

    def _check_arrays(self) -> None:
        """Reject arrays replaced with another shape or type (out of bounds, or recompiled)."""
        k = len(self)
        want = {"state": (k, N_STATE), "setpoint": (k, N_SETPOINT), "ap_state": (k, N_AP),
                "current": (k, 3)}  # fmt: skip
        for name, shape in want.items():
            a = getattr(self, name)
            if not (isinstance(a, np.ndarray) and a.shape == shape and a.dtype == np.float64
                    and a.flags.c_contiguous and a.flags.writeable):  # fmt: skip
                raise ValueError(f"{name}: want a writable C-contiguous float64 array {shape}")
        for name in ("steps", "fault"):
            a = getattr(self, name)
            if not (isinstance(a, np.ndarray) and a.shape == (k,) and a.dtype == np.int64):
                raise ValueError(f"{name}: want an int64 array of shape ({k},)")
