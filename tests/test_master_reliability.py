"""A run never loses or damages work: complete results survive a later failing run, bad input
says what and where before anything steps, and SIGINT, SIGTERM, SIGKILL or a crashing FMU
still leave the rows computed so far on disk."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from fmpy.util import read_csv

from cosim.cli import main

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "vendor_fmus"))
import vendor_build as vendor  # noqa: E402

COSIM = [sys.executable, "-m", "cosim.cli"]


@pytest.fixture(scope="module")
def sleeper(tmp_path_factory):
    return vendor.sleeper(tmp_path_factory.mktemp("sleeper"))


def slow_doc(sleeper, marker, stop=5.0, crash_at=-1, sleep_us=1000.0):
    """5000 steps of ~1 ms: a run of ~5 s to interrupt."""
    return {"format": "1.0",
            "fmus": {"s": {"path": str(sleeper),
                           "parameters": {"sleep_us": sleep_us, "crash_at": crash_at,
                                          "marker": str(marker)}}},
            "experiment": {"stop": stop, "step": 0.001},
            "outputs": {"variables": ["s.y"],
                        "plots": [{"file": "y.png", "variables": ["s.y"]}]}}


def start(doc, tmp_path):
    sc = tmp_path / "slow.json"
    sc.write_text(json.dumps(doc))
    return subprocess.Popen([*COSIM, "run", str(sc), "-o", str(tmp_path / "out"), "-q"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def rows_on_disk(out: Path) -> int:
    return len(read_csv(str(out / "results.incomplete.csv")))


def wait_for_rows(out: Path, timeout=30.0) -> None:
    """Until the run has streamed some rows (the first flush comes after ~0.25 s)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        f = out / "results.incomplete.csv"
        if f.is_file() and f.read_text().count("\n") > 2:
            return
        time.sleep(0.05)
    raise AssertionError("the run streamed no rows")


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_sigint_and_sigterm_stop_cleanly_between_steps(sleeper, tmp_path, sig, code):
    marker = tmp_path / "terminated.txt"
    p = start(slow_doc(sleeper, marker), tmp_path)
    out = tmp_path / "out"
    wait_for_rows(out)
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == code, err
    name = signal.Signals(sig).name
    assert f"interrupted by {name} at t=" in err and "stopped between two steps" in err
    assert "Traceback" not in err and "returned" not in err
    s = json.loads((out / "summary.incomplete.json").read_text())
    assert s["complete"] is False and s["interrupted_by"] == name
    assert 0 < s["rows"] < 5001 and rows_on_disk(out) == s["rows"]
    assert marker.read_text() == "ended\n"              # the FMU was terminated
    assert (out / "y.incomplete.png").is_file() and not (out / "y.png").exists()


def test_sigkill_keeps_the_rows_streamed_so_far(sleeper, tmp_path):
    p = start(slow_doc(sleeper, tmp_path / "m.txt"), tmp_path)
    out = tmp_path / "out"
    wait_for_rows(out)
    time.sleep(0.6)
    p.kill()
    p.communicate(timeout=60)
    n = rows_on_disk(out)
    assert 100 < n < 5001
    assert read_csv(str(out / "results.incomplete.csv"))["s.y"][-1] > 0


def test_an_fmu_that_crashes_the_process_leaves_the_rows_before(sleeper, tmp_path):
    p = start(slow_doc(sleeper, tmp_path / "m.txt", crash_at=1500), tmp_path)
    p.communicate(timeout=60)
    assert p.returncode == -signal.SIGSEGV
    n = rows_on_disk(tmp_path / "out")
    assert 500 < n <= 1501                # flushed about every 0.25 s of ~1.5 s


