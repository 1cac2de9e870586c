"""The plant as Model Exchange (issue 24 item 4): maglev.plant_me (and its C mirror
plant_me.c, and the ME FMUs) against the co-simulation plant.

Two cases, both with the paper's plant and no controller:
- takeoff: the paper's currents as inputs, from rest on the stator: the current for m g at the
  false gap z_cf (Eq 14) for t_run (Eq 15), then the hover current at z_ce = 1 mm;
- drop: from z = 1 mm with no current onto the stator, restitution 0.5: bounces, then rest.
The CS plant runs at h = 1 us (RK4 error ~ (k h)^4: below 1e-16 relative); its touchdowns are
located to 1e-15 s. The ME runs are integrated by an adaptive solver at relative tolerance
rtol, so they differ from it by what that tolerance allows: bounds are stated per case as a
multiple of rtol times the compared magnitude.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from maglev import strategy
from maglev.commutation import coil_currents
from maglev.dynamics import Body
from maglev.electrics import AMPLIFIERS, current_rate
from maglev.params import PAPER, PAPER_SCENARIO
from maglev.plant import LoopOptions, Plant, ThermalOptions
from maglev.plant_me import N_STATES, PlantME

Z_CE = PAPER_SCENARIO.z_ce
Z_CF = strategy.false_gap(Z_CE, PAPER.tau)
T_RUN = strategy.run_time(Z_CE, PAPER.tau, PAPER.g)
T_SWITCH = math.ceil(T_RUN / PAPER_SCENARIO.dt) * PAPER_SCENARIO.dt   # at the sample after


def lift_currents(z_hat: float) -> np.ndarray:
    return coil_currents(PAPER.m * PAPER.g, z_hat, 0.0, 0.0, PAPER.tau, PAPER.K_f0, PAPER.K2,
                         PAPER.K3)


def takeoff_currents(t: float) -> np.ndarray:
    """The paper's currents without the controller: z_cf until the sample after t_run, then
    z_ce (the paper's controller switches at a sample, 10 us)."""
    return lift_currents(Z_CF if t < T_SWITCH else Z_CE)


def no_current(t: float) -> np.ndarray:
    return np.zeros(12)


CASES = {   # z0, restitution, the current profile, its switching times, the stop time
    "takeoff": (0.0, 0.0, takeoff_currents, [T_SWITCH], 0.1),
    "drop": (1e-3, 0.5, no_current, [], 0.06),
}


def plant(case: str, **options) -> Plant:
    z0, e, _, _, _ = CASES[case]
    return Plant(PAPER, Body.from_params(PAPER, restitution=e), [0, 0, z0, 0, 0, 0],
                 amp_err=0.0, **options)


def run_cs(case: str, h: float, times, **options) -> dict:
    """The CS plant at step h: z, v_z at the given times (multiples of h), the touchdown
    speeds and the number of touchdowns."""
    _, _, profile, _, stop = CASES[case]
    pl = plant(case, **options)
    n = round(stop / h)
    want = {round(t / h) for t in times}
    z, vz, impacts, T, i = {}, {}, [], {}, {}
    for k in range(n):
        t0 = pl.mover.touchdowns
        pl.step(profile((k + 0.5) * h), h)       # the step's currents (k h: round-off)
        if pl.mover.touchdowns != t0:
            impacts.append(pl.mover.v_impact)
        if k + 1 in want:
            z[k + 1], vz[k + 1], T[k + 1] = pl.mover.q[2], pl.mover.qd[2], pl.T.copy()
            i[k + 1] = pl.i.copy()
    return {"z": [z[round(t / h)] for t in times], "vz": [vz[round(t / h)] for t in times],
            "impacts": impacts, "T": [T[round(t / h)] for t in times],
            "i": [i[round(t / h)] for t in times]}


def run_me(case: str, rtol: float, times, **options) -> dict:
    """maglev.plant_me integrated by scipy's DOP853 with its event indicators as terminal
    events (located to rtol), the profile's switches as time events."""
    _, _, profile, switches, stop = CASES[case]
    me = PlantME(plant(case, **options), sample=1e-5)
    me.i_cmd = profile(0.0).tolist()
    me.event_update()
    t, out, impacts = 0.0, {}, []
    nominal = np.array([1e-3] * 6 + [1e-2] * 6 + [300.0] * 12 + [1.0] * 12)

    def f(tt, x):
        me.time, me.x = tt, list(x)
        return me.derivatives()

    def indicator(j):
        def g(tt, x):      # scipy stops at once on a zero at the start (a bounce's start)
            me.time, me.x = tt, list(x)
            return me.indicators()[j] if tt != t else 1.0
        g.terminal, g.direction = True, -1
        return g

    ends = sorted({*switches, stop})
    while t < stop:
        t_end = next(e for e in ends if e > t)
        wanted = [tt for tt in times if t < tt <= t_end]
        sol = solve_ivp(f, (t, t_end), me.x, method="DOP853", rtol=rtol, atol=rtol * nominal,
                        events=[indicator(0), indicator(1)], dense_output=True)
        t_stop = sol.t[-1]
        for tt in wanted:
            if tt <= t_stop:
                out[tt] = sol.sol(tt)
        me.time, me.x = t_stop, sol.y[:, -1].tolist()
        me.i_cmd = profile(t_stop).tolist()
        n0 = me.touchdowns
        me.event_update()
        if me.touchdowns != n0:
            impacts.append(me.v_impact)
        t = t_stop
    return {"z": [out[tt][2] for tt in times], "vz": [out[tt][8] for tt in times],
            "impacts": impacts, "T": [out[tt][12:24] for tt in times], "me": me}


def test_derivative_is_the_rk4_right_hand_side():
    """One classical RK4 step written on Mover.derivative equals Mover.step (the plant's own
    integrator) bit for bit: the same accelerations at the same stage points, summed in the
    same order (translation path; the rotating path likewise, every DOF free)."""
    for free, q0 in (((False, False, True, False, False, False), [0, 0, 1e-3, 0, 0, 0]),
                     ((True, True, True, False, False, False), [1e-3, -2e-3, 1e-3, 0, 0, 0]),
                     ((True,) * 6, [1e-3, -2e-3, 3e-3, 0.01, -0.02, 0.03])):
        cur, h = lift_currents(0.8e-3) * 1.01, 1e-5
        a, b = (Plant(PAPER, Body.from_params(PAPER, free=free), q0).mover for _ in range(2))
        for mv in (a, b):          # the same history (the wrench model keeps its basis)
            mv.step(cur, h)        # leave rest: a non-zero velocity
        y = np.array([*a.q, *a.qd])
        a.hold_currents(cur)

        def d(v, mv=a):
            return np.array(mv.derivative(v, True))
        k1 = d(y)
        k2 = d(y + (h / 2) * k1)
        k3 = d(y + (h / 2) * k2)
        k4 = d(y + h * k3)
        rk4 = y + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
        b.step(cur, h)
        assert np.array_equal(rk4, np.array([*b.q, *b.qd])), free


@pytest.mark.parametrize("case", CASES)
def test_python_me_equals_cs_plant(case):
    """z and v_z at 1 ms intervals and every touchdown speed, ME (DOP853, rtol 1e-10) against
    the CS plant at 1 us. Bounds: z within 50 rtol z_ce, v_z within 50 rtol of the rise's
    top speed v_max (an adaptive solver's global error is a small multiple of its tolerance
    over these few hundred steps; measured 10 rtol on z, 15 on v_z at rtol 1e-10, 8 and 12
    with the 24 states before the coil currents (their zero errors in the RMS norm); the drop
    1.5e-3 rtol: free fall is a polynomial); impact speeds within 50 rtol of the first one."""
    rtol = 1e-10
    times = [k * 1e-3 for k in range(1, round(CASES[case][4] / 1e-3) + 1)]
    cs, me = run_cs(case, 1e-6, times), run_me(case, rtol, times)
    v_max = float(strategy.rise_speed(Z_CE / 2, Z_CE, PAPER.tau, PAPER.g)) \
        if case == "takeoff" else math.sqrt(2 * PAPER.g * 1e-3)
    dz = np.abs(np.subtract(me["z"], cs["z"])).max()
    dv = np.abs(np.subtract(me["vz"], cs["vz"])).max()
    assert dz <= 50 * rtol * Z_CE, dz / Z_CE
    assert dv <= 50 * rtol * v_max, dv / v_max
    if case == "drop":
        n = min(len(cs["impacts"]), len(me["impacts"]))
        assert n >= 10
        assert np.abs(np.subtract(me["impacts"][:10], cs["impacts"][:10])).max() \
            <= 50 * rtol * cs["impacts"][0]
        assert cs["impacts"][0] == pytest.approx(math.sqrt(2 * PAPER.g * 1e-3), rel=1e-9)
        assert me["me"].resting and cs["z"][-1] == 0.0 == me["z"][-1]
    else:
        assert cs["z"][-1] == pytest.approx(Z_CE, rel=1e-3)   # the late switch: 2e-5


def test_python_me_heats_as_the_cs_plant():
    """Thermal model on (fast coils, C_th = 0.05 J/K: 80 ms time constant): the temperatures
    after 10 and 100 ms of the takeoff, ME against the CS plant at 1 us. The CS plant holds
    R(T) over each step (an O(h) difference: ~ h/(R_th C_th) alpha dT relative); bound 1e-6
    of the rise T - T_coil0."""
    temps = ThermalOptions(enabled=True, C_th=0.05, T_mover=300.0)
    times = [0.01, 0.1]
    cs = run_cs("takeoff", 1e-6, times, temps=temps)
    me = run_me("takeoff", 1e-10, times, temps=temps)
    rise = np.abs(cs["T"][-1] - temps.T_coil0).max()
    assert rise > 1.0
    assert np.abs(np.subtract(me["T"], cs["T"])).max() <= 1e-6 * rise


# --- the current loop: coil currents as states, the PI at time events ---------------------
L_COIL = 1.5e-3       # [H] the current loop's coil (tests/test_enumerations.py's)
LOOP = {"amplifier": "current_loop", "inductance": L_COIL}
EPS = np.finfo(float).eps


def test_loop_period_pieces_equal_the_cs_plant():
    """The CS plant's loop period (plant.Plant._step_loop), piece by piece, against the ME
    plant given the same state at the period's start (sensing gain, offset and noise on; the
    mover flying, z free):
    - the PI at the time event: the same voltage, integrator and next noise, bit for bit (the
      same CurrentLoop.control on the same sensed current, the draws in the same order);
    - where the two coincide, the mover with the period's mean current i_m held: one RK4 step
      over the ME right-hand side's mover rows (coil currents i_m) is the CS mover's step, bit
      for bit;
    - the coils: the CS step is the trapezoidal rule on the ME's di/dt (e and u held), to
      rounding: the residual within 16 eps of the magnitudes it is a difference of (A =
      Lm/dt + R/2 is diagonally dominant: condition number ~1)."""
    opts = dict(LOOP, h_max=1e-5, loop=LoopOptions(gain_err=0.02, offset_err=0.01,
                                                    noise_rms=0.005))
    body, q0 = Body.from_params(PAPER), [0, 0, 0.8e-3, 0, 0, 0]
    cs, me = Plant(PAPER, body, q0, **opts), PlantME(Plant(PAPER, body, q0, **opts), 1e-5)
    cur, P = lift_currents(0.8e-3) * 1.01, 1e-5
    assert me.period == P
    for k in range(200):
        q, qd, i0 = cs.mover.q.copy(), cs.mover.qd.copy(), cs.loop.i.copy()
        me.x = [*q, *qd, *cs.T, *i0]
        me.time, me.i_cmd = k * P, cur.tolist()
        _, emf = me._coil_outputs()
        me.event_update()
        cs.step(cur, P)
        assert me.u == cs.loop.u.tolist() and np.array_equal(me.loop.x, cs.loop.x), k
        assert np.array_equal(me.loop.noise, cs.loop.noise)
        i1 = cs.loop.i
        # the mover with i_m held: RK4 on the ME rows
        me.x[24:] = (0.5 * (i0 + i1)).tolist()
        y0, ks = [*q, *qd], []
        for c in (0.0, 0.5, 0.5, 1.0):
            me.x[:12] = [y0[j] + (c * P) * ks[-1][j] for j in range(12)] if ks else y0
            ks.append(me.derivatives()[:12])
        y = [y0[j] + (P / 6) * (ks[0][j] + 2 * ks[1][j] + 2 * ks[2][j] + ks[3][j])
             for j in range(12)]
        assert y == [*cs.mover.q, *cs.mover.qd], k
        # the coils: i1 - i0 = dt/2 (f(i0) + f(i1))
        R, u, Linv = [PAPER.R] * 12, cs.loop.u.tolist(), me._Linv
        f0, f1 = (np.array(current_rate(Linv, i, u, emf, R)) for i in (i0, i1))
        residual = (i1 - i0) - P / 2 * (f0 + f1)
        scale = np.abs(i0) + np.abs(i1) + P / 2 * (np.abs(f0) + np.abs(f1))
        assert np.all(np.abs(residual) <= 16 * EPS * scale), k
    assert 0 < cs.mover.q[2] < 0.8e-3 and np.abs(cs.loop.i).max() > 1.0   # flying, driven


def test_refusals_say_why():
    """Model Exchange takes what has a right-hand side; the rest is refused with the reason
    (the FMU's message is plant_me.c's, the same text)."""
    body = Body.from_params(PAPER)
    with pytest.raises(ValueError, match="with amplifier = 'ideal' in Model Exchange"):
        PlantME(Plant(PAPER, body, [0] * 6, inductance=L_COIL), 1e-5)
    mass = Body.from_params(PAPER, free=(True,) * 6, com=(0.0, 0.0, 0.01))
    friction = Body.from_params(PAPER, free=(True, True, True, False, False, False),
                                mu_static=0.3, mu_kinetic=0.2)
    for body_ in (mass, friction):
        mv = Plant(PAPER, body_, [0] * 6).mover
        assert mv.mass or mv.friction              # the option is on
        with pytest.raises(ValueError, match="no plain right-hand side"):
            PlantME(Plant(PAPER, body_, [0] * 6, **LOOP), 1e-5)
    PlantME(Plant(PAPER, body, [0] * 6, **LOOP, M_adjacent=-2.8e-4, M_units=True), 1e-5)


# --- the C mirror (models/native/src/plant_me.c): bit for bit -------------------------------
ROW = N_STATES + 34     # the fixed-step driver's columns


def fixed_options(amp_err=0.0, per_coil=0, seed=0, thermal=0, C_th=21.43, sample=1e-5,
                  T_magnet0=293.15, drift=0.0, loop=0, L=0.0, gain_err=0.0, offset_err=0.0,
                  noise_rms=0.0, M_adjacent=0.0, M_units=0, loop_rate=100e3) -> tuple:
    """The driver's opt vector (tests/native_physics/plant_me.c)."""
    return (amp_err, per_coil, seed, thermal, C_th, sample, T_magnet0, drift, loop, L,
            gain_err, offset_err, noise_rms, M_adjacent, M_units, loop_rate)


def fixed_plant(free, restitution, q0, opt) -> Plant:
    amp_err, per_coil, seed, therm, C_th, _, T_m0, drift, loop, L, g, o, n, M1, Mu, f = opt
    return Plant(PAPER, Body.from_params(PAPER, free=free, restitution=restitution), q0,
                 amp_err=amp_err, amp_per_coil=bool(per_coil), seed=int(seed),
                 temps=ThermalOptions(enabled=bool(therm), C_th=C_th, T_magnet0=T_m0,
                                      T_magnet_drift=drift),
                 amplifier="current_loop" if loop else "ideal", inductance=L, M_adjacent=M1,
                 M_units=bool(Mu), loop=LoopOptions(loop_rate=f, gain_err=g, offset_err=o,
                                                    noise_rms=n))


def run_fixed_python(free, restitution, q0, opt, currents, h) -> np.ndarray:
    """tests/native_physics/plant_me.c's driver: RK4 on the ME derivatives, an event update
    after every step (ROW columns: x, resting, v_impact, indicators, u, i, wrench)."""
    me = PlantME(fixed_plant(free, restitution, q0, opt), opt[5])
    me.i_cmd = currents[0].tolist()
    me.event_update()
    out = np.zeros((len(currents), ROW))
    for k, cur in enumerate(currents):
        me.i_cmd = cur.tolist()
        x0, t0, ks = list(me.x), me.time, [me.derivatives()]
        for c in (0.5, 0.5, 1.0):
            me.x = [x0[j] + (c * h) * ks[-1][j] for j in range(N_STATES)]
            me.time = t0 + c * h
            ks.append(me.derivatives())
        k1, k2, k3, k4 = ks
        me.x = [x0[j] + (h / 6) * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j])
                for j in range(N_STATES)]
        me.time = (k + 1) * h
        if k + 1 < len(currents):
            me.i_cmd = currents[k + 1].tolist()      # the inputs at the event's time
        me.event_update()
        o = me.outputs()
        out[k] = [*me.x, me.resting, me.v_impact, *me.indicators(), *o["u"], *o["i"],
                  *o["wrench"]]
    return out


