"""Mass properties (centre-of-mass offset, inertia about it, gravity at it) and corner contact
against calculations written independently of src/maglev/dynamics.py: Newton-Euler about the
centre of mass with a rotation matrix (scipy solve_ivp), a pendulum's frequency, the
gravity torque m g x r_com, a one-DOF Lagrangian of rocking on an edge, free fall onto a
corner, energy conservation."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from tolerances import assert_close_rel

from maglev.commutation import coil_currents
from maglev.dynamics import (
    Body,
    Mover,
    accelerations,
    angular_jacobian,
    mass_terms,
    mechanical_energy,
)
from maglev.params import PAPER
from maglev.wrench import rotation

P = PAPER
ALL = (True,) * 6
COM = (0.004, -0.003, 0.012)         # a plausible offset: 12 mm above the coil plane
FOOT = (0.1, 0.1)                    # the 200 x 200 mm plate of docs/physics.md


class ConstantWrench(Mover):
    """A mover under a given constant wrench (force, torque about the origin; world axes)."""

    def __init__(self, *a, wrench, **k):
        super().__init__(*a, **k)
        self._w = np.asarray(wrench, float)

    def wrench(self, q):
        return self._w.copy()


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def test_parameters_refused_with_their_names():
    for kw, name in (({"com": (0.0, math.nan, 0.0)}, "com_y"), ({"com": (math.inf, 0, 0)},
                     "com_x"), ({"foot": (-0.1, 0.1)}, "foot_x"),
                     ({"foot": (0.1, math.nan)}, "foot_y")):
        with pytest.raises(ValueError, match=f"parameter {name} = .* must be"):
            Body.from_params(P, **kw)
    body = Body.from_params(P, free=ALL, foot=FOOT)
    with pytest.raises(ValueError, match="lowest corner"):   # tilted 10 mrad at z = 0.5 mm
        Mover(P, body, [0, 0, 0.5e-3, 0.0, 0.01, 0])


def test_zero_offsets_keep_the_paper_model():
    """COM = 0 and no footprint: the old code path, bit for bit (same objects, same run)."""
    q0 = [1e-3, -2e-3, 1e-3, 0.01, -0.02, 0.03]
    i = coil_currents(P.m * P.g, 1e-3, 0, 0, P.tau, P.K_f0, P.K2, P.K3)
    a = Mover(P, Body(P.m, P.g, (P.Ixx, P.Iyy, P.Izz), ALL), q0)
    b = Mover(P, Body.from_params(P, free=ALL, com=(0, 0, 0), foot=(0, 0)), q0)
    assert not a.mass and not b.mass
    for _ in range(20):
        a.step(i, 1e-5)
        b.step(i, 1e-5)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.qd, b.qd)


def test_mass_terms_with_zero_offset_reduce_to_the_old_equations():
    """The new Newton-Euler about the origin with c = 0 is the old block-diagonal one."""
    rng = np.random.default_rng(1)
    body = Body.from_params(P, free=ALL)
    for _ in range(30):
        q = np.array([*rng.uniform(-0.01, 0.01, 3), *rng.uniform(-0.5, 0.5, 3)])
        qd = rng.uniform(-2, 2, 6)
        w = rng.uniform(-20, 20, 6)
        M, rhs = mass_terms(q, qd, w, body)
        old = accelerations(q, qd, w, body, np.ones(6, bool))
        # the same equations, solved another way (LAPACK's LU vs the block equations): a
        # backward error of a few ulps times cond(M) (~300-420): 8 cond(M) ulp of max |qdd|
        assert_close_rel(np.linalg.solve(M, rhs), old, 8 * np.linalg.cond(M), what="qdd")


def test_free_body_with_com_offset_matches_newton_euler_about_the_com():
    """All DOFs free, constant wrench about the origin, far from the stator: against
    m a_G = F + m g, I_G w' + w x I_G w = T - c x F, R' = [w]x R integrated by DOP853."""
    body = Body.from_params(P, free=ALL, com=COM)
    q0 = np.array([0.01, -0.02, 0.5, 0.2, -0.1, 0.3])
    qd0 = np.array([0.1, -0.05, 0.2, 1.0, -2.0, 1.5])
    F, T = np.array([3.0, -2.0, 50.0]), np.array([0.05, -0.08, 0.02])
    mv = ConstantWrench(P, body, q0, qd0, wrench=[*F, *T])
    h, n = 1e-3, 200
    for _ in range(n):
        mv.step(np.zeros(12), h)
    m, r_c, I_b = P.m, np.array(COM), np.diag([P.Ixx, P.Iyy, P.Izz])
    R0 = rotation(*q0[3:])
    w0 = angular_jacobian(q0[3:])[0] @ qd0[3:]
    pG0 = q0[:3] + R0 @ r_c
    vG0 = qd0[:3] + np.cross(w0, R0 @ r_c)

    def f(t, s):
        R, w = s[6:15].reshape(3, 3), s[15:]
        c = R @ r_c
        I_w = R @ I_b @ R.T
        wd = np.linalg.solve(I_w, T - np.cross(c, F) - np.cross(w, I_w @ w))
        return np.concatenate([s[3:6], F / m + [0, 0, -P.g], (skew(w) @ R).ravel(), wd])

    ref = solve_ivp(f, [0, n * h], np.concatenate([pG0, vG0, R0.ravel(), w0]),
                    method="DOP853", rtol=1e-13, atol=1e-15)
    s = ref.y[:, -1]
    R1 = s[6:15].reshape(3, 3)
    p_origin = s[:3] - R1 @ r_c
    # RK4 at h = 1 ms with |w| h ~ 3e-3: global error ~ (|w| h)^4 ~ 1e-10 of O(1) quantities
    np.testing.assert_allclose(mv.q[:3], p_origin, rtol=0, atol=1e-9)
    np.testing.assert_allclose(rotation(*mv.q[3:]), R1, rtol=0, atol=1e-9)
    np.testing.assert_allclose(mv.twist()[3:], s[15:], rtol=0, atol=1e-8)
    np.testing.assert_allclose(mv.twist()[:3], s[3:6] - np.cross(s[15:], R1 @ r_c), atol=1e-9)


def test_gravity_torque_is_m_g_cross_r_com():
    """Origin held, rotations free, at rest and no wrench: I_O w' = c x (0, 0, -m g)."""
    rng = np.random.default_rng(2)
    free = (False, False, False, True, True, True)
    for _ in range(10):
        com = rng.uniform(-0.02, 0.02, 3)
        body = Body.from_params(P, free=free, com=com)
        q = np.array([0, 0, 0.1, *rng.uniform(-0.4, 0.4, 3)])
        mv = ConstantWrench(P, body, q, wrench=np.zeros(6))
        qdd = mv._acc_m(q, np.zeros(6))
        R = rotation(*q[3:])
        c = R @ com
        I_O = R @ np.diag([P.Ixx, P.Iyy, P.Izz]) @ R.T + P.m * (c @ c * np.eye(3) - np.outer(c, c))
        torque = I_O @ (angular_jacobian(q[3:])[0] @ qdd[3:])
        expected = np.cross(c, [0, 0, -P.m * P.g])
        assert np.abs(expected[:2]).max() > 0.05
        # I_O (cond ~2) times the mover's solve of its rotational block: 3-term products of a
        # few roundings each: 32 ulp of the largest torque (~5e-2 N m; 2.8 seen)
        assert_close_rel(torque, expected, 32, what="gravity torque")


