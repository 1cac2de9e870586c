"""The mass-properties and corner-contact model in C (models/native/src/dynamics.c) held
equal to src/maglev/dynamics.py on random inputs and over whole runs.

Tolerances (tests/tolerances.py): the C mirrors each Python expression in the same order;
the contact solver runs on Python floats in both (equal bit for bit); numpy's rotation (its
own SIMD sin/cos, per CPU) and matrix products give a few ulps of the largest entry. Whole
runs with rotations free, impacts and resting corners: the state within STATE_ULPS, per-step
quantities within STEP_ULPS of their block's magnitude. The discrete decisions (which
corners touch, rest, carry force) must be the same: contact and the touchdown count are
compared exactly.
"""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from helpers import arr, msgbuf, ptr, pvec
from test_native_physics import RUN_BLOCKS, RUN_ULPS
from tolerances import STATE_ULPS, STEP_ULPS, assert_close_rel, block_scale

from maglev.commutation import coil_currents
from maglev.dynamics import Body, Mover, corner_gap, corner_row, lcp, mass_terms, mechanical_energy
from maglev.params import PAPER
from maglev.plant import Plant

P = PAPER
FOOT = (0.1, 0.1)
COM = (0.004, -0.003, 0.012)


@pytest.fixture(scope="module")
def lib(physics_lib):
    return physics_lib


def test_mass_terms_equal_python(lib):
    rng = np.random.default_rng(11)
    for _ in range(50):
        com = arr(rng.uniform(-0.03, 0.03, 3))
        q = arr([*rng.uniform(-0.01, 0.01, 3), *rng.uniform(-0.6, 0.6, 3)])
        qd = arr(rng.uniform(-3, 3, 6))
        w = arr(rng.uniform(-40, 40, 6))
        body = Body.from_params(P, free=(True,) * 6, com=com)
        M, rhs = np.zeros(36), np.zeros(6)
        lib.t_mass_terms(ptr(arr([P.m, P.g, P.Ixx, P.Iyy, P.Izz])), ptr(com), ptr(q), ptr(qd),
                         ptr(w), ptr(M), ptr(rhs))
        Mp, rp = mass_terms(q, qd, w, body)
        # rotation entries (sin/cos, 1 ulp each) times inertia and offsets, sums of <= 9
        # terms that do not cancel beyond 2x (the wrench and weight dominate rhs): 32 ulp
        assert_close_rel(M, np.ravel(Mp), 32, what="mass matrix")
        assert_close_rel(rhs, rp, 32, what="mass rhs")


def test_corner_rows_and_complementarity_equal_python(lib):
    rng = np.random.default_rng(12)
    for _ in range(50):
        q = arr([0, 0, rng.uniform(0, 1e-3), *rng.uniform(-0.3, 0.3, 3)])
        qd = arr(rng.uniform(-2, 2, 6))
        c = arr(rng.uniform(-0.1, 0.1, 2))
        out = np.zeros(8)
        lib.t_corner(ptr(q), ptr(qd), ptr(c), ptr(out))
        row, kap = corner_row(q, qd, c)
        np.testing.assert_array_equal(out, [corner_gap(q, c), *row, kap])   # same libm
    for n in (1, 2, 3, 4):
        for _ in range(30):
            J = rng.normal(size=(n, 3 if n == 4 else n))     # n = 4: rank 3, as flat corners
            A = arr(J @ J.T)
            b = arr(rng.normal(size=n))
            out = np.zeros(13)
            lib.t_lcp(n, ptr(A), ptr(b), ctypes.c_double(1e-12), ctypes.c_double(1e-12),
                      ptr(out))
            T, lam, w = lcp(A.tolist(), b.tolist(), 1e-12, 1e-12)
            nT = int(out[0])
            assert [int(t) for t in out[1:1 + nT]] == T
            # exact: the same enumeration and elimination on Python floats as in C
            np.testing.assert_array_equal(out[5:5 + nT], lam)
            np.testing.assert_array_equal(out[9:9 + n], w)


