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
from .fixedla import libm, mat_vec, vec_mat
from .geometry import TURN_NODES, mover_bars, mover_turns
from .params import MotorParams

_SERIES = 0.1  # |x| below which sinhc and its derivative use their Taylor series
_CHUNK = 2 ** 15   # waves x segments per chunk of wrench_basis: bounded memory


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): mover axes in world coordinates."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


# Complex arithmetic on (re, im) pairs of float64 arrays, written as models/native/src/cplx.h
# (numpy's complex128 kernels fuse multiply-adds on some CPUs: maglev.fixedla).
def _mul(a, b):
    return a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]


def _scale(s, a):
    return s * a[0], s * a[1]


def _add(a, b):
    return a[0] + b[0], a[1] + b[1]


def _sub(a, b):
    return a[0] - b[0], a[1] - b[1]


def _div(a, b):
    d = b[0] * b[0] + b[1] * b[1]
    return (a[0] * b[0] + a[1] * b[1]) / d, (a[1] * b[0] - a[0] * b[1]) / d


def _one_plus(a):
    return 1.0 + a[0], 0.0 + a[1]


def _exp(a):
    re, im = np.asarray(a[0], float), np.asarray(a[1], float)
    n, im_l = re.size, im.ravel().tolist()
    e = np.fromiter(map(math.exp, re.ravel().tolist()), float, n).reshape(re.shape)
    return (e * np.fromiter(map(math.cos, im_l), float, n).reshape(re.shape),
            e * np.fromiter(map(math.sin, im_l), float, n).reshape(re.shape))


def _box_moments(u, c, d):
    """1D integrals over [c - d, c + d] of e^{u s} and s e^{u s}, elementwise, complex u as
    (re, im); c, d arrays of u's shape.

    Away from u d = 0: j0 = (E+ - E-)/u, j1 = ((c + d) E+ - (c - d) E-)/u - j0/u with
    E+- = e^{u (c +- d)}; near it (|u d| < 0.1) the Taylor series of sinh(x)/x and of its
    derivative, which do not cancel (the C flavour's expressions, in its order).
    """
    x = _scale(d, u)
    small = libm(math.hypot, *x) < _SERIES
    if not small.any():
        return _moments_exact(u, c, d)
    j0 = [np.empty(c.shape), np.empty(c.shape)]
    j1 = [np.empty(c.shape), np.empty(c.shape)]
    for sel, moments in ((~small, _moments_exact), (small, _moments_series)):
        if sel.any():
            a0, a1 = moments((u[0][sel], u[1][sel]), c[sel], d[sel])
            for k in (0, 1):
                j0[k][sel], j1[k][sel] = a0[k], a1[k]
    return j0, j1


def _moments_exact(u, c, d):
    cp, cm = c + d, c - d
    ep, em = _exp(_scale(cp, u)), _exp(_scale(cm, u))
    j0 = _div(_sub(ep, em), u)
    return j0, _div(_sub(_sub(_scale(cp, ep), _scale(cm, em)), j0), u)


def _moments_series(u, c, d):
    x = _scale(d, u)
    x2 = _mul(x, x)
    f = _one_plus(_scale(1.0 / 110, x2))
    for r in (72, 42, 20, 6):
        f = _one_plus(_mul(_scale(1.0 / r, x2), f))
    g = _one_plus(_scale(1.0 / 88, x2))
    for r in (54, 28, 10):
        g = _one_plus(_mul(_scale(1.0 / r, x2), g))
    g = _mul(_scale(1.0 / 3, x), g)
    e = _scale(2 * d, _exp(_scale(c, u)))
    return _mul(e, f), _mul(e, _add(_scale(c, f), _scale(d, g)))


class _Geometry(NamedTuple):
    w: np.ndarray          # (M, 3) complex wave vectors
    b: np.ndarray          # (M, 3) complex amplitudes
    centre: np.ndarray     # (S, 3) conductor boxes or turn segments
    half: np.ndarray       # (S, 3)
    direction: np.ndarray  # (S, 3)
    radial: np.ndarray | None   # turns: (S,) the axis across the bundle; bars: None
    weight: np.ndarray | None   # turns: (S,) its Gauss-Legendre weight [m]
    per_coil: int
    scale: float           # turns / bundle cross-section