def test_small_angle_pendulum_frequency():
    """Origin held, pitch free, centre of mass 50 mm below: w^2 = m g l / (I_yy + m l^2)."""
    ell, th0 = 0.05, 1e-4
    body = Body.from_params(P, free=(False, False, False, False, True, False), com=(0, 0, -ell))
    mv = ConstantWrench(P, body, [0, 0, 0.1, 0, th0, 0], wrench=np.zeros(6))
    omega = math.sqrt(P.m * P.g * ell / (P.Iyy + P.m * ell ** 2))
    h = 1e-3
    n = int(round(2 * math.pi / omega / h))
    th = []
    for _ in range(n):
        mv.step(np.zeros(12), h)
        th.append(mv.q[4])
    t = h * np.arange(1, n + 1)
    # the nonlinear frequency shift th0^2/16 ~ 6e-10 and RK4's (w h)^4 / 120 ~ 6e-11 per
    # radian keep the phase within ~1e-8 rad after one period: 1e-7 th0 is the budget
    np.testing.assert_allclose(th, th0 * np.cos(omega * t), rtol=0, atol=1e-7 * th0)


def rocking_reference(fx, cz, th0, t_eval=None):
    """Resting on the +x edge (corners (fx, +-fy)), x held, frictionless: one DOF theta with
    z = fx sin(theta), x_G = cz sin(theta), z_G = fx sin(theta) + cz cos(theta)."""
    m, g, I = P.m, P.g, P.Iyy

    def rhs(t, s):
        th, w = s
        c, sn = math.cos(th), math.sin(th)
        a = fx * c - cz * sn
        M = m * (cz ** 2 * c ** 2 + a ** 2) + I
        dM = m * (-2 * cz ** 2 * c * sn + 2 * a * (-fx * sn - cz * c))
        return [w, (-m * g * a - 0.5 * dM * w * w) / M]

    flat = lambda t, s: s[0]  # noqa: E731
    flat.terminal, flat.direction = True, -1
    return solve_ivp(rhs, [0, 1.0], [th0, 0.0], method="DOP853", rtol=1e-12, atol=1e-16,
                     events=flat, t_eval=t_eval, dense_output=True)


