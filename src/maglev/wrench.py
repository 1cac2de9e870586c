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

from .field import halbach_waves, plane_waves
from .fixedla import libm, mat_vec, vec_mat
from .geometry import TURN_NODES, mover_bars, mover_turns
from .params import MotorParams

SERIES = 0.1  # |x| below which sinhc and its derivative use their Taylor series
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
    small = libm(math.hypot, *x) < SERIES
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


def wrench_matrix_reference(pose, params: MotorParams) -> np.ndarray:
    """Gamma(q) by the closed form as it stands, no cache and no fast path: the basis at the
    pose's attitude, one libm exp per wave (the reference of tests/test_wrench_fast.py)."""
    pose = np.asarray(pose, float)
    w, _ = plane_waves(params)
    G = wrench_basis(rotation(*pose[3:6]), params)
    return held(w, G.reshape(len(w), 72), pose[:3]).reshape(6, 12)


# --- the Halbach fast paths (docs/physics.md, "Evaluating the wrench fast"; wrench.c) ------
# |R' - R| <= 3 eps (eps: the largest entry of R' - R) moves u = R^T w by <= 3 eps |w| and
# R d, R^T b by <= 3 eps |d|, |b|: every term of G_m(R') is within 3 eps (|w| |s|max + 2)
# (1 + that) of G_m(R)'s, relative. Below BASIS_KEEP the basis is kept.
BASIS_KEEP = 2.0 ** -46
DECAY_SERIES = 0.125   # kappa_max |z - z_ref| up to which exp is a series from z_ref
MOMENTS = 10           # degree of Gamma's z series: (1/8)^11 / 11! <= 2^-56
MAX_DEGREE = 16
_INV = [0.0] + [1.0 / r for r in range(1, MAX_DEGREE + 1)]


class _Waves(NamedTuple):
    """The waves' integer harmonics, decay groups and the bounds' sizes (wrench.c
    geometry_groups)."""
    ia: np.ndarray         # (M,) a of w = (i a k, i b k, -kappa)
    ib: np.ndarray
    group: np.ndarray      # (M,) index into kappa (equal kappa bit for bit, first appearance)
    kappa: np.ndarray      # (n_groups,)
    kappa_max: float
    n_harm: int            # max |a|, |b| + 1
    reach: float           # |w|max |s|max + 2 (the basis-keeping bound)
    ranks: tuple           # waves by their rank in their group: (indices, groups) per rank


@lru_cache(maxsize=16)
def _waves_of(params: MotorParams) -> _Waves:
    w, _ = plane_waves(params)
    k = params.k
    if len(w) == 2:
        ia, ib = [1, 0], [0, 1]
    else:
        ab = [(a, b) for a, b, _ in halbach_waves(params.halbach_order)]
        ia, ib = [a for a, _ in ab], [b for _, b in ab]
    assert all(w[m, 0].imag == ia[m] * k and w[m, 1].imag == ib[m] * k for m in range(len(w)))
    kappa, group, w_max = [], [], 0.0
    for m in range(len(w)):
        kap = -w[m, 2].real
        if kap not in kappa:
            kappa.append(kap)
        group.append(kappa.index(kap))
        ww = 0.0
        for a in range(3):
            ww += math.hypot(w[m, a].real, w[m, a].imag) * math.hypot(w[m, a].real,
                                                                   w[m, a].imag)
        w_max = max(w_max, math.sqrt(ww))
    st = _geometry(params)
    s_max = 0.0
    for c, h in zip(st.centre.tolist(), st.half.tolist(), strict=True):
        ss = 0.0
        for a in range(3):
            r = abs(c[a]) + h[a]
            ss += r * r
        s_max = max(s_max, math.sqrt(ss))
    group = np.array(group)
    rank = np.zeros(len(w), int)
    seen: dict[int, int] = {}
    for m, g in enumerate(group.tolist()):
        rank[m] = seen.get(g, 0)
        seen[g] = rank[m] + 1
    ranks = tuple((np.flatnonzero(rank == r), group[rank == r]) for r in range(rank.max() + 1))
    n_harm = max(max(abs(a) for a in ia), max(abs(b) for b in ib)) + 1
    return _Waves(np.array(ia), np.array(ib), group, np.array(kappa), max(kappa), n_harm,
                  w_max * s_max + 2, ranks)


def axis_table(k: float, x: float, n: int) -> tuple[list[float], list[float]]:
    """e^{i a k x} for a < n as (re, im) lists: libm at a = 0 mod 8 (the closed form's argument
    (a k) x), between them t[8q] t[r] with t[r] = t[r-1] t[1] (at most 7 products from libm
    values: the error bound of tests/test_wrench_fast.py)."""
    re, im = [1.0], [0.0]
    for a in range(1, n):
        r = a % 8
        if r == 0 or a == 1:
            re.append(math.cos((a * k) * x))
            im.append(math.sin((a * k) * x))
        else:
            i, j = (a - 1, 1) if a < 8 else (a - r, r)
            re.append(re[i] * re[j] - im[i] * im[j])
            im.append(re[i] * im[j] + im[i] * re[j])
    return re, im


