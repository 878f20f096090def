"""The REMUS 100 plant: vehicle data, the 6-DOF equations of motion and their integrator.

Public contract (see docs/plant-and-autopilot.md, "Library use"):

* ``load_vehicle(path=None)`` -> ``VehicleModel`` of a vehicle file (default REMUS 100).
* ``model.derivatives(x, u)`` -> new 12-vector x_dot for x = [u, v, w, p, q, r, x_n, y_e,
  z_d, phi, theta, psi] and applied u = (delta_s rad, delta_r rad, n rpm).
* ``model.mass_matrix``: the 6x6 combined mass matrix.
* ``model.step(s, cmd, dt)``: one RK4 step of the 15-entry state (actuators included).
"""

from sitl.plant.kernel import I_DR, I_DS, I_N, N_RIGID, N_STATE
from sitl.plant.model import (
    PITCH_LIMIT_RAD,
    AttitudeSingularityError,
    NonFiniteStateError,
    PlantFault,
    VehicleModel,
    load_vehicle,
)
from sitl.plant.params import (
    VehicleFileError,
    VehicleParams,
    default_vehicle_path,
    load_params,
    read_document,
    section_table,
    section_value,
)

__all__ = [
    "I_DR",
    "I_DS",
    "I_N",
    "N_RIGID",
    "N_STATE",
    "PITCH_LIMIT_RAD",
    "AttitudeSingularityError",
    "NonFiniteStateError",
    "PlantFault",
    "VehicleFileError",
    "VehicleModel",
    "VehicleParams",
    "default_vehicle_path",
    "load_params",
    "load_vehicle",
    "read_document",
    "section_table",
    "section_value",
]
