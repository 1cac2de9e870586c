"""Nested rectangular turns (coil_model = "turns") against brute-force integration and against
the bar model, and the pose invariances of the coil wrench."""

import math

import numpy as np
import pytest
from tolerances import EPS, assert_close_rel, sum_ulps, wave_scale

from maglev.commutation import coil_currents
from maglev.field import field
from maglev.geometry import COIL_NAMES, mover_turns, unit_centres
from maglev.params import PAPER
from maglev.wrench import (
    _wrench_basis_general,
    phase,
    rotation,
    wrench_and_emf,
    wrench_basis,
    wrench_matrix,
)

P = PAPER
TURNS = P.with_(coil_model="turns")
RNG = np.random.default_rng(20171301)


def _random_pose(rng=RNG):
    return np.concatenate([rng.uniform([-0.1, -0.1, 0.0], [0.1, 0.1, 0.003]),
                           rng.uniform(-0.05, 0.05, 3)])


def _gl(n, a, b):
    t, w = np.polynomial.legendre.leggauss(n)
    return (a + b) / 2 + (b - a) / 2 * t, (b - a) / 2 * w


def _pieces(hx, hy, c):
    """The bundle annulus of a coil (half sides hx, hy of the mean turn, width c) as smooth
    pieces with one current direction each, in the coil's own plan coordinates:
    (points (N, 2), weights (N,), direction (N, 2)). The current at a point is that of the
    turn through it, found from the point alone: the offset xi = max(|x| - hx, |y| - hy)
    picks the edge (a vertical edge carries +y at x > 0, a horizontal one -x at y > 0: CCW);
    the mitre diagonals of the corners split each corner square into two triangles."""
    pts, wts, dirs = [], [], []

    def add(P_, W_, d):
        pts.append(P_)
        wts.append(W_)
        dirs.append(np.broadcast_to(d, P_.shape))

    lo_x, hi_x, lo_y, hi_y = hx - c / 2, hx + c / 2, hy - c / 2, hy + c / 2
    for sgn in (1, -1):
        # straight parts of the vertical edges (x = +-hx) and of the horizontal ones
        u, wu = _gl(16, lo_x, hi_x)
        v, wv = _gl(48, -lo_y, lo_y)
        X, Y = np.meshgrid(sgn * u, v, indexing="ij")
        add(np.stack([X.ravel(), Y.ravel()], -1), np.outer(wu, wv).ravel(), (0.0, sgn))
        u, wu = _gl(48, -lo_x, lo_x)
        v, wv = _gl(16, lo_y, hi_y)
        X, Y = np.meshgrid(u, sgn * v, indexing="ij")
        add(np.stack([X.ravel(), Y.ravel()], -1), np.outer(wu, wv).ravel(), (-sgn, 0.0))
    # corners: local p = |x| - lo_x, q = |y| - lo_y in [0, c]; p > q: vertical edge
    t, wt = _gl(16, 0.0, 1.0)
    T1, T2 = np.meshgrid(t, t, indexing="ij")
    W = np.outer(wt, wt) * T1 * c * c                     # Duffy: p = c t1, q = c t1 t2
    for sx in (1, -1):
        for sy in (1, -1):
            for vertical in (True, False):
                a, b = c * T1, c * T1 * T2                # a the larger of p, q
                p, q = (a, b) if vertical else (b, a)
                X, Y = sx * (lo_x + p), sy * (lo_y + q)
                d = (0.0, sx) if vertical else (-sy, 0.0)
                add(np.stack([X.ravel(), Y.ravel()], -1), W.ravel(), d)
    return np.concatenate(pts), np.concatenate(wts), np.concatenate(dirs)


