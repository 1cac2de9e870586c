"""Mover geometry: 4 units x 3 coils, each coil four rectangular conductor bars (the default)
or nested rectangular turns (`coil_model = "turns"`, `mover_turns`).

Mover frame: origin at the centre of the coils' bottom surface, z up. Units A (0, +Y0) and
C (0, -Y0) have their straight sides along y (they make x-thrust and lift); B (+X0, 0) and
D (-X0, 0) have them along x. Coils of a unit sit 4 tau/3 apart along the unit's thrust
axis, so their electrical angles are a - 4pi/3, a, a + 4pi/3 (Eq 1). Each coil: two
straight sides (length L, bundle width c) centred `side_spacing` apart and two end turns
joining them along the mean turn; thickness h from z = 0 up. Current positive
counter-clockwise seen from above (the paper's convention).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from .params import MotorParams

COIL_NAMES = tuple(f"{u}{j}" for u in "ABCD" for j in (1, 2, 3))
AC_COILS = tuple(range(0, 3)) + tuple(range(6, 9))   # indices of A1..A3, C1..C3


class Bars(NamedTuple):
    """Conductor bars, 4 per coil, coil-major order (bar 4j..4j+3 belong to coil j)."""

    centre: np.ndarray     # (48, 3) [m], mover frame
    half: np.ndarray       # (48, 3) half extents [m]
    direction: np.ndarray  # (48, 3) unit vector of positive current
    area: float            # conductor cross-section c*h [m^2]
    turns: int


def unit_centres(params: MotorParams) -> dict[str, tuple[float, float]]:
    return {"A": (0.0, params.Y0), "B": (params.X0, 0.0),
            "C": (0.0, -params.Y0), "D": (-params.X0, 0.0)}


@lru_cache(maxsize=16)
def mover_bars(params: MotorParams) -> Bars:
    tau, L, c, s, h = (params.tau, params.L_side, params.c_bundle, params.side_spacing,
                       params.h_coil)
    pitch = 4 * tau / 3
    centre, half, direction = [], [], []
    for unit, (ux, uy) in unit_centres(params).items():
        along_y = unit in "AC"          # straight sides along y
        for j in (1, 2, 3):
            off = (j - 2) * pitch
            if along_y:
                xc, yc = ux + off, uy
                bars = [((xc + s / 2, yc), (c / 2, L / 2), (0, 1)),    # right side, +y
                        ((xc, yc + L / 2), (s / 2, c / 2), (-1, 0)),   # far end, -x
                        ((xc - s / 2, yc), (c / 2, L / 2), (0, -1)),   # left side, -y
                        ((xc, yc - L / 2), (s / 2, c / 2), (1, 0))]    # near end, +x
            else:
                xc, yc = ux, uy + off
                bars = [((xc, yc - s / 2), (L / 2, c / 2), (1, 0)),    # near side, +x
                        ((xc + L / 2, yc), (c / 2, s / 2), (0, 1)),    # right end, +y
                        ((xc, yc + s / 2), (L / 2, c / 2), (-1, 0)),   # far side, -x
                        ((xc - L / 2, yc), (c / 2, s / 2), (0, -1))]   # left end, -y
            for (bx, by), (hx, hy), (dx, dy) in bars:
                centre.append((bx, by, h / 2))
                half.append((hx, hy, h / 2))
                direction.append((dx, dy, 0.0))
    arr = [np.array(a, dtype=float) for a in (centre, half, direction)]
    for a in arr:
        a.setflags(write=False)
    return Bars(arr[0], arr[1], arr[2], c * h, params.n_turns)


TURN_NODES = 32   # Gauss-Legendre nodes across the bundle width (tests/test_physics_coils.py)


class Segments(NamedTuple):
    """Nested rectangular turns as straight segments, coil-major (`per_coil` per coil).

    The turn at offset xi in [-c/2, c/2] across the bundle (xi > 0 outwards) is the
    rectangle of half sides s/2 + xi and L/2 + xi about the coil centre, so the turns fill
    the bundle, their corners included (the annulus between the rectangles xi = -+c/2).
    Each segment is one Gauss-Legendre node xi of one side: a line along `direction`
    (half length in `half`), spread over the thickness (half[2] = h/2), with zero extent
    across the bundle (the axis `radial`) and the node's weight `weight` [m] there.
    """

    centre: np.ndarray     # (S, 3) [m], mover frame
    half: np.ndarray       # (S, 3) half extents [m] (0 along the radial axis)
    direction: np.ndarray  # (S, 3) unit vector of positive current
    radial: np.ndarray     # (S,) 0 (x) or 1 (y): the axis across the bundle
    weight: np.ndarray     # (S,) Gauss-Legendre weight across the bundle [m]
    per_coil: int
    area: float            # bundle cross-section c*h [m^2]
    turns: int


def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes (ascending) and weights on [-1, 1]: Newton on P_n from the
    Chebyshev guess, the C flavour's expressions (numpy's leggauss agrees to a few ulps but
    solves an eigenvalue problem with LAPACK, whose kernels differ per CPU)."""
    t, wt = [0.0] * n, [0.0] * n
    for i in range(n):
        x, dp = math.cos(math.pi * (i + 0.75) / (n + 0.5)), 1.0
        for _ in range(100):
            p0, p1 = 1.0, x
            for j in range(2, n + 1):
                p0, p1 = p1, ((2 * j - 1) * x * p1 - (j - 1) * p0) / j
            if n == 1:
                p1, p0 = x, 1.0
            dp = n * (x * p1 - p0) / (x * x - 1)
            dx = p1 / dp
            x -= dx
            if abs(dx) < 1e-17:
                break
        t[n - 1 - i] = x
        wt[n - 1 - i] = 2 / ((1 - x * x) * dp * dp)
    return np.array(t), np.array(wt)


