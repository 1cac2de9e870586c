"""cosim sweep: case expansion, seeding, failures, resume, bad input, local vs Dask."""

from __future__ import annotations

import csv
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cosim import sweep
from cosim.cli import main
from cosim.errors import BadInput

ROOT = Path(__file__).resolve().parent.parent


def noise_doc(stop=0.01, extra=None):
    doc = {"format": "1.0",
           "fmus": {"noise": {"path": "Noise", "parameters": {"seed": 0}}},
           "experiment": {"stop": stop, "step": 0.001},
           "outputs": {"variables": ["noise.r"]}}
    if extra:
        doc["fmus"].update(extra)
    return doc


def read_table(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def expected_r(seed: int, steps: int) -> float:
    rng = random.Random(seed)
    r = rng.random()
    for _ in range(steps):
        r = rng.random()
    return r


# --- expansion, seeding -------------------------------------------------------------------

def test_parse_vary_forms():
    v = sweep.parse_vary("a.k=0:1:5")
    assert v.name == "a.k" and v.values == (0.0, 0.25, 0.5, 0.75, 1.0)
    assert sweep.parse_vary("a.n=1:5:3").values == (1, 3, 5)
    assert all(isinstance(x, int) for x in sweep.parse_vary("a.n=1:5:3").values)
    assert sweep.parse_vary("a.k=1e-3,2e-3,true").values == (1e-3, 2e-3, True)
    assert sweep.parse_vary("a.k=3:3:1").values == (3,)
    for bad in ("a.k", "k=1:2:3", "a.k=1:2", "a.k=1:x:3", "a.k=0:1:0", "a.k=0:1:2.5",
                "a.k=", "a.k=1,,2"):
        with pytest.raises(BadInput):
            sweep.parse_vary(bad)


def test_expand_seeds_outer_ids_deterministic():
    vs = [sweep.parse_vary("a.k=1,2"), sweep.parse_vary("b.m=5,6,7")]
    fp = {"scenario_sha256": "x"}
    cases = sweep.expand(vs, 3, ["a.seed", "b.seed"], fp)
    assert len(cases) == 2 * 3 * 3
    assert [c.seed_index for c in cases[:6]] == [0] * 6   # seed index outer
    assert len({c.id for c in cases}) == len(cases)
    again = sweep.expand(vs, 3, ["a.seed", "b.seed"], fp)
    assert [c.id for c in again] == [c.id for c in cases]
    assert [c.sets() for c in again] == [c.sets() for c in cases]
    # the same seed index gives the same seeds at every grid point, distinct per variable
    s0 = [c.seeds for c in cases if c.seed_index == 0]
    assert all(s == s0[0] for s in s0) and s0[0]["a.seed"] != s0[0]["b.seed"]
    assert cases[0].seeds["a.seed"] == sweep.seed_value("a.seed", 0)
    # another scenario file: other ids
    other = sweep.expand(vs, 3, ["a.seed", "b.seed"], {"scenario_sha256": "y"})
    assert not {c.id for c in other} & {c.id for c in cases}


def test_one_at_a_time_runs_the_base_point_once():
    vs = [sweep.parse_vary("a.k=1,2,3"), sweep.parse_vary("b.m=5,6")]
    cases = sweep.expand(vs, 1, [], {}, one_at_a_time=True, base={"a.k": 2, "b.m": 5})
    pts = [(c.group, c.params) for c in cases]
    assert pts == [("base", {"a.k": 2, "b.m": 5}), ("a.k", {"a.k": 1, "b.m": 5}),
                   ("a.k", {"a.k": 3, "b.m": 5}), ("b.m", {"a.k": 2, "b.m": 6})]


def test_seed_values_are_positive_31_bit():
    vals = [sweep.seed_value("p.seed", i) for i in range(1000)]
    assert len(set(vals)) == 1000 and all(0 < v < 2**31 for v in vals)


def test_success_conditions():
    c = [sweep.parse_condition("landed"), sweep.parse_condition("v < 0.01")]
    assert sweep.success_of({"status": "ok", "metrics": {"landed": True, "v": 0.005}}, c)
    assert not sweep.success_of({"status": "ok", "metrics": {"landed": True,
                                                             "v": float("nan")}}, c)
    assert not sweep.success_of({"status": "ok", "metrics": {"landed": False, "v": 0.0}}, c)
    assert not sweep.success_of({"status": "failed", "metrics": {}}, c)
    for bad in ("v <", "< 3", "v < x"):
        with pytest.raises(BadInput):
            sweep.parse_condition(bad)


# --- runs ------------------------------------------------------------------------------------

def test_seeds_reach_the_fmu(master_scenario, tmp_path, capsys):
    sc = master_scenario(noise_doc())
    out = tmp_path / "out"
    rc = main(["sweep", str(sc), "--seeds", "3", "--seed-param", "noise.seed", "--workers", "2",
               "-o", str(out), "-q", "--success", "noise.r<0.5"])
    assert rc == 0, capsys.readouterr().err
    rows = read_table(out / "results.csv")
    assert [int(r["seed_index"]) for r in rows] == [0, 1, 2]
    for r in rows:
        seed = sweep.seed_value("noise.seed", int(r["seed_index"]))
        assert int(r["noise.seed"]) == seed
        assert float(r["noise.r"]) == expected_r(seed, 10)   # bit for bit
        assert r["success"] == ("true" if float(r["noise.r"]) < 0.5 else "false")
    assert (out / "points.csv").is_file() and (out / "hist_noise.r.png").is_file()
    # one table format beside the records a resume reads
    assert {p.name for p in out.iterdir() if not p.name.endswith(".png")} == \
        {"cases.jsonl", "inputs.json", "results.csv", "points.csv", "sweep.json"}


def test_failing_cases_are_recorded_and_the_sweep_goes_on(master_scenario, tmp_path, capsys):
    doc = noise_doc(extra={"faulty": {"path": "Faulty"}, "gain": {"path": "Gain"}})
    doc["experiment"]["unconnected_inputs"] = "use-start"
    doc["outputs"]["variables"] += ["gain.y", "faulty.y"]
    sc = master_scenario(doc)
    out = tmp_path / "out"
    rc = main(["sweep", str(sc), "--vary", "faulty.raise_at=-1,4", "--vary", "gain.k=1,nan",
               "-o", str(out), "-q", "--workers", "2", "--metrics",
               "cosim.sweep.case:final_values"])
    assert rc == 0
    assert "3 failed" in capsys.readouterr().out
    rows = {(r["faulty.raise_at"], r["gain.k"]): r for r in read_table(out / "results.csv")}
    assert rows[("-1", "1")]["status"] == "ok"
    boom = rows[("4", "1")]
    assert boom["status"] == "failed" and "exploded inside do_step" in boom["error"]
    assert "fmi2DoStep" in boom["error"]
    nan = rows[("-1", "nan")]
    assert nan["status"] == "failed" and "non-finite value nan in gain.y" in nan["error"]
    points = read_table(out / "points.csv")
    assert sum(int(p["failed"]) for p in points) == 3


def test_resume_skips_finished_cases_and_drops_a_torn_line(master_scenario, tmp_path):
    sc = master_scenario(noise_doc())
    out = tmp_path / "out"
    args = ["sweep", str(sc), "--seeds", "4", "--seed-param", "noise.seed", "-o", str(out),
            "-q", "--workers", "2"]
    assert main(args) == 0
    lines = (out / "cases.jsonl").read_text().splitlines()
    assert len(lines) == 4
    keep = [json.loads(x) for x in lines[:2]]
    keep[0]["metrics"]["noise.r"] = 123.0     # a marker: must survive the resume
    torn = lines[2][: len(lines[2]) // 2]
    (out / "cases.jsonl").write_text("".join(json.dumps(k) + "\n" for k in keep) + torn)
    assert main(args) == 0
    recs = [json.loads(x) for x in (out / "cases.jsonl").read_text().splitlines()]
    assert len(recs) == 4 and len({r["id"] for r in recs}) == 4
    rows = read_table(out / "results.csv")
    assert len(rows) == 4
    assert float(rows[keep[0]["index"]]["noise.r"]) == 123.0
    # a third run has nothing to do
    assert main(args) == 0
    assert len((out / "cases.jsonl").read_text().splitlines()) == 4


def test_killed_sweep_resumes(master_scenario, tmp_path):
    # cases of 200000 steps (~0.4 s each): in a long-lived worker short cases end faster
    # than the polling below sees the first record, and the kill would land after the last
    sc = master_scenario(noise_doc(stop=200.0))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cosim.cli", "sweep", str(sc), "--seeds", "5", "--seed-param",
           "noise.seed", "-o", str(out), "-q", "--workers", "1", "--no-plots"]
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    jsonl = out / "cases.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if jsonl.is_file() and jsonl.read_text().count("\n") >= 1:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = [json.loads(x) for x in jsonl.read_text().splitlines() if x.strip()]
    assert 1 <= len(before) < 5
    assert main(cmd[3:]) == 0
    after = [json.loads(x) for x in jsonl.read_text().splitlines()]
    assert len(after) == 5
    assert after[: len(before)] == before     # finished cases were not redone


def test_interrupted_sweep_exits_1(master_scenario, tmp_path, monkeypatch, capsys):
    sc = master_scenario(noise_doc())
    calls = []

    def interrupt(spec, timeout=None):
        calls.append(1)
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep.execute, "run_in_subprocess", interrupt)
    rc = main(["sweep", str(sc), "--seeds", "2", "--seed-param", "noise.seed", "-o",
               str(tmp_path / "o"), "-q", "--workers", "1", "--isolation", "process"])
    assert rc == 1 and calls
    assert "rerun the same command to resume" in capsys.readouterr().err


