"""cosim runs FMI 3.0 co-simulation FMUs, alone and mixed with FMI 2 ones: the paper scenario on
the FMI 3 native FMUs gives the FMI 2 native FMUs' numbers bit for bit (all FMI 3, FMI 3 plant
with FMI 2 estimator and controller, both loops, Gauss-Seidel and Jacobi), values cross the
versions (Float64 = Real, Int32 = Integer, Boolean = Boolean through the bool <-> int
conversion), mismatched types are refused with both ends named, and fmi3DoStep's out-flags
(terminateSimulation, earlyReturn, eventHandlingNeeded) and statuses are handled as
docs/master.md says (tests/master_fmi3_fmus/Flags3.c misbehaves on request)."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pytest
from master_fmi3_fmus.build import build as build_flags3
from tolerances import assert_close_rel

from cosim.api import check, run_scenario
from cosim.cli import main
from cosim.errors import BadInput
from cosim.fmu import read_model_info
from cosim.stepping import Master, run_checked

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
PAPER = "paper_takeoff_hover_landing.json"
MODEL_OF = {"controller": "FalseGapController", "plant": "MaglevPlanarMotor",
            "estimator": "PowerEstimator"}


@pytest.fixture(scope="module")
def flags3(tmp_path_factory) -> str:
    return str(build_flags3(tmp_path_factory.mktemp("flags3")))


@pytest.fixture(scope="module")
def feedthrough(fmi3_test_fmus) -> str:
    """tests/fmi3_fmus' Feedthrough (every FMI 3 type)."""
    return str(fmi3_test_fmus["Feedthrough"])


def paper(paths: dict[str, Path], every_output: bool = True, short: bool = False,
          **experiment) -> dict:
    """The paper scenario with the given instance -> FMU paths (every output recorded);
    short: to 0.2 s with the landing command at 0.1 s (takeoff, hover, landing, landed: every
    mode and both contact states, in a fifth of the steps)."""
    doc = json.loads((SCENARIOS / PAPER).read_text())
    doc.pop("metrics", None)
    if every_output:
        doc["outputs"] = {}
    for inst, path in paths.items():
        doc["fmus"][inst]["path"] = str(path)
    if short:
        doc["experiment"]["stop"] = 0.2
        doc["events"][1]["time"] = 0.1
    doc["experiment"].update(experiment)
    return doc


def versions(native_fmus, native3_fmus, plant: int, others: int) -> dict[str, Path]:
    sets = {2: native_fmus, 3: native3_fmus}
    return {inst: sets[plant if inst == "plant" else others][model]
            for inst, model in MODEL_OF.items()}


def test_model_info_reads_fmi3_types_units_causalities(native3_fmus, flags3):
    info = read_model_info(native3_fmus["FalseGapController"])
    assert info.fmi_version == "3.0" and info.fmi == 3
    v = info.variables
    assert (v["P_z"].type, v["P_z"].kind, v["P_z"].unit, v["P_z"].causality) == \
        ("Float64", "Real", "W", "input")
    assert (v["mode"].type, v["mode"].kind) == ("Int32", "Integer")
    assert (v["levitate"].type, v["levitate"].kind) == ("Boolean", "Boolean")
    assert v["time"].causality == "independent" and v["time"].fmi == 3
    assert info.capabilities["hasEventMode"] is False
    f = read_model_info(flags3)
    assert f.problems == [] and f.variables["t_flag"].unit == "s"