def _brute_force_turns(q, params, nz=8):
    """Gauss-Legendre of J x B and r x (J x B) over each coil's annulus and thickness, with
    the field evaluated directly (maglev.field) at every node."""
    R = rotation(*q[3:6])
    p = np.asarray(q[:3])
    tau, L, c, s, h = (params.tau, params.L_side, params.c_bundle, params.side_spacing,
                       params.h_coil)
    zs, wz = _gl(nz, 0.0, h)
    scale = params.n_turns / (c * h)
    out = np.zeros((6, 12))
    j = 0
    for unit, (ux, uy) in unit_centres(params).items():
        along_y = unit in "AC"
        hx, hy = (s / 2, L / 2) if along_y else (L / 2, s / 2)
        P2, W2, D2 = _pieces(hx, hy, c)
        for k in (1, 2, 3):
            off = (k - 2) * 4 * tau / 3
            cx, cy = (ux + off, uy) if along_y else (ux, uy + off)
            s3 = np.concatenate([np.repeat(P2 + (cx, cy), nz, 0),
                                 np.tile(zs, len(P2))[:, None]], 1)
            w3 = np.repeat(W2, nz) * np.tile(wz, len(P2))
            d3 = np.concatenate([np.repeat(D2, nz, 0), np.zeros((len(s3), 1))], 1)
            r = s3 @ R.T
            B = field(*(p + r).T, params)
            f = np.cross(scale * (d3 @ R.T), B)
            out[:3, j] = (w3[:, None] * f).sum(0)
            out[3:, j] = (w3[:, None] * np.cross(r, f)).sum(0)
            j += 1
    return out


@pytest.mark.parametrize("field_model", ["first_harmonic", "halbach"])
def test_turns_against_brute_force_integration(field_model):
    # halbach_order 5: the brute force's nodes resolve these modes; the wrench is linear in
    # the modes and test_turn_quadrature_converged covers the rest of the table
    params = TURNS.with_(field_model=field_model, halbach_order=5)
    rng = np.random.default_rng(7)
    for tilted in (False, True):
        q = _random_pose(rng)
        if not tilted:
            q[3:5] = 0.0
        exact = wrench_matrix(q, params)
        brute = _brute_force_turns(q, params)
        # observed: 1e-14 (first harmonic), 3e-12 (halbach_order 5; 1e-14 with 12 nodes
        # through the thickness): the brute force's own error; 1e-10 leaves a margin
        assert np.abs(exact - brute).max() / np.abs(exact).max() < 1e-10


def test_brute_force_resolves_its_integral():
    q = np.array([0.013, -0.021, 0.4e-3, 0.01, -0.02, 0.3])
    fine = _brute_force_turns(q, TURNS, nz=12)
    assert np.abs(fine - _brute_force_turns(q, TURNS)).max() / np.abs(fine).max() < 1e-10


@pytest.mark.parametrize("field_model", ["first_harmonic", "halbach"])
def test_turn_quadrature_converged(field_model):
    """32 Gauss-Legendre nodes across the bundle (TURN_NODES) against 64, at the full Halbach
    table and poses where every coil is above the stator (24 nodes: 1e-10, 16: 4e-6)."""
    params = TURNS.with_(field_model=field_model)
    assert mover_turns(params).per_coil == 4 * 32
    for att, p in (((0, 0, 0.7), (0.003, 0.004, 0.0)), ((0.005, -0.005, 0.3), (0, 0.01, 1e-3))):
        R = rotation(*att)
        ph = phase(p, params)
        G32 = np.tensordot(ph, wrench_basis(R, params), axes=1).real
        G64 = np.tensordot(ph, _wrench_basis_general(R, params, 64), axes=1).real
        # per wave the integrand across the bundle is an entire function: Gauss-Legendre
        # converges faster than any power; what is left is the rounding of 32- and 64-node
        # sums: sum_ulps(64) of the wave sums' |terms| (4 seen)
        assert_close_rel(G32, G64, sum_ulps(64), wave_scale([*p, *att], params), "32 vs 64")


def test_turns_equal_bars_for_a_thin_bundle():
    # both become the same filament loops as the bundle width goes to 0 (the corner and
    # end-turn differences are O(c / L))
    thin = dict(c_bundle=1e-3 * P.tau)
    for _ in range(5):
        q = _random_pose()
        a = wrench_matrix(q, P.with_(**thin))
        b = wrench_matrix(q, TURNS.with_(**thin))
        assert np.abs(a - b).max() / np.abs(a).max() < 2e-3


