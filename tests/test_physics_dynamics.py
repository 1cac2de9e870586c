"""Rigid body, contact and the closed loop against closed forms and an ODE solver."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from tolerances import assert_close_rel, sum_ulps

from maglev.closed_loop import paper_setup, simulate
from maglev.commutation import coil_currents
from maglev.dynamics import Body, Mover, accelerations
from maglev.params import PAPER, PAPER_SCENARIO
from maglev.plant import Plant
from maglev.strategy import false_gap, run_time

P = PAPER
K = P.k
Z_FREE = (False, False, True, False, False, False)


def lift_currents(z_hat, x=0.0, y=0.0):
    return coil_currents(P.m * P.g, z_hat, x, y, P.tau, P.K_f0, P.K2, P.K3)


def test_rise_with_false_gap_current_matches_ode():
    z_ce = 1e-3
    z_cf = false_gap(z_ce, P.tau)
    mv = Mover(P, Body.from_params(P), np.zeros(6))
    h, t_run = 1e-5, run_time(z_ce, P.tau, P.g)
    n = int(t_run / h)
    i = lift_currents(z_cf)
    z = np.empty(n)
    for k in range(n):
        mv.step(i, h)
        z[k] = mv.q[2]
    t = h * np.arange(1, n + 1)
    ref = solve_ivp(lambda t, y: [y[1], P.g * (math.exp(K * (z_cf - y[0])) - 1)],
                    [0, t[-1]], [0.0, 0.0], t_eval=t, rtol=1e-13, atol=1e-18, method="DOP853")
    # integration accuracy: 1e-9 of the 1 mm rise (1 pm), the peak within 1e-6 (1 nm)
    assert np.abs(z - ref.y[0]).max() < 1e-9 * z_ce
    assert z.max() == pytest.approx(z_ce, rel=1e-6)


def test_resting_mover_stays_and_lifts_off_only_above_weight():
    mv = Mover(P, Body.from_params(P), np.zeros(6))
    assert mv.contact
    # lift 1 % below the weight at z = 0: stays down, the stator carries the rest
    i = coil_currents(0.99 * P.m * P.g, 0.0, 0, 0, P.tau, P.K_f0, P.K2, P.K3)
    for _ in range(100):
        mv.step(i, 1e-5)
    assert mv.q[2] == 0.0 and mv.contact
    assert mv.contact_force() == pytest.approx(0.01 * P.m * P.g, rel=1e-9)
    i = coil_currents(1.01 * P.m * P.g, 0.0, 0, 0, P.tau, P.K_f0, P.K2, P.K3)
    mv.step(i, 1e-5)
    assert not mv.contact and mv.q[2] > 0


@pytest.mark.parametrize("restitution", [0.0, 0.5])
def test_touchdown_located_inside_the_step(restitution):
    z0, h = 1e-3 + 3.7e-9, 1e-4
    mv = Mover(P, Body.from_params(P, restitution=restitution), [0, 0, z0, 0, 0, 0])
    t_hit = math.sqrt(2 * z0 / P.g)
    n_hit = math.ceil(t_hit / h)
    for _ in range(n_hit):
        mv.step(np.zeros(12), h)
    assert mv.touchdowns == 1
    # RK4 is exact for constant acceleration: the speed is sqrt(2 g z0)
    assert mv.v_impact == pytest.approx(math.sqrt(2 * P.g * z0), rel=1e-9)
    # the state at the step's end continues from the located instant
    rest = n_hit * h - t_hit
    v_up = restitution * math.sqrt(2 * P.g * z0)
    if restitution == 0:
        assert mv.contact and mv.q[2] == 0.0 and mv.qd[2] == 0.0
    else:
        assert mv.q[2] == pytest.approx(v_up * rest - P.g * rest ** 2 / 2, rel=1e-6)
        assert mv.qd[2] == pytest.approx(v_up - P.g * rest, rel=1e-9)


def test_bouncing_settles():
    mv = Mover(P, Body.from_params(P, restitution=0.5), [0, 0, 1e-3, 0, 0, 0])
    for _ in range(20000):
        mv.step(np.zeros(12), 1e-4)
    assert mv.contact and mv.q[2] == 0.0
    assert mv.touchdowns > 5


def test_in_plane_is_unstable_with_frozen_currents():
    # Earnshaw: x is unstable, z is stable with frozen currents (docs/physics.md)
    free = (True, False, True, False, False, False)
    z_ce = 1e-3
    mv = Mover(P, Body.from_params(P, free=free), [1e-6, 0, z_ce, 0, 0, 0])
    i = lift_currents(z_ce)
    for _ in range(20000):
        mv.step(i, 1e-5)
    assert abs(mv.q[0]) > 1e-4
    assert abs(mv.q[2] - z_ce) < 1e-4


def test_torque_free_rotation_conserves_energy_and_momentum():
    # x, y free too (at rest, no force at zero current: they stay 0): with x, y held the
    # rotations take the tilting basis, re-centred at nearly every step at these rates
    # (tens of seconds a step in Python); free, the basis is rotated directly
    free = (True, True, False, True, True, True)
    body = Body.from_params(P, free=free)
    mv = Mover(P, body, [0, 0, 0.05, 0.1, -0.2, 0.3], qd0=[0, 0, 0, 1.0, 2.0, -1.5])
    from maglev.dynamics import angular_jacobian
    from maglev.wrench import rotation

    def invariants():
        R = rotation(*mv.q[3:6])
        I_w = R @ np.diag(body.inertia) @ R.T
        w = angular_jacobian(mv.q[3:6])[0] @ mv.qd[3:6]
        return 0.5 * w @ I_w @ w, I_w @ w

    E0, L0 = invariants()
    for _ in range(200):
        mv.step(np.zeros(12), 1e-3)
    E1, L1 = invariants()
    assert mv.q[0] == mv.q[1] == 0.0
    # the field's torque on zero current is zero: E and L are invariants of the motion
    assert E1 == pytest.approx(E0, rel=1e-9)
    assert np.abs(L1 - L0).max() <= 1e-8 * np.abs(L0).max()   # of the largest component


def test_held_dof_stays():
    body = Body.from_params(P, free=(False,) * 6)
    q = np.array([0.01, 0.02, 1e-3, 0.001, 0.002, 0.003])
    a = accelerations(q, np.zeros(6), np.ones(6), body, np.array(body.free))
    assert np.all(a == 0)


def test_plant_voltage_is_resistive_plus_back_emf():
    pl = Plant(P, Body.from_params(P), np.zeros(6))
    i = lift_currents(0.0) * 1.2
    for _ in range(100):
        pl.step(i, 1e-5)
    W, e = pl.mover.coil_outputs()
    assert np.array_equal(pl.u, P.R * i + e)     # exact: the plant's own expression
    # the back-EMF power of the lift coils is F_z v_z: two orders of one 12-term sum
    assert_close_rel(e @ i, W[2] * pl.mover.qd[2], sum_ulps(12), np.abs(e * i).sum(),
                     "back-EMF power")


def test_plant_inductive_voltage():
    pl = Plant(P, Body.from_params(P, free=(False,) * 6), np.zeros(6), inductance=1e-3)
    i = np.linspace(-1, 1, 12)
    pl.step(i, 1e-5)
    # exact: the plant's expression R i + L (i - 0) / h in the same order
    assert np.array_equal(pl.u, P.R * i + 1e-3 * i / 1e-5)


def test_amplifier_error_is_seeded_and_bounded():
    def run(seed):
        pl = Plant(P, Body.from_params(P, free=(False,) * 6), np.zeros(6), amp_err=0.005,
                   seed=seed)
        out = []
        for _ in range(2000):
            pl.step(np.ones(12), 1e-5)
            out.append(pl.i[0])
        return np.array(out)

    a, b, c = run(1), run(1), run(2)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.abs(a - 1).max() <= 0.005 and abs((a - 1).mean()) < 0.0005


def test_integrator_step_halving_changes_z_by_less_than_a_nanometre():
    # the full paper scenario (takeoff, 0.8 s hover, landing) with its random errors
    runs = []
    for n_sub in (1, 2):
        ctl, plant, meter = paper_setup(P, PAPER_SCENARIO, plant_seed=3, meter_seed=4, n_sub=n_sub)
        runs.append(simulate(ctl, plant, meter, 1.05, 1e-5, 0.9, decimation=10)["z"])
    assert np.abs(runs[0] - runs[1]).max() < 1e-9    # integration accuracy: 1 nm of 2 mm