FIXED = {   # free, restitution, q0, opt (fixed_options), currents, h
    "takeoff": ((False, False, True, False, False, False), 0.0, [0, 0, 0, 0, 0, 0],
                fixed_options(amp_err=0.005, seed=3),
                np.vstack([np.tile(lift_currents(Z_CF), (7600, 1)),
                           np.tile(lift_currents(Z_CE), (400, 1))]), 1e-5),
    "drop_thermal": ((True, True, True, False, False, False), 0.5, [1e-3, -2e-3, 1e-3, 0, 0, 0],
                     fixed_options(0.005, 1, 5, 1, 0.05, 3e-5, 310.0, 50.0),
                     np.vstack([np.tile(lift_currents(0.5e-3), (300, 1)),
                                np.zeros((2700, 12))]), 1e-5),
    "rotating": ((True,) * 6, 0.0, [1e-3, -2e-3, 3e-3, 0.01, -0.02, 0.03],
                 fixed_options(), np.tile(lift_currents(0.8e-3) * 1.01, (60, 1)), 1e-5),
    # the current loop: the paper's takeoff currents with sensing errors, thermal model on
    "loop_takeoff": ((False, False, True, False, False, False), 0.0, [0, 0, 0, 0, 0, 0],
                     fixed_options(seed=4, thermal=1, C_th=0.05, T_magnet0=310.0, drift=50.0,
                                   loop=1, L=1.5e-3, gain_err=0.01, offset_err=0.01,
                                   noise_rms=0.005),
                     np.vstack([np.tile(lift_currents(Z_CF), (1500, 1)),
                                np.tile(lift_currents(Z_CE), (500, 1))]), 1e-5),
    # mutual inductances in and between units, every DOF free
    "loop_coupled": ((True,) * 6, 0.0, [1e-3, -2e-3, 1e-3, 0.01, -0.02, 0.03],
                     fixed_options(loop=1, L=1.5e-3, M_adjacent=-2.8e-4, M_units=1,
                                   noise_rms=0.005),
                     np.tile(lift_currents(0.8e-3) * 1.01, (100, 1)), 1e-5),
}


