"""The search-coil flux observer and its takeoff/landing controller (maglev.observer,
issue 14): the physics it relies on, the observer against the true state the plant knows,
the identification against the plant's values, the issue's targets on whole runs, and the
C flavour (models/native/src/observer.c) equal to the Python one."""

from __future__ import annotations

import ctypes
import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers import ptr
from tolerances import assert_close_rel, assert_results_close, sum_ulps

from cosim.api import run_scenario
from maglev.commutation import coil_currents
from maglev.controller import HOVERING, LANDED, RISING
from maglev.dynamics import Body
from maglev.observer import (
    AC,
    BD,
    G_PITCH,
    G_ROLL,
    G_YAW,
    HOVER,
    RISE,
    FluxObserver,
    ObserverLogic,
    ObserverSettings,
    Quintic,
    attitude_patterns,
    coil_weights,
    d_current,
    flight_metrics,
    simulate,
)
from maglev.params import PAPER
from maglev.plant import Plant
from maglev.strategy import run_time
from maglev.thermal import T_REF, constant_current_temperature
from maglev.wrench import wrench_matrix

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "observer_takeoff_hover_landing.json"
T_RUN = run_time(1e-3, PAPER.tau, PAPER.g)


# the attitude loops' inductive option with the coils of the realistic plant, 5 % off
INDUCTIVE = {"L_nom": 1.575e-3, "M_adjacent_nom": -2.95e-4, "M_outer_nom": -3.98e-5,
             "T_rate": 2e-3, "coil_thermal": True, "f_att_i": 3.0, "search_Ri": False,
             "search_weights": True}


def settings_vector(s: ObserverSettings) -> np.ndarray:
    return np.array([float(v) for v in s], dtype=float)


# --- the physics the observer relies on ----------------------------------------------------
def test_search_coils_carry_no_current_and_see_only_the_vertical_motion():
    """The lift pattern at x_hat = 0 leaves B and D currentless; sum w_j e_j = 3 K(z) v_z
    for any twist at y = 0 (x anywhere), and off y = 0 only the roll rate adds a term."""
    i = coil_currents(42.0, 0.3e-3, 0.0, 0.0, PAPER.tau, PAPER.K_f0, PAPER.K2, PAPER.K3)
    assert np.all(i[list(BD)] == 0.0)
    rng = np.random.default_rng(3)
    for _ in range(20):
        x, y, z = rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), rng.uniform(0, 2e-3)
        K = 3 * PAPER.K_f0 * math.exp(-PAPER.k * z)
        for yy in (0.0, y):
            _, w = coil_weights(x, yy, PAPER.tau)
            G = wrench_matrix([x, yy, z, 0, 0, 0], PAPER)
            row = np.array(w) @ G.T                                   # per twist
            # 12-term sums, of their |terms| (+4 ulp: K's own exp and products)
            terms = np.abs(np.array(w)) @ np.abs(G).T
            assert_close_rel(row[2], K, sum_ulps(12) + 4, terms[2], "3 K(z)")
            others = [0, 1, 4, 5] if yy else [0, 1, 3, 4, 5]
            assert_close_rel(row[others], np.zeros(len(others)), sum_ulps(12), terms[others],
                             "the other twist components")


