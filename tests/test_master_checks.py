"""Every class of bad input: exact message parts and exit code 2, nothing stepped/written."""

from __future__ import annotations

import json
import zipfile

import pytest

from cosim import BadInput, check
from cosim.cli import main


def base():
    return {
        "format": "1.0",
        "fmus": {
            "src": {"path": "Ramp", "parameters": {"gain": 2.0}},
            "g": {"path": "Gain", "parameters": {"k": 3.0, "v": 0.0, "w": 0.0, "n": 1,
                                                 "b": False, "enable": True}},
        },
        "connections": [{"from": "src.y", "to": "g.u"}],
        "experiment": {"stop": 1.0, "step": 0.1},
        "outputs": {"variables": ["g.y"]},
    }


def cli(capsys, *args):
    rc = main([str(a) for a in args])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def bad(capsys, master_scenario, doc, *extra, cmd="check", name="scenario.json"):
    path = master_scenario(doc, name)
    rc, out, err = cli(capsys, cmd, path, *extra)
    assert rc == 2, (out, err)
    assert str(path) in err  # every error names the scenario file
    return err


def test_valid_base_passes(capsys, master_scenario):
    rc, out, err = cli(capsys, "check", master_scenario(base()))
    assert rc == 0, err
    assert "src.y -> g.u   [$.connections[0]]" in out
    assert "order (derived from the connections): src -> g" in out
    assert "10 steps" in out


def test_invalid_json(capsys, tmp_path):
    p = tmp_path / "broken.json"
    p.write_text('{"format": "1.0",\n  "fmus": {,}}')
    rc, _, err = cli(capsys, "check", p)
    assert rc == 2
    assert err.startswith(f"error: {p}: invalid JSON at line 2 column 12")


def test_missing_scenario_file(capsys, tmp_path):
    rc, _, err = cli(capsys, "run", tmp_path / "nope.json")
    assert rc == 2
    assert f"{tmp_path / 'nope.json'}: scenario file not found" in err


@pytest.mark.parametrize("mutate, path, text", [
    (lambda d: d.pop("format"), "$", "'format' is a required property"),
    (lambda d: d.update(format="2.0"), "$.format", "'1.0' was expected"),
    (lambda d: d["experiment"].update(step=-0.1), "$.experiment.step",
     "less than or equal to the minimum of 0"),
    (lambda d: d["connections"][0].update(via="x"), "$.connections[0]",
     "Additional properties are not allowed ('via' was unexpected)"),
    (lambda d: d["experiment"].update(algorithm="newton"), "$.experiment.algorithm",
     "'newton' is not one of ['gauss-seidel', 'jacobi']"),
    (lambda d: d["connections"][0].update(to="novar"), "$.connections[0].to",
     "'novar' does not match"),
])
def test_schema_errors_name_the_json_path(capsys, master_scenario, mutate, path, text):
    doc = base()
    mutate(doc)
    err = bad(capsys, master_scenario, doc)
    line = next(ln for ln in err.splitlines() if "schema:" in ln)
    assert f": {path}: schema: " in line
    assert text in line


def test_missing_fmu_file(capsys, master_scenario, tmp_path):
    doc = base()
    doc["fmus"]["g"]["path"] = "does/not/exist.fmu"
    err = bad(capsys, master_scenario, doc)
    assert "$.fmus.g.path: g: FMU file not found: " in err
    assert str(tmp_path / "does/not/exist.fmu") in err


def test_unreadable_fmu_files(capsys, master_scenario, tmp_path):
    (tmp_path / "text.fmu").write_text("not a zip")
    with zipfile.ZipFile(tmp_path / "empty.fmu", "w") as z:
        z.writestr("hello.txt", "hi")
    doc = base()
    doc["fmus"]["g"]["path"] = "text.fmu"
    doc["fmus"]["src"]["path"] = "empty.fmu"
    err = bad(capsys, master_scenario, doc)
    assert "$.fmus.g.path: g: not an FMU (not a zip archive): " in err
    assert "$.fmus.src.path: src: not an FMU (no modelDescription.xml): " in err


def test_unknown_variable_offers_closest_names(capsys, master_scenario):
    doc = base()
    doc["connections"][0]["to"] = "g.uu"
    doc["fmus"]["g"]["parameters"]["enabled"] = True
    err = bad(capsys, master_scenario, doc)
    assert ("$.connections[0].to: g.uu: unknown input 'uu' in FMU Gain.fmu; "
            "closest names: u") in err
    assert ("$.fmus.g.parameters.enabled: g.enabled: unknown parameter 'enabled' in FMU "
            "Gain.fmu; closest names: enable") in err