@pytest.mark.parametrize("case", FIXED)
def test_c_me_equals_python(physics_lib, case):
    """The same fixed-step driver over plant_me.c and maglev.plant_me: every state, event and
    output bit for bit (the C mirror's rule: the same operations in the same order)."""
    import ctypes

    from helpers import arr, msgbuf, ptr, pvec
    free, e, q0, opt, currents, h = FIXED[case]
    out = np.zeros((len(currents), ROW))
    m = msgbuf()
    rc = physics_lib.t_plant_me_run(ptr(pvec()), (ctypes.c_int * 6)(*free), ctypes.c_double(e),
                                    ptr(arr(q0)), ptr(arr(opt)), ptr(arr(currents)),
                                    len(currents), ctypes.c_double(h), ptr(out), m)
    assert rc == 0, m.value
    py = run_fixed_python(free, e, q0, opt, currents, h)
    d = np.abs(out - py)
    k, j = np.unravel_index(d.argmax(), d.shape)
    assert np.array_equal(out, py), f"step {k}, column {j}: {out[k, j]!r} vs {py[k, j]!r}"
    if case == "drop_thermal":
        assert py[:, N_STATES + 1].max() > 0.1   # it bounced (at step ends: no rest, the
        # chatter of an event found one step late; the event-located runs above come to rest)
    if case == "takeoff":
        assert py[-1, 2] > 0.9 * Z_CE
    if case.startswith("loop"):                  # the currents are states and move
        assert np.abs(py[-1, 24:36]).max() > 1.0 and py[-1, 8] != 0.0


