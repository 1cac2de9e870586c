"""Coulomb friction at the contact(s) (Body.mu_static, mu_kinetic; docs/physics.md, "Friction
at the contact"): the slide to rest against its closed form, a resting mover that stays put
exactly or slips, and the C flavour (models/native/src/dynamics.c) equal to src/maglev.

Tolerances: with the in-plane forces zero the deceleration mu_k g is constant, which RK4
integrates exactly (a quadratic position), and the stop is the root of the slip velocity
located inside the step; what is left is the rounding of the n steps' sums, <= 4 n ulp of
the value (relative). Stick holds the planar DOFs as a servo does: equality. C vs Python:
the translation path computes the same expressions in the same order on the same libm
(equal bit for bit); the mass path uses numpy's rotation (its own SIMD sin/cos): relative
ulps of tests/tolerances.py, the discrete decisions (contact, touchdowns) exactly.
"""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from helpers import arr, msgbuf, ptr, pvec
from tolerances import EPS, STATE_ULPS, STEP_ULPS, assert_close_rel, block_scale

from maglev.commutation import coil_currents
from maglev.dynamics import Body, Mover
from maglev.params import PAPER

P = PAPER
FOOT = (0.05, 0.04)
R_FOOT = math.hypot(*FOOT)           # every corner's distance from the origin
H = 1e-5
X_Z = (True, False, True, False, False, False)            # translation path, origin contact
XY_Z = (True, True, True, False, False, False)
X_Z_YAW = (True, False, True, False, False, True)         # mass path, four corners
Z_YAW = (False, False, True, False, False, True)
RUN_ULPS = np.r_[[STATE_ULPS] * 12, 0, STATE_ULPS, 0, STEP_ULPS]
RUN_BLOCKS = (slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12))


@pytest.fixture(scope="module")
def lib(physics_lib):
    return physics_lib


def python_run(free, currents, q0=(0,) * 6, qd0=(0,) * 6, foot=(0.0, 0.0), mu=(0.4, 0.3)):
    body = Body.from_params(P, free=free, foot=foot, mu_static=mu[0], mu_kinetic=mu[1])
    mv = Mover(P, body, arr(q0), arr(qd0))
    out = np.zeros((len(currents), 16))
    for k, i in enumerate(currents):
        mv.step(i, H)
        out[k] = [*mv.q, *mv.qd, mv.contact, mv.v_impact, mv.touchdowns, mv.contact_force()]
    return out


def c_run(lib, free, currents, q0=(0,) * 6, qd0=(0,) * 6, foot=(0.0, 0.0), mu=(0.4, 0.3)):
    n = len(currents)
    out, m = np.zeros((n, 16)), msgbuf()
    rc = lib.t_friction_run(ptr(pvec()), (ctypes.c_int * 6)(*map(int, free)), ptr(arr((0,) * 3)),
                            ptr(arr(foot)), ptr(arr(mu)), ptr(arr(q0)), ptr(arr(qd0)), 1,
                            ptr(arr(currents)), n, ctypes.c_double(H), ptr(out), m)
    assert rc == 0, m.value
    return out


def lift(fraction, n):
    """The paper's lift pattern for fraction x m g at the origin, held for n steps."""
    return np.tile(coil_currents(fraction * P.m * P.g, 0.0, 0, 0, P.tau, P.K_f0, P.K2, P.K3),
                   (n, 1))


def start_wrench(free, currents, q0, foot=(0.0, 0.0)):
    mv = Mover(P, Body.from_params(P, free=free, foot=foot), arr(q0))
    mv._set_currents(currents)
    return mv.wrench(mv.q)


Y_Z = (False, True, True, False, False, False)
SLIDES = [("origin, x", X_Z, (0.01, 0.0), (0.0, 0.0), 0.0),
          ("origin, x and y", XY_Z, (0.006, -0.008), (0.0, 0.0), 0.0),
          ("four corners, yaw free", X_Z_YAW, (0.01, 0.0), FOOT, 0.0),
          ("origin, y, lifted", Y_Z, (0.0, 0.01), (0.0, 0.0), 0.5)]


