"""K vehicles, each in its own ocean, in one compiled call: the batch step plus the ocean step.

``VehicleBatch`` steps autopilots and plants in still water or given currents with perfect
sensors. ``Fleet`` adds what ``Simulation`` does around that step when an environment is set
(``sitl.core.engine``): each vehicle's autopilot steers by its navigation estimate, and after
every plant step its ocean (``sitl.ocean.kernel.ocean_step``: bottom contact, the current for
the next step, the sensors due, the navigation filter) advances. Per vehicle-step it runs
exactly what ``Engine._armed_step`` and the ocean part of ``Engine._step`` run, the same compiled
functions in the same order, so K vehicles equal K armed ``Simulation`` runs in an AUTO-free
mode with the same setpoint (tested to 1e-12).

Each vehicle's ocean is an ``OceanRun`` built at its reset (its seed, its initial draws);
the fleet then holds the run's arrays as rows of its own (``world``, ``est``, the noise
blocks) and the run's attributes point at those rows, so ``fleet.runs[i].nav()`` reads the
vehicle's estimate. Noise blocks are refilled from Python between calls, before a block could
run out (the same seamless streams as ``OceanRun``: the numbers drawn do not depend on when a
block is refilled).

A vehicle stops (``stop``) at its first bottom contact (``STOP_CONTACT``) or when its true
depth is above ``z_min`` (``STOP_SHALLOW``, e.g. a broach), after that plant step; a plant
fault (``batch.fault``) stops it before the faulting step, as ``VehicleBatch`` does. Stopped
vehicles are skipped until their reset.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.gains import Gains
from autopilot.jit import kernel
from autopilot.layout import N_AP, N_PROBES
from autopilot.state import I_Z, N_RIGID, N_STATE
from sitl.core.batch import VehicleBatch
from sitl.core.compiled import FAULT_NONE, copy_n, measured_vehicle_step
from sitl.ocean import Ocean, OceanRun
from sitl.ocean.kernel import ocean_step
from sitl.ocean.layout import (
    E_ALTITUDE,
    E_EVENTS,
    N_EST,
    N_STREAMS,
    N_WORLD,
    V_CONTACT_ONSET,
    W_CURRENT,
    W_CURSOR,
    WIDTHS,
)  # fmt: skip
from sitl.plant import VehicleModel

Vec: TypeAlias = npt.NDArray[np.float64]

#: Stop codes (``Fleet.stop``).
STOP_NONE, STOP_CONTACT, STOP_SHALLOW = 0, 1, 2
#: Noise block per stream and vehicle (normals); a call runs at most ``block // 9 - 1`` steps.
FLEET_BLOCK = 1024
_MAX_WIDTH = max(WIDTHS)
_WIDTHS = np.array(WIDTHS, dtype=np.int64)

__all__ = ["FLEET_BLOCK", "STOP_CONTACT", "STOP_NONE", "STOP_SHALLOW", "Fleet", "plant_in"]


def plant_in(ocean: Ocean, model: VehicleModel) -> VehicleModel:
    """The vehicle as it floats in the ocean's water (the one rule; ``Engine`` uses it too).

    A water density other than the vehicle file's changes the plant (buoyancy, added mass,
    damping, thrust: ``sitl.ocean.water``); the model the autopilot inverts keeps the file's.

    Args:
        ocean: The ocean, built for ``model.params``.
        model: The vehicle as its parameters describe it.
    """
    if ocean.is_identity or ocean.environment.water is None:
        return model
    return VehicleModel(ocean.vehicle_in_water)


class Fleet:
    """K vehicles, each with its own plant, inversion model, ocean and seed (module docstring).

    Attributes:
        batch: The vehicles' arrays (``VehicleBatch``: state, setpoint, ap_state, steps,
            fault, ...); write setpoints there.
        est: Navigation estimates, K x ``sitl.ocean.layout.N_EST`` (the 15-entry state
            layout, then uncertainty, current, altitude, health, events); the truth (and
            altitude NaN) for a vehicle in the default ocean.
        stop: Stop codes, K (int64). z_min: Depth above which a vehicle stops (m), K.
        runs: Each vehicle's ``OceanRun`` (None in the default ocean).
    """

    def __init__(
        self, plants: Sequence[VehicleModel], *, gains: Gains, dt: float,
        block: int = FLEET_BLOCK,
    ) -> None:  # fmt: skip
        """K vehicles at rest, floating, in the default ocean; reset each before stepping.

        Args:
            plants: The vehicles (their number is K); ``reset`` replaces them.
            gains: Autopilot gains for all (``fin_max`` follows each plant).
            dt: Plant step (s).
            block: Noise block per stream (normals), at least 4 x 9.
        """
        if block < 4 * _MAX_WIDTH:
            raise ValueError(f"block: want at least {4 * _MAX_WIDTH} normals, got {block}")
        self.batch = VehicleBatch(plants, gains=gains, dt=dt)
        k = len(self.batch)
        self._block = block
        self.est = np.zeros((k, N_EST))
        self.est[:, :N_STATE] = self.batch.state
        self.est[:, E_ALTITUDE] = math.nan
        self.stop = np.zeros(k, dtype=np.int64)
        self.z_min = np.full(k, -math.inf)
        self.runs: list[OceanRun | None] = [None] * k
        self._ps = np.zeros((k, 1))
        self._ps.setflags(write=False)
        self._world = np.zeros((k, N_WORLD))
        self._noise = np.zeros((k, N_STREAMS, block))
        self._has_ocean = np.zeros(k, dtype=np.int64)

    def __len__(self) -> int:
        """K."""
        return len(self.batch)

    def reset(
        self, i: int, state: Vec, *, plant: VehicleModel, inversion: VehicleModel,
        ocean: Ocean, seed: int,
    ) -> None:  # fmt: skip
        """Restart vehicle i: a new state, plant, inversion model and ocean run (its seed).

        Args:
            i: Vehicle index.
            state: Its 15-entry true state.
            plant: Its true vehicle (in the ocean's water: ``plant_in``).
            inversion: The model its autopilot inverts.
            ocean: Its ocean (``Ocean(environment=..., vehicle=..., dt=batch.dt)``).
            seed: The run seed of its ocean (sensor noise, current variation).
        """
        self.batch.reset(i, state, plant=plant, inversion=inversion)
        self.batch.current[i] = 0.0
        self.stop[i] = STOP_NONE
        if ocean.is_identity:
            self.runs[i] = None
            self._has_ocean[i] = 0
            self.est[i] = 0.0
            self.est[i, :N_STATE] = self.batch.state[i]
            self.est[i, E_ALTITUDE] = math.nan
            return
        run = OceanRun(ocean, self.batch.state[i], seed=seed, block=self._block)
        self._adopt(i, run)

    def _adopt(self, i: int, run: OceanRun) -> None:
        """Move a fresh run's arrays into row i and point the run at the rows."""
        ps = run.ocean.ps
        if ps.size > self._ps.shape[1]:
            wider = np.zeros((len(self), ps.size))
            wider[:, : self._ps.shape[1]] = self._ps
            self._ps = wider
        else:
            self._ps = self._ps.copy()
        self._ps[i] = 0.0
        self._ps[i, : ps.size] = ps
        self._ps.setflags(write=False)  # the kernels' read-only specialisation, as ocean.ps
        self._world[i] = run.world
        self._noise[i] = run.noise.z
        self.est[i] = run.estimate
        run.world, run.noise.z, run.estimate = self._world[i], self._noise[i], self.est[i]
        self.runs[i] = run
        self._has_ocean[i] = 1

    def current_ned(self) -> Vec:
        """Each vehicle's water velocity over its next step (K x 3, NED m/s; a copy)."""
        out = self.batch.current.copy()
        wet = self._has_ocean != 0
        out[wet] = self._world[wet, W_CURRENT : W_CURRENT + 3]
        return out

    def step(self, n: int = 1) -> None:
        """Advance every running vehicle by n plant steps (one compiled call per chunk).

        Args:
            n: Plant steps (>= 0).
        """
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 0:
            raise ValueError(f"n: want an integer >= 0 steps, got {n!r}")
        chunk = self._block // _MAX_WIDTH - 1
        b = self.batch
        b._check_arrays()
        arrays = (b.state, b.setpoint, b.ap_state, b.current, b.steps, b.fault)
        sea = (self._ps, self._world, self._noise, self.est, self._has_ocean, self.stop,
               self.z_min)  # fmt: skip
        left = int(n)
        while left > 0:
            m = min(left, chunk)
            self._refill(m)
            fleet_step(arrays, b._coeffs, sea, b.dt, int(b.control_every), m)
            left -= m

    def _refill(self, steps: int) -> None:
        """Refill every stream that could run out within ``steps`` steps (seamlessly)."""
        cursors = self._world[:, W_CURSOR : W_CURSOR + N_STREAMS]
        low = cursors + steps * _WIDTHS > self._block
        for i, row in zip(*np.nonzero(low), strict=True):
            run = self.runs[int(i)]
            if run is not None:
                run.noise.refill_row(int(row), self._world[i])


@kernel
def fleet_step(arrays, coeffs, sea, dt, every, steps):  # type: ignore[no-untyped-def]
    """``steps`` steps of every vehicle that has neither a fault nor a stop code.

    Args:
        arrays: ``VehicleBatch`` arrays (S, SP, ST, VC, K_, FAULT), as ``batch_step``.
        coeffs: (G, CI, CP), as ``batch_step``.
        sea: (PS, WORLD, NOISE, EST, HAS_OCEAN, STOP, Z_MIN): per vehicle the ocean's packed
            parameters (read-only, padded), state, noise blocks and estimate, whether it has
            an ocean, its stop code and its stop depth (m).
        dt: Plant step (s).
        every: The autopilot runs on the steps k with k % every == 0, with dt * every.
        steps: Steps to run; the noise blocks must hold them (``Fleet._refill``).
    """
    S, SP, ST, VC, K_, FAULT = arrays
    G, CI, CP = coeffs
    PS, WORLD, NOISE, EST, HAS_OCEAN, STOP, Z_MIN = sea
    work = (np.empty((N_PROBES, N_RIGID)), np.empty(N_STATE), np.empty(N_AP),
            np.empty((5, N_STATE)))  # fmt: skip
    x, vc = np.empty(N_STATE), np.empty(3)
    dt_ctl = dt * every
    for i in range(S.shape[0]):
        if FAULT[i] != FAULT_NONE or STOP[i] != STOP_NONE:
            continue
        s, sp, st, g, ci, cp, est = S[i], SP[i], ST[i], G[i], CI[i], CP[i], EST[i]
        world, wet = WORLD[i], HAS_OCEAN[i] != 0
        for _ in range(steps):
            # The measurement and the current as contiguous copies: the specialisations the
            # single vehicle's step already has (and the values it sees).
            copy_n(est, x, N_STATE)
            if wet:
                copy_n(world[W_CURRENT:], vc, 3)
            else:
                copy_n(VC[i], vc, 3)
            run = dt_ctl if K_[i] % every == 0 else 0.0
            code = measured_vehicle_step(s, x, sp, g, st, ci, cp, vc, dt, run, work)
            if code != FAULT_NONE:
                FAULT[i] = code
                break
            K_[i] += 1
            if wet:
                ocean_step(PS[i], WORLD[i], s, K_[i], NOISE[i], est)
                if int(est[E_EVENTS]) & V_CONTACT_ONSET:
                    STOP[i] = STOP_CONTACT
            else:
                copy_n(s, est, N_STATE)
            if STOP[i] == STOP_NONE and s[I_Z] < Z_MIN[i]:
                STOP[i] = STOP_SHALLOW
            if STOP[i] != STOP_NONE:
                break