# --- the FMU (models/build_native_me.py) through fmpy's Model Exchange simulation ----------
NOMINAL_Z, NOMINAL_V = 1e-3, 1e-2     # the FMU's state nominals (CVode's atol = rtol x these)


_BUILT: dict[int, str] = {}      # once per test run (also for test_plant_me_win64)


def built_me(tmp_path_factory, fmi_version: int) -> str:
    from conftest import built_once

    from models.build_native_me import NAME, build_me
    if fmi_version not in _BUILT:
        dest = built_once(tmp_path_factory, f"fmus_native{'' if fmi_version == 2 else 3}_me",
                          lambda d: build_me(d, log=lambda *a: None, fmi_version=fmi_version))
        _BUILT[fmi_version] = str(dest / f"{NAME}.fmu")
    return _BUILT[fmi_version]


@pytest.fixture(scope="module")
def me_fmu(tmp_path_factory) -> str:
    """MaglevPlanarMotorME.fmu, FMI 2"""
    return built_me(tmp_path_factory, 2)


@pytest.fixture(scope="module")
def me3_fmu(tmp_path_factory) -> str:
    """MaglevPlanarMotorME.fmu, FMI 3"""
    return built_me(tmp_path_factory, 3)


def input_signal(profile, switches, stop) -> np.ndarray:
    """fmpy's input table of a piecewise constant current profile (a switch: two rows at its
    time, which fmpy takes as an input event)."""
    from models.interface import COILS
    rows = [(0.0, *profile(0.0))]
    for s in switches:
        rows += [(s, *profile(s - 1e-9)), (s, *profile(s))]
    rows.append((stop, *profile(stop)))
    return np.array(rows, dtype=[("time", float)] + [(f"i_{c}", float) for c in COILS])