# --- bad input -------------------------------------------------------------------------------

@pytest.mark.parametrize("extra, needle", [
    (["--vary", "noise.seed"], "expected instance.variable=start:stop:num"),
    (["--vary", "noise.seed=1:2"], "expected start:stop:num"),
    (["--vary", "noise.sed=1:3:3"], "sed"),
    (["--vary", "nois.seed=1:3:3"], "nois"),
    (["--seeds", "3"], "needs at least one --seed-param"),
    (["--seeds", "0"], "--seeds must be at least 1"),
    (["--seed-param", "noise.nope", "--seeds", "2"], "nope"),
    (["--metrics", "no_such_module_x:f"], "cannot import"),
    (["--metrics", "cosim.sweep.case"], "expected module:function"),
    (["--success", "r <"], "expected metric<value"),
    (["--workers", "0"], "--workers must be at least 1"),
    (["--one-at-a-time", "--vary", "noise.r=1,2"], "base value of noise.r"),
])
def test_bad_input_exits_2(master_scenario, tmp_path, capsys, extra, needle):
    sc = master_scenario(noise_doc())
    out = tmp_path / "out"
    rc = main(["sweep", str(sc), "-o", str(out), "-q", *extra])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert needle in err
    assert not (out / "cases.jsonl").exists()


