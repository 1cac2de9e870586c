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
from functools import lru_cache, partial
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
    ws: float              # |w|max |s|max (the tilting basis' majorant)
    s_max: float           # |s|max over the conductor boxes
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
                  w_max * s_max + 2, w_max * s_max, s_max, ranks)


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


# --- the tilting basis (rotations free, x, y held; docs/physics.md, "A tilting mover") ----
# In the mover frame, R^T B(p + R s) = Re sum_m f_m u_m e^{w_m . p} e^{u_m . s} with
# u_m = R^T w_m and b_m = f_m w_m (f_m = b_z / w_z: a plane wave's field is along its wave
# vector), so the mover-frame Gamma depends on R only through u_m. Around a reference
# attitude phi0 it is a series in the free angles' deviations (Taylor series in three
# variables, "TPS"), summed over the waves of a plane (x, y held) per decay group; the world
# Gamma is blockdiag(R, R) times it. R(phi0 + d) = Rz(y0) Rz(dy) Ry(p0) Ry(dp) Rx(r0) Rx(dr)
# has Taylor coefficients of norm <= 1/alpha!, so a term e^{u . s} (u's prefactor included)
# is majorised by exp(sigma + W (e^sigma - 1)), sigma = sum |d|, W = |w|max |s|max: the
# degree at an evaluation is the first whose remainder of that series is <= TILT_TAIL,
# and past TILT_DEGREE the reference moves to the attitude at hand (re-centred).
TILT_DEGREE = 6           # the series' largest degree in the angles' deviations
TILT_TAIL = 2.0 ** -46    # the majorant's remainder allowed at an evaluation (relative)
TILT_TERMS = 40           # the majorant's terms summed for that remainder
TILT_GROUPS = 160         # decay groups the C flavour's arrays hold (order 32: 157)
LAMBDA_TERMS = 15         # lambda_k(x) for |x| < SERIES: its series' terms j <= 15
_TILT_CHUNK = 256         # waves per chunk of the reference's build (bounded memory)


class _Tps(NamedTuple):
    """Monomials d^e of degree <= n in the variables `free` (3 flags), graded: by degree,
    then the first exponent down, then the second (wrench.c tps_tables)."""
    exps: tuple            # exponent triples
    deg: tuple             # their degrees
    upto: tuple            # upto[d]: how many have degree <= d
    parent: tuple          # parent[g] (g > 0): e_g less one in its first nonzero variable
    var: tuple             # that variable
    triples: tuple         # (g, a, b) with e_a + e_b = e_g: by g, then a
    plus: tuple            # plus[g][v]: e_g plus one in variable v (-1: beyond n)


@lru_cache(maxsize=32)
def _tps(free: tuple, n: int) -> _Tps:
    exps = []
    for d in range(n + 1):
        for a in range(d, -1, -1):
            for b in range(d - a, -1, -1):
                e = (a, b, d - a - b)
                if all(free[v] or e[v] == 0 for v in range(3)):
                    exps.append(e)
    index = {e: g for g, e in enumerate(exps)}
    parent, var = [0], [0]
    for e in exps[1:]:
        v = next(v for v in range(3) if e[v] > 0)
        parent.append(index[tuple(e[u] - (u == v) for u in range(3))])
        var.append(v)
    triples = tuple((g, a, index[tuple(e[v] - f[v] for v in range(3))])
                    for g, e in enumerate(exps) for a, f in enumerate(exps[:g + 1])
                    if all(f[v] <= e[v] for v in range(3)))
    plus = tuple(tuple(index.get(tuple(e[u] + (u == v) for u in range(3)), -1)
                       for v in range(3)) for e in exps)
    return _Tps(tuple(exps), tuple(map(sum, exps)),
                tuple(sum(1 for e in exps if sum(e) <= d) for d in range(n + 1)),
                tuple(parent), tuple(var), triples, plus)