def run_fmpy(fmu: str, case: str, rtol: float, stop=None, outputs=(), **start) -> np.ndarray:
    from fmpy import simulate_fmu
    z0, e, profile, switches, stop_case = CASES[case]
    stop = stop or stop_case
    return simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode", stop_time=stop,
                        relative_tolerance=rtol, output_interval=1e-3,
                        start_values={"z0": z0, "restitution": e, "amp_err": 0.0, **start},
                        input=input_signal(profile, [s for s in switches if s < stop], stop),
                        output=["z", "vz", "v_impact", "contact", *outputs])


def at(result, times, name) -> np.ndarray:
    t = result["time"]
    return np.array([result[name][np.flatnonzero(np.isclose(t, tt, rtol=0, atol=1e-12))[-1]]
                     for tt in times])


def test_fmus_validate_and_declare_model_exchange(me_fmu, me3_fmu):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    for fmu in (me_fmu, me3_fmu):
        assert validate_fmu(fmu) == []
        md = read_model_description(fmu)
        assert md.modelExchange is not None and md.coSimulation is None
        assert md.numberOfContinuousStates == N_STATES and md.numberOfEventIndicators == 2
        states = [d.variable.derivative.name for d in md.derivatives]
        assert states[:7] == ["x", "y", "z", "roll", "pitch", "yaw", "qd_x"] and \
            states[23:25] == ["T_D3", "i_coil_A1"] and states[-1] == "i_coil_D3"


