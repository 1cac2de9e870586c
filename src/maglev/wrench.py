"""Wrench per ampere of every coil, Gamma(q) (6 x 12), and the back-EMF from the same matrix.

Pose q = (x, y, z, roll, pitch, yaw): the mover-frame origin in the world and ZYX Euler
angles, R = Rz(yaw) Ry(pitch) Rx(roll). Wrench = (F, T) in world axes, the torque about the
mover origin. Twist = (v, omega): origin velocity and angular velocity, world axes. Then
P_mech = twist . wrench, and e_j = Gamma_j . twist is coil j's back-EMF, so
sum_j e_j i_j = twist . (Gamma i) exactly.

Closed form: with B = Re sum_m b_m exp(w_m . r) and r = p + R s (s in the mover frame),
    F_bar = (n i / A) (R d) x Re sum_m b_m e^{w_m.p} int_box e^{u_m.s} ds,   u_m = R^T w_m,
and int_box e^{u.s} ds, int_box s e^{u.s} ds factor into 1D integrals (exact at any pose).
The translation enters only through the phase e^{w_m.p}:
    Gamma(p, R) = Re sum_m e^{w_m.p} G_m(R),
so at a fixed attitude G_m is computed once and every later evaluation costs one exp.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from .field import plane_waves
from .geometry import mover_bars
from .params import MotorParams

_SERIES = 0.1  # |x| below which sinhc and its derivative use their Taylor series


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): mover axes in world coordinates."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _box_moments(u: np.ndarray, c: np.ndarray, d: np.ndarray):
    # u, c, d of one shape (no broadcasting here: it costs more than the arithmetic)
    """1D integrals over [c - d, c + d] of e^{u s} and s e^{u s}, elementwise, complex u.

    Away from u d = 0: j0 = (E+ - E-)/u, j1 = ((c + d) E+ - (c - d) E-)/u - j0/u with
    E+- = e^{u (c +- d)}; near it (|u d| < 0.1) the Taylor series of sinh(x)/x and of its
    derivative, which do not cancel.
    """
    x = u * d
    small = np.abs(x) < _SERIES
    us = np.where(small, 1.0, u)
    cp, cm = c + d, c - d
    ep = np.exp(us * cp)
    em = np.exp(us * cm)
    j0 = (ep - em) / us
    j1 = (cp * ep - cm * em - j0) / us
    if small.any():
        x2 = x * x
        f = 1 + x2 / 6 * (1 + x2 / 20 * (1 + x2 / 42 * (1 + x2 / 72 * (1 + x2 / 110))))
        g = x / 3 * (1 + x2 / 10 * (1 + x2 / 28 * (1 + x2 / 54 * (1 + x2 / 88))))
        e = np.exp(u * c) * (2 * d)
        j0 = np.where(small, e * f, j0)
        j1 = np.where(small, e * (c * f + d * g), j1)
    return j0, j1


def _skew(v: np.ndarray) -> np.ndarray:
    """S (..., 3, 3) for each row of v with a @ S = a x v."""
    z = np.zeros(v.shape[:-1], dtype=v.dtype)
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    # rows of S such that (a @ S) = a x v
    return np.stack([np.stack([z, -w, y], -1), np.stack([w, z, -x], -1),
                     np.stack([-y, x, z], -1)], -2)


class _Static(NamedTuple):
    w: np.ndarray          # (2, 3) wave vectors
    b: np.ndarray          # (2, 3) amplitudes
    skew_b: np.ndarray     # (2, 3, 3): a @ skew_b[m] = a x b_m
    centre: np.ndarray     # (2, 48, 3) bar centres, repeated per wave
    half: np.ndarray       # (2, 48, 3)
    direction: np.ndarray  # (48, 3)
    scale: float           # turns / conductor area


@lru_cache(maxsize=16)
def _static(params: MotorParams) -> _Static:
    w, b = plane_waves(params)
    bars = mover_bars(params)
    rep = lambda a: np.ascontiguousarray(np.broadcast_to(a, (2, 48, 3)))  # noqa: E731
    return _Static(w, b, _skew(b), rep(bars.centre), rep(bars.half), bars.direction,
                   bars.turns / bars.area)


def wrench_basis(R: np.ndarray, params: MotorParams) -> np.ndarray:
    """G (2, 6, 12) complex: Gamma(p, R) = Re sum_m exp(w_m . p) G_m."""
    st = _static(params)
    b = st.b
    u = np.repeat((st.w @ R)[:, None, :], 48, axis=1)        # u_m = R^T w_m, per bar
    j0, j1 = _box_moments(u, st.centre, st.half)              # (2, 48, 3) per axis
    p01 = j0[..., 0] * j0[..., 1]
    i0 = p01 * j0[..., 2]                         # int_box e^{u.s} ds     (2, 48)
    i1 = np.empty_like(j1)                        # int_box s e^{u.s} ds   (2, 48, 3)
    i1[..., 0] = j1[..., 0] * j0[..., 1] * j0[..., 2]
    i1[..., 1] = j0[..., 0] * j1[..., 1] * j0[..., 2]
    i1[..., 2] = p01 * j1[..., 2]
    scale = st.scale
    dw = st.direction @ R.T                       # (48, 3) current direction, world
    out = np.empty((2, 48, 6), dtype=complex)
    out[..., :3] = (scale * i0)[..., None] * (dw @ st.skew_b)         # (R d) x b_m
    r_dot_b = (i1 @ (b @ R)[:, :, None])[..., 0]  # int (R s) . b_m e^{..}
    s_dot_d = (i1 * st.direction).sum(-1)         # int (s . d) e^{..}
    out[..., 3:] = scale * (dw * r_dot_b[..., None] - b[:, None, :] * s_dot_d[..., None])
    return out.reshape(2, 12, 4, 6).sum(axis=2).transpose(0, 2, 1)


def phase(p: np.ndarray, params: MotorParams) -> np.ndarray:
    """exp(w_m . p) for the two plane waves, shape (2,)."""
    w, _ = plane_waves(params)
    return np.exp(w @ np.asarray(p, float))


def wrench_matrix(pose, params: MotorParams) -> np.ndarray:
    """Gamma(q) (6, 12) [N/A, N.m/A] at pose q = (x, y, z, roll, pitch, yaw)."""
    pose = np.asarray(pose, float)
    G = wrench_basis(rotation(*pose[3:6]), params)
    return np.tensordot(phase(pose[:3], params), G, axes=1).real


def wrench_and_emf(pose, twist, currents, params: MotorParams):
    """(wrench (6,), back-EMF (12,)) from one evaluation of Gamma."""
    gamma = wrench_matrix(pose, params)
    return gamma @ np.asarray(currents, float), gamma.T @ np.asarray(twist, float)


class WrenchModel:
    """Gamma(q) with the attitude-dependent basis cached: the plant's fast path.

    While the attitude is unchanged (held, as in the paper's scenarios), an evaluation is
    one complex exponential and one contraction.
    """

    def __init__(self, params: MotorParams):
        self.params = params
        self.w, _ = plane_waves(params)
        self._k = params.k
        self._attitude = None
        self.G = None
        self._Gr = None

    def basis(self, attitude) -> np.ndarray:
        att = (float(attitude[0]), float(attitude[1]), float(attitude[2]))
        if att != self._attitude:
            self.G = wrench_basis(rotation(*att), self.params)
            # Re(e G) = Re(e) Re(G) - Im(e) Im(G): one real product per evaluation
            self._Gr = np.concatenate([self.G.real, -self.G.imag], axis=0)[[0, 2, 1, 3]]
            self._Gr = self._Gr.reshape(4, 72)
            self._attitude = att
        return self.G

    def matrix(self, pose) -> np.ndarray:
        self.basis(pose[3:6])
        k = self._k
        ez = math.exp(-k * pose[2])
        kx, ky = k * pose[0], k * pose[1]
        ph = np.array([ez * math.cos(kx), ez * math.sin(kx), ez * math.cos(ky),
                       ez * math.sin(ky)])
        return (ph @ self._Gr).reshape(6, 12)
