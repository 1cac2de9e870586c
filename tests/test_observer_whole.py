"""Whole runs of ObserverController with the options of issue 25 (docs/observer.md, "A real
stage"), through cosim, in both flavours.

- The position inputs: a scenario whose x_sensor is fed by a moving source (the Ramp test
  FMU) is the run that set_position gives along the same path: the recorded controller
  inputs replayed through the logic (Python: ObserverLogic.set_position; C:
  observer_set_position) give the recorded outputs bit for bit.
- C == Python: the same scenario with the pythonfmu and with the native ObserverController
  (the native plant in both), the attitude loops, the mass identification, per-channel
  reading offsets calibrated at rest and the moving position on: mode and phase identical,
  every other output within a relative bound (below).
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest
from helpers import ptr
from tolerances import assert_results_close

from cosim.api import run_scenario
from maglev.observer import ObserverLogic, ObserverSettings
from validation import observer_stage, runs
from validation.cases import seeds

COILS = [f"{u}{j}" for u in "ABCD" for j in (1, 2, 3)]
INPUTS = ([f"controller.u_{c}" for c in COILS] + [f"controller.i_meas_{c}" for c in COILS]
          + ["controller.levitate", "controller.x_sensor", "controller.y_sensor"])
OUTPUTS = (["controller.mode", "controller.phase", "controller.z_hat", "controller.v_hat",
            "controller.F_z_cmd", "controller.K_hat", "controller.R_hat", "controller.z_ref"]
           + [f"controller.i_{c}" for c in COILS])
RAMP_GAIN = 2e-9          # [m per step] the position source: 0.2 mm/s, 0.27 mm over the run


def doc_of(condition: str, stop: float | None = None, moving: bool = False) -> dict:
    """The stage case set's scenario of a condition (seed index 0), every controller input
    and output recorded; moving: x_sensor fed by the Ramp FMU (instance "sensor")."""
    doc = observer_stage.scenario_doc(condition, "observer", 0, seeds(1)[0])
    doc["outputs"] = {"variables": ["plant.z", "plant.pitch", *INPUTS, *OUTPUTS],
                      "decimation": 1, "plots": []}
    doc.pop("metrics", None)      # the case set's metrics need columns not recorded here
    if stop is not None:
        doc["experiment"]["stop"] = stop
    if moving:
        del doc["fmus"]["controller"]["parameters"]["x_sensor"]
        doc["fmus"]["sensor"] = {"path": "Ramp", "parameters": {"gain": RAMP_GAIN}}
        doc["connections"].append({"from": "sensor.y", "to": "controller.x_sensor"})
        # stepped last: the controller's step k sees the source's output at t_k, as it sees
        # the plant's (recorded row k holds every input of step k)
        doc["experiment"]["order"] = [*doc["experiment"]["order"], "sensor"]
    return doc


def run(doc: dict, controller, plant, master_fmus) -> object:
    fmus = {"controller": controller, "plant": plant}
    if "sensor" in doc["fmus"]:
        doc["fmus"]["sensor"]["path"] = str(master_fmus["Ramp"])
    return run_scenario(doc, base_dir=runs.SCENARIOS, fmus=fmus, plots=False)


def settings_of(doc: dict) -> ObserverSettings:
    p = doc["fmus"]["controller"]["parameters"]
    return ObserverSettings(**{f: p[f] for f in ObserverSettings._fields if f in p})


def recorded(res, names) -> np.ndarray:
    return np.column_stack([np.asarray(res[n], dtype=float) for n in names])


def replay_python(s: ObserverSettings, res) -> np.ndarray:
    """The logic on the run's recorded inputs, set_position along its recorded path. Row k of
    the record holds the inputs of step k (the sources' outputs at t_k), row k + 1 its
    outputs."""
    lg = ObserverLogic(s)
    x = recorded(res, INPUTS)
    t, n = np.asarray(res.time), len(res.time) - 1
    h = float(t[1] - t[0])        # the scenario's step, as the master passes it (t = k h)
    out = np.zeros((n, len(OUTPUTS)))
    for k in range(n):
        row = x[k]
        lg.set_position(s.x_hat + float(row[25]), s.y_hat + float(row[26]))
        lg.update(float(t[k]), row[0:12].tolist(), row[12:24].tolist(), bool(row[24]), h)
        out[k, 0:8] = (lg.mode, lg.phase, lg.z, lg.v, lg.F, lg.obs.K_hat, lg.obs.R_hat,
                       lg.z_ref)
        out[k, 8:] = lg.currents()
    return out


def replay_c(physics_lib, s: ObserverSettings, res) -> np.ndarray:
    """The C logic (t_observer_run: observer_set_position, then observer_update per sample)
    on the same recorded inputs and path."""
    x = recorded(res, INPUTS)[:-1]
    t = np.asarray(res.time)
    n, h = len(t) - 1, float(t[1] - t[0])
    assert np.allclose(np.diff(t), h, rtol=1e-9, atol=0.0)    # one step size: the C loop's h
    u, i = np.ascontiguousarray(x[:, 0:12]), np.ascontiguousarray(x[:, 12:24])
    lev = np.ascontiguousarray(x[:, 24], dtype=np.int32)
    xy = np.ascontiguousarray(np.column_stack([s.x_hat + x[:, 25], s.y_hat + x[:, 26]]))
    vec = np.array([float(v) for v in s], dtype=float)
    out = np.zeros((n, 20))
    msg = ctypes.create_string_buffer(1024)
    assert physics_lib.t_observer_run(ptr(vec), n, ptr(np.ascontiguousarray(t[:-1])), ptr(u),
                                      ptr(i), lev.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
                                      ptr(xy), ctypes.c_double(h), ptr(out), msg) == 0, msg.value
    # t_observer_run's columns: mode, phase, z, v, F, K_hat, R_hat, z_ref, the currents
    return out


POSITION = "offsets +-2 mV per u, +-1 mA per i channel"     # with the stage set (STAGE)


@pytest.mark.slow
@pytest.mark.parametrize("flavour", ["python", "native"])
def test_a_moving_position_input_is_set_position_along_the_same_path(
        flavour, python_fmus, native_fmus, master_fmus, physics_lib):
    doc = doc_of(POSITION, stop=0.45, moving=True)
    fmus = python_fmus if flavour == "python" else native_fmus
    res = run(doc, fmus["ObserverController"], native_fmus["MaglevPlanarMotor"], master_fmus)
    path = np.asarray(res["controller.x_sensor"])
    assert path[-1] == pytest.approx(RAMP_GAIN * (len(path) - 1), rel=1e-12)   # it moved
    s = settings_of(doc)
    got = recorded(res, OUTPUTS)[1:]
    want = replay_python(s, res) if flavour == "python" else replay_c(physics_lib, s, res)
    # exact by design: the same logic code (Python, or the same C compiled alike) on the
    # same recorded inputs, the position set from the same path
    assert np.array_equal(got, want)
    assert set(got[:, 1].astype(int).tolist()) >= {0, 1, 2}     # idle, ramp, rise reached


# name -> (condition of the stage case set, the position source on): the options of
# issue 25 in whole runs (STAGE: attitude loops, mass identified, offsets calibrated)
WHOLE = {"tilt, rotations free, attitude loops": ("initial tilt, rotations free", False),
         "offsets, mass identified, moving position": (POSITION, True)}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(WHOLE))
def test_both_flavours_give_the_same_whole_run_with_the_stage_options(
        name, python_fmus, native_fmus, master_fmus):
    """The same scenario closed by the pythonfmu and by the native ObserverController (the
    native plant in both): mode and phase identical; the rest within assert_results_close's
    bounds (tests/tolerances.py). The logics are equal bit for bit on the same inputs
    (test_a_moving_position_input_is_set_position_along_the_same_path replays the native
    run through both) except for the commutation's cos, numpy's in Python and libm's in C:
    equal here (0 ulp observed over both runs), one ulp apart on a CPU where numpy picks a
    SIMD cos; a loop closed through the plant carries such a difference as it carries the
    plant flavours' few ulps in test_observer.py's whole run (the same bounds)."""
    condition, moving = WHOLE[name]
    doc = doc_of(condition, moving=moving)
    doc["outputs"]["variables"] = ["plant.z", "plant.vz", "plant.roll", "plant.pitch",
                                   "plant.yaw", "controller.x_sensor", *OUTPUTS]
    nat = run(doc, native_fmus["ObserverController"], native_fmus["MaglevPlanarMotor"],
              master_fmus)
    py = run(doc, python_fmus["ObserverController"], native_fmus["MaglevPlanarMotor"],
             master_fmus)
    assert np.array_equal(py["controller.mode"], nat["controller.mode"])
    assert np.array_equal(py["controller.phase"], nat["controller.phase"])
    assert_results_close(nat, py, f"native vs pythonfmu ObserverController, {name}")
    assert set(np.asarray(nat["controller.phase"]).astype(int).tolist()) == set(range(7))
    if moving:
        assert nat["controller.x_sensor"][-1] > 0.2e-3


def test_every_setting_is_a_parameter_that_both_flavours_read():
    """Each ObserverSettings field is an FMU parameter (the pythonfmu flavour reads them all
    by name) and the native model file sets it from its variable: a field added to the logic
    without its FMU lines would be read uninitialised in C."""
    import re

    from models.interface import INTERFACES

    params = {v.name for v in INTERFACES["ObserverController"].variables
              if v.causality == "parameter"}
    assert set(ObserverSettings._fields) <= params
    text = (runs.ROOT / "models" / "native" / "ObserverController.c").read_text()
    read = set(re.findall(r"\bs\.(\w+) = v->[ri]\[VR_(\w+)\];", text))
    assert {(f, f) for f in ObserverSettings._fields} <= read
