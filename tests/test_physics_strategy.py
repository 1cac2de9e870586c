"""Strategy equations against the paper's numbers and independent solutions."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from tolerances import assert_close_rel

from maglev.params import PAPER, PAPER_SCENARIO
from maglev.strategy import (
    check_conditions,
    false_gap,
    max_power,
    plan,
    rise_power,
    rise_speed,
    run_time,
)

TAU, G, M = PAPER.tau, PAPER.g, PAPER.m
K = math.pi / TAU

# docs/paper.md, "Reference values": the "from the equations" column
Z_CF = {0.5e-3: 0.24815e-3, 1e-3: 0.49260e-3, 2e-3: 0.97042e-3, 3e-3: 1.43352e-3}


@pytest.mark.parametrize("z_ce, z_cf", Z_CF.items())
def test_false_gap_matches_paper_table(z_ce, z_cf):
    # the table has 5 significant figures: 1e-4 relative is within its rounding
    assert false_gap(z_ce, TAU) == pytest.approx(z_cf, rel=1e-4)


@pytest.mark.parametrize("z_ce", Z_CF)
def test_false_gap_zeroes_speed_at_desired_gap(z_ce):
    # Eq (13): the bracket of Eq (12) vanishes at z_ce for z_cf of Eq (14)
    z_cf = false_gap(z_ce, TAU)
    bracket = (1 / K) * math.exp(K * z_cf) * (1 - math.exp(-K * z_ce)) - z_ce
    # a difference of two terms of z_ce's size after exp/log of arguments < 1: 8 ulp of z_ce
    assert_close_rel(bracket, 0.0, 8, z_ce, "the bracket of Eq (12) at z_ce")


def test_run_time_paper_value():
    assert run_time(1e-3, TAU, G) == pytest.approx(0.07531, rel=1e-3)


def _ode_time_to_top(z_ce):
    """Independent t_run: integrate Eq (9) from rest at 0 until v_z = 0 (rtol 1e-13)."""
    z_cf = false_gap(z_ce, TAU)

    def f(t, y):
        return [y[1], G * (math.exp(K * (z_cf - y[0])) - 1)]

    def top(t, y):
        return y[1]
    top.direction = -1
    top.terminal = True
    sol = solve_ivp(f, [0, 1], [0.0, 0.0], events=top, rtol=1e-13, atol=1e-18,
                    method="DOP853")
    return sol.t_events[0][0], sol.y_events[0][0][0]


@pytest.mark.parametrize("z_ce", Z_CF)
def test_run_time_against_ode_solution(z_ce):
    t_ode, z_top = _ode_time_to_top(z_ce)
    assert z_top == pytest.approx(z_ce, rel=1e-9)
    assert run_time(z_ce, TAU, G) == pytest.approx(t_ode, rel=1e-6)


def test_run_time_small_gap_limit_is_half_period():
    # z_ce -> 0: harmonic oscillation about z_cf with omega^2 = g k, t_run -> pi / omega
    # (the correction is quadratic in k z_ce: 3.3e-4 at 1 mm, so 3.3e-8 at 10 um)
    t = run_time(1e-5, TAU, G)
    assert t == pytest.approx(math.pi / math.sqrt(G * K), rel=1e-6)


def test_descent_mirrors_rise():
    # Eq (17)-(19): from rest at z_ce with the z_cf current the mover reaches 0 at rest
    z_ce = 1e-3
    z_cf = false_gap(z_ce, TAU)

    def f(t, y):
        return [y[1], G * (math.exp(K * (z_cf - y[0])) - 1)]

    t_run = run_time(z_ce, TAU, G)
    sol = solve_ivp(f, [0, t_run], [z_ce, 0.0], rtol=1e-13, atol=1e-18, method="DOP853")
    # the ODE's accuracy (rtol 1e-13): 1e-9 of the 1 mm gap (1 pm); 1 nm/s, 6e-8 of the
    # rise's 16 mm/s peak speed
    assert abs(sol.y[0, -1]) < 1e-9 * z_ce
    assert abs(sol.y[1, -1]) < 1e-9


def test_rise_power_is_force_times_speed():
    z_ce = 1e-3
    z_cf = false_gap(z_ce, TAU)
    z = np.linspace(0, z_ce, 11)
    v = rise_speed(z, z_ce, TAU, G)
    # exact at both ends: the bracket is written about the nearer end (expm1(0) = 0)
    assert v[0] == 0 and v[-1] == 0
    P = rise_power(z, z_ce, TAU, M, G)
    # exact: rise_power's own expression in the same order
    np.testing.assert_array_equal(P, M * G * np.exp(K * (z_cf - z)) * v)


@pytest.mark.parametrize("z_ce, p", [(0.5e-3, 0.44), (1e-3, 0.88), (2e-3, 1.76), (3e-3, 2.64)])
def test_max_power_fig4(z_ce, p):
    # docs/paper.md: P_zmax ~ 0.44 / 0.88 / 1.76 / 2.64 W (2 figures: 1 % tolerance)
    assert max_power(z_ce, TAU, M, G) == pytest.approx(p, rel=1e-2)
    # Eq (27) as printed (corrected): m g sqrt(2 g [(tau/pi)(e^{k z_cf} - 1) - z_cf])
    z_cf = false_gap(z_ce, TAU)
    eq27 = M * G * math.sqrt(2 * G * ((math.exp(K * z_cf) - 1) / K - z_cf))
    # e^x - 1 (x = k z_cf ~ 0.06-0.18) loses 1/x, the subtraction of z_cf 2/x more, the sqrt
    # halves it: 4 / x^2 ulp covers the printed form's rounding (22 ulp seen at 0.5 mm)
    x = K * z_cf
    assert_close_rel(max_power(z_ce, TAU, M, G), eq27, 4 / x**2, what="Eq (27)")
    # and it is close to the curve's true maximum ("approximately", Eq 27): the peak lies
    # a little above z_cf, by 0.1 / 0.4 / 1.5 / 3.4 % for the four gaps
    z = np.linspace(0, z_ce, 20001)
    peak = rise_power(z, z_ce, TAU, M, G).max()
    assert eq27 < peak < eq27 * (1 + 12 * z_ce)


def test_paper_parameters_satisfy_conditions():
    s = PAPER_SCENARIO
    p = plan(s.z_ce, s.dT_frac, TAU, M, G)
    assert p.dT == pytest.approx(376.6e-6, rel=1e-3)   # 0.005 t_run (erratum: not 377.5)
    assert check_conditions(p.t_run, p.dT, s.t_c, s.power_err * p.P_zmax, s.P_zmin,
                            p.P_zmax) == []


@pytest.mark.parametrize("kw, number, text", [
    (dict(dT=0.02), 1, "Delta T = 0.02 s"),
    (dict(t_c=2e-4), 2, "t_c = 0.0002 s"),
    (dict(P_zt=2e-3), 3, "P_zt = 0.002 W"),
    (dict(P_zmin=0.1), 4, "P_zmin = 0.1 W"),
])
def test_each_condition_reports_itself(kw, number, text):
    base = dict(t_run=0.0753, dT=3.766e-4, t_c=1e-5, P_zt=8.8e-4, P_zmin=1e-3, P_zmax=0.881)
    base.update(kw)
    v = check_conditions(**base)
    assert [x.number for x in v] == [number]
    assert text in str(v[0])


@pytest.mark.parametrize("z_ce", [0.0, -1e-3, float("nan"), float("inf")])
def test_bad_gap_is_rejected(z_ce):
    with pytest.raises(ValueError, match="z_ce"):
        false_gap(z_ce, TAU)
    with pytest.raises(ValueError, match="z_ce"):
        run_time(z_ce, TAU, G)


def test_top_height_inverts_false_gap_and_gives_fig3_peak():
    from maglev.strategy import top_height

    for z_ce in Z_CF:
        # k z = s + W0(-s e^{-s}) cancels near s = 1 and W0 is near its branch point: each
        # costs ~1 / (k z_ce): 4 / (k z_ce)^2 ulp (135 seen at 0.5 mm, budget 1000)
        assert_close_rel(top_height(false_gap(z_ce, TAU), TAU), z_ce, 4 / (K * z_ce) ** 2,
                         what="top_height(z_cf)")
    # Fig 3: the naive z_ce = 1 mm current from rest peaks at 2.063 mm (docs/paper.md)
    top = top_height(1e-3, TAU)
    assert top == pytest.approx(2.063e-3, rel=2e-4)
    # and the bounce period 2 t(top) = 0.1508 s
    assert 2 * run_time(top, TAU, G) == pytest.approx(0.1508, rel=3e-4)