def test_attitude_patterns_are_pure_torques_at_any_position():
    """Roll, pitch and yaw patterns (issue 25): each gives G e^{-kz} of its own torque per
    ampere and nothing else at random (x, y, z), so (by reciprocity) the same weights read
    that rate alone; G_ROLL, G_PITCH, G_YAW are the paper geometry's."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        x, y, z = rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), rng.uniform(0, 2e-3)
        G = wrench_matrix([x, y, z, 0, 0, 0], PAPER)
        f = math.exp(-PAPER.k * z)
        for axis, (P, g) in enumerate(zip(attitude_patterns(x, y, PAPER.tau),
                                          (G_ROLL, G_PITCH, G_YAW), strict=True)):
            w = G @ np.array(P)
            terms = np.abs(G) @ np.abs(np.array(P))
            expect = np.zeros(6)
            expect[3 + axis] = g * f
            # 12-term sums (+4 ulp: e^{-kz} and products) of their |terms|; the constants
            # are printed to 8 digits (1e-7 of G)
            assert_close_rel(np.delete(w, 3 + axis), np.zeros(5), sum_ulps(12),
                             np.delete(terms, 3 + axis), "the other wrench components")
            assert abs(w[3 + axis] - g * f) <= 1e-7 * abs(g)


def test_coil_thermal_model_follows_the_exact_temperature():
    """coil_thermal: the controller's model of the coils (one sample of the lumped model with
    the Joule heat of the currents read) against thermal.constant_current_temperature, the
    exact T(t) of dT/dt = (R(T) I^2 - (T - T_mover)/R_th) / C_th, for coils started 5 K above
    the mover and carrying 0..4 A for 1 s. The sample holds R(T) from its start (explicit in
    the heat), an O(h) error: h x (d ln R / dT) R I^2 R_th / (R_th C_th) x Delta T ~ 1e-5 s x
    5e-3 /s x 5 K ~ 3e-7 K, against the 1e-6 K bound."""
    s = ObserverSettings(attitude=True, coil_thermal=True)
    logic = ObserverLogic(s)
    T0 = s.T_mover + 5.0
    logic.T_dx, logic.th_known = T0 - s.T_mover, True
    logic.R_coil = [s.R_nom * (1.0 + s.alpha_R * (T0 - T_REF))] * 12
    I = [j / 3.0 for j in range(12)]
    h, n = 1e-5, 100000
    for _ in range(n):
        logic._coil_temperatures(I, h)
    for j in range(12):
        T = float(constant_current_temperature(n * h, I[j], s.R_nom, s.alpha_R, T0, s.T_mover,
                                               s.C_th, s.R_th))
        T_model = T_REF + (logic.R_coil[j] / s.R_nom - 1.0) / s.alpha_R
        assert abs(T_model - T) <= 1e-6


def test_lift_weights_give_the_lift_of_any_currents():
    """F_z = 3 K(z) i_d with i_d = sum_{A,C} c_j i_j / 3, for arbitrary lift-coil currents."""
    rng = np.random.default_rng(4)
    for _ in range(20):
        x, z = rng.uniform(-0.03, 0.03), rng.uniform(0, 2e-3)
        c, _ = coil_weights(x, 0.0, PAPER.tau)
        i = np.zeros(12)
        i[list(AC)] = rng.uniform(-4, 4, 6)
        G = wrench_matrix([x, 0, z, 0, 0, 0], PAPER)
        F_z = (G @ i)[2]
        expect = 3 * PAPER.K_f0 * math.exp(-PAPER.k * z) * d_current(i.tolist(), c)
        # two 12-term sums (+4 ulp: K's exp and products), of their |terms|
        assert_close_rel(F_z, expect, sum_ulps(12) + 4, np.abs(G[2]) @ np.abs(i), "F_z")


def test_flux_observer_inverts_the_search_coil_voltages():
    """Voltages of the plant's own back-EMF model along a 1 mm rise in 0.1 s: the
    trapezoidal flux integral's error is h^2/12 int |d2e/dt2| dt ~ 2e-10 V s, i.e. ~1e-11 m;
    the speed is the instantaneous EMF over 3 K e^{-k z_hat}, so it carries only that
    height error: |v| k dz <= 16 mm/s x 178 /m x 1e-11 m ~ 3e-11 m/s."""
    h, T = 1e-5, 0.1
    _, w = coil_weights(0.0, 0.0, PAPER.tau)
    ob = FluxObserver(PAPER.tau, PAPER.K_f0, PAPER.R, w)
    worst_z = worst_v = 0.0
    for k in range(int(T / h) + 1):
        t = k * h
        z = 0.5e-3 * (1 - math.cos(math.pi * t / T))
        v = 0.5e-3 * math.pi / T * math.sin(math.pi * t / T)
        e = wrench_matrix([0, 0, z, 0, 0, 0], PAPER).T @ np.array([0, 0, v, 0, 0, 0])
        ob.update(e.tolist(), [0.0] * 12, h)
        worst_z = max(worst_z, abs(ob.z_hat() - z))
        worst_v = max(worst_v, abs(ob.v_hat() - v))
    # physics (the trapezoid's error), 10x and 3x the bounds above: 1e-7 of the 1 mm rise
    # and 6e-9 of the 16 mm/s top speed
    assert worst_z <= 1e-7 * 1e-3
    assert worst_v <= 6e-9 * 16e-3


def test_quintic_meets_its_ends_in_both_flavours(physics_lib):
    q = Quintic(2e-6, 3e-4, 1e-3, -2e-4, 0.06)
    assert q.at(0.0) == (2e-6, 3e-4, 0.0)       # exact: s = 0 leaves z0, v0 and 0
    # at s = T the polynomial's terms cancel (~30x z1): a few roundings per term and in the
    # coefficients, 32 ulp of the sum of |terms| of z, v and a
    T, c = 0.06, np.abs([q.c3, q.c4, q.c5])
    terms = [2e-6 + T * 3e-4 + c @ [T**3, T**4, T**5], 3e-4 + c @ [3 * T**2, 4 * T**3, 5 * T**4],
             c @ [6 * T, 12 * T**2, 20 * T**3]]
    assert_close_rel(q.at(T), (1e-3, -2e-4, 0.0), 32, terms, "the quintic's end")
    assert q.at(1.0) == q.at(0.06) and q.at(-1.0) == q.at(0.0)      # clamped
    s = np.linspace(-0.01, 0.07, 81)
    out = np.zeros((81, 3))
    physics_lib.t_quintic(ctypes.c_double(2e-6), ctypes.c_double(3e-4), ctypes.c_double(1e-3),
                          ctypes.c_double(-2e-4), ctypes.c_double(0.06), ptr(s), 81, ptr(out))
    assert np.array_equal(out, np.array([q.at(x) for x in s]))


# --- refusals ---------------------------------------------------------------------------------
@pytest.mark.parametrize("change, text", [
    ({"z_ce": 0.0}, "parameter z_ce = 0.0 must be a finite number > 0"),
    ({"f_bw": -1.0}, "parameter f_bw = -1.0 must be a finite number > 0"),
    ({"meas_err": -0.1}, "parameter meas_err = -0.1 must be a finite number >= 0"),
    ({"K_f0": 0.0}, "parameter K_f0 = 0.0 must be finite and non-zero"),
    ({"x_hat": math.inf}, "parameter x_hat = inf is not a finite number"),
    ({"z_approach": 2e-3}, "parameter z_approach = 0.002 must be smaller than z_ce = 0.001"),
    ({"ramp_end": 0.99}, "parameters ramp_start = 0.95 and ramp_end = 0.99 must bracket 1"),
    ({"z_lift": 2e-5}, "parameter z_lift = 2e-05 must be smaller than z_approach = 1e-05"),
    ({"T_id": 0.1}, "parameter T_id = 0.1 must be smaller than T_rise = 0.06"),
    ({"meas_err": 1.0}, "parameter meas_err = 1.0 must be smaller than 1"),
    ({"adc_bits": 40}, "parameter adc_bits = 40 must be an integer in [0, 32]"),
    ({"adc_fs_u": 0.0}, "parameter adc_fs_u = 0.0 must be a finite number > 0"),
    ({"adc_noise": -1.0}, "parameter adc_noise = -1.0 must be a finite number >= 0"),
])
def test_bad_parameters_are_refused_alike_in_both_flavours(physics_lib, change, text):
    s = ObserverSettings()._replace(**change)
    with pytest.raises(ValueError, match=None) as e:
        ObserverLogic(s)
    assert text in str(e.value)
    msg = ctypes.create_string_buffer(1024)
    assert physics_lib.t_observer_check(ptr(settings_vector(s)), msg) == 1
    assert text in msg.value.decode()
    assert physics_lib.t_observer_check(ptr(settings_vector(ObserverSettings())), msg) == 0


# --- the observer and the identification against the plant ------------------------------
@pytest.fixture(scope="module")
def off_nominal_run():
    """One closed loop in Python with the paper's errors (0.5 % amplifier, 0.1 % on every
    reading) and a plant off the controller's nominal values: K_f0 +1 %, R +2 %. Shortened
    timeline (0.3 s hover); every sample recorded."""
    plant_params = PAPER.with_(K_f0=1.01 * PAPER.K_f0, R=1.02 * PAPER.R)
    plant = Plant(plant_params, Body.from_params(plant_params), np.zeros(6), amp_err=0.005,
                  seed=5)
    logic = ObserverLogic(ObserverSettings(seed=6))
    t_up = 0.15
    t_down = t_up + T_RUN + 0.3
    rec = simulate(logic, plant, t_down + 0.15, 1e-5, t_up, t_down)
    return plant_params, rec, t_up, t_down


def test_identification_finds_the_plants_values(off_nominal_run):
    """R from u/i at rest: 0.1 % zero-mean reading errors averaged over ~6e4 products leave
    ~1e-5; K_f0 from the in-flight window and the hover refinement: 0.5 % amplifier error
    averaged over 0.3 s of hover leaves ~1e-5 (bound 1e-4, the size that would move the
    hover by 0.1 um)."""
    p, rec, _, _ = off_nominal_run
    assert rec["R_hat"][-1] == pytest.approx(p.R, rel=1e-5)
    assert rec["K_hat"][-1] == pytest.approx(p.K_f0, rel=1e-4)
    # before identification the controller held the nominal values
    assert rec["K_hat"][0] == PAPER.K_f0 and rec["R_hat"][0] == PAPER.R


def test_observer_tracks_the_true_height_and_speed_in_flight(off_nominal_run):
    """z_hat and v_hat at sample k come from the voltages the plant output at k-1 (row k-1 of
    the record). Bounds: the height error is the K_hat scale error times z (<= 1e-4 x 1 mm
    after the in-flight window, ~5e-4 x its height before it, when z < 0.1 mm) plus the
    random walk of the 0.1 % reading errors (~1e-3 x 1/sqrt(6 N) of the flux): <= 0.2 um.
    The speed is s / (3 K_hat e^{-k z_hat}) from one sample: its relative error is at most
    the reading error of that sample (s = sum w_j^2 e_j (1 + eps_j) with sum w_j^2 = 3:
    <= meas_err = 1e-3) plus the K_hat scale error (<= 5e-4 before the in-flight window):
    |v_hat - v| <= 1.5e-3 |v| (+ 1 nm/s for rounding)."""
    _, rec, t_up, _ = off_nominal_run
    ph = rec["phase"][1:]
    flight = (ph != 0) & (ph != 1) & (rec["contact"][:-1] == 0)
    dz = (rec["z_hat"][1:] - rec["z"][:-1])[flight]
    dv = (rec["v_hat"][1:] - rec["vz"][:-1])[flight]
    assert flight.sum() > 0.4 / 1e-5
    assert np.max(np.abs(dz)) <= 0.2e-6, np.max(np.abs(dz))
    v = rec["vz"][:-1][flight]
    assert np.all(np.abs(dv) <= 1.5e-3 * np.abs(v) + 1e-9), np.max(np.abs(dv) / np.abs(v))
    assert np.max(np.abs(dv)) <= 50e-6            # 1.5e-3 of the largest speed, 31 mm/s
    hover = ph == HOVER
    assert np.max(np.abs(dz[hover[flight]])) <= 0.05e-6   # K_hat refined: ~1e-5 x 1 mm


def test_off_nominal_run_meets_the_targets(off_nominal_run):
    _, rec, t_up, t_down = off_nominal_run
    m = flight_metrics(rec["t"], rec["z"], rec["mode"], rec["v_impact"], 1e-3, t_up,
                       1.5 * T_RUN)
    assert m.landed
    assert m.touchdown_speed <= 0.5e-3
    assert m.hover_dev <= 0.5e-6
    assert m.takeoff_time <= 1.5 * T_RUN
    modes = rec["mode"]
    assert {LANDED, RISING, HOVERING} <= set(modes.astype(int).tolist())
    assert rec["phase"][int(round((t_up + 0.01) / 1e-5))] == RISE


@pytest.mark.parametrize("option", ["none", "attitude", "stage", "position", "inductive"])
def test_c_logic_equals_python_on_the_same_inputs(physics_lib, option):
    """Both logics fed the same recorded voltages and currents (a closed loop of the Python
    flavour through a whole takeoff; reading errors and a 16-bit ADC with 1 LSB rms noise
    on): every output equal, the currents to rounding (the commutation's cos is numpy's in
    Python, libm's in C: a few ulps). With the attitude loops and the stillness wait on,
    the voltages read carry a made-up attitude EMF (mV sines per coil of A and C, and
    opposite ones on B and D, which the height's sum over B and D does not see) on top of
    the held plant's, so that the attitude currents are not only noise. The stage's set
    (attitude, mass identified, per-channel offsets calibrated at rest) reaches the
    calibration, the solve, the corrective rise and the hover refinement. With the position
    as an input, the sensors' (x, y) moves by +-1 mm every sample (weights, patterns and the
    commutation recomputed). With the inductive option the plant's coils have L and M (the
    ideal amplifier's L di/dt), the attitude rates are low-passed and each coil's R comes
    from the thermal model."""
    attitude = option != "none"
    extra = {"attitude": {"attitude": True, "t_still": 2e-3},
             "stage": {"attitude": True, "t_still": 5e-3, "identify_mass": True,
                       "ramp_start": 0.8, "ramp_rate": 3.0, "ramp_end": 1.25,
                       "offset_u": 2e-3, "offset_i": 1e-3, "T_cal": 5e-3},
             "position": {"attitude": True},
             "inductive": {"attitude": True, "t_still": 2e-3, **INDUCTIVE}}.get(option, {})
    s = ObserverSettings(seed=3, adc_bits=16, adc_noise=1.0, **extra)
    coils = {"inductance": 1.5e-3, "M_adjacent": -2.81e-4, "M_outer": -3.79e-5}
    plant = Plant(PAPER, Body.from_params(PAPER), np.zeros(6), amp_err=0.005, seed=4,
                  **(coils if option == "inductive" else {}))
    logic = ObserverLogic(s)
    n, h, k_up = (38000 if option == "stage" else 35000), 1e-5, 17000
    u = np.zeros((n, 12))
    i = np.zeros((n, 12))
    lev = np.zeros(n, dtype=np.int32)
    py = np.zeros((n, 20))
    xy = np.zeros((n, 2))
    if option == "position":
        xy[:, 0] = 1e-3 * np.sin(np.arange(n) * (2 * math.pi * h * 3.0))
        xy[:, 1] = 0.5e-3 * np.cos(np.arange(n) * (2 * math.pi * h * 2.0))
    wave = [2 * math.pi * (5.0 + j) for j in range(9)]
    for k in range(n):
        u[k], i[k], lev[k] = plant.u, plant.i, k >= k_up
        if option == "position":
            logic.set_position(float(xy[k, 0]), float(xy[k, 1]))
        if attitude:
            e = [2e-3 * math.sin(wave[j] * k * h + j) for j in range(9)]
            u[k] += e[0:3] + e[6:9] + e[3:6] + [-v for v in e[6:9]]
        py[k, 0] = logic.update(k * h, u[k].tolist(), i[k].tolist(), bool(lev[k]), h)
        py[k, 1:8] = (logic.phase, logic.z, logic.v, logic.F, logic.obs.K_hat,
                      logic.obs.R_hat, logic.z_ref)
        py[k, 8:] = logic.currents()
        plant.step(logic.currents(), h)
    if option == "stage":   # ramp, the identification flight's rise, solve, hover refining
        assert set(py[:, 1].astype(int).tolist()) >= {1, 2, 3}
        assert logic.calibrated and logic.cal[0] != 0.0
        assert logic.mw_done and logic.w3_on and logic.w3[2] > s.T_mass
    else:
        assert set(py[:, 1].astype(int).tolist()) >= {0, 1, 2, 5, 6}   # ramp, hop, rise
    t = np.arange(n) * h
    out = np.zeros((n, 20))
    msg = ctypes.create_string_buffer(1024)
    assert physics_lib.t_observer_run(ptr(settings_vector(s)), n, ptr(t), ptr(u), ptr(i),
                                      lev.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
                                      ptr(xy) if option == "position" else None,
                                      ctypes.c_double(h), ptr(out), msg) == 0
    # exact: the logic's state and commands run on Python floats and libm in both
    assert np.array_equal(out[:, :8], py[:, :8])
    # the currents I cos(k x + phase): numpy's SIMD cos (per CPU) against libm, 1 ulp each,
    # |k x| < 2: 16 ulp of the largest current, as in test_native_physics.py
    assert_close_rel(out[:, 8:], py[:, 8:], 16, np.abs(py[:, 8:]).max(), "currents")


# --- whole runs through cosim -------------------------------------------------------------------
def scenario_doc(**sets) -> dict:
    doc = json.loads(SCENARIO.read_text())
    doc["outputs"]["plots"] = []
    for name, value in sets.items():
        inst, var = name.split(".")
        doc["fmus"][inst].setdefault("parameters", {})[var] = value
    return doc


def test_native_runs_meet_the_first_targets_on_five_seeds(native_fmus):
    """The issue's first target set under the paper's error model, per run: touchdown <=
    0.5 mm/s, hover within +-0.5 um of z_ce from 1.5 t_run after the command, takeoff to
    +-5 um within 1.5 t_run (the sweep in docs/observer.md does 100 seeds)."""
    from validation.observer_metrics import observer

    fmu_dir = next(iter(native_fmus.values())).parent
    for seed in range(10, 15):
        res = run_scenario(scenario_doc(**{"plant.seed": seed, "controller.seed": 100 + seed}),
                           base_dir=SCENARIO.parent, fmu_dir=fmu_dir, plots=False)
        m = observer(res)
        assert m["landed"] == 1.0, seed
        assert m["touchdown_speed"] <= 0.5e-3, (seed, m)
        assert m["hover_dev"] <= 0.5e-6, (seed, m)
        assert m["takeoff_ratio"] <= 1.5, (seed, m)
        assert m["K_hat"] == pytest.approx(PAPER.K_f0, rel=1e-4)


@pytest.mark.slow
def test_both_flavours_give_the_same_whole_run(python_fmus, native_fmus):
    """The shipped scenario with either flavour: every recorded output within STATE_ULPS /
    STEP_ULPS of its block's scale (tests/tolerances.py; observed: 3e-18 m on z, 4e-13 N on
    49 N of F_z_cmd; the flavours' plants differ by a few ulps, which the controller's gains
    carry into the force)."""
    doc = scenario_doc()
    py = run_scenario(doc, base_dir=SCENARIO.parent,
                      fmu_dir=next(iter(python_fmus.values())).parent, plots=False)
    nat = run_scenario(doc, base_dir=SCENARIO.parent,
                       fmu_dir=next(iter(native_fmus.values())).parent, plots=False)
    assert py.columns == nat.columns and len(py.time) == len(nat.time)
    assert_results_close(nat, py, "native vs pythonfmu")
    assert np.array_equal(py["controller.mode"], nat["controller.mode"])
    assert np.max(py["plant.z"]) > 0.99e-3
