"""cosim sweep with long-lived worker processes (--isolation worker, the default): the same
records as a process per case, bit for bit; a crash or a timeout kills only its worker, which
is replaced, and the sweep goes on; workers are reused and one that died idle is replaced
without failing a case."""

from __future__ import annotations

import csv
import json
import os
import signal
import sys
import time
from pathlib import Path

import pytest

from cosim import sweep
from cosim.cli import main

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE / "vendor_fmus"))
import vendor_build as vendor  # noqa: E402

TIMING = {"wall_time_s", "process_time_s"}     # the only fields that differ between runs
LAST_Y = 9 * 0.001 + 0.001   # the Sleeper's y = t + h at its last step, t = 9 h (exact)


def records(out: Path) -> dict[str, dict]:
    """cases.jsonl by case id, without the timings."""
    recs = [json.loads(x) for x in (out / "cases.jsonl").read_text().splitlines()]
    return {r["id"]: {k: v for k, v in r.items() if k not in TIMING} for r in recs}


def table(out: Path) -> list[dict]:
    with open(out / "results.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in csv.DictReader(f)]


def both_modes(args: list[str], tmp_path: Path) -> tuple[Path, Path]:
    """The sweep run with --isolation worker and with --isolation process."""
    outs = []
    for isolation in ("worker", "process"):
        out = tmp_path / isolation
        assert main([*args, "-o", str(out), "-q", "--no-plots", "--isolation", isolation]) == 0
        outs.append(out)
    return outs[0], outs[1]


def assert_same_results(a: Path, b: Path, n: int) -> None:
    """Exact: the same FMUs, parameters and seeds give the same IEEE doubles (nothing in a
    case depends on the process it runs in); shortest round-trip floats in both files,
    compared as JSON text (NaN metrics included)."""
    ra, rb = records(a), records(b)
    assert len(ra) == n
    assert {k: json.dumps(v, sort_keys=True) for k, v in ra.items()} == \
        {k: json.dumps(v, sort_keys=True) for k, v in rb.items()}
    assert table(a) == table(b)
    assert (a / "points.csv").read_bytes() == (b / "points.csv").read_bytes()


def test_native_paper_sweep_is_the_same_in_workers_and_in_processes(tmp_path, native_fmus):
    fmu_dir = next(iter(native_fmus.values())).parent
    args = ["sweep", str(ROOT / "scenarios" / "paper_takeoff_hover_landing.json"),
            "--fmu-dir", str(fmu_dir), "--stop-time", "0.1", "--seeds", "3",
            "--vary", "plant.amp_err=0.005,0.05", "--workers", "2"]
    worker, process = both_modes(args, tmp_path)
    assert_same_results(worker, process, 6)
    recs = records(worker).values()
    assert all(r["status"] == "ok" for r in recs)
    # the seeds and the varied parameter reach the FMUs: six distinct runs
    assert len({json.dumps(r["metrics"], sort_keys=True) for r in recs}) == 6


def test_pythonfmu_sweep_is_the_same_in_workers_and_in_processes(master_scenario, tmp_path):
    """pythonfmu FMUs run many instances in one worker (never freed: cosim.fmu.Instance.
    safe_to_free); each case's draws are its seed's alone."""
    sc = master_scenario({"format": "1.0",
                          "fmus": {"noise": {"path": "Noise", "parameters": {"seed": 0}},
                                   "gain": {"path": "Gain"}},
                          "connections": [{"from": "noise.r", "to": "gain.u"}],
                          "experiment": {"stop": 0.01, "step": 0.001,
                                         "unconnected_inputs": "use-start"},
                          "outputs": {"variables": ["noise.r", "gain.y"]}})
    args = ["sweep", str(sc), "--seeds", "4", "--seed-param", "noise.seed", "--vary",
            "gain.k=1,3", "--workers", "2"]
    worker, process = both_modes(args, tmp_path)
    assert_same_results(worker, process, 8)
    assert len({r["metrics"]["noise.r"] for r in records(worker).values()}) == 4


@pytest.fixture(scope="module")
def sleeper(tmp_path_factory):
    return vendor.sleeper(tmp_path_factory.mktemp("sleeper"))


def sleeper_scenario(sleeper, tmp_path: Path) -> Path:
    sc = tmp_path / "sleeper.json"
    sc.write_text(json.dumps({
        "format": "1.0",
        "fmus": {"s": {"path": str(sleeper), "parameters": {"sleep_us": 0.0, "crash_at": -1}}},
        "experiment": {"stop": 0.01, "step": 0.001},
        "outputs": {"variables": ["s.y"]}}))
    return sc


def test_a_crash_and_a_hang_kill_only_their_worker_and_the_sweep_goes_on(sleeper, tmp_path):
    """One worker runs the four cases in turn: a hang (5 s per step: the timeout kills it),
    a segfault at step 2, a hang, a good case; each failure takes its worker, the next case
    gets a fresh one. The records are those of a process per case."""
    sc = sleeper_scenario(sleeper, tmp_path)
    args = ["sweep", str(sc), "--vary", "s.crash_at=2,-1", "--vary", "s.sleep_us=5e6,0",
            "--timeout", "4", "--workers", "1", "--metrics", "cosim.sweep.case:final_values"]
    worker, process = both_modes(args, tmp_path)
    assert_same_results(worker, process, 4)
    by_point = {(r["params"]["s.crash_at"], r["params"]["s.sleep_us"]): r
                for r in records(worker).values()}
    assert by_point[(2, 5e6)]["error"] == "timed out after 4 s"
    assert by_point[(-1, 5e6)]["error"] == "timed out after 4 s"
    crash = by_point[(2, 0)]
    assert crash["status"] == "failed"
    assert crash["error"].startswith(f"case process exited with code {-signal.SIGSEGV} "
                                     "without a result")
    good = by_point[(-1, 0)]
    assert good["status"] == "ok" and good["metrics"] == {"s.y": LAST_Y}
    assert not sweep.workers._IDLE          # the sweep ended its workers


def case_spec(sc: Path, sleep_us: float = 0.0) -> dict:
    return {"scenario": str(sc), "base_dir": str(sc.parent), "sets": {"s.sleep_us": sleep_us},
            "metrics": "cosim.sweep.case:final_values", "pythonpath": [os.getcwd()],
            "cwd": os.getcwd()}


def test_a_worker_runs_many_cases_and_one_that_died_idle_is_replaced(sleeper, tmp_path):
    sc = sleeper_scenario(sleeper, tmp_path)
    spec = case_spec(sc)
    try:
        first = sweep.run_in_worker(spec)
        [w] = sweep.workers._IDLE
        pid = w.proc.pid
        second = sweep.run_in_worker(spec)
        assert [x.proc.pid for x in sweep.workers._IDLE] == [pid]     # the same process
        alone = sweep.run_in_subprocess(spec)
        assert {k: v for k, v in first.items() if k not in TIMING} == \
            {k: v for k, v in second.items() if k not in TIMING} == \
            {k: v for k, v in alone.items() if k not in TIMING}
        assert first["status"] == "ok" and first["metrics"] == {"s.y": LAST_Y}
        os.kill(pid, signal.SIGKILL)                  # dies idle (e.g. the OOM killer)
        w.proc.wait()
        third = sweep.run_in_worker(spec)
        assert third["status"] == "ok", third          # not charged to the case
        assert [x.proc.pid for x in sweep.workers._IDLE] != [pid]
    finally:
        sweep.close_workers()
    assert not sweep.workers._IDLE


def test_an_interrupted_worker_sweep_exits_1(master_scenario, tmp_path, monkeypatch, capsys):
    sc = master_scenario({"format": "1.0",
                          "fmus": {"noise": {"path": "Noise", "parameters": {"seed": 0}}},
                          "experiment": {"stop": 0.01, "step": 0.001},
                          "outputs": {"variables": ["noise.r"]}})
    calls = []

    def interrupt(self, spec, timeout):
        calls.append(1)
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep.workers.Worker, "run", interrupt)
    rc = main(["sweep", str(sc), "--seeds", "2", "--seed-param", "noise.seed", "-o",
               str(tmp_path / "o"), "-q", "--workers", "1"])
    assert rc == 1 and calls
    assert "rerun the same command to resume" in capsys.readouterr().err
    assert not sweep.workers._IDLE


