"""Coil electrics (maglev.electrics, the current-loop path of maglev.plant): inductances from
the geometry against independent formulas, the current loop against its analytic response,
the energy balance of the coil-mover scheme, saturation, the sensing errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tolerances import assert_close_rel

from maglev import electrics
from maglev.commutation import coil_currents
from maglev.dynamics import Body
from maglev.electrics import MU0, CurrentLoop, loops_mutual, parallel_mutual, rectangle_gmd
from maglev.params import PAPER
from maglev.plant import LoopOptions, Plant, ThermalOptions
from maglev.strategy import false_gap

L_COIL = 1.5e-3
HOVER = coil_currents(PAPER.m * PAPER.g, false_gap(1e-3, PAPER.tau), 0, 0, PAPER.tau,
                      PAPER.K_f0, PAPER.K2, PAPER.K3)


# --- inductance ---------------------------------------------------------------------------------
def test_parallel_filaments_equal_neumann_quadrature():
    """The closed form against Gauss-Legendre quadrature of mu0/4pi int int dl dl' / r
    (smooth for d > 0: 200 points per filament converge to 1e-12 relative)."""
    rng = np.random.default_rng(1)
    x, w = np.polynomial.legendre.leggauss(200)
    for _ in range(20):
        a1, b1 = rng.uniform(-0.05, 0.05, 2)
        a2, b2 = a1 + rng.uniform(0.01, 0.1), b1 + rng.uniform(0.01, 0.1)
        d = rng.uniform(0.002, 0.05)
        s = a1 + (a2 - a1) * (x + 1) / 2
        t = b1 + (b2 - b1) * (x + 1) / 2
        r = np.sqrt((s[:, None] - t[None, :]) ** 2 + d * d)
        quad = MU0 / (4 * math.pi) * (w[:, None] * w[None, :] / r).sum() \
            * (a2 - a1) * (b2 - b1) / 4
        assert parallel_mutual(a1, a2, b1, b2, d) == pytest.approx(quad, rel=1e-11)


def test_gmd_of_a_square_and_of_a_line():
    """Maxwell's square, 0.44705 a (his 5 digits), and a thin strip -> a line, GMD = a e^-3/2."""
    assert rectangle_gmd(2e-3, 2e-3) == pytest.approx(electrics.MAXWELL_SQUARE_GMD * 2e-3,
                                                      rel=2e-5)
    # strip b = 1e-4 a: GMD = a e^-3/2 (1 + O(b/a)); 1e-3 covers the O(b/a) term
    assert rectangle_gmd(1.0, 1e-4) == pytest.approx(math.exp(-1.5), rel=1e-3)


def grover_rectangle(a: float, b: float, R: float) -> float:
    """Grover's rectangular loop of sides a, b whose conductor has the GMD R: four partial
    self-inductances mu0 l/2pi (ln(2l/R) - 1 + R/l) less the mutuals of opposite sides."""
    def Lp(l):
        return MU0 * l / (2 * math.pi) * (math.log(2 * l / R) - 1 + R / l)

    def Mp(l, d):
        return MU0 * l / (2 * math.pi) * (math.asinh(l / d) - math.sqrt(1 + d * d / (l * l))
                                          + d / l)

    return 2 * Lp(a) + 2 * Lp(b) - 2 * Mp(a, b) - 2 * Mp(b, a)


def test_coil_inductance_against_grover_and_the_issue():
    L = electrics.coil_inductance(PAPER)
    # the whole winding lumped into the mean turn with the GMD of its c x h section (Grover's
    # treatment of a rectangular coil): it ignores the spread of the nested turns' sizes
    # (c/s = 0.5 here), a fraction of a percent (measured 0.46 %); 1 % allowed
    R = rectangle_gmd(PAPER.c_bundle, PAPER.h_coil)
    lumped = PAPER.n_turns ** 2 * grover_rectangle(PAPER.side_spacing, PAPER.L_side, R)
    assert L == pytest.approx(lumped, rel=1e-2)
    assert L == pytest.approx(1.5e-3, rel=2e-3)                # the issue's 1.5 mH
    assert L / PAPER.R == pytest.approx(0.566e-3, rel=2e-3)   # L/R = 0.57 ms
    # converged in the filament count: 4x the cells move L by < 1e-4 relative
    assert electrics.coil_inductance(PAPER, 24, 20) == pytest.approx(L, rel=1e-4)


