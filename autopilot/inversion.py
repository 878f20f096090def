"""The model the dynamic inversion uses, injected through a small protocol.

The NDI law (paper Eq. 38) needs x_dot = f(x) + g(x) u. The autopilot holds no copy of the
equations of motion: it asks the injected model (the SITL passes its ``VehicleModel``) for
x_dot at probe inputs. Prestero's equations are affine in each fin angle and in the thrust
n|n| (fin forces are coefficient * u^2 * delta, thrust is k_T * n|n|, and the coupled mass
matrix M^-1 maps forces to accelerations linearly), so four evaluations give f and the input
columns exactly, including the cross-coupling through M^-1.

The probe rows (``probe_rows``, layout ``autopilot.layout`` P_*) are what the compiled control
law (``autopilot.law``) consumes. Fast path: a model that also has ``affine_probe``
(``sitl.plant.VehicleModel`` does: one compiled call evaluating the same equations at the
same probe inputs) is asked once instead of three or four times; the result is the same
(tested bit for bit).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.jit import jitable
from autopilot.layout import N_PROBES, P_DN, P_DR, P_DS, P_F
from autopilot.state import I_N, N_RIGID

Vec: TypeAlias = npt.NDArray[np.float64]

#: Propeller probe speed (rpm); large enough that g_n is well above round-off.
N_PROBE_RPM = 1000.0
#: Thrust-input change of the probe (rpm^2), inverted: g_n = (x_dot(probe) - f) * this.
PER_PROBE = 1.0 / (N_PROBE_RPM * N_PROBE_RPM)


class InversionModel(Protocol):
    """What the autopilot needs of a vehicle model (satisfied by ``sitl.plant.VehicleModel``)."""

    def derivatives(self, x: Vec, u: Sequence[float]) -> Vec:
        """Rigid-body derivatives.

        Args:
            x: State; the first 12 entries [u v w p q r x y z phi theta psi] are used
                (body FRD m/s and rad/s, NED m, zyx Euler rad).
            u: Applied (delta_s rad, delta_r rad, n rpm).

        Returns:
            The 12-vector x_dot.
        """
        ...


class FastInversionModel(InversionModel, Protocol):
    """An ``InversionModel`` that can also evaluate all the probes in one call (optional)."""

    def affine_probe(self, x: Vec, n_probe: float | None = None) -> Vec:
        """The probe evaluations ``affine_terms`` needs, in one call.

        Args:
            x: Full 15-entry state; n0 = x[I_N] is the measured propeller speed (rpm).
            n_probe: Probe propeller speed (rpm) for the thrust row, or None.

        Returns:
            4 x 12 rows: derivatives(x, (0, 0, n0)); derivatives at (1, 0, n0) and at
            (0, 1, n0) minus the first row; derivatives at (0, 0, n_probe) minus the first
            row (zeros when n_probe is None).
        """
        ...


@dataclass(slots=True)  # per-step value, never mutated; not frozen: 5x cheaper to build
class Affine:
    """x_dot = f + g_s * delta_s + g_r * delta_r (+ g_n * (n|n| - n0|n0|)) at one state.

    f is x_dot with both fins at zero and the propeller at its measured speed n0; the
    columns are the change of x_dot per rad of each fin and per rpm^2 of n|n|.

    Attributes:
        f: Drift, fins at zero, thrust as measured.
        g_s: Per rad of stern plane. g_r: Per rad of rudder.
        g_n: Per rpm^2 of n|n|, or None when not asked for (only the speed loop uses it).
    """

    f: list[float]
    g_s: list[float]
    g_r: list[float]
    g_n: list[float] | None


@jitable
def thrust_probe(n0: float) -> float:
    """Propeller speed (rpm) with N_PROBE_RPM^2 more thrust input n|n| than n0 (rpm).

    The model is affine in n|n|, so the x_dot difference at this speed, times PER_PROBE, is
    the thrust column g_n.
    """
    nn_probe = n0 * abs(n0) + N_PROBE_RPM * N_PROBE_RPM
    return math.copysign(math.sqrt(abs(nn_probe)), nn_probe)


def probe_rows(model: InversionModel, x: Vec, *, with_thrust: bool) -> Vec:
    """The model's x_dot at the probe inputs (layout ``autopilot.layout`` P_*).

    Args:
        model: The injected vehicle model (``affine_probe`` is used when it has one).
        x: Measured 15-entry state (the propeller speed x[I_N] is applied in the first row).
        with_thrust: Also evaluate the thrust row (else it is zeros).

    Returns:
        A new 4 x 12 array: drift, stern-plane column, rudder column, thrust difference.
    """
    n0 = float(x[I_N])
    n_probe = thrust_probe(n0) if with_thrust else None
    probe = getattr(model, "affine_probe", None)
    if probe is not None:
        rows: Vec = probe(x, n_probe)
        return rows
    return _generic_rows(model, x, n_probe)


def _generic_rows(model: InversionModel, x: Vec, n_probe: float | None) -> Vec:
    """``probe_rows`` by one ``derivatives`` call per probe (any ``InversionModel``)."""
    n0 = float(x[I_N])
    out = np.zeros((N_PROBES, N_RIGID))
    out[P_F] = f = model.derivatives(x, (0.0, 0.0, n0))
    out[P_DS] = model.derivatives(x, (1.0, 0.0, n0)) - f
    out[P_DR] = model.derivatives(x, (0.0, 1.0, n0)) - f
    if n_probe is not None:
        out[P_DN] = model.derivatives(x, (0.0, 0.0, n_probe)) - f
    return out


def affine_terms(model: InversionModel, x: Vec, *, with_thrust: bool = False) -> Affine:
    """Decompose the model's x_dot at state x into its drift and input columns.

    Args:
        model: The injected vehicle model (``affine_probe`` is used when it has one).
        x: Measured 15-entry state (the propeller speed x[I_N] is applied in f).
        with_thrust: Also compute the thrust column g_n (one more model evaluation).

    Returns:
        f and the input columns.
    """
    return _affine(probe_rows(model, x, with_thrust=with_thrust), with_thrust=with_thrust)


def affine_terms_generic(model: InversionModel, x: Vec, *, n_probe: float | None) -> Affine:
    """The reference path of ``affine_terms``: one ``derivatives`` call per probe.

    Args:
        model: Any ``InversionModel``.
        x: Measured 15-entry state.
        n_probe: Probe propeller speed (rpm) for the thrust column, or None for no column.

    Returns:
        f and the input columns.
    """
    return _affine(_generic_rows(model, x, n_probe), with_thrust=n_probe is not None)


def _affine(rows: Vec, *, with_thrust: bool) -> Affine:
    f, g_s, g_r, d_n = rows.tolist()
    g_n = [d * PER_PROBE for d in d_n] if with_thrust else None
    return Affine(f=f, g_s=g_s, g_r=g_r, g_n=g_n)
