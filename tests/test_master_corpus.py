"""Bad input, one row per defect found: each gives exit 2 and a message naming what is wrong
and where (file, JSON path or SSP element, FMU, variable), never a traceback and never a
silent acceptance. The table grows with every defect found; a row says which command, which
files (written into a fresh folder), the exit code and a fragment the message must hold.

The rows of issue 23 (items 5 and 6) each failed on 2db306e: a traceback with exit 1, or
exit 0 with the input silently taken (marked "accepted" below)."""

from __future__ import annotations

import io
import json
import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from cosim.api import check
from cosim.cli import main
from cosim.ssp.export import export_ssp

INPUTS = {"k": 2.0, "u": 0.5, "v": 0.0, "w": 0.0, "n": 0, "b": False, "enable": True}
GAIN_DOC = {"format": "1.0",
            "fmus": {"g": {"path": "Gain", "parameters": INPUTS}},
            "experiment": {"stop": 1.0, "step": 0.1},
            "events": [{"time": 0.5, "variable": "g.enable", "value": False}],
            "outputs": {"variables": ["g.y"],
                        "plots": [{"file": "y.png", "variables": ["g.y"]}]}}


@dataclass
class Bad:
    id: str
    argv: list[str]                   # {d}: the case's folder; {Gain} etc.: test FMUs
    files: dict = field(default_factory=dict)    # name -> text, bytes or a maker(env)
    code: int = 2
    fragment: str = ""                # {d} replaced; a regular expression when re: prefix


def doc(**changes) -> str:
    """The Gain scenario with top-level changes (None removes a key)."""
    d = json.loads(json.dumps(GAIN_DOC))
    for k, v in changes.items():
        if v is None:
            d.pop(k, None)
        else:
            d[k] = v
    return json.dumps(d)


def with_outputs(**changes) -> str:
    return doc(outputs={**GAIN_DOC["outputs"], **changes})


# --- SSP packages: the Gain scenario exported, then its SystemStructure.ssd edited ------------
def ssp(*edits):
    def make(env) -> bytes:
        base = env["ssp"]
        with zipfile.ZipFile(base) as z:
            items = {n: z.read(n) for n in z.namelist()}
        ssd = items["SystemStructure.ssd"].decode()
        for old, new in edits:
            assert re.search(old, ssd), old
            ssd = re.sub(old, new, ssd, count=1)
        items["SystemStructure.ssd"] = ssd.encode()
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as z:
            for n, data in items.items():
                z.writestr(n, data)
        return buf.getvalue()
    return make


# --- FMUs edited ------------------------------------------------------------------------------
def fmu_with_entry(name: str):
    """The Gain FMU with one more zip entry of that name (e.g. an absolute path)."""
    def make(env) -> bytes:
        src = Path(env["Gain"])
        buf = io.BytesIO()
        with zipfile.ZipFile(src) as zin, zipfile.ZipFile(buf, "w") as z:
            for item in zin.infolist():
                z.writestr(item, zin.read(item.filename))
            z.writestr(zipfile.ZipInfo(name), b"escape")
        return buf.getvalue()
    return make


FMI3_TWICE = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Twice" instantiationToken="{0a}"
    variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Twice"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="1" causality="output" variability="continuous"/>
    <Float64 name="x" valueReference="2" causality="output" variability="continuous"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="1"/><Output valueReference="2"/></ModelStructure>
