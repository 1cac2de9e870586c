"""Coil and magnet temperatures (maglev.thermal and the plant's thermal options): R(T), the
lumped coil model against its exact solution for a constant current, the issue's hover
self-heating, K_f(T_magnet) applied as a current scale with an exact energy balance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tolerances import assert_close_rel, sum_ulps

from maglev import thermal
from maglev.commutation import coil_currents
from maglev.dynamics import Body
from maglev.params import PAPER
from maglev.plant import Plant, ThermalOptions

HELD = (False,) * 6
HOVER_1MM = coil_currents(PAPER.m * PAPER.g, 1e-3, 0, 0, PAPER.tau, PAPER.K_f0, PAPER.K2,
                          PAPER.K3)


def held_plant(temps: ThermalOptions, **kw) -> Plant:
    return Plant(PAPER, Body.from_params(PAPER, free=HELD), np.array([0, 0, 1e-3, 0, 0, 0.0]),
                 temps=temps, **kw)


def test_copper_resistance_law():
    assert thermal.resistance(2.65, thermal.ALPHA_CU, thermal.T_REF) == 2.65
    # 1 + 0.00393 (T - T_ref) and the literal 1.0393 differ by <= 1 ulp (T - T_ref = 10 to
    # an ulp of 303 K, times alpha), then one product each: 2 ulp
    assert_close_rel(thermal.resistance(2.65, thermal.ALPHA_CU, thermal.T_REF + 10),
                     2.65 * 1.0393, 2, what="R(T_ref + 10 K)")


def test_default_heat_capacity_and_thermal_resistance():
    """C_th from the copper the resistance implies: wire length 175 x 176.8 mm = 30.9 m,
    section rho l / R = 0.201 mm^2 (about AWG 24), copper 6.21 cm^3, 54 % of the winding
    c h x mean turn; C = 8960 kg/m^3 x 385 J/(kg K) x V."""
    wire = 175 * 2 * (PAPER.L_side + PAPER.side_spacing)
    section = thermal.RHO_CU * wire / PAPER.R
    assert section == pytest.approx(0.201e-6, rel=5e-3)
    fill = thermal.copper_volume(PAPER) / (PAPER.c_bundle * PAPER.h_coil
                                           * thermal.mean_turn_length(PAPER))
    assert 0.3 < fill < 0.8                              # a plausible round-wire fill
    assert thermal.heat_capacity(PAPER) == pytest.approx(21.43, rel=1e-3)
    # 0.5 mm epoxy (0.2 W/m K) over the 8.84 mm x 176.8 mm footprint: 1.60 K/W, tau = 34 s
    assert thermal.thermal_resistance(PAPER) == pytest.approx(1.600, rel=1e-3)


def test_hover_self_heating_of_the_middle_coils():
    """The issue: each lift unit's middle coil self-heats ~1.6 K/s in hover (102 W of copper
    loss, 2/3 of each unit's in its middle coil)."""
    temps = ThermalOptions(enabled=True)
    pl = held_plant(temps, amp_err=0.0)
    h, n = 1e-5, 2000
    for _ in range(n):
        pl.step(HOVER_1MM, h)
    rate = (pl.T - temps.T_coil0) / (n * h)
    P = PAPER.R * HOVER_1MM ** 2
    assert P[[0, 1, 2, 6, 7, 8]].sum() == pytest.approx(102.2, rel=1e-3)
    for j in (1, 7):                                            # A2, C2
        assert rate[j] == pytest.approx(1.59, abs=0.01)       # the quoted K/s, its last digit
        # dT/dt = P / C_th at the start (cooling and R(T) change it by < 1e-4 in 20 ms)
        assert rate[j] == pytest.approx(P[j] / temps.C_th, rel=1e-3)
    assert rate[0] == pytest.approx(rate[1] / 4, rel=1e-3)     # cos(4 pi/3)^2 = 1/4
    assert np.all(rate[3:6] == 0) and np.all(rate[9:] == 0)    # B, D carry no current


def temperature_run(I: float, h: float, n: int, temps: ThermalOptions):
    pl = held_plant(temps, amp_err=0.0)
    cmd = np.zeros(12)
    cmd[1] = I
    T = np.empty(n)
    for k in range(n):
        pl.step(cmd, h)
        T[k] = pl.T[1]
    return np.arange(1, n + 1) * h, T, pl