@pytest.mark.parametrize("flavour", ["all FMI 3", "FMI 3 plant, FMI 2 estimator and controller"])
def test_paper_csv_equals_the_fmi2_run_byte_for_byte(native_fmus, native3_fmus, tmp_path, flavour):
    """The scenario as shipped (its CSV columns, its events, its metrics) through cosim's API:
    the same CSV bytes as on the FMI 2 native FMUs."""
    doc = json.loads((SCENARIOS / PAPER).read_text())
    ref = run_scenario(doc, base_dir=SCENARIOS, fmu_dir=native_fmus["MaglevPlanarMotor"].parent,
                       outdir=tmp_path / "fmi2", plots=False)
    if flavour == "all FMI 3":
        res = run_scenario(doc, base_dir=SCENARIOS,
                           fmu_dir=native3_fmus["MaglevPlanarMotor"].parent,
                           outdir=tmp_path / "fmi3", plots=False)
    else:
        res = run_scenario(doc, base_dir=SCENARIOS,
                           fmus={k: str(p) for k, p in versions(native_fmus, native3_fmus, 3,
                                                                 2).items()},
                           outdir=tmp_path / "fmi3", plots=False)
    name = doc["outputs"]["file"]
    a, b = (tmp_path / d / name for d in ("fmi2", "fmi3"))
    assert a.read_bytes() == b.read_bytes()
    assert len(a.read_text().splitlines()) == 100002
    assert (tmp_path / "fmi2" / "paper_takeoff_hover_landing.units.csv").read_text() == \
        (tmp_path / "fmi3" / "paper_takeoff_hover_landing.units.csv").read_text()
    assert res.summary["metrics"] == ref.summary["metrics"]
    assert res.complete and res.summary["master"]["loop"] == "c"
    assert res.summary["fmus"]["plant"]["fmi_version"] == "3.0"
    assert res.summary["fmus"]["estimator"]["fmi_version"] == ("3.0" if flavour == "all FMI 3"
                                                               else "2.0")


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("plant, others", [(3, 3), (3, 2), (2, 3)])
def test_every_output_equal_in_both_loops(native_fmus, native3_fmus, algorithm, plant, others):
    """Every output of every FMU, C loop and Python loop, against the FMI 2 run."""
    ref = run_checked(check(paper(versions(native_fmus, native3_fmus, 2, 2), short=True,
                                  algorithm=algorithm)), loop="c")
    ck = check(paper(versions(native_fmus, native3_fmus, plant, others), short=True,
                     algorithm=algorithm))
    for loop in ("c", "python"):
        out = run_checked(ck, loop=loop)
        assert out.complete and out.loop == loop
        assert out.recording.columns == ref.recording.columns
        assert np.array_equal(out.recording.values, ref.recording.values), loop
    z = out.recording.values[:, out.recording.columns.index("plant.z")]
    assert len(z) == 20001 and z.max() > 0.9e-3 and z[-1] == 0.0


def test_naive_scenario_on_the_fmi3_desired_gap_controller(native_fmus, native3_fmus):
    doc = json.loads((SCENARIOS / "naive_desired_gap.json").read_text())
    doc.pop("metrics", None)
    doc["outputs"] = {}
    a = run_scenario(doc, base_dir=SCENARIOS, fmu_dir=native_fmus["MaglevPlanarMotor"].parent,
                     plots=False)
    b = run_scenario(doc, base_dir=SCENARIOS, fmu_dir=native3_fmus["MaglevPlanarMotor"].parent,
                     plots=False)
    assert "DesiredGapController" in str(b.summary["fmus"]["controller"]["path"])
    assert a.columns == b.columns and np.array_equal(a.values, b.values)


def test_the_fmi2_plan_keeps_the_fmi2_loop(native_fmus, native3_fmus):
    """FMI 2 plans run cosim_loop (no FMI 3 branch in it); FMI 3 ones cosim_loop_mixed."""
    for plant, fmi3 in ((2, False), (3, True)):
        m = Master(check(paper(versions(native_fmus, native3_fmus, plant, 2), stop=0.001)))
        m.initialize()
        assert m.plan.fmi3 is fmi3
        fns = {op.function for op in m.plan.ops() if hasattr(op, "function")}
        assert ("fmi3DoStep" in fns) is fmi3 and ("fmi3GetFloat64" in fns) is fmi3
        m.close()