def brute_force_mutual(offset: float, nr: int, nz: int) -> float:
    """Neumann's integral of every pair of filament loops by Gauss-Legendre quadrature along
    each of the 4 segments (no closed form; the two coils do not touch at this offset)."""
    x, w = np.polynomial.legendre.leggauss(40)
    pts, tan, wts = [], [], []
    c, h, s, L = PAPER.c_bundle, PAPER.h_coil, PAPER.side_spacing, PAPER.L_side
    for d in -c / 2 + (np.arange(nr) + 0.5) * c / nr:
        for z in (np.arange(nz) + 0.5) * h / nz:
            a, b = s / 2 + d, L / 2 + d
            p, t, ww = [], [], []
            for (x0, y0), (x1, y1) in (((a, -b), (a, b)), ((a, b), (-a, b)),
                                       ((-a, b), (-a, -b)), ((-a, -b), (a, -b))):
                f = (x + 1) / 2
                p.append(np.stack([x0 + (x1 - x0) * f, y0 + (y1 - y0) * f,
                                   np.full_like(f, z)], -1))
                length = math.hypot(x1 - x0, y1 - y0)
                t.append(np.tile([(x1 - x0) / length, (y1 - y0) / length, 0.0], (len(x), 1)))
                ww.append(w * length / 2)
            pts.append(np.concatenate(p))
            tan.append(np.concatenate(t))
            wts.append(np.concatenate(ww))
    P, T, W = np.array(pts), np.array(tan), np.array(wts)      # (N, 160, 3) ...
    Q = P + np.array([offset, 0.0, 0.0])
    total = 0.0
    for k in range(len(P)):
        r = np.linalg.norm(P[k][:, None, None, :] - Q[None, :, :, :], axis=-1)   # (160, N, 160)
        dots = np.einsum("ia,nja->inj", T[k], T)
        total += (W[k][:, None, None] * W[None] * dots / r).sum()
    return MU0 / (4 * math.pi) * total * (PAPER.n_turns / len(P)) ** 2


def test_outer_coils_mutual_equals_brute_force_neumann():
    pitch = 4 * PAPER.tau / 3
    # 40 points per segment on loops >= 20 mm apart: the quadrature converges to ~1e-10.
    # The two coils' end turns of one cell lie on one line; the closed form gives such
    # co-linear cells the cell's GMD (0.3 mm) as distance (Maxwell), the quadrature d = 0:
    # a difference of order (GMD / gap)^2 = (0.3 / 23)^2 = 2e-4 on 1/(nr nz) of the pairs,
    # measured 3e-5; 1e-4 allowed
    assert loops_mutual(PAPER, 2 * pitch, 4, 3) == pytest.approx(
        brute_force_mutual(2 * pitch, 4, 3), rel=1e-4)


def test_unit_matrix_coupling_and_its_convergence():
    M = electrics.unit_inductance_matrix(PAPER)
    L, M1, M2 = M[0, 0], M[0, 1], M[0, 2]
    # adjacent coils overlap (pitch 4 tau/3 = 23.6 mm < outer width s + c = 26.5 mm) and
    # their overlapping sides carry opposite currents: a strong negative coupling
    # ratios printed to 4 decimals (docs/physics.md): within 5 of the 4th decimal
    assert M1 / L == pytest.approx(-0.1876, abs=5e-4)
    assert M2 / L == pytest.approx(-0.0253, abs=5e-4)
    fine = electrics.unit_inductance_matrix(PAPER, 24, 20)
    assert np.abs(fine - M).max() <= 1e-4 * L
    assert np.all(np.linalg.eigvalsh(M) > 0)                # a passive coil set


