"""The plant's results do not depend on the host's communication step (issue 24): with the
amplifier's error off and the currents held, one doStep of 1 ms equals 100 doSteps of
10 us (internal steps of at most h_max = 10 us, docs/physics.md "Host step"), in both
flavours and both FMI versions, and the C plant equals the Python one bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from fmu_slave import Slave

from maglev.commutation import coil_currents
from maglev.params import PAPER
from models.interface import COILS, INTERFACES

FLAVOURS = ("python_fmus", "native_fmus", "native3_fmus")
PLANT = INTERFACES["MaglevPlanarMotor"]
LIFT = coil_currents(1.2 * PAPER.m * PAPER.g, 1e-3, 0, 0, PAPER.tau, PAPER.K_f0, PAPER.K2,
                     PAPER.K3)                       # rising from 1 mm at 0.2 g
CASES = {   # parameters (amp_err = 0 in all), the held currents
    "paper": ({"z0": 1e-3}, LIFT),
    # a drop from 2 um: the touchdown falls inside the 1 ms step (at ~0.64 ms)
    "touchdown": ({"z0": 2e-6, "restitution": 0.3}, np.zeros(12)),
    "thermal": ({"z0": 1e-3, "thermal": True, "T_magnet0": 310.0, "T_magnet_drift": 5.0},
                LIFT),
    "current_loop": ({"z0": 1e-3, "amplifier": "current_loop", "L_coil": 1.5e-3}, LIFT),
}


def run(path, case: str, h: float, n: int, **extra) -> dict:
    """The plant's outputs after n doSteps of h with the currents held."""
    params, currents = CASES[case]
    s = Slave(path)
    s.init(amp_err=0.0, **params, **extra)
    for c, i in zip(COILS, currents, strict=True):
        s.set(f"i_{c}", float(i))
    s.step(h, n)
    out = s.outputs()
    s.free()
    return out


def differences(a: dict, b: dict) -> dict[str, float]:
    """Per group of the plant's Real outputs (pose, rates, u, i, wrench, temperatures) the
    largest |a - b| relative to the group's largest |b|; v_impact alone."""
    out = {}
    groups = {g: vs for g, vs in PLANT.groups().items() if vs[0].causality == "output"}
    groups["v_impact"] = [v for v in PLANT.variables if v.name == "v_impact"]
    for g, members in groups.items():
        x = np.array([a[v.name] for v in members])
        y = np.array([b[v.name] for v in members])
        scale = np.abs(y).max()
        out[g] = float(np.abs(x - y).max() / scale) if scale else float(np.abs(x).max())
    return out


@pytest.mark.parametrize("case", CASES)
def test_one_long_step_equals_many_short_ones(case, python_fmus, native_fmus, native3_fmus):
    """1e-9 relative (the brief's bound); the arithmetic is the same by design (1 ms / 100
    is 10 us to the bit, the substeps run the 10 us samples' operations in their order), so
    the differences come out 0. `contact` reports a touchdown within its sample: the long
    step holds the bounce, the last short one is in flight after it; else they equal."""
    long = {}
    for flavour, fmus in zip(FLAVOURS, (python_fmus, native_fmus, native3_fmus),
                             strict=True):
        path = fmus["MaglevPlanarMotor"]
        a, b = run(path, case, 1e-3, 1), run(path, case, 1e-5, 100)
        d = differences(a, b)
        assert max(d.values()) <= 1e-9, (flavour, d)
        bounced = case == "touchdown"
        assert (a["contact"], b["contact"]) == ((True, False) if bounced else
                                                (b["contact"], b["contact"])), flavour
        long[flavour] = a
    assert long["native_fmus"] == long["python_fmus"]       # C = Python, bit for bit
    assert long["native3_fmus"] == long["native_fmus"]
    if case == "touchdown":
        assert long["native_fmus"]["v_impact"] > 0 and long["native_fmus"]["z"] > 0


def test_one_rk4_step_per_sample_would_depend_on_the_host_step(native_fmus):
    """Without internal steps (h_max = 1 ms) the 1 ms step of the rise differs from the 100
    short ones beyond the 1e-9 above (one RK4 step over the rise: ~1e-8 of the rise, ~3e-8
    of vz), so that the comparison above is not met trivially."""
    path = native_fmus["MaglevPlanarMotor"]
    a = run(path, "paper", 1e-3, 1, h_max=1e-3)
    b = run(path, "paper", 1e-5, 100)
    assert abs(a["z"] - b["z"]) > 5e-9 * abs(b["z"] - CASES["paper"][0]["z0"])
    assert differences(a, b)["rates"] > 1e-8


@pytest.mark.parametrize("params, h, why", [
    ({"h_max": 1e-8}, 100.0, "communication step 100.0 s would take more than 1e9 internal "
                             "steps of h_max = 1e-08 s"),
    ({"amplifier": "current_loop", "L_coil": 1.5e-3, "h_max": 1.0}, 2e4,
     "communication step 20000.0 s would take more than 1e9 current-loop periods "
     "(loop_rate = 100000.0 Hz)")])
def test_a_step_of_too_many_internal_steps_is_refused(params, h, why, python_fmus,
                                                      native_fmus, native3_fmus):
    """An error naming the step and the parameter, before any work (no endless doStep)."""
    for fmus in (python_fmus, native_fmus, native3_fmus):
        s = Slave(fmus["MaglevPlanarMotor"])
        s.init(**params)
        with pytest.raises(Exception, match="status 3"):       # fmi2Error / fmi3Error
            s.step(h)
        assert any(f"MaglevPlanarMotor: at t = 0 s: {why}" in m
                   for m in s.inst.recent_messages()), s.inst.recent_messages()
        s.free()