def relay_doc(native_fmus, flags3) -> dict:
    """The short paper run on the FMI 2 native FMUs with two FMI 3 Flags3 instances: `relay` carries
    the levitate command (events on its FMI 3 Boolean input, its output to the FMI 2
    controller's Boolean input), `probe` takes the FMI 2 plant's Boolean contact and the
    controller's Integer mode into its FMI 3 Boolean and Int32 inputs."""
    doc = paper(versions(native_fmus, None, 2, 2), every_output=False, short=True)
    del doc["fmus"]["controller"]["parameters"]["levitate"]
    doc["fmus"]["relay"] = {"path": flags3, "parameters": {"b_in": False, "e_in": 1}}
    doc["fmus"]["probe"] = {"path": flags3, "parameters": {"e_in": 1}}
    doc["connections"] += [{"from": "relay.b_out", "to": "controller.levitate"},
                           {"from": "plant.contact", "to": "probe.b_in"},
                           {"from": "controller.mode", "to": "probe.k_in"},
                           {"from": "controller.mode", "to": "relay.k_in"}]
    for e in doc["events"]:
        e["variable"] = "relay.b_in"
    doc["experiment"]["order"] = ["relay", "controller", "plant", "estimator", "probe"]
    doc["outputs"]["variables"] += ["probe.b_out", "probe.k_out", "relay.b_out"]
    return doc


@pytest.mark.parametrize("loop", ["c", "python"])
def test_booleans_and_integers_cross_the_versions(native_fmus, flags3, loop):
    ref = run_checked(check(paper(versions(native_fmus, None, 2, 2), every_output=False,
                                  short=True)), loop="c")
    out = run_checked(check(relay_doc(native_fmus, flags3)), loop=loop)
    assert out.complete
    rec = out.recording
    col = {c: rec.values[:, j] for j, c in enumerate(rec.columns)}
    for j, c in enumerate(ref.recording.columns):        # the paper run, unchanged
        assert np.array_equal(col[c], ref.recording.values[:, j]), c
    assert np.array_equal(col["probe.b_out"], col["plant.contact"])
    assert np.array_equal(col["probe.k_out"], col["controller.mode"])
    assert set(np.unique(col["plant.contact"])) == {0.0, 1.0}
    assert set(np.unique(col["relay.b_out"])) == {0.0, 1.0}
    assert set(np.unique(col["controller.mode"])) == {0.0, 1.0, 2.0, 3.0}
    assert dict(zip(rec.columns, rec.types, strict=True))["probe.b_out"] == "Boolean"


def test_type_mismatch_names_both_ends_and_types(native_fmus, flags3, capsys):
    doc = paper(versions(native_fmus, None, 2, 2), every_output=False)
    doc["fmus"]["f"] = {"path": flags3}
    doc["connections"] += [{"from": "f.k_out", "to": "estimator.u_A1"},
                           {"from": "controller.mode", "to": "f.b_in"},
                           {"from": "plant.z", "to": "f.k_in"}]
    doc["connections"][1] = {"from": "plant.u_A2", "to": "estimator.u_A2"}
    doc["connections"].insert(2, {"from": "plant.u_A3", "to": "estimator.u_A3"})
    with pytest.raises(BadInput) as e:
        check(doc)
    text = e.value.report()
    assert ("f.k_out -> estimator.u_A1: FMI 3 Int32 -> FMI 2 Real (no conversion is done; "
            "FMI 2 Real = FMI 3 Float64, FMI 2 Integer = FMI 3 Int32 and Boolean = Boolean "
            "connect across versions; other types only to the same type)") in text
    assert "controller.mode -> f.b_in: FMI 2 Integer -> FMI 3 Boolean" in text
    assert "plant.z -> f.k_in: FMI 2 Real -> FMI 3 Int32" in text
    assert "$.connections[" in text


def test_fmi3_start_values_are_type_and_range_checked(feedthrough):
    doc = {"format": "1.0", "fmus": {"ft": {"path": feedthrough, "parameters": {
        "Int8_input": 300, "UInt16_input": -1, "Float32_input": True,
        "Boolean_input": 1, "Int64_input": 2**63 - 1, "UInt64_input": 2**64 - 1}}},
        "experiment": {"stop": 0.3, "step": 0.1, "unconnected_inputs": "use-start"}}
    with pytest.raises(BadInput) as e:
        check(doc)
    text = e.value.report()
    assert "ft.Int8_input: type mismatch: value 300 (integer) for Int8 variable (out of its " \
           "range -128 .. 127)" in text
    assert "UInt16_input: type mismatch: value -1 (integer) for UInt16 variable (out of its " \
           "range 0 .. 65535)" in text
    assert "Float32_input: type mismatch: value true (boolean) for Float32" in text
    assert "Boolean_input: type mismatch: value 1 (integer) for Boolean" in text
    assert "Int64_input" not in text and "UInt64_input" not in text


