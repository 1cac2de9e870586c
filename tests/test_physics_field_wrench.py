"""Field, coil wrench and back-EMF against closed forms and brute-force integration."""

import math

import numpy as np
import pytest
from tolerances import assert_close_rel, sum_ulps

from maglev.commutation import coil_currents
from maglev.field import field
from maglev.geometry import COIL_NAMES, mover_bars
from maglev.params import PAPER, MotorParams
from maglev.wrench import WrenchModel, rotation, wrench_and_emf, wrench_matrix

P = PAPER
K = P.k
RNG = np.random.default_rng(20170901)


def test_field_divergence_and_curl_free():
    pts = RNG.uniform([-0.05, -0.05, 0.0], [0.05, 0.05, 0.01], (50, 3))
    d = 1e-7
    for x, y, z in pts:
        J = np.empty((3, 3))   # J[i, j] = dB_i / dx_j, central differences
        for j in range(3):
            e = np.zeros(3)
            e[j] = d
            J[:, j] = (field(*(np.array([x, y, z]) + e), P)
                       - field(*(np.array([x, y, z]) - e), P)) / (2 * d)
        scale = P.B0 * K            # size of a derivative
        assert abs(np.trace(J)) < 1e-6 * scale
        curl = np.array([J[2, 1] - J[1, 2], J[0, 2] - J[2, 0], J[1, 0] - J[0, 1]])
        assert np.abs(curl).max() < 1e-6 * scale


def test_field_decays_exponentially():
    x, y = RNG.uniform(-0.05, 0.05, (2, 20))
    for dz in (1e-3, 5e-3):
        ratio = field(x, y, dz, P) / field(x, y, 0.0, P)
        # the same factors but e^{-k z}: two roundings per component, 1.2 ulp seen
        assert_close_rel(ratio, np.full_like(ratio, math.exp(-K * dz)), 4, math.exp(-K * dz),
                         "e^{-k dz}")


def test_field_form():
    B = field(0.0, 0.0, 0.0, P)
    np.testing.assert_array_equal(B, [0, 0, 2 * P.B0])   # exact: sin 0 = 0, cos 0 = e^0 = 1


def test_force_constant_at_zero_gap():
    # coil A2 centred at x = 0: F_z per ampere = K(0) cos(0) = K_f0
    G = wrench_matrix([0, 0, 0, 0, 0, 0], P)
    # K_f0 -> B0 -> the basis and back: ~30 roundings of K_f0's magnitude
    assert_close_rel(G[2, COIL_NAMES.index("A2")], -4.69, 32, what="K(0)")
    # and falls as e^{-kz} (K_f of Eq 4 with the corrected exponent)
    G1 = wrench_matrix([0, 0, 1e-3, 0, 0, 0], P)
    assert_close_rel(G1[2, 1], P.K_f(1e-3), 32, what="K(1 mm)")


def test_coil_force_law():
    # docs/physics.md: F_z = K(g) i cos(k x_c), F_x = K(g) i sin(k x_c) for an A/C coil
    for x, z in RNG.uniform([-0.05, 0], [0.05, 0.003], (20, 2)):
        G = wrench_matrix([x, 0.01, z, 0, 0, 0], P)
        for j, off in enumerate((-4 * P.tau / 3, 0, 4 * P.tau / 3)):
            xc = x + off
            # k xc up to ~25 rad: its rounding (an ulp of 25) is ~16 ulp of |K_f(z)|, plus the
            # basis: 64 ulp of |K_f(z)|
            assert_close_rel(G[2, j], P.K_f(z) * math.cos(K * xc), 64, abs(P.K_f(z)), "Fz/A")
            assert_close_rel(G[0, j], P.K_f(z) * math.sin(K * xc), 64, abs(P.K_f(z)), "Fx/A")


def _paper_currents(x, y, z_hat, F_z):
    return coil_currents(F_z, z_hat, x, y, P.tau, P.K_f0, P.K2, P.K3)


def pure_lift_ulps(x, y) -> float:
    """The commutation's cos(k x + phase) and Gamma's sin/cos(k x_c) round their arguments
    (up to k (|x| + |y|) + 2 pi rad) to an ulp each: that many ulp of each term, in two
    ways, plus the 12-term sums (74 ulp seen at |x|, |y| <= 0.2 m)."""
    return sum_ulps(12) + 2 * (K * (abs(x) + abs(y)) + 2 * math.pi)


def test_distribution_gives_pure_lift_at_random_positions():
    F = P.m * P.g
    for x, y, z in RNG.uniform([-0.2, -0.2, 0.0], [0.2, 0.2, 0.003], (300, 3)):
        G = wrench_matrix([x, y, z, 0, 0, 0], P)
        i = _paper_currents(x, y, z, F)
        assert_close_rel(G @ i, [0, 0, F, 0, 0, 0], pure_lift_ulps(x, y), np.abs(G) @ np.abs(i),
                         "pure lift")


