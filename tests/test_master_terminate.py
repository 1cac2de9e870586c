"""An FMU that takes its step and then asks to end the simulation (as the Reference-FMUs'
Stair does at t = 9 s: FMI 2 fmi2Discard with fmi2Terminated and lastSuccessfulTime = t + h,
FMI 3 terminateSimulation with status OK): that step is the run's last and its row is kept,
as FMPy keeps it: the same rows and values as fmpy.simulate_fmu, with either loop. Within a
system the step's remaining calls are made first, so every FMU reaches t_k+1."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

from cosim import native_loop
from cosim.api import check
from cosim.stepping import run_checked

sys.path.insert(0, str(Path(__file__).resolve().parent / "vendor_fmus"))
import vendor_build as vendor  # noqa: E402

LOOPS = ["c", "python"]


@pytest.fixture(scope="module")
def stair2(tmp_path_factory) -> Path:
    """Stopper behaviour 4 from t = 0.9 s: takes the step to 1.0 s, then ends the run."""
    return vendor.stopper(tmp_path_factory.mktemp("stair2"), 4, 0.9, fmu_name="Stair2")


def run(doc, loop, monkeypatch):
    monkeypatch.setattr(native_loop, "_cached", {})
    out = run_checked(check(doc), loop=loop)
    assert out.complete and out.failure is None and out.loop == loop
    cols = {c: out.recording.values[:, j] for j, c in enumerate(out.recording.columns)}
    return out, cols


def single(fmu, variables, **params):
    return {"format": "1.0", "fmus": {"m": {"path": str(fmu), "parameters": params}},
            "experiment": {"start": 0.0, "stop": 2.0, "step": 0.1},
            "outputs": {"variables": [f"m.{v}" for v in variables]}}


@pytest.mark.parametrize("loop", LOOPS)
def test_fmi2_last_step_before_terminate_is_recorded_as_fmpy_does(stair2, loop, monkeypatch):
    out, cols = run(single(stair2, ["y"]), loop, monkeypatch)
    ref = simulate_fmu(str(stair2), stop_time=2.0, output_interval=0.1)
    assert len(ref) == 11 and ref["time"][-1] == pytest.approx(1.0)
    assert out.recording.n_rows == len(ref) == 11
    e = out.ended_by
    assert (e.instance, e.step, e.reached) == ("m", 10, True)
    assert e.time == out.recording.time[-1] == 10 * 0.1
    # fmpy's time is a sum of steps, cosim's k h; the FMU's y is the t + h it was handed:
    # equal to an ulp of t (one rounding apart)
    assert np.allclose(out.recording.time, ref["time"], rtol=2.3e-16, atol=0)
    assert np.allclose(cols["m.y"], ref["y"], rtol=2.3e-16, atol=0)
    assert cols["m.y"][-1] == 0.9 + 0.1            # the terminating step's own output


@pytest.mark.parametrize("loop", LOOPS)
def test_fmi3_last_step_before_terminate_is_recorded_as_fmpy_does(fmi3_test_fmus, loop,
                                                                   monkeypatch):
    fmu = fmi3_test_fmus["Terminator"]
    out, cols = run(single(fmu, ["steps", "time_reached"], t_stop=1.0), loop, monkeypatch)
    ref = simulate_fmu(str(fmu), stop_time=2.0, output_interval=0.1,
                       start_values={"t_stop": 1.0})
    assert out.recording.n_rows == len(ref) == 11
    assert out.ended_by.step == 10 and out.ended_by.reached
    assert cols["m.steps"].tolist() == ref["steps"].tolist() == list(range(11))
    assert np.allclose(cols["m.time_reached"], ref["time_reached"], rtol=2.3e-16, atol=0)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("loop", LOOPS)
def test_the_rest_of_the_step_is_made_before_the_last_row(stair2, loop, algorithm,
                                                         monkeypatch, tmp_path):
    """The Stair first, a clock stepped after it (a Stopper that never stops: y = t + h):
    the clock takes step 9 too, so the last row has both FMUs at 1.0 s."""
    clock = vendor.stopper(tmp_path, 2, 99.0, fmu_name="Clock")
    doc = {"format": "1.0", "fmus": {"s": {"path": str(stair2)}, "c": {"path": str(clock)}},
           "experiment": {"start": 0.0, "stop": 2.0, "step": 0.1, "order": ["s", "c"],
                          "algorithm": algorithm},
           "outputs": {"variables": ["s.y", "c.y"]}}
    out, cols = run(doc, loop, monkeypatch)
    assert out.recording.n_rows == 11 and out.steps_done == 10
    assert cols["c.y"].tolist() == cols["s.y"].tolist()
    assert cols["c.y"][-1] == 0.9 + 0.1


@pytest.mark.parametrize("loop", LOOPS)
def test_a_terminate_without_the_step_keeps_the_run_at_t_k(loop, monkeypatch,
                                                            tmp_path):
    """Stopper behaviour 0: fmi2Discard, fmi2Terminated, lastSuccessfulTime = t_k (the step
    was not taken): the run ends at t_k, no row for t_k+1."""
    fmu = vendor.stopper(tmp_path, 0, 0.3, fmu_name="Stop0")
    out, cols = run(single(fmu, ["y"]), loop, monkeypatch)
    assert out.ended_by.step == 3 and not out.ended_by.reached
    assert cols["m.y"].tolist() == [0.0, 0.1, 0.2, 0.30000000000000004]