</fmiModelDescription>
"""


def fmi3_twice(env) -> bytes:
    import fmpy

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("modelDescription.xml", FMI3_TWICE)
        z.writestr(f"binaries/{fmpy.platform_tuple}/Twice{fmpy.sharedLibraryExtension}",
                   b"never loaded")
    return buf.getvalue()


def twice_doc() -> str:
    return json.dumps({"format": "1.0", "fmus": {"t": {"path": "Twice.fmu"}},
                       "experiment": {"stop": 1.0, "step": 0.1},
                       "outputs": {"variables": ["t.x"]}})


def nested(depth: int) -> str:
    return '{"format": "1.0", "fmus": ' + "[" * depth + "]" * depth + "}"


LONG = "p" * 1_000_000      # an echoed name this long must not make a megabyte message

CORPUS = [
    # JSON itself
    Bad("json duplicate key (accepted: the last won)",
        ["run", "{d}/s.json", "-o", "{d}/out"],
        {"s.json": doc()[:-1] + ', "experiment": {"stop": 2.0, "step": 0.5}}'},
        fragment='{d}/s.json: $: duplicate key "experiment"'),
    Bad("json duplicate key deeper",
        ["check", "{d}/s.json"],
        {"s.json": doc().replace('"k": 2.0', '"k": 2.0, "k": 3.0')},
        fragment='{d}/s.json: $.fmus.g.parameters: duplicate key "k"'),
    Bad("json number beyond a double (accepted as inf)",
        ["check", "{d}/s.json"], {"s.json": doc().replace('"k": 2.0', '"k": 1e400')},
        fragment="{d}/s.json: $.fmus.g.parameters.k: 1e400 is beyond a double's range"),
    Bad("json nested 100 000 deep (RecursionError)",
        ["check", "{d}/s.json"], {"s.json": nested(100_000)},
        fragment="{d}/s.json: the JSON is nested too deeply"),
    # the experiment
    Bad("stop 1e12 (AttributeError rows_done)",
        ["run", "{d}/s.json", "-o", "{d}/out"],
        {"s.json": doc(experiment={"stop": 1e12, "step": 0.1})},
        fragment="$.experiment.stop: stop - start = 1000000000000.0 s is 10000000000000 steps "
                 "of 0.1 s; cosim runs at most 1000000000 steps"),
    Bad("start -1e300 (a 300-digit number of steps in the message)",
        ["check", "{d}/s.json"], {"s.json": doc(experiment={"start": -1e300, "stop": 1.0,
                                                             "step": 0.1})},
        fragment="is 1.000e+301 steps of 0.1 s"),
    Bad("--stop-time inf", ["check", "{d}/s.json", "--stop-time", "inf"],
        {"s.json": doc()}, fragment="--stop-time: stop (inf) must be a finite number"),
    Bad("--step nan", ["check", "{d}/s.json", "--step", "nan"],
        {"s.json": doc()}, fragment="--step: step size (nan) must be a finite number"),
    # outputs
    Bad("outputs.file outside -o (accepted)", ["run", "{d}/s.json", "-o", "{d}/out"],
        {"s.json": with_outputs(file="../x.csv")},
        fragment="$.outputs.file: '../x.csv' is outside the output directory"),
    Bad("absolute plot path (accepted)", ["run", "{d}/s.json", "-o", "{d}/out"],
        {"s.json": with_outputs(plots=[{"file": "/tmp/cosim-corpus-y.png",
                                        "variables": ["g.y"]}])},
        fragment="$.outputs.plots[0].file: '/tmp/cosim-corpus-y.png' is outside the output "
                 "directory"),
    Bad("two plots, one file (one overwritten)", ["check", "{d}/s.json"],
        {"s.json": with_outputs(plots=[{"file": "y.png", "variables": ["g.y"]},
                                       {"file": "./y.png", "variables": ["g.ny"]}])},
        fragment="$.outputs.plots[1].file: 'y.png' is also the file of $.outputs.plots[0]"),
    # FMU files
    Bad("FMU file name of 300 characters (ENAMETOOLONG)", ["check", "{d}/s.json"],
        {"s.json": doc(fmus={"g": {"path": "g" * 300 + ".fmu", "parameters": INPUTS}})},
        fragment="re:\\$\\.fmus\\.g\\.path: g: cannot read the FMU file: File name too long"),
    Bad("absolute zip entry, cosim check", ["check", "{d}/s.json"],
        {"s.json": doc(fmus={"g": {"path": "evil.fmu", "parameters": INPUTS}}),
         "evil.fmu": fmu_with_entry("/tmp/cosim-corpus-escape")},
        fragment="g: unsafe path in the FMU (outside its folder): '/tmp/cosim-corpus-escape'"),
    Bad("absolute zip entry, cosim run (exit 1)", ["run", "{d}/s.json", "-o", "{d}/out"],
        {"s.json": doc(fmus={"g": {"path": "evil.fmu", "parameters": INPUTS}}),
         "evil.fmu": fmu_with_entry("/tmp/cosim-corpus-escape")},
        fragment="g: unsafe path in the FMU (outside its folder): '/tmp/cosim-corpus-escape'"),
    Bad("zip entry climbing out", ["check", "{d}/s.json"],
        {"s.json": doc(fmus={"g": {"path": "evil.fmu", "parameters": INPUTS}}),
         "evil.fmu": fmu_with_entry("resources/../../up.txt")},
        fragment="g: unsafe path in the FMU (outside its folder): 'resources/../../up.txt'"),
    Bad("FMI 3 FMU with two variables of one name (a warning, exit 0)",
        ["check", "{d}/s.json", "--no-init"],
        {"s.json": twice_doc(), "Twice.fmu": fmi3_twice},
        fragment="t: two variables named 'x' in Twice.fmu (value references 1 and 2)"),
    # SSP packages
    Bad("SSP stepSize fast", ["run", "{d}/s.ssp", "-o", "{d}/out"],
        {"s.ssp": ssp((r'(<cosim:Experiment [^>]*)stepSize="[^"]*"', r'\1stepSize="fast"'))},
        fragment="cosim:Experiment/@stepSize: 'fast' is not a number"),
    Bad("SSP stopTime never", ["run", "{d}/s.ssp", "-o", "{d}/out"],
        {"s.ssp": ssp((r'stopTime="[^"]*"', 'stopTime="never"'))},
        fragment="ssd:DefaultExperiment/@stopTime: 'never' is not a number"),
    Bad("SSP stopTime INF", ["run", "{d}/s.ssp", "-o", "{d}/out"],
        {"s.ssp": ssp((r'stopTime="[^"]*"', 'stopTime="INF"'))},
        fragment="ssd:DefaultExperiment/@stopTime: 'INF' is not a finite number"),
    Bad("SSP stopTime 1e12", ["run", "{d}/s.ssp", "-o", "{d}/out"],
        {"s.ssp": ssp((r'stopTime="[^"]*"', 'stopTime="1e12"'))},
        fragment="10000000000000 steps"),
    Bad("SSP event without a time", ["run", "{d}/s.ssp", "-o", "{d}/out"],
        {"s.ssp": ssp((r'(<cosim:Event) time="[^"]*"', r"\1"))},
        fragment="cosim:Event[1]: an event without a time"),
    Bad("SSP event value maybe (accepted as false)", ["run", "{d}/s.ssp", "-o", "{d}/out"],
        {"s.ssp": ssp((r'(<cosim:Event[^>]*) value="false"', r'\1 value="maybe"'))},
        fragment="cosim:Event[1]/@value: 'maybe' is not a Boolean (true, false, 1, 0)"),
    Bad("SSP parameter in a unit not the FMU's (ignored)", ["run", "{d}/s.ssp", "-o",
                                                           "{d}/out"],
        {"s.ssp": ssp((r'(<ssv:Real value="0.5") unit="m"', r'\1 unit="V"'))},
        fragment="ssv:Parameter[@name='u']: g.u: unit 'V' cannot be converted to the "
                 "FMU's unit 'm' (only SI prefixes of it)"),
    Bad("SSP two components of one name (the last won)", ["check", "{d}/s.ssp"],
        {"s.ssp": ssp((r"(?s)(<ssd:Component .*?</ssd:Component>)", r"\1\1"))},
        fragment="ssd:Component[@name='g']: a second component named 'g' (names must be "
                 "unique)"),
    Bad("SSP connection without its connector (read as 'None')", ["check", "{d}/s.ssp"],
        {"s.ssp": ssp((r"(</ssd:Elements>)", r"\1<ssd:Connections><ssd:Connection "
                       r'startElement="g" endElement="g" endConnector="u"/>'
                       r"</ssd:Connections>"),
                      (r"<ssd:Connections />", ""))},
        fragment="ssd:Connection[1]: a connection without startConnector"),
    # cosim sweep
    Bad("sweep: a non-UTF-8 scenario", ["sweep", "{d}/s.json", "-o", "{d}/sw"],
        {"s.json": b'{"format": "1.0", "description": "\xff"}'},
        fragment="{d}/s.json: not UTF-8 text"),
    Bad("sweep: a scenario name of 300 characters (OSError ENAMETOOLONG)",
        ["sweep", "{d}/" + "s" * 300 + ".json", "-o", "{d}/sw"],
        fragment="cannot read scenario file: File name too long"),
    Bad("sweep: a missing scenario", ["sweep", "{d}/nope.json", "-o", "{d}/sw"],
        fragment="{d}/nope.json: scenario file not found"),
    Bad("sweep: an SSP package", ["sweep", "{d}/s.ssp", "-o", "{d}/sw"],
        {"s.ssp": ssp()}, fragment="{d}/s.ssp: SCENARIO: cosim sweep takes a scenario JSON "
                                   "file"),
    Bad("sweep: a JSON array with --fmu-dir", ["sweep", "{d}/s.json", "-o", "{d}/sw",
                                               "--fmu-dir", "{d}"],
        {"s.json": "[1, 2]"}, fragment="{d}/s.json: $: schema: [1, 2] is not of type 'object'"),
    Bad("sweep: --seed-param names a Real (accepted)",
        ["sweep", "{d}/s.json", "-o", "{d}/sw", "--seeds", "2", "--seed-param", "g.k"],
        {"s.json": doc()},
        fragment="--seed-param: g.k: a seed parameter must be an integer parameter; k is a "
                 "Real"),
    Bad("sweep: the scenario's metrics function cannot be imported (every case failed)",
        ["sweep", "{d}/s.json", "-o", "{d}/sw"],
        {"s.json": doc(metrics="no_such_module_here:f")},
        fragment="{d}/s.json: $.metrics: metrics 'no_such_module_here:f': cannot import"),
    Bad("--set a value of 1e400 (accepted as inf)", ["check", "{d}/s.json", "--set",
                                                     "g.k=1e400"],
        {"s.json": doc()}, fragment="--set g.k: '1e400' is not a finite number"),
    Bad("--set nan (accepted)", ["check", "{d}/s.json", "--set", "g.k=nan"],
        {"s.json": doc()}, fragment="--set g.k: 'nan' is not a finite number"),
    Bad("sweep: --timeout nan (ValueError)", ["sweep", "{d}/s.json", "-o", "{d}/sw",
                                              "--timeout", "nan"],
        {"s.json": doc()}, fragment="--timeout: --timeout must be a positive number of "
                                    "seconds, got nan"),
    Bad("sweep: 1e8 seeds (a list of 1e8 cases built before anything)",
        ["sweep", "{d}/s.json", "-o", "{d}/sw", "--seeds", "100000000", "--seed-param",
         "g.n"], {"s.json": doc()},
        fragment="--seeds: 1 grid point(s) x 100000000 seed(s) = 100000000 cases; a sweep "
                 "runs at most 1000000"),
    # echoed values stay readable
    Bad("a --set name of a megabyte (a 1 MB message)",
        ["check", "{d}/s.json", "--set", f"g.{LONG}=1"], {"s.json": doc()},
        fragment="characters cut]"),
]


@pytest.fixture(scope="module")
def env(master_fmus, tmp_path_factory) -> dict:
    """Test FMU paths by name, and the Gain scenario exported as an SSP package."""
    out = {name: str(p) for name, p in master_fmus.items()}
    d = tmp_path_factory.mktemp("corpus_ssp")
    sc = d / "gain.json"
    sc.write_text(doc(fmus={"g": {"path": out["Gain"], "parameters": INPUTS}}))
    out["ssp"] = export_ssp(check(sc), d / "gain.ssp")["ssp"]
    return out


def materialise(case: Bad, env: dict, folder: Path) -> list[str]:
    for name, content in case.files.items():
        if callable(content):
            content = content(env)
        if isinstance(content, str):
            content = content.replace('"Gain"', json.dumps(env["Gain"]))
            (folder / name).write_text(content)
        else:
            (folder / name).write_bytes(content)
    return [a.replace("{d}", str(folder)) for a in case.argv]


@pytest.mark.parametrize("case", CORPUS, ids=[c.id for c in CORPUS])
def test_bad_input_is_a_clear_exit_2(case, env, tmp_path, capsys):
    argv = materialise(case, env, tmp_path)
    rc = main(argv)
    cap = capsys.readouterr()
    err = cap.err
    want = case.fragment.replace("{d}", str(tmp_path))
    assert rc == case.code, err[-3000:]
    assert "Traceback" not in err
    if want.startswith("re:"):
        assert re.search(want[3:], err), err[-3000:]
    else:
        assert want in err, err[-3000:]
    assert len(err) < 20_000, f"a message of {len(err)} characters"
    assert not (tmp_path / "out" / "results.csv").exists()


# --- what is not an error, but was silently wrong ------------------------------------------------
def test_an_ssp_parameter_in_an_si_prefix_is_converted_to_the_fmus_unit(env, tmp_path):
    """<ssv:Real value="0.5" unit="mm"/> for a variable in m is 0.0005 m (on 2db306e: 0.5 m,
    the unit ignored)."""
    from cosim.ssp.read import scenario_from_ssp

    path = tmp_path / "mm.ssp"
    path.write_bytes(ssp((r'(<ssv:Real value="0.5") unit="m"', r'\1 unit="mm"'))(env))
    d, _, _ = scenario_from_ssp(path)
    assert d["fmus"]["g"]["parameters"]["u"] == 0.5 / 1000      # exact: one division
    path.write_bytes(ssp((r'(<ssv:Real value="0.5") unit="m"', r'\1 unit="km"'))(env))
    assert scenario_from_ssp(path)[0]["fmus"]["g"]["parameters"]["u"] == 500.0


def test_a_sweep_into_a_busy_outdir_is_refused(env, tmp_path, capsys):
    from cosim.dirlock import lock_dir

    sc = tmp_path / "s.json"
    sc.write_text(doc().replace('"Gain"', json.dumps(env["Gain"])))
    out = tmp_path / "sw"
    out.mkdir()
    held = lock_dir(out)
    try:
        assert main(["sweep", str(sc), "-o", str(out), "-q"]) == 2
    finally:
        held.release()
    assert f"{out}: --outdir: the output directory is in use by another cosim run " \
           f"(pid {__import__('os').getpid()})" in capsys.readouterr().err


RUN_SUMMARY = '''
def run_summary(result) -> dict:
    """A run's metrics as scenarios keep them (a list, words)."""
    return {"ripple": [1.0, 2.0], "by": "zero power"}