@lru_cache(maxsize=16)
def mover_turns(params: MotorParams, nodes: int = TURN_NODES) -> Segments:
    tau, L, c, s, h = (params.tau, params.L_side, params.c_bundle, params.side_spacing,
                       params.h_coil)
    pitch = 4 * tau / 3
    t, wt = gauss_legendre(nodes)
    xis, wts = (c / 2) * t, (c / 2) * wt
    centre, half, direction, radial, weight = [], [], [], [], []
    for unit, (ux, uy) in unit_centres(params).items():
        along_y = unit in "AC"
        for j in (1, 2, 3):
            off = (j - 2) * pitch
            for xi, wq in zip(xis, wts, strict=True):
                a, b = s / 2 + xi, L / 2 + xi        # half sides of this turn
                if along_y:
                    xc, yc = ux + off, uy
                    segs = [((xc + a, yc), (0, b), (0, 1), 0),     # right side, +y
                            ((xc, yc + b), (a, 0), (-1, 0), 1),    # far end, -x
                            ((xc - a, yc), (0, b), (0, -1), 0),    # left side, -y
                            ((xc, yc - b), (a, 0), (1, 0), 1)]     # near end, +x
                else:
                    xc, yc = ux, uy + off
                    segs = [((xc, yc - a), (b, 0), (1, 0), 1),     # near side, +x
                            ((xc + b, yc), (0, a), (0, 1), 0),     # right end, +y
                            ((xc, yc + a), (b, 0), (-1, 0), 1),    # far side, -x
                            ((xc - b, yc), (0, a), (0, -1), 0)]    # left end, -y
                for (sx, sy), (hx, hy), (dx, dy), ax in segs:
                    centre.append((sx, sy, h / 2))
                    half.append((hx, hy, h / 2))
                    direction.append((dx, dy, 0.0))
                    radial.append(ax)
                    weight.append(wq)
    arr = [np.array(a, dtype=float) for a in (centre, half, direction)]
    arr += [np.array(radial, dtype=int), np.array(weight, dtype=float)]
    for a in arr:
        a.setflags(write=False)
    return Segments(*arr, 4 * nodes, c * h, params.n_turns)
