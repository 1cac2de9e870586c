"""6-DOF rigid mover over the stator: Newton-Euler with held DOFs, RK4, unilateral contact.

Generalised coordinates q = (x, y, z, roll, pitch, yaw) (ZYX Euler), velocities qd = dq/dt.
The twist is (v, omega) with omega = E(angles) (roll_dot, pitch_dot, yaw_dot). A held DOF is
an ideal servo: q_i and qd_i stay put and the constraint force does whatever is needed; the
free DOFs follow the projected equations M_ff qdd_f = (J^T (wrench + gravity - bias))_f.

Contact: the stator surface is z = 0 for the mover origin (the centre of the coils' bottom
face). Resting on the surface holds z; lift-off happens when the free z acceleration is
positive; a touchdown is located inside the integration step (root of the RK4 step map) and
its speed recorded.

Mass properties and corner contact (options, Body.com and Body.foot; the defaults 0 keep
the model above bit for bit): the centre of mass sits at `com` (mover frame) from the origin,
the inertia is about it, gravity acts there. With rotations free the Newton-Euler equations
about the origin are
    [m 1, -m [c]x; m [c]x, I_O] (a_O, omega_dot) = (F + m g_vec - m w x (w x c),
                                                    T + c x m g_vec - w x I_O w),
c = R com, I_O = I_c + m (|c|^2 1 - c c^T), projected on the free coordinates as before.
The footprint (half-sizes `foot`) touches the stator with its four bottom corners: frictionless
unilateral contacts, Newton impacts with restitution and resting contacts, both solved as a
small linear complementarity problem by enumeration of the active corners.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .fixedla import mat_vec, vec_mat
from .params import MotorParams
from .wrench import WrenchModel, rotation

REST_SPEED = 1e-6  # [m/s] a bounce slower than this comes to rest
FREE, STICK, SLIP = 0, 1, 2   # friction mode of a pass: none (airborne, frictionless), ...


@dataclass(frozen=True)
class Body:
    m: float
    g: float
    inertia: tuple[float, float, float]    # principal moments in the mover frame [kg m^2]
    free: tuple[bool, ...]                 # per DOF x y z roll pitch yaw
    restitution: float = 0.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)  # centre of mass, mover frame [m]
    foot: tuple[float, float] = (0.0, 0.0)   # half-sizes of the bottom face [m]; 0: the origin
    mu_static: float = 0.0                 # Coulomb friction at the contact(s); 0: frictionless
    mu_kinetic: float = 0.0

    def __post_init__(self):
        if len(self.free) != 6:
            raise ValueError(f"free must have 6 flags, got {len(self.free)}")
        if not (0.0 <= self.restitution <= 1.0):
            raise ValueError(f"parameter restitution = {self.restitution!r} must be in [0, 1]")
        for name, v in zip(("com_x", "com_y", "com_z"), self.com, strict=True):
            if not math.isfinite(v):
                raise ValueError(f"parameter {name} = {v!r} must be a finite number")
        for name, v in zip(("foot_x", "foot_y"), self.foot, strict=True):
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"parameter {name} = {v!r} must be a finite number >= 0")
        for name, v in (("mu_static", self.mu_static), ("mu_kinetic", self.mu_kinetic)):
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"parameter {name} = {v!r} must be a finite number >= 0")
        if self.mu_kinetic > self.mu_static:
            raise ValueError(f"parameter mu_kinetic = {self.mu_kinetic!r} must be <= "
                             f"mu_static = {self.mu_static!r}")

    @property
    def offset(self) -> bool:
        """A centre-of-mass offset or a footprint: the mass-properties model applies."""
        return any(c != 0.0 for c in self.com) or any(f != 0.0 for f in self.foot)

    def corners(self) -> tuple[tuple[float, float], ...]:
        """The contact points (x, y) on the bottom face z = 0, mover frame."""
        fx, fy = self.foot
        if fx == 0.0 and fy == 0.0:
            return ((0.0, 0.0),)
        return ((fx, fy), (-fx, fy), (-fx, -fy), (fx, -fy))

    @classmethod
    def from_params(cls, p: MotorParams, free=(False, False, True, False, False, False),
                    restitution: float = 0.0, com=(0.0, 0.0, 0.0), foot=(0.0, 0.0),
                    mu_static: float = 0.0, mu_kinetic: float = 0.0) -> Body:
        return cls(p.m, p.g, (p.Ixx, p.Iyy, p.Izz), tuple(bool(f) for f in free), restitution,
                   tuple(float(c) for c in com), tuple(float(f) for f in foot),
                   float(mu_static), float(mu_kinetic))


def angular_jacobian(angles) -> tuple[np.ndarray, np.ndarray]:
    """E (omega = E e_dot) and the columns' partial derivatives, for ZYX angles."""
    _, th, ps = angles
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
    E = np.array([[cp * ct, -sp, 0.0], [sp * ct, cp, 0.0], [-st, 0.0, 1.0]])
    return E, np.array([[-cp * st, -sp * st, -ct], [-sp * ct, cp * ct, 0.0],
                        [-cp, -sp, 0.0]])