'''


def test_a_copied_scenario_without_its_sweep_file_is_swept_with_final_values(
        env, tmp_path, capsys, monkeypatch):
    """The scenario's own "metrics" (a run's summary: lists and words) is not a sweep's: on
    2db306e every case failed with TypeError ... 'list'."""
    (tmp_path / "corpus_summary.py").write_text(RUN_SUMMARY)
    monkeypatch.chdir(tmp_path)                 # the cases import from the sweep's folder
    monkeypatch.syspath_prepend(str(tmp_path))
    sc = tmp_path / "copy.json"
    d = json.loads(doc().replace('"Gain"', json.dumps(env["Gain"])))
    d["metrics"] = "corpus_summary:run_summary"
    sc.write_text(json.dumps(d))
    out = tmp_path / "sw"
    assert main(["sweep", str(sc), "-o", str(out), "-q", "--no-plots",
                 "--vary", "g.k=1,3"]) == 0
    assert "2/2 cases" in capsys.readouterr().out
    rows = (out / "results.csv").read_text().splitlines()
    assert rows[0].split(",")[-3:] == ["g.y", "wall_time_s", "error"]
    assert [r.split(",")[5] for r in rows[1:]] == ["ok", "ok"]


def test_a_metric_that_is_not_a_number_is_a_clear_case_error():
    from cosim.sweep.case import clean_metrics

    assert clean_metrics({"a": 1, "b": 2.5, "c": True}) == {"a": 1, "b": 2.5, "c": True}
    with pytest.raises(ValueError, match=r"metric 'ripple' is \[1.0, 2.0\] \(list\): a "
                                         r"sweep metric is a number or a boolean"):
        clean_metrics({"ripple": [1.0, 2.0], "by": "zero power"})