def _tps_mul(tp: _Tps, a, b):
    """a b truncated, complex: (re, im) of arrays (n, ...), each coefficient summed from 0
    over the triples in order."""
    shape = np.broadcast_shapes(a[0].shape, b[0].shape)
    cr, ci = np.zeros(shape), np.zeros(shape)
    ar, ai = a
    br, bi = b
    for g, i, j in tp.triples:
        cr[g] += ar[i] * br[j] - ai[i] * bi[j]
        ci[g] += ar[i] * bi[j] + ai[i] * br[j]
    return cr, ci


def _tps_mul_real(tp: _Tps, a, b):
    c = np.zeros(len(tp.exps))
    for g, i, j in tp.triples:
        c[g] += a[i] * b[j]
    return c


def _inv_fact(n: int) -> list[float]:
    f = [1.0]
    for r in range(1, n + 1):
        f.append(f[-1] * _INV[r])
    return f


def _trig_tps(tp: _Tps, phi: float, v: int):
    """cos and sin of phi + d_v as real TPS (constants if v is not a variable)."""
    c, s = math.cos(phi), math.sin(phi)
    cos_t, sin_t = np.zeros(len(tp.exps)), np.zeros(len(tp.exps))
    cos_t[0], sin_t[0] = c, s
    inv = _inv_fact(TILT_DEGREE)
    for g, e in enumerate(tp.exps):
        n = e[v]
        if g == 0 or n != tp.deg[g]:
            continue
        cos_t[g] = (c, -s, -c, s)[n % 4] * inv[n]
        sin_t[g] = (s, c, -s, -c)[n % 4] * inv[n]
    return cos_t, sin_t


def _rotation_tps(tp: _Tps, att) -> list:
    """R(att + d) as a 3 x 3 nested list of real TPS, rotation()'s expressions."""
    (cr, sr), (cp, sp), (cy, sy) = (_trig_tps(tp, att[v], v) for v in range(3))
    m = partial(_tps_mul_real, tp)
    return [[m(cy, cp), m(m(cy, sp), sr) - m(sy, cr), m(m(cy, sp), cr) + m(sy, sr)],
            [m(sy, cp), m(m(sy, sp), sr) + m(cy, cr), m(m(sy, sp), cr) - m(cy, sr)],
            [-sp, m(cp, sr), m(cp, cr)]]


def tilt_majorant(ws: float) -> list[float]:
    """The Taylor coefficients c_n (n < TILT_TERMS) of exp(s + W (e^s - 1)), W = ws:
    (n + 1) c_{n+1} = sum_k (k + 1) h_{k+1} c_{n-k}, h = s + W (e^s - 1)'s."""
    h, f = [0.0, 1.0 + ws], ws
    for r in range(2, TILT_TERMS):
        f = f / r
        h.append(f)
    c = [1.0]
    for n in range(TILT_TERMS - 1):
        s = 0.0
        for k in range(n + 1):
            s += (k + 1) * h[k + 1] * c[n - k]
        c.append(s / (n + 1))
    return c


def _tilt_tail(c: list[float], sigma: float, N: int) -> float:
    """sum_{N < n < TILT_TERMS} c_n sigma^n, summed from the top."""
    terms, p = [], 1.0
    for n in range(TILT_TERMS):
        terms.append(c[n] * p)
        p *= sigma
    s = 0.0
    for n in range(TILT_TERMS - 1, N, -1):
        s += terms[n]
    return s


def tilt_reach(c: list[float]) -> list[float]:
    """sigma_N for N <= TILT_DEGREE: the majorant's remainder beyond degree N is <= TILT_TAIL
    for sigma <= sigma_N (bisection, 64 halvings from [0, 1]; the remainder grows with
    sigma), so that an evaluation's degree is a few comparisons."""
    out = []
    for N in range(TILT_DEGREE + 1):
        lo, hi = 0.0, 1.0
        for _ in range(64):
            mid = 0.5 * (lo + hi)
            if _tilt_tail(c, mid, N) <= TILT_TAIL:
                lo = mid
            else:
                hi = mid
        out.append(lo)
    return out


def tilt_degree(reach: list[float], sigma: float) -> int:
    """The first degree N <= TILT_DEGREE with sigma <= sigma_N; -1 if none (re-centre)."""
    for n in range(TILT_DEGREE + 1):
        if sigma <= reach[n]:
            return n
    return -1