@pytest.mark.parametrize("what, free, v0, foot, fraction", SLIDES, ids=[s[0] for s in SLIDES])
def test_slide_to_rest_is_the_closed_form(what, free, v0, foot, fraction):
    """Decelerates at a = mu_k (m g - F_z) / m along its velocity, stops at v0 / a after
    v0^2 / (2 a), and stays there. Without currents F_z = 0; lifted, the paper's pattern at
    x = 0 (units A and C: their wrench depends on x only) gives a constant F_z, no F_y."""
    mu_k = 0.3
    n = 900
    qd0 = (v0[0], v0[1], 0, 0, 0, 0)
    cur = lift(fraction, n) if fraction else np.zeros((n, 12))
    w = start_wrench(free, cur[0], (0,) * 6, foot)
    assert w[1] == 0.0 and (w[2] > 10.0) == bool(fraction)
    run = python_run(free, cur, qd0=qd0, foot=foot, mu=(0.4, mu_k))
    a = mu_k * (P.m * P.g - w[2]) / P.m
    speed0 = math.hypot(*v0)
    t_stop, d_stop = speed0 / a, speed0 ** 2 / (2 * a)
    speed = np.hypot(run[:, 6], run[:, 7])
    k = int(np.argmax(speed == 0.0))          # the first sample at rest
    assert 0 < k < n - 1 and np.all(speed[k:] == 0.0)
    t = (np.arange(n) + 1) * H
    tol = 4 * k * EPS
    np.testing.assert_allclose(speed[:k], speed0 - a * t[:k], rtol=0, atol=tol * speed0)
    # the simulated stop: the zero of the (linear) speed samples before it
    t_sim = t[k - 2] + speed[k - 2] * H / (speed[k - 2] - speed[k - 1])
    d_sim = math.hypot(run[-1, 0], run[-1, 1])
    assert abs(t_sim / t_stop - 1) <= tol and abs(d_sim / d_stop - 1) <= tol, \
        (t_sim, t_stop, d_sim, d_stop)
    # along the initial direction, and nothing else moved (the corners' friction: no torque)
    assert abs(run[-1, 0] * v0[1] - run[-1, 1] * v0[0]) <= tol * d_stop * speed0
    np.testing.assert_array_equal(run[k:, :6], np.tile(run[-1, :6], (n - k, 1)))
    np.testing.assert_array_equal(run[:, 2:6], 0.0)


def test_resting_mover_in_plane_sticks_within_mu_s_and_slips_beyond():
    """Off the commutation origin the lift pattern pushes in-plane (F_x, F_y); the normal
    force is m g - F_z. Within mu_s N the mover stays put exactly; beyond, it starts at
    (|F_t| - mu_k N) / m along F_t."""
    q0 = (0.002, 0.001, 0, 0, 0, 0)
    cur = lift(0.5, 50)
    w = start_wrench(XY_Z, cur[0], q0)
    Ft, N = math.hypot(w[0], w[1]), P.m * P.g - w[2]
    assert Ft > 0.1 and N > 10
    ratio = Ft / N
    held = python_run(XY_Z, cur, q0=q0, mu=(1.25 * ratio, ratio))
    np.testing.assert_array_equal(held[:, :6], np.tile(q0, (50, 1)))
    np.testing.assert_array_equal(held[:, 6:12], 0.0)
    mu_k = 0.6 * ratio
    slid = python_run(XY_Z, cur[:1], q0=q0, mu=(0.75 * ratio, mu_k))
    a = (Ft - mu_k * N) / P.m
    v = slid[0, 6:8] / H                       # the first step's mean acceleration
    # the force changes over the step by the in-plane stiffness (~k |F|) times the travel
    # a h^2 / 2: relative 1e-6 bounds it with a margin of ~100
    np.testing.assert_allclose(v, a * np.array([w[0], w[1]]) / Ft, rtol=1e-6)


def test_resting_mover_yaw_sticks_within_mu_s_n_r_and_spins_beyond():
    """Yaw free on four corners at yaw 0.01 rad: the lift pattern's yaw torque T_z
    (docs/physics.md: dT_z/dpsi > 0) does not turn the mover while mu_s N r > |T_z|; with
    mu_s N r < |T_z| it spins up at (|T_z| - mu_k N r) / I_zz."""
    q0 = (0, 0, 0, 0, 0, 0.01)
    cur = lift(0.5, 200)
    w = start_wrench(Z_YAW, cur[0], q0, FOOT)
    Tz, N = w[5], P.m * P.g - w[2]
    assert Tz > 0.1
    ratio = abs(Tz) / (N * R_FOOT)          # the mu at which friction just holds
    held = python_run(Z_YAW, cur, q0=q0, foot=FOOT, mu=(1.25 * ratio, ratio))
    np.testing.assert_array_equal(held[:, :12], np.tile([*q0, *(0,) * 6], (200, 1)))
    assert_close_rel(held[:, 15], np.full(200, N), 16, what="normal force")
    mu_k = 0.6 * ratio
    spun = python_run(Z_YAW, cur, q0=q0, foot=FOOT, mu=(0.75 * ratio, mu_k))
    acc = (abs(Tz) - mu_k * N * R_FOOT) / P.Izz
    # first step's mean: T_z grows by dT_z/dpsi (40 N m/rad) x acc h^2 / 2 over the step
    assert abs(spun[0, 11] / H / acc - 1) <= 1e-6
    assert spun[-1, 5] - q0[5] > 0.5 * acc * (200 * H) ** 2     # and keeps turning