@pytest.mark.parametrize("loop", ["c", "python"])
def test_every_fmi3_type_through_two_feedthroughs(feedthrough, loop):
    """FMI 3 -> FMI 3 for every numeric type and Boolean at its extremes (Int64/UInt64 within
    the float64 recording's exact range), events on FMI 3 inputs."""
    extremes = {"Float32": 3.0e38, "Float64": -1.7e308, "Int8": -128, "UInt8": 255,
                "Int16": -32768, "UInt16": 65535, "Int32": -2**31, "UInt32": 2**32 - 1,
                "Int64": -2**53, "UInt64": 2**53, "Boolean": True}
    doc = {"format": "1.0",
           "fmus": {"a": {"path": feedthrough, "parameters": {
               f"{t}_input": v for t, v in extremes.items()}},
               "b": {"path": feedthrough}},
           "connections": [{"from": f"a.{t}_output", "to": f"b.{t}_input"} for t in extremes],
           "events": [{"time": 0.2, "variable": "a.Boolean_input", "value": False},
                      {"time": 0.2, "variable": "a.Int8_input", "value": 127}],
           "experiment": {"stop": 0.4, "step": 0.1, "unconnected_inputs": "use-start",
                          "order": ["a", "b"]},
           "outputs": {"variables": [f"b.{t}_output" for t in extremes]}}
    out = run_checked(check(doc), loop=loop)
    assert out.complete
    col = {c: out.recording.values[:, j] for j, c in enumerate(out.recording.columns)}
    for t, v in extremes.items():
        expect = float(np.float32(v)) if t == "Float32" else float(v)
        got = col[f"b.{t}_output"]
        if t in ("Boolean", "Int8"):
            after = 0.0 if t == "Boolean" else 127.0
            # set at grid point 2 (row 2 is recorded before the step), seen by b after it
            assert list(got) == [expect, expect, expect, after, after], t
        else:
            assert np.all(got == expect), (t, got)


def flags_doc(flags3, flag: int, **params) -> dict:
    return {"format": "1.0",
            "fmus": {"a": {"path": flags3, "parameters": {"flag": flag, "t_flag": 0.5,
                                                          "b_in": True, "k_in": 3, "e_in": 1,
                                                          **params}}},
            "experiment": {"start": 0.0, "stop": 1.0, "step": 0.1}}


@pytest.mark.parametrize("loop", ["c", "python"])
@pytest.mark.parametrize("flag, status", [(1, ""), (4, " (status Discard)"),
                                          (6, " (status Warning)")])
def test_terminate_simulation_ends_the_run_cleanly(flags3, loop, flag, status):
    """The step from 0.5 s asks to terminate and reaches 0.6 s (status OK or Warning, or
    Discard with lastSuccessfulTime = t + h): it is the run's last step, its row is kept."""
    out = run_checked(check(flags_doc(flags3, flag)), loop=loop)
    assert out.complete and out.failure is None
    e = out.ended_by
    assert (e.instance, e.time, e.step, e.last_successful_time, e.reached) == \
        ("a", 0.6000000000000001, 6, 0.6, True)         # t_6 = 6 * 0.1; the FMU's 0.5 + 0.1
    assert e.reason == "fmi3DoStep returned terminateSimulation = true" + status
    assert list(out.recording.time) == [0.1 * k for k in range(7)]
    assert list(out.recording.values[:, out.recording.columns.index("a.x")]) == \
        [0.0, 0.1, 0.2, 0.30000000000000004, 0.4, 0.5, 0.6]