# --- current loop ---------------------------------------------------------------------------------
def held_plant(amplifier="current_loop", **kw):
    body = Body.from_params(PAPER, free=(False,) * 6)        # held: no back-EMF
    loop = LoopOptions(**{k: kw.pop(k) for k in list(kw) if k in LoopOptions.__annotations__})
    return Plant(PAPER, body, np.array([0, 0, 1e-3, 0, 0, 0.0]), inductance=L_COIL,
                 amplifier=amplifier, loop=loop, **kw)


def step_error(rate: float) -> float:
    """Largest |i - I (1 - e^{-w t})| of a 1 A step, loop at `rate`, 2 kHz.

    e = 0 (mover held), no saturation: i(t) = I (1 - e^{-w t}). The PI's zero cancels
    the coil pole; what is left of the discrete loop is the ZOH and computing delay of one
    loop period, whose effect on a first-order response is bounded by w dt (it is about
    w dt / 2 . e^-1)."""
    bw = 2e3
    pl = held_plant(loop_rate=rate, bandwidth=bw, U_max=1e6)
    I, h, n = 1.0, 1e-5, 300
    cmd = np.zeros(12)
    cmd[1] = I
    t, i = [], []
    for k in range(n):
        pl.step(cmd, h)
        t.append((k + 1) * h)
        i.append(pl.i[1])
    w = 2 * math.pi * bw
    err = np.abs(np.array(i) - I * (1 - np.exp(-w * np.array(t)))).max()
    dt = 1 / rate
    assert err <= w * dt * I
    assert err >= 0.05 * w * dt * I              # the bound is the right order
    assert abs(i[-1] - I) <= 1e-4 * I            # settled, no steady-state error (PI)
    assert np.abs(pl.i[[0, 2]]).max() == 0.0     # uncoupled: the others stay at 0
    return err


def test_step_response_is_first_order_and_its_error_falls_with_the_loop_period():
    e1, e2 = step_error(100e3), step_error(1e6)
    assert e1 <= 0.05 and e2 <= 0.005
    assert e2 / e1 == pytest.approx(0.1, rel=0.2)             # first order in dt


def test_saturation_clamps_u_and_the_integrator_does_not_wind_up():
    pl = held_plant(loop_rate=1e6, bandwidth=2e3, U_max=20.0)
    cmd = np.zeros(12)
    cmd[1] = 5.0                                  # Kp I = 2 pi 2e3 1.5e-3 5 = 94 V > 20 V
    us, i = [], []
    for _ in range(1000):
        pl.step(cmd, 1e-5)
        us.append(pl.u[1])
        i.append(pl.i[1])
    us, i = np.array(us), np.array(i)
    assert us.max() == 20.0 and us[0] == 20.0    # clamped at the supply
    # with u = U_max the current rises as U/R (1 - e^{-R t/L}) (coil alone): at 10 us
    t1 = 1e-5
    assert i[0] == pytest.approx(20.0 / PAPER.R * -math.expm1(-PAPER.R * t1 / L_COIL),
                                 rel=1e-4)       # trapezoidal rule, dt = 1 us
    # no wind-up: no overshoot (a wound-up integrator overshoots); the integrator, held at
    # 0 while saturated, then brings in the missing R I on the coil's time constant L/R
    assert i.max() <= 5.0 and abs(i[-1] - 5.0) <= 2e-5 * 5.0    # settled: 20 ppm of 5 A


def test_coupling_changes_the_transient_currents_by_more_than_one_percent():
    """The issue's criterion: a coupled unit against independent coils, hover current from
    rest, loop 100 kHz, 2 kHz: the outer coils' currents differ by ~11 % of their value
    during the rise (the PI rejects the coupling after ~1 ms), so the matrix is modelled."""
    M = electrics.unit_inductance_matrix(PAPER)

    def run(m1, m2):
        pl = held_plant(M_adjacent=m1, M_outer=m2)
        out = []
        for _ in range(300):
            pl.step(HOVER, 1e-5)
            out.append(pl.i.copy())
        return np.array(out)

    a, b = run(0.0, 0.0), run(M[0, 1], M[0, 2])
    rel = np.abs(a - b).max(0)[:3] / np.abs(HOVER[:3])
    assert rel.max() > 0.05
    assert np.abs(a[-1] - b[-1]).max() <= 1e-3 * np.abs(HOVER).max()   # settled alike


