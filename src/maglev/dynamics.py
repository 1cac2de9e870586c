"""6-DOF rigid mover over the stator: Newton-Euler with held DOFs, RK4, unilateral contact.

Generalised coordinates q = (x, y, z, roll, pitch, yaw) (ZYX Euler), velocities qd = dq/dt.
The twist is (v, omega) with omega = E(angles) (roll_dot, pitch_dot, yaw_dot). A held DOF is
an ideal servo: q_i and qd_i stay put and the constraint force does whatever is needed; the
free DOFs follow the projected equations M_ff qdd_f = (J^T (wrench + gravity - bias))_f.

Contact: the stator surface is z = 0 for the mover origin (the centre of the coils' bottom
face); contact with a tilted mover's corners is not modelled. Resting on the surface holds
z; lift-off happens when the free z acceleration is positive; a touchdown is located inside
the integration step (root of the RK4 step map) and its speed recorded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .params import MotorParams
from .wrench import WrenchModel, rotation

REST_SPEED = 1e-6  # [m/s] a bounce slower than this comes to rest


@dataclass(frozen=True)
class Body:
    m: float
    g: float
    inertia: tuple[float, float, float]    # principal moments in the mover frame [kg m^2]
    free: tuple[bool, ...]                 # per DOF x y z roll pitch yaw
    restitution: float = 0.0

    def __post_init__(self):
        if len(self.free) != 6:
            raise ValueError(f"free must have 6 flags, got {len(self.free)}")
        if not (0.0 <= self.restitution <= 1.0):
            raise ValueError(f"parameter restitution = {self.restitution!r} must be in [0, 1]")

    @classmethod
    def from_params(cls, p: MotorParams, free=(False, False, True, False, False, False),
                    restitution: float = 0.0) -> Body:
        return cls(p.m, p.g, (p.Ixx, p.Iyy, p.Izz), tuple(bool(f) for f in free), restitution)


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
    if fr.any():
        R = rotation(*q[3:6])
        I_w = R @ np.diag(body.inertia) @ R.T
        E, dcols = angular_jacobian(q[3:6])
        ed = qd[3:6]
        omega = E @ ed
        # E_dot e_dot: column 0 depends on pitch and yaw, column 1 on yaw
        Ed_ed = ed[0] * (ed[1] * dcols[0] + ed[2] * dcols[1]) + ed[1] * ed[2] * dcols[2]
        rhs = E.T @ (wrench[3:] - np.cross(omega, I_w @ omega) - I_w @ Ed_ed)
        M = E.T @ I_w @ E
        idx = np.flatnonzero(fr)
        qdd[3 + idx] = np.linalg.solve(M[np.ix_(idx, idx)], rhs[idx])
    return qdd


def _z_after(s, rk4, y):
    return rk4(y, s, True)[2]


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
        self.qd[~self.free] = 0.0
        self.z_free = bool(self.free[2])
        self.contact = self.z_free and self.q[2] == 0.0 and self.qd[2] <= 0.0
        if self.contact:
            self.qd[2] = 0.0
        self.v_impact = 0.0
        self.touchdowns = 0
        self.rotating = bool(self.free[3:].any())
        self._i = np.zeros(12)
        self._Gi = None
        self._Fc = None

    # --- forces -------------------------------------------------------------------
    def _set_currents(self, currents):
        self._i = np.asarray(currents, float)
        if not self.rotating:
            self._Gi = self.model.basis(self.q[3:6]) @ self._i        # (2, 6) complex
            self._Fc = self._Gi[:, :3].ravel().tolist()

    def wrench(self, q) -> np.ndarray:
        if self._Gi is not None:
            return (np.exp(self.model.w @ q[:3]) @ self._Gi).real
        return self.model.matrix(q) @ self._i

    # translation only (attitude held): state s = (x, y, z, vx, vy, vz) as floats
    def _acc_t(self, x, y, z, zfree):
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

    def _rk4_t(self, s, h, zfree):
        x, y, z, vx, vy, vz = s
        h2 = h / 2
        a1 = self._acc_t(x, y, z, zfree)
        v2 = (vx + h2 * a1[0], vy + h2 * a1[1], vz + h2 * a1[2])
        a2 = self._acc_t(x + h2 * vx, y + h2 * vy, z + h2 * vz, zfree)
        v3 = (vx + h2 * a2[0], vy + h2 * a2[1], vz + h2 * a2[2])
        a3 = self._acc_t(x + h2 * v2[0], y + h2 * v2[1], z + h2 * v2[2], zfree)
        v4 = (vx + h * a3[0], vy + h * a3[1], vz + h * a3[2])
        a4 = self._acc_t(x + h * v3[0], y + h * v3[1], z + h * v3[2], zfree)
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

    # --- one communication step ---------------------------------------------------
    def step(self, currents, h: float) -> None:
        """Advance by h [s] with the coil currents held at `currents` [A]."""
        self._set_currents(currents)
        hs = h / self.n_sub
        if self.rotating:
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

    def _lift_off(self) -> bool:
        """At rest on the surface: would z accelerate upwards if released?"""
        return float(self.wrench(self.q)[2]) > self.body.m * self.body.g

    def _substep(self, y, hs, rk4, iv):
        """One RK4 substep with contact; iv is the index of v_z in the state y."""
        remaining = hs
        while remaining > 0.0:
            if self.contact and self._lift_off():
                self.contact = False
            zfree = self.z_free and not self.contact
            y_new = rk4(y, remaining, zfree)
            if not zfree or y_new[2] >= 0.0:
                return y_new
            # touchdown inside this step: root of z(rk4(y, s)) on (0, remaining]
            s = brentq(_z_after, 0.0, remaining, args=(rk4, y), xtol=1e-15, rtol=1e-12)
            y = rk4(y, s, True)
            remaining -= s
            grazing = s <= 1e-12 * hs      # already on the surface: no second bounce
            vz = y[iv]
            self.v_impact = abs(vz)
            self.touchdowns += 1
            y[2] = 0.0
            bounce = -self.body.restitution * vz
            if bounce > REST_SPEED and not grazing:
                y[iv] = bounce
            else:
                y[iv] = 0.0
                self.contact = True
            if remaining <= 1e-15 * hs:
                break
        return y

    # --- outputs ------------------------------------------------------------------
    def twist(self) -> np.ndarray:
        if not self.rotating:
            return np.concatenate([self.qd[:3], np.zeros(3)])
        E, _ = angular_jacobian(self.q[3:6])
        return np.concatenate([self.qd[:3], E @ self.qd[3:6]])

    def coil_outputs(self):
        """(wrench (6,), back-EMF (12,)) at the current state and held currents."""
        gamma = self.model.matrix(self.q)
        return gamma @ self._i, gamma.T @ self.twist()

    def contact_force(self) -> float:
        """Normal force of the stator on the mover [N] (0 when airborne)."""
        if not self.contact:
            return 0.0
        return max(0.0, self.body.m * self.body.g - float(self.wrench(self.q)[2]))