def test_unknown_instance(capsys, master_scenario):
    doc = base()
    doc["connections"][0]["from"] = "srcc.y"
    err = bad(capsys, master_scenario, doc)
    assert "$.connections[0].from: srcc: unknown FMU instance 'srcc'; instances: src, g " \
           "(closest: src)" in err


def test_causality_output_to_input_only(capsys, master_scenario):
    doc = base()
    doc["connections"] = [{"from": "g.enable", "to": "g.u"}, {"from": "src.y", "to": "g.y"}]
    err = bad(capsys, master_scenario, doc)
    assert ("causality: g.enable -> g.u: the source is an input; connections go from an "
            "output to an input") in err
    assert "causality: src.y -> g.y: the destination is an output" in err


def test_unconnected_input_policy(capsys, master_scenario):
    doc = base()
    del doc["fmus"]["g"]["parameters"]["v"]
    del doc["fmus"]["g"]["parameters"]["enable"]
    err = bad(capsys, master_scenario, doc)
    assert ("$.fmus.g: g: inputs neither connected nor given a value: v, enable") in err
    doc["experiment"]["unconnected_inputs"] = "use-start"
    rc, out, err = cli(capsys, "check", master_scenario(doc, "ok.json"))
    assert rc == 0
    assert "warning: " in err and "using the FMU's start values: v, enable" in err


def test_type_mismatch_no_conversion(capsys, master_scenario):
    doc = base()
    doc["connections"].append({"from": "src.count", "to": "g.w"})
    del doc["fmus"]["g"]["parameters"]["w"]
    doc["fmus"]["g"]["parameters"]["n"] = 2.5
    doc["fmus"]["src"]["parameters"]["label"] = 3
    err = bad(capsys, master_scenario, doc)
    assert ("$.connections[1]: g.w: type mismatch: src.count -> g.w: Integer -> Real "
            "(no conversion is done)") in err
    assert ("$.fmus.g.parameters.n: g.n: type mismatch: value 2.5 (number) for Integer "
            "variable") in err
    assert "$.fmus.src.parameters.label: src.label: type mismatch: value 3 (integer) for " \
           "String variable" in err


def test_unit_mismatch(capsys, master_scenario):
    doc = base()
    doc["connections"] = [{"from": "src.y", "to": "g.v"}]
    doc["fmus"]["g"]["parameters"]["u"] = 0.0
    del doc["fmus"]["g"]["parameters"]["v"]
    err = bad(capsys, master_scenario, doc)
    assert ("$.connections[0]: g.v: unit mismatch: src.y -> g.v: 'm' -> 'V' "
            "(no conversion is done)") in err


def test_one_sided_unit_warns_or_fails_by_policy(capsys, master_scenario):
    doc = base()
    doc["connections"] = [{"from": "src.y", "to": "g.w"}]
    doc["fmus"]["g"]["parameters"]["u"] = 0.0
    del doc["fmus"]["g"]["parameters"]["w"]
    rc, _, err = cli(capsys, "check", master_scenario(doc))
    assert rc == 0
    assert "warning: " in err and "unit on one side only: src.y -> g.w: m -> no unit" in err
    doc["experiment"]["one_sided_units"] = "error"
    err = bad(capsys, master_scenario, doc, name="strict.json")
    assert "error: " in err and "unit on one side only: src.y -> g.w: m -> no unit" in err


def test_input_fed_twice(capsys, master_scenario):
    doc = base()
    doc["fmus"]["r2"] = {"path": "Ramp"}
    doc["connections"].append({"from": "r2.y", "to": "g.u"})
    doc["fmus"]["g"]["parameters"]["u"] = 1.0
    err = bad(capsys, master_scenario, doc)
    assert ("$.connections[1]: g.u: input fed twice: by src.y ($.connections[0]) and by "
            "r2.y ($.connections[1])") in err
    assert ("$.fmus.g.parameters.u: g.u: input fed twice: connected from src.y "
            "($.connections[0]) and given a value here") in err


