"""Benchmark: sweep throughput with long-lived workers against a process per case.

    .venv/bin/python benchmarks/bench_sweep_isolation.py [--seeds 8,40] [--workers 2]
        [--repeats 2] [--python-seeds 4] [--python-stop 0.02] [--skip-python] [--json FILE]

Two sweeps, each run with `--isolation worker` and `--isolation process`, alternated
(worker, process, worker, process, ...) so that a change of machine load hits both, each into
a fresh output directory:

- native: the paper scenario (scenarios/paper_takeoff_hover_landing.json, the whole 1 s)
  over --seeds seeds (a comma list: one sweep per count; a worker's start-up is spread over
  more cases in a longer sweep) with the native C FMUs (built into a temporary folder by
  models.build_native.build_all), the paper metrics; target: worker >= 5 x process in cases
  per second;
- pythonfmu: the same scenario stopped at --python-stop over --python-seeds seeds with the
  pythonfmu FMUs (models.build.build_all in a fresh interpreter); target: worker no slower.

The time is that of cosim.sweep.run_sweep (the cases run and the table written; the
scenario's checks before it are the same in both modes and left out; on Linux a local
worker sweep forks its workers from a fork server of the sweep process, warm from those
checks, inside the time: cosim/sweep/forkserver.py). Prints each run, the
median cases per second of each mode and the median of the per-round ratios (with min and
max), the median time per case seen by the sweep (process_time_s: a process's start-up
included in the process mode, a worker's only in its first case), and whether every run
gave the same records (timings aside).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from cosim import sweep  # noqa: E402
from cosim.cli import build_parser  # noqa: E402
from cosim.commands.sweep import build_spec  # noqa: E402

PAPER = ROOT / "scenarios" / "paper_takeoff_hover_landing.json"
MODES = ("worker", "process")
TARGET_NATIVE = 5.0          # worker / process, cases per second
TARGET_PYTHON = 1.0


def spec_of(fmu_dir: Path, seeds: int, stop: float | None):
    argv = ["sweep", str(PAPER), "--fmu-dir", str(fmu_dir), "--seeds", str(seeds), "-q"]
    if stop is not None:
        argv += ["--stop-time", str(stop)]
    return build_spec(build_parser("sweep").parse_args(argv))


def one(spec, workers: int, isolation: str, outdir: Path) -> tuple[float, list[str], list]:
    t0 = time.perf_counter()
    out = sweep.run_sweep(spec, outdir, workers=workers, progress=False, plots=False,
                          isolation=isolation)
    dt = time.perf_counter() - t0
    if len(out.records) != len(out.cases) or out.failed:
        raise SystemExit(f"{isolation}: {out.failed} of {len(out.cases)} cases failed")
    recs = [json.loads(x) for x in (outdir / sweep.CASES_FILE).read_text().splitlines()]
    same = sorted(json.dumps({k: v for k, v in r.items()
                              if k not in ("wall_time_s", "process_time_s")}, sort_keys=True)
                  for r in recs)
    return dt, same, [r["process_time_s"] for r in recs]


def compare(name: str, spec, workers: int, repeats: int, tmp: Path) -> dict:
    n = len(spec.cases())
    rate: dict[str, list[float]] = {m: [] for m in MODES}
    per_case: dict[str, list[float]] = {m: [] for m in MODES}
    seen = []
    for r in range(repeats):
        for m in MODES:
            dt, recs, times = one(spec, workers, m, tmp / f"{name}_{m}_{r}")
            rate[m].append(n / dt)
            per_case[m] += times
            seen.append(recs)
            print(f"{name} round {r + 1}: {m:7s} {n} cases in {dt:6.2f} s = "
                  f"{n / dt:6.2f} cases/s", flush=True)
    ratios = [w / p for w, p in zip(rate["worker"], rate["process"], strict=True)]
    return {"cases": n, "workers": workers, "cases_per_s": rate,
            "median_cases_per_s": {m: statistics.median(v) for m, v in rate.items()},
            "median_case_s": {m: statistics.median(v) for m, v in per_case.items()},
            "ratio_median": statistics.median(ratios), "ratio_min": min(ratios),
            "ratio_max": max(ratios), "identical_records": all(x == seen[0] for x in seen)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="8,40")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--python-seeds", type=int, default=4)
    ap.add_argument("--python-stop", type=float, default=0.02)
    ap.add_argument("--skip-python", action="store_true")
    ap.add_argument("--json", help="write the figures to this file")
    a = ap.parse_args()
    from models.build_native import build_all

    res = {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "load_before": _load()}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        build_all(tmp / "native", log=lambda *x: None)
        for seeds in (int(x) for x in a.seeds.split(",")):
            res[f"native_{seeds}"] = compare(f"native_{seeds}",
                                             spec_of(tmp / "native", seeds, None),
                                             a.workers, a.repeats, tmp)
        if not a.skip_python:
            from interop_ecos import build_fmus

            (tmp / "python").mkdir()
            build_fmus(tmp / "python")
            res["pythonfmu"] = compare(
                "pythonfmu", spec_of(tmp / "python", a.python_seeds, a.python_stop),
                a.workers, a.repeats, tmp)
    res["load_after"] = _load()
    print(f"load average before {res['load_before']}, after {res['load_after']}")
    ok = True
    parts = [(k, TARGET_NATIVE, "paper scenario, native FMUs") for k in res
             if k.startswith("native_")]
    parts.append(("pythonfmu", TARGET_PYTHON,
                  f"paper scenario to {a.python_stop:g} s, pythonfmu FMUs"))
    for name, target, what in parts:
        if name not in res:
            continue
        R = res[name]
        med, case = R["median_cases_per_s"], R["median_case_s"]
        print(f"{name} ({what}; {R['cases']} cases, {R['workers']} workers, medians of "
              f"{a.repeats}): worker {med['worker']:.2f} cases/s, process "
              f"{med['process']:.2f} cases/s; ratio {R['ratio_median']:.2f} "
              f"(min {R['ratio_min']:.2f}, max {R['ratio_max']:.2f}; target >= {target:g})"
              f"; per case {case['worker']:.3f} s in a worker, {case['process']:.3f} s as a "
              f"process; identical records: {R['identical_records']}")
        ok &= R["identical_records"]
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")
    return 0 if ok else 1


def _load() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "?"


if __name__ == "__main__":
    sys.exit(main())
