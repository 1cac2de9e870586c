"""The paper's real-time current distribution, Eqs (1)-(4).

For a demanded lift F_z, an assumed height z_hat and the assumed in-plane position
(x_hat, y_hat): I_dz = F_z / (3 K_f(z_hat)), I_qz = -K2 sin(2a) F_z / (3 sqrt(3) K3 K_f),
a = pi x_hat / tau, b = pi y_hat / tau, and
    i_A = i_C = I_dz cos(a + phi),  i_B = -i_D = I_qz cos(b + phi),  phi = -4pi/3, 0, 4pi/3.
With the cross layout and z_hat = z this gives the wrench (0, 0, F_z, 0, 0, 0); with
z_hat != z, F_z(actual) = F_z e^{k (z_hat - z)} (Eq 8, corrected sign).
"""

from __future__ import annotations

import math

import numpy as np

PHASES = (-4 * math.pi / 3, 0.0, 4 * math.pi / 3)


def dq_currents(F_z: float, z_hat: float, x_hat: float, tau: float, K_f0: float,
                K2: float, K3: float) -> tuple[float, float]:
    """(I_dz, I_qz) [A] of Eq (3) with K_f = K_f0 exp(-pi z_hat / tau)."""
    K_f = K_f0 * math.exp(-math.pi * z_hat / tau)
    I_dz = F_z / (3 * K_f)
    I_qz = -K2 * math.sin(2 * math.pi * x_hat / tau) * F_z / (3 * math.sqrt(3) * K3 * K_f)
    return I_dz, I_qz


def coil_currents(F_z: float, z_hat: float, x_hat: float, y_hat: float, tau: float,
                  K_f0: float, K2: float, K3: float) -> np.ndarray:
    """The 12 coil currents A1..A3, B1..B3, C1..C3, D1..D3 [A] of Eqs (1)-(2)."""
    I_dz, I_qz = dq_currents(F_z, z_hat, x_hat, tau, K_f0, K2, K3)
    i_ac = [I_dz * math.cos(math.pi * x_hat / tau + ph) for ph in PHASES]   # libm, as C
    i_bd = [I_qz * math.cos(math.pi * y_hat / tau + ph) for ph in PHASES]
    return np.array([*i_ac, *i_bd, *i_ac, *(-v for v in i_bd)])