@lru_cache(maxsize=16)
def _geometry(params: MotorParams, nodes: int = TURN_NODES) -> _Geometry:
    w, b = plane_waves(params)
    if params.coil_model == "turns":
        t = mover_turns(params, nodes)
        return _Geometry(w, b, t.centre, t.half, t.direction, t.radial, t.weight, t.per_coil,
                         t.turns / t.area)
    bars = mover_bars(params)
    return _Geometry(w, b, bars.centre, bars.half, bars.direction, None, None, 4,
                     bars.turns / bars.area)


def wrench_basis(R: np.ndarray, params: MotorParams) -> np.ndarray:
    """G (M, 6, 12) complex, M plane waves (2 for the first harmonic):
    Gamma(p, R) = Re sum_m exp(w_m . p) G_m."""
    return _wrench_basis_general(R, params)


def _wrench_basis_general(R: np.ndarray, params: MotorParams,
                          nodes: int = TURN_NODES) -> np.ndarray:
    """wrench_basis for any number of plane waves and either coil model: the expressions of
    models/native/src/wrench.c (wrench_basis) in its order, vectorised over waves (in chunks:
    bounded memory) and segments. A turn segment's moment across the bundle is its
    Gauss-Legendre node: weight e^{u xi} (and xi times that), the other two axes exact as
    for a bar."""
    st = _geometry(params, nodes)
    R = np.asarray(R, float).tolist()
    n_seg, M = len(st.centre), len(st.w)
    d = [st.direction[:, a] for a in range(3)]
    dw = [R[a][0] * d[0] + R[a][1] * d[1] + R[a][2] * d[2] for a in range(3)]  # R d, (S,)
    G = np.empty((M, 6, 12), dtype=complex)
    step = max(1, _CHUNK // n_seg)
    for m0 in range(0, M, step):
        w, b = st.w[m0:m0 + step], st.b[m0:m0 + step]
        n = len(w)
        shape = (n, n_seg)
        wc = [(w[:, i].real, w[:, i].imag) for i in range(3)]
        bc = [(b[:, i].real[:, None], b[:, i].imag[:, None]) for i in range(3)]
        j0, j1 = [], []
        for a in range(3):     # u_a = (R^T w)_a per wave, broadcast over the segments
            ua = (0.0 + R[0][a] * wc[0][0] + R[1][a] * wc[1][0] + R[2][a] * wc[2][0],
                  0.0 + R[0][a] * wc[0][1] + R[1][a] * wc[1][1] + R[2][a] * wc[2][1])
            u = tuple(np.broadcast_to(v[:, None], shape) for v in ua)
            c = np.broadcast_to(st.centre[:, a], shape)
            half = np.broadcast_to(st.half[:, a], shape)
            if st.radial is None:      # bars: a box along every axis
                m0a, m1a = _box_moments(u, c, half)
            else:                      # turns: the Gauss-Legendre node across the bundle
                node = np.broadcast_to(st.radial == a, shape)
                box = ~node
                m0a = [np.empty(shape), np.empty(shape)]
                m1a = [np.empty(shape), np.empty(shape)]
                bm0, bm1 = _box_moments((u[0][box], u[1][box]), c[box], half[box])
                e = _scale(np.broadcast_to(st.weight, shape)[node],
                           _exp(_scale(c[node], (u[0][node], u[1][node]))))
                for k in (0, 1):
                    m0a[k][box], m1a[k][box] = bm0[k], bm1[k]
                    m0a[k][node], m1a[k][node] = e[k], c[node] * e[k]
            j0.append(tuple(m0a))
            j1.append(tuple(m1a))
        bR = [(0.0 + R[0][a] * bc[0][0] + R[1][a] * bc[1][0] + R[2][a] * bc[2][0],
               0.0 + R[0][a] * bc[0][1] + R[1][a] * bc[1][1] + R[2][a] * bc[2][1])
              for a in range(3)]                                   # R^T b_m
        p01 = _mul(j0[0], j0[1])
        i0 = _mul(p01, j0[2])                                      # int e^{u.s} ds
        i1 = [_mul(_mul(j1[0], j0[1]), j0[2]), _mul(_mul(j0[0], j1[1]), j0[2]),
              _mul(p01, j1[2])]                                    # int s e^{u.s} ds
        sc = _scale(st.scale, i0)
        out = [_mul(sc, _sub(_scale(dw[1], bc[2]), _scale(dw[2], bc[1]))),   # (R d) x b_m
               _mul(sc, _sub(_scale(dw[2], bc[0]), _scale(dw[0], bc[2]))),
               _mul(sc, _sub(_scale(dw[0], bc[1]), _scale(dw[1], bc[0])))]
        r_dot_b = _add(_add(_mul(i1[0], bR[0]), _mul(i1[1], bR[1])), _mul(i1[2], bR[2]))
        s_dot_d = tuple(0.0 + i1[0][k] * d[0] + i1[1][k] * d[1] + i1[2][k] * d[2]
                        for k in (0, 1))
        for a in range(3):     # torque about the origin: (R d) int (R s).b - b int (s.d)
            out.append(_scale(st.scale, _sub(_scale(dw[a], r_dot_b), _mul(bc[a], s_dot_d))))
        for k in range(6):     # each coil's segments summed in order, from 0 (as C)
            parts = [np.add.accumulate(v.reshape(n, 12, st.per_coil), axis=2)[..., -1] + 0.0
                     for v in out[k]]
            G[m0:m0 + n, k].real, G[m0:m0 + n, k].imag = parts
    return G


def phases(w: np.ndarray, p) -> tuple[np.ndarray, np.ndarray]:
    """exp(w_m . p) as (re, im) arrays (M,): the C flavour's wrench_phases."""
    p = np.asarray(p, float).tolist()
    wr, wi = w.real, w.imag
    return _exp((wr[:, 0] * p[0] + wr[:, 1] * p[1] + wr[:, 2] * p[2],
                 wi[:, 0] * p[0] + wi[:, 1] * p[1] + wi[:, 2] * p[2]))


def phase(p: np.ndarray, params: MotorParams) -> np.ndarray:
    """exp(w_m . p) for the plane waves, shape (M,)."""
    w, _ = plane_waves(params)
    out = np.empty(len(w), dtype=complex)
    out.real, out.imag = phases(w, p)
    return out


def wrench_matrix(pose, params: MotorParams) -> np.ndarray:
    """Gamma(q) (6, 12) [N/A, N.m/A] at pose q = (x, y, z, roll, pitch, yaw)."""
    return WrenchModel(params).matrix(np.asarray(pose, float))


def wrench_and_emf(pose, twist, currents, params: MotorParams):
    """(wrench (6,), back-EMF (12,)) from one evaluation of Gamma."""
    gamma = wrench_matrix(pose, params)
    return mat_vec(gamma, currents), vec_mat(twist, gamma)


def held(w: np.ndarray, Gi: np.ndarray, p) -> np.ndarray:
    """Re sum_m exp(w_m . p) Gi[m]: the wrench (or Gamma) at position p with the attitude
    held, one exp per wave, summed over the waves in order from 0 (the C flavour's
    wrench_held)."""
    e = phases(w, p)
    Gi = np.asarray(Gi)
    shape = (-1,) + (1,) * (Gi.ndim - 1)
    terms = e[0].reshape(shape) * Gi.real - e[1].reshape(shape) * Gi.imag
    return np.add.accumulate(terms, axis=0)[-1] + 0.0


@lru_cache(maxsize=16)
def _basis_at(params: MotorParams, attitude: tuple[float, float, float]) -> np.ndarray:
    """wrench_basis at an attitude, kept for the next model at the same one (read-only)."""
    G = wrench_basis(rotation(*attitude), params)
    G.setflags(write=False)
    return G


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
        self.G = self.G_ri = None
        self._Gr = None

    def basis(self, attitude) -> np.ndarray:
        att = (float(attitude[0]), float(attitude[1]), float(attitude[2]))
        if att != self._attitude:
            self.G = _basis_at(self.params, att)
            self.G_ri = np.stack([self.G.real, self.G.imag])      # (2, M, 6, 12)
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
        ph = (ez * math.cos(kx), ez * math.sin(kx), ez * math.cos(ky), ez * math.sin(ky))
        return vec_mat(ph, self._Gr).reshape(6, 12)