@pytest.mark.parametrize("case", [*CASES, "loop"])
def test_fmi3_me_equals_fmi2_me(me_fmu, me3_fmu, case):
    """The same model file, the same ME core under both versions' signatures: fmpy's CVode
    runs give the same bits (loop: the takeoff's first 10 ms with the current loop, 1000 time
    events)."""
    loop = {"stop": 0.01, "outputs": ["i_meas_A2"], "L_coil": L_COIL,
            "amplifier": AMPLIFIERS.index("current_loop") + 1}
    a, b = (run_fmpy(fmu, "takeoff", 1e-8, **loop) if case == "loop"
            else run_fmpy(fmu, case, 1e-8) for fmu in (me_fmu, me3_fmu))
    names = ["time", "z", "vz", "v_impact", "contact"] + (loop["outputs"] if case == "loop"
                                                          else [])
    for name in names:
        assert np.array_equal(a[name], b[name]), name


@pytest.mark.parametrize("case", CASES)
def test_fmpy_cvode_equals_cs_plant(me_fmu, case):
    """fmpy's CVode (BDF) at rtol 1e-8 against the CS plant at 1 us, every 1 ms. CVode's
    absolute tolerance is rtol x the nominals (1 mm, 10 mm/s). Bounds: z within 100 rtol z_ce
    (measured 31 on the takeoff, 8.5 on the drop), v_z within 100 rtol v_max (measured 52 on
    the takeoff; 22, 38 with the 24 states before the coil currents: the WRMS error test over
    36 states lets each sqrt(36/24) more), except where the drop's last bounces are lower than
    the solver resolves: there the ME mover rests at an impact speed of about sqrt(2 g atol_z)
    while the CS one bounces on to REST_SPEED, so v_z within 2 sqrt(2 g rtol NOMINAL_Z)
    (measured 2.8e-7 m/s of 2.8e-5); the first touchdown's speed sqrt(2 g z0) within 100 rtol
    of it."""
    rtol = 1e-8
    times = [k * 1e-3 for k in range(1, round(CASES[case][4] / 1e-3) + 1)]
    cs, r = run_cs(case, 1e-6, times), run_fmpy(me_fmu, case, rtol)
    z, vz = at(r, times, "z"), at(r, times, "vz")
    assert np.abs(z - cs["z"]).max() <= 100 * rtol * Z_CE
    if case == "takeoff":
        v_max = float(strategy.rise_speed(Z_CE / 2, Z_CE, PAPER.tau, PAPER.g))
        assert np.abs(vz - cs["vz"]).max() <= 100 * rtol * v_max
        assert z[-1] == pytest.approx(Z_CE, rel=1e-3)
    else:
        v0 = math.sqrt(2 * PAPER.g * 1e-3)
        assert np.abs(vz - cs["vz"]).max() <= max(100 * rtol * v0,
                                                  2 * math.sqrt(2 * PAPER.g * rtol * NOMINAL_Z))
        assert at(r, [0.02], "v_impact")[0] == pytest.approx(v0, rel=100 * rtol)
        assert at(r, [times[-1]], "contact")[0] and z[-1] == 0.0 == cs["z"][-1]