def test_turns_differ_from_bars_as_measured():
    """The issue measured 3-4 % per coil in F and e, and a residual pitch torque of
    0.026-0.036 N.m with the paper's currents. Here: the end turns add a constant 3.4 % of
    K(z) to each coil's F_z (their By force; the bar model's end bars have none), the
    three-phase currents cancel it in the unit's F_z, and it leaves a torque (pitch or yaw)
    that follows the position, 0.039 N.m at its largest (x = tau/2), 0 at x = 0."""
    F = P.m * P.g
    worst, torque = 0.0, []
    grid = [(x, y, z) for x in np.linspace(0, 2 * P.tau, 9) for y in (0.0, P.tau / 2)
            for z in (0.0, 1e-3, 3e-3)]
    for x, y, z in grid + RNG.uniform([-0.05, -0.05, 0.0], [0.05, 0.05, 3e-3], (20, 3)).tolist():
        q = [x, y, z, 0, 0, 0]
        a, b = wrench_matrix(q, P), wrench_matrix(q, TURNS)
        worst = max(worst, np.abs(b - a)[:3].max() / abs(P.K_f(z)))
        i = coil_currents(F, z, x, y, P.tau, P.K_f0, P.K2, P.K3)
        W = b @ i
        # the three phases cancel to rounding: 12-term sums, of their |terms|
        terms = np.abs(b) @ np.abs(i)
        assert_close_rel(W[:3], [0.0, 0.0, F], sum_ulps(12), terms[:3], "unit force")
        torque.append((np.abs(W[3:]).max(), np.abs(W[3:]).max() / (EPS * terms[3:].max())))
    assert 0.034 < worst < 0.035        # per coil, relative to K(z); the same in e = Gamma^T v
    # largest 0.039 N.m; at x = 0 it vanishes to rounding (ulps of its terms)
    assert 0.039 < max(torque)[0] < 0.040 and min(t for _, t in torque) <= sum_ulps(12)


def test_turn_force_constant_at_zero_gap():
    # coil A2 centred: the sides give K_f0 as for bars (first order in xi cancels between
    # the two sides), the end turns add their By force
    G = wrench_matrix([0, 0, 0, 0, 0, 0], TURNS)
    Kz = G[2, COIL_NAMES.index("A2")]
    assert -4.69 * 1.05 < Kz < -4.69 * 1.02


@pytest.mark.parametrize("field_model", ["first_harmonic", "halbach"])
def test_pose_invariances(field_model):
    params = TURNS.with_(field_model=field_model, halbach_order=9)
    tau = P.tau
    for _ in range(3):
        q = _random_pose()
        G = wrench_matrix(q, params)
        # the shifted x rounds to an ulp of |x| + 4 tau (k times that: ~12 ulp of the
        # fundamental's phase), then the same wave sum: 64 ulp of its |terms| (7 seen)
        scale = wave_scale(q, params)
        # the array is periodic with 2 tau along x and y ...
        for dx, dy in ((2 * tau, 0), (0, 2 * tau), (-2 * tau, 4 * tau)):
            Gs = wrench_matrix(q + [dx, dy, 0, 0, 0, 0], params)
            # the torque is about the mover origin, which moved with it: equal
            assert_close_rel(Gs, G, 64, scale, "period")
        # ... and its field changes sign under a shift by (tau, tau)
        Gn = wrench_matrix(q + [tau, tau, 0, 0, 0, 0], params)
        assert_close_rel(Gn, -G, 64, scale, "N <-> S")


def test_turns_energy_balance():
    for _ in range(20):
        q = _random_pose()
        i = RNG.normal(0, 3, 12)
        twist = RNG.normal(0, 0.1, 6)
        W, e = wrench_and_emf(q, twist, i, TURNS)
        # e.i = twist.Gamma.i = twist.W in two orders of 72 products
        assert_close_rel(e @ i, twist @ W, sum_ulps(72),
                         np.abs(twist[:, None] * wrench_matrix(q, TURNS) * i).sum(), "power")


def test_bad_options_raise():
    with pytest.raises(ValueError, match="parameter coil_model = 'wire' must be one of bars, "
                                         "turns"):
        P.with_(coil_model="wire")
    with pytest.raises(ValueError, match="parameter field_model = 'x' must be one of "
                                         "first_harmonic, halbach"):
        P.with_(field_model="x")
    with pytest.raises(ValueError, match=r"parameter halbach_order = 0 must be an integer in "
                                         r"\[1, 32\]"):
        P.with_(halbach_order=0)
    assert math.isfinite(P.with_(coil_model="turns").B0)
