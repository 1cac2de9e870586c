"""Benchmark: parallel efficiency of `cosim sweep`, 2 workers against 1.

    .venv/bin/python benchmarks/bench_sweep.py [--cases 6] [--stop 0.05] [--repeats 2]

Runs the same sweep (the short paper scenario, --seeds CASES, stop time STOP) with 1 and
2 local workers, alternated (1, 2, 1, 2, ...) in one invocation so that a change of machine
load hits both, each into a fresh output directory. Prints each run's wall time, the median
per-case time (inside the case process, and including the process start), and
efficiency = T(1) / (2 T(2)) from the medians. Target: at least 80 %. Needs 2 idle cores.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from cosim.cli import main as cosim  # noqa: E402


def one(workers: int, cases: int, stop: float, outdir: Path) -> tuple[float, list[dict]]:
    args = ["sweep", str(ROOT / "scenarios" / "paper_short_sweep.json"), "--seeds", str(cases),
            "--stop-time", str(stop), "--metrics", "cosim.sweep.case:final_values",
            "--workers", str(workers), "-o", str(outdir), "-q", "--no-plots"]
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        rc = cosim(args)
    dt = time.perf_counter() - t0
    if rc != 0:
        raise SystemExit(f"sweep failed with exit code {rc}")
    recs = [json.loads(x) for x in (outdir / "cases.jsonl").read_text().splitlines()]
    return dt, recs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=6)
    ap.add_argument("--stop", type=float, default=0.05)
    ap.add_argument("--repeats", type=int, default=2)
    a = ap.parse_args()
    times: dict[int, list[float]] = {1: [], 2: []}
    inner, outer = [], []
    results: dict[int, list] = {1: [], 2: []}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.repeats):
            for w in (1, 2):
                dt, recs = one(w, a.cases, a.stop, Path(tmp) / f"w{w}_r{r}")
                times[w].append(dt)
                inner += [x["wall_time_s"] for x in recs]
                outer += [x["process_time_s"] for x in recs]
                results[w].append(sorted((x["id"], json.dumps(x["metrics"])) for x in recs))
                print(f"run {r + 1}: {w} worker(s): {a.cases} cases in {dt:.2f} s", flush=True)
    t1, t2 = statistics.median(times[1]), statistics.median(times[2])
    eff = t1 / (2 * t2)
    same = all(x == results[1][0] for x in results[1] + results[2])
    print(f"cases per sweep: {a.cases} (paper short scenario, stop {a.stop:g} s, "
          f"{round(a.stop / 1e-5)} steps)")
    print(f"per case: {statistics.median(inner):.2f} s in the case process, "
          f"{statistics.median(outer):.2f} s with the process start (medians)")
    print(f"T(1 worker) = {t1:.2f} s, T(2 workers) = {t2:.2f} s (medians of {a.repeats})")
    print(f"speed-up {t1 / t2:.2f}, parallel efficiency {eff * 100:.1f} % (target >= 80 %)")
    print(f"identical metrics in every run: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