TILT_Z_MARGIN = 1.3       # >= e^{1/4}: the groups' weights anywhere in the moments' reach


@lru_cache(maxsize=16)
def _tilt_groups(params: MotorParams):
    """Halbach, per decay group: sum |b_z|, the majorant's coefficients at W_g = |w|max,g
    |s|max, and L_g = int e^{-kappa_g s_z} over the coils' height (wrench.c tilt_groups)."""
    st, wv = _geometry(params), _waves_of(params)
    G = len(wv.kappa)
    amp, wmax = [0.0] * G, [0.0] * G
    for m in range(len(st.w)):
        g = int(wv.group[m])
        amp[g] += abs(float(st.b[m, 2].real))
        ww = 0.0
        for a in range(3):
            ww += math.hypot(st.w[m, a].real, st.w[m, a].imag) * math.hypot(
                st.w[m, a].real, st.w[m, a].imag)
        wmax[g] = max(wmax[g], math.sqrt(ww))
    s_max = wv.s_max
    c, h = float(st.centre[0, 2]), float(st.half[0, 2])
    L = [(math.exp(-kap * (c - h)) - math.exp(-kap * (c + h))) / kap
         for kap in wv.kappa.tolist()]
    return amp, [tilt_majorant(w * s_max) for w in wmax], L, s_max


def tilt_weighted(params: MotorParams, z: float, tau: float) -> list[float]:
    """The majorant's coefficients weighted over the decay groups at height z, the reference
    tilted by tau (|R0_zx| + |R0_zy|): sum_g w+_g c_n(W_g) / sum_g w-_g times TILT_Z_MARGIN,
    w+-_g = sum |b_z| L_g e^{-kappa_g (z -+ tau |s|max)} (a wave's terms, bounded above and
    below; the high waves' e^{-kappa z} makes their large W count little)."""
    amp, cg, L, s_max = _tilt_groups(params)
    kappa = _waves_of(params).kappa.tolist()
    num, den = [0.0] * TILT_TERMS, 0.0
    for g, kap in enumerate(kappa):
        hi = amp[g] * L[g] * math.exp(-kap * (z - tau * s_max))
        den += amp[g] * L[g] * math.exp(-kap * (z + tau * s_max))
        for n in range(TILT_TERMS):
            num[n] += hi * cg[g][n]
    return [TILT_Z_MARGIN * (x / den) for x in num]


def _lambdas(x, n: int):
    """lambda_k(x) = int_{-1}^{1} t^k e^{x t} dt for k <= n, x complex (re, im) arrays: for
    |x| < SERIES the series sum_j x^j / j! 2 / (k + j + 1) (k + j even), else the upward
    recurrence x lambda_k = e^x - (-1)^k e^{-x} - k lambda_{k-1} (its error grows as
    k! / |x|^k, but enters times (|du| / |u|)^k, which is small: docs/physics.md)."""
    small = libm(math.hypot, *x) < SERIES
    out = [[np.empty(x[0].shape), np.empty(x[0].shape)] for _ in range(n + 1)]
    for sel, f in ((~small, _lambdas_recurrence), (small, _lambdas_series)):
        if sel.any():
            lam = f((x[0][sel], x[1][sel]), n)
            for k in range(n + 1):
                out[k][0][sel], out[k][1][sel] = lam[k]
    return out


def _lambdas_series(x, n: int):
    p = [(np.ones(x[0].shape), np.zeros(x[0].shape))]
    for j in range(1, LAMBDA_TERMS + 1):
        p.append(_scale(_INV[j], _mul(p[-1], x)))
    out = []
    for k in range(n + 1):
        acc = (np.zeros(x[0].shape), np.zeros(x[0].shape))
        for j in range(k % 2, LAMBDA_TERMS + 1, 2):
            acc = _add(acc, _scale(2.0 / (k + j + 1), p[j]))
        out.append(acc)
    return out


def _lambdas_recurrence(x, n: int):
    ep, em = _exp(x), _exp((-x[0], -x[1]))
    odd, even = _add(ep, em), _sub(ep, em)
    out = [_div(even, x)]
    for k in range(1, n + 1):
        out.append(_div(_sub(odd if k % 2 else even, _scale(float(k), out[-1])), x))
    return out