def test_rocking_on_an_edge_matches_its_lagrangian_and_conserves_energy():
    """z and pitch free, tilted 10 mrad onto the +x edge, e = 1: the constrained motion down
    to the flat impact follows the one-DOF Lagrangian, the flat impact reverses it (both
    edges hit, the first one rests), and it rocks back to th0 after 2 t_flat."""
    fx, cz, th0 = FOOT[0], COM[2], 0.01
    body = Body.from_params(P, free=(False, False, True, False, True, False), restitution=1.0,
                            com=(0, 0, cz), foot=FOOT)
    mv = Mover(P, body, [0, 0, fx * math.sin(th0), 0, th0, 0])
    assert mv.contact and mv._S == [0, 3]
    ref = rocking_reference(fx, cz, th0)
    t_flat = ref.t_events[0][0]
    E0 = mechanical_energy(mv.q, mv.qd, body)
    h = 1e-4
    n = int(2 * t_flat / h)
    th, E = [], []
    for _ in range(n):
        mv.step(np.zeros(12), h)
        th.append(mv.q[4])
        E.append(mechanical_energy(mv.q, mv.qd, body))
    t = h * np.arange(1, n + 1)
    down = t < t_flat
    # RK4 at h = 0.1 ms on a motion of time scale ~30 ms: ~1e-12 rad; Brent locates the flat
    # impact to 1e-15 s
    np.testing.assert_allclose(th[: down.sum()], ref.sol(t[down])[0], rtol=0, atol=1e-10)
    assert mv.touchdowns == 1
    up = ~down
    np.testing.assert_allclose(np.array(th)[up], ref.sol(2 * t_flat - t[up])[0], atol=1e-10)
    # energy: RK4's error on the constrained motion (the flat impact is exact with e = 1)
    assert max(abs(e - E0) for e in E) < 1e-12 * P.m * P.g * 0.01