def test_a_worker_that_cannot_start_fails_the_case_as_a_process_would(sleeper, tmp_path):
    """Three fresh workers end before taking the case (cosim shadowed in their working
    directory, the first entry of their sys.path):
    the case fails with the record of a process of its own, the interpreter's last words."""
    shadow = tmp_path / "shadow" / "cosim"
    shadow.mkdir(parents=True)
    (shadow / "__init__.py").write_text('raise ImportError("no cosim here")\n')
    spec = {**case_spec(sleeper_scenario(sleeper, tmp_path)),
            "cwd": str(shadow.parent)}
    in_worker = sweep.run_in_worker(spec)
    alone = sweep.run_in_subprocess(spec)
    assert in_worker["error"].startswith("case process exited with code 1 without a result")
    assert "ImportError: no cosim here" in in_worker["error"]
    assert {k: v for k, v in in_worker.items() if k not in TIMING} == \
        {k: v for k, v in alone.items() if k not in TIMING}
    assert not sweep.workers._IDLE


def test_a_worker_is_retired_after_its_share_of_cases(sleeper, tmp_path, monkeypatch):
    monkeypatch.setattr(sweep.workers, "CASES_PER_WORKER", 2)
    spec = case_spec(sleeper_scenario(sleeper, tmp_path))
    pids = []
    try:
        for _ in range(3):
            assert sweep.run_in_worker(spec)["status"] == "ok"
            pids.append([w.proc.pid for w in sweep.workers._IDLE])
    finally:
        sweep.close_workers()
    assert pids[0] and pids[1] == [] and pids[2] and pids[2] != pids[0]