# --- complete results are never damaged ----------------------------------------------------
def test_a_failing_run_leaves_a_complete_run_alone(sleeper, tmp_path, capsys):
    out = tmp_path / "out"
    good = tmp_path / "good.json"
    good.write_text(json.dumps(slow_doc(sleeper, "", stop=0.02, sleep_us=0.0)))
    assert main(["run", str(good), "-o", str(out), "-q"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(before) == {"results.csv", "results.units.csv", "y.png", "summary.json"}
    bad = slow_doc(sleeper, "", stop=0.02, sleep_us=0.0)
    bad["fmus"]["s"]["path"] = str(HERE / "master_fmus" / "none.fmu")   # cannot load
    bad_doc = tmp_path / "bad.json"
    bad_doc.write_text(json.dumps(bad))
    assert main(["run", str(bad_doc), "-o", str(out), "-q"]) == 2
    capsys.readouterr()
    for p in out.iterdir():
        if p.name in before:
            assert p.read_bytes() == before[p.name], p.name
    assert main(["run", str(good), "-o", str(out), "-q"]) == 0
    assert not [p for p in out.iterdir() if ".incomplete" in p.name]


def test_a_run_that_fails_at_initialisation_writes_no_empty_plots(tmp_path, master_scenario,
                                                                  capsys):
    doc = {"format": "1.0",
           "fmus": {"f": {"path": "Faulty", "parameters": {"raise_at": 1}}},
           "experiment": {"stop": 0.5, "step": 0.1},
           "outputs": {"variables": ["f.y"], "plots": [{"file": "f.png", "variables": ["f.y"]}]}}
    out = tmp_path / "out"
    assert main(["run", str(master_scenario(doc)), "-o", str(out), "-q"]) == 1
    names = sorted(p.name for p in out.iterdir())
    assert "f.png" not in names and "f.incomplete.png" not in names
    assert "summary.incomplete.json" in names and "results.incomplete.csv" in names


# --- bad input: what and where, before anything steps ------------------------------------------
def test_bad_output_directory_is_exit_2_before_stepping(sleeper, tmp_path, capsys):
    sc = tmp_path / "s.json"
    sc.write_text(json.dumps(slow_doc(sleeper, "", stop=10.0)))   # would take 10 s
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    t0 = time.monotonic()
    assert main(["run", str(sc), "-o", str(blocker / "out"), "-q"]) == 2
    err = capsys.readouterr().err
    assert f"{blocker / 'out'}: -o/--outdir: cannot write results there" in err
    assert "Traceback" not in err and time.monotonic() - t0 < 5


def test_negative_step_is_a_value_with_a_message_naming_the_option(sleeper, tmp_path, capsys):
    sc = tmp_path / "s.json"
    sc.write_text(json.dumps(slow_doc(sleeper, "", stop=0.01)))
    assert main(["run", str(sc), "--step", "-1e-5", "-q"]) == 2
    assert "--step: step size must be > 0" in capsys.readouterr().err
    assert main(["run", str(sc), "--stop-time", "-2", "-q"]) == 2
    assert "--stop-time: stop (-2.0) must be greater than start" in capsys.readouterr().err
    assert main(["run", str(sc), "--stop-time", "0.0105", "-q"]) == 2
    assert "--stop-time: stop - start = 0.0105 is not a whole number" in \
        capsys.readouterr().err


def test_nan_and_infinity_in_the_json_are_refused_with_their_path(tmp_path, capsys):
    sc = tmp_path / "s.json"
    sc.write_text('{"format": "1.0", "fmus": {"a": {"path": "a.fmu", "parameters": '
                  '{"k": NaN, "v": [1, -Infinity]}}}, "experiment": {"stop": 1, "step": 0.1}}')
    assert main(["check", str(sc)]) == 2
    err = capsys.readouterr().err
    assert "$.fmus.a.parameters.k: NaN is not a number JSON allows" in err
    assert "$.fmus.a.parameters.v[1]: -Infinity is not a number JSON allows" in err


def test_a_missing_fmu_gives_one_error_not_a_cascade(sleeper, tmp_path, capsys):
    doc = {"format": "1.0",
           "fmus": {"src": {"path": str(tmp_path / "missing.fmu")},
                    "s": {"path": str(sleeper)}},
           "connections": [{"from": "src.y", "to": "s.sleep_us"}],
           "experiment": {"stop": 0.01, "step": 0.001}}
    sc = tmp_path / "s.json"
    sc.write_text(json.dumps(doc))
    assert main(["check", str(sc)]) == 2
    err = capsys.readouterr().err
    assert err.count("error:") == 1 and "FMU file not found" in err, err


def test_progress_shows_only_on_a_terminal(sleeper, tmp_path):
    """The bar goes to stderr when it is a terminal; in a pipe (CI, logs) nothing."""
    sc = tmp_path / "s.json"
    sc.write_text(json.dumps(slow_doc(sleeper, "", stop=0.05, sleep_us=0.0)))
    r = subprocess.run([*COSIM, "run", str(sc), "-o", str(tmp_path / "o")], capture_output=True,
                       text=True, env={**os.environ, "COLUMNS": "80"})
    assert r.returncode == 0 and r.stderr == ""


# --- one run owns its output directory (issue 23, item 1) --------------------------------------
def _lines(path: Path) -> list[str]:
    text = path.read_text()
    assert text.endswith("\n"), f"{path.name} ends in a torn row"
    return text.splitlines()


def test_a_second_run_into_a_busy_outdir_is_refused_naming_the_owner(sleeper, tmp_path):
    """On 2db306e both ran: the CSV held rows of both (time going backwards) and one run died
    with a traceback in os.replace."""
    p = start(slow_doc(sleeper, "", stop=3.0), tmp_path)
    out = tmp_path / "out"
    wait_for_rows(out)
    sc = tmp_path / "other.json"
    sc.write_text(json.dumps(slow_doc(sleeper, "", stop=0.05, sleep_us=0.0)))
    second = subprocess.run([*COSIM, "run", str(sc), "-o", str(out), "-q"],
                            capture_output=True, text=True)
    assert second.returncode == 2, second.stderr
    assert f"{out}: -o/--outdir: the output directory is in use by another cosim run " \
           f"(pid {p.pid})" in second.stderr and "Traceback" not in second.stderr
    _, err = p.communicate(timeout=60)
    assert p.returncode == 0, err
    rows = _lines(out / "results.csv")[1:]
    times = [float(r.split(",")[0]) for r in rows]
    assert len(rows) == 3001 and times == sorted(times) and len(set(times)) == len(times)
    assert not (out / ".cosim.lock").exists()


def test_a_stale_lock_of_a_dead_run_is_taken_over_with_a_note(sleeper, tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    out = tmp_path / "out"
    out.mkdir()
    (out / ".cosim.lock").write_text(f"{dead.pid}\n")
    sc = tmp_path / "s.json"
    sc.write_text(json.dumps(slow_doc(sleeper, "", stop=0.05, sleep_us=0.0)))
    r = subprocess.run([*COSIM, "run", str(sc), "-o", str(out), "-q"], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    assert f"{out}: taking over the lock of pid {dead.pid}, which ended without releasing " \
           "it" in r.stderr
    assert (out / "results.csv").is_file() and not (out / ".cosim.lock").exists()


# --- signals from start to exit (item 2) -----------------------------------------------------
# The run is slowed at one moment after stepping (the CSV draining, a plot being drawn) by a
# wrapper in the child process, which says when it got there; the test signals then.
SLOWED = """
import sys, time
import cosim.finishing as finishing
import cosim.results as results
import cosim.writing as writing
where, ready = sys.argv[1], sys.argv[2]

def slowed(fn):
    def wrapper(*args, **kwargs):
        open(ready, "w").close()
        time.sleep(2.0)
        return fn(*args, **kwargs)
    return wrapper

if where == "csv":
    results.CsvStream.finish = slowed(results.CsvStream.finish)
elif where == "plots":
    finishing.write_plots = slowed(finishing.write_plots)
else:
    writing._write_staged = slowed(writing._write_staged)
from cosim.cli import main
sys.exit(main(sys.argv[3:]))
"""


@pytest.mark.parametrize("where, phase", [("csv", "writing the CSV"),
                                          ("plots", "drawing the plots"),
                                          ("summary", "writing the summary")])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_after_stepping_leaves_the_complete_run_alone(sleeper, tmp_path, where,
                                                               phase, sig):
    """On 2db306e: SIGTERM killed the run without summary; during the plots the new CSV had
    already replaced the complete run's CSV beside its old summary and PNG."""
    out = tmp_path / "out"
    good = tmp_path / "good.json"
    good.write_text(json.dumps(slow_doc(sleeper, "", stop=0.02, sleep_us=0.0)))
    assert subprocess.run([*COSIM, "run", str(good), "-o", str(out), "-q"]).returncode == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    other = tmp_path / "other.json"                      # another run: 51 rows, not 21
    other.write_text(json.dumps(slow_doc(sleeper, "", stop=0.05, sleep_us=0.0)))
    ready = tmp_path / "ready"
    p = subprocess.Popen([sys.executable, "-c", SLOWED, where, str(ready), "run", str(other),
                          "-o", str(out), "-q"], stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while not ready.exists():
        assert p.poll() is None and time.monotonic() - t0 < 60, "never got there"
        time.sleep(0.02)
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    name = signal.Signals(sig).name
    assert p.returncode == 128 + sig, err
    assert f"interrupted by {name} while {phase} (every step done" in err, err
    assert "Traceback" not in err
    for f, data in before.items():
        assert (out / f).read_bytes() == data, f
    s = json.loads((out / "summary.incomplete.json").read_text())
    assert s["complete"] is False and s["interrupted_by"] == name and s["rows"] == 51
    assert len(_lines(out / "results.incomplete.csv")) == 52
    # a plot drawn before the signal is kept aside; after it, none is drawn (it stops)
    assert (out / "y.incomplete.png").is_file() == (where != "csv")
    assert not [f for f in out.iterdir() if f.name.endswith(".cosim-tmp")]
    assert not (out / ".cosim.lock").exists()


# --- a full disk (item 3) -----------------------------------------------------------------------
@pytest.fixture
def small_disk(tmp_path):
    """A 200 kB tmpfs; where mounting is not allowed, a 200 kB limit per file
    (RLIMIT_FSIZE: writes beyond it fail with EFBIG, the same path as ENOSPC)."""
    d = tmp_path / "disk"
    d.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=200k", "tmpfs", str(d)],
                       capture_output=True)
    if r.returncode == 0:
        yield d, None
        subprocess.run(["umount", str(d)], check=True)
        return

    def limit():
        import resource

        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (200 * 1024, 200 * 1024))

    yield d, limit


def test_a_full_disk_ends_the_run_with_whole_rows_and_a_message(sleeper, tmp_path,
                                                                small_disk):
    """On 2db306e: a traceback (OSError ENOSPC), no message naming the directory, a torn
    last row."""
    disk, limit = small_disk
    out = disk / "out"
    sc = tmp_path / "s.json"
    sc.write_text(json.dumps(slow_doc(sleeper, "", stop=20.0, sleep_us=0.0)))  # ~700 kB
    r = subprocess.run([*COSIM, "run", str(sc), "-o", str(out), "-q"], capture_output=True,
                       text=True, preexec_fn=limit)
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr
    csv = out / "results.incomplete.csv"
    rows = _lines(csv)
    assert rows[0] == "time,s.y" and all(len(x.split(",")) == 2 for x in rows)
    assert f"cannot write the results in {out}: writing results.incomplete.csv: " in r.stderr
    assert f"kept {len(rows) - 1} complete rows in results.incomplete.csv" in r.stderr
    assert 1000 < len(rows) < 20001
    assert not (out / "results.csv").exists() and not list(out.glob("*.png"))
    assert not list(out.glob("*.cosim-tmp")) and not (out / ".cosim.lock").exists()


def test_a_plot_that_does_not_fit_leaves_no_png_under_a_final_name(sleeper, tmp_path,
                                                                   small_disk):
    """On 2db306e: a traceback, and the CSV already under its final name without a summary."""
    disk, limit = small_disk
    out = disk / "out"
    if limit is None:     # the tmpfs: leave 16 kB, enough for the CSV and summary, not the PNG
        (disk / "filler").write_bytes(bytes(184 * 1024))
    else:                 # a limit per file: below the PNG's ~27 kB, above the others
        def limit():
            import resource

            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (12 * 1024, 12 * 1024))
    sc = tmp_path / "s.json"
    sc.write_text(json.dumps(slow_doc(sleeper, "", stop=0.05, sleep_us=0.0)))
    r = subprocess.run([*COSIM, "run", str(sc), "-o", str(out), "-q"], capture_output=True,
                       text=True, preexec_fn=limit)
    assert r.returncode == 1, r.stderr
    assert f"cannot write the results in {out}: writing y.png: " in r.stderr
    assert "kept 51 complete rows in results.incomplete.csv" in r.stderr
    assert sorted(f.name for f in out.iterdir()) == [
        "results.incomplete.csv", "results.incomplete.units.csv", "summary.incomplete.json"]
    s = json.loads((out / "summary.incomplete.json").read_text())
    assert s["complete"] is False and "writing y.png" in s["error"]


# --- a killed sweep leaves nothing behind (item 8) ---------------------------------------------
def _children(pid: int) -> list[int]:
    out = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split()
        out += [int(x) for x in text]
    return out


def _descendants(pid: int) -> list[int]:
    """Children, grandchildren, ...: a local sweep's workers are its fork server's children
    (cosim/sweep/forkserver.py)."""
    out = []
    for k in _children(pid):
        out += [k, *_descendants(k)]
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state not in ("Z", "X")


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _sweep(sleeper, tmp_path, stop, n_cases, env=None, sigint_ignored=False):
    """`cosim sweep` of n_cases Sleeper cases; sigint_ignored: started as a shell without
    job control starts a background command, SIGINT inherited ignored."""
    sc = tmp_path / "slow.json"
    sc.write_text(json.dumps(slow_doc(sleeper, "", stop=stop)))
    values = ",".join(str(1000 + i) for i in range(n_cases))
    return subprocess.Popen([*COSIM, "sweep", str(sc), "--vary", f"s.sleep_us={values}",
                             "-o", str(tmp_path / "sw"), "--workers", "2", "-q", "--no-plots"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=_ignore_sigint if sigint_ignored else None)


def _stepping(pid: int) -> bool:
    """The case process has loaded the Sleeper FMU (it runs its case, its spec read)."""
    try:
        return "Sleeper" in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


def _wait_for_cases(p, n, timeout=60.0) -> list[int]:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        kids = [k for k in _descendants(p.pid) if _stepping(k)]
        if len(kids) >= n:
            return kids
        time.sleep(0.05)
    raise AssertionError("the sweep started no cases")


def test_a_sigkilled_sweep_leaves_no_case_running(sleeper, tmp_path):
    """On 2db306e its case processes ran on to their end after the sweep was SIGKILLed."""
    p = _sweep(sleeper, tmp_path, stop=20.0, n_cases=4)     # cases of ~20 s each
    kids = _wait_for_cases(p, 2)
    p.kill()
    p.communicate(timeout=60)
    t0 = time.monotonic()
    while any(_alive(k) for k in kids) and time.monotonic() - t0 < 10:
        time.sleep(0.05)
    left = [k for k in kids if _alive(k)]
    for k in left:                   # a failing test leaves nothing running either
        os.kill(k, signal.SIGKILL)
    assert not left


@pytest.mark.parametrize("sig, ignored", [(signal.SIGINT, False), (signal.SIGTERM, False),
                                         (signal.SIGINT, True)],
                         ids=["SIGINT", "SIGTERM", "SIGINT-inherited-ignored"])
def test_an_interrupted_sweep_counts_what_cases_jsonl_holds(sleeper, tmp_path, sig, ignored):
    # 120 cases of ~0.6 s (the Sleeper sleeps: wall time, not CPU), a 36 s window: with warm
    # workers (no start-up per worker) 12 cases of 0.2 s, and once (load 11) 40 cases of
    # 0.6 s, ended the sweep before the niced test process below sent its signal; the
    # interrupt ends it early, so the window costs nothing. SIGINT inherited ignored (a
    # background job of a shell without job control, as a CI runner may start the suite): the
    # sweep ran all 120 cases and exited 0 before it set its SIGINT handler itself
    p = _sweep(sleeper, tmp_path, stop=0.6, n_cases=120, sigint_ignored=ignored)
    cases = tmp_path / "sw" / "cases.jsonl"
    t0 = time.monotonic()
    while not (cases.is_file() and cases.read_text().count("\n") >= 2):
        assert p.poll() is None and time.monotonic() - t0 < 60
        time.sleep(0.02)
    kids = _descendants(p.pid)
    p.send_signal(sig)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 1, (out, err)
    n = len(cases.read_text().splitlines())
    assert f"sweep: {n}/120 cases in " in out and "left; rerun the same command" in err
    assert not [k for k in kids if _alive(k)]


def test_results_in_a_subfolder_of_outdir(sleeper, tmp_path):
    """outputs.file "sub/r.csv": the folder is made (on 2db306e and before this, a
    FileNotFoundError; here it ended the run with 'cannot write')."""
    doc = slow_doc(sleeper, "", stop=0.02, sleep_us=0.0)
    doc["outputs"]["file"] = "sub/r.csv"
    sc = tmp_path / "s.json"
    sc.write_text(json.dumps(doc))
    out = tmp_path / "out"
    assert main(["run", str(sc), "-o", str(out), "-q"]) == 0
    assert len(_lines(out / "sub" / "r.csv")) == 22 and (out / "sub" / "r.units.csv").is_file()
    assert json.loads((out / "summary.json").read_text())["files"]["results"] == "sub/r.csv"


def test_a_sweep_on_a_full_disk_stops_with_whole_records_and_a_message(sleeper, tmp_path,
                                                                      small_disk):
    """On 2db306e: a traceback (OSError) and a torn last line in cases.jsonl."""
    disk, limit = small_disk
    out = disk / "sw"
    out.mkdir()
    # cases.jsonl nearly fills its first 4 kB (a record of another sweep): a record or two
    # more fit; the tmpfs keeps 2 pages for the lock and sweep.json
    (out / "cases.jsonl").write_text(json.dumps({"id": "other", "pad": "x" * 3600}) + "\n")
    if limit is None:
        (disk / "filler").write_bytes(bytes(188 * 1024))
    else:
        def limit():
            import resource

            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
    sc = tmp_path / "s.json"
    sc.write_text(json.dumps(slow_doc(sleeper, "", stop=0.01, sleep_us=0.0)))
    values = ",".join(str(i) for i in range(20))
    r = subprocess.run([*COSIM, "sweep", str(sc), "--vary", f"s.sleep_us={values}", "-o",
                        str(out), "--workers", "2", "-q", "--no-plots"], capture_output=True,
                       text=True, preexec_fn=limit)
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr
    lines = _lines(out / "cases.jsonl")[1:]
    assert 0 < len(lines) < 20 and all(json.loads(x)["status"] == "ok" for x in lines)
    assert f"cannot write the sweep's files in {out}: " in r.stderr
    assert f" (cases.jsonl); cases.jsonl holds {len(lines)} finished case(s): rerun the same " \
           "command to resume" in r.stderr
    assert not (out / ".cosim.lock").exists()


# --- extraction folders name their owner; a killed process's are removed by the next one ---
def _folder(tmp: Path, pid: int, start, label="Sleeper", age_s=0.0) -> Path:
    ns = os.stat("/proc/self/ns/pid").st_ino
    d = tmp / f"cosim-{label}-p{pid}-s{start}-n{ns}-abcd_123"
    (d / "binaries").mkdir(parents=True)
    (d / "modelDescription.xml").write_text("<fmiModelDescription/>")
    if age_s:
        os.utime(d, (time.time() - age_s, time.time() - age_s))
    return d


def test_stale_extraction_folders_of_dead_or_other_processes_go_live_and_foreign_stay(
        tmp_path):
    from cosim import owned_dirs

    dead = subprocess.Popen(["true"])
    dead.wait()                                        # reaped: the pid names no process
    live = subprocess.Popen(["sleep", "60"])
    try:
        live_start = owned_dirs._stat_start(live.pid)
        pid, start, _ = owned_dirs.owner_token()
        gone = [_folder(tmp_path, dead.pid, 12345),
                _folder(tmp_path, live.pid, int(live_start) + 1, "Reused"),  # pid reused
                _folder(tmp_path, 1, 7, "Old", age_s=2 * 86400)]            # and legacy:
        legacy = tmp_path / "cosim-Faulty-x1y2z3w4"
        legacy.mkdir()
        (legacy / "modelDescription.xml").write_text("")
        os.utime(legacy, (time.time() - 2 * 86400,) * 2)
        gone.append(legacy)
        kept = [_folder(tmp_path, live.pid, live_start),            # a live process's
                _folder(tmp_path, pid, start, "Mine"),              # this process's
                tmp_path / "cosim-results-20261218",     # a day old, not cosim's naming
                tmp_path / "cosim-Faulty-a1b2c3d4",      # older naming, but a day not over
                tmp_path / "other-Sleeper-p1-s2-n3-abcdefgh"]
        for d in kept[2:]:
            d.mkdir()
            (d / ("modelDescription.xml" if "Faulty" in d.name else "notes.txt")).write_text("")
        os.utime(kept[2], (time.time() - 2 * 86400,) * 2)
        (tmp_path / "cosim-Plain-p1-s2-n3-abcdefgh").write_text("a file, not a folder")
        assert sorted(owned_dirs.stale_folders(str(tmp_path))) == sorted(map(str, gone))
        assert owned_dirs.remove_stale(str(tmp_path)) == len(gone)
        assert not any(d.exists() for d in gone) and all(d.exists() for d in kept)
    finally:
        live.kill()
        live.wait()
    # a zombie (killed, not yet reaped) is gone as well
    z = subprocess.Popen(["sleep", "60"])
    zs = owned_dirs._stat_start(z.pid)
    d = _folder(tmp_path, z.pid, zs, "Zombie")
    os.kill(z.pid, signal.SIGKILL)
    t0 = time.monotonic()
    while owned_dirs._stat_start(z.pid) is not None and time.monotonic() - t0 < 10:
        time.sleep(0.01)
    assert str(d) in owned_dirs.stale_folders(str(tmp_path))
    z.wait()


def test_a_sigkilled_workers_extraction_is_gone_after_the_next_run(sleeper, tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    p = _sweep(sleeper, tmp_path, stop=20.0, n_cases=2, env=env)   # cases of ~20 s
    try:
        victim = _wait_for_cases(p, 1)[0]
        mine = list(tmp.glob(f"cosim-Sleeper-p{victim}-s*"))
        assert len(mine) == 1 and (mine[0] / "modelDescription.xml").is_file()
    finally:
        # the sweep first: killed before its worker, it cannot start a replacement worker,
        # whose first extraction would already remove the victim's folder (the rule under test)
        p.kill()                        # the sweep and its workers: no exit handler runs
        p.communicate(timeout=60)
    try:
        os.kill(victim, signal.SIGKILL)     # if the parent-death chain has not already
    except ProcessLookupError:
        pass
    t0 = time.monotonic()
    while _alive(victim) and time.monotonic() - t0 < 30:
        time.sleep(0.05)
    assert mine[0].is_dir()             # left behind
    sc = tmp_path / "short.json"
    sc.write_text(json.dumps(slow_doc(sleeper, "", stop=0.01, sleep_us=0.0)))
    r = subprocess.run([*COSIM, "run", str(sc), "-o", str(tmp_path / "next"), "-q"],
                       env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert not mine[0].exists()
    assert not list(tmp.glob("cosim*"))     # the other killed processes' too, and its own
