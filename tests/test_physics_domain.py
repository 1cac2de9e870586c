"""The plant's valid domain (issue 28 item 3, src/maglev/domain.py and its C mirror): a step
that ends with a non-finite state, the footprint or the coils below the stator, or z beyond
the field model's range is an FMU error naming the variable, the time and the cause, in both
flavours alike; `cosim run` reports it as a failed run with the rows kept.

Messages are compared for equality (exact by design: the same format from the same numbers;
the C trajectory equals Python's to a few ulps, far inside the printed 3 to 6 digits)."""

from __future__ import annotations

import ctypes
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import arr, msgbuf, ptr, pvec

from maglev import domain
from maglev.dynamics import Body
from maglev.params import PAPER
from maglev.plant import Plant

ROOT = Path(__file__).resolve().parent.parent
COILS = [f"i_{u}{j}" for u in "ABCD" for j in (1, 2, 3)]


def c_state_error(lib, q, twist, foot):
    msg = msgbuf()
    pts = arr(foot).ravel()
    rc = lib.t_domain_state_error(ptr(pvec()), ptr(arr(q)), ptr(arr(twist)),
                                  ctypes.c_int(len(foot)), ptr(pts), msg)
    return msg.value.decode() if rc else None


def test_the_tolerance_and_the_coil_outline():
    """ln(1.01) / k = 56.0 um; the outline's extremes are the conductors' (bars)."""
    assert domain.below_tolerance(PAPER) == pytest.approx(math.log(1.01) * PAPER.tau / math.pi,
                                                          rel=1e-15)
    from maglev.geometry import mover_bars
    b = mover_bars(PAPER)
    pts = np.array(domain.coil_outline(PAPER))
    for axis in (0, 1):
        far = np.max(np.abs(b.centre[:, axis]) + b.half[:, axis])
        assert np.max(np.abs(pts[:, axis])) == pytest.approx(far, rel=1e-15)


@pytest.mark.parametrize("q, twist, foot, text", [
    ((0, 0, 1e-3, 0, 0, 0), (0,) * 6, [(0, 0)], None),
    ((0, 0, math.nan, 0, 0, 0), (0,) * 6, [(0, 0)], "z = nan is not finite (the integration "
     "diverged)"),
    ((0, 0, 0, 0, 0, 0), (0, 0, 0, 0, math.inf, 0), [(0, 0)], "wy = inf is not finite"),
    ((0, 0, -1e-4, 0, 0, 0), (0,) * 6, [(0, 0)], "z = -0.0001 m: the footprint's lowest point "
     "is 0.0001 m below the stator surface (the contact failed; tolerance 5.6e-05 m)"),
    ((0, 0, 0, 0, 0.01, 0), (0,) * 6, [(0.1, 0.1), (-0.1, 0.1), (-0.1, -0.1), (0.1, -0.1)],
     "the footprint's lowest point is 0.001 m below"),
    ((0, 0, 1.05e-3, 0, 0.01, 0), (0,) * 6, [(0.1, 0.1), (-0.1, 0.1), (-0.1, -0.1),
                                            (0.1, -0.1)],
     "roll = 0 rad, pitch = 0.01 rad: tilt beyond the footprint, the coils' lowest point is "),
    ((0, 0, 0, 1e-3, 0, 0), (0,) * 6, [(0, 0)], "tilt beyond the footprint"),
    ((0, 0, 0.02, 0, 0, 0), (0,) * 6, [(0, 0)], "z = 0.02 m is beyond the field model's range "
     "(z <= tau = 0.01768 m)"),
])
def test_state_errors_are_named_alike_in_both_flavours(physics_lib, q, twist, foot, text):
    py = domain.state_error(PAPER, q, twist, foot, domain.coil_outline(PAPER))
    assert c_state_error(physics_lib, q, twist, foot) == py
    if text is None:
        assert py is None
    else:
        assert text in py


def test_current_errors_are_named_alike(physics_lib):
    i = np.zeros(12)
    i[4] = -math.inf
    msg = msgbuf()
    assert physics_lib.t_domain_current_error(ptr(arr(i)), msg) == 1
    assert msg.value.decode() == domain.current_error(i) == "input i_B2 = -inf is not finite"
    assert domain.current_error(np.zeros(12)) is None


def test_the_plants_domain_error_at_a_held_attitude():
    """The held-attitude shortcut of Plant.domain_error gives state_error's verdicts."""
    body = Body.from_params(PAPER)
    assert Plant(PAPER, body, np.array([0, 0, 1e-3, 0, 0, 0.0])).domain_error() is None
    assert Plant(PAPER, body, np.array([0, 0, 0, 0.01, 0, 0.0])).domain_error().startswith(
        "roll = 0.01 rad, pitch = 0 rad: tilt beyond the footprint")
    assert Plant(PAPER, body, np.array([0, 0, 0.02, 0, 0, 0.0])).domain_error().startswith(
        "z = 0.02 m is beyond")


@pytest.mark.parametrize("flavour", ["python", "native"])
def test_both_plant_fmus_refuse_an_initial_pose_outside_the_domain(request, flavour):
    from helpers import Host

    h = Host(request.getfixturevalue(f"{flavour}_fmus")["MaglevPlanarMotor"], flavour)
    with pytest.raises(Exception, match=r"status 3 \(error\)"):
        h.init(roll0=0.01)
    assert any(m.startswith("MaglevPlanarMotor: initial pose: roll = 0.01 rad, pitch = 0 rad: "
                            "tilt beyond the footprint") for s, m in h.messages if s == 3)
    h.fmu.freeInstance()


