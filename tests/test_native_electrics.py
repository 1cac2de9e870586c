"""The C plant's electrics and thermal options (models/native/src electrics.c, thermal.c,
plant.c) held equal to src/maglev on random inputs and over whole runs.

Tolerances as in test_native_physics.py: the C mirrors each Python expression in the same
order, so the loop and thermal functions agree bit for bit where numpy computes elementwise
(asserted exactly); whole runs (numpy's BLAS sums of Gamma i and Lm di differ from C's
sequential loops by ulps) get STATE_ULPS / STEP_ULPS of each quantity's block
(tests/tolerances.py)."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest
from helpers import arr, msgbuf, ptr, pvec
from test_native_physics import assert_close, hover_currents

from maglev import electrics, thermal
from maglev.dynamics import Body
from maglev.electrics import CurrentLoop
from maglev.params import PAPER
from maglev.plant import LoopOptions, Plant, ThermalOptions

M = electrics.unit_inductance_matrix(PAPER, 6, 5)
L, M1, M2 = M[0, 0], M[0, 1], M[0, 2]


@pytest.fixture(scope="module")
def lib(physics_lib):
    return physics_lib


def test_thermal_functions_equal_python_bit_for_bit(lib):
    rng = np.random.default_rng(1)
    n = 500
    inp = np.column_stack([rng.uniform(250, 400, n), rng.uniform(0, 100, n),
                           rng.uniform(250, 350, n), rng.uniform(1, 100, n),
                           rng.uniform(0.1, 5, n), rng.uniform(1e-6, 10, n),
                           rng.uniform(1e-3, 5e-3, n)])
    out = np.zeros((n, 3))
    lib.t_thermal(ptr(arr(inp)), n, ptr(out))
    T, P, Tm, C, Rth, h, a = inp.T
    step = [thermal.thermal_step(T[k], P[k], Tm[k], C[k], Rth[k], h[k]) for k in range(n)]
    py = np.column_stack([step, thermal.resistance(2.65, a, T),
                          thermal.kf_scale(-a / 3, T, 300.0)])
    assert np.array_equal(out, py)


def loop_both(lib, n=3000, seed=3, M_adj=M1, M_out=M2, U_max=30.0, **kw):
    rng = np.random.default_rng(seed)
    lopt = dict(loop_rate=200e3, bandwidth=3e3, U_max=U_max, gain_err=0.01, offset_err=0.02,
                noise_rms=0.01, noise_bandwidth=20e3)
    lopt.update(kw)
    i_cmd = np.repeat(rng.uniform(-5, 5, (n // 300, 12)), 300, axis=0)
    emf = rng.uniform(-2, 2, (n, 12))
    R = np.tile(2.65 * (1 + rng.uniform(0, 0.2, 12)), (n, 1))
    R[n // 2:] *= 1.01                                      # R(T) changes: new matrices
    dt = np.where(np.arange(n) < n // 3, 5e-6, 2e-6)       # and the period too
    out = np.zeros(24 + n * 60)
    m = msgbuf()
    vals = list(lopt.values())
    assert lib.t_current_loop(ptr(arr(vals)), ctypes.c_double(L), ctypes.c_double(2.65),
                              ctypes.c_double(M_adj), ctypes.c_double(M_out),
                              ctypes.c_longlong(seed), ptr(arr(i_cmd)), ptr(arr(emf)),
                              ptr(arr(R)), ptr(arr(dt)), n, ptr(out), m) == 0, m.value
    cl = CurrentLoop(L, 2.65, M_adj, M_out, *vals, seed=seed)
    py = [cl.gain, cl.offset]
    for k in range(n):
        u = cl.control(i_cmd[k], dt[k])
        i_m = cl.coil_step(u, emf[k], dt[k], R[k])
        py.append(np.concatenate([u, i_m, cl.i, cl.noise, cl.x]))
    return out, np.concatenate([np.ravel(p) for p in py])


@pytest.mark.parametrize("coupling", [True, False])
def test_current_loop_equals_python_bit_for_bit(lib, coupling):
    c, py = loop_both(lib, M_adj=M1 if coupling else 0.0, M_out=M2 if coupling else 0.0)
    assert np.array_equal(c, py)
    u = py[24:].reshape(-1, 60)[:, :12]
    assert np.abs(u).max() == 30.0                          # saturation was exercised


def test_loop_checks_equal_python(lib):
    base = dict(loop_rate=100e3, bandwidth=2e3, U_max=48.0, gain_err=0.0, offset_err=0.0,
                noise_rms=0.0, noise_bandwidth=20e3)
    cases = [({}, L, 0.0, 0.0), ({}, 0.0, 0.0, 0.0), ({"loop_rate": -1.0}, L, 0.0, 0.0),
             ({"bandwidth": 60e3}, L, 0.0, 0.0), ({"noise_rms": -0.1}, L, 0.0, 0.0),
             ({}, L, np.nan, 0.0), ({}, L, 1.2e-3, 0.0), ({"U_max": np.inf}, L, 0.0, 0.0)]
    for change, ll, ma, mo in cases:
        o = {**base, **change}
        m = msgbuf()
        rc = lib.t_check_loop(ptr(arr(list(o.values()))), ctypes.c_double(ll),
                              ctypes.c_double(ma), ctypes.c_double(mo), m)
        try:
            electrics.check_loop_options(ll, ma, mo, *o.values())
            assert rc == 0, m.value
        except ValueError as e:
            assert rc != 0 and m.value.decode() == str(e)


DEFAULT_T = ThermalOptions()
DEFAULT_LOOP = LoopOptions()


def options(amplifier="ideal", inductance=0.0, amp_err=0.0, per_coil=False, seed=0, n_sub=1,
            M_adj=0.0, M_out=0.0, loop=DEFAULT_LOOP, temps=DEFAULT_T):
    vec = [inductance, amp_err, float(per_coil), seed, n_sub, M_adj, M_out, loop.loop_rate,
           loop.bandwidth, loop.U_max, loop.gain_err, loop.offset_err, loop.noise_rms,
           loop.noise_bandwidth, float(temps.enabled), temps.alpha_R, temps.T_coil0,
           temps.T_mover, temps.C_th, temps.R_th, temps.beta_Kf, temps.T_magnet0,
           temps.T_magnet_ref, temps.T_magnet_drift]
    kw = dict(inductance=inductance, amp_err=amp_err, amp_per_coil=per_coil, seed=seed,
              n_sub=n_sub, amplifier=amplifier, M_adjacent=M_adj, M_outer=M_out, loop=loop,
              temps=temps)
    return arr(vec), kw


def run_both(lib, currents, free=(False, False, True, False, False, False), h=1e-5,
             q0=(0, 0, 0, 0, 0, 0), **opts):
    vec, kw = options(**opts)
    n = len(currents)
    out = np.zeros((n, 57))
    m = msgbuf()
    free_c = (ctypes.c_int * 6)(*map(int, free))
    rc = lib.t_plant_run_options(ptr(pvec()), free_c, ctypes.c_double(0.0), ptr(arr(q0)),
                                 ptr(vec), b"uniform", kw["amplifier"].encode(),
                                 ptr(arr(currents)), n, ctypes.c_double(h), ptr(out), m)
    assert rc == 0, m.value
    pl = Plant(PAPER, Body.from_params(PAPER, free=free), arr(q0), **kw)
    py = np.zeros((n, 57))
    for k in range(n):
        pl.step(currents[k], h)
        mv = pl.mover
        py[k] = [*mv.q, *mv.qd, *pl.u, *pl.i, *pl.wrench, mv.contact, mv.v_impact,
                 mv.touchdowns, *pl.T]
    return out, py


HOT = ThermalOptions(enabled=True, T_coil0=300.0, T_mover=295.0, T_magnet0=305.0,
                     T_magnet_drift=2.0, C_th=0.05)        # small C_th: visible heating


@pytest.mark.parametrize("opts", [
    {"amplifier": "current_loop", "inductance": L, "M_adj": M1, "M_out": M2, "seed": 4,
     "loop": LoopOptions(loop_rate=300e3, gain_err=0.01, offset_err=0.01, noise_rms=0.02),
     "temps": HOT},
    {"amplifier": "current_loop", "inductance": L, "loop": LoopOptions(U_max=20.0),
     "n_sub": 2},
    {"amplifier": "ideal", "inductance": L, "M_adj": M1, "M_out": M2, "amp_err": 0.005,
     "seed": 2, "temps": HOT},
    {"amplifier": "ideal", "temps": ThermalOptions(T_magnet0=283.15)},
])
def test_plant_runs_with_options_equal_python(lib, opts):
    cur = np.vstack([hover_currents(0.8e-3, 1200, 0.01), np.zeros((1300, 12))])
    c, py = run_both(lib, cur, **opts)
    assert_close(c, py)
    assert py[-1, 42] == 1 and py[-1, 44] >= 1               # took off and landed
    if opts.get("temps", DEFAULT_T).enabled:
        assert py[-1, 46] - py[0, 46] > 0.1                  # A2 heated up


def test_plant_default_options_equal_the_paper_run(lib):
    """t_plant_run_options with the defaults gives t_plant_run's numbers bit for bit."""
    cur = np.vstack([hover_currents(0.8e-3, 500, 0.01), np.zeros((500, 12))])
    c, _ = run_both(lib, cur, amp_err=0.005, seed=1)
    n = len(cur)
    ref = np.zeros((n, 45))
    free_c = (ctypes.c_int * 6)(0, 0, 1, 0, 0, 0)
    assert lib.t_plant_run(ptr(pvec()), free_c, ctypes.c_double(0.0), ptr(np.zeros(6)),
                           ptr(arr([0.0, 0.005, 0, 1, 1])), b"uniform", ptr(arr(cur)), n,
                           ctypes.c_double(1e-5), ptr(ref), msgbuf()) == 0
    assert np.array_equal(c[:, :45], ref)
    assert np.all(c[:, 45:] == thermal.T_REF)


def test_plant_refuses_bad_options_like_python(lib):
    cases = [{"amplifier": "pwm"}, {"amplifier": "current_loop", "inductance": 0.0},
             {"temps": ThermalOptions(C_th=0.0)}, {"temps": ThermalOptions(beta_Kf=np.nan)},
             {"amplifier": "current_loop", "inductance": L, "M_adj": 2e-3}]
    for opts in cases:
        vec, kw = options(**opts)
        m = msgbuf()
        free_c = (ctypes.c_int * 6)(0, 0, 1, 0, 0, 0)
        assert lib.t_plant_run_options(ptr(pvec()), free_c, ctypes.c_double(0.0),
                                       ptr(np.zeros(6)), ptr(vec), b"uniform",
                                       kw["amplifier"].encode(), ptr(np.zeros(12)), 1,
                                       ctypes.c_double(1e-5), ptr(np.zeros(57)), m) != 0
        with pytest.raises(ValueError) as e:
            Plant(PAPER, Body.from_params(PAPER), np.zeros(6), **kw)
        assert m.value.decode() == str(e.value)


# (the plant FMU of both flavours with these options: tests/test_fmus.py, PLANT_OPTIONS)
