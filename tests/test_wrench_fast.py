"""The wrench's fast paths (maglev.wrench.WrenchModel, models/native/src/wrench.c) against the
closed form as it stood (wrench_matrix_reference), and C against Python.

The fast paths reorder the closed form's sums (by decay group), take Gamma's z dependence
from the plane's z moments (x, y held) or exp(-kappa z) from a series (x, y free) near a
reference height, the phases from per-axis tables and keep the basis over rotations below
its bound (the sequences below cross the moments' reach, and leave it): each is held to
1e-12 of the magnitude its sum rounds against (tolerances.wave_scale: the sum of |terms|),
the issue's requirement, and the two error sources of their own (tables, series) to their
stated bounds. C and Python do the same operations in the same order: equal bit for bit
(calls and whole plant runs).
"""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from helpers import arr, msgbuf, plant_rows, ptr, pvec
from tolerances import EPS, wave_scale

from maglev import wrench
from maglev.dynamics import Body
from maglev.field import plane_waves
from maglev.fixedla import mat_vec
from maglev.params import PAPER
from maglev.plant import Plant

REL = 1e-12     # issue 22: the fast paths within 1e-12 of the closed form (relative)
OPTIONS = [dict(field_model="halbach"), dict(field_model="halbach", halbach_order=9,
                                             coil_model="turns"), dict()]


@pytest.fixture(scope="module")
def lib(physics_lib):
    physics_lib.t_wrench_fast.restype = None
    return physics_lib


def test_axis_table_within_its_bound():
    """t[a] = e^{i a k x}: libm at a = 0 mod 8, else at most 7 products of libm values
    (each within 1 ulp; a complex product adds <= 2 ulp per part): <= 32 ulp, plus the
    arguments' roundings ((8q k) x, k x for the factors, (a k) x for the closed form's own,
    each <= |a k x| ulp / 2 and one of a k): <= 2 |a k x| ulp, the order of the closed form's
    own phase error (|a k x| ulp / 2 of (a k) x alone)."""
    rng = np.random.default_rng(1)
    k = PAPER.k
    for x in [*rng.uniform(-0.5, 0.5, 40), 0.0, 1e-9]:
        re, im = wrench.axis_table(k, float(x), 33)
        for a in range(33):
            ex = complex(math.cos((a * k) * x), math.sin((a * k) * x))
            err = abs(complex(re[a], im[a]) - ex)
            assert err <= (32 + 2 * abs(a * k * x)) * EPS, (x, a, err / EPS)
        assert re[0] == 1.0 and im[0] == 0.0 and re[8] == math.cos((8 * k) * x)


def test_decay_series_within_its_bound():
    """exp(-kappa (z_ref + d)) = exp(-kappa z_ref) * series(-kappa d): the degree's remainder
    <= 2^-55 (t <= 1/8), Horner's N roundings, the product: <= (2 N + 8) ulp."""
    params = PAPER.with_(field_model="halbach")
    m = wrench.WrenchModel(params)
    m._decay_ref(1e-3, False)
    kappa = wrench._waves_of(params).kappa
    kmax = float(kappa.max())
    for t in (1e-12, 1e-6, 1e-3, 0.05, 0.125):
        for sign in (1, -1):
            z = 1e-3 + sign * t / kmax
            ez = m._decays(z)
            exact = np.array([math.exp(-kap * z) for kap in kappa.tolist()])
            n = wrench.series_degree(t)
            assert np.all(np.abs(ez - exact) <= (2 * n + 8) * EPS * exact), (t, n)
    far = 1e-3 + 0.2 / kmax                           # beyond the series: libm itself
    assert np.array_equal(m._decays(far), [math.exp(-kap * far) for kap in kappa.tolist()])


def sequence(rng, params, xy_held):
    """A plant-like sequence of (op, pose): currents, stages near it, outputs, a far height,
    (x, y free) other x, y; 3: a new attitude (rotations free)."""
    q0 = np.array([*rng.uniform(-0.03, 0.03, 2), rng.uniform(2e-4, 2e-3), 0.0, 0.0, 0.0])
    ops = []
    for _ in range(3):
        ops.append((0, q0.copy()))
        for dz in (0.0, 3e-9, -2e-7, 1e-6):
            q = q0.copy()
            q[2] += dz
            if not xy_held:
                q[:2] += rng.uniform(-1e-6, 1e-6, 2)
            ops.append((1, q))
        q = q0.copy()
        q[2] += 1e-6
        ops.append((2, q))
        q0 = q.copy()
    far = q0.copy()
    far[2] += 2e-4                                     # out of the series' reach
    ops += [(1, far), (2, far)]
    if not xy_held:
        other = q0.copy()
        other[:2] += (0.011, -0.007)
        ops += [(1, other), (2, other)]
    return ops


def run_python(params, xy_held, i, ops):
    m = wrench.WrenchModel(params)
    m.xy_held = xy_held
    out = np.zeros((len(ops), 72))
    for s, (op, q) in enumerate(ops):
        if op == 0:
            m.currents(q, i)
        elif op == 1:
            out[s, :6] = m.held(q[:3])
        elif op == 2:
            out[s] = m.matrix(q).ravel()
        else:
            before = m._attitude
            m.basis(q[3:6])
            out[s, 0] = float(before != m._attitude)
    return out


