"""The stator field of the 2D Halbach array: the first harmonic (the paper's model, the
default) or the harmonic model fitted to magpylib (`field_model = "halbach"`).

Origin at the top-surface centre of an N magnet, k = pi/tau. First harmonic:
    Bx = B0 e^{-kz} sin kx,  By = B0 e^{-kz} sin ky,  Bz = B0 e^{-kz} (cos kx + cos ky).
Halbach: the modes of maglev.halbach_modes (tools/fit_halbach.py), each term
a_mn cos(mkx) cos(nky) e^{-k_mn z} of Bz with its Bx, By, k_mn = k sqrt(m^2 + n^2), the
fundamental scaled to the same B0 (so that K(0) = K_f0 for the fundamental) and the others
in magpylib's proportion to it. Both are written as B(r) = Re sum_m b_m exp(w_m . r) with
complex plane waves w = (i a k, i b k, -k_ab), b = A (-i a k / k_ab, -i b k / k_ab, 1)
(w . b = 0 and w x b = 0: divergence- and curl-free); that form makes every integral of B
over a box (at any pose) a product of 1D exponential integrals.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .params import MotorParams


def halbach_waves(order: int) -> tuple[tuple[int, int, float], ...]:
    """(a, b, amplitude) of every plane wave of the Halbach table up to `order`, relative to
    the fundamental: a term cos(mkx) cos(nky) is two waves (m, +-n) of half its amplitude
    (one wave if m or n is 0). The first two are the fundamental's (1, 0) and (0, 1)."""
    from .halbach_modes import MODES

    out = []
    for m, n, r in MODES:
        if m * m + n * n > order * order:
            continue
        for a, b in ((n, m), (m, n)) if m != n else ((m, n),):
            if a and b:
                out += [(a, b, r / 2), (a, -b, r / 2)]
            else:
                out.append((a, b, r))
    return tuple(out)


@lru_cache(maxsize=16)
def _waves(params: MotorParams) -> tuple[np.ndarray, np.ndarray]:
    k, B0 = params.k, params.B0
    ab = halbach_waves(params.halbach_order)
    w = np.empty((len(ab), 3), dtype=complex)
    b = np.empty((len(ab), 3), dtype=complex)
    for j, (a, c, r) in enumerate(ab):
        kap = k * math.hypot(a, c)
        A = B0 * r
        w[j] = (1j * (a * k), 1j * (c * k), -kap)
        b[j] = (-1j * (A * (a * k / kap)), -1j * (A * (c * k / kap)), A)
    for a in (w, b):
        a.setflags(write=False)
    return w, b


def plane_waves(params: MotorParams) -> tuple[np.ndarray, np.ndarray]:
    """(w, b): wave vectors w (M, 3) and amplitudes b (M, 3), complex, with
    B(r) = Re sum_m b_m exp(w_m . r); M = 2 for the first harmonic."""
    if params.field_model == "halbach":
        return _waves(params)
    k, B0 = params.k, params.B0
    w = np.array([[1j * k, 0, -k], [0, 1j * k, -k]], dtype=complex)
    b = B0 * np.array([[-1j, 0, 1], [0, -1j, 1]], dtype=complex)
    return w, b


def field(x, y, z, params: MotorParams) -> np.ndarray:
    """B at points (x, y, z) [m] (arrays broadcast together); returns shape (..., 3) [T]."""
    x, y, z = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float),
                                  np.asarray(z, float))
    if params.field_model == "halbach":
        w, b = plane_waves(params)
        pts = np.stack([x, y, z], -1).reshape(-1, 3)
        out = np.empty((len(pts), 3))
        step = max(1, 2 ** 18 // len(w))           # points per chunk: bounded memory
        for j in range(0, len(pts), step):
            out[j:j + step] = (np.exp(pts[j:j + step] @ w.T) @ b).real
        return out.reshape(x.shape + (3,))
    k, B0 = params.k, params.B0
    a = B0 * np.exp(-k * z)
    return np.stack([a * np.sin(k * x), a * np.sin(k * y),
                     a * (np.cos(k * x) + np.cos(k * y))], axis=-1)
