"""SURFTRAK (ArduSub 4.5 mode 21): hold an altitude above the seafloor from the DVL altitude.

ArduSub's surface tracking, for a vehicle that steers its depth: the depth target is the
seafloor's depth as the vehicle sees it (its depth estimate plus the DVL altitude, low-pass
filtered at ``FLOOR_FILTER_HZ``, ArduSub's rangefinder filter for terrain following) minus
the wanted altitude, never shallower than ``SURFTRAK_DEPTH`` (ArduSub's ceiling: the mode
will not break the surface over a rising bed) nor deeper than the depth limit. The wanted
altitude is the altitude when the mode is entered, as ArduSub captures its rangefinder target;
the vertical stick moves the depth target as in ALT_HOLD and, when it is centred again, the
wanted altitude becomes the one the pilot left the vehicle at (ArduSub's rule, so the vehicle
does not bounce back). Without bottom lock the depth target holds (ArduSub keeps its terrain
offset) and tracking resumes when the DVL finds the bed again.

Differences from ArduSub, both deliberate: entering SURFTRAK without bottom lock is refused
(ArduSub enters and waits "for a rangefinder reading", which leaves a torpedo holding an
arbitrary depth); and the target is kept while the vehicle is shallower than the ceiling, the
depth target then being the ceiling.
"""

from __future__ import annotations

import math

#: Cut-off of the seafloor-depth filter (Hz): ArduSub's RANGEFINDER_WPNAV_FILT_HZ.
FLOOR_FILTER_HZ = 0.25


class SurfaceTracker:
    """The wanted altitude and the filtered seafloor depth of one SURFTRAK engagement (SI).

    Attributes:
        target_m: The wanted altitude above the seafloor (m), None when not engaged.
    """

    def __init__(self, dt: float) -> None:
        tau = 1.0 / (2.0 * math.pi * FLOOR_FILTER_HZ)
        self._alpha = dt / (tau + dt)
        self.target_m: float | None = None
        self._floor_m = math.nan
        self.has_lock = False

    @staticmethod
    def refusal(altitude_m: float | None) -> str | None:
        """Why SURFTRAK cannot be entered now (None: it can)."""
        if altitude_m is None or not math.isfinite(altitude_m):
            return "no bottom lock (no DVL altitude)"
        return None

    def engage(self, *, depth_m: float, altitude_m: float) -> None:
        """Start tracking at the present altitude (m) from the present depth estimate (m)."""
        self.target_m = altitude_m
        self._floor_m = depth_m + altitude_m
        self.has_lock = True

    def disengage(self) -> None:
        """Leave the mode: the target is forgotten (ArduSub resets it on every mode change)."""
        self.target_m, self._floor_m, self.has_lock = None, math.nan, False

    def depth_target(
        self, *, depth_m: float, altitude_m: float | None, ceiling_m: float, depth_max_m: float
    ) -> float | None:
        """The depth target (m) for this step, or None to hold the present one (no lock).

        Args:
            depth_m: The depth estimate (m, positive down).
            altitude_m: The DVL altitude (m), None or NaN without bottom lock.
            ceiling_m: SURFTRAK_DEPTH as a depth (m, positive down): never shallower.
            depth_max_m: The vehicle's depth limit (m).
        """
        if self.target_m is None:
            return None
        self.has_lock = altitude_m is not None and math.isfinite(altitude_m)
        if not self.has_lock:
            return None
        assert altitude_m is not None
        self._floor_m += self._alpha * (depth_m + altitude_m - self._floor_m)
        return min(max(self._floor_m - self.target_m, ceiling_m), depth_max_m)

    def retarget(self, depth_target_m: float) -> None:
        """The pilot has moved the depth target: want the altitude it implies (m)."""
        if self.target_m is not None and math.isfinite(self._floor_m):
            self.target_m = max(0.0, self._floor_m - depth_target_m)