def run_c(lib, params, xy_held, i, ops):
    out = np.zeros((len(ops), 72))
    op = (ctypes.c_int * len(ops))(*[o for o, _ in ops])
    q = arr([x for _, p in ops for x in p])
    lib.t_wrench_fast(ptr(pvec(params)), int(xy_held), ptr(arr(i)), op, ptr(q), len(ops),
                      ptr(out))
    return out


@pytest.mark.parametrize("xy_held", [True, False])
@pytest.mark.parametrize("options", OPTIONS[:2])
def test_fast_paths_equal_c_and_the_closed_form(lib, options, xy_held):
    params = PAPER.with_(**options)
    rng = np.random.default_rng(5)
    i = rng.normal(0, 3, 12)
    ops = sequence(rng, params, xy_held)
    py = run_python(params, xy_held, i, ops)
    assert np.array_equal(run_c(lib, params, xy_held, i, ops), py)   # same operations
    worst = 0.0
    for s, (op, q) in enumerate(ops):
        if op not in (1, 2):
            continue
        ref = wrench.wrench_matrix_reference(q, params)
        if op == 1:
            got, ref, scale = py[s, :6], mat_vec(ref, i), wave_scale(q, params, i)
        else:
            got, ref, scale = py[s], ref.ravel(), wave_scale(q, params)
        err = float(np.abs(got - ref).max()) / scale
        worst = max(worst, err)
        assert err <= REL, (s, op, err)
    assert worst > 0.0          # the paths do differ from the closed form (reordered sums)


def test_basis_kept_only_within_its_bound(lib):
    """A rotation below BASIS_KEEP / (3 (|w| |s| + 2)) keeps the basis (within 1e-12 of the
    closed form at the new attitude), a larger one rebuilds it; C decides the same."""
    for options in OPTIONS:
        params = PAPER.with_(**options)
        reach = wrench._waves_of(params).reach
        tiny = wrench.BASIS_KEEP / (3 * reach) / 4
        q = np.array([0.004, -0.002, 1e-3, 0.0, 0.0, 0.0])
        ops = [(3, q)]
        for att in ((tiny, 0.0, 0.0), (0.0, tiny, -tiny), (1e3 * tiny, 0.0, 0.0)):
            q = q.copy()
            q[3:] = att
            ops += [(3, q), (2, q)]
        py = run_python(params, True, np.zeros(12), ops)
        assert np.array_equal(run_c(lib, params, True, np.zeros(12), ops), py)
        assert py[:, 0][[0, 1, 3, 5]].tolist() == [1.0, 0.0, 0.0, 1.0], options
        for s in (2, 4, 6):
            _, q = ops[s]
            ref = wrench.wrench_matrix_reference(q, params).ravel()
            assert float(np.abs(py[s] - ref).max()) <= REL * wave_scale(q, params)


def plant_run_both(lib, params, free, cur, q0=(0.0,) * 6):
    n, h = len(cur), 1e-5
    out = np.zeros((n, 45))
    m = msgbuf()
    free_c = (ctypes.c_int * 6)(*map(int, free))
    assert lib.t_plant_run(ptr(pvec(params)), free_c, ctypes.c_double(0.0), ptr(arr(q0)),
                           ptr(arr([0.0, 0.005, 1, 3, 1])), b"uniform", ptr(arr(cur)), n,
                           ctypes.c_double(h), ptr(out), m) == 0, m.value
    pl = Plant(params, Body.from_params(params, free=free), arr(q0), amp_err=0.005,
               amp_per_coil=True, seed=3)
    py = plant_rows(pl, cur[:n], h)
    return out, py


ROT = (False, False, True, True, True, True)


@pytest.mark.parametrize("options,free,q0", [
    (dict(field_model="halbach", halbach_order=9), (True, False, True, False, False, False),
     (0.001, 0.0, 0.0, 0.0, 0.0, 0.0)),
    (dict(field_model="halbach", halbach_order=5), ROT, (0.001, 0.0, 0.0, 0.0, 0.0, 0.0)),
    (dict(), ROT, (0.001, 0.0, 0.0, 0.0, 0.0, 0.0)),
    (dict(field_model="halbach", halbach_order=5), ROT, (0.0, 0.0, 0.0, 1e-3, -1e-3, 0.0)),
    (dict(coil_model="turns"), (False, False, True, True, True, False),
     (0.0, 0.0, 0.0, 1e-3, 5e-4, 0.0))])