def test_distribution_with_wrong_height_follows_eq8():
    F = P.m * P.g
    for x, y, z, z_hat in RNG.uniform([-0.2, -0.2, 0, 0], [0.2, 0.2, 0.003, 0.003], (50, 4)):
        G = wrench_matrix([x, y, z, 0, 0, 0], P)
        i = _paper_currents(x, y, z_hat, F)
        assert_close_rel(G @ i, [0, 0, F * math.exp(K * (z_hat - z)), 0, 0, 0],
                         pure_lift_ulps(x, y) + 4, np.abs(G) @ np.abs(i), "Eq (8)")


def test_exchanging_b_and_d_breaks_the_balance():
    # docs/physics.md: with B and D swapped the residual is a few % of F_z: the side matters
    p = P.with_(X0=-P.X0)
    F = P.m * P.g
    worst = 0.0
    for x, y in RNG.uniform(-0.1, 0.1, (50, 2)):
        W = wrench_matrix([x, y, 1e-3, 0, 0, 0], p) @ _paper_currents(x, y, 1e-3, F)
        worst = max(worst, np.abs(W[[0, 1, 3, 4, 5]]).max() / F)
    assert worst > 1e-2


def _random_pose():
    return np.concatenate([RNG.uniform([-0.1, -0.1, 0.0], [0.1, 0.1, 0.003]),
                           RNG.uniform(-0.05, 0.05, 3)])


def test_energy_balance():
    for _ in range(100):
        q = _random_pose()
        i = RNG.normal(0, 3, 12)
        twist = RNG.normal(0, 0.1, 6)
        W, e = wrench_and_emf(q, twist, i, P)
        lhs, rhs = e @ i, twist @ W
        # e.i = twist.Gamma.i = twist.W in two orders of 72 products
        assert_close_rel(lhs, rhs, sum_ulps(72),
                         np.abs(twist[:, None] * wrench_matrix(q, P) * i).sum(), "power")


def test_cached_model_equals_direct():
    model = WrenchModel(P)
    for _ in range(20):
        q = _random_pose()
        # the cached basis times the phases vs the direct product: a few roundings of each
        # of 2 waves' terms, 16 ulp of the largest entry
        assert_close_rel(model.matrix(q), wrench_matrix(q, P), 16, what="cached Gamma")


def _brute_force(q, params, nodes=(12, 48, 8)):
    """Gauss-Legendre over every bar's volume of J x B and r x (J x B), direct field."""
    bars = mover_bars(params)
    R = rotation(*q[3:6])
    p = np.asarray(q[:3])
    out = np.zeros((6, 12))
    for b in range(48):
        c, hf, d = bars.centre[b], bars.half[b], bars.direction[b]
        # the long axis gets the most nodes
        order = np.argsort(-hf)
        n = np.empty(3, int)
        n[order] = nodes[1], nodes[0], nodes[2]
        g = [np.polynomial.legendre.leggauss(k) for k in n]
        X, Y, Z = np.meshgrid(*(c[a] + hf[a] * g[a][0] for a in range(3)), indexing="ij")
        Wt = np.einsum("i,j,k->ijk", *(hf[a] * g[a][1] for a in range(3)))
        s = np.stack([X, Y, Z], -1).reshape(-1, 3)
        r = s @ R.T
        B = field(*(p + r).T, params)
        J = (bars.turns / bars.area) * (R @ d)
        f = np.cross(J, B)
        w = Wt.ravel()[:, None]
        out[:3, b // 4] += (w * f).sum(0)
        out[3:, b // 4] += (w * np.cross(r, f)).sum(0)
    return out


@pytest.mark.parametrize("tilted", [False, True])
def test_closed_form_against_brute_force_integration(tilted):
    for _ in range(3):
        q = _random_pose()
        if not tilted:
            q[3:5] = 0.0
        exact = wrench_matrix(q, P)
        brute = _brute_force(q, P)
        scale = np.abs(exact).max(axis=1, keepdims=True)   # per wrench component
        assert np.abs(exact - brute).max() / scale.min() < 1e-6


def test_closed_form_holds_for_other_geometry():
    # a coil length that is not a multiple of 2 tau: end turns then carry force
    p = MotorParams(L_side=3.3 * P.tau, c_bundle=0.3 * P.tau)
    q = _random_pose()
    exact = wrench_matrix(q, p)
    brute = _brute_force(q, p)
    assert np.abs(exact - brute).max() / np.abs(exact).max() < 1e-6


@pytest.mark.parametrize("name, value", [("m", -1.0), ("tau", 0.0), ("n_turns", 0),
                                         ("m", float("nan")), ("h_coil", -1e-3)])
def test_bad_parameters_raise(name, value):
    with pytest.raises(ValueError, match=f"parameter {name} = "):
        P.with_(**{name: value})
