"""The native physics (models/native/src, C99) held equal to src/maglev on random inputs.

Equality by design: the Python step path computes the C flavour's expressions in its order,
with libm through math.* and no BLAS or CPU-dispatched numpy kernels (maglev.fixedla), so the
wrench basis and matrix, the currents, the rise power and whole plant and meter runs agree
bit for bit (tests/test_cpu_dispatch.py: on every CPU kernel). Only t_run differs: two
quadratures of one integral, each to ~1e-13.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np
import pytest
from helpers import PARAM_ORDER, arr, msgbuf, plant_rows, ptr, pvec
from tolerances import STATE_ULPS, STEP_ULPS

from maglev import noise, strategy, wrench
from maglev.commutation import coil_currents
from maglev.dynamics import Body
from maglev.params import PAPER
from maglev.plant import Plant
from maglev.power import PowerMeter

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "models" / "native" / "src"
# plant run columns q, qd, u, i, wrench, contact, v_impact, touchdowns: the budgets of
# tests/test_native_mass.py's runs with the mass options (here every run is exact)
RUN_ULPS = np.r_[[STATE_ULPS] * 12, [STEP_ULPS] * 30, 0, STATE_ULPS, 0]
RUN_BLOCKS = (slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12), slice(12, 24),
              slice(24, 36), slice(36, 42))


@pytest.fixture(scope="module")
def lib(physics_lib):
    return physics_lib


# --- random numbers: bit for bit --------------------------------------------------------------
def test_numpy_sfc64_is_the_documented_recurrence():
    M = (1 << 64) - 1
    a, b, c, w = noise.sfc64_state(7, 3)
    out = []
    for _ in range(12 + 50):
        t = (a + b + w) & M
        w += 1
        a, b, c = b ^ (b >> 11), (c + (c << 3)) & M, ((((c << 24) | (c >> 40)) & M) + t) & M
        out.append(t)
    assert noise.generator(7, 3).random_raw(50).tolist() == out[12:]


@pytest.mark.parametrize("seed,stream", [(0, 0), (1, 0), (2, 1), (-5, 2), (2**31 - 1, 3)])
def test_c_generator_equals_python(lib, seed, stream):
    n = 1000
    out = (ctypes.c_ulonglong * n)()
    lib.t_rng_raw(ctypes.c_longlong(seed), ctypes.c_uint(stream), n, out)
    assert list(out) == noise.generator(seed, stream).random_raw(n).tolist()


@pytest.mark.parametrize("dist,width", [("uniform", 1), ("uniform", 12), ("gaussian", 1),
                                        ("gaussian", 6)])
def test_c_error_stream_equals_python(lib, dist, width):
    n = 5000                                   # more than one Python block of 4096
    out = np.zeros(n * width)
    assert lib.t_error_stream(ctypes.c_double(0.005), dist.encode(), ctypes.c_longlong(11),
                              width, ctypes.c_uint(1), n, ptr(out), msgbuf()) == 0
    s = noise.ErrorStream(0.005, dist, 11, width=width, stream=1)
    py = np.array([s.draw().copy() for _ in range(n)]).ravel()
    assert np.array_equal(out, py)             # same glibc: the same bits


def test_error_stream_statistics():
    s = noise.ErrorStream(1.0, "gaussian", 3, width=2)
    x = np.array([s.draw().copy() for _ in range(40000)])
    assert np.all(np.abs(x.mean(0)) < 0.02) and np.all(np.abs(x.std(0) - 1) < 0.02)
    u = noise.ErrorStream(0.5, "uniform", 3)
    y = np.array([u.draw()[0] for _ in range(40000)])
    assert y.min() >= -0.5 and y.max() < 0.5 and abs(y.std() - 0.5 / np.sqrt(3)) < 0.005
    # streams of one seed are independent sequences
    a = noise.generator(3, 0).random_raw(100)
    b = noise.generator(3, 1).random_raw(100)
    assert not np.any(a == b)


def test_c_error_stream_refuses_bad_input(lib):
    m = msgbuf()
    out = np.zeros(1)
    assert lib.t_error_stream(ctypes.c_double(0.1), b"cauchy", ctypes.c_longlong(0), 1,
                              ctypes.c_uint(0), 1, ptr(out), m) != 0
    assert b"cauchy" in m.value
    assert lib.t_error_stream(ctypes.c_double(-1.0), b"uniform", ctypes.c_longlong(0), 1,
                              ctypes.c_uint(0), 1, ptr(out), m) != 0


# --- parameters --------------------------------------------------------------------------------
def test_B0_and_parameter_checks(lib):
    lib.t_B0.restype = ctypes.c_double
    # exact: the same expression in the same order, the same libm sin/expm1 in this process
    assert lib.t_B0(ptr(pvec())) == PAPER.B0
    for name, bad in (("m", -1.0), ("tau", 0.0), ("Y0", 0.0), ("K_f0", 0.0), ("R", np.nan)):
        p = pvec()
        p[PARAM_ORDER.index(name)] = bad
        m = msgbuf()
        assert lib.t_params_check(ptr(p), m) != 0
        assert f"parameter {name} =".encode() in m.value
        with pytest.raises(ValueError, match=f"parameter {name}"):
            PAPER.with_(**{name: bad})
    p = pvec()
    p[PARAM_ORDER.index("c_bundle")] = PAPER.side_spacing
    m = msgbuf()
    assert lib.t_params_check(ptr(p), m) != 0 and b"overlap" in m.value


# --- field and wrench --------------------------------------------------------------------------
def random_params(rng):
    return PAPER.with_(tau=rng.uniform(0.01, 0.03), h_coil=rng.uniform(2e-3, 1e-2),
                       L_side=rng.uniform(0.03, 0.1), c_bundle=rng.uniform(2e-3, 8e-3),
                       side_spacing=rng.uniform(9e-3, 0.02), Y0=rng.uniform(0.03, 0.09),
                       X0=rng.uniform(-0.09, -0.03), n_turns=int(rng.integers(50, 300)))


def test_wrench_basis_equals_python_at_random_attitudes(lib):
    rng = np.random.default_rng(1)
    for trial in range(40):
        params = PAPER if trial < 20 else random_params(rng)
        att = arr(rng.uniform(-0.3, 0.3, 3)) if trial % 4 else arr([0.0, 0.0, 0.0])
        out = np.zeros(2 * 6 * 12 * 2)
        lib.t_wrench_basis(ptr(pvec(params)), ptr(att), ptr(out))
        py = wrench.wrench_basis(wrench.rotation(*att), params).ravel()
        assert np.array_equal(out[0::2], py.real) and np.array_equal(out[1::2], py.imag), trial


def test_wrench_matrix_equals_python_at_random_poses(lib):
    rng = np.random.default_rng(2)
    for _ in range(40):
        pose = arr([*rng.uniform(-0.05, 0.05, 2), rng.uniform(0, 5e-3),
                    *rng.uniform(-0.2, 0.2, 3)])
        out = np.zeros(72)
        lib.t_wrench_matrix(ptr(pvec()), ptr(pose), ptr(out))
        py = wrench.wrench_matrix(pose, PAPER).ravel()
        assert np.array_equal(out, py), pose


# --- commutation and strategy ------------------------------------------------------------------
def test_coil_currents_equal_python(lib):
    rng = np.random.default_rng(3)
    for _ in range(100):
        c = arr([rng.uniform(0.01, 0.03), rng.uniform(-6, -3), rng.uniform(-4, -2),
                 rng.uniform(8, 12), rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05)])
        F, z = rng.uniform(10, 60), rng.uniform(0, 3e-3)
        out = np.zeros(12)
        lib.t_coil_currents(ptr(c), ctypes.c_double(F), ctypes.c_double(z), ptr(out))
        py = coil_currents(F, z, c[4], c[5], *c[:4])
        assert np.array_equal(out, py)


def test_plan_equals_python(lib):
    """t_run: C's composite Gauss-Legendre vs scipy's adaptive quad, both to ~1e-13."""
    rng = np.random.default_rng(4)
    lib.t_rise_power.restype = ctypes.c_double
    for z_ce in [0.5e-3, 1e-3, 2e-3, 3e-3, *rng.uniform(0.1e-3, 5e-3, 10)]:
        out = np.zeros(4)
        lib.t_plan(ctypes.c_double(z_ce), ctypes.c_double(0.005), ctypes.c_double(PAPER.tau),
                   ctypes.c_double(PAPER.m), ctypes.c_double(PAPER.g), ptr(out))
        py = strategy.plan(z_ce, 0.005, PAPER.tau, PAPER.m, PAPER.g)
        assert out[0] == py.z_cf              # exact: the same math.log/expm1 expression
        # t_run: two quadratures of one integral, each to ~1e-13 (numerical accuracy)
        assert out[1] == pytest.approx(py.t_run, rel=1e-12, abs=0)
        assert out[3] == py.P_zmax
        for z in rng.uniform(0, z_ce, 5):
            assert lib.t_rise_power(*map(ctypes.c_double, (z, z_ce, PAPER.tau, PAPER.m,
                                                           PAPER.g))) == \
                float(strategy.rise_power(z, z_ce, PAPER.tau, PAPER.m, PAPER.g))


def test_condition_messages_equal_python(lib):
    cases = [(0.075, 0.0004, 1e-5, 9e-4, 1e-3, 0.88), (0.075, 0.05, 1e-5, 9e-4, 1e-3, 0.88),
             (0.075, 2e-5, 1e-5, 2e-3, 1e-3, 0.88), (0.075, 0.0004, 1e-5, 9e-4, 0.5, 0.88),
             (0.075, 0.05, 1e-4, 2e-3, 0.5, 0.88)]
    for args in cases:
        m = msgbuf()
        n = lib.t_conditions(*map(ctypes.c_double, args), m)
        py = strategy.check_conditions(*args)
        assert n == len(py)
        assert m.value.decode() == "; ".join(str(v) for v in py)


# --- plant and estimator over whole runs ---------------------------------------------------
def run_both(lib, free, currents, q0=(0, 0, 0, 0, 0, 0), amp_err=0.0, per_coil=False,
             seed=0, n_sub=1, inductance=0.0, restitution=0.0, dist="uniform", h=1e-5):
    n = len(currents)
    out = np.zeros((n, 45))
    opt = arr([inductance, amp_err, float(per_coil), seed, n_sub])
    free_c = (ctypes.c_int * 6)(*map(int, free))
    m = msgbuf()
    rc = lib.t_plant_run(ptr(pvec()), free_c, ctypes.c_double(restitution), ptr(arr(q0)),
                         ptr(opt), dist.encode(), ptr(arr(currents)), n, ctypes.c_double(h),
                         ptr(out), m)
    assert rc == 0, m.value
    body = Body.from_params(PAPER, free=free, restitution=restitution)
    pl = Plant(PAPER, body, arr(q0), n_sub=n_sub, inductance=inductance, amp_err=amp_err,
               amp_dist=dist, amp_per_coil=per_coil, seed=seed)
    py = plant_rows(pl, currents[:n], h)
    return out, py


def hover_currents(z_hat, n, jitter=0.0, seed=0):
    rng = np.random.default_rng(seed)
    base = coil_currents(PAPER.m * PAPER.g, z_hat, 0.0, 0.0, PAPER.tau, PAPER.K_f0, PAPER.K2,
                         PAPER.K3)
    return base * (1 + jitter * rng.standard_normal((n, 1)))


def assert_close(c, py):
    """A plant run: C equals Python bit for bit (the module docstring)."""
    d = np.abs(c - py)
    k, j = np.unravel_index(d.argmax(), d.shape)
    assert np.array_equal(c, py), f"step {k}, column {j}: {c[k, j]!r} vs {py[k, j]!r}"


def test_plant_takeoff_and_landing_equals_python(lib):
    """z free: rise with the z_cf current, then zero current: free fall and touchdown."""
    z_cf = strategy.false_gap(1e-3, PAPER.tau)
    cur = np.vstack([hover_currents(z_cf, 3000), np.zeros((3000, 12))])
    c, py = run_both(lib, (False, False, True, False, False, False), cur, amp_err=0.005, seed=3)
    assert py[-1, 42] == 1 and py[-1, 44] >= 1          # it landed
    assert_close(c, py)


@pytest.mark.parametrize("options", [
    {"per_coil": True, "amp_err": 0.005, "dist": "gaussian", "seed": 5},
    {"n_sub": 3, "inductance": 1.5e-3, "amp_err": 0.005},
    {"restitution": 0.5},
])
def test_plant_options_equal_python(lib, options):
    cur = np.vstack([hover_currents(0.8e-3, 1500, 0.01), np.zeros((2500, 12))])
    c, py = run_both(lib, (False, False, True, False, False, False), cur, **options)
    assert_close(c, py)


def test_plant_translation_and_rotation_free_equal_python(lib):
    """x, y free (attitude held), then every DOF free from a tilted pose."""
    cur = hover_currents(1e-3, 400, 0.02)
    c, py = run_both(lib, (True, True, True, False, False, False), cur,
                     q0=(1e-3, -2e-3, 1e-3, 0, 0, 0))
    assert_close(c, py)
    c, py = run_both(lib, (True, True, True, True, True, True), cur[:60],
                     q0=(1e-3, -2e-3, 3e-3, 0.01, -0.02, 0.03))   # tilted: clear of the stator
    assert_close(c, py)


def test_plant_refuses_bad_options(lib):
    m = msgbuf()
    out = np.zeros(45)
    free_c = (ctypes.c_int * 6)(0, 0, 1, 0, 0, 0)
    for opt, q0, word in (([-1.0, 0, 0, 0, 1], [0] * 6, b"L_coil"), ([0, 0, 0, 0, 0], [0] * 6,
                          b"n_sub"), ([0, 0, 0, 0, 1], [0, 0, -1e-3, 0, 0, 0], b"initial z")):
        assert lib.t_plant_run(ptr(pvec()), free_c, ctypes.c_double(0.0), ptr(arr(q0)),
                               ptr(arr(opt)), b"uniform", ptr(np.zeros(12)), 1,
                               ctypes.c_double(1e-5), ptr(out), m) != 0
        assert word in m.value


@pytest.mark.parametrize("model,opt", [
    ("none", [2.65, 0.001, 0, 0, 0, 0, 1, 0]),
    ("paper", [2.65, 0.001, 0, 0, 0, 0, 1, 2]),
    ("paper", [2.6, 0.003, 0, 0, 0, 0, 7, 9]),
    ("sensor", [2.65, 0.0, 0.01, 0.002, 1e-3, 1e-4, 3, 4]),
])
def test_meter_equals_python(lib, model, opt):
    rng = np.random.default_rng(5)
    n = 5000
    u, i = rng.uniform(-30, 30, (n, 6)), rng.uniform(-5, 5, (n, 6))
    out = np.zeros((n, 3))
    m = msgbuf()
    assert lib.t_meter_run(ptr(arr(opt)), model.encode(), ptr(u), ptr(i), n, ptr(out), m) == 0
    pm = PowerMeter(opt[0], model, opt[1], opt[2], opt[3], opt[4], opt[5], int(opt[6]),
                    int(opt[7]))
    py = np.array([pm.measure(u[k], i[k]) for k in range(n)])
    assert np.array_equal(out, py)
