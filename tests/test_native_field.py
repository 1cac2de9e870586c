"""The field and coil options in C (models/native/src/wrench.c, params.c) held equal to
src/maglev on random inputs.

Tolerances (tests/tolerances.py): the C mirrors each Python expression in order; numpy's
complex matmuls and its reductions over a coil's 96 turn segments or the ~800 plane waves
sum in another order than C's loops (and numpy's exp/sin/cos are its own SIMD kernels):
FIELD_ULPS of the largest entry compared.
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest
from helpers import arr, msgbuf, plant_rows, ptr, pvec
from test_native_physics import assert_close, random_params
from tolerances import assert_close_rel, sum_ulps, wave_scale

from maglev import wrench
from maglev.commutation import coil_currents
from maglev.dynamics import Body
from maglev.field import plane_waves
from maglev.params import PAPER
from maglev.plant import Plant

OPTIONS = [dict(field_model="halbach"), dict(coil_model="turns"),
           dict(field_model="halbach", coil_model="turns", halbach_order=9),
           dict(field_model="halbach", halbach_order=3)]


@pytest.fixture(scope="module")
def lib(physics_lib):
    physics_lib.t_waves.restype = ctypes.c_int
    physics_lib.t_wrench_basis_any.restype = ctypes.c_int
    return physics_lib


def cplx(out, n):
    return out[0:2 * n:2] + 1j * out[1:2 * n:2]


@pytest.mark.parametrize("order", [1, 5, 32])
def test_plane_waves_equal_python(lib, order):
    params = PAPER.with_(field_model="halbach", halbach_order=order)
    w_py, b_py = plane_waves(params)
    w, b = np.zeros(2 * 3 * 4000), np.zeros(2 * 3 * 4000)
    n = lib.t_waves(ptr(pvec(params)), ptr(w), ptr(b))
    assert n == len(w_py)
    # the same expressions on the same table: equal to the last bit
    assert np.array_equal(cplx(w, 3 * n), w_py.ravel())
    assert np.array_equal(cplx(b, 3 * n), b_py.ravel())
    # the first two waves are the first harmonic's
    w1, b1 = plane_waves(PAPER)
    assert np.array_equal(w_py[:2], w1) and np.array_equal(b_py[:2], b1)


# sums of up to ~800 plane waves or 96 segments, in another order: sum_ulps(800) = 1600 ulp
# of the largest sum of |terms| (the basis entries barely cancel: their largest |entry|; the
# wave sums of Gamma do, up to 11x: wave_scale)
FIELD_ULPS = sum_ulps(800)


@pytest.mark.parametrize("options", OPTIONS)
def test_wrench_basis_equals_python(lib, options):
    rng = np.random.default_rng(11)
    for trial in range(4):
        params = (PAPER if trial < 2 else random_params(rng)).with_(**options)
        att = arr(rng.uniform(-0.3, 0.3, 3)) if trial % 2 else arr([0.0, 0.0, 0.0])
        out = np.zeros(2 * 6 * 12 * 4000)
        n = lib.t_wrench_basis_any(ptr(pvec(params)), ptr(att), ptr(out))
        py = wrench.wrench_basis(wrench.rotation(*att), params).ravel()
        assert n * 72 == len(py)
        c = cplx(out, len(py))
        scale = np.abs(py).max()
        assert_close_rel(c.real, py.real, FIELD_ULPS, scale, f"basis {options} {trial}")
        assert_close_rel(c.imag, py.imag, FIELD_ULPS, scale, f"basis {options} {trial}")


@pytest.mark.parametrize("options", OPTIONS)
def test_wrench_matrix_and_held_wrench_equal_python(lib, options):
    rng = np.random.default_rng(12)
    params = PAPER.with_(**options)
    for _ in range(6):
        pose = arr([*rng.uniform(-0.05, 0.05, 2), rng.uniform(0, 5e-3),
                    *rng.uniform(-0.2, 0.2, 3)])
        out = np.zeros(72)
        lib.t_wrench_matrix(ptr(pvec(params)), ptr(pose), ptr(out))
        py = wrench.wrench_matrix(pose, params).ravel()
        assert_close_rel(out, py, FIELD_ULPS, wave_scale(pose, params), f"matrix {options}")
    # the plant's held-attitude path: Re sum_m exp(w_m . p) (G_m i)
    att = arr([0.0, 0.0, 0.0])
    i = arr(rng.normal(0, 3, 12))
    pos = arr(np.column_stack([rng.uniform(-0.05, 0.05, (20, 2)), rng.uniform(0, 3e-3, 20)]))
    out = np.zeros((20, 6))
    lib.t_wrench_held(ptr(pvec(params)), ptr(att), ptr(i), ptr(pos), 20, ptr(out))
    model = wrench.WrenchModel(params)
    py = np.array([model.matrix([*p, 0, 0, 0]) @ i for p in pos])
    scale = max(wave_scale([*p, 0, 0, 0], params, i) for p in pos)
    assert_close_rel(out, py, FIELD_ULPS, scale, f"held {options}")


def test_option_names_checked_like_python(lib):
    for field_model, coil_model in (("halbach", "wire"), ("fourier", "bars")):
        m = msgbuf()
        assert lib.t_set_models(ptr(pvec()), field_model.encode(), coil_model.encode(), m) != 0
        with pytest.raises(ValueError) as e:
            PAPER.with_(field_model=field_model, coil_model=coil_model)
        assert m.value.decode() == str(e.value)
    p = pvec()
    p[18] = 33                       # halbach_order
    m = msgbuf()
    assert lib.t_set_models(ptr(p), b"halbach", b"bars", m) != 0
    with pytest.raises(ValueError) as e:
        PAPER.with_(halbach_order=33)
    assert m.value.decode() == str(e.value)
    assert lib.t_set_models(ptr(pvec()), b"halbach", b"turns", msgbuf()) == 0


@pytest.mark.parametrize("options", [dict(field_model="halbach"), dict(coil_model="turns"),
                                     dict(field_model="halbach", coil_model="turns",
                                          halbach_order=12)])
def test_plant_run_with_options_equals_python(lib, options):
    """z free: rise with a hover current (jittered), then zero current: fall and touchdown."""
    params = PAPER.with_(**options)
    rng = np.random.default_rng(0)
    base = coil_currents(PAPER.m * PAPER.g, 0.8e-3, 0.0, 0.0, PAPER.tau, PAPER.K_f0,
                         PAPER.K2, PAPER.K3)
    cur = np.vstack([base * (1 + 0.01 * rng.standard_normal((800, 1))), np.zeros((1200, 12))])
    n, h, free = len(cur), 1e-5, (False, False, True, False, False, False)
    out = np.zeros((n, 45))
    m = msgbuf()
    free_c = (ctypes.c_int * 6)(*map(int, free))
    assert lib.t_plant_run(ptr(pvec(params)), free_c, ctypes.c_double(0.0), ptr(arr([0] * 6)),
                           ptr(arr([0.0, 0.005, 0, 3, 1])), b"uniform", ptr(arr(cur)), n,
                           ctypes.c_double(h), ptr(out), m) == 0, m.value
    pl = Plant(params, Body.from_params(params, free=free), arr([0] * 6), amp_err=0.005, seed=3)
    py = plant_rows(pl, cur[:n], h)
    assert py[-1, 42] == 1 and py[:, 2].max() > 2e-5     # it rose and landed again
    assert_close(out, py)


# (the plant FMU of both flavours with these options: tests/test_fmus.py, PLANT_OPTIONS)