def _axis_moments(u, c, h, n: int):
    """t[k] = (1/k!) int_{c-h}^{c+h} s^k e^{u s} ds for k <= n, elementwise: the series of
    j0(u + t) in t, as e^{u c} sum (c t)^j / j! times that of int_{-h}^{h} e^{(u + t) r} dr
    (wrench.c axis_moments)."""
    E = [_exp(_scale(c, u))]
    for j in range(1, n + 1):
        E.append(_scale(c * _INV[j], E[-1]))
    lam = _lambdas(_scale(h, u), n)
    f, ell = h, []
    for k in range(n + 1):
        if k:
            f = f * h * _INV[k]
        ell.append(_scale(f, lam[k]))
    out = []
    for m in range(n + 1):
        acc = (np.zeros(c.shape), np.zeros(c.shape))
        for k in range(m + 1):
            acc = _add(acc, _mul(E[m - k], ell[k]))
        out.append(acc)
    return out


def _node_moments(u, c, weight, n: int):
    """A turn's node across the bundle: weight e^{u c} c^k / k!."""
    E = [_exp(_scale(c, u))]
    for j in range(1, n + 1):
        E.append(_scale(c * _INV[j], E[-1]))
    return [_scale(weight, e) for e in E]


def _coil_moments(st: _Geometry, u0, tu: _Tps):
    """M[b][coil][i] (re, im) arrays (len(tu.exps), 12, 2, W): sum over a coil's segments of
    d_i prod_a t_a[e_b[a]], the coefficients of V_i(u0 + du) = sum_seg d_i int e^{u . s} ds
    in du^{e_b} (u0: 3 (re, im) arrays (W,) of the waves). Every segment spans the coil's
    height (the same z box): M_b = (sum_seg d_i t_0[e_0] t_1[e_1]) t_2[e_2]."""
    n_seg, W, n = len(st.centre), len(u0[0][0]), max(tu.deg)
    assert np.all(st.centre[:, 2] == st.centre[0, 2]) and np.all(st.half[:, 2] == st.half[0, 2])
    t2 = _axis_moments(u0[2], np.full(W, st.centre[0, 2]), np.full(W, st.half[0, 2]), n)
    pairs = [(a, b) for a in range(n + 1) for b in range(n + 1 - a)]
    S = {ab: (np.empty((12, 2, W)), np.empty((12, 2, W))) for ab in pairs}
    step = max(1, 2 ** 15 // n_seg)
    for w0 in range(0, W, step):
        sl = slice(w0, w0 + step)
        shape = (len(u0[0][0][sl]), n_seg)
        t = []
        for a in range(2):
            u = tuple(np.broadcast_to(v[sl][:, None], shape) for v in u0[a])
            c = np.broadcast_to(st.centre[:, a], shape)
            h = np.broadcast_to(st.half[:, a], shape)
            if st.radial is None:
                t.append(_axis_moments(u, c, h, n))
                continue
            node = np.broadcast_to(st.radial == a, shape)
            ta = [[np.empty(shape), np.empty(shape)] for _ in range(n + 1)]
            box = _axis_moments((u[0][~node], u[1][~node]), c[~node], h[~node], n)
            nd = _node_moments((u[0][node], u[1][node]), c[node],
                               np.broadcast_to(st.weight, shape)[node], n)
            for k in range(n + 1):
                for part in (0, 1):
                    ta[k][part][~node], ta[k][part][node] = box[k][part], nd[k][part]
            t.append(ta)
        for ab in pairs:
            p01 = _mul(t[0][ab[0]], t[1][ab[1]])
            for i in (0, 1):
                for part in (0, 1):
                    v = (st.direction[:, i] * p01[part]).reshape(shape[0], 12, st.per_coil)
                    S[ab][part][:, i, sl] = (np.add.accumulate(v, axis=2)[..., -1] + 0.0).T
    Mr, Mi = np.empty((len(tu.exps), 12, 2, W)), np.empty((len(tu.exps), 12, 2, W))
    for b, e in enumerate(tu.exps):
        Mr[b], Mi[b] = _mul(S[e[:2]], t2[e[2]])
    return Mr, Mi


def _tilt_waves(st: _Geometry, tp: _Tps, att, m0: int, m1: int):
    """The mover-frame Gamma of waves m0..m1-1 as TPS in the deviations from att: (re, im)
    arrays (n, 72, W) (wrench.c tilt_wave, one wave at a time there)."""
    D = TILT_DEGREE
    tu = _tps((True, True, True), D + 1)
    R0 = rotation(*att).tolist()
    Rt = _rotation_tps(tp, att)
    w = st.w[m0:m1]
    W, n = len(w), len(tp.exps)
    wc = [(w[:, i].real, w[:, i].imag) for i in range(3)]
    u0 = [(0.0 + R0[0][a] * wc[0][0] + R0[1][a] * wc[1][0] + R0[2][a] * wc[2][0],
           0.0 + R0[0][a] * wc[0][1] + R0[1][a] * wc[1][1] + R0[2][a] * wc[2][1])
          for a in range(3)]
    u = []                                   # u = u0 + (R - R0)^T w, TPS (n, W)
    for a in range(3):
        ur, ui = np.zeros((n, W)), np.zeros((n, W))
        for i in range(3):
            dR = Rt[i][a].copy()
            dR[0] = 0.0
            ur += dR[:, None] * wc[i][0]
            ui += dR[:, None] * wc[i][1]
        ur[0], ui[0] = u0[a]
        u.append((ur, ui))
    du = [(np.concatenate([np.zeros((1, W)), ur[1:]]), np.concatenate([np.zeros((1, W)),
                                                                        ui[1:]]))
          for ur, ui in u]
    one = (np.zeros((n, W)), np.zeros((n, W)))
    one[0][0] = 1.0
    P = [one]                                # du^{e_b}, |e_b| <= D
    for b in range(1, tu.upto[D]):
        P.append(_tps_mul(tp, P[tu.parent[b]], du[tu.var[b]]))
    Mr, Mi = _coil_moments(st, u0, tu)
    # V_i = sum_b M_b du^b; T_ij = dV_i/du_j = sum_b (b_j + 1) M_{b + e_j} du^b
    shape = (n, 12, 2, W)
    V = (np.zeros(shape), np.zeros(shape))
    T = [(np.zeros(shape), np.zeros(shape)) for _ in range(3)]
    for g in range(n):
        for b in range(tu.upto[tp.deg[g]]):
            pr, pi = P[b][0][g], P[b][1][g]
            V[0][g] += Mr[b] * pr - Mi[b] * pi
            V[1][g] += Mr[b] * pi + Mi[b] * pr
            for j in range(3):
                bj, f = tu.plus[b][j], float(tu.exps[b][j] + 1)
                mr, mi = f * Mr[bj], f * Mi[bj]
                T[j][0][g] += mr * pr - mi * pi
                T[j][1][g] += mr * pi + mi * pr
    ux = [tuple(np.broadcast_to(p[:, None, :], (n, 12, W)) for p in u[a]) for a in range(3)]
    Vx, Vy = ((V[0][:, :, i], V[1][:, :, i]) for i in (0, 1))
    Tc = [[(T[j][0][:, :, i], T[j][1][:, :, i]) for j in range(3)] for i in (0, 1)]
    mul = partial(_tps_mul, tp)
    tr = _add(Tc[0][0], Tc[1][1])
    Tu = [_add(_add(mul(Tc[i][0], ux[0]), mul(Tc[i][1], ux[1])), mul(Tc[i][2], ux[2]))
          for i in (0, 1)]
    sf = st.scale * (st.b[m0:m1, 2].real / st.w[m0:m1, 2].real)
    out = [_scale(sf, mul(Vy, ux[2])), _scale(-sf, mul(Vx, ux[2])),
           _scale(sf, _sub(mul(Vx, ux[1]), mul(Vy, ux[0]))),
           _scale(sf, _sub(Tu[0], mul(ux[0], tr))), _scale(sf, _sub(Tu[1], mul(ux[1], tr))),
           _scale(-sf, mul(ux[2], tr))]
    return (np.stack([o[0] for o in out], axis=1).reshape(n, 72, W),
            np.stack([o[1] for o in out], axis=1).reshape(n, 72, W))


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
        self.free_angles = (False, False, False)   # set by the owner: roll, pitch, yaw free
        self._tilt_c = tilt_reach(tilt_majorant(self._wv.ws))
        self._tilt = None             # (attitude, (x, y), free, tables) of the reference
        self._tilt_A = None           # (n_groups, n, 72): per decay group, TPS in the angles
        self._tilt_z = None
        self._tilt_B = None           # Halbach: A's z moments at _tilt_z (MOMENTS + 1, n, 72)
        self._tilt_C = None           # Halbach: the weighted majorant's reach at _tilt_z
        self.tilt_degree = -1         # the last evaluation's degree (-1: none)
        self.tilt_builds = 0          # references built
        self._tilt_Di_builds, self._tilt_Di_i, self._tilt_Di = -1, None, []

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

    # -- the tilting basis ---------------------------------------------------------------
    def _tilt_usable(self) -> bool:
        return self.xy_held and any(self.free_angles) and len(self._wv.kappa) <= TILT_GROUPS

    def _tilt_build(self, q) -> None:
        """The reference at q's attitude and plane: per decay group, the plane's mover-frame
        Gamma as TPS in the free angles' deviations (wrench.c tilt_build)."""
        att = (float(q[3]), float(q[4]), float(q[5]))
        free = tuple(bool(f) for f in self.free_angles)
        tp = _tps(free, TILT_DEGREE)
        st, wv = _geometry(self.params), self._wv
        er, ei = _plane_phases(wv, self._k, float(q[0]), float(q[1]))
        A = np.zeros((len(wv.kappa), len(tp.exps), 72))
        for m0 in range(0, self.n_waves, _TILT_CHUNK):
            m1 = min(m0 + _TILT_CHUNK, self.n_waves)
            Gr, Gi = _tilt_waves(st, tp, att, m0, m1)
            for m in range(m0, m1):          # each group's waves in order, as wrench.c
                A[wv.group[m]] += er[m] * Gr[:, :, m - m0] - ei[m] * Gi[:, :, m - m0]
        self._tilt = (att, (float(q[0]), float(q[1])), free, tp)
        self._tilt_A, self._tilt_z, self._tilt_B = A, None, None
        self.tilt_builds += 1

    def _tilt_moments(self, z: float) -> None:
        """B_r = sum_g e^{-kappa_g z} (-kappa_g)^r A_g, r <= MOMENTS, z_ref = z."""
        kappa, A = self._wv.kappa, self._tilt_A
        c = libm(math.exp, -kappa * z)
        B = np.zeros((MOMENTS + 1,) + A.shape[1:])
        for r in range(MOMENTS + 1):
            for g in range(len(kappa)):
                B[r] += c[g] * A[g]
            c = c * -kappa
        R0 = rotation(*self._tilt[0]).tolist()
        self._tilt_C = tilt_reach(tilt_weighted(self.params, z, abs(R0[2][0]) + abs(R0[2][1])))
        self._tilt_z, self._tilt_B = z, B

    def _tilt_prepare(self, q) -> list[float]:
        """The reference (built or moved as needed) and the monomials of q's deviations to
        the evaluation's degree (wrench.c tilt_prepare)."""
        att = (float(q[3]), float(q[4]), float(q[5]))
        free = tuple(bool(f) for f in self.free_angles)
        t = self._tilt
        if t is None or t[1] != (float(q[0]), float(q[1])) or t[2] != free or any(
                not free[v] and att[v] != t[0][v] for v in range(3)):
            self._tilt_build(q)
            t = self._tilt
        z = float(q[2])
        halbach = self.n_waves != 2
        if halbach and (self._tilt_B is None or not self._wv.kappa_max * abs(
                z - self._tilt_z) <= DECAY_SERIES):
            self._tilt_moments(z)
        d = [att[v] - t[0][v] for v in range(3)]
        sigma = 0.0
        for v in range(3):
            if free[v]:
                sigma += abs(d[v])
        N = tilt_degree(self._tilt_C if halbach else self._tilt_c, sigma)
        if N < 0:                                    # beyond the series: re-centre
            self._tilt_build(q)
            if halbach:
                self._tilt_moments(z)
            t, d, N = self._tilt, [0.0, 0.0, 0.0], 0
        self.tilt_degree = N
        tp = t[3]
        mono = [1.0]
        for g in range(1, tp.upto[N]):
            mono.append(mono[tp.parent[g]] * d[tp.var[g]])
        return mono

    def tilt_held(self) -> bool:
        """The first harmonic's tilting basis in use: then tilt_wrench(q, i) = Gamma(q) i."""
        return self._tilt_usable() and self.n_waves == 2

    def tilt_wrench(self, q, i) -> np.ndarray:
        """Gamma(q) i from the tilting basis contracted with i once per reference and
        currents (wrench.c wrench_model_tilt_wrench)."""
        mono = self._tilt_prepare(q)
        i = [float(x) for x in i]
        if self._tilt_Di_builds != self.tilt_builds or self._tilt_Di_i != i:
            self._tilt_Di_builds, self._tilt_Di_i, self._tilt_Di = self.tilt_builds, i, []
        for a in range(len(self._tilt_Di), len(mono)):     # D_a = A_a i, the monomials in use
            row = self._tilt_A[0][a].tolist()
            D = []
            for k in range(6):
                s = 0.0
                for c in range(12):
                    s += row[k * 12 + c] * i[c]
                D.append(s)
            self._tilt_Di.append(D)
        ez = math.exp(-self._k * float(q[2]))
        m = []
        for k in range(6):
            s = 0.0
            for a, mg in enumerate(mono):
                s += mg * self._tilt_Di[a][k]
            m.append(ez * s)
        R = rotation(float(q[3]), float(q[4]), float(q[5])).tolist()
        out = []
        for blk in (0, 3):
            for r in range(3):
                s = 0.0
                for j in range(3):
                    s += R[r][j] * m[blk + j]
                out.append(s)
        return np.array(out)

    def _matrix_tilt(self, q) -> np.ndarray:
        mono = self._tilt_prepare(q)
        att = (float(q[3]), float(q[4]), float(q[5]))
        z = float(q[2])
        halbach = self.n_waves != 2
        if not halbach:                              # one decay group: exp(-k z) itself
            acc = np.zeros(72)
            for g, mg in enumerate(mono):
                acc += mg * self._tilt_A[0][g]
            G = math.exp(-self._k * z) * acc
        else:
            dz = z - self._tilt_z
            nz = 0 if dz == 0.0 else min(series_degree(self._wv.kappa_max * abs(dz)), MOMENTS)
            C = []
            for r in range(nz + 1):
                acc = np.zeros(72)
                for g, mg in enumerate(mono):
                    acc += mg * self._tilt_B[r][g]
                C.append(acc)
            G = C[nz]
            for r in range(nz - 1, -1, -1):
                G = C[r] + (dz * _INV[r + 1]) * G
        G = G.reshape(6, 12)
        R = rotation(*att).tolist()
        out = np.empty((6, 12))
        for blk in (0, 3):                           # world axes: blockdiag(R, R)
            for i in range(3):
                out[blk + i] = 0.0 + R[i][0] * G[blk] + R[i][1] * G[blk + 1] \
                    + R[i][2] * G[blk + 2]
        return out

    def matrix(self, pose) -> np.ndarray:
        if self._tilt_usable():
            return self._matrix_tilt(pose)
        self.basis(pose[3:6])
        if self.n_waves != 2:
            return self._matrix_halbach(pose)
        k = self._k
        ez = math.exp(-k * pose[2])
        kx, ky = k * pose[0], k * pose[1]
        ph = (ez * math.cos(kx), ez * math.sin(kx), ez * math.cos(ky), ez * math.sin(ky))
        return vec_mat(ph, self._Gr).reshape(6, 12)
