"""The ocean around the vehicle: currents, seafloor, water density, sensors and navigation.

Pure, seeded, simulated-time models (docs/ocean.md). Public contract:

* ``load_environment(path_or_name=None)`` -> ``Environment`` (None: still, bottomless water,
  perfect sensors, the default that changes nothing).
* ``Ocean(environment=..., vehicle=params, dt=...)``: bound to a vehicle and a plant step;
  ``ocean.vehicle_in_water`` are the vehicle parameters in this water (build the plant from
  them), ``ocean.is_identity`` says the ocean can be skipped.
* ``OceanRun(ocean, s0, seed=...)``: one seeded run; per plant step
  ``s = run.step(plant.step(s, cmd, dt, run.current_ned))``, then ``run.measurement`` (the
  estimate in the plant's state layout), ``run.nav()``, ``run.health``, ``run.events``.
* ``bottom_contact``, ``AbortSettings``, ``ContactAction``: the contact model and response.
* ``predicted_error``: navigation error from the sensor specification.
"""

from sitl.ocean.contact import AbortSettings, Contact, ContactAction, Hull, bottom_contact
from sitl.ocean.environment import Environment, load_environment, resolve, shipped
from sitl.ocean.fields import EnvironmentFileError
from sitl.ocean.model import Ocean
from sitl.ocean.prediction import NavErrorPrediction, predicted_error
from sitl.ocean.run import DvlMode, Events, Health, NavEstimate, OceanRun

__all__ = [
    "AbortSettings",
    "Contact",
    "ContactAction",
    "DvlMode",
    "Environment",
    "EnvironmentFileError",
    "Events",
    "Health",
    "Hull",
    "NavErrorPrediction",
    "NavEstimate",
    "Ocean",
    "OceanRun",
    "bottom_contact",
    "load_environment",
    "predicted_error",
    "resolve",
    "shipped",
]