def test_missing_scenario_exits_2(tmp_path, capsys):
    assert main(["sweep", str(tmp_path / "nope.json"), "-o", str(tmp_path / "o")]) == 2
    assert "scenario file not found" in capsys.readouterr().err


# --- Dask ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def paper_fmus(python_fmus):
    """The project's FMUs, built once per session (a fresh checkout has none in fmus/)."""
    return next(iter(python_fmus.values())).parent


def test_dask_local_cluster_gives_the_local_numbers_bit_for_bit(tmp_path, paper_fmus):
    import distributed

    swap = [f"--fmu={inst}={paper_fmus / name}" for inst, name in (
        ("controller", "FalseGapController.fmu"), ("plant", "MaglevPlanarMotor.fmu"),
        ("estimator", "PowerEstimator.fmu"))]
    common = ["sweep", str(ROOT / "scenarios" / "paper_short_sweep.json"), "--stop-time",
              "0.005", "--seeds", "2", "--vary", "plant.amp_err=0.005,0.02", "--metrics",
              "cosim.sweep.case:final_values", "-q", "--no-plots", *swap]
    assert main([*common, "-o", str(tmp_path / "local"), "--workers", "2"]) == 0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        assert main([*common, "-o", str(tmp_path / "dask"), "--scheduler",
                     cluster.scheduler_address]) == 0
    local = read_table(tmp_path / "local" / "results.csv")
    dask = read_table(tmp_path / "dask" / "results.csv")
    drop = {"wall_time_s"}
    assert len(local) == 4
    assert [{k: v for k, v in r.items() if k not in drop} for r in local] == \
        [{k: v for k, v in r.items() if k not in drop} for r in dask]
    # the seeds matter: different seed indices give different heights
    z = {(r["seed_index"], r["plant.amp_err"]): r["plant.z"] for r in local}
    assert z[("0", "0.005")] != z[("1", "0.005")]
    recs = [json.loads(x) for x in (tmp_path / "dask" / "cases.jsonl").read_text().splitlines()]
    assert all(r["worker"].startswith("dask:") for r in recs)


def test_bad_scheduler_address_exits_2(master_scenario, tmp_path, capsys):
    sc = master_scenario(noise_doc())
    rc = main(["sweep", str(sc), "-o", str(tmp_path / "o"), "-q", "--scheduler",
               "tcp://127.0.0.1:9"])
    assert rc == 2
    assert "cannot connect to the Dask scheduler" in capsys.readouterr().err