def accelerations(q, qd, wrench, body: Body, free_mask: np.ndarray) -> np.ndarray:
    """qdd (6,) of the free DOFs (zero for held ones)."""
    qdd = np.zeros(6)
    ft = free_mask[:3]
    if ft.any():
        acc = wrench[:3] / body.m
        acc[2] -= body.g
        qdd[:3] = np.where(ft, acc, 0.0)
    fr = free_mask[3:]
    if fr.any():          # written out as dynamics.c (no BLAS: maglev.fixedla)
        R = rotation(q[3], q[4], q[5]).tolist()
        In = body.inertia
        I_w = [[R[r][0] * In[0] * R[c][0] + R[r][1] * In[1] * R[c][1]
                + R[r][2] * In[2] * R[c][2] for c in range(3)] for r in range(3)]
        E, dc = angular_jacobian(q[3:6])
        E, dc = E.tolist(), dc.tolist()
        ed = (float(qd[3]), float(qd[4]), float(qd[5]))
        om = _mat_vec(E, ed)
        # E_dot e_dot: column 0 depends on pitch and yaw, column 1 on yaw
        Ed_ed = [ed[0] * (ed[1] * dc[0][r] + ed[2] * dc[1][r]) + ed[1] * ed[2] * dc[2][r]
                 for r in range(3)]
        Iom, IEd = _mat_vec(I_w, om), _mat_vec(I_w, Ed_ed)
        t = [wrench[3] - (om[1] * Iom[2] - om[2] * Iom[1]) - IEd[0],
             wrench[4] - (om[2] * Iom[0] - om[0] * Iom[2]) - IEd[1],
             wrench[5] - (om[0] * Iom[1] - om[1] * Iom[0]) - IEd[2]]
        rhs = [E[0][r] * t[0] + E[1][r] * t[1] + E[2][r] * t[2] for r in range(3)]
        EI = [[E[0][r] * I_w[0][c] + E[1][r] * I_w[1][c] + E[2][r] * I_w[2][c]
               for c in range(3)] for r in range(3)]
        M = [[EI[r][0] * E[0][c] + EI[r][1] * E[1][c] + EI[r][2] * E[2][c] for c in range(3)]
             for r in range(3)]
        idx = [j for j in range(3) if fr[j]]
        x = solve([[M[r][c] for c in idx] for r in idx], [rhs[r] for r in idx])
        for r, j in enumerate(idx):
            qdd[3 + j] = x[r]
    return qdd


def _z_after(s, rk4, y, floor=0.0):
    return rk4(y, s, True)[2] - floor


# --- mass properties and corner contact (options) -----------------------------------------
SINGULAR = 1e-10    # a pivot below this times the matrix's largest entry: singular
TOUCH_GAP = 1e-12   # [m] corners this close to the lowest one touch with it
LCP_TOL = 1e-12     # relative tolerance of the complementarity tests
MAX_EVENTS = 200    # impacts per substep at most (a guard: then the rest of it is flown)


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _mat_vec(A, v):
    return [A[r][0] * v[0] + A[r][1] * v[1] + A[r][2] * v[2] for r in range(3)]


def _dot(a, b):
    s = 0.0
    for x, y in zip(a, b, strict=True):
        s += x * y
    return s


def solve(A, b):
    """x with A x = b (Gaussian elimination, partial pivoting; dynamics.c solve)."""
    return _eliminate(A, b, checked=False)


def solve_checked(A, b):
    """x with A x = b (Gaussian elimination, partial pivoting), or None if A is singular
    (a pivot <= SINGULAR x the largest |A_ij|). Written out so that the C mirror is exact."""
    return _eliminate(A, b, checked=True)


def _eliminate(A, b, checked: bool):
    """Both solves: the same operations in the same order (the pivot test only when
    checked), so solve and solve_checked agree to the bit where A is regular."""
    n = len(b)
    A = [list(r) for r in A]
    b = list(b)
    scale = 0.0
    if checked:
        for r in range(n):
            for c in range(n):
                scale = max(scale, abs(A[r][c]))
    for c in range(n):
        piv = c
        for r in range(c + 1, n):
            if abs(A[r][c]) > abs(A[piv][c]):
                piv = r
        if checked and not abs(A[piv][c]) > SINGULAR * scale:
            return None
        if piv != c:
            A[c], A[piv] = A[piv], A[c]
            b[c], b[piv] = b[piv], b[c]
        for r in range(c + 1, n):
            f = A[r][c] / A[c][c]
            for j in range(c, n):
                A[r][j] -= f * A[c][j]
            b[r] -= f * b[c]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        s = b[r]
        for j in range(r + 1, n):
            s -= A[r][j] * x[j]
        x[r] = s / A[r][r]
    return x