def test_a_local_sweep_forks_warm_workers_that_hold_none_of_its_files(sleeper, tmp_path):
    """start_warm (what run_local does first, on Linux): the workers are forked from a fork
    server, give a process's records, hold none of the sweep's open files (its lock, its
    cases.jsonl) and end with it; a worker killed idle is replaced by another fork, and
    with the server gone a fresh interpreter takes the case."""
    from cosim.sweep.forkserver import ForkedProc

    spec = case_spec(sleeper_scenario(sleeper, tmp_path))
    held = open(tmp_path / "held.txt", "w")          # as the sweep's lock and records are
    try:
        sweep.workers.start_warm(spec)
        [server] = sweep.workers._SERVERS.values()
        first = sweep.run_in_worker(spec)
        [w] = sweep.workers._IDLE
        assert isinstance(w.proc, ForkedProc)
        assert Path(f"/proc/{w.proc.pid}/status").read_text().count(
            f"PPid:\t{server.pid}\n") == 1                 # a child of the server
        for pid in (server.pid, w.proc.pid):
            fds = [os.readlink(p) for p in Path(f"/proc/{pid}/fd").iterdir()]
            assert str(tmp_path / "held.txt") not in fds
        alone = sweep.run_in_subprocess(spec)
        assert {k: v for k, v in first.items() if k not in TIMING} == \
            {k: v for k, v in alone.items() if k not in TIMING}
        os.kill(w.proc.pid, signal.SIGKILL)
        assert w.proc.wait() == -signal.SIGKILL
        assert sweep.run_in_worker(spec)["status"] == "ok"
        assert isinstance(sweep.workers._IDLE[0].proc, ForkedProc)
        pids = [server.pid, sweep.workers._IDLE[0].proc.pid]
        os.kill(server.pid, signal.SIGKILL)       # its idle worker dies with it
        t0 = time.monotonic()
        while _running(pids[1]) and time.monotonic() - t0 < 10:
            time.sleep(0.01)
        again = sweep.run_in_worker(spec)          # a fresh interpreter takes over
        assert {k: v for k, v in again.items() if k not in TIMING} == \
            {k: v for k, v in alone.items() if k not in TIMING}
        assert not isinstance(sweep.workers._IDLE[0].proc, ForkedProc)
    finally:
        held.close()
        sweep.close_workers()
    assert not sweep.workers._IDLE and not sweep.workers._SERVERS
    assert not [p for p in pids if _running(p)]


def _running(pid: int) -> bool:
    """Alive and not a zombie (an orphan's zombie waits for whoever reaps here)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] not in "ZX"
    except OSError:
        return False