def test_events_on_variables_that_cannot_be_set(capsys, master_scenario):
    doc = base()
    doc["events"] = [
        {"time": 0.5, "variable": "g.y", "value": 1.0},
        {"time": 0.5, "variable": "src.offset", "value": 1.0},
        {"time": 0.5, "variable": "g.u", "value": 1.0},
        {"time": 0.5, "variable": "g.enable", "value": 1},
        {"time": 0.55, "variable": "g.k", "value": 1.0},
        {"time": -0.1, "variable": "g.k", "value": 1.0},
        {"time": 0.5, "variable": "g.internal", "value": 1.0},
    ]
    err = bad(capsys, master_scenario, doc)
    assert ("$.events[0].variable: g.y: an event cannot set a variable of causality output "
            "(only inputs and tunable parameters)") in err
    assert ("$.events[1].variable: src.offset: an event cannot set a fixed parameter") in err
    assert ("$.events[2].variable: g.u: an event cannot set a connected input (the "
            "connection from src.y, $.connections[0], overwrites it every step)") in err
    assert ("$.events[3].value: g.enable: type mismatch: event value 1 (integer) for Boolean "
            "variable") in err
    assert ("$.events[4].time: g.k: event time 0.55 is not on the step grid (start 0.0, step "
            "0.1); nearest grid points: 0.5 (step 5) and 0.6000000000000001 (step 6)") in err
    assert "$.events[5].time: g.k: event time -0.1 is before the start (0.0)" in err
    assert "$.events[6].variable: g.internal: an event cannot set a variable of causality " \
           "local" in err
    assert err.strip().endswith("7 errors")


def test_events_after_stop_are_ignored_with_a_warning(capsys, master_scenario):
    doc = base()
    doc["events"] = [{"time": 0.9, "variable": "g.k", "value": 1.0}]
    rc, out, err = cli(capsys, "check", master_scenario(doc), "--stop-time", "0.5")
    assert rc == 0
    assert ("warning: " in err and "$.events[0].time: g.k: event time 0.9 is after the stop "
            "(0.5): it is ignored") in err
    assert "events:" not in out


def test_stop_not_on_grid(capsys, master_scenario):
    doc = base()
    doc["experiment"]["stop"] = 1.05
    err = bad(capsys, master_scenario, doc)
    assert "$.experiment.step: stop - start = 1.05 is not a whole number of steps of 0.1" in err


def test_order_must_name_every_instance(capsys, master_scenario):
    doc = base()
    doc["experiment"]["order"] = ["g", "srx"]
    err = bad(capsys, master_scenario, doc)
    assert "$.experiment.order[1]: srx: order names unknown instance 'srx' (closest: src)" in err
    assert "$.experiment.order: order must list every instance; missing: src" in err


def test_fmu_swap_lists_missing_ports_and_what_it_has(capsys, master_scenario, master_fmus):
    doc = base()
    err = bad(capsys, master_scenario, doc, "--fmu", f"g={master_fmus['Renamed']}")
    assert (f"--fmu g={master_fmus['Renamed']}: g: the FMU given by --fmu "
            f"g={master_fmus['Renamed']} (Renamed.fmu) lacks 7 port(s) the scenario uses: "
            "b, enable, n, u, v, w, y") in err
    assert "  u (used at $.connections[0].to); it has instead: u_in" in err
    assert "  y (used at $.outputs.variables[0]); it has instead: y_out" in err
    assert "  enable (used at $.fmus.g.parameters.enable); it has instead: no similar name" in err


def test_fmu_swap_with_pattern_connections(capsys, master_scenario, master_fmus):
    doc = {
        "format": "1.0",
        "fmus": {"b1": {"path": "Bus", "parameters": {"u_a": 1.0, "u_b": 2.0, "u_c": 3.0}},
                 "b2": {"path": "Bus"}},
        "connections": [{"from": "b1.i_*", "to": "b2.u_*"}],
        "experiment": {"stop": 1.0, "step": 0.5},
    }
    err = bad(capsys, master_scenario, doc, "--fmu", f"b1={master_fmus['Gain']}")
    assert "(Gain.fmu) lacks 6 port(s) the scenario uses: i_a, i_b, i_c, u_a, u_b, u_c" in err
    assert "  i_a (used at $.connections[0].from); it has instead: " in err


def test_set_errors(capsys, master_scenario):
    path = master_scenario(base())
    rc, _, err = cli(capsys, "check", path, "--set", "gg.k=1")
    assert rc == 2
    assert "--set gg.k: --set names unknown instance 'gg'; instances: src, g (closest: g)" in err
    rc, _, err = cli(capsys, "check", path, "--set", "g.enable=3")
    assert rc == 2
    assert ("--set g.enable=3: g.enable: type mismatch: value 3 (integer) for Boolean "
            "variable") in err
    rc, _, err = cli(capsys, "check", path, "--set", "g.kk=3")
    assert rc == 2 and "unknown parameter 'kk' in FMU Gain.fmu; closest names: k" in err
    rc, _, err = cli(capsys, "check", path, "--set", "k3")
    assert rc == 2 and "--set: expected instance.variable=value, got 'k3'" in err
    rc, _, err = cli(capsys, "check", path, "--fmu", "nope.fmu")
    assert rc == 2 and "--fmu: expected instance=path.fmu, got 'nope.fmu'" in err
    rc, _, err = cli(capsys, "check", path, "--set", "g.y=1.0")
    assert rc == 2 and ("g.y: cannot be given a start value: it is an output (only parameters "
                        "and inputs can)") in err