def test_report_only_rewrites_the_table_with_a_new_threshold(master_scenario, tmp_path):
    sc = master_scenario(noise_doc())
    out = tmp_path / "out"
    args = ["sweep", str(sc), "--seeds", "2", "--seed-param", "noise.seed", "-o", str(out),
            "-q", "--workers", "2", "--no-plots"]
    assert main([*args, "--success", "noise.r<2"]) == 0
    assert {r["success"] for r in read_table(out / "results.csv")} == {"true"}
    lines = (out / "cases.jsonl").read_text()
    assert main([*args, "--success", "noise.r<-1", "--report-only"]) == 0
    assert {r["success"] for r in read_table(out / "results.csv")} == {"false"}
    assert (out / "cases.jsonl").read_text() == lines      # nothing was run


# --- case ids: the scenario's results form (cosim/sweep/fingerprint.py) ---------------------
def _ids(out: Path) -> list[str]:
    return [json.loads(x)["id"] for x in (out / "cases.jsonl").read_text().splitlines()]


def test_an_edited_plot_section_reuses_every_case_an_edited_parameter_reruns(
        master_scenario, tmp_path):
    doc = noise_doc()
    doc["outputs"]["plots"] = [{"file": "r.png", "variables": ["noise.r"], "title": "r"}]
    sc = master_scenario(doc)
    out = tmp_path / "out"
    args = ["sweep", str(sc), "--seeds", "3", "--seed-param", "noise.seed", "-o", str(out),
            "-q", "--workers", "1", "--no-plots"]
    assert main(args) == 0
    first = _ids(out)
    assert len(first) == 3
    # presentation only: a title, a zoom, a reference line, a description, other spacing
    doc["description"] = "the noise FMU's draws"
    doc["outputs"]["plots"][0].update(title="draws", lines=[{"value": 0.5}],
                                      zoom=[{"start": 0.0, "stop": 0.005}])
    master_scenario(doc)
    sc.write_text(json.dumps(json.loads(sc.read_text()), indent=4, sort_keys=True))
    assert main(args) == 0
    assert _ids(out) == first                       # nothing ran again
    # a plot that records another variable changes what a case records: its ids change
    doc["outputs"]["plots"].append({"file": "s.png", "variables": ["noise.seed"]})
    master_scenario(doc)
    assert sweep.SweepSpec(sc, sc.parent, [], 3, ["noise.seed"]).cases()[0].id not in first
    del doc["outputs"]["plots"][1]
    doc["experiment"]["stop"] = 0.02                # a result-changing edit
    master_scenario(doc)
    assert main(args) == 0
    again = _ids(out)
    assert len(again) == 6 and not set(again[3:]) & set(first)


def test_a_sweep_of_the_legacy_ids_resumes_and_is_migrated_once(master_scenario, tmp_path):
    """Sweeps before the results form hashed the scenario file's bytes: their cases.jsonl
    resumes without running anything, each record appended once under its new id."""
    from cosim.sweep.cases import case_id
    from cosim.sweep.fingerprint import legacy_fingerprint

    doc = noise_doc()
    doc["outputs"]["plots"] = [{"file": "r.png", "variables": ["noise.r"]}]
    sc = master_scenario(doc)
    out = tmp_path / "out"
    args = ["sweep", str(sc), "--seeds", "3", "--seed-param", "noise.seed", "-o", str(out),
            "-q", "--workers", "1", "--no-plots"]
    assert main(args) == 0
    spec = sweep.SweepSpec(sc, sc.parent, [], 3, ["noise.seed"])
    legacy = legacy_fingerprint(sc, spec._overrides())
    old = []                     # the file as the cosim of before wrote it
    for rec in map(json.loads, (out / "cases.jsonl").read_text().splitlines()):
        rec["id"] = case_id(legacy, {}, rec["seeds"], rec["seed_index"])
        rec["metrics"]["noise.r"] += 1000.0      # a marker: these records must be the ones kept
        old.append(rec)
    (out / "cases.jsonl").write_text("".join(json.dumps(r) + "\n" for r in old))
    assert [c.legacy_id for c in spec.cases()] == [r["id"] for r in old]
    assert main(args) == 0
    recs = [json.loads(x) for x in (out / "cases.jsonl").read_text().splitlines()]
    assert recs[:3] == old and len(recs) == 6           # the three migrated, none run
    assert [r["legacy_id"] for r in recs[3:]] == [r["id"] for r in old]
    assert [r["id"] for r in recs[3:]] == [c.id for c in spec.cases()]
    assert [r["metrics"] for r in recs[3:]] == [r["metrics"] for r in old]
    rows = read_table(out / "results.csv")
    assert [float(r["noise.r"]) for r in rows] == [r["metrics"]["noise.r"] for r in old]
    # after the migration an edit of the plots (new raw bytes, new legacy ids) still resumes
    doc["outputs"]["plots"][0]["title"] = "draws"
    master_scenario(doc)
    assert main(args) == 0
    assert len((out / "cases.jsonl").read_text().splitlines()) == 6