# mass run columns: q, qd, contact, v_impact, touchdowns, contact force
MASS_RUN_ULPS = np.r_[[STATE_ULPS] * 12, 0, STATE_ULPS, 0, STEP_ULPS]
MASS_RUN_BLOCKS = (slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12))
# plant run columns as in test_native_physics, then the mechanical energy (of the state)
PLANT_RUN_ULPS = np.r_[RUN_ULPS, STATE_ULPS]
PLANT_RUN_BLOCKS = RUN_BLOCKS


def run_both(lib, free, currents, q0, qd0=(0,) * 6, com=COM, foot=FOOT, restitution=0.0,
             h=1e-4, n_sub=1):
    n = len(currents)
    out = np.zeros((n, 16))
    m = msgbuf()
    rc = lib.t_mass_run(ptr(pvec()), (ctypes.c_int * 6)(*map(int, free)),
                        ctypes.c_double(restitution), ptr(arr(com)), ptr(arr(foot)),
                        ptr(arr(q0)), ptr(arr(qd0)), n_sub, ptr(arr(currents)), n,
                        ctypes.c_double(h), ptr(out), m)
    assert rc == 0, m.value
    body = Body.from_params(P, free=free, restitution=restitution, com=com, foot=foot)
    mv = Mover(P, body, arr(q0), arr(qd0), n_sub=n_sub)
    py = np.zeros((n, 16))
    for k in range(n):
        mv.step(currents[k], h)
        py[k] = [*mv.q, *mv.qd, mv.contact, mv.v_impact, mv.touchdowns, mv.contact_force()]
    return out, py


def assert_runs_equal(c, py):
    np.testing.assert_array_equal(c[:, [12, 14]], py[:, [12, 14]])    # contact, touchdowns
    assert_close_rel(c, py, MASS_RUN_ULPS, block_scale(py, *MASS_RUN_BLOCKS), "C vs Python")


def lift(F, n, jitter=0.0, seed=0):
    rng = np.random.default_rng(seed)
    base = coil_currents(F, 0.0, 0, 0, P.tau, P.K_f0, P.K2, P.K3)
    return base * (1 + jitter * rng.standard_normal((n, 1)))


def test_free_flight_with_com_offset_equals_python(lib):
    """Every DOF free from a tilted pose in hover, with jittered currents (no contact; the
    origin contact model, no footprint)."""
    cur = lift(P.m * P.g, 60, 0.02) * math.exp(-P.k * 1e-3)
    c, py = run_both(lib, (True,) * 6, cur, q0=(1e-3, -2e-3, 1e-3, 0.01, -0.02, 0.03),
                     qd0=(0, 0, 0, 0.1, -0.2, 0.3), foot=(0.0, 0.0), h=1e-5)
    assert not py[:, 12].any()
    assert_runs_equal(c, py)


@pytest.mark.parametrize("restitution", [0.0, 0.6])
def test_tilted_drop_onto_the_corners_equals_python(lib, restitution):
    """z, roll, pitch free, centre of mass offset: falls, hits a corner, rocks and spins
    round the corners, comes to rest flat (e = 0) or bounces (e = 0.6)."""
    c, py = run_both(lib, (False, False, True, True, True, False), np.zeros((250, 12)),
                     q0=(0, 0, 1e-3, 0.002, 0.003, 0), restitution=restitution)
    assert py[-1, 14] >= 4
    if restitution == 0:
        assert py[-1, 12] == 1 and py[-1, 15] == pytest.approx(P.m * P.g, rel=1e-9)
    assert_runs_equal(c, py)


def test_takeoff_from_flat_rest_with_com_offset_equals_python(lib):
    """Flat on four corners; a lift 5 % above the weight at the centre tips it up over the
    corner nearest the centre of mass (+x, -y), pivoting (and sliding: frictionless) on it;
    every DOF but yaw free."""
    cur = np.vstack([np.zeros((5, 12)), lift(1.05 * P.m * P.g, 200, 0.01)])
    c, py = run_both(lib, (True, True, True, True, True, False), cur, q0=(0,) * 6, h=1e-5)
    assert py[0, 12] == 1 and py[-1, 12] == 1
    assert py[-1, 2] > 1e-6 and py[-1, 3] > 0 and py[-1, 4] > 0     # up on corner (+x, -y)
    assert_runs_equal(c, py)


