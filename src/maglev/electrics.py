"""Coil electrics: inductances from the coil geometry, and a current amplifier with a real
current loop.

Inductance. A coil is n nested rectangular turns filling two bundles of width c and
thickness h: the turn at radial offset d in (-c/2, c/2) and height z in (0, h) is the
rectangle of half-widths s/2 + d (across the sides) and L/2 + d (along them), s the side
spacing (the bars of geometry.py are these turns lumped). The cross-section is cut into
nr x nz cells, each a rectangular filament loop carrying n/(nr nz) turns; the inductance is
Neumann's double integral summed over every pair of loops,
    L = (n / N)^2 sum_{P, Q} M(P, Q),
where the mutual inductance of two loops is the sum over their parallel straight segments of
the closed form for parallel filaments (perpendicular segments add nothing):
    M_par = mu0/(4 pi) [G(a2 - b1) - G(a1 - b1) - G(a2 - b2) + G(a1 - b2)],
    G(u) = u asinh(u / d) - sqrt(u^2 + d^2),
for filaments on [a1, a2] and [b1, b2] of one axis at distance d. A loop's segment with
itself (d = 0) takes the geometric mean distance (GMD) of its cell's rectangle instead
(Maxwell's method), and so does a pair of cells of two coils that coincide in space.

Current loop (`CurrentLoop`): per coil a discrete PI controller updated at `loop_rate`
(u = clamp(Kp err + x, +-U_max), x += Ki dt err only when that does not deepen a
saturation: conditional-integration anti-windup), the coil's R-L (with the mutual
inductances of its unit) integrated over each loop period with u held by the trapezoidal
(Crank-Nicolson) rule
    (Lm/dt + R/2) i_{k+1} = (Lm/dt - R/2) i_k + u_k - e_k,
which makes the discrete energy balance exact: with i_m = (i_k + i_{k+1})/2,
    dt u.i_m = dt R i_m^2 + (1/2 i'Lm i)_{k+1} - (1/2 i'Lm i)_k + dt e.i_m.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .fixedla import dot, mat_vec
from .noise import STREAMS, ErrorStream
from .params import MotorParams

MU0 = 4e-7 * math.pi            # [H/m] (the SI value before 2019; 1e-9 relative to today's)
MAXWELL_SQUARE_GMD = 0.44705    # GMD of a square of side a with itself, / a (Maxwell)
AMPLIFIERS = ("ideal", "current_loop")


# --- inductance -------------------------------------------------------------------------------
def _G(u, d):
    return u * np.arcsinh(u / d) - np.sqrt(u * u + d * d)


def parallel_mutual(a1, a2, b1, b2, d):
    """Mutual inductance [H] of two parallel straight filaments on [a1, a2] and [b1, b2] of
    one axis, at distance d > 0 (broadcasts), currents in the same direction."""
    return MU0 / (4 * math.pi) * (_G(a2 - b1, d) - _G(a1 - b1, d) - _G(a2 - b2, d)
                                  + _G(a1 - b2, d))


@lru_cache(maxsize=64)
def rectangle_gmd(a: float, b: float) -> float:
    """Geometric mean distance of an a x b rectangle from itself [m]:
    ln GMD = 4/(a^2 b^2) int_0^a int_0^b (a - u)(b - v) ln sqrt(u^2 + v^2) du dv
    (the four-fold mean of ln r reduced to the distribution of the separation)."""
    from scipy.integrate import dblquad

    val, _ = dblquad(lambda v, u: (a - u) * (b - v) * 0.5 * math.log(u * u + v * v),
                     0.0, a, 0.0, b, epsabs=0.0, epsrel=1e-12)
    return math.exp(4.0 * val / (a * a * b * b))


def _cells(params: MotorParams, nr: int, nz: int):
    c, h = params.c_bundle, params.h_coil
    d = -c / 2 + (np.arange(nr) + 0.5) * c / nr
    z = (np.arange(nz) + 0.5) * h / nz
    dd, zz = np.meshgrid(d, z, indexing="ij")
    return dd.ravel(), zz.ravel()


def loops_mutual(params: MotorParams, offset: float = 0.0, nr: int = 12, nz: int = 10) -> float:
    """Mutual inductance [H] between a coil and the same coil moved by `offset` along the
    axis across its sides (0: the self-inductance), summed over nested filament loops."""
    n = params.n_turns
    s, L = params.side_spacing, params.L_side
    d, z = _cells(params, nr, nz)
    a = s / 2 + d                                # half-width across the sides, per loop
    b = L / 2 + d                                # half-length along the sides
    gmd = rectangle_gmd(params.c_bundle / nr, params.h_coil / nz)
    P, Q = np.meshgrid(np.arange(len(d)), np.arange(len(d)), indexing="ij")
    aP, bP, zP = a[P], b[P], z[P]
    aQ, bQ, zQ = a[Q], b[Q], z[Q]
    dz2 = (zP - zQ) ** 2
    tiny = 1e-9 * params.c_bundle
    total = 0.0
    for p in (1.0, -1.0):
        for q in (1.0, -1.0):
            # sides (along y) at x = p aP and offset + q aQ; currents p and q along +y
            dist = np.sqrt((p * aP - (offset + q * aQ)) ** 2 + dz2)
            dist = np.where(dist < tiny, gmd, dist)
            total += p * q * parallel_mutual(-bP, bP, -bQ, bQ, dist).sum()
            # end turns (along x) at y = p bP and q bQ; currents -p and -q along +x
            dist = np.sqrt((p * bP - q * bQ) ** 2 + dz2)
            dist = np.where(dist < tiny, gmd, dist)
            total += p * q * parallel_mutual(-aP, aP, offset - aQ, offset + aQ, dist).sum()
    return float(total) * (n / len(d)) ** 2


def coil_inductance(params: MotorParams, nr: int = 12, nz: int = 10) -> float:
    """Self-inductance of one coil [H] (nested turns, GMD self terms)."""
    return loops_mutual(params, 0.0, nr, nz)


def unit_inductance_matrix(params: MotorParams, nr: int = 12, nz: int = 10) -> np.ndarray:
    """The 3 x 3 inductance matrix [H] of the coils of one unit (pitch 4 tau/3 along the
    thrust axis): [[L, M1, M2], [M1, L, M1], [M2, M1, L]]."""
    pitch = 4 * params.tau / 3
    L = coil_inductance(params, nr, nz)
    M1 = loops_mutual(params, pitch, nr, nz)
    M2 = loops_mutual(params, 2 * pitch, nr, nz)
    return np.array([[L, M1, M2], [M1, L, M1], [M2, M1, L]])


def inductance_matrix(L: float, M_adjacent: float = 0.0, M_outer: float = 0.0,
                      coupling=None) -> np.ndarray:
    """The 12 x 12 inductance matrix of the mover: each unit's [[L, M1, M2], ...] block, plus
    the coupling between units (unit_coupling) when given (else none: the paper's)."""
    block = np.array([[L, M_adjacent, M_outer], [M_adjacent, L, M_adjacent],
                      [M_outer, M_adjacent, L]], dtype=float)
    out = np.zeros((12, 12))
    for u in range(4):
        out[3 * u:3 * u + 3, 3 * u:3 * u + 3] = block
    if coupling is not None:
        out = out + np.asarray(coupling, float)
    return out


# --- coupling between units (option M_units) ------------------------------------------------
# Written with libm on scalars, in the C flavour's order (models/native/src/electrics.c): the
# matrix enters the step, so its bits must not depend on numpy's SIMD dispatch. Units are
# 40 mm and more apart against an 8.8 x 7.4 mm bundle: 6 x 5 cells give the coupling within
# 0.2 % of 12 x 10 (A3-B3: -24.30 against -24.35 uH; tests/test_physics_coupling.py).
COUPLING_CELLS = (6, 5)


def _G0(u: float, d: float) -> float:
    """G(u) of parallel_mutual; for d = 0 (collinear filaments, disjoint: they belong to
    different units) its limit less the -|u| ln d that cancels in the four-term sum."""
    if d == 0.0:
        a = abs(u)
        return a * math.log(2.0 * a) - a
    return u * math.asinh(u / d) - math.sqrt(u * u + d * d)


def _parallel(a1: float, a2: float, b1: float, b2: float, d: float) -> float:
    """parallel_mutual / (mu0 / 4 pi) on scalars."""
    return _G0(a2 - b1, d) - _G0(a1 - b1, d) - _G0(a2 - b2, d) + _G0(a1 - b2, d)


def coil_loops(params: MotorParams, nr: int, nz: int) -> list[list[tuple]]:
    """Per coil (COILS order) its filament loops (cx, cy, hx, hy, z): the nested turns of the
    bundle's nr x nz cells as rectangles of half sides hx, hy about the coil centre, at
    height z, current counter-clockwise (as geometry.mover_turns)."""
    from .geometry import unit_centres

    c, h, s, L = params.c_bundle, params.h_coil, params.side_spacing, params.L_side
    pitch = 4 * params.tau / 3
    out = []
    for unit, (ux, uy) in unit_centres(params).items():
        along_y = unit in "AC"          # straight sides along y
        for j in (1, 2, 3):
            off = (j - 2) * pitch
            cx, cy = (ux + off, uy) if along_y else (ux, uy + off)
            loops = []
            for r in range(nr):
                d = -c / 2 + (r + 0.5) * c / nr
                a, b = s / 2 + d, L / 2 + d        # across and along the sides
                hx, hy = (a, b) if along_y else (b, a)
                for k in range(nz):
                    loops.append((cx, cy, hx, hy, (k + 0.5) * h / nz))
            out.append(loops)
    return out


def loops_pair_sum(P, Q) -> float:
    """sum over the loops of P and Q of their Neumann mutual / (mu0 / 4 pi): the parallel
    sides of two counter-clockwise rectangles (perpendicular ones add nothing)."""
    total = 0.0
    for px, py, hxp, hyp, zp in P:
        for qx, qy, hxq, hyq, zq in Q:
            dz = zp - zq
            for s1 in (1.0, -1.0):
                for s2 in (1.0, -1.0):
                    dx = (px + s1 * hxp) - (qx + s2 * hxq)       # sides along y
                    total += s1 * s2 * _parallel(py - hyp, py + hyp, qy - hyq, qy + hyq,
                                                 math.sqrt(dx * dx + dz * dz))
                    dy = (py + s1 * hyp) - (qy + s2 * hyq)       # sides along x
                    total += s1 * s2 * _parallel(px - hxp, px + hxp, qx - hxq, qx + hxq,
                                                 math.sqrt(dy * dy + dz * dz))
    return total


@lru_cache(maxsize=8)
def unit_coupling(params: MotorParams, nr: int = COUPLING_CELLS[0],
                  nz: int = COUPLING_CELLS[1]) -> tuple[tuple[float, ...], ...]:
    """The mutual inductances between coils of different units [H], 12 x 12 (COILS order),
    zero within a unit (there L_coil, M_adjacent, M_outer apply): Neumann's integral over
    every pair of the coils' filament loops, (n / N)^2 times their sum."""
    loops = coil_loops(params, nr, nz)
    scale = MU0 / (4 * math.pi) * (params.n_turns / (nr * nz)) ** 2
    M = [[0.0] * 12 for _ in range(12)]
    for j in range(12):
        for k in range(j + 1, 12):
            if j // 3 != k // 3:
                M[j][k] = M[k][j] = scale * loops_pair_sum(loops[j], loops[k])
    return tuple(tuple(r) for r in M)


def positive_definite(A) -> bool:
    """Cholesky in index order (the C flavour's): every pivot > 0."""
    n = len(A)
    low = [[0.0] * n for _ in range(n)]
    for j in range(n):
        s = A[j][j]
        for k in range(j):
            s -= low[j][k] * low[j][k]
        if not s > 0:
            return False
        low[j][j] = math.sqrt(s)
        for i in range(j + 1, n):
            t = A[i][j]
            for k in range(j):
                t -= low[i][k] * low[j][k]
            low[i][j] = t / low[j][j]
    return True


def invert(A) -> list[list[float]]:
    """A^-1 by Gauss-Jordan elimination with partial pivoting (the first largest |pivot|),
    in the C flavour's order."""
    n = len(A)
    M = [list(map(float, r)) for r in A]
    inv = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
    for c in range(n):
        piv = c
        for r in range(c + 1, n):
            if abs(M[r][c]) > abs(M[piv][c]):
                piv = r
        M[c], M[piv] = M[piv], M[c]
        inv[c], inv[piv] = inv[piv], inv[c]
        p = M[c][c]
        for j in range(n):
            M[c][j] /= p
            inv[c][j] /= p
        for r in range(n):
            f = M[r][c]
            if r != c and f != 0.0:
                for j in range(n):
                    M[r][j] -= f * M[c][j]
                    inv[r][j] -= f * inv[c][j]
    return inv


# --- current loop -----------------------------------------------------------------------------
def loop_gains(L_hat: float, R_hat: float, bandwidth: float) -> tuple[float, float]:
    """(Kp [V/A], Ki [V/(A s)]) of a PI whose zero cancels the coil's pole R/L: the open
    loop is then w_bw/s and the closed loop first order, i/i_cmd = w_bw/(s + w_bw)."""
    w = 2 * math.pi * bandwidth
    return w * L_hat, w * R_hat


def check_loop_options(L: float, M_adjacent: float, M_outer: float, loop_rate: float,
                       bandwidth: float, U_max: float, gain_err: float, offset_err: float,
                       noise_rms: float, noise_bandwidth: float) -> None:
    """ValueError naming the first bad parameter of the current-loop amplifier."""
    L, M_adjacent, M_outer, loop_rate, bandwidth, U_max, gain_err, offset_err, noise_rms, \
        noise_bandwidth = map(float, (L, M_adjacent, M_outer, loop_rate, bandwidth, U_max,
                                      gain_err, offset_err, noise_rms, noise_bandwidth))
    for name, v in (("L_coil", L), ("loop_rate", loop_rate), ("loop_bandwidth", bandwidth),
                    ("U_max", U_max), ("noise_bandwidth", noise_bandwidth)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"parameter {name} = {v!r} must be a finite number > 0 "
                             "(amplifier = current_loop)")
    for name, v in (("M_adjacent", M_adjacent), ("M_outer", M_outer)):
        if not math.isfinite(v):
            raise ValueError(f"parameter {name} = {v!r} is not a finite number")
    # the unit's matrix must be positive definite (a passive coil set): leading minors
    if not (L * L - M_adjacent * M_adjacent > 0
            and (L - M_outer) * (L * (L + M_outer) - 2 * M_adjacent * M_adjacent) > 0):
        raise ValueError(f"parameter M_adjacent = {M_adjacent!r} and M_outer = {M_outer!r} "
                         f"must make the unit's inductance matrix positive definite "
                         f"(L_coil = {L!r})")
    for name, v in (("gain_err", gain_err), ("offset_err", offset_err),
                    ("noise_rms", noise_rms)):
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"parameter {name} = {v!r} must be a finite number >= 0")
    if not bandwidth < loop_rate / 2:
        raise ValueError(f"parameter loop_bandwidth = {bandwidth!r} must be below half the "
                         f"loop_rate = {loop_rate!r}")