def test_free_fall_onto_the_lowest_corner():
    """Tilted, no torque (com = 0): the lowest corner lands at t = sqrt(2 h / g) with speed
    g t, with the attitude held (translation path) and with rotations free."""
    att = (0.004, -0.006, 0.3)
    low = abs(math.sin(att[1])) * FOOT[0] + abs(math.cos(att[1]) * math.sin(att[0])) * FOOT[1]
    drop = 2e-4
    for free in ((False, False, True, False, False, False), (True, True, True, True, True,
                                                               True)):
        body = Body.from_params(P, free=free, foot=FOOT)
        mv = Mover(P, body, [0, 0, low + drop, *att])
        assert mv.mass == any(free[3:])
        h = 1e-4
        t_hit = math.sqrt(2 * drop / P.g)
        for _ in range(math.ceil(t_hit / h)):
            mv.step(np.zeros(12), h)
        assert mv.touchdowns == 1 and mv.contact
        # RK4 is exact for constant acceleration; the angles stayed (no torque)
        assert mv.v_impact == pytest.approx(P.g * t_hit, rel=1e-9)
        corners = [(FOOT[0] * a, FOOT[1] * b) for a, b in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
        R = rotation(*mv.q[3:])
        # the lowest corner on the surface to the rounding of its 3-term height: 8 ulp of
        # z + foot_x + foot_y
        lowest = min(mv.q[2] + (R @ [sx, sy, 0])[2] for sx, sy in corners)
        assert_close_rel(lowest, 0.0, 8, abs(mv.q[2]) + FOOT[0] + FOOT[1], "lowest corner")


def test_energy_is_conserved_in_a_tumbling_drop_with_elastic_corners():
    """z, roll, pitch free, centre of mass offset, tilted drop from 1 mm, e = 1, no coil
    current: several single-corner impacts; kinetic + potential energy stays."""
    body = Body.from_params(P, free=(False, False, True, True, True, False), restitution=1.0,
                            com=COM, foot=FOOT)
    mv = Mover(P, body, [0, 0, 1e-3 + 0.1 * 0.01, 0.004, 0.006, 0.0])
    E0 = mechanical_energy(mv.q, mv.qd, body)
    for _ in range(300):
        mv.step(np.zeros(12), 1e-4)
    assert mv.touchdowns >= 3
    # e = 1 at single-corner impacts is exact; RK4 adds ~1e-15 J per step
    assert abs(mechanical_energy(mv.q, mv.qd, body) - E0) < 1e-11 * E0


def test_resting_flat_and_tipping_over_an_edge():
    """Flat on the stator: a centre of mass inside the footprint rests (normal force m g,
    nothing moves); outside it (com_x > foot_x) the mover tips over the +x edge, starting
    with the pitch acceleration of the edge pivot, m g (cx - fx) / I_edge at z = 0."""
    free = (False, False, True, True, True, False)
    body = Body.from_params(P, free=free, com=COM, foot=FOOT)
    mv = Mover(P, body, np.zeros(6))
    assert mv.contact and mv._S == [0, 1, 2, 3]
    for _ in range(100):
        mv.step(np.zeros(12), 1e-4)
    assert_close_rel(mv.contact_force(), P.m * P.g, 8, what="resting force")   # 1.5 seen
    # nothing moves: residues below 1e-10 of what gravity adds in a step (g h, g h^2)
    h = 1e-4
    assert np.abs(mv.q).max() < 1e-8 * P.g * h * h and np.abs(mv.qd).max() < 1e-10 * P.g * h
    cx, cz = 0.12, 0.01
    body = Body.from_params(P, free=free, com=(cx, 0, cz), foot=FOOT)
    mv = Mover(P, body, np.zeros(6))
    h = 1e-5
    mv.step(np.zeros(12), h)
    assert mv.contact and mv._S == [0, 3]
    # pivot on the edge x = fx: I_edge = I_yy + m ((cx - fx)^2 + cz^2); pitch = a t^2 / 2
    I_edge = P.Iyy + P.m * ((cx - FOOT[0]) ** 2 + cz ** 2)
    a = P.m * P.g * (cx - FOOT[0]) / I_edge
    assert mv.q[4] == pytest.approx(a * h * h / 2, rel=1e-6)    # ~h * rate: higher orders
    assert mv.q[2] == pytest.approx(FOOT[0] * math.sin(mv.q[4]), rel=1e-9)


def test_lift_off_from_flat_rest_only_above_the_weight():
    free = (False, False, True, True, True, False)
    body = Body.from_params(P, free=free, com=(0, 0, COM[2]), foot=FOOT)
    mv = Mover(P, body, np.zeros(6))
    i = coil_currents(0.99 * P.m * P.g, 0.0, 0, 0, P.tau, P.K_f0, P.K2, P.K3)
    for _ in range(20):
        mv.step(i, 1e-5)
    assert mv.contact and mv.contact_force() == pytest.approx(0.01 * P.m * P.g, rel=1e-6)
    assert abs(mv.q[2]) < 1e-8 * P.g * 1e-5 * 1e-5     # not lifted: 1e-8 of g h^2
    i = coil_currents(1.01 * P.m * P.g, 0.0, 0, 0, P.tau, P.K_f0, P.K2, P.K3)
    mv.step(i, 1e-5)
    assert not mv.contact and mv.q[2] > 0