@pytest.mark.parametrize("temps", [ThermalOptions(), ThermalOptions(
    enabled=True, C_th=0.5, T_magnet0=310.0, T_magnet_drift=50.0)])
def test_energy_balance_of_a_takeoff(temps):
    """z free, hover current from rest (the mover lifts off), sensing noise on, coupling on;
    also with the coils heating fast (R changes every sample) and a hot, drifting magnet
    (K_f 2-8 % low: the force and back-EMF scaled alike, so the balance holds):
    sum dt u.i_m = sum dt R i_m^2 + 1/2 i'Lm i + sum dt e.i_m to round-off (the trapezoidal
    rule's identity: each of 15000 loop periods adds <= 1/2 ulp to each of 4 running totals
    <= supply, so <= 2 ulp of supply per period; measured 264 ulp = 2e-13 J of 3.7 J), and
    the mechanical term equals the mover's kinetic + potential
    energy up to the scheme's O(dt) error of taking e at the period's start (measured
    -5e-5 relative with dt = 2 us; 5e-4 allowed)."""
    M = electrics.unit_inductance_matrix(PAPER)
    body = Body.from_params(PAPER)
    pl = Plant(PAPER, body, np.zeros(6), inductance=M[0, 0], amplifier="current_loop",
               M_adjacent=M[0, 1], M_outer=M[0, 2], seed=3,
               loop=LoopOptions(loop_rate=500e3, noise_rms=0.01, gain_err=0.01,
                                offset_err=0.005), temps=temps)
    cmd = coil_currents(PAPER.m * PAPER.g * 1.3, 0.0, 0, 0, PAPER.tau, PAPER.K_f0, PAPER.K2,
                        PAPER.K3)
    for _ in range(3000):
        pl.step(cmd, 1e-5)
    supply, resist, mech, _ = pl.energy
    magnetic = pl.loop.magnetic_energy()
    periods = round(3000 * 1e-5 * 500e3)
    assert_close_rel(supply - resist - magnetic, mech, 2 * periods, supply, "energy balance")
    mv = pl.mover
    assert not mv.contact and mv.q[2] > 1e-5        # it flew
    kinetic_potential = 0.5 * PAPER.m * mv.qd[2] ** 2 + PAPER.m * PAPER.g * mv.q[2]
    assert mech == pytest.approx(kinetic_potential, rel=5e-4)


def test_outputs_satisfy_the_coil_equation():
    """u = R i_m + L di/dt + e over the last loop period (mover rising, back-EMF on)."""
    body = Body.from_params(PAPER)
    pl = Plant(PAPER, body, np.zeros(6), inductance=L_COIL, amplifier="current_loop")
    cmd = HOVER * 1.3
    for _ in range(500):
        i_prev = pl.loop.i.copy()
        gamma = pl.mover.model.matrix(pl.mover.q)
        e = gamma.T @ pl.mover.twist()
        pl.step(cmd, 1e-5)
        i_m = (i_prev + pl.i) / 2
        lhs = PAPER.R * i_m + L_COIL * (pl.i - i_prev) / 1e-5 + e
        # a 3-term sum on each side; the rounding of i (1 ulp) returns through L/h, so the
        # scale is the largest of |R i_m| + L/h (|i| + |i_prev|) + |e|: 8 ulp of it
        terms = np.abs(PAPER.R * i_m) + L_COIL / 1e-5 * (np.abs(pl.i) + np.abs(i_prev)) \
            + np.abs(e)
        assert_close_rel(pl.u, lhs, 8, terms.max(), "coil equation")
    assert pl.mover.qd[2] > 0