def test_pattern_expansion_is_shown_and_must_pair_up(capsys, master_scenario):
    doc = {
        "format": "1.0",
        "fmus": {"b1": {"path": "Bus", "parameters": {"u_a": 1.0, "u_b": 2.0, "u_c": 3.0}},
                 "b2": {"path": "Bus"}},
        "connections": [{"from": "b1.i_*", "to": "b2.u_*"}],
        "experiment": {"stop": 1.0, "step": 0.5},
    }
    rc, out, err = cli(capsys, "check", master_scenario(doc))
    assert rc == 0, err
    assert "connections (3 after expansion):" in out
    for x in "abc":
        assert f"  b1.i_{x} -> b2.u_{x}   [$.connections[0]: b1.i_* -> b2.u_*]" in out
    doc["connections"] = [{"from": "b1.i_*", "to": "b2.u_?"}, {"from": "b1.i_*", "to": "b2.x*"}]
    err = bad(capsys, master_scenario, doc, name="bad.json")
    assert ("$.connections[1].to: b2.xa: pattern b1.i_* -> b2.x*: b1.i_a has no partner: no "
            "input 'xa' in FMU Bus.fmu") in err
    doc["connections"] = [{"from": "b1.i_*", "to": "b2.u_a"}]
    err = bad(capsys, master_scenario, doc, name="bad2.json")
    assert "$.connections[0]: pattern 'b1.i_*' -> 'b2.u_a': both sides need the same number " \
           "of wildcards" in err
    doc["connections"] = [{"from": "b1.q*", "to": "b2.z*"}]
    err = bad(capsys, master_scenario, doc, name="bad3.json")
    assert "pattern b1.q* -> b2.z* matches no output of b1 and no input of b2" in err


def test_bad_recorded_and_plotted_variables(capsys, master_scenario):
    doc = base()
    doc["outputs"] = {"variables": ["g.yy", "src.label", "g.zz*"],
                      "plots": [{"file": "a.png", "variables": ["g.nope"]}]}
    err = bad(capsys, master_scenario, doc)
    assert "$.outputs.variables[0]: g.yy: unknown variable 'yy' in FMU Gain.fmu; closest " \
           "names: y" in err
    assert "$.outputs.variables[1]: src.label: String variables cannot be recorded" in err
    assert "$.outputs.variables[2]: g: pattern 'zz*' matches no numeric variable" in err
    assert "$.outputs.plots[0].variables[0]: g.nope: unknown variable 'nope'" in err


def test_bad_input_writes_nothing_and_keeps_earlier_results(capsys, master_scenario, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text("earlier results\n")
    (out / "summary.json").write_text("{}\n")
    doc = base()
    doc["connections"][0]["to"] = "g.nope"
    err = bad(capsys, master_scenario, doc, "-o", out, cmd="run")
    assert "unknown input 'nope'" in err
    assert (out / "results.csv").read_text() == "earlier results\n"
    assert (out / "summary.json").read_text() == "{}\n"
    assert sorted(p.name for p in out.iterdir()) == ["results.csv", "summary.json"]
    fresh = tmp_path / "fresh"
    bad(capsys, master_scenario, doc, "-o", fresh, cmd="run")
    assert not fresh.exists()


def test_api_raises_bad_input_with_issues(master_scenario):
    doc = base()
    doc["connections"][0]["to"] = "g.nope"
    with pytest.raises(BadInput) as ei:
        check(master_scenario(doc))
    issue, unfed = ei.value.issues
    assert "inputs neither connected nor given a value: u" in unfed.message
    assert (issue.json_path, issue.fmu, issue.variable) == ("$.connections[0].to", "g", "nope")


def test_schema_file_is_valid_and_published():
    import jsonschema

    from cosim import schema

    s = schema()
    jsonschema.Draft202012Validator.check_schema(s)
    assert s["properties"]["format"]["const"] == "1.0"
    assert json.loads(json.dumps(s)) == s
