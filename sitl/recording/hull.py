"""REMUS 100 hull and fin geometry for the 3D view: a Myring body of revolution (pure numpy).

The shape is Prestero's (2001, Table 2.1 and Table A.3, as re-implemented in Ariza's
``AddedMassCalculatorRemus.m``): a Myring nose of length ``a`` (truncated by ``a_offset``), a
cylinder of length ``b`` and a cubic tail cone of length ``c`` (truncated by ``c_offset``) ending
at half-angle ``theta``; the CB (the body origin) is 0.611 m aft of the nose tip; four fins of
chord 0.074 m on a post at x = -0.638 m reach 0.131 m from the axis. Stations and radii are
stored for Prestero's 1.3327 m x 0.191 m vehicle and scaled to the vehicle file's ``length`` and
``diameter``, so a different hull size in the file shows at its own size.

Body frame FRD (x forward, y starboard, z down), metres; the origin is the CB.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

Vec = npt.NDArray[np.float64]

# Prestero Table 2.1 (Myring profile), m and rad.
_L0, _D0 = 1.3327, 0.191
_A, _A_OFFSET, _B, _C, _C_OFFSET, _N, _THETA = 0.191, 0.0165, 0.654, 0.541, 0.0368, 2.0, 0.436
_X_CB_FROM_NOSE = 0.611  # Table A.3: x_b = -0.611 m relative to the nose
_X_FIN, _FIN_CHORD, _FIN_TIP_R = -0.638, 0.074, 0.131  # m: post, chord (Table A.3), tip radius
_FIN_THICKNESS = 0.008  # m, drawn thickness (the real fin is a thin NACA section)

#: Hull colours (RGB): yellow body, darker nose cap, black tail cap (propeller hub).
HULL_RGB = (250, 200, 20)
NOSE_RGB = (230, 120, 20)
TAIL_RGB = (40, 40, 40)
FIN_RGB = (175, 180, 190)


@dataclass(frozen=True, slots=True, kw_only=True)
class HullMesh:
    """A triangle mesh in the body frame (FRD, m, origin at the CB).

    Attributes:
        vertices: n x 3 vertex positions (m).
        normals: n x 3 unit outward normals.
        colors: n x 3 RGB (0-255) per vertex.
        triangles: m x 3 vertex indices, counter-clockwise seen from outside.
    """

    vertices: Vec
    normals: Vec
    colors: npt.NDArray[np.uint8]
    triangles: npt.NDArray[np.uint32]


@dataclass(frozen=True, slots=True, kw_only=True)
class Fins:
    """The four fins as boxes in the body frame (stern planes starboard, port; rudders top, bottom).

    Attributes:
        centers: 4 x 3 box centres on the fin post (m); the boxes rotate about them.
        half_sizes: 4 x 3 box half-extents (m) along body x, y, z.
    """

    centers: Vec
    half_sizes: Vec


def myring_radius(x_from_nose: Vec) -> Vec:
    """Hull radius (m) of Prestero's 1.3327 m REMUS at distances aft of the nose tip (m)."""
    x = np.asarray(x_from_nose, dtype=np.float64)
    nose_end, l_f = _A - _A_OFFSET, _A + _B - _A_OFFSET
    r_nose = 0.5 * _D0 * np.clip(1.0 - ((x + _A_OFFSET - _A) / _A) ** 2, 0.0, None) ** (1.0 / _N)
    xt = x - l_f
    tan = math.tan(_THETA)
    r_tail = (
        0.5 * _D0
        - (3.0 * _D0 / (2.0 * _C**2) - tan / _C) * xt**2
        + (_D0 / _C**3 - tan / _C**2) * xt**3
    )
    return np.where(x < nose_end, r_nose, np.where(x <= l_f, 0.5 * _D0, r_tail))


def _profile(length_m: float, diameter_m: float, stations: int) -> tuple[Vec, Vec]:
    """Body x (m, forward) and radius (m) of the scaled profile, nose first."""
    s = np.linspace(0.0, 1.0, stations)
    # More stations where the radius changes (nose and tail): cosine spacing per segment.
    x0 = _L0 * (1.0 - np.cos(np.pi * s)) / 2.0
    r = myring_radius(x0) * (diameter_m / _D0)
    x_body = (_X_CB_FROM_NOSE - x0) * (length_m / _L0)
    return x_body, r


