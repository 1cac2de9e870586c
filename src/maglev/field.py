"""First-harmonic field of the stator's 2D Halbach array.

Origin at the top-surface centre of an N magnet, k = pi/tau:
    Bx = B0 e^{-kz} sin kx,  By = B0 e^{-kz} sin ky,  Bz = B0 e^{-kz} (cos kx + cos ky).
Written as B(r) = Re sum_m b_m exp(w_m . r) with two complex plane waves; that form makes
every integral of B over a box (at any pose) a product of 1D exponential integrals.
"""

from __future__ import annotations

import numpy as np

from .params import MotorParams


def plane_waves(params: MotorParams) -> tuple[np.ndarray, np.ndarray]:
    """(w, b): wave vectors w (2, 3) and amplitudes b (2, 3), complex, with
    B(r) = Re sum_m b_m exp(w_m . r)."""
    k, B0 = params.k, params.B0
    w = np.array([[1j * k, 0, -k], [0, 1j * k, -k]], dtype=complex)
    b = B0 * np.array([[-1j, 0, 1], [0, -1j, 1]], dtype=complex)
    return w, b


def field(x, y, z, params: MotorParams) -> np.ndarray:
    """B at points (x, y, z) [m] (arrays broadcast together); returns shape (..., 3) [T]."""
    x, y, z = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float),
                                  np.asarray(z, float))
    k, B0 = params.k, params.B0
    a = B0 * np.exp(-k * z)
    return np.stack([a * np.sin(k * x), a * np.sin(k * y),
                     a * (np.cos(k * x) + np.cos(k * y))], axis=-1)