def test_sensing_errors_offset_the_settled_current():
    pl = held_plant(gain_err=0.01, offset_err=0.01, seed=4, loop_rate=100e3)
    cmd = np.full(12, 2.0)
    for _ in range(2000):
        pl.step(cmd, 1e-5)
    g, o = pl.loop.gain, pl.loop.offset
    assert np.all(g != 0) and np.all(o != 0)
    np.testing.assert_allclose(pl.i, (cmd - o) / (1 + g), rtol=1e-9)
    # seeded: the same seed the same errors, another seed others
    assert np.array_equal(held_plant(gain_err=0.01, seed=4).loop.gain, g)
    assert not np.array_equal(held_plant(gain_err=0.01, seed=5).loop.gain, g)


def test_sense_noise_is_band_limited_with_its_rms():
    """AR(1) at the loop rate: stationary rms and lag-one correlation a = e^{-2 pi f dt}."""
    loop = CurrentLoop(L_COIL, PAPER.R, noise_rms=0.02, noise_bandwidth=5e3, seed=2,
                       loop_rate=100e3)
    x = []
    for _ in range(40000):
        loop.control(np.zeros(12), 1e-5)
        x.append(loop.noise.copy())
    x = np.array(x)
    a = math.exp(-2 * math.pi * 5e3 * 1e-5)
    # 40000 samples with correlation time ~3 samples: ~1 % statistical error on the rms
    assert x.std() == pytest.approx(0.02, rel=0.03)
    r1 = (x[1:] * x[:-1]).mean() / (x * x).mean()
    assert r1 == pytest.approx(a, abs=0.01)      # a correlation (of 1): ~3 standard errors


def test_bad_loop_parameters_are_refused():
    for kw, name in (({"inductance": 0.0}, "L_coil"), ({"loop_rate": -1.0}, "loop_rate"),
                     ({"U_max": 0.0}, "U_max"), ({"noise_rms": -1.0}, "noise_rms"),
                     ({"bandwidth": 60e3}, "loop_bandwidth"),
                     ({"M_adjacent": 1.2e-3}, "M_adjacent")):
        loop = LoopOptions(**{k: v for k, v in kw.items() if k in LoopOptions.__annotations__})
        rest = {k: v for k, v in kw.items() if k not in LoopOptions.__annotations__}
        args = {"inductance": L_COIL, **rest}
        with pytest.raises(ValueError, match=f"parameter {name} = "):
            Plant(PAPER, Body.from_params(PAPER), np.zeros(6), amplifier="current_loop",
                  loop=loop, **args)
    with pytest.raises(ValueError, match="parameter amplifier = 'pwm' must be"):
        Plant(PAPER, Body.from_params(PAPER), np.zeros(6), amplifier="pwm")


def test_ideal_default_is_the_paper_model():
    """The defaults run the paper's arithmetic: i = i_cmd (1 + eps), u = R i + e."""
    body = Body.from_params(PAPER)
    pl = Plant(PAPER, body, np.zeros(6), amp_err=0.005, seed=1)
    for _ in range(200):
        pl.step(HOVER, 1e-5)
        w, e = pl.mover.coil_outputs()
        assert np.array_equal(pl.u, PAPER.R * pl.i + e)


def test_ideal_amplifier_with_coupling_adds_the_unit_matrix_term():
    """Ideal amplifier with M_adjacent, M_outer: u = R i + Lm (i - i_prev)/h + e, Lm the
    unit's matrix (the slewed-over-one-sample reading of L di/dt, per unit)."""
    M = electrics.unit_inductance_matrix(PAPER, 6, 5)
    pl = held_plant("ideal", M_adjacent=M[0, 1], M_outer=M[0, 2])
    cmd = np.zeros(12)
    cmd[1] = 2.0                                  # only A2 is commanded
    pl.step(cmd, 1e-5)
    di = 2.0 / 1e-5
    expect = np.zeros(12)
    expect[:3] = [M[0, 1] * di, PAPER.R * 2.0 + L_COIL * di, M[0, 1] * di]
    # two or three roundings per entry (products and one sum): 4 ulp of the largest voltage
    assert_close_rel(pl.u, expect, 4, what="coupled ideal amplifier")