# --- the FMUs and --metrics a folder's cases ran with (cosim/sweep/inputs.py) ---------------
def _rebuilt(fmu: Path) -> str:
    """The same FMU with other bytes (as a rebuild gives): one more zip entry."""
    import hashlib
    import zipfile

    with zipfile.ZipFile(fmu, "a") as z:
        z.writestr("documentation/rebuilt.txt", "rebuilt")
    return hashlib.sha256(fmu.read_bytes()).hexdigest()


def _noise_copy(master_scenario, master_fmus, tmp_path) -> tuple[Path, Path]:
    import shutil

    fmu = tmp_path / "Noise.fmu"
    shutil.copy(master_fmus["Noise"], fmu)
    doc = noise_doc()
    doc["fmus"]["noise"]["path"] = str(fmu)
    return master_scenario(doc), fmu


def test_a_resume_with_a_rebuilt_fmu_or_other_metrics_is_refused_unless_accepted(
        master_scenario, master_fmus, tmp_path, capsys):
    import hashlib

    sc, fmu = _noise_copy(master_scenario, master_fmus, tmp_path)
    out = tmp_path / "out"
    args = ["sweep", str(sc), "--seed-param", "noise.seed", "-o", str(out), "-q",
            "--workers", "1", "--no-plots"]
    assert main([*args, "--seeds", "2"]) == 0
    old = hashlib.sha256(fmu.read_bytes()).hexdigest()
    rec = json.loads((out / "inputs.json").read_text())
    assert rec["fmus"] == {"noise": {"path": str(fmu), "sha256": old}}
    assert rec["metrics"] == sweep.DEFAULT_METRICS and rec["earlier"] == []
    new = _rebuilt(fmu)
    before = {f: (out / f).read_bytes() for f in ("cases.jsonl", "sweep.json", "inputs.json")}
    capsys.readouterr()
    assert main([*args, "--seeds", "3"]) == 2
    err = capsys.readouterr().err
    assert f"noise: FMU {fmu} is not the one this folder's 2 finished case(s) ran with" in err
    assert f"SHA-256 {old} recorded" in err and f"{new} now" in err
    assert "new -o OUTDIR" in err and "--accept-changed" in err
    assert {f: (out / f).read_bytes() for f in before} == before       # nothing written
    assert main([*args, "--seeds", "3", "--report-only"]) == 0         # never refuses
    assert main([*args, "--seeds", "3", "--metrics", "cosim.sweep.case:clean_metrics"]) == 2
    assert "--metrics cosim.sweep.case:clean_metrics but the finished cases were measured " \
           f"with {sweep.DEFAULT_METRICS}" in capsys.readouterr().err
    # accepted: the finished cases kept, the third run with the new FMU, the change recorded
    assert main([*args, "--seeds", "3", "--accept-changed"]) == 0
    lines = (out / "cases.jsonl").read_text().splitlines()
    assert lines[:2] == before["cases.jsonl"].decode().splitlines() and len(lines) == 3
    rec = json.loads((out / "inputs.json").read_text())
    assert rec["fmus"]["noise"]["sha256"] == new
    assert rec["earlier"] == [{"fmus": {"noise": {"path": str(fmu), "sha256": old}},
                               "metrics": sweep.DEFAULT_METRICS, "finished_cases": 2}]
    assert main([*args, "--seeds", "3"]) == 0                          # now the record's


def test_a_folder_from_before_the_record_resumes_as_it_did(master_scenario, master_fmus,
                                                            tmp_path):
    sc, fmu = _noise_copy(master_scenario, master_fmus, tmp_path)
    out = tmp_path / "out"
    args = ["sweep", str(sc), "--seed-param", "noise.seed", "-o", str(out), "-q",
            "--workers", "1", "--no-plots"]
    assert main([*args, "--seeds", "2"]) == 0
    (out / "inputs.json").unlink()          # as a sweep of before left its folder
    new = _rebuilt(fmu)
    assert main([*args, "--seeds", "3"]) == 0
    assert len((out / "cases.jsonl").read_text().splitlines()) == 3
    assert not (out / "inputs.json").exists()         # nothing recorded of unknown inputs
    assert main([*args, "--seeds", "3", "--accept-changed"]) == 0    # starts the record
    assert json.loads((out / "inputs.json").read_text())["fmus"]["noise"]["sha256"] == new
