"""The model the dynamic inversion uses, injected through a small protocol.

The NDI law (paper Eq. 38) needs x_dot = f(x) + g(x) u. The autopilot holds no copy of the
equations of motion: it asks the injected model (the SITL passes its ``VehicleModel``) for
x_dot at probe inputs. Prestero's equations are affine in each fin angle and in the thrust
n|n| (fin forces are coefficient * u^2 * delta, thrust is k_T * n|n|, and the coupled mass
matrix M^-1 maps forces to accelerations linearly), so four evaluations give f and the input
columns exactly, including the cross-coupling through M^-1.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, TypeAlias

import numpy as np
import numpy.typing as npt

Vec: TypeAlias = npt.NDArray[np.float64]

#: Propeller probe speed (rpm); large enough that g_n is well above round-off.
N_PROBE_RPM = 1000.0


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


@dataclass(frozen=True, slots=True)
class Affine:
    """x_dot = f + g_s * delta_s + g_r * delta_r (+ g_n * (n|n| - n0|n0|)) at one state.

    f is x_dot with both fins at zero and the propeller at its measured speed n0; the
    columns are the change of x_dot per rad of each fin and per rpm^2 of n|n|. Plain lists
    of 12 floats: the loops read single entries, several times faster than from numpy.

    Attributes:
        f: Drift, fins at zero, thrust as measured.
        g_s: Per rad of stern plane. g_r: Per rad of rudder.
        g_n: Per rpm^2 of n|n|, or None when not asked for (only the speed loop uses it).
    """

    f: list[float]
    g_s: list[float]
    g_r: list[float]
    g_n: list[float] | None


def affine_terms(model: InversionModel, x: Vec, *, with_thrust: bool = False) -> Affine:
    """Decompose the model's x_dot at state x into its drift and input columns.

    Args:
        model: The injected vehicle model.
        x: Measured 15-entry state (the propeller speed x[14] is applied in f).
        with_thrust: Also compute the thrust column g_n (one more model evaluation).

    Returns:
        f and the input columns.
    """
    n0 = float(x[14])
    f = model.derivatives(x, (0.0, 0.0, n0))
    g_s = model.derivatives(x, (1.0, 0.0, n0)) - f
    g_r = model.derivatives(x, (0.0, 1.0, n0)) - f
    g_n = None
    if with_thrust:
        # Probe at N_PROBE_RPM more thrust input than now (affine in n|n|).
        nn_probe = n0 * abs(n0) + N_PROBE_RPM * N_PROBE_RPM
        n_probe = math.copysign(math.sqrt(abs(nn_probe)), nn_probe)
        d = model.derivatives(x, (0.0, 0.0, n_probe)) - f
        g_n = (d * (1.0 / (N_PROBE_RPM * N_PROBE_RPM))).tolist()
    return Affine(f=f.tolist(), g_s=g_s.tolist(), g_r=g_r.tolist(), g_n=g_n)
