"""The simulation core: a REMUS 100 you can step from Python, without MAVLink.

``Simulation`` takes the same commands the MAVLink surface accepts, in SI units (arm, modes,
depth, heading, yaw rate, pitch, speed, rpm, sticks, a mission, home), steps k * dt, and
reports what happened as events. The MAVLink vehicle (``sitl.mavlink``) wraps exactly this
object, so a headless run and a run over UDP with the same timed commands give the same
trajectory, bit for bit. ``VehicleBatch`` steps K vehicles (dispersed plants, inversion
models, gains, currents) in one compiled call, for campaigns and learning. Importing this
package loads neither pymavlink nor rerun::

    import math
    from autopilot.state import I_Z
    from sitl.core import simulation

    sim = simulation()                      # the shipped REMUS 100 and gains, at home
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500)
    sim.set_depth(10.0)
    sim.set_heading(math.radians(90))
    events = sim.step(6000)                 # 60 s of simulated time
    print(sim.t, sim.state[I_Z], [e.text for e in events if hasattr(e, "text")])
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import autopilot as ap
from sitl.core.batch import VehicleBatch
from sitl.core.engine import KeptSteps
from sitl.core.fleet import Fleet
from sitl.core.simulation import Simulation
from sitl.core.types import Recorder, SimConfig, Targets
from sitl.geo import DEFAULT_HOME, Home
from sitl.ocean import Environment, load_environment, resolve
from sitl.plant import load_vehicle
from sitl.vehicle import (
    BottomContact,
    Event,
    Fault,
    HomeMoved,
    ItemReached,
    ManualInput,
    MissionCurrent,
    Mode,
    Notice,
    Outcome,
    SetpointInput,
    Settings,
    Severity,
    TurnRequest,
)
from sitl.vehicle.battery import BatteryParams, load_battery
from sitl.vehicle.guided import GotoTarget
from sitl.vehicle.inputs import PilotAxes
from sitl.vehicle.pwm import PWM_CENTRE, PWM_HALF_RANGE


def simulation(
    vehicle: str | Path | None = None,
    gains: str | Path | None = None,
    *,
    home: Home = DEFAULT_HOME,
    dt: float = 0.01,
    recorder: Recorder | None = None,
    settings: Settings | None = None,
    inversion_vehicle: str | Path | None = None,
    environment: Environment | str | Path | None = None,
    seed: int = 0,
    initial_state: np.ndarray | None = None,
) -> Simulation:
    """A simulation from a vehicle file and a gains file (None: the shipped REMUS 100 files).

    Args:
        vehicle: Vehicle TOML file.
        gains: Autopilot gains TOML file.
        home: Home at the surface, also the NED origin.
        dt: Physics step (s).
        recorder: Where to record each step (``sitl.recording.Recorder``), or None.
        settings: Vehicle settings (cruise speed, failsafes), or the defaults.
        inversion_vehicle: The vehicle file of the model the autopilot inverts, when it is
            not the vehicle itself (a model-error study); None: the vehicle's own.
        environment: The ocean (``sitl.ocean.Environment``, an environment file, or the name
            of a shipped one such as ``coastal_survey``); None: still, bottomless water and
            perfect sensors.
        seed: Seeds everything random in the run (currents' variation, sensor noise).
        initial_state: The 15-entry plant state at t = 0 (layout ``autopilot.state``), e.g.
            under way at depth; None: floating at rest at the surface, heading home's.

    Raises:
        VehicleFileError, GainsFileError, EnvironmentFileError: a malformed file (the
            message names the key).
        ValueError: an initial state that is not 15 finite entries within the pitch guard.
    """
    model = load_vehicle(vehicle)
    believed = load_vehicle(inversion_vehicle) if inversion_vehicle is not None else model
    return Simulation(
        SimConfig(home=home, dt=dt), model=model, gains=ap.load_gains(gains),
        recorder=recorder, settings=settings, inversion_model=believed,
        battery=load_battery(vehicle), environment=_environment(environment), seed=seed,
        initial_state=initial_state,
    )  # fmt: skip


def _environment(spec: Environment | str | Path | None) -> Environment | None:
    if spec is None or isinstance(spec, Environment):
        return spec
    return load_environment(resolve(str(spec)))


__all__ = [
    "DEFAULT_HOME",
    "PWM_CENTRE",
    "PWM_HALF_RANGE",
    "BatteryParams",
    "BottomContact",
    "Event",
    "Fault",
    "Fleet",
    "GotoTarget",
    "Home",
    "HomeMoved",
    "ItemReached",
    "KeptSteps",
    "ManualInput",
    "MissionCurrent",
    "Mode",
    "Notice",
    "Outcome",
    "PilotAxes",
    "Recorder",
    "SetpointInput",
    "Settings",
    "Severity",
    "SimConfig",
    "Simulation",
    "Targets",
    "TurnRequest",
    "VehicleBatch",
    "load_battery",
    "simulation",
]