def check_mover_inductance(Lm) -> None:
    """ValueError unless the 12 x 12 matrix with the units' coupling is positive definite."""
    if not positive_definite(Lm):
        raise ValueError("parameter M_units = true: the mover's inductance matrix (L_coil, "
                         "M_adjacent, M_outer and the coupling between units) is not positive "
                         "definite")


class CurrentLoop:
    """Twelve PI current loops on the coils' R-L, with supply limit and sensing errors.

    Sensed current i_s = (1 + g_j) i + o_j + n_j: g_j, o_j gaussian (standard deviations
    gain_err, offset_err [A]) drawn once per coil; n_j first-order filtered white noise of
    rms noise_rms and bandwidth noise_bandwidth (an AR(1) sequence at the loop rate,
    n <- a n + rms sqrt(1 - a^2) w, a = exp(-2 pi f dt), started stationary), so the
    delivered current settles at (i_cmd - o_j - n_j)/(1 + g_j). Gains from L_hat = L,
    R_hat = R20 (the amplifier is tuned to the nominal coil; `loop_gains`).
    """

    def __init__(self, L: float, R20: float, M_adjacent: float = 0.0, M_outer: float = 0.0,
                 loop_rate: float = 100e3, bandwidth: float = 2e3, U_max: float = 48.0,
                 gain_err: float = 0.0, offset_err: float = 0.0, noise_rms: float = 0.0,
                 noise_bandwidth: float = 20e3, seed: int = 0, coupling=None):
        check_loop_options(L, M_adjacent, M_outer, loop_rate, bandwidth, U_max, gain_err,
                           offset_err, noise_rms, noise_bandwidth)
        self.Lm = inductance_matrix(L, M_adjacent, M_outer, coupling)
        self._block = self.Lm[:3, :3].tolist()
        # with the coupling between units: one 12 x 12 system instead of four 3 x 3 ones
        self._full = self.Lm.tolist() if coupling is not None else None
        if self._full is not None:
            check_mover_inductance(self._full)
        self.loop_rate, self.U_max = float(loop_rate), float(U_max)
        self.Kp, self.Ki = loop_gains(L, R20, bandwidth)
        self.gain = ErrorStream(gain_err, "gaussian", seed, 12, STREAMS["amp_gain"]).draw().copy()
        self.offset = ErrorStream(offset_err, "gaussian", seed, 12,
                                  STREAMS["amp_offset"]).draw().copy()
        self.noise_rms, self.noise_bw = float(noise_rms), float(noise_bandwidth)
        self._white = ErrorStream(1.0 if noise_rms > 0 else 0.0, "gaussian", seed, 12,
                                  STREAMS["amp_noise"])
        self.noise = self.noise_rms * self._white.draw()
        self.x = np.zeros(12)              # integrator states [V]
        self.i = np.zeros(12)              # coil currents [A]
        self.u = np.zeros(12)              # voltage applied over the last loop period [V]
        self._dt = self._noise_dt = None

    def substeps(self, h: float) -> int:
        return max(1, round(h * self.loop_rate))

    def _prepare_full(self, dt: float, R: np.ndarray):
        """The trapezoidal step's 12 x 12 A = Lm/dt + R/2 (inverted) and B = Lm/dt - R/2."""
        A = [[0.0] * 12 for _ in range(12)]
        B = [[0.0] * 12 for _ in range(12)]
        Rl = R.tolist()
        for k in range(12):
            for m in range(12):
                lm = self._full[k][m] / dt
                r = Rl[k] / 2 if k == m else 0.0
                A[k][m] = lm + r
                B[k][m] = lm - r
        self._Ainv, self._B = invert(A), B
        self._dt, self._R = dt, R.copy()

    def _prepare(self, dt: float, R: np.ndarray):
        """The trapezoidal step's matrices for a period dt and resistances R (12,): per unit
        A = Lm/dt + R/2, B = Lm/dt - R/2, and A's inverse by cofactors (the C flavour
        computes the same expressions)."""
        Ainv, B = [[0.0] * 3 for _ in range(12)], [[0.0] * 3 for _ in range(12)]
        block, Rl = self._block, R.tolist()
        for u in range(4):
            a = [[0.0] * 3 for _ in range(3)]
            for k in range(3):
                for m in range(3):
                    lm = block[k][m] / dt
                    r = Rl[3 * u + k] / 2 if k == m else 0.0
                    a[k][m] = lm + r
                    B[3 * u + k][m] = lm - r
            c = [[a[1][1] * a[2][2] - a[1][2] * a[2][1], a[1][2] * a[2][0] - a[1][0] * a[2][2],
                  a[1][0] * a[2][1] - a[1][1] * a[2][0]],
                 [a[0][2] * a[2][1] - a[0][1] * a[2][2], a[0][0] * a[2][2] - a[0][2] * a[2][0],
                  a[0][1] * a[2][0] - a[0][0] * a[2][1]],
                 [a[0][1] * a[1][2] - a[0][2] * a[1][1], a[0][2] * a[1][0] - a[0][0] * a[1][2],
                  a[0][0] * a[1][1] - a[0][1] * a[1][0]]]
            det = a[0][0] * c[0][0] + a[0][1] * c[0][1] + a[0][2] * c[0][2]
            for k in range(3):
                for m in range(3):
                    Ainv[3 * u + k][m] = c[m][k] / det       # inverse = adjugate / det
        self._Ainv, self._B = Ainv, B
        self._dt, self._R = dt, R.copy()

    def control(self, i_cmd: np.ndarray, dt: float) -> np.ndarray:
        """The PI's voltage for the next period (from the current sensed now); advances the
        integrator and the sensor noise."""
        sensed = (1.0 + self.gain) * self.i + self.offset + self.noise
        err = i_cmd - sensed
        v = self.Kp * err + self.x
        u = np.clip(v, -self.U_max, self.U_max)
        # conditional integration: hold the integrator while it would deepen a saturation
        grow = ~(((v > self.U_max) & (err > 0)) | ((v < -self.U_max) & (err < 0)))
        self.x = np.where(grow, self.x + self.Ki * dt * err, self.x)
        if self.noise_rms > 0:
            if self._noise_dt != dt:
                self._a = math.exp(-2 * math.pi * self.noise_bw * dt)
                self._b = self.noise_rms * math.sqrt(-math.expm1(-4 * math.pi * self.noise_bw
                                                                 * dt))
                self._noise_dt = dt
            self.noise = self._a * self.noise + self._b * self._white.draw()
        return u

    def coil_step(self, u: np.ndarray, emf: np.ndarray, dt: float, R: np.ndarray) -> np.ndarray:
        """Advance the coil currents over dt with u and e held; returns i_m, the period's
        mean current (trapezoidal rule)."""
        if self._full is not None:
            return self._coil_step_full(u, emf, dt, R)
        if self._dt != dt or not np.array_equal(self._R, R):
            self._prepare(dt, R)
        i, Ai, B = self.i.tolist(), self._Ainv, self._B
        rhs = [0.0] * 12
        for u_ in range(4):
            i0, i1, i2 = i[3 * u_], i[3 * u_ + 1], i[3 * u_ + 2]
            for k in range(3):
                j = 3 * u_ + k
                rhs[j] = B[j][0] * i0 + B[j][1] * i1 + B[j][2] * i2 + float(u[j]) - float(emf[j])
        new = [0.0] * 12
        for u_ in range(4):
            r0, r1, r2 = rhs[3 * u_], rhs[3 * u_ + 1], rhs[3 * u_ + 2]
            for k in range(3):
                j = 3 * u_ + k
                new[j] = Ai[j][0] * r0 + Ai[j][1] * r1 + Ai[j][2] * r2
        i_new = np.array(new)
        i_m = 0.5 * (self.i + i_new)
        self.i = i_new
        self.u = np.array(u, float)
        return i_m

    def _coil_step_full(self, u, emf, dt, R) -> np.ndarray:
        if self._dt != dt or not np.array_equal(self._R, R):
            self._prepare_full(dt, R)
        i, Ai, B = self.i.tolist(), self._Ainv, self._B
        ul, el = np.asarray(u, float).tolist(), np.asarray(emf, float).tolist()
        rhs = [dot(B[j], i) + ul[j] - el[j] for j in range(12)]
        i_new = np.array([dot(Ai[j], rhs) for j in range(12)])
        i_m = 0.5 * (self.i + i_new)
        self.i = i_new
        self.u = np.array(u, float)
        return i_m

    def magnetic_energy(self) -> float:
        return 0.5 * dot(self.i.tolist(), mat_vec(self.Lm, self.i).tolist())

    def inductance_inverse(self) -> list[list[float]]:
        """Lm^-1 (12 x 12; Gauss-Jordan as `invert`: zero across the units unless they
        are coupled), for `current_rate`."""
        return invert(self.Lm.tolist())


def current_rate(Linv, i, u, emf, R) -> list[float]:
    """di/dt = Lm^-1 (u - e - R i) (12,): the coils' R-L equation that
    CurrentLoop.coil_step integrates by the trapezoidal rule, as a right-hand side (the plant
    as Model Exchange, plant_me.py); each row summed in column order."""
    v = [float(u[j]) - float(emf[j]) - R[j] * i[j] for j in range(12)]
    return [dot(Linv[j], v) for j in range(12)]