def test_terminate_simulation_exits_0_with_ended_by(flags3, tmp_path, capsys):
    path = tmp_path / "s.json"
    path.write_text(json.dumps(flags_doc(flags3, 1)))
    assert main(["run", str(path), "-o", str(tmp_path / "out"), "-q", "--no-plots"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["complete"] and summary["ended_by"]["reason"] == \
        "fmi3DoStep returned terminateSimulation = true"
    assert summary["steps_done"] == 6 and summary["rows"] == 7


@pytest.mark.parametrize("loop", ["c", "python"])
def test_early_return_is_a_failure(flags3, loop, tmp_path):
    out = run_checked(check(flags_doc(flags3, 2)), loop=loop)
    f = out.failure
    assert not out.complete and (f.instance, f.time, f.step) == ("a", 0.5, 5)
    assert f.function == "fmi3DoStep [earlyReturn = true]"
    assert "flag 2 at t = 0.5" in f.log            # the FMU's own message, via its logger
    assert any("earlyReturnAllowed = false" in m and "lastSuccessfulTime = 0.55" in m
               for m in f.log)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(flags_doc(flags3, 2)))
    assert main(["run", str(path), "-o", str(tmp_path / "out"), "-q", "--no-plots"]) == 1
    assert (tmp_path / "out" / "results.incomplete.csv").is_file()


@pytest.mark.parametrize("loop", ["c", "python"])
def test_discard_without_terminate_is_a_failure(flags3, loop):
    out = run_checked(check(flags_doc(flags3, 5)), loop=loop)
    f = out.failure
    assert (f.function, f.status, f.step) == ("fmi3DoStep", 2, 5)
    assert any("Discard without terminateSimulation" in m for m in f.log)


@pytest.mark.parametrize("loop", ["c", "python"])
def test_event_handling_needed_is_logged_once_and_stepping_goes_on(flags3, loop, caplog):
    with caplog.at_level(logging.WARNING, logger="cosim"):
        out = run_checked(check(flags_doc(flags3, 3)), loop=loop)
    assert out.complete and out.ended_by is None and out.steps_done == 10
    lines = [r.getMessage() for r in caplog.records if "eventHandlingNeeded" in r.getMessage()]
    assert lines == ["a: fmi3DoStep returned eventHandlingNeeded = true at t=0.5 (step 5); "
                     "cosim does not use event mode (eventModeUsed = false), so it goes on "
                     "stepping (further requests of this FMU are not shown)"]
    assert out.warnings == lines


@pytest.mark.parametrize("loop", ["c", "python"])
def test_event_handling_needed_of_two_instances_in_one_range(flags3, loop):
    doc = flags_doc(flags3, 3)
    doc["fmus"]["b"] = {"path": flags3, "parameters": {"flag": 3, "t_flag": 0.7, "b_in": True,
                                                       "k_in": 3, "e_in": 1}}
    out = run_checked(check(doc), loop=loop)
    assert out.complete
    assert [w.split(";")[0] for w in out.warnings] == [
        "a: fmi3DoStep returned eventHandlingNeeded = true at t=0.5 (step 5)",
        "b: fmi3DoStep returned eventHandlingNeeded = true at t=0.7000000000000001 (step 7)"]


def test_fmi3_warnings_reach_the_fmu_log(flags3, caplog):
    doc = flags_doc(flags3, 6)
    with caplog.at_level(logging.WARNING):
        out = run_checked(check(doc), loop="c")
    assert out.ended_by is not None
    assert "[a] flag 6 at t = 0.5" in [r.getMessage() for r in caplog.records
                                        if r.name == "cosim.fmu"]
    assert "a: fmi3DoStep returned Warning at t=0.5 (step 5)" in out.warnings


def test_info_shows_the_fmi_version_and_fmi3_types(native3_fmus, capsys):
    assert main(["info", str(native3_fmus["FalseGapController"])]) == 0
    text = capsys.readouterr().out
    assert "FMI 3.0" in text
    assert any(ln.split()[:2] == ["P_z", "Float64"] for ln in text.splitlines())
    assert any(ln.split()[:2] == ["mode", "Int32"] for ln in text.splitlines())
    assert main(["info", "--json", str(native3_fmus["FalseGapController"])]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["fmi_version"] == "3.0"
    assert {r["name"]: r["type"] for r in doc["inputs"]} == {"P_z": "Float64",
                                                             "levitate": "Boolean"}


def test_check_initialises_fmi3_fmus(native_fmus, native3_fmus, tmp_path, capsys):
    doc = paper(versions(native_fmus, native3_fmus, 3, 3))
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    assert main(["check", str(path)]) == 0
    text = capsys.readouterr().out
    assert "(every FMU initialised)" in text
    assert "(model MaglevPlanarMotor, FMI 3.0, guid" in text
    doc["fmus"]["estimator"]["parameters"]["window"] = 0      # the FMU refuses it
    path.write_text(json.dumps(doc))
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "fmi3ExitInitializationMode" in err or "fmi3EnterInitializationMode" in err
    assert "window = 0 must be >= 1" in err


def test_ssp_export_and_import_of_a_mixed_scenario(native_fmus, native3_fmus, tmp_path, capsys):
    paths = versions(native_fmus, native3_fmus, 3, 2)
    doc = paper(paths, every_output=False, stop=0.05)
    doc["events"] = doc["events"][:1]
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    ssp = tmp_path / "mixed.ssp"
    assert main(["export-ssp", str(path), "-o", str(ssp)]) == 0
    assert main(["run", str(ssp), "-o", str(tmp_path / "ssp"), "-q", "--no-plots"]) == 0
    assert main(["run", str(path), "-o", str(tmp_path / "json"), "-q", "--no-plots"]) == 0
    a = run_scenario(doc, plots=False)
    from fmpy.util import read_csv

    b = read_csv(str(tmp_path / "ssp" / "mixed.csv"))
    for c in a.columns:
        assert np.array_equal(a[c], b[c]), c


def test_csv_writes_fmi3_floats_with_repr_and_64_bit_integers_exactly(feedthrough, tmp_path):
    values = {"Float32": 0.1, "Float64": 0.1, "Int64": -2**63, "UInt64": 2**64 - 1,
              "UInt32": 2**32 - 1, "Boolean": True}
    doc = {"format": "1.0",
           "fmus": {"a": {"path": feedthrough, "parameters": {
               f"{t}_input": v for t, v in values.items()}}},
           "experiment": {"stop": 0.1, "step": 0.1, "unconnected_inputs": "use-start"},
           "outputs": {"variables": [f"a.{t}_output" for t in values]}}
    run_scenario(doc, outdir=tmp_path, plots=False)
    lines = (tmp_path / "results.csv").read_text().splitlines()
    assert lines[0] == "time," + ",".join(f"a.{t}_output" for t in values)
    f32 = repr(float(np.float32(0.1)))
    assert lines[1:] == [f"{t},{f32},0.1,-9223372036854775808,18446744073709551615,"
                         "4294967295,1" for t in ("0.0", "0.1")]


def test_a_library_lacking_an_fmi3_function_fails_with_its_name(tmp_path):
    broken = str(build_flags3(tmp_path, omit=("fmi3GetClock",)))
    out = run_checked(check(flags_doc(broken, 0)))
    f = out.failure
    assert (f.instance, f.function, f.step) == ("a", "loading Flags3.fmu", 0)
    assert any("cannot load the FMU's library binaries/x86_64-linux/Flags3.so" in m
               and "fmi3GetClock" in m for m in f.log), f.log


@pytest.fixture(scope="module")
def fmi3_models(fmi3_test_fmus):
    """tests/fmi3_fmus' BouncingBall, VanDerPol and Terminator."""
    return {n: str(fmi3_test_fmus[n]) for n in ("BouncingBall", "VanDerPol", "Terminator")}


@pytest.mark.parametrize("name, outputs", [("BouncingBall", ["h", "v", "bounces"]),
                                           ("VanDerPol", ["x0", "x1"])])
def test_fmi3_models_run_as_under_fmpy(fmi3_models, name, outputs):
    """The same trajectories as fmpy.simulate_fmu (which accumulates its time, t += h, where
    cosim steps from start + k h: a few ulps apart)."""
    from fmpy import simulate_fmu

    ref = simulate_fmu(fmi3_models[name], output=outputs)
    h = float(ref["time"][1] - ref["time"][0])
    doc = {"format": "1.0", "fmus": {"m": {"path": fmi3_models[name]}},
           "experiment": {"stop": float(ref["time"][-1]), "step": h}}
    res = run_scenario(doc, plots=False)
    assert len(res.time) == len(ref)
    # the bound of tests/test_fmi3_fmus.py::test_cosim_run_equals_fmpy: 4096 ulp of each
    # output's magnitude (times a few ulps apart along the trajectory)
    for o in outputs:
        assert_close_rel(res[f"m.{o}"], ref[o], 4096, np.abs(ref[o]).max(), o)


@pytest.mark.parametrize("loop", ["c", "python"])
def test_the_terminator_ends_the_run_at_t_stop(fmi3_models, loop):
    doc = {"format": "1.0", "fmus": {"t": {"path": fmi3_models["Terminator"],
                                           "parameters": {"t_stop": 0.35}}},
           "experiment": {"stop": 2.0, "step": 0.1}}
    out = run_checked(check(doc), loop=loop)
    assert out.complete and out.ended_by is not None
    # the step from 0.3 s passes t_stop and asks to terminate: it is taken, the last one
    assert (out.ended_by.instance, out.ended_by.step) == ("t", 4)
    assert out.ended_by.reason == "fmi3DoStep returned terminateSimulation = true"
    steps = out.recording.values[:, out.recording.columns.index("t.steps")]
    assert list(steps) == [0, 1, 2, 3, 4]


@pytest.mark.parametrize("loop", ["c", "python"])
def test_fmi3_enumerations_connect_to_the_same_enumeration(flags3, loop):
    doc = {"format": "1.0",
           "fmus": {"a": {"path": flags3, "parameters": {"b_in": False, "k_in": 0,
                                                         "e_in": 2}},
                    "b": {"path": flags3, "parameters": {"b_in": False, "k_in": 0}}},
           "connections": [{"from": "a.e_out", "to": "b.e_in"}],
           "events": [{"time": 0.2, "variable": "a.e_in", "value": 3}],
           "experiment": {"stop": 0.4, "step": 0.1, "order": ["a", "b"]},
           "outputs": {"variables": ["b.e_out"]}}
    out = run_checked(check(doc), loop=loop)
    assert out.recording.types == ["Enumeration"]
    assert list(out.recording.values[:, 0]) == [2, 2, 2, 3, 3]
    assert list(out.recording.exact[0]) == [2, 2, 2, 3, 3]


def test_an_fmi3_enumeration_is_not_an_int64(flags3, feedthrough):
    doc = {"format": "1.0",
           "fmus": {"a": {"path": flags3}, "ft": {"path": feedthrough}},
           "connections": [{"from": "a.e_out", "to": "ft.Int64_input"},
                           {"from": "ft.Int64_output", "to": "a.e_in"}],
           "experiment": {"stop": 0.4, "step": 0.1, "unconnected_inputs": "use-start"}}
    with pytest.raises(BadInput) as e:
        check(doc)
    text = e.value.report()
    assert ("type mismatch: a.e_out -> ft.Int64_input: FMI 3 Enumeration -> FMI 3 Int64 (no "
            "conversion is done; an Enumeration connects only to the same enumeration") in text
    assert "ft.Int64_output -> a.e_in: FMI 3 Int64 -> FMI 3 Enumeration" in text


def test_array_connections_and_structural_parameters_are_refused(flags3):
    doc = flags_doc(flags3, 0, n_arr=4)
    doc["fmus"]["b"] = {"path": flags3, "parameters": {"b_in": False, "e_in": 1}}
    doc["connections"] = [{"from": "a.arr", "to": "b.k_in"}]
    with pytest.raises(BadInput) as e:
        check(doc)
    text = e.value.report()
    assert ("a.n_arr: cannot be given a value: it is a structural parameter (FMI 3), which "
            "needs configuration mode; cosim does not support it") in text
    assert "a.arr -> b.k_in: FMI 3 Float64[] connections are not supported" in text


ARRAY_COLUMNS = ["a.arr[1]", "a.arr[2]", "a.arr[3]",
                 "a.mat[1,1]", "a.mat[1,2]", "a.mat[2,1]", "a.mat[2,2]"]


@pytest.mark.parametrize("loop", ["c", "python"])
def test_array_outputs_are_recorded_element_wise_as_fmpy_gives_them(flags3, loop):
    """Recording every output, or naming an array (a pattern too), records each element as
    a column y[1], y[2], ... (A[1,1], A[1,2], ... row-major), the values fmpy's own
    simulation of the FMU gives, bit for bit: the same fmi3GetFloat64/Int32 values, read
    with one value reference per array (nValues = its size)."""
    import fmpy

    doc = flags_doc(flags3, 0)
    ck = check(doc)
    assert not ck.warnings
    out = run_checked(ck, loop=loop)
    assert out.complete and out.loop == loop
    assert out.recording.columns == ["a.x", "a.steps", "a.b_out", "a.k_out", "a.e_out",
                                     *ARRAY_COLUMNS]
    assert out.recording.types[-7:] == ["Float64"] * 3 + ["Int32"] * 4
    ref = fmpy.simulate_fmu(flags3, stop_time=1.0, output_interval=0.1,
                            output=["arr", "mat"], fmi_type="CoSimulation")
    col = {c: out.recording.values[:, j] for j, c in enumerate(out.recording.columns)}
    assert len(ref) == out.recording.n_rows == 11
    # exact: the FMU's values (of its step count, not of the time, which fmpy accumulates
    # and cosim takes from the grid), copied, never computed by the master
    for i in range(3):
        assert np.array_equal(col[f"a.arr[{i + 1}]"], ref["arr"][:, i])
    for r in range(2):
        for c in range(2):
            assert np.array_equal(col[f"a.mat[{r + 1},{c + 1}]"], ref["mat"][:, r, c])
    # naming the array, or a pattern matching it, records the same columns
    for names in (["a.x", "a.arr", "a.mat"], ["a.x", "a.arr", "a.m*"]):
        doc["outputs"] = {"variables": names}
        named = run_checked(check(doc), loop=loop)
        assert named.recording.columns == ["a.x", *ARRAY_COLUMNS]
        assert np.array_equal(named.recording.values[:, 1:], out.recording.values[:, -7:])


def test_array_elements_in_the_results_file(flags3, tmp_path):
    """The CSV header names the elements; the units file and the summary list them."""
    from cosim import run_scenario

    doc = flags_doc(flags3, 0)
    doc["outputs"] = {"variables": ["a.arr", "a.mat"]}
    res = run_scenario(doc, outdir=tmp_path / "o", plots=False)
    lines = (tmp_path / "o" / "results.csv").read_text().splitlines()
    assert lines[0] == "time," + ",".join(ARRAY_COLUMNS)
    assert lines[2] == "0.1,1.25,2.25,3.25,10,11,12,13"
    assert [c["name"] for c in res.summary["columns"]][1:] == ARRAY_COLUMNS


@pytest.mark.parametrize("env, loop", [("python", "python"), ("c", "c")])
def test_cosim_loop_env_picks_the_loop_for_fmi3_runs(flags3, feedthrough, monkeypatch, env,
                                                     loop):
    from cosim import native_loop

    monkeypatch.setenv("COSIM_LOOP", env)
    monkeypatch.setattr(native_loop, "_cached", {})
    doc = flags_doc(flags3, 1)
    doc["fmus"]["ft"] = {"path": feedthrough}
    doc["connections"] = [{"from": "a.b_out", "to": "ft.Boolean_input"},
                          {"from": "a.x", "to": "ft.Float64_input"}]
    doc["experiment"].update(unconnected_inputs="use-start", one_sided_units="warn")
    with pytest.raises(BadInput, match=r"unit mismatch: a.x -> ft.Float64_input: 's' -> '1'"):
        check(doc)
    doc["connections"].pop()
    res = run_scenario(doc, plots=False)
    assert res.summary["master"]["loop"] == loop
    assert res.summary["ended_by"]["instance"] == "a"
    assert list(res["ft.Boolean_output"]) == [1.0] * 7    # 0 .. 0.6 s: the last step kept