def _plane_phases(wv: _Waves, k: float, x: float, y: float):
    """e^{i (a k x + b k y)} of every wave as (re, im) arrays, from the tables of x and y."""
    X, Y = (tuple(map(np.array, axis_table(k, v, wv.n_harm))) for v in (x, y))
    ax, bx = np.abs(wv.ia), np.abs(wv.ib)
    xr, xi = X[0][ax], np.where(wv.ia < 0, -X[1][ax], X[1][ax])
    yr, yi = Y[0][bx], np.where(wv.ib < 0, -Y[1][bx], Y[1][bx])
    return xr * yr - xi * yi, xr * yi + xi * yr


def series_degree(t: float) -> int:
    """The degree N of exp's series for |x| <= t: the first with t^(N+1)/(N+1)! <= 2^-56."""
    n, term = 1, t * t * _INV[2]
    while term > 2.0 ** -56 and n < MAX_DEGREE - 1:
        n += 1
        term *= t * _INV[n + 1]
    return n


class WrenchModel:
    """Gamma(q) with the attitude-dependent basis cached: the plant's fast path.

    While the attitude is unchanged (held, as in the paper's scenarios), an evaluation is
    one complex exponential per plane wave and one contraction. The Halbach paths
    (models/native/src/wrench.c, the same operations in the same order): the decays
    exp(-kappa z) once per group of equal kappa, near z_ref by a series; the phases from
    per-axis tables; with `xy_held` (x, y stay where they are) the sums over the groups of a
    plane; the basis kept over rotations below BASIS_KEEP.
    """

    def __init__(self, params: MotorParams):
        self.params = params
        self.w, _ = plane_waves(params)
        self.n_waves = len(self.w)
        self._k = params.k
        self._attitude = None
        self._R = None
        self.G = self.G_ri = None
        self._Gr = None
        self._wv = _waves_of(params)
        self.xy_held = False          # set by the owner: x, y stay where they are
        self._plane = None            # (x, y) of A
        self._A = None                # (n_groups, 72): Re sum_{m in g} e^{i phi_m} G_m
        self._z_ref = None
        self._ez_ref = None
        self._B = None                # x, y held: the plane's z moments at z_ref (11, 72)
        self._D = None                # held currents, x, y held: B_n i (11, 6)
        self._i_held = np.zeros(12)
        self._Gi = None               # held currents, x, y free: (re, im) of (M, 6)

    def basis(self, attitude) -> np.ndarray:
        att = (float(attitude[0]), float(attitude[1]), float(attitude[2]))
        if att == self._attitude:
            return self.G
        R = rotation(*att)
        if self._attitude is not None:
            eps = float(np.abs(R - self._R).max())
            if 3 * eps * self._wv.reach <= BASIS_KEEP:
                return self.G
        self.G = _basis_at(self.params, att)
        self.G_ri = np.stack([self.G.real, self.G.imag])      # (2, M, 6, 12)
        self._attitude, self._R, self._plane = att, R, None
        if self.n_waves != 2:
            self._Gr = self.G.reshape(self.n_waves, 72)
            return self.G
        # Re(e G) = Re(e) Re(G) - Im(e) Im(G): one real product per evaluation
        self._Gr = np.concatenate([self.G.real, -self.G.imag], axis=0)[[0, 2, 1, 3]]
        self._Gr = self._Gr.reshape(4, 72)
        return self.G

    # -- Halbach -----------------------------------------------------------------------
    def _plane_build(self, x: float, y: float) -> None:
        er, ei = _plane_phases(self._wv, self._k, x, y)
        terms = er[:, None] * self._Gr.real - ei[:, None] * self._Gr.imag     # (M, 72)
        A = np.zeros((len(self._wv.kappa), 72))
        for idx, grp in self._wv.ranks:      # each group's waves in order, as wrench.c
            A[grp] += terms[idx]
        self._A, self._plane, self._B = A, (x, y), None

    def _on_plane(self, q) -> bool:
        return self._plane is not None and float(q[0]) == self._plane[0] \
            and float(q[1]) == self._plane[1]

    def _decays(self, z: float) -> np.ndarray:
        """exp(-kappa_g z): ez_ref where z = z_ref, a series from it near it, else libm."""
        kappa = self._wv.kappa
        if self._z_ref is None:
            return libm(math.exp, -kappa * z)
        d = z - self._z_ref
        t = self._wv.kappa_max * abs(d)
        if not t <= DECAY_SERIES:
            return libm(math.exp, -kappa * z)
        if d == 0.0:
            return self._ez_ref
        x, s = -kappa * d, 1.0
        for r in range(series_degree(t), 0, -1):
            s = 1.0 + x * s * _INV[r]
        return self._ez_ref * s

    def _decay_ref(self, z: float, near: bool) -> None:
        """z_ref = z (libm) unless z is it, or (near) within the series' reach of it."""
        if self._z_ref is not None and (z == self._z_ref or (
                near and self._wv.kappa_max * abs(z - self._z_ref) <= DECAY_SERIES)):
            return
        self._ez_ref = libm(math.exp, -self._wv.kappa * z)
        self._z_ref = z

    # x, y held: Gamma(z_ref + d) = sum_n d^n / n! B_n, B_n the plane's z moments
    def _moments_build(self, z: float) -> None:
        """B_n = sum_g e^{-kappa_g z} (-kappa_g)^n A_g for n <= MOMENTS, z_ref = z."""
        kappa = self._wv.kappa
        c = self._ez_ref = libm(math.exp, -kappa * z)
        self._z_ref = z
        B = np.empty((MOMENTS + 1, 72))
        for n in range(MOMENTS + 1):
            B[n] = vec_mat(c, self._A)
            c = c * -kappa
        self._B = B

    def _moments_near(self, z: float) -> bool:
        return self._B is not None and self._wv.kappa_max * abs(z - self._z_ref) \
            <= DECAY_SERIES

    def _moments_eval(self, M: np.ndarray, z: float) -> np.ndarray:
        """sum_n d^n / n! M[n] by Horner, d = z - z_ref, to the series' degree at d."""
        d = z - self._z_ref
        n = 0 if d == 0.0 else min(series_degree(self._wv.kappa_max * abs(d)), MOMENTS)
        out = M[n]
        for r in range(n - 1, -1, -1):
            out = M[r] + (d * _INV[r + 1]) * out
        return out

    def _plane_direct(self, z: float, i=None) -> np.ndarray:
        """Far from z_ref: Gamma = sum_g e^{-kappa_g z} A_g by libm (then Gamma i)."""
        G = vec_mat(libm(math.exp, -self._wv.kappa * z), self._A)
        return G if i is None else mat_vec(G.reshape(6, 12), i)

    def currents(self, q, i) -> None:
        """Halbach, attitude held: hold the currents i from pose q on, for `held`."""
        self.basis(q[3:6])
        self._i_held = np.asarray(i, float)
        if self.xy_held:
            if not self._on_plane(q):
                self._plane_build(float(q[0]), float(q[1]))
            if not self._moments_near(float(q[2])):
                self._moments_build(float(q[2]))
            self._D = mat_vec(self._B.reshape(-1, 6, 12), self._i_held)
            return
        self._decay_ref(float(q[2]), False)     # the step's stages are near: short series
        self._Gi = mat_vec(self.G_ri, i)                           # (2, M, 6)

    def held(self, p, n: int = 6) -> np.ndarray:
        """The wrench of the held currents (its first n entries) at p = (x, y, z): with
        xy_held at the x, y of `currents`' pose, else anywhere."""
        if self.xy_held:
            if self._plane is None:                   # no currents yet: wrench.c's zeros
                return np.zeros(n)
            z = float(p[2])
            if self._moments_near(z):
                return self._moments_eval(self._D[:, :n], z)
            return self._plane_direct(z, self._i_held)[:n]
        if self._Gi is None:
            return np.zeros(n)
        ez = self._decays(float(p[2]))
        er, ei = _plane_phases(self._wv, self._k, float(p[0]), float(p[1]))
        ez = ez[self._wv.group]
        er, ei = ez * er, ez * ei
        Gr, Gi = self._Gi[0][:, :n], self._Gi[1][:, :n]
        terms = er[:, None] * Gr - ei[:, None] * Gi
        return np.add.accumulate(terms, axis=0)[-1] + 0.0

    def _matrix_halbach(self, q) -> np.ndarray:
        if self.xy_held and not self._on_plane(q):
            self._plane_build(float(q[0]), float(q[1]))
        if self._on_plane(q):
            z = float(q[2])
            if not self._moments_near(z):
                self._moments_build(z)
            return self._moments_eval(self._B, z).reshape(6, 12)
        self._decay_ref(float(q[2]), True)
        ez = self._decays(float(q[2]))
        er, ei = _plane_phases(self._wv, self._k, float(q[0]), float(q[1]))
        ez = ez[self._wv.group]
        er, ei = ez * er, ez * ei
        terms = er[:, None] * self._Gr.real - ei[:, None] * self._Gr.imag
        return (np.add.accumulate(terms, axis=0)[-1] + 0.0).reshape(6, 12)

    def matrix(self, pose) -> np.ndarray:
        self.basis(pose[3:6])
        if self.n_waves != 2:
            return self._matrix_halbach(pose)
        k = self._k
        ez = math.exp(-k * pose[2])
        kx, ky = k * pose[0], k * pose[1]
        ph = (ez * math.cos(kx), ez * math.sin(kx), ez * math.cos(ky), ez * math.sin(ky))
        return vec_mat(ph, self._Gr).reshape(6, 12)