def mass_terms(q, qd, wrench, body: Body):
    """(M (6x6), rhs (6,)) of M qdd = rhs in the coordinates q, every DOF free: Newton-Euler
    about the mover origin with the centre of mass at R com, the inertia about it, gravity
    at the centre of mass, the wrench (F, T about the origin, world axes)."""
    m, g, cb, In = body.m, body.g, body.com, body.inertia
    R = rotation(q[3], q[4], q[5]).tolist()
    c = _mat_vec(R, cb)
    Io = [[R[r][0] * In[0] * R[s][0] + R[r][1] * In[1] * R[s][1] + R[r][2] * In[2] * R[s][2]
           for s in range(3)] for r in range(3)]
    cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
    for r in range(3):             # parallel axes: I_O = I_c + m (|c|^2 1 - c c^T)
        for s in range(3):
            Io[r][s] += m * ((cc if r == s else 0.0) - c[r] * c[s])
    E, dc = angular_jacobian((q[3], q[4], q[5]))
    E, dc = E.tolist(), dc.tolist()
    ed = (qd[3], qd[4], qd[5])
    w = _mat_vec(E, ed)
    Ed = [ed[0] * (ed[1] * dc[0][r] + ed[2] * dc[1][r]) + ed[1] * ed[2] * dc[2][r]
          for r in range(3)]
    wwc = _cross(w, _cross(w, c))
    cEd = _cross(c, Ed)
    mg = m * g
    Iow, IoEd = _mat_vec(Io, w), _mat_vec(Io, Ed)
    wIw = _cross(w, Iow)
    f_t = [wrench[0] - m * wwc[0] + m * cEd[0], wrench[1] - m * wwc[1] + m * cEd[1],
           wrench[2] - mg - m * wwc[2] + m * cEd[2]]
    t_r = [wrench[3] - mg * c[1] - wIw[0] - IoEd[0], wrench[4] + mg * c[0] - wIw[1] - IoEd[1],
           wrench[5] - wIw[2] - IoEd[2]]
    rhs = f_t + [E[0][r] * t_r[0] + E[1][r] * t_r[1] + E[2][r] * t_r[2] for r in range(3)]
    M = [[0.0] * 6 for _ in range(6)]
    for r in range(3):
        M[r][r] = m
    for j in range(3):             # -m [c]x E and its transpose
        cE = _cross(c, (E[0][j], E[1][j], E[2][j]))
        for r in range(3):
            M[r][3 + j] = -m * cE[r]
            M[3 + j][r] = -m * cE[r]
    EI = [[E[0][r] * Io[0][s] + E[1][r] * Io[1][s] + E[2][r] * Io[2][s] for s in range(3)]
          for r in range(3)]
    for r in range(3):
        for s in range(3):
            M[3 + r][3 + s] = EI[r][0] * E[0][s] + EI[r][1] * E[1][s] + EI[r][2] * E[2][s]
    return M, rhs


def corner_gap(q, corner) -> float:
    """Height over the stator of the bottom-face point (sx, sy, 0) of the mover frame."""
    sr = math.sin(q[3])
    sp, cp = math.sin(q[4]), math.cos(q[4])
    return q[2] + (cp * sr * corner[1] - sp * corner[0])


def corner_row(q, qd, corner):
    """(d gap / dq (6,), qd^T (d^2 gap / dq^2) qd) of a bottom-face point."""
    sx, sy = corner
    sr, cr = math.sin(q[3]), math.cos(q[3])
    sp, cp = math.sin(q[4]), math.cos(q[4])
    rd, pd = qd[3], qd[4]
    h_rr, h_rp, h_pp = -cp * sr * sy, -sp * cr * sy, sp * sx - cp * sr * sy
    kappa = rd * (rd * h_rr + 2.0 * pd * h_rp) + pd * pd * h_pp
    return [0.0, 0.0, 1.0, cp * cr * sy, -cp * sx - sp * sr * sy, 0.0], kappa


def lcp(A, b, tol_lam, tol_w):
    """w = A lam + b >= 0, lam >= 0, lam.w = 0 for a few contacts, by enumeration: the first
    active set (larger sets first, then by bit mask) whose A is regular, lam >= -tol_lam and
    w >= -tol_w elsewhere. Returns (active indices, lam, w); the empty set if none fits."""
    n = len(b)
    for size in range(n, -1, -1):
        for mask in range(1 << n):
            T = [j for j in range(n) if mask >> j & 1]
            if len(T) != size:
                continue
            lam = solve_checked([[A[r][c] for c in T] for r in T], [-b[r] for r in T])
            if lam is None or any(x < -tol_lam for x in lam):
                continue
            w = [b[r] + _dot([A[r][c] for c in T], lam) for r in range(n)]
            if all(w[r] >= -tol_w for r in range(n) if not mask >> r & 1):
                return T, lam, w
    return [], [], list(b)


def mechanical_energy(q, qd, body: Body) -> float:
    """Kinetic energy 1/2 qd^T M qd plus the gravity potential m g z_com [J]."""
    M, _ = mass_terms(q, qd, [0.0] * 6, body)
    T = 0.0
    for r in range(6):
        T += 0.5 * qd[r] * _dot(M[r], qd)
    R2, c = rotation(q[3], q[4], q[5])[2].tolist(), body.com
    z_com = q[2] + (R2[0] * c[0] + R2[1] * c[1] + R2[2] * c[2])
    return T + body.m * body.g * z_com