def test_held_tilt_lands_on_its_lowest_corner_equals_python(lib):
    """Attitude held at a tilt (the translation path): the surface is at z_floor."""
    att = (0.004, -0.006, 0.0)
    low = abs(math.sin(att[1])) * FOOT[0] + abs(math.cos(att[1]) * math.sin(att[0])) * FOOT[1]
    cur = np.vstack([lift(1.2 * P.m * P.g, 300), np.zeros((900, 12))])
    c, py = run_both(lib, (False, False, True, False, False, False), cur,
                     q0=(0, 0, low, *att), h=1e-5, restitution=0.3)
    assert py[-1, 12] == 1 and py[-1, 14] >= 2 and py[-1, 2] == low
    assert_runs_equal(c, py)


def test_refusals_name_the_parameter(lib):
    free = (ctypes.c_int * 6)(0, 0, 1, 1, 1, 0)
    out = np.zeros(16)
    for com, foot, q0, text in (((0, math.nan, 0), FOOT, (0,) * 6, "parameter com_y = nan "
                                 "must be a finite number"),
                                (COM, (-0.1, 0.1), (0,) * 6, "parameter foot_x = -0.1 must be "
                                 "a finite number >= 0"),
                                (COM, FOOT, (0, 0, 1e-4, 0, 0.01, 0), "initial pose puts the "
                                 "footprint's lowest corner at z = ")):
        m = msgbuf()
        assert lib.t_mass_run(ptr(pvec()), free, ctypes.c_double(0.0), ptr(arr(com)),
                              ptr(arr(foot)), ptr(arr(q0)), ptr(np.zeros(6)), 1,
                              ptr(np.zeros(12)), 1, ctypes.c_double(1e-5), ptr(out), m) != 0
        assert text in m.value.decode()
        with pytest.raises(ValueError) as e:
            Mover(P, Body.from_params(P, free=tuple(free), com=com, foot=foot), arr(q0))
        assert text in str(e.value)
        if text.startswith("initial"):
            assert str(e.value) == m.value.decode()


def test_plant_with_mass_options_equals_python(lib):
    """The plant as the FMU builds it (coils, back-EMF) with the options on, rotations free:
    lifted off flat rest with jittered currents, tilting on the centre-of-mass offset."""
    free = (False, False, True, True, True, False)
    cur = lift(1.1 * P.m * P.g, 150, 0.01, seed=3)
    n = len(cur)
    out = np.zeros((n, 46))
    m = msgbuf()
    assert lib.t_plant_mass_run(ptr(pvec()), (ctypes.c_int * 6)(*free), ctypes.c_double(0.5),
                                ptr(arr(COM)), ptr(arr(FOOT)), ptr(np.zeros(6)), ptr(arr(cur)),
                                n, ctypes.c_double(1e-5), ptr(out), m) == 0, m.value
    body = Body.from_params(P, free=free, restitution=0.5, com=COM, foot=FOOT)
    pl = Plant(P, body, np.zeros(6))
    py = np.zeros((n, 46))
    for k in range(n):
        pl.step(cur[k], 1e-5)
        mv = pl.mover
        py[k] = [*mv.q, *mv.qd, *pl.u, *pl.i, *pl.wrench, mv.contact, mv.v_impact,
                 mv.touchdowns, mechanical_energy(mv.q, mv.qd, body)]
    assert py[-1, 2] > 0 and abs(py[-1, 4]) > 1e-7      # lifted and tilted
    np.testing.assert_array_equal(out[:, 42:45:2], py[:, 42:45:2])
    assert_close_rel(out, py, PLANT_RUN_ULPS, block_scale(py, *PLANT_RUN_BLOCKS), "C vs Python")


# (the plant FMU of both flavours with these options: tests/test_fmus.py, PLANT_OPTIONS)
