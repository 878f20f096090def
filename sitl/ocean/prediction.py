"""Navigation error from the sensor specification: the filter's noise terms and the prediction.

Dead reckoning on a straight leg of length d at speed U (t = d / U) from a GPS fix, bottom
track and compass heading psi. Per axis, with along-track x and cross-track y:

* start: the GPS error, sd_gps^2 each axis;
* white noise: each held DVL ping of period T_v adds velocity noise sd_v^2 T_v per second of
  travel, each compass sample heading noise (U sd_psi)^2 T_psi per second;
* systematic: the per-run heading error b + A sin(psi + phi_d) (``sensors.compass``) turns the
  track by a constant angle, y = d (b + A sin(psi + phi_d)); the DVL scale error s stretches it,
  x = d s.

So the expected squared radial error is::

    E[r^2] = 2 sd_gps^2 + 2 (sd_v^2 T_v + U^2 sd_psi^2 T_psi) t
             + d^2 (sd_b^2 + sd_s^2) + (d A sin(psi + phi_d))^2

and ``drms = sqrt(E[r^2])`` (2-D RMS). The filter (``sitl.ocean.navigation``) uses the same
terms, with the deviation averaged over headings (A^2 / 2), so its reported uncertainty and
this prediction agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sitl.ocean.navigation import NavSpec
from sitl.ocean.sensors import SensorSuite
from sitl.ocean.sensors.common import period_steps

#: The rpm speed error is a slowly varying bias; the filter treats it as white over this (s).
RPM_CORRELATION_S = 10.0


@dataclass(frozen=True, slots=True, kw_only=True)
class ErrorTerms:
    """The error terms of a sensor suite (SI).

    Attributes:
        q_bottom, q_water, q_rpm: Position random walk of the velocity source (m^2/s).
        q_heading: Heading-noise term (rad^2 s); times U^2 it is a position random walk.
        sys_heading: Per-run heading error variance, bias and deviation over headings (rad^2).
        sys_scale: DVL scale-factor variance (dimensionless^2).
        r_current: Variance of a DVL current measurement per axis (m^2/s^2).
        p0: Initial position variance per axis (m^2).
        q_current: Random walk of the current (m^2/s^3).
        c0: Prior current variance per axis (m^2/s^2).
    """

    q_bottom: float
    q_water: float
    q_rpm: float
    q_heading: float
    sys_heading: float
    sys_scale: float
    r_current: float
    p0: float
    q_current: float
    c0: float

    @property
    def sys2(self) -> float:
        """Variance of the distance-proportional error per unit distance squared."""
        return self.sys_heading + self.sys_scale


def error_terms(sensors: SensorSuite, nav: NavSpec, *, dt: float) -> ErrorTerms:
    """The filter's terms from the sensor specs (plant step ``dt`` s sets the held periods)."""
    c, dvl, gps = sensors.compass, sensors.dvl, sensors.gps
    t_c = period_steps(c.rate_hz, dt) * dt
    t_v = 0.0 if dvl is None else period_steps(dvl.rate_hz, dt) * dt
    return ErrorTerms(
        q_bottom=0.0 if dvl is None else dvl.bottom_sd**2 * t_v,
        q_water=0.0 if dvl is None else dvl.water_sd**2 * t_v,
        q_rpm=nav.rpm_speed_sd**2 * RPM_CORRELATION_S,
        q_heading=c.noise_sd**2 * t_c,
        sys_heading=c.bias_sd**2 + 0.5 * c.deviation**2,
        sys_scale=0.0 if dvl is None else dvl.scale_sd**2,
        r_current=0.0 if dvl is None else dvl.bottom_sd**2 + dvl.water_sd**2,
        p0=1.0 if gps is None else gps.horizontal_sd**2,
        q_current=2.0 * nav.current_sd**2 / nav.current_tau,
        c0=nav.current_sd**2,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class NavErrorPrediction:
    """Predicted dead-reckoning error at the end of a straight leg.

    Attributes:
        distance_m: Leg length (m).
        drms_m: Expected 2-D RMS position error (m).
        along_sd_m: Along-track sd (m). cross_sd_m: Cross-track sd about the mean (m).
        cross_mean_m: Deterministic cross-track error of the compass deviation (m).
    """

    distance_m: float
    drms_m: float
    along_sd_m: float
    cross_sd_m: float
    cross_mean_m: float

    @property
    def per_distance(self) -> float:
        """Drms as a fraction of the distance travelled."""
        return self.drms_m / self.distance_m


def predicted_error(
    sensors: SensorSuite,
    nav: NavSpec,
    *,
    distance_m: float,
    speed_m_s: float,
    heading_rad: float | None = None,
    start_sd_m: float | None = None,
    dt: float = 0.01,
) -> NavErrorPrediction:
    """Bottom-track dead-reckoning error after a straight leg (see the module docstring).

    Args:
        sensors: The sensor suite (needs a compass; the DVL and GPS terms are 0 if absent).
        nav: Filter tuning.
        distance_m: Leg length (m), > 0.
        speed_m_s: Speed over ground (m/s), > 0.
        heading_rad: Leg heading (rad); None averages the compass deviation over headings.
        start_sd_m: Position sd per axis at the start of the leg (m); None: the GPS's.
        dt: Plant step (s), which sets the sensors' effective periods.

    Returns:
        The prediction.
    """
    if not distance_m > 0.0 or not speed_m_s > 0.0:
        raise ValueError(f"distance and speed must be > 0, got {distance_m}, {speed_m_s}")
    e = error_terms(sensors, nav, dt=dt)
    t = distance_m / speed_m_s
    p0 = e.p0 if start_sd_m is None else start_sd_m**2
    white = p0 + (e.q_bottom + speed_m_s**2 * e.q_heading) * t
    c = sensors.compass
    if heading_rad is None:
        mean, heading_var = 0.0, e.sys_heading
    else:
        mean = distance_m * c.deviation * math.sin(heading_rad + c.deviation_phase)
        heading_var = c.bias_sd**2
    along = math.sqrt(white + distance_m**2 * e.sys_scale)
    cross = math.sqrt(white + distance_m**2 * heading_var)
    return NavErrorPrediction(
        distance_m=distance_m,
        drms_m=math.sqrt(along**2 + cross**2 + mean**2),
        along_sd_m=along,
        cross_sd_m=cross,
        cross_mean_m=mean,
    )