def hull_mesh(
    length_m: float, diameter_m: float, *, stations: int = 48, sides: int = 24
) -> HullMesh:
    """The hull as a closed body of revolution about body x, scaled to the vehicle's size.

    Args:
        length_m: Overall hull length (m), from the vehicle file.
        diameter_m: Maximum hull diameter (m), from the vehicle file.
        stations: Profile stations along the axis (nose tip to tail end).
        sides: Vertices around each station.

    Returns:
        The mesh in the body frame (FRD, origin at the CB), with nose and tail caps.
    """
    x, r = _profile(length_m, diameter_m, stations)
    phi = np.linspace(0.0, 2.0 * np.pi, sides, endpoint=False)
    cy, cz = np.cos(phi), np.sin(phi)
    ring = np.stack([np.repeat(x, sides), np.outer(r, cy).ravel(), np.outer(r, cz).ravel()], axis=1)
    # Normals of a surface of revolution: (-dr/dx, cos, sin), normalised.
    slope = np.gradient(r, x)
    nrm = np.stack([np.repeat(-slope, sides), np.tile(cy, stations), np.tile(cz, stations)], axis=1)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    tips = np.array([[x[0], 0.0, 0.0], [x[-1], 0.0, 0.0]])
    vertices = np.vstack([ring, tips])
    normals = np.vstack([nrm, [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]])
    tris = _triangles(stations, sides)
    colors = np.tile(np.array(HULL_RGB, dtype=np.uint8), (len(vertices), 1))
    x_all = vertices[:, 0]
    nose_cap = x_all > x[0] - 0.06 * (x[0] - x[-1])
    colors[nose_cap] = NOSE_RGB
    colors[x_all < x[-1] + 0.03 * (x[0] - x[-1])] = TAIL_RGB
    return HullMesh(vertices=vertices, normals=normals, colors=colors, triangles=tris)


def _triangles(stations: int, sides: int) -> npt.NDArray[np.uint32]:
    """Side quads as two triangles each, plus fans closing the nose and the tail."""
    i = np.arange(stations - 1)[:, None] * sides
    j = np.arange(sides)[None, :]
    a, b = i + j, i + (j + 1) % sides
    c, d = a + sides, b + sides
    side = np.concatenate(
        [np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3)]
    )
    nose, tail = stations * sides, stations * sides + 1
    k = np.arange(sides)
    last = (stations - 1) * sides
    caps = np.concatenate(
        [
            np.stack([np.full(sides, nose), k, (k + 1) % sides], -1),
            np.stack([np.full(sides, tail), last + (k + 1) % sides, last + k], -1),
        ]
    )
    return np.concatenate([side, caps]).astype(np.uint32)


def fins(length_m: float, diameter_m: float) -> Fins:
    """Fin boxes on the post, scaled like the hull: stern planes on +-y, rudders on -+z.

    Args:
        length_m: Overall hull length (m), from the vehicle file.
        diameter_m: Maximum hull diameter (m), from the vehicle file.

    Returns:
        Box centres and half-sizes in the body frame (FRD, m).
    """
    sx, sr = length_m / _L0, diameter_m / _D0
    x_fin = _X_FIN * sx
    root = float(myring_radius(np.array([_X_CB_FROM_NOSE - _X_FIN]))[0]) * sr
    tip = _FIN_TIP_R * sr
    mid, half_span = (root + tip) / 2.0, (tip - root) / 2.0
    half_chord, half_t = _FIN_CHORD * sx / 2.0, _FIN_THICKNESS / 2.0
    centers = np.array(
        [[x_fin, mid, 0.0], [x_fin, -mid, 0.0], [x_fin, 0.0, -mid], [x_fin, 0.0, mid]]
    )
    plane, rudder = [half_chord, half_span, half_t], [half_chord, half_t, half_span]
    return Fins(centers=centers, half_sizes=np.array([plane, plane, rudder, rudder]))
