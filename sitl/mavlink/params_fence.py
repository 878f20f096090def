"""The geofence's parameters, ArduPilot's names: FENCE_ENABLE, _TYPE, _ACTION, _ALT_MAX, ...

Each sets a field of ``Settings.fence`` (``sitl.vehicle.fence.FenceSettings``); ranges and
defaults are AC_Fence's, but FENCE_ACTION's: ArduSub only reports a breach whatever it says,
so here 0 (report) is the default and 1 surfaces.
"""

from __future__ import annotations

from sitl.core import Simulation
from sitl.mavlink.param_hooks import Hook, setting
from sitl.mavlink.parameters import INT8, REAL32, Param
from sitl.vehicle.fence import ALL_FENCES, FenceAction


def fence_params(sim: Simulation) -> list[Param]:
    """The FENCE_* parameters of one vehicle."""
    fs = sim.settings.fence

    def to(name: str) -> Hook:
        return setting(sim, ("fence", name), float)

    return [
        Param(name="FENCE_ENABLE", ptype=INT8, default=float(fs.enabled), lo=0, hi=1,
              doc="geofence on (1) or off (0); MAV_CMD_DO_FENCE_ENABLE switches fences "
              "without changing it", apply=setting(sim, ("fence", "enabled"), bool)),
        Param(name="FENCE_TYPE", ptype=INT8, default=fs.types, lo=0, hi=ALL_FENCES,
              doc="fences: 1 max altitude, 2 circle about home, 4 uploaded polygons and "
              "circles, 8 min altitude (the deepest)", apply=setting(sim, ("fence", "types"), int)),
        Param(name="FENCE_ACTION", ptype=INT8, default=int(fs.action), lo=0, hi=1,
              doc="on a breach: 0 report only (all ArduSub does), 1 SURFACE",
              apply=setting(sim, ("fence", "action"), lambda v: FenceAction(int(v)))),
        Param(name="FENCE_ALT_MAX", ptype=REAL32, default=fs.alt_max_m, lo=0.0, hi=1000.0,
              unit="m", doc="ceiling, up from the surface", apply=to("alt_max_m")),
        Param(name="FENCE_ALT_MIN", ptype=REAL32, default=fs.alt_min_m, lo=-100.0, hi=100.0,
              unit="m", doc="floor, up from the surface (-10: 10 m deep)",
              apply=to("alt_min_m")),
        Param(name="FENCE_RADIUS", ptype=REAL32, default=fs.radius_m, lo=30.0, hi=10000.0,
              unit="m", doc="circle fence about home", apply=to("radius_m")),
        Param(name="FENCE_MARGIN", ptype=REAL32, default=fs.margin_m, lo=1.0, hi=10.0,
              unit="m", doc="the floor arms once the vehicle is this far above it",
              apply=to("margin_m")),
    ]  # fmt: skip