def test_plant_runs_equal_python(lib, options, free, q0):
    """Whole runs through the fast paths (x free: the tables; rotations free with one
    amplifier error per coil: the tilting basis, from level or from an initial roll and
    pitch of 1 mrad, which the mover really turns away from): C equals Python bit for
    bit."""
    from maglev.commutation import coil_currents

    params = PAPER.with_(**options)
    base = coil_currents(PAPER.m * PAPER.g, 0.8e-3, 0.0, 0.0, PAPER.tau, PAPER.K_f0,
                         PAPER.K2, PAPER.K3)
    cur = np.vstack([np.tile(base * 1.02, (300, 1)), np.zeros((300, 12))])
    c, py = plant_run_both(lib, params, free, cur, q0)
    assert py[:, 2].max() > 1e-6                          # it rose
    if free[3]:                                           # and turned
        assert np.abs(py[:, 3:6] - q0[3:6]).max() > 1e-5
    k, j = np.unravel_index(np.abs(c - py).argmax(), c.shape)
    assert np.array_equal(c, py), f"step {k}, column {j}: {c[k, j]!r} vs {py[k, j]!r}"


def test_first_two_waves_are_the_first_harmonic():
    """The decay groups: the first harmonic's two waves share one (kappa = k)."""
    wv = wrench._waves_of(PAPER)
    assert wv.kappa.tolist() == [PAPER.k] and wv.group.tolist() == [0, 0]
    w, _ = plane_waves(PAPER.with_(field_model="halbach"))
    assert len(wrench._waves_of(PAPER.with_(field_model="halbach")).kappa) == \
        len(set((-w[:, 2].real).tolist()))


# --- the tilting basis (rotations free, x, y held) -------------------------------------------
TILTED = [(dict(field_model="halbach"), (True, True, False)),
          (dict(field_model="halbach", halbach_order=9, coil_model="turns"), (True, True, True)),
          (dict(), (True, True, True)), (dict(coil_model="turns"), (False, True, False))]


def tilted_sequence(rng, free):
    """Poses around a tilted attitude (x, y held): deviations of the free angles growing
    from 0 to beyond the series' reach at order 32 (a re-centre), z within and beyond the
    moments' reach, and back near the first reference."""
    base = np.array([0.004, -0.002, 1e-3, 1.2e-3, -7e-4, 0.3])
    direction = rng.uniform(-1, 1, 3)
    poses = []
    for dev in (0.0, 1e-9, 1e-7, 2e-6, 1e-5, 3e-5, 1e-4, 4e-4, 1e-6):
        for dz in (0.0, -3e-7, 2e-5):
            q = base.copy()
            q[2] += dz
            for v in range(3):
                if free[v]:
                    q[3 + v] += dev * direction[v]
            poses.append(q)
    return poses


def tilt_python(params, free, poses):
    m = wrench.WrenchModel(params)
    m.xy_held, m.free_angles = True, free
    out, info = np.zeros((len(poses), 72)), np.zeros((len(poses), 2), int)
    for s, q in enumerate(poses):
        out[s] = m.matrix(q).ravel()
        info[s] = m.tilt_degree, m.tilt_builds
    return out, info


def tilt_c(lib, params, free, poses):
    out, info = np.zeros((len(poses), 72)), (ctypes.c_int * (2 * len(poses)))()
    lib.t_wrench_tilt(ptr(pvec(params)), (ctypes.c_int * 3)(*map(int, free)),
                      ptr(arr([x for q in poses for x in q])), len(poses), ptr(out), info)
    return out, np.array(info[:]).reshape(-1, 2)


@pytest.mark.parametrize("options,free", TILTED)
def test_tilted_basis_equal_c_and_the_closed_form(lib, options, free):
    """Gamma of a tilted mover from the tilting basis: C equals Python bit for bit (same
    operations, same degrees and re-centres), within 1e-12 of the closed form relative to
    the sum of |terms|; the degree grows with the deviation and the reference moves once
    the series' remainder would exceed its bound."""
    lib.t_wrench_tilt.restype = None
    params = PAPER.with_(**options)
    poses = tilted_sequence(np.random.default_rng(7), free)
    py, info = tilt_python(params, free, poses)
    c, c_info = tilt_c(lib, params, free, poses)
    assert np.array_equal(c_info, info)
    k, j = np.unravel_index(np.abs(c - py).argmax(), c.shape)
    assert np.array_equal(c, py), f"pose {k}, entry {j}: {c[k, j]!r} vs {py[k, j]!r}"
    for s, q in enumerate(poses):
        ref = wrench.wrench_matrix_reference(q, params).ravel()
        err = float(np.abs(py[s] - ref).max()) / wave_scale(q, params)
        assert err <= REL, (s, info[s], err)
    degrees = info[:, 0]
    assert degrees[0] == 0 and degrees.max() >= 4, degrees
    if options.get("field_model") is None:         # the held currents' contraction
        m = wrench.WrenchModel(params)
        m.xy_held, m.free_angles = True, free
        assert m.tilt_held()
        i = np.random.default_rng(3).normal(0, 3, 12)
        for q in poses:
            ref = mat_vec(wrench.wrench_matrix_reference(q, params), i)
            err = float(np.abs(m.tilt_wrench(q, i) - ref).max()) / wave_scale(q, params, i)
            assert err <= REL, err
    assert info[-1, 1] >= 2 if options.get("field_model") else info[-1, 1] >= 1, info