def test_fmpy_amplifier_error_at_time_events(me_fmu):
    """amp_err = 0.5 %: the ME FMU draws the error at time events every amp_sample = 10 us,
    the k-th draw the CS plant's k-th doStep's (10 us steps, internal steps of 1 us): 10 ms of
    the takeoff. CVode restarts at each of the N = 1000 events, so its error grows ~ N atol:
    bounds 20 N atol (atol = rtol x nominal) on z and on v_z (measured 4.8 N atol on z, 9.7
    N atol on v_z at rtol 1e-10, deterministic; 5.0 and 10.2 with the 24 states before the
    coil currents). On z that is ~5 atol per restart, linear in the events: CVode's error test
    bounds the WRMS norm over the 36 states, which lets one state reach sqrt(36) = 6 times its
    tolerance. v_z's grows ~ t^2: the z error acting through the force's z dependence,
    kappa g T / 2 = 17 /s times the z error (measured 20 /s). The errors matter: without them
    z differs by 56 times more."""
    rtol, n = 1e-10, 1000
    times = [k * 1e-3 for k in range(1, 11)]
    r = run_fmpy(me_fmu, "takeoff", rtol, stop=0.01, amp_err=0.005)
    pl = Plant(PAPER, Body.from_params(PAPER), [0] * 6, amp_err=0.005, h_max=1e-6)
    z, vz = [], []
    for k in range(n):
        pl.step(takeoff_currents(k * 1e-5), 1e-5)
        if (k + 1) % 100 == 0:
            z.append(pl.mover.q[2])
            vz.append(pl.mover.qd[2])
    dz = np.abs(at(r, times, "z") - z).max()
    assert dz <= 20 * n * rtol * NOMINAL_Z
    assert np.abs(at(r, times, "vz") - vz).max() <= 20 * n * rtol * NOMINAL_V
    # the errors' effect on z (2.8e-8 m) is 56 times that difference
    assert np.abs(np.array(run_cs("takeoff", 1e-6, times)["z"][:10]) - z).max() > 10 * dz


def test_fmpy_cvode_current_loop_takeoff(me_fmu):
    """amplifier = current_loop (L_coil 1.5 mH, loop_rate 100 kHz, bandwidth 2 kHz): the
    paper's takeoff currents as the PI's commands, fmpy's CVode at rtol 1e-10 against the CS
    plant (internal steps of 1 us), every 1 ms over 0.1 s. The ME FMU's PI acts at time
    events every 10 us, N = 10 000 of them, at each of which CVode restarts: bounds 20 N atol
    on z, v_z and the coil currents (atol = rtol x the nominals 1 mm, 10 mm/s, 1 A), as the
    amplifier-error run's. Measured 2.2 N atol on z, 7 N on v_z. Inside that is the CS plant's
    own error, its loop period integrated by the trapezoidal rule with e and i_m held (the
    ME's di/dt is exact): 6.5e-10 m, 2.6e-8 m/s, 1.2e-6 A (= 0.07 N atol_i) against a
    fixed-step RK4 of the ME right-hand side. The loop matters: without it (the ideal
    amplifier) z differs by 440 times the bound."""
    rtol, stop = 1e-10, 0.1
    n = round(stop * LoopOptions().loop_rate)     # the time events
    times = [k * 1e-3 for k in range(1, 101)]
    cs = run_cs("takeoff", 1e-5, times, h_max=1e-6, **LOOP)
    r = run_fmpy(me_fmu, "takeoff", rtol, stop, outputs=["i_meas_A2"], L_coil=L_COIL,
                 amplifier=AMPLIFIERS.index("current_loop") + 1)    # FMI item values from 1
    bound = 20 * n * rtol
    assert np.abs(at(r, times, "z") - cs["z"]).max() <= bound * NOMINAL_Z
    assert np.abs(at(r, times, "vz") - cs["vz"]).max() <= bound * NOMINAL_V
    i_cs = np.array(cs["i"])[:, 1]
    assert np.abs(at(r, times, "i_meas_A2") - i_cs).max() <= bound * 1.0
    assert cs["z"][-1] == pytest.approx(Z_CE, rel=1e-2) and np.abs(i_cs).min() > 1.0
    ideal = run_cs("takeoff", 1e-5, times, h_max=1e-6)
    assert np.abs(np.subtract(ideal["z"], cs["z"])).max() > 100 * bound * NOMINAL_Z