def test_frictionless_default_and_refusals():
    """mu = 0 is the frictionless model: the same bits as a Body without the fields."""
    cur = lift(0.5, 30)
    q0 = (0.002, 0.001, 0, 0, 0, 0.01)
    a = python_run(X_Z_YAW, cur, q0=q0, foot=FOOT, mu=(0.0, 0.0))
    mv = Mover(P, Body.from_params(P, free=X_Z_YAW, foot=FOOT), arr(q0))
    for k in range(30):
        mv.step(cur[k], H)
        np.testing.assert_array_equal(a[k, :12], [*mv.q, *mv.qd])
    for mu, text in (((0.2, 0.3), "parameter mu_kinetic = 0.3 must be <= mu_static = 0.2"),
                     ((-0.1, 0.0), "parameter mu_static = -0.1 must be a finite number >= 0"),
                     ((0.1, math.nan), "parameter mu_kinetic = nan must be a finite number")):
        with pytest.raises(ValueError, match=text.replace(".", r"\.")):
            Body.from_params(P, free=X_Z, mu_static=mu[0], mu_kinetic=mu[1])


Q0, YAW0, DX = (0,) * 6, (0, 0, 0, 0, 0, 0.01), (0.002, 0.001, 0, 0, 0, 0)
C_RUNS = [("slide, origin", X_Z, Q0, (0.01, 0, 0, 0, 0, 0), (0, 0), 0.0, (0.15, 0.1)),
          ("slide, x and y", XY_Z, Q0, (0.006, -0.008, 0, 0, 0, 0), (0, 0), 0.0, (0.15, 0.1)),
          ("slide, y, lifted", Y_Z, Q0, (0, 0.01, 0, 0, 0, 0), (0, 0), 0.5, (0.15, 0.1)),
          ("slip from rest, lifted", XY_Z, DX, Q0, (0, 0), 0.5, (0.05, 0.03)),
          ("slide, corners", X_Z_YAW, Q0, (0.01, 0, 0, 0, 0, 0), FOOT, 0.0, (0.15, 0.1)),
          ("yaw spin, corners", Z_YAW, YAW0, Q0, FOOT, 0.5, (0.08, 0.05)),
          ("corners, yaw held", Z_YAW, YAW0, Q0, FOOT, 0.3, (0.15, 0.1))]


@pytest.mark.parametrize("what, free, q0, qd0, foot, fraction, mu", C_RUNS,
                         ids=[r[0] for r in C_RUNS])
def test_c_equals_python(lib, what, free, q0, qd0, foot, fraction, mu):
    n = 400
    cur = lift(fraction, n) if fraction else np.zeros((n, 12))
    c = c_run(lib, free, cur, q0, qd0, foot, mu)
    py = python_run(free, cur, q0, qd0, foot, mu)
    moved = np.any(py[:, 6:12] != 0.0) and np.any(py[-1, :6] != np.asarray(q0))
    assert moved != what.endswith("held")
    if not any(free[3:]):      # the translation path: the same expressions, libm, order
        np.testing.assert_array_equal(c, py)
    else:
        np.testing.assert_array_equal(c[:, [12, 14]], py[:, [12, 14]])
        assert_close_rel(c, py, RUN_ULPS, block_scale(py, *RUN_BLOCKS), "C vs Python")


def test_c_refuses_as_python(lib):
    out = np.zeros(16)
    for mu, text in (((0.2, 0.3), "parameter mu_kinetic = 0.3 must be <= mu_static = 0.2"),
                     ((-0.1, 0.0), "parameter mu_static = -0.1 must be a finite number >= 0")):
        m = msgbuf()
        assert lib.t_friction_run(ptr(pvec()), (ctypes.c_int * 6)(*X_Z), ptr(arr((0,) * 3)),
                                  ptr(arr((0, 0))), ptr(arr(mu)), ptr(np.zeros(6)),
                                  ptr(np.zeros(6)), 1, ptr(np.zeros(12)), 1,
                                  ctypes.c_double(H), ptr(out), m) != 0
        assert m.value.decode() == text
