"""The two executors of the call plan, the C loop (cosim/native/loop.c, the default) and the
Python loop (the fallback without a C compiler), give the same results bit for bit."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pytest
from helpers import chain

from cosim import native_loop
from cosim.api import check
from cosim.plan import DoStep, Transfer
from cosim.stepping import Master, run_checked

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def both(ck):
    c, py = run_checked(ck, loop="c"), run_checked(ck, loop="python")
    assert (c.loop, py.loop) == ("c", "python")
    assert c.complete and py.complete
    assert c.recording.columns == py.recording.columns
    assert np.array_equal(c.recording.time, py.recording.time)
    assert np.array_equal(c.recording.values, py.recording.values)
    return c


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("decimation", [1, 3])
def test_c_and_python_loops_equal_on_the_master_test_fmus(master_scenario, algorithm,
                                                           decimation):
    events = [{"time": 0.3, "variable": "g.enable", "value": False},
              {"time": 0.7, "variable": "g.enable", "value": True}]
    c = both(check(master_scenario(chain(algorithm, events=events, decimation=decimation))))
    assert c.recording.values.shape[0] == 10 // decimation + 1


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_c_and_python_loops_equal_on_the_paper_scenario(native_fmus, algorithm):
    doc = json.loads((SCENARIOS / "paper_takeoff_hover_landing.json").read_text())
    doc["experiment"]["algorithm"] = algorithm
    doc["outputs"] = {}                                  # every output of every FMU
    for inst, model in (("controller", "FalseGapController"), ("plant", "MaglevPlanarMotor"),
                        ("estimator", "PowerEstimator")):
        doc["fmus"][inst]["path"] = str(native_fmus[model])
    c = both(check(doc))
    z = c.recording.values[:, c.recording.columns.index("plant.z")]
    assert len(z) == 100001 and z.max() > 0.9e-3


def test_the_plan_is_one_named_structure(master_scenario):
    m = Master(check(master_scenario(chain("jacobi"))))
    m.initialize()
    ops = m.plan.ops()
    at = {kind: [i for i, op in enumerate(ops) if kind(op)] for kind in (
        lambda op: isinstance(op, Transfer) and op.is_set,
        lambda op: isinstance(op, DoStep),
        lambda op: isinstance(op, Transfer) and not op.is_set)}
    sets, steps, gets = at.values()
    # Jacobi: every input first, then every doStep, then every output
    assert max(sets) < min(steps) and max(steps) < min(gets)
    assert [ops[i].instance for i in steps] == m.ck.order
    assert {ops[i].function for i in sets} <= {"fmi2SetReal", "fmi2SetInteger",
                                               "fmi2SetBoolean"}
    m.close()


def test_without_a_compiler_the_python_loop_steps_with_one_warning(master_scenario, caplog,
                                                                  monkeypatch, tmp_path):
    monkeypatch.setattr(native_loop, "_cached", {})
    monkeypatch.setenv("PATH", str(tmp_path))            # no cc, gcc, clang
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    ck = check(master_scenario(chain()))
    with caplog.at_level(logging.WARNING, logger="cosim"):
        a = run_checked(ck)
        b = run_checked(ck)
    assert a.loop == b.loop == "python" and a.complete
    warned = [r.getMessage() for r in caplog.records if "Python loop" in r.getMessage()]
    assert len(warned) == 1 and "no C compiler" in warned[0]
    with pytest.raises(RuntimeError, match="C loop was asked for"):
        Master(ck, "c")._runner()


def test_the_c_loop_is_compiled_once_into_the_cache(monkeypatch, tmp_path):
    monkeypatch.setattr(native_loop, "_cached", {})
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path))
    assert native_loop.library() is not None
    built = list(tmp_path.glob("loop-*.so"))
    assert len(built) == 1
    mtime = built[0].stat().st_mtime_ns
    monkeypatch.setattr(native_loop, "_cached", {})
    assert native_loop.library() is not None
    assert built[0].stat().st_mtime_ns == mtime            # reused, not rebuilt