class Mover:
    """The mover's state and its integration over one communication step with held currents.

    Pure model code (no FMI): the plant FMU holds one Mover and calls `step`. With the
    attitude held (the paper's case) the step runs on Python floats: the wrench is then
    Re sum_m exp(w_m.p) (G_m i) with G_m fixed, cheaper than any numpy call at this size.
    """

    def __init__(self, params: MotorParams, body: Body, q0, qd0=None, n_sub: int = 1):
        if int(n_sub) != n_sub or n_sub < 1:
            raise ValueError(f"parameter n_sub = {n_sub!r} must be an integer >= 1")
        q0 = np.asarray(q0, float)
        if q0.shape != (6,) or not np.all(np.isfinite(q0)):
            raise ValueError(f"initial pose {q0.tolist()} must be 6 finite numbers")
        if q0[2] < 0:
            raise ValueError(f"initial z = {q0[2]!r} m is below the stator surface (z >= 0)")
        self.params, self.body, self.n_sub = params, body, int(n_sub)
        self.model = WrenchModel(params)
        self.q = q0.copy()
        self.qd = np.zeros(6) if qd0 is None else np.asarray(qd0, float).copy()
        self.free = np.array(body.free, dtype=bool)
        self.model.xy_held = not (self.free[0] or self.free[1])
        self.model.free_angles = tuple(bool(f) for f in self.free[3:])
        self.qd[~self.free] = 0.0
        self.z_free = bool(self.free[2])
        self.rotating = bool(self.free[3:].any())
        # the footprint's lowest point below the origin at a held attitude (0: the origin)
        self.z_floor = 0.0
        fx, fy = body.foot
        if fx != 0.0 or fy != 0.0:
            roll, pitch = float(q0[3]), float(q0[4])
            self.z_floor = abs(math.sin(pitch)) * fx + abs(math.cos(pitch) * math.sin(roll)) * fy
            low = float(q0[2]) - self.z_floor
            if low < -TOUCH_GAP:
                raise ValueError(f"initial pose puts the footprint's lowest corner at z = "
                                 f"{low!r} m, below the stator surface (z >= 0)")
            if self.z_free and not self.rotating and low <= TOUCH_GAP:
                self.q[2] = self.z_floor           # starts resting on its lowest corner(s)
        self.contact = self.z_free and self.q[2] == self.z_floor and self.qd[2] <= 0.0
        if self.contact:
            self.qd[2] = 0.0
        self.v_impact = 0.0
        self.touchdowns = 0
        self._i = np.zeros(12)
        self._Gi = None
        self._Fc = None
        # Coulomb friction (option): the in-plane DOFs it acts on, the pass's stick/slip mode
        self.mu_s, self.mu_k = body.mu_static, body.mu_kinetic
        self._P = [j for j in (0, 1, 5) if self.free[j] and (j != 5 or body.foot != (0.0, 0.0))]
        self.friction = self.mu_s > 0.0 and bool(self._P)        # (mu_k <= mu_s)
        self._fmode = FREE
        self._fdir = (0.0, 0.0)   # slip direction from rest (translation; per corner: a list)
        self._fref = None         # the planar velocity at a sliding pass's start
        # mass properties / corner contact / friction with rotations free: the general model
        self.mass = self.rotating and (body.offset or self.friction)
        if self.mass:
            self._corners = body.corners()
            self._fidx = [j for j in range(6) if self.free[j]]
            self._fidx_all = self._fidx
            self._fidx_held = [j for j in self._fidx if j not in self._P]
            self._touch = self.z_free or (body.foot != (0.0, 0.0)
                                          and bool(self.free[3] or self.free[4]))
            self._S, self._T, self._lam = [], [], []
            if self._touch:
                for j, c in enumerate(self._corners):
                    row, _ = corner_row(self.q, self.qd, c)
                    if corner_gap(self.q, c) <= TOUCH_GAP and _dot(row, self.qd) <= 0.0:
                        self._S.append(j)
            self.contact = bool(self._S)

    # --- forces -------------------------------------------------------------------
    def _set_currents(self, currents):
        self._i = np.asarray(currents, float)
        if not self.rotating and self.model.n_waves != 2:   # Halbach: wrench.py's fast paths
            self.model.currents(self.q, self._i)
        elif not self.rotating:
            G = self.model.basis(self.q[3:6])
            self._Gi = np.empty(G.shape[:2], dtype=complex)          # (M, 6)
            self._Gi.real, self._Gi.imag = mat_vec(self.model.G_ri, self._i)
            self._Fc = self._Gi[:, :3].ravel().tolist()

    def wrench(self, q) -> np.ndarray:
        if not self.rotating and self.model.n_waves != 2:    # field_model = "halbach"
            return self.model.held(q[:3])
        if self._Gi is not None:
            k = self.params.k              # as _acc_t (dynamics.c wrench_at)
            ez = math.exp(-k * q[2])
            e0 = complex(ez * math.cos(k * q[0]), ez * math.sin(k * q[0]))
            e1 = complex(ez * math.cos(k * q[1]), ez * math.sin(k * q[1]))
            g0, g1 = self._Gi.tolist()
            return np.array([(e0 * a + e1 * b).real for a, b in zip(g0, g1, strict=True)])
        if self.model.tilt_held():                          # first harmonic, tilting
            return self.model.tilt_wrench(q, self._i)
        return mat_vec(self.model.matrix(q), self._i)

    # translation only (attitude held): state s = (x, y, z, vx, vy, vz) as floats
    def _acc_t(self, x, y, z, zfree, vx=0.0, vy=0.0):
        if self._fmode:
            return self._acc_tf(x, y, z, vx, vy)
        if self.model.n_waves != 2:    # field_model = "halbach"
            F = self.model.held((x, y, z), 3)
            f, m = self.free, self.body.m
            return (F[0] / m if f[0] else 0.0, F[1] / m if f[1] else 0.0,
                    F[2] / m - self.body.g if zfree else 0.0)
        k = self.params.k
        ez = math.exp(-k * z)
        e0 = ez * complex(math.cos(k * x), math.sin(k * x))
        e1 = ez * complex(math.cos(k * y), math.sin(k * y))
        a0x, a0y, a0z, a1x, a1y, a1z = self._Fc
        f, m = self.free, self.body.m
        ax = (e0 * a0x + e1 * a1x).real / m if f[0] else 0.0
        ay = (e0 * a0y + e1 * a1y).real / m if f[1] else 0.0
        az = (e0 * a0z + e1 * a1z).real / m - self.body.g if zfree else 0.0
        return ax, ay, az

    # Coulomb friction on the translation path: resting (z held), x and/or y free
    def _force_t(self, x, y, z):
        """(F_x, F_y, F_z) at a position, the sums of _acc_t."""
        if self.model.n_waves != 2:
            F = self.model.held((x, y, z), 3)
            return float(F[0]), float(F[1]), float(F[2])
        k = self.params.k
        ez = math.exp(-k * z)
        e0 = ez * complex(math.cos(k * x), math.sin(k * x))
        e1 = ez * complex(math.cos(k * y), math.sin(k * y))
        a0x, a0y, a0z, a1x, a1y, a1z = self._Fc
        return (e0 * a0x + e1 * a1x).real, (e0 * a0y + e1 * a1y).real, \
            (e0 * a0z + e1 * a1z).real

    def _acc_tf(self, x, y, z, vx, vy):
        """Accelerations of a resting pass: none while stuck; sliding, the kinetic force
        mu_k N against the slip velocity, or against the pass's slip direction where an RK4
        stage has overshot the stop (the stop itself is located by _substep)."""
        if self._fmode == STICK:
            return 0.0, 0.0, 0.0
        Fx, Fy, Fz = self._force_t(x, y, z)
        f, m = self.free, self.body.m
        N = m * self.body.g - Fz
        fk = self.mu_k * N if N > 0.0 else 0.0
        ux = vx if f[0] else 0.0
        uy = vy if f[1] else 0.0
        d = self._fdir
        if ux * d[0] + uy * d[1] > 0.0:
            sp = math.sqrt(ux * ux + uy * uy)
            d = (ux / sp, uy / sp)
        return ((Fx - fk * d[0]) / m if f[0] else 0.0, (Fy - fk * d[1]) / m if f[1] else 0.0,
                0.0)

    def _friction_t(self, s):
        """Stick or slip for a resting pass from state s: moving, slip; at rest, stick while
        the in-plane force of the free DOFs is within mu_s N."""
        f = self.free
        ux = s[3] if f[0] else 0.0
        uy = s[4] if f[1] else 0.0
        if ux != 0.0 or uy != 0.0:
            self._fref = (ux, uy)
            sp = math.sqrt(ux * ux + uy * uy)
            self._fdir = (ux / sp, uy / sp)
            return SLIP
        Fx, Fy, Fz = self._force_t(s[0], s[1], s[2])
        Fx = Fx if f[0] else 0.0
        Fy = Fy if f[1] else 0.0
        Ft = math.sqrt(Fx * Fx + Fy * Fy)
        if Ft == 0.0 or Ft <= self.mu_s * (self.body.m * self.body.g - Fz):
            return STICK
        self._fdir = (Fx / Ft, Fy / Ft)
        self._fref = None
        return SLIP

    def _slip_after(self, s, rk4, y):
        """The planar velocity after rk4(y, s) projected on the pass's start velocity."""
        y1 = rk4(y, s, False)
        if self.mass:
            return self._slip_dot(y1)
        return y1[3] * self._fref[0] + y1[4] * self._fref[1]

    def _rk4_t(self, s, h, zfree):
        x, y, z, vx, vy, vz = s
        h2 = h / 2
        a1 = self._acc_t(x, y, z, zfree, vx, vy)
        v2 = (vx + h2 * a1[0], vy + h2 * a1[1], vz + h2 * a1[2])
        a2 = self._acc_t(x + h2 * vx, y + h2 * vy, z + h2 * vz, zfree, v2[0], v2[1])
        v3 = (vx + h2 * a2[0], vy + h2 * a2[1], vz + h2 * a2[2])
        a3 = self._acc_t(x + h2 * v2[0], y + h2 * v2[1], z + h2 * v2[2], zfree, v3[0], v3[1])
        v4 = (vx + h * a3[0], vy + h * a3[1], vz + h * a3[2])
        a4 = self._acc_t(x + h * v3[0], y + h * v3[1], z + h * v3[2], zfree, v4[0], v4[1])
        h6 = h / 6
        return [x + h6 * (vx + 2 * v2[0] + 2 * v3[0] + v4[0]),
                y + h6 * (vy + 2 * v2[1] + 2 * v3[1] + v4[1]),
                z + h6 * (vz + 2 * v2[2] + 2 * v3[2] + v4[2]),
                vx + h6 * (a1[0] + 2 * a2[0] + 2 * a3[0] + a4[0]),
                vy + h6 * (a1[1] + 2 * a2[1] + 2 * a3[1] + a4[1]),
                vz + h6 * (a1[2] + 2 * a2[2] + 2 * a3[2] + a4[2])]

    # general: state y = (q, qd), numpy (12,)
    def _rk4_g(self, y, h, zfree):
        mask = self.free.copy()
        mask[2] = zfree

        def deriv(y):
            q, qd = y[:6], y[6:]
            return np.concatenate([qd, accelerations(q, qd, self.wrench(q), self.body, mask)])

        k1 = deriv(y)
        k2 = deriv(y + (h / 2) * k1)
        k3 = deriv(y + (h / 2) * k2)
        k4 = deriv(y + h * k3)
        return y + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)

    # --- the right-hand side the RK4 stages evaluate (Model Exchange: maglev.plant_me) ---
    def hold_currents(self, currents) -> None:
        """Hold the coil currents [A] for `derivative` (what `step` does first)."""
        self._set_currents(currents)

    def derivative(self, y, zfree: bool) -> list[float]:
        """dy/dt of y = (q, qd) (12) with the held currents: the accelerations each RK4 stage
        of `step` takes (attitude held: _acc_t; rotating: accelerations), z held unless
        zfree. Not for the mass-properties or friction models (their passes hold state)."""
        if self.mass or self._fmode:
            raise ValueError("derivative: the mass-properties and friction models have no "
                             "plain right-hand side")
        if self.rotating:
            mask = self.free.copy()
            mask[2] = zfree
            q, qd = np.asarray(y[:6], float), np.asarray(y[6:], float)
            return [*qd.tolist(),
                    *accelerations(q, qd, self.wrench(q), self.body, mask).tolist()]
        a = self._acc_t(y[0], y[1], y[2], zfree, y[6], y[7])
        return [y[6], y[7], y[8], 0.0, 0.0, 0.0, a[0], a[1], a[2], 0.0, 0.0, 0.0]

    # --- one communication step ---------------------------------------------------
    def step(self, currents, h: float) -> None:
        """Advance by h [s] with the coil currents held at `currents` [A]."""
        self._set_currents(currents)
        hs = h / self.n_sub
        if self.mass:
            y = np.concatenate([self.q, self.qd])
            for _ in range(self.n_sub):
                y = self._substep_m(y, hs)
            self.q, self.qd = y[:6], y[6:]
        elif self.rotating:
            y = np.concatenate([self.q, self.qd])
            for _ in range(self.n_sub):
                y = self._substep(y, hs, self._rk4_g, 8)
            self.q, self.qd = y[:6], y[6:]
        else:
            s = [*self.q[:3].tolist(), *self.qd[:3].tolist()]
            for _ in range(self.n_sub):
                s = self._substep(s, hs, self._rk4_t, 5)
            self.q[:3] = s[:3]
            self.qd[:3] = s[3:]

    # general with mass properties: state y = (q, qd), numpy (12,), active corners self._T
    def _system(self, q, qd, C):
        """Free-DOF mass matrix, unconstrained accelerations a0, contact rows of the corners
        C (on the free DOFs), X = M_ff^-1 J^T per corner, A = J M_ff^-1 J^T, kappa."""
        M, rhs = mass_terms(q, qd, self.wrench(q), self.body)
        f = self._fidx
        Mff = [[M[a][b] for b in f] for a in f]
        a0 = solve_checked(Mff, [rhs[a] for a in f])
        rows, X, kap = [], [], []
        for j in C:
            row, k = corner_row(q, qd, self._corners[j])
            rf = [row[a] for a in f]
            rows.append(rf)
            X.append(solve_checked(Mff, rf))
            kap.append(k)
        A = [[_dot(rows[r], X[c]) for c in range(len(C))] for r in range(len(C))]
        return a0, rows, X, A, kap

    def _acc_m(self, q, qd):
        T = self._T
        a0, rows, X, A, kap = self._system(q, qd, T)
        if T:
            lam = solve_checked(A, [-(_dot(rows[r], a0) + kap[r]) for r in range(len(T))])
            if self._fmode == SLIP:   # kinetic friction on the load without it, then the
                N = 0.0               # normal forces again with it
                for x in lam:
                    N += x
                af = self._free_solve(q, qd, self._friction_q(q, qd, N if N > 0.0 else 0.0))
                for i in range(len(a0)):
                    a0[i] += af[i]
                lam = solve_checked(A, [-(_dot(rows[r], a0) + kap[r]) for r in range(len(T))])
            for i in range(len(a0)):
                s = a0[i]
                for r in range(len(T)):
                    s += X[r][i] * lam[r]
                a0[i] = s
        qdd = np.zeros(6)
        qdd[self._fidx] = a0
        return qdd

    def _rk4_m(self, y, h, zfree=True):
        def deriv(y):
            q, qd = y[:6], y[6:]
            return np.concatenate([qd, self._acc_m(q, qd)])

        k1 = deriv(y)
        k2 = deriv(y + (h / 2) * k1)
        k3 = deriv(y + (h / 2) * k2)
        k4 = deriv(y + h * k3)
        return y + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)

    # Coulomb friction on the mass path: the planar DOFs self._P, at the resting corners
    # self._S, each loaded with an equal share of the total normal force
    def _planar_cols(self, R, c):
        """In-plane velocity (world x, y) of corner c per unit rate of each planar DOF."""
        sx, sy = self._corners[c]
        px = R[0][0] * sx + R[0][1] * sy
        py = R[1][0] * sx + R[1][1] * sy
        return [(1.0, 0.0) if j == 0 else (0.0, 1.0) if j == 1 else (-py, px) for j in self._P]

    def _friction_q(self, q, qd, N):
        """Generalised kinetic friction forces on the planar DOFs (total normal force N)."""
        R = rotation(q[3], q[4], q[5]).tolist()
        fk = self.mu_k * (N / len(self._S))
        nP = len(self._P)
        Q = [0.0] * nP
        for c in self._S:
            G = self._planar_cols(R, c)
            ux, uy = 0.0, 0.0
            for k in range(nP):
                ux += G[k][0] * qd[self._P[k]]
                uy += G[k][1] * qd[self._P[k]]
            d = self._fdir[c]
            if ux * d[0] + uy * d[1] > 0.0 or (d[0] == 0.0 and d[1] == 0.0 and
                                                 (ux != 0.0 or uy != 0.0)):
                sp = math.sqrt(ux * ux + uy * uy)
                d = (ux / sp, uy / sp)
            for k in range(nP):
                Q[k] -= fk * (G[k][0] * d[0] + G[k][1] * d[1])
        return Q

    def _free_solve(self, q, qd, Q):
        """M_ff^-1 of the generalised forces Q on the planar DOFs."""
        M, _ = mass_terms(q, qd, [0.0] * 6, self.body)
        f = self._fidx
        rhs = [Q[self._P.index(a)] if a in self._P else 0.0 for a in f]
        af = solve_checked([[M[a][b] for b in f] for a in f], rhs)
        return [0.0] * len(f) if af is None else af

    def _slip_dot(self, y):
        """The planar velocities of y against the pass's start ones (weights m, m, I_zz)."""
        m, Izz = self.body.m, self.body.inertia[2]
        s = 0.0
        for k, j in enumerate(self._P):
            s += (Izz if j == 5 else m) * float(y[6 + j]) * self._fref[k]
        return s

    def _friction_m(self, y):
        """Settle the resting corners with friction. Moving: slip. At rest: stick (the planar
        DOFs held for the pass) while the friction that holds them, spread over the resting
        corners in proportion to their loads with the least sum |f_c|^2 / N_c, is within
        mu_s N_c at every corner; else slip from rest against that friction's direction."""
        q, qd = y[:6], y[6:]
        u = [float(qd[j]) for j in self._P]
        self._fdir = [(0.0, 0.0)] * len(self._corners)
        if any(v != 0.0 for v in u):
            self._settle(y)
            self._fref = u
            R = rotation(q[3], q[4], q[5]).tolist()
            for c in self._S:     # each corner's slip direction at the start
                G = self._planar_cols(R, c)
                ux, uy = 0.0, 0.0
                for k in range(len(u)):
                    ux += G[k][0] * u[k]
                    uy += G[k][1] * u[k]
                if ux != 0.0 or uy != 0.0:
                    sp = math.sqrt(ux * ux + uy * uy)
                    self._fdir[c] = (ux / sp, uy / sp)
            return SLIP if self._T else FREE
        S0 = list(self._S)
        self._fidx = self._fidx_held
        self._settle(y)
        if self._T:
            self._fmode = FREE
            qdd = self._acc_m(q, qd).tolist()
            M, rhs = mass_terms(q, qd, self.wrench(q), self.body)
            Q = [_dot(M[j], qdd) - rhs[j] for j in self._P]
            N = 0.0
            for x in self._lam:
                N += x
            n = N / len(self._S)
            R = rotation(q[3], q[4], q[5]).tolist()
            cols = [self._planar_cols(R, c) for c in self._S]
            nP = len(self._P)
            K = [[0.0] * nP for _ in range(nP)]
            for G in cols:
                for a in range(nP):
                    for b in range(nP):
                        K[a][b] += n * (G[a][0] * G[b][0] + G[a][1] * G[b][1])
            beta = solve_checked(K, Q)
            stick = beta is not None
            if stick:
                for c, G in zip(self._S, cols, strict=True):
                    fx, fy = 0.0, 0.0
                    for k in range(nP):
                        fx += G[k][0] * beta[k]
                        fy += G[k][1] * beta[k]
                    fx, fy = n * fx, n * fy
                    fn = math.sqrt(fx * fx + fy * fy)
                    if fn > self.mu_s * n:
                        stick = False
                    if fn > 0.0:
                        self._fdir[c] = (-fx / fn, -fy / fn)
            if stick:
                return STICK
        self._S = S0
        self._fidx = self._fidx_all
        self._settle(y)
        self._fref = None
        return SLIP if self._T else FREE

    def _min_gap(self, y, C):
        g = math.inf
        for j in C:
            gj = corner_gap(y, self._corners[j])
            if gj < g:
                g = gj
        return g

    def _gap_after(self, s, y, C):
        return self._min_gap(self._rk4_m(y, s), C)

    def _settle(self, y):
        """Resting corners at a substep's start: contact forces by the complementarity
        problem; corners that would accelerate away leave."""
        S = self._S
        q, qd = y[:6], y[6:]
        a0, rows, X, A, kap = self._system(q, qd, S)
        b = [_dot(rows[r], a0) + kap[r] for r in range(len(S))]
        g = self.body.g
        T, lam, w = lcp(A, b, LCP_TOL * self.body.m * g, LCP_TOL * g)
        self._T = [S[i] for i in T]
        self._lam = lam
        self._S = [S[i] for i in range(len(S)) if i in T or w[i] <= LCP_TOL * g]
        self.contact = bool(self._S)

    def _impact(self, y, C_new, grazing):
        """Touchdown of corners C_new (others resting): Newton impact with restitution,
        impulses by the complementarity problem (resting corners: restitution 0)."""
        q, qd = y[:6], y[6:]
        gaps = [corner_gap(q, self._corners[j]) for j in C_new]
        lo = 0
        for i in range(1, len(gaps)):
            if gaps[i] < gaps[lo]:
                lo = i
        first = C_new[lo]
        N = [j for i, j in enumerate(C_new) if gaps[i] - gaps[lo] <= TOUCH_GAP]
        C = sorted(set(self._S) | set(N))
        a0, rows, X, A, _ = self._system(q, qd, C)
        f = self._fidx
        qf = [float(qd[a]) for a in f]
        v = [_dot(rows[r], qf) for r in range(len(C))]
        self.v_impact = abs(v[C.index(first)])
        self.touchdowns += 1
        e = self.body.restitution
        ej = [e if (j in N and not grazing and -e * v[r] > REST_SPEED) else 0.0
              for r, j in enumerate(C)]
        vmax = 0.0
        for x in v:
            vmax = max(vmax, abs(x))
        # grazing (already on the surface at the step's start, below it at the end): a
        # corner still moving up returns within the substep and is put to rest, as the
        # origin model does: its sign flipped, the problem asks v+ <= 0 with a pull
        d = [-1.0 if (grazing and j in N and v[r] > 0.0) else 1.0 for r, j in enumerate(C)]
        A = [[d[r] * A[r][c] * d[c] for c in range(len(C))] for r in range(len(C))]
        b = [d[r] * ((1.0 + ej[r]) * v[r]) for r in range(len(C))]
        T, Lam, _ = lcp(A, b, LCP_TOL * self.body.m * vmax, LCP_TOL * vmax)
        Lam = [d[t] * Lam[r] for r, t in enumerate(T)]
        for i in range(len(qf)):
            s = qf[i]
            for r, t in enumerate(T):
                s += X[t][i] * Lam[r]
            qf[i] = s
        for i, a in enumerate(f):
            y[6 + a] = qf[i]
        vtol = LCP_TOL * vmax + 1e-14
        self._S = [j for r, j in enumerate(C) if ej[r] == 0.0 and _dot(rows[r], qf) <= vtol]
        self._T = []
        self.contact = bool(self._S)

    def _substep_m(self, y, hs):
        remaining = hs
        events = 0
        while remaining > 0.0:
            self._fmode = FREE
            if self.friction:
                self._fidx = self._fidx_all
            if self._S and self.friction:
                self._fmode = self._friction_m(y)
            elif self._S:
                self._settle(y)
            else:
                self._T = []
            y_new = self._rk4_m(y, remaining)
            C = [j for j in range(len(self._corners)) if j not in self._S] if self._touch \
                else []
            if not C or self._min_gap(y_new, C) >= 0.0 or events == MAX_EVENTS:
                if (self._fmode == SLIP and self._fref is not None and events < MAX_EVENTS
                        and self._slip_dot(y_new) <= 0.0):
                    # comes to rest inside this step: root of the slip velocity
                    s = brentq(self._slip_after, 0.0, remaining, args=(self._rk4_m, y),
                               xtol=1e-15, rtol=1e-12)
                    y = self._rk4_m(y, s)
                    for j in self._P:
                        y[6 + j] = 0.0
                    remaining -= s
                    events += 1
                    if remaining <= 1e-15 * hs:
                        break
                    continue
                self._fmode = FREE
                return y_new
            # touchdown of a corner inside this step: root of the lowest gap among the
            # corners that end the step below the surface, along the RK4 step map
            C = [j for j in C if corner_gap(y_new, self._corners[j]) < 0.0]
            if self._min_gap(y, C) <= 0.0:
                s = 0.0
            else:
                s = brentq(self._gap_after, 0.0, remaining, args=(y, C), xtol=1e-15,
                           rtol=1e-12)
            y = self._rk4_m(y, s)
            remaining -= s
            self._impact(y, C, s <= 1e-12 * hs)
            events += 1
            if remaining <= 1e-15 * hs:
                break
        self._fmode = FREE
        return y

    def _lift_off(self) -> bool:
        """At rest on the surface: would z accelerate upwards if released?"""
        return float(self.wrench(self.q)[2]) > self.body.m * self.body.g

    def _substep(self, y, hs, rk4, iv):
        """One RK4 substep with contact; iv is the index of v_z in the state y."""
        remaining = hs
        events = 0
        while remaining > 0.0:
            if self.contact and self._lift_off():
                self.contact = False
            zfree = self.z_free and not self.contact
            self._fmode = self._friction_t(y) if self.friction and self.contact else FREE
            y_new = rk4(y, remaining, zfree)
            if (self._fmode == SLIP and self._fref is not None and events < MAX_EVENTS
                    and y_new[3] * self._fref[0] + y_new[4] * self._fref[1] <= 0.0):
                # comes to rest inside this step: root of the slip velocity, then stick/slip
                s = brentq(self._slip_after, 0.0, remaining, args=(rk4, y), xtol=1e-15,
                           rtol=1e-12)
                y = rk4(y, s, False)
                y[3], y[4] = 0.0, 0.0
                remaining -= s
                events += 1
                if remaining <= 1e-15 * hs:
                    break
                continue
            if not zfree or y_new[2] >= self.z_floor:
                self._fmode = FREE
                return y_new
            # touchdown inside this step: root of z(rk4(y, s)) on (0, remaining]
            s = brentq(_z_after, 0.0, remaining, args=(rk4, y, self.z_floor), xtol=1e-15,
                       rtol=1e-12)
            y = rk4(y, s, True)
            remaining -= s
            grazing = s <= 1e-12 * hs      # already on the surface: no second bounce
            vz = y[iv]
            self.v_impact = abs(vz)
            self.touchdowns += 1
            y[2] = self.z_floor
            bounce = -self.body.restitution * vz
            if bounce > REST_SPEED and not grazing:
                y[iv] = bounce
            else:
                y[iv] = 0.0
                self.contact = True
            if remaining <= 1e-15 * hs:
                break
        self._fmode = FREE
        return y

    # --- outputs ------------------------------------------------------------------
    def twist(self) -> np.ndarray:
        if not self.rotating:
            return np.concatenate([self.qd[:3], np.zeros(3)])
        E, _ = angular_jacobian(self.q[3:6])
        return np.concatenate([self.qd[:3], _mat_vec(E.tolist(), self.qd[3:6].tolist())])

    def coil_outputs(self):
        """(wrench (6,), back-EMF (12,)) at the current state and held currents."""
        gamma = self.model.matrix(self.q)
        return mat_vec(gamma, self._i), vec_mat(self.twist(), gamma)

    def contact_force(self) -> float:
        """Normal force of the stator on the mover [N] (0 when airborne)."""
        if not self.contact:
            return 0.0
        if self.mass:
            return float(sum(self._lam))
        return max(0.0, self.body.m * self.body.g - float(self.wrench(self.q)[2]))