@pytest.mark.parametrize("version", [2, 3])
def test_outputs_follow_inputs_states_and_time(me_fmu, me3_fmu, version):
    """FMI ME: outputs are functions of the time, the states and the inputs, so a get after
    fmi2SetReal (the coil currents), fmi2SetContinuousStates or fmi2SetTime (FMI 3: the
    fmi3 functions) returns the
    outputs of what was set (each marks them stale; the get refreshes them): bit for bit
    maglev.plant_me's outputs there (the C mirror), the u and i readings with the CS plant's
    offsets (power.reading_offsets, added as the CS FMU adds them). The magnet's K_f drifts
    with time (T_magnet_drift), so that the force depends on t as well."""
    import ctypes

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model
    from fmpy.fmi3 import FMU3Model

    from maglev.noise import STREAMS
    from maglev.power import reading_offsets
    params = {"z0": 0.5e-3, "amp_err": 0.0, "T_magnet0": 310.0, "T_magnet_drift": 50.0,
              "offset_u": 0.01, "offset_i": 0.02, "offset_u_common": 0.003}
    fmu = me_fmu if version == 2 else me3_fmu
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    m = (FMU2Model if version == 2 else FMU3Model)(
        guid=md.guid, unzipDirectory=extract(fmu), instanceName="me",
        modelIdentifier=md.modelExchange.modelIdentifier)
    get, set_ = (m.getReal, m.setReal) if version == 2 else (m.getFloat64, m.setFloat64)
    m.instantiate()
    if version == 2:
        m.setupExperiment(startTime=0.0)
    set_([vr[k] for k in params], list(params.values()))
    m.enterInitializationMode()
    m.exitInitializationMode()
    m.newDiscreteStates() if version == 2 else m.updateDiscreteStates()
    m.enterContinuousTimeMode()
    py = PlantME(Plant(PAPER, Body.from_params(PAPER), [0, 0, 0.5e-3, 0, 0, 0],
                       temps=ThermalOptions(T_magnet0=310.0, T_magnet_drift=50.0)), 1e-5)
    from models.interface import COILS
    names = ["z", "vz", "Fz", *(f"i_meas_{c}" for c in COILS), *(f"u_{c}" for c in COILS)]

    def fmu_outputs():
        return list(get([vr[n] for n in names]))

    off_u, off_i = reading_offsets(12, 0.01, 0.02, 0.003, 0, STREAMS["plant_offset"])

    def py_outputs():
        o = py.outputs()
        return [o["pose"][2], o["twist"][2], o["wrench"][2],
                *(i + d for i, d in zip(o["i"], off_i, strict=True)),
                *(u + d for u, d in zip(o["u"], off_u, strict=True))]

    before = fmu_outputs()
    cur = (lift_currents(0.5e-3) * 1.01).tolist()
    set_([vr[f"i_{c}"] for c in COILS], cur)
    py.i_cmd = cur
    after_inputs = fmu_outputs()
    assert after_inputs == py_outputs() and after_inputs[2] != before[2]
    x = (ctypes.c_double * N_STATES)()
    m.getContinuousStates(x, N_STATES)
    x[2], x[8] = 0.7e-3, 0.01
    m.setContinuousStates(x, N_STATES)
    py.x = list(x)
    after_states = fmu_outputs()
    assert after_states == py_outputs() and after_states[:3] != after_inputs[:3]
    m.setTime(0.02)
    py.time = 0.02
    after_time = fmu_outputs()
    assert after_time == py_outputs() and after_time[2] != after_states[2]
    m.terminate()
    m.freeInstance()


# --- cosim (a co-simulation master): shows both kinds, refuses Model Exchange-only ---------
def test_cosim_info_shows_the_kinds(me_fmu, native_fmus, capsys):
    from cosim.cli import main
    assert main(["info", me_fmu]) == 0
    assert "kinds: model exchange (cosim runs co-simulation only)" in capsys.readouterr().out
    assert main(["info", "--json", me_fmu]) == 0
    assert '"ModelExchange"' in capsys.readouterr().out
    assert main(["info", str(native_fmus["MaglevPlanarMotor"])]) == 0
    assert "  kinds: co-simulation\n" in capsys.readouterr().out


def test_cosim_refuses_a_model_exchange_fmu(me_fmu, me3_fmu, tmp_path, capsys):
    """exit 2 naming the FMU and why (the scenario checks read every FMU first)."""
    import json

    from cosim.cli import main
    for fmu in (me_fmu, me3_fmu):
        sc = tmp_path / "me.json"
        sc.write_text(json.dumps({"format": "1.0", "fmus": {"plant": {"path": fmu}},
                                  "connections": [],
                                  "experiment": {"start": 0.0, "stop": 1e-4, "step": 1e-5,
                                                 "unconnected_inputs": "use-start"}}))
        assert main(["check", str(sc)]) == 2
        err = capsys.readouterr().err
        assert "MaglevPlanarMotorME.fmu is a Model Exchange FMU (no <CoSimulation>)" in err
        assert "cosim is a co-simulation master" in err