# --- both plant FMUs ----------------------------------------------------------------------
def run_until_error(fmu, flavour, steps, **values):
    """(step index of the failure, its error message, z of the last good step)."""
    from helpers import Host

    h = Host(fmu, flavour)
    h.init(amp_err=0.0, **values)
    z = h.get("z")
    for k in range(steps):
        status = None
        try:
            h.fmu.doStep(h.t, 1e-5)
        except Exception as e:       # fmpy raises on a non-OK status
            status = str(e)
        if status is not None:
            assert "status 3 (error)" in status, status
            errors = [m for s, m in h.messages if s == 3]
            if flavour == "native":
                h.fmu.freeInstance()
            return k, errors[-1], z
        h.t += 1e-5
        z = h.get("z")
    raise AssertionError(f"{flavour}: no error in {steps} steps")


@pytest.mark.parametrize("values, steps, text", [
    ({"i_B1": math.nan}, 3, "MaglevPlanarMotor: at t = 0 s: input i_B1 = nan is not finite"),
    ({"i_A2": -2000.0, "i_C2": -2000.0}, 1000, "m is beyond the field model's range "
     "(z <= tau = 0.01768 m)"),
    ({"i_A2": -8.0, "i_C2": -3.0, "free_roll": True}, 1000, "tilt beyond the footprint, the "
     "coils' lowest point is 5.6"),
])
def test_both_plant_fmus_fail_the_step_that_leaves_the_domain(python_fmus, native_fmus, values,
                                                              steps, text):
    """A NaN command, a runaway lift (2000 A: z passes one pole pitch after 3.8 ms) and a roll
    on the origin contact (unit A lifts more than C: the coil edge dips into the magnets):
    fmi2Error at the same step in both flavours, with the same message."""
    py = run_until_error(python_fmus["MaglevPlanarMotor"], "python", steps, **values)
    c = run_until_error(native_fmus["MaglevPlanarMotor"], "native", steps, **values)
    assert py[0] == c[0]
    assert py[1].startswith(c[1])     # pythonfmu adds " (Python ValueError in doStep)"
    assert text in py[1] and py[1].startswith("MaglevPlanarMotor: at t = ")
    assert math.isfinite(py[2])              # the outputs up to there are finite


def test_cosim_run_fails_with_the_rows_kept(native_fmus, tmp_path):
    """The paper scenario with a controller that assumes 1/94 of the force constant and a
    current limit raised to 1000 A: the mover shoots up and the plant stops the run at
    z > tau; exit 1, the rows up to the failing step in the .incomplete CSV, the message
    naming variable, time and cause."""
    res = subprocess.run(
        [sys.executable, "-m", "cosim.cli", "run", str(ROOT / "scenarios" /
                                                  "paper_takeoff_hover_landing.json"),
         "--fmu-dir", str(native_fmus["MaglevPlanarMotor"].parent), "--no-plots", "-q",
         "-o", str(tmp_path), "--set", "controller.K_f0=-0.05", "--set", "controller.i_max=1000",
         "--stop-time", "0.02"],
        capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 1, res.stderr
    assert "MaglevPlanarMotor: at t = 0.00762 s: z = 0.0177" in res.stderr
    assert "is beyond the field model's range" in res.stderr
    rows = (tmp_path / "paper_takeoff_hover_landing.incomplete.csv").read_text().splitlines()
    assert len(rows) == 1 + 762 and rows[-1].startswith("0.00761")


def test_fmi3_plant_fails_the_step_with_fmi3_error(tmp_path):
    """The FMI 3 glue reports the same model failure as fmi3Error with the message."""
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi3 import FMU3Slave

    from models.build_native import build_one

    path = build_one("MaglevPlanarMotor", tmp_path / "fmus", log=lambda *a: None,
                     fmi_version=3)
    md = read_model_description(str(path))
    messages = []
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(path), unzipdir=str(tmp_path / "x")),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="t")
    fmu.instantiate(logMessage=lambda env, status, cat, msg: messages.append(
        (status, msg.decode())))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.enterInitializationMode()
    fmu.setFloat64([vr["amp_err"], vr["i_A2"], vr["i_C2"]], [0.0, -2000.0, -2000.0])
    fmu.exitInitializationMode()
    t = 0.0
    with pytest.raises(FMICallException, match="status 3"):
        for _ in range(1000):
            fmu.doStep(t, 1e-5)
            t += 1e-5
    assert messages[-1][0] == 3
    assert "is beyond the field model's range" in messages[-1][1]
    fmu.freeInstance()


def test_the_yaw_stiffness_of_the_lift_pattern_is_the_documented_one():
    """dT_z/dpsi at the hover currents from the wrench matrix (central difference, 1e-5 rad:
    the truncation error is O(1e-10) relative) and the e-folding time docs/physics.md gives."""
    from maglev.commutation import coil_currents
    from maglev.params import PAPER_SCENARIO
    from maglev.wrench import WrenchModel

    wm = WrenchModel(PAPER)
    i = coil_currents(PAPER.m * PAPER.g, PAPER_SCENARIO.z_ce, 0.0, 0.0, PAPER.tau, PAPER.K_f0,
                      PAPER.K2, PAPER.K3)
    z, d = PAPER_SCENARIO.z_ce, 1e-5
    Tz = [float((wm.matrix(np.array([0, 0, z, 0, 0, s * d])) @ i)[5]) for s in (1, -1)]
    k = (Tz[0] - Tz[1]) / (2 * d)
    assert round(k, 2) == 39.76
    assert round(1e3 * math.sqrt(PAPER.Izz / k), 1) == 26.9
    doc = (ROOT / "docs" / "physics.md").read_text(encoding="utf-8")
    assert "dT_z/dψ = +39.76 N·m/rad" in doc and "26.9 ms" in doc
