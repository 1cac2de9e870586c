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
so at a fixed attitude G_m is computed once and every later evaluation costs one exp per
wave. Any number of waves (maglev.field: 2 for the first harmonic, the fitted modes for
`field_model = "halbach"`) and either coil model (`coil_model`: the 4 bars of
maglev.geometry.mover_bars, or the nested turns of mover_turns, whose integral across the
bundle is Gauss-Legendre and along and through each segment exact).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from .field import plane_waves
from .geometry import TURN_NODES, mover_bars, mover_turns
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
    """G (M, 6, 12) complex, M plane waves (2 for the first harmonic):
    Gamma(p, R) = Re sum_m exp(w_m . p) G_m."""
    if params.field_model != "first_harmonic" or params.coil_model != "bars":
        return _wrench_basis_general(R, params)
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


class _General(NamedTuple):
    w: np.ndarray          # (M, 3)
    b: np.ndarray          # (M, 3)
    skew_b: np.ndarray     # (M, 3, 3)
    centre: np.ndarray     # (S, 3) conductor boxes or turn segments
    half: np.ndarray       # (S, 3)
    direction: np.ndarray  # (S, 3)
    radial: np.ndarray | None   # turns: (S,) the axis across the bundle; bars: None
    weight: np.ndarray | None   # turns: (S,) its Gauss-Legendre weight [m]
    per_coil: int
    scale: float           # turns / bundle cross-section


@lru_cache(maxsize=16)
def _general(params: MotorParams, nodes: int = TURN_NODES) -> _General:
    w, b = plane_waves(params)
    if params.coil_model == "turns":
        t = mover_turns(params, nodes)
        return _General(w, b, _skew(b), t.centre, t.half, t.direction, t.radial, t.weight,
                        t.per_coil, t.turns / t.area)
    bars = mover_bars(params)
    return _General(w, b, _skew(b), bars.centre, bars.half, bars.direction, None, None, 4,
                    bars.turns / bars.area)


def _wrench_basis_general(R: np.ndarray, params: MotorParams,
                          nodes: int = TURN_NODES) -> np.ndarray:
    """wrench_basis for any number of plane waves and either coil model, in chunks of
    waves (bounded memory). A turn segment's moment across the bundle is its Gauss-Legendre
    node: weight e^{u xi} (and xi times that), the other two axes exact as for a bar."""
    st = _general(params, nodes)
    n_seg = len(st.centre)
    M = len(st.w)
    out = np.empty((M, 6, 12), dtype=complex)
    dw = st.direction @ R.T                       # (S, 3) current direction, world
    step = max(1, 2 ** 15 // n_seg)
    for m0 in range(0, M, step):
        w, b, skew_b = st.w[m0:m0 + step], st.b[m0:m0 + step], st.skew_b[m0:m0 + step]
        n = len(w)
        shape = (n, n_seg, 3)
        u = np.repeat((w @ R)[:, None, :], n_seg, axis=1)           # (n, S, 3)
        centre = np.ascontiguousarray(np.broadcast_to(st.centre, shape))
        j0, j1 = _box_moments(u, centre, np.ascontiguousarray(np.broadcast_to(st.half, shape)))
        if st.radial is not None:
            for ax in (0, 1):
                sel = st.radial == ax
                e = st.weight[sel] * np.exp(u[:, sel, ax] * centre[:, sel, ax])
                j0[:, sel, ax] = e
                j1[:, sel, ax] = centre[:, sel, ax] * e
        p01 = j0[..., 0] * j0[..., 1]
        i0 = p01 * j0[..., 2]
        i1 = np.empty_like(j1)
        i1[..., 0] = j1[..., 0] * j0[..., 1] * j0[..., 2]
        i1[..., 1] = j0[..., 0] * j1[..., 1] * j0[..., 2]
        i1[..., 2] = p01 * j1[..., 2]
        o = np.empty((n, n_seg, 6), dtype=complex)
        # einsum, not BLAS (its threads cost more than these 3-term sums)
        o[..., :3] = (st.scale * i0)[..., None] * np.einsum("sj,mjk->msk", dw, skew_b)
        r_dot_b = np.einsum("msj,mj->ms", i1, b @ R)
        s_dot_d = (i1 * st.direction).sum(-1)
        o[..., 3:] = st.scale * (dw * r_dot_b[..., None] - b[:, None, :] * s_dot_d[..., None])
        out[m0:m0 + n] = o.reshape(n, 12, st.per_coil, 6).sum(axis=2).transpose(0, 2, 1)
    return out


def phase(p: np.ndarray, params: MotorParams) -> np.ndarray:
    """exp(w_m . p) for the plane waves, shape (M,)."""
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


def held(w: np.ndarray, Gi: np.ndarray, p) -> np.ndarray:
    """Re sum_m exp(w_m . p) Gi[m]: the wrench (or Gamma) at position p with the attitude
    held, one exp per wave. einsum, not a BLAS product: BLAS threads cost more than the
    arithmetic at this size (and stall on a loaded machine)."""
    return np.einsum("m,m...->...", np.exp(w @ np.asarray(p, float)), Gi).real


class WrenchModel:
    """Gamma(q) with the attitude-dependent basis cached: the plant's fast path.

    While the attitude is unchanged (held, as in the paper's scenarios), an evaluation is
    one complex exponential per plane wave and one contraction.
    """

    def __init__(self, params: MotorParams):
        self.params = params
        self.w, _ = plane_waves(params)
        self.n_waves = len(self.w)
        self._k = params.k
        self._attitude = None
        self.G = None
        self._Gr = None

    def basis(self, attitude) -> np.ndarray:
        att = (float(attitude[0]), float(attitude[1]), float(attitude[2]))
        if att != self._attitude:
            self.G = wrench_basis(rotation(*att), self.params)
            if self.n_waves != 2:
                self._Gr = self.G.reshape(self.n_waves, 72)
                self._attitude = att
                return self.G
            # Re(e G) = Re(e) Re(G) - Im(e) Im(G): one real product per evaluation
            self._Gr = np.concatenate([self.G.real, -self.G.imag], axis=0)[[0, 2, 1, 3]]
            self._Gr = self._Gr.reshape(4, 72)
            self._attitude = att
        return self.G

    def matrix(self, pose) -> np.ndarray:
        self.basis(pose[3:6])
        if self.n_waves != 2:
            return held(self.w, self._Gr, pose[:3]).reshape(6, 12)
        k = self._k
        ez = math.exp(-k * pose[2])
        kx, ky = k * pose[0], k * pose[1]
        ph = np.array([ez * math.cos(kx), ez * math.sin(kx), ez * math.cos(ky),
                       ez * math.sin(ky)])
        return (ph @ self._Gr).reshape(6, 12)
