"""The five FMUs of both flavours (pythonfmu and native C): standard-clean, each alone equal
to src/maglev, robust in a host."""

import math
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from helpers import Host, choice_values
from tolerances import EPS, STATE_ULPS, STEP_ULPS, assert_close_rel, assert_results_close, sum_ulps

from maglev import electrics
from maglev.commutation import coil_currents
from maglev.dynamics import Body, Mover
from maglev.params import PAPER, PAPER_SCENARIO
from maglev.strategy import false_gap, max_power, run_time
from models import build, build_native
from models.build import MODELS

COILS = [f"{u}{j}" for u in "ABCD" for j in (1, 2, 3)]
LIFT = COILS[0:3] + COILS[6:9]


@pytest.fixture(scope="module", params=["python", "native"])
def flavour(request):
    return request.param


@pytest.fixture(scope="module")
def fmus(request, flavour):
    return request.getfixturevalue(f"{flavour}_fmus")


# --- build and model description -------------------------------------------------------

def test_build_is_idempotent(fmus, flavour, tmp_path):
    """A build over built FMUs (copies: the session's folder is shared, read only) keeps them."""
    before = {n: p.read_bytes() for n, p in fmus.items()}
    for p in fmus.values():
        shutil.copy2(p, tmp_path)
    lines = []
    module = build_native if flavour == "native" else build
    module.build_all(tmp_path, log=lines.append)
    assert all(line.endswith("up to date") for line in lines) and len(lines) == len(MODELS)
    assert {n: (tmp_path / p.name).read_bytes() for n, p in fmus.items()} == before


@pytest.mark.parametrize("name", MODELS)
def test_fmpy_validate_finds_no_problem(fmus, name):
    assert validate_fmu(str(fmus[name])) == []


