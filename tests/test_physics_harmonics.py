"""The harmonic field of the 2D Halbach array (field_model = "halbach") against magpylib, its
own invariants, and the closed-form coil wrench in it against brute-force integration."""

import importlib.util
import math
import re
from pathlib import Path

import numpy as np
import pytest
from tolerances import assert_close_rel, sum_ulps, wave_scale

from maglev import halbach_modes
from maglev.field import field, plane_waves
from maglev.geometry import COIL_NAMES, mover_bars
from maglev.params import HALBACH_ORDER_MAX, PAPER
from maglev.wrench import rotation, wrench_and_emf, wrench_matrix

ROOT = Path(__file__).resolve().parent.parent
H = PAPER.with_(field_model="halbach")
TAU, K = PAPER.tau, PAPER.k
RNG = np.random.default_rng(20171303)


def _fit_tool():
    spec = importlib.util.spec_from_file_location("fit_halbach", ROOT / "tools" / "fit_halbach.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_table_is_the_c_table():
    assert halbach_modes.ORDER == HALBACH_ORDER_MAX == H.halbach_order
    assert halbach_modes.MODES[0] == (0, 1, 1.0)
    assert all((m + n) % 2 == 1 and m < n for m, n, _ in halbach_modes.MODES)
    text = (ROOT / "models" / "native" / "src" / "halbach_modes.h").read_text()
    rows = re.findall(r"\{(\d+), (\d+), ([-+0-9.e]+)\},", text)
    assert [(int(m), int(n), float(a)) for m, n, a in rows] == list(halbach_modes.MODES)
    assert f"#define HALBACH_ORDER {halbach_modes.ORDER}\n" in text


def test_fundamental_is_the_first_harmonic():
    pts = RNG.uniform([-0.05, -0.05, 0.0], [0.05, 0.05, 0.003], (50, 3)).T
    one = field(*pts, H.with_(halbach_order=1))
    # one pair of plane waves against the closed form: a few roundings each (1 ulp seen)
    assert_close_rel(one, field(*pts, PAPER), 8, what="order 1 vs first harmonic")
    w1, b1 = plane_waves(PAPER)
    w, b = plane_waves(H)
    assert np.array_equal(w[:2], w1) and np.array_equal(b[:2], b1)
    assert len(w) == 800


def test_field_divergence_and_curl_free():
    d = 1e-8
    for x, y, z in RNG.uniform([-0.03, -0.03, 0.1e-3], [0.03, 0.03, 3e-3], (30, 3)):
        J = np.empty((3, 3))   # J[i, j] = dB_i / dx_j, central differences
        for j in range(3):
            e = np.zeros(3)
            e[j] = d
            J[:, j] = (field(*(np.array([x, y, z]) + e), H)
                       - field(*(np.array([x, y, z]) - e), H)) / (2 * d)
        # derivatives reach B0 k_mn ~ B0 k sqrt(2) 32 at the highest modes; the differences'
        # rounding is ~1e-16 B / d ~ 1e-8 B0 k: 1e-5 B0 k leaves a wide margin
        scale = PAPER.B0 * K
        assert abs(np.trace(J)) < 1e-5 * scale
        curl = np.array([J[2, 1] - J[1, 2], J[0, 2] - J[2, 0], J[1, 0] - J[0, 1]])
        assert np.abs(curl).max() < 1e-5 * scale


def test_field_symmetries():
    x, y, z = RNG.uniform([-0.03, -0.03, 0.0], [0.03, 0.03, 3e-3], (40, 3)).T
    B = field(x, y, z, H)
    # the moved point rounds to an ulp of |x| + 2 tau: a phase error k (|x| + 2 tau) ~ 10 ulp
    # of the fundamental (more in the weak harmonics), then the mode sum: 64 ulp of max |B|
    # (5.4 seen)
    for moved, expect, what in ((field(y, x, z, H), B[:, [1, 0, 2]], "x <-> y"),
                                (field(-x, y, z, H), B * [-1, 1, 1], "mirror"),
                                (field(x + 2 * TAU, y, z, H), B, "period"),
                                (field(x + TAU, y + TAU, z, H), -B, "N <-> S")):
        assert_close_rel(moved, expect, 64, np.abs(B).max(), what)


def test_field_agrees_with_magpylib():
    """A handful of points, the fit's worst place among them: within 1 % of the peak |B| at
    the point's height (|B| itself vanishes at (tau, 0) for every z, so a pointwise relative
    error means nothing there)."""
    tool = _fit_tool()
    array = tool.magnet_array()
    pts = np.array([[17.68e-3, 7.25e-3, 0.5e-3], [0.0, 0.0, 0.5e-3], [4.1e-3, -2.3e-3, 0.5e-3],
                    [0.0, 9.83e-3, 0.6e-3], [8.84e-3, 8.84e-3, 1e-3], [-3e-3, 11e-3, 1e-3],
                    [12e-3, -5e-3, 2e-3], [1e-3, 2e-3, 3e-3], [17.68e-3, 0.0, 1.5e-3]])
    ref = tool.field_xy(array, pts)
    model = field(*pts.T, H) * (halbach_modes.A01_T / H.B0)   # magpylib's fundamental
    xs = np.linspace(-TAU, TAU, 49)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    peaks = {z: np.linalg.norm(field(X, Y, z, H), axis=-1).max() * halbach_modes.A01_T / H.B0
             for z in set(pts[:, 2])}
    for p, r, m in zip(pts, ref, model, strict=True):
        assert np.linalg.norm(m - r) < 0.01 * peaks[p[2]], p
    # the fit's own figure (on points it did not see): 0.68 % at 0.5 mm
    assert halbach_modes.WORST_ERROR < 0.01


def test_oblique_mode_as_the_issue_measured():
    # the (1, 2) term relative to the fundamental at 1 mm: the issue's magpylib model gave 19 %
    r = dict(((m, n), a) for m, n, a in halbach_modes.MODES)[(1, 2)]
    at_1mm = abs(r) * math.exp(-(math.sqrt(5) - 1) * K * 1e-3)
    assert 0.19 < at_1mm < 0.21


def _brute_force(q, params, nodes):
    """Gauss-Legendre over every bar's volume of J x B and r x (J x B), direct field."""
    bars = mover_bars(params)
    R = rotation(*q[3:6])
    p = np.asarray(q[:3])
    out = np.zeros((6, 12))
    for b in range(48):
        c, hf, d = bars.centre[b], bars.half[b], bars.direction[b]
        order = np.argsort(-hf)
        n = np.empty(3, int)
        n[order] = nodes[1], nodes[0], nodes[2]
        g = [np.polynomial.legendre.leggauss(k) for k in n]
        X, Y, Z = np.meshgrid(*(c[a] + hf[a] * g[a][0] for a in range(3)), indexing="ij")
        Wt = np.einsum("i,j,k->ijk", *(hf[a] * g[a][1] for a in range(3)))
        r = np.stack([X, Y, Z], -1).reshape(-1, 3) @ R.T
        B = field(*(p + r).T, params)
        f = np.cross((bars.turns / bars.area) * (R @ d), B)
        w = Wt.ravel()[:, None]
        out[:3, b // 4] += (w * f).sum(0)
        out[3:, b // 4] += (w * np.cross(r, f)).sum(0)
    return out


@pytest.mark.parametrize("tilted", [False, True])
def test_wrench_in_harmonic_field_against_brute_force(tilted):
    # halbach_order 7 (38 waves, up to 7 periods along a 4-tau side): the nodes resolve it;
    # the closed form is the same sum for every wave (the full table: test_native_field.py,
    # test_physics_coils.py)
    params = H.with_(halbach_order=7)
    for _ in range(2):
        q = np.concatenate([RNG.uniform([-0.05, -0.05, 0.0], [0.05, 0.05, 0.003]),
                            RNG.uniform(-0.05, 0.05, 3) * tilted])
        exact = wrench_matrix(q, params)
        brute = _brute_force(q, params, (12, 64, 8))
        # the brute force's own error at these nodes: ~5e-11 of the largest entry (with
        # (16, 96, 12) nodes the two agree to 4e-15); 1e-9 leaves a margin
        assert np.abs(exact - brute).max() / np.abs(exact).max() < 1e-9


def test_force_constant_with_harmonics():
    """The fundamental keeps K(0) = K_f0; the harmonics add to it at zero gap (the coil's
    sides and end bars see the (m, 0) and oblique modes), and fall off fast with the gap."""
    G0 = wrench_matrix([0, 0, 0, 0, 0, 0], H)
    a2 = COIL_NAMES.index("A2")
    assert G0[2, a2] == pytest.approx(-4.69, rel=0.05)
    G3 = wrench_matrix([0, 0, 3e-3, 0, 0, 0], H)
    assert G3[2, a2] == pytest.approx(PAPER.K_f(3e-3), rel=0.01)


def test_pose_invariances_and_energy_balance():
    for _ in range(5):
        q = np.concatenate([RNG.uniform([-0.1, -0.1, 0.0], [0.1, 0.1, 0.003]),
                            RNG.uniform(-0.05, 0.05, 3)])
        G = wrench_matrix(q, H)
        # two 800-wave sums: sum_ulps(800) of their |terms| (37 seen)
        scale = wave_scale(q, H)
        assert_close_rel(wrench_matrix(q + [2 * TAU, 0, 0, 0, 0, 0], H), G, sum_ulps(800),
                         scale, "period")
        assert_close_rel(wrench_matrix(q + [TAU, TAU, 0, 0, 0, 0], H), -G, sum_ulps(800),
                         scale, "N <-> S")
        i = RNG.normal(0, 3, 12)
        twist = RNG.normal(0, 0.1, 6)
        W, e = wrench_and_emf(q, twist, i, H)
        # e.i = twist.Gamma.i = twist.W in two orders of 72 products
        assert_close_rel(e @ i, twist @ W, sum_ulps(72),
                         np.abs(twist[:, None] * wrench_matrix(q, H) * i).sum(), "power")