def test_constant_current_follows_the_exact_exponential():
    """dT/dt = (R(T) I^2 - (T - T_mover)/R_th)/C is linear in T: T = A/B + (T0 - A/B) e^{-Bt}.
    The plant heats each sample with the R at its start (the energy its electrics computed);
    that lag of one step is its only error: |dT| <= h/2 x (R20 alpha I^2 / C) x the rise,
    and it halves with h."""
    temps = ThermalOptions(enabled=True, T_coil0=300.0, T_mover=295.0)
    I = 5.0
    errs = []
    for h in (0.02, 0.01):
        t, T, _ = temperature_run(I, h, int(150 / h), temps)
        exact = thermal.constant_current_temperature(t, I, PAPER.R, temps.alpha_R,
                                                     temps.T_coil0, temps.T_mover, temps.C_th,
                                                     temps.R_th)
        rise = exact.max() - temps.T_coil0
        bound = h / 2 * PAPER.R * temps.alpha_R * I * I / temps.C_th * rise
        err = np.abs(T - exact).max()
        assert err <= bound
        errs.append(err)
        # it is near its steady state after 150 s ~ 4.4 tau, hot by ~110 K (66 W x 1.6 K/W)
        assert exact[-1] - temps.T_mover > 100
    assert errs[1] / errs[0] == pytest.approx(0.5, rel=0.05)


def test_thermal_model_off_keeps_temperatures_and_R():
    temps = ThermalOptions(enabled=False, T_coil0=313.15)
    pl = held_plant(temps, amp_err=0.0)
    for _ in range(100):
        pl.step(HOVER_1MM, 1e-5)
    assert np.all(pl.T == 313.15)
    # a coil started at 40 degC has R(40 degC) for good: u = R(T0) i (held: no back-EMF)
    # 313.15 - 293.15 is 20 to an ulp of 313 K, times alpha: under an ulp of R; products: 4
    assert_close_rel(pl.u, PAPER.R * (1 + thermal.ALPHA_CU * 20) * pl.i, 4, what="u = R(T0) i")
    pl = held_plant(ThermalOptions(), amp_err=0.0)
    assert pl.R == PAPER.R and not pl.R_of_T and not pl.scaled   # the paper's path


def test_magnet_temperature_scales_force_and_back_emf():
    """K_f(T_m) = K_f0 (1 + beta (T_m - T_ref)): the wrench and the back-EMF scale by s for
    the same currents and motion, so sum e i = s twist . Gamma i = twist . wrench exactly."""
    body = Body.from_params(PAPER)
    hot = Plant(PAPER, body, np.zeros(6), temps=ThermalOptions(T_magnet0=thermal.T_REF + 10))
    s = 1 + thermal.BETA_NDFEB * 10
    assert_close_rel(hot.s, s, 2, what="s")      # T_m - T_ref = 10 to an ulp of 303 K, x beta
    cmd = HOVER_1MM * 1.1
    for _ in range(2000):
        hot.step(cmd, 1e-5)
    assert hot.mover.qd[2] != 0
    gamma = hot.mover.model.matrix(hot.mover.q)
    twist = hot.mover.twist()
    # the plant's held path (a wave sum of G_m i) against Gamma i: 12-term sums in two orders
    # and a few products, of the sum of |terms|
    assert_close_rel(hot.wrench, s * gamma @ hot.i, sum_ulps(16),
                     s * (np.abs(gamma) @ np.abs(hot.i)).max(), "wrench")
    # the back-EMF recovered as u - R i: the rounding of u (~8 V) against a small emf
    emf = hot.u - PAPER.R * hot.i
    assert_close_rel(emf, s * gamma.T @ twist, 8, np.abs(hot.u).max(), "emf")
    assert_close_rel(emf @ hot.i, twist @ hot.wrench, sum_ulps(12, 2),
                     np.abs(hot.u * hot.i).sum(), "sum e i = twist . wrench")
    assert hot.wrench[2] < (gamma @ hot.i)[2]          # a hotter magnet lifts less


def test_magnet_drift_is_linear_in_time():
    temps = ThermalOptions(T_magnet_drift=0.5)           # 0.5 K/s
    pl = held_plant(temps)
    steps = 1000
    for _ in range(steps):
        pl.step(np.zeros(12), 1e-3)
    # the drift accumulated step by step: <= 1/2 ulp of T per step; s carries it times beta
    T_ulps = steps / 2 + 2
    assert_close_rel(pl.T_magnet, thermal.T_REF + 0.5, T_ulps, what="T_magnet")
    assert_close_rel(pl.s, 1 + thermal.BETA_NDFEB * 0.5,
                     T_ulps * thermal.T_REF * abs(thermal.BETA_NDFEB) + 2, what="s")


def test_bad_thermal_parameters_are_refused():
    for kw, name in (({"C_th": 0.0}, "C_th"), ({"R_th": -1.0}, "R_th"),
                     ({"T_coil0": -5.0}, "T_coil0"), ({"beta_Kf": math.nan}, "beta_Kf"),
                     ({"T_magnet_drift": math.inf}, "T_magnet_drift")):
        with pytest.raises(ValueError, match=f"parameter {name} = "):
            held_plant(ThermalOptions(**kw))