@pytest.mark.parametrize("name", MODELS)
def test_every_variable_has_unit_and_description(fmus, flavour, name):
    with zipfile.ZipFile(fmus[name]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    units = {u.get("name") for u in root.iter("Unit")}
    assert root.find("DefaultExperiment") is not None
    for sv in root.iter("ScalarVariable"):
        assert sv.get("description"), sv.get("name")
        real = sv.find("Real")
        if real is not None:
            assert real.get("unit") in units, sv.get("name")
    cs = root.find("CoSimulation")
    assert cs.get("canBeInstantiatedOnlyOncePerProcess") == "false"
    python = flavour == "python"
    assert cs.get("needsExecutionTool") == str(python).lower()   # Python installation
    assert cs.get("canGetAndSetFMUstate") == str(not python).lower()


@pytest.mark.parametrize("name, inputs, outputs", [
    ("MaglevPlanarMotor", [f"i_{c}" for c in COILS],
     ["x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz"]
     + [f"u_{c}" for c in COILS] + [f"i_meas_{c}" for c in COILS]
     + ["Fx", "Fy", "Fz", "Tx", "Ty", "Tz", "contact", "v_impact"]),
    ("PowerEstimator", [f"u_{c}" for c in LIFT] + [f"i_{c}" for c in LIFT],
     ["P_z", "P_elec", "P_R"]),
    ("FalseGapController", ["P_z", "levitate"],
     [f"i_{c}" for c in COILS] + ["mode", "z_cf", "t_run", "F_z_cmd"]),
    ("DesiredGapController", ["P_z", "levitate"],
     [f"i_{c}" for c in COILS] + ["mode", "z_cf", "t_run", "F_z_cmd"]),
])
def test_port_contract(fmus, name, inputs, outputs):
    md = read_model_description(str(fmus[name]))
    have_in = {v.name for v in md.modelVariables if v.causality == "input"}
    have_out = {v.name for v in md.modelVariables if v.causality == "output"}
    assert have_in == set(inputs)
    assert set(outputs) <= have_out


# --- each FMU alone against src/maglev -----------------------------------------------

def test_plant_alone_equals_mover(fmus):
    z_cf = false_gap(1e-3, PAPER.tau)
    i = coil_currents(PAPER.m * PAPER.g, z_cf, 0, 0, PAPER.tau, PAPER.K_f0, PAPER.K2,
                      PAPER.K3)
    h, n = 1e-5, 2000
    res = simulate_fmu(str(fmus["MaglevPlanarMotor"]), stop_time=n * h, step_size=h,
                       output_interval=h, output=["z", "vz", "Fz", "u_A2", "contact"],
                       start_values={"amp_err": 0.0, **{f"i_{c}": v for c, v in
                                                          zip(COILS, i, strict=True)}})
    mv = Mover(PAPER, Body.from_params(PAPER), np.zeros(6))
    z = [0.0]
    for _ in range(n):
        mv.step(i, h)
        z.append(mv.q[2])
    # same code (native: its C mirror); fmpy's step sizes t_(k+1) - t_k differ from h by up
    # to an ulp of t, which moves z by <= n v_max ulp(t_end), on top of a run's STATE_ULPS
    z = np.array(z)
    dz = STATE_ULPS * EPS * np.abs(z).max() + n * np.abs(res["vz"]).max() * np.spacing(n * h)
    assert np.abs(res["z"] - z).max() <= dz
    W, e = mv.coil_outputs()
    # F_z = K(z) ..: that height error times k, plus STEP_ULPS; u = R i + e: STEP_ULPS
    assert_close_rel(res["Fz"][-1], W[2], STEP_ULPS + PAPER.k * dz / EPS, what="Fz")
    assert_close_rel(res["u_A2"][-1], PAPER.R * i[1] + e[1], STEP_ULPS, what="u_A2")
    assert not res["contact"][-1] and res["contact"][0]


def test_plant_amplifier_error_is_seeded(fmus):
    def run(seed):
        return simulate_fmu(str(fmus["MaglevPlanarMotor"]), stop_time=1e-3, step_size=1e-5,
                            output_interval=1e-5, output=["i_meas_A1"],
                            start_values={"seed": seed, "i_A1": 1.0,
                                          "free_z": False})["i_meas_A1"][1:]
    a, b, c = run(7), run(7), run(8)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.abs(a - 1).max() <= PAPER_SCENARIO.amp_err


def test_estimator_alone_equals_lift_power(fmus):
    rng = np.random.default_rng(5)
    t = np.arange(0, 1e-3 + 1e-9, 1e-4)
    u, i = rng.normal(0, 10, (len(LIFT), len(t))), rng.normal(0, 3, (len(LIFT), len(t)))
    dtype = [("time", float)] + [(f"u_{c}", float) for c in LIFT] + \
        [(f"i_{c}", float) for c in LIFT]
    sig = np.array(list(zip(t, *u, *i, strict=True)), dtype=dtype)
    res = simulate_fmu(str(fmus["PowerEstimator"]), stop_time=1e-3, step_size=1e-4,
                       output_interval=1e-4, input=sig, output=["P_z", "P_elec", "P_R"],
                       start_values=choice_values(fmus["PowerEstimator"],
                                                  {"error_model": "none"}))
    # the output after the step from t_k is computed from the inputs at t_k
    k = np.arange(len(t) - 1)
    P_elec = (u[:, k] * i[:, k]).sum(0)
    P_R = PAPER.R * (i[:, k] ** 2).sum(0)
    # 6- and 12-term sums in other orders (BLAS or C loops vs numpy's), of each row's |terms|
    ui = np.abs(u[:, k] * i[:, k]).sum(0)
    assert_close_rel(res["P_elec"][1:], P_elec, sum_ulps(6), ui, "P_elec")
    assert_close_rel(res["P_z"][1:], P_elec - P_R, sum_ulps(12), ui + P_R, "P_z")


def test_estimator_paper_error_is_relative_and_bounded(fmus):
    sv = choice_values(fmus["PowerEstimator"],
                       {"u_A1": 10.0, "i_A1": 1.0, "error_model": "paper"})
    res = simulate_fmu(str(fmus["PowerEstimator"]), stop_time=2e-3, step_size=1e-5,
                       output_interval=1e-5, output=["P_z"], start_values=sv)
    exact = 10.0 - PAPER.R
    rel = res["P_z"][1:] / exact - 1
    assert np.abs(rel).max() <= PAPER_SCENARIO.power_err
    assert np.abs(rel).max() > 0.5 * PAPER_SCENARIO.power_err    # it is really drawn
    assert abs(rel.mean()) < 2e-4


def test_estimator_sensor_model_and_window(fmus):
    sv = choice_values(fmus["PowerEstimator"],
                       {"u_A1": 10.0, "i_A1": 1.0, "error_model": "sensor", "sigma_u": 0.01,
                        "sigma_i": 0.001, "lsb_u": 0.005, "window": 8, "seed": 3})
    run = lambda: simulate_fmu(str(fmus["PowerEstimator"]), stop_time=2e-3,  # noqa: E731
                               step_size=1e-5, output_interval=1e-5, output=["P_z"],
                               start_values=sv)["P_z"][1:]
    a, b = run(), run()
    assert np.array_equal(a, b)
    exact = 10.0 - PAPER.R
    assert 0 < np.abs(a - exact).max() < 0.2


@pytest.mark.parametrize("z_ce", [0.5e-3, 1e-3, 2e-3, 3e-3])
def test_controller_reports_paper_table(fmus, z_ce):
    # P_zmin 5 mW: the paper's 1 mW fails condition 3 (P_zt = 0.1 % P_zmax) above 1.1 mm
    res = simulate_fmu(str(fmus["FalseGapController"]), stop_time=1e-4, step_size=1e-5,
                       output=["z_cf", "t_run", "P_zmax"],
                       start_values={"z_ce": z_ce, "P_zmin": 0.005})
    assert res["z_cf"][0] == false_gap(z_ce, PAPER.tau)
    # the native flavour integrates Eq 15 by Gauss-Legendre, scipy by adaptive quad: both
    # converge to ~1e-15 relative
    assert res["t_run"][0] == pytest.approx(run_time(z_ce, PAPER.tau, PAPER.g), rel=1e-13)
    assert res["P_zmax"][0] == max_power(z_ce, PAPER.tau, PAPER.m, PAPER.g)


def _controller_run(fmus, name, P_z, stop, lev_off=None):
    """Step a controller with constant P_z and `levitate` true until lev_off."""
    h = 1e-5
    host = Host(fmus[name])
    host.init(P_z=P_z, levitate=True)
    out = {k: [] for k in ("time", "mode", "i_A1", "F_z_cmd")}
    n = int(round(stop / h))
    k_off = n + 1 if lev_off is None else int(round(lev_off / h))
    for k in range(n + 1):
        out["time"].append(k * h)
        out["mode"].append(host.fmu.getInteger([host.vr["mode"].valueReference])[0])
        out["i_A1"].append(host.get("i_A1"))
        out["F_z_cmd"].append(host.get("F_z_cmd"))
        if k == n:
            break
        if k == k_off:
            host.fmu.setBoolean([host.vr["levitate"].valueReference], [False])
        host.fmu.doStep(k * h, h)
    host.fmu.freeInstance()
    return {k: np.array(v) for k, v in out.items()}


@pytest.mark.parametrize("P_z, edge", [(0.0, -1), (1.0, +1)])
def test_controller_window_rule(fmus, P_z, edge):
    # zero power: switch at the window's opening; power never zero: at its closing
    t_run = run_time(1e-3, PAPER.tau, PAPER.g)
    dT = PAPER_SCENARIO.dT_frac * t_run
    res = _controller_run(fmus, "FalseGapController", P_z, 0.1)
    t, mode = res["time"], res["mode"]
    first_hover = t[np.argmax(mode == 2)]
    # output at t_{k+1} holds the decision sampled at t_k: the first sample time >= edge
    k_edge = math.ceil((t_run + edge * dT) / 1e-5 - 1e-9)
    assert first_hover == (k_edge + 1) * 1e-5       # exact: the run's own grid k h
    assert set(mode[1:][t[1:] < first_hover]) == {1}
    z_cf = false_gap(1e-3, PAPER.tau)
    i_cf = coil_currents(PAPER.m * PAPER.g, z_cf, 0, 0, PAPER.tau, PAPER.K_f0, PAPER.K2,
                         PAPER.K3)
    i_ce = coil_currents(PAPER.m * PAPER.g, 1e-3, 0, 0, PAPER.tau, PAPER.K_f0, PAPER.K2,
                         PAPER.K3)
    assert res["i_A1"][1] == i_cf[0]
    assert res["i_A1"][-1] == i_ce[0]
    assert res["F_z_cmd"][-1] == PAPER.m * PAPER.g


def test_controller_descends_and_lands(fmus):
    res = _controller_run(fmus, "FalseGapController", 0.0, 0.3, lev_off=0.1)
    modes = [int(m) for m in res["mode"]]
    seq = [m for k, m in enumerate(modes) if k == 0 or m != modes[k - 1]]
    assert seq == [0, 1, 2, 3, 0]
    assert res["i_A1"][-1] == 0.0 and res["F_z_cmd"][-1] == 0.0


def test_naive_controller(fmus):
    res = _controller_run(fmus, "DesiredGapController", 0.0, 0.02, lev_off=0.01)
    i_ce = coil_currents(PAPER.m * PAPER.g, 1e-3, 0, 0, PAPER.tau, PAPER.K_f0, PAPER.K2,
                         PAPER.K3)
    # outputs at t_{k+1} hold the decision sampled at t_k; levitate falls at 0.01 s
    on = (res["time"] > 0) & (res["time"] <= 0.01 + 1e-12)
    assert np.all(res["i_A1"][on] == i_ce[0])
    assert np.all(res["i_A1"][res["time"] > 0.01 + 1e-12] == 0.0)
    assert set(res["mode"]) == {0, 2}


# --- robustness in a host ----------------------------------------------------------------

def test_two_instances_are_independent(fmus):
    a, b = Host(fmus["MaglevPlanarMotor"], "a"), Host(fmus["MaglevPlanarMotor"], "b")
    a.init(amp_err=0.0, i_A2=-5.0, i_C2=-5.0)      # 47 N of lift > 42 N of weight
    b.init(amp_err=0.0, z0=1e-3)
    a.run(500)
    b.run(500)
    assert a.get("z") > 0                     # lifted by its own currents
    assert b.get("z") < 1e-3                  # falling without current
    a.fmu.freeInstance()
    b.run(10)                                 # b survives a's end
    b.fmu.freeInstance()


def test_reset_runs_again_identically(fmus):
    h = Host(fmus["MaglevPlanarMotor"])
    h.init(seed=4, i_A2=-5.0, i_C2=-5.0)
    h.run(300)
    first = h.get("z")
    h.fmu.reset()
    h.init(seed=4, i_A2=-5.0, i_C2=-5.0)
    assert h.get("z") == 0.0                   # no state leaks through reset
    h.run(300)
    assert first > 0 and h.get("z") == first
    h.fmu.terminate()
    h.fmu.freeInstance()


# --- the plant's options: both flavours give the same run ---------------------------------------
UNIT_L = electrics.unit_inductance_matrix(PAPER, 6, 5)      # one unit's L and mutuals [H]
Z_CF = false_gap(1e-3, PAPER.tau)


def _currents(F, z_hat, x_hat=0.0):
    return coil_currents(F, z_hat, x_hat, 0, PAPER.tau, PAPER.K_f0, PAPER.K2, PAPER.K3)


# name: (parameters, coil currents held from the start, steps, step from which the currents
# are 0, what shows that the options act)
PLANT_OPTIONS = {
    # current loop with the unit's coupling and sensing errors, coil heating, a warm drifting
    # magnet (tests/test_native_electrics.py)
    "loop_coupling_heating": (
        {"amplifier": "current_loop", "L_coil": UNIT_L[0, 0], "M_adjacent": UNIT_L[0, 1],
         "M_outer": UNIT_L[0, 2], "loop_rate": 200e3, "gain_err": 0.01, "offset_err": 0.01,
         "noise_rms": 0.01, "thermal": True, "C_th": 0.5, "T_coil0": 300.0,
         "T_magnet0": 303.0, "T_magnet_drift": 5.0, "seed": 7},
        _currents(PAPER.m * PAPER.g, Z_CF), 1500, None,
        lambda r: r["plant.z"].max() > 1e-5 and r["plant.T_A2"][-1] > 300.5),  # flew, heated
    # the Halbach field and nested turns at x = tau/2, the paper's rise current (z_cf) for it:
    # the turns leave a pitch torque there (0.039 N m in the first harmonic,
    # tests/test_physics_coils.py) (tests/test_native_field.py)
    "halbach_turns": (
        {"amp_err": 0.0, "field_model": "halbach", "coil_model": "turns", "x0": PAPER.tau / 2},
        _currents(PAPER.m * PAPER.g, Z_CF, PAPER.tau / 2), 2000, None,
        lambda r: r["plant.z"].max() > 1e-5 and np.abs(r["plant.Ty"]).max() > 0.02),
    # z, roll, pitch free, centre of mass offset, footprint, e = 0.5: a lift 10 % above the
    # weight from flat rest tips the mover up on the corner nearest the centre of mass, then
    # without current it falls back onto the corners (tests/test_native_mass.py)
    "mass_corners": (
        {"com_x": 0.004, "com_y": -0.003, "com_z": 0.012, "foot_x": 0.1, "foot_y": 0.1,
         "free_roll": True, "free_pitch": True, "restitution": 0.5, "amp_err": 0.0},
        _currents(1.1 * PAPER.m * PAPER.g, 0.0), 400, 150,
        lambda r: (r["plant.z"][150] > 1e-6 and abs(r["plant.pitch"][150]) > 1e-6
                   and r["plant.contact"][-1] == 1)),
    # Coulomb friction on four corners, x and yaw free, resting at half the weight's lift off
    # the commutation origin at yaw 0.01: the lift pattern's yaw torque beats mu_s N r and
    # spins the mover against mu_k N r (x drifts with it); without current it slides to rest
    # and sticks (tests/test_physics_friction.py)
    "friction_corners": (
        {"free_x": True, "free_yaw": True, "x0": 0.0005, "yaw0": 0.01, "foot_x": 0.05,
         "foot_y": 0.04, "mu_static": 0.08, "mu_kinetic": 0.05, "amp_err": 0.0},
        _currents(0.5 * PAPER.m * PAPER.g, 0.0), 900, 300,
        lambda r: (r["plant.yaw"][300] > 0.01 + 2e-5 and r["plant.wz"][300] > 0.01
                   and r["plant.wz"][-1] == 0.0 and r["plant.vx"][-1] == 0.0
                   and r["plant.contact"].all())),
}


def plant_run(path, parameters, currents, n, off=None, h=1e-5):
    """The plant FMU alone through the master for n steps of h: every output (rows: the start
    and after each step), the currents 0 from the step that starts at off * h."""
    from cosim.api import run_scenario

    inputs = {f"i_{c}": float(v) for c, v in zip(COILS, currents, strict=True)}
    doc = {"format": "1.0",
           "fmus": {"plant": {"path": str(path), "parameters": {**parameters, **inputs}}},
           "connections": [], "experiment": {"start": 0.0, "stop": n * h, "step": h},
           "events": [] if off is None else [{"time": off * h, "variable": f"plant.{name}",
                                              "value": 0.0} for name in inputs],
           "outputs": {}}
    return run_scenario(doc, plots=False)


@pytest.mark.parametrize("option", PLANT_OPTIONS)
def test_plant_options_give_the_same_run_in_both_flavours(python_fmus, native_fmus, option):
    """Every output at every step: the Booleans equal, the rest within STATE_ULPS (the state)
    or STEP_ULPS of its block's magnitude (tests/tolerances.py, assert_results_close)."""
    parameters, currents, n, off, acts = PLANT_OPTIONS[option]
    py, nat = (plant_run(f["MaglevPlanarMotor"], parameters, currents, n, off)
               for f in (python_fmus, native_fmus))
    assert acts(py), f"{option}: the options do not show in the run"
    assert len(py.time) == n + 1 and np.array_equal(nat["plant.contact"], py["plant.contact"])
    assert_results_close(nat, py, f"{option}: native vs pythonfmu")


# --- a bad parameter: fmi2Error at initialisation with the model's message --------------------
BOTH, NATIVE = ("python", "native"), ("native",)
# FMU, parameters set, words of the message (which also names the FMU), flavours that refuse
REFUSALS = [
    # the paper's model and strategy
    ("MaglevPlanarMotor", {"m": -1.0}, "parameter m = -1.0 must be > 0", BOTH),
    ("MaglevPlanarMotor", {"tau": float("nan")}, "parameter tau = nan is not a finite number",
     BOTH),
    ("MaglevPlanarMotor", {"z0": -1e-3}, "below the stator surface", BOTH),
    ("FalseGapController", {"z_ce": 0.0}, "parameter z_ce = 0.0 must be", BOTH),
    ("FalseGapController", {"z_ce": float("nan")}, "parameter z_ce = nan", BOTH),
    ("FalseGapController", {"m": -4.31}, "parameter m = -4.31", BOTH),
    ("FalseGapController", {"P_zmin": 0.5}, "condition 4 (P_zmin < P_zmax / 10) violated", BOTH),
    ("FalseGapController", {"dT_frac": 0.5}, "condition 1", BOTH),
    ("FalseGapController", {"t_c": 1e-3}, "condition 2 (t_c < 2/5 Delta T)", BOTH),
    ("FalseGapController", {"power_err": 0.01}, "condition 3 (P_zt < P_zmin)", BOTH),
    ("DesiredGapController", {"z_ce": -1e-3}, "parameter z_ce = -0.001", BOTH),
    # a choice parameter (an Enumeration) set to a value no item has
    ("PowerEstimator", {"error_model": 5},
     "parameter error_model = 5 must be one of 1 (none), 2 (paper), 3 (sensor), 4 (adc)", BOTH),
    ("PowerEstimator", {"R_hat": -1.0}, "parameter R_hat = -1.0", BOTH),
    # plant: sub-steps, amplifier error, contact
    ("MaglevPlanarMotor", {"n_sub": 0}, "parameter n_sub = 0 must be an integer >= 1", BOTH),
    ("MaglevPlanarMotor", {"amp_err_dist": 0},
     "parameter amp_err_dist = 0 must be one of 1 (uniform), 2 (gaussian)", BOTH),
    ("MaglevPlanarMotor", {"restitution": 2.0}, "parameter restitution = 2.0 must be in", BOTH),
    # plant: current loop and heating (tests/test_native_electrics.py)
    ("MaglevPlanarMotor", {"amplifier": "current_loop"},
     "parameter L_coil = 0.0 must be a finite number > 0", BOTH),
    ("MaglevPlanarMotor", {"amplifier": 3},
     "parameter amplifier = 3 must be one of 1 (ideal), 2 (current_loop)", BOTH),
    ("MaglevPlanarMotor", {"C_th": -1.0}, "parameter C_th = -1.0 must be a finite number > 0",
     BOTH),
    ("MaglevPlanarMotor", {"amplifier": "current_loop", "L_coil": 1.5e-3,
                           "loop_bandwidth": 80e3},
     "parameter loop_bandwidth = 80000.0 must be below half the loop_rate = 100000.0", BOTH),
    # plant: field and coil models (tests/test_native_field.py)
    ("MaglevPlanarMotor", {"field_model": -1},
     "parameter field_model = -1 must be one of 1 (first_harmonic), 2 (halbach)", BOTH),
    ("MaglevPlanarMotor", {"coil_model": 3},
     "parameter coil_model = 3 must be one of 1 (bars), 2 (turns)", BOTH),
    ("MaglevPlanarMotor", {"halbach_order": 0},
     "parameter halbach_order = 0 must be an integer in [1, 32]", BOTH),
    # plant: mass properties and footprint (tests/test_native_mass.py)
    ("MaglevPlanarMotor", {"com_z": math.inf}, "parameter com_z = inf must be a finite number",
     BOTH),
    ("MaglevPlanarMotor", {"foot_y": -0.01},
     "parameter foot_y = -0.01 must be a finite number >= 0", BOTH),
    ("MaglevPlanarMotor", {"foot_x": 0.1, "pitch0": 0.01},
     "initial pose puts the footprint's lowest corner at z = ", BOTH),
    # estimator: the averaging window (the native one keeps a fixed buffer of 4096 samples)
    ("PowerEstimator", {"window": 0}, "parameter window = 0 must be >= 1", BOTH),
    ("PowerEstimator", {"window": 100000}, "parameter window = 100000 must be <= 4096", NATIVE),
    # estimator: sensing (tests/test_native_sensing.py)
    ("PowerEstimator", {"adc_bits_u": 0}, "parameter adc_bits_u = 0 must be an integer in [1, 32]",
     BOTH),
    ("PowerEstimator", {"adc_samples": 5000},
     "parameter adc_samples = 5000 must be an integer in [1, 1024]", BOTH),
    ("PowerEstimator", {"adc_fs_i": -1.0}, "parameter adc_fs_i = -1.0 must be a finite number > 0",
     BOTH),
    ("PowerEstimator", {"L_hat": -0.001}, "parameter L_hat = -0.001 must be a finite number >= 0",
     BOTH),
    ("PowerEstimator", {"adc_noise_u": float("nan")},
     "parameter adc_noise_u = nan must be a finite number", BOTH),
    # the observer controller (tests/test_observer.py)
    ("ObserverController", {"z_approach": 2e-3},
     "parameter z_approach = 0.002 must be smaller than z_ce = 0.001", BOTH),
]


@pytest.mark.parametrize("flavour, name, values, text", [
    pytest.param(f, name, values, text,
                 id=f"{f}-{name}-" + ",".join(f"{k}={v!r}" for k, v in values.items()))
    for name, values, text, flavours in REFUSALS for f in flavours])
def test_a_bad_parameter_is_an_fmi2error_with_the_models_message(request, flavour, name,
                                                                  values, text):
    h = Host(request.getfixturevalue(f"{flavour}_fmus")[name])
    with pytest.raises(Exception, match=r"status 3 \(error\)"):
        h.init(**values)
    errors = [m for s, m in h.messages if s == 3]
    assert any(text in m and f"{name}: " in m for m in errors), h.messages
    h.fmu.freeInstance()             # a no-op for pythonfmu instances (tests/conftest.py)


def test_fmu_runs_without_the_project_installed(python_fmus, tmp_path):
    # a Python with numpy, scipy, fmpy and pythonfmu only: no site processing, so the
    # project's editable install is invisible; maglev must come from the FMU's resources
    site = sysconfig.get_paths()["purelib"]
    code = (
        "import importlib.util, sys\n"
        "assert importlib.util.find_spec('maglev') is None, 'maglev visible'\n"
        "from fmpy import simulate_fmu\n"
        f"r = simulate_fmu({str(python_fmus['FalseGapController'])!r}, stop_time=1e-4,"
        " output=['z_cf'])\n"
        "print(repr(float(r['z_cf'][0])))\n")
    env = {**os.environ, "PYTHONPATH": site}
    out = subprocess.run([sys.executable, "-S", "-c", code], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert float(out.stdout.strip()) == false_gap(1e-3, PAPER.tau)


def test_native_loader_is_in_front(python_fmus):
    with zipfile.ZipFile(python_fmus["PowerEstimator"]) as z:
        names = set(z.namelist())
        host = z.read("resources/python_host.txt").decode()
    assert "binaries/linux64/PowerEstimator.so" in names
    assert "binaries/linux64/PowerEstimator.pythonfmu.so" in names
    assert "resources/maglev/power.py" in names
    lib = dict(line.split("=", 1) for line in host.splitlines())["libpython"]
    assert Path(lib).exists()
