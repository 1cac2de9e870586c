"""Peak memory of `cosim run` against the simulated time (issue 23 item 4: bounded by the run's
configuration, not its length).

    .venv/bin/python benchmarks/memory.py [--stop 1 10 60] [--fmu-dir fmus/native]
                                          [--variants ...] [--json out.json]

Runs the paper scenario (scenarios/paper_takeoff_hover_landing.json, native FMUs: build them
with `cosim build --native`) for each stop time in a fresh process and reads that process's
peak resident set size (os.wait4's ru_maxrss, the child alone). Variants:
  master    --no-plots, the scenario without its metrics function: what cosim itself keeps;
  plots     with the scenario's four plots (read back from the CSV in blocks), no metrics;
  metrics   --no-plots with the scenario's metrics (validation.sweep_metrics:paper_run), which
            reads its columns back in blocks (RunResult.blocks into a maglev.metrics.Scan).
Prints one line per run and, per variant, the ratio of the largest peak to the smallest
(flat: <= 1.2).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "scenarios" / "paper_takeoff_hover_landing.json"
COSIM = [sys.executable, "-m", "cosim.cli"]
VARIANTS = ("master", "plots", "metrics")
FLAT = 1.2


def scenario(tmp: Path, variant: str) -> Path:
    doc = json.loads(PAPER.read_text())
    if variant != "metrics":
        doc.pop("metrics", None)
    path = tmp / f"paper_{variant}.json"
    path.write_text(json.dumps(doc))
    return path


def peak_rss_mb(cmd: list[str]) -> tuple[float, int]:
    """(peak RSS [MB], exit code) of one child process."""
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode()
    proc.stderr.close()
    if proc.returncode:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{err}")
    scale = 1 if sys.platform == "darwin" else 1024          # Linux: KiB
    return usage.ru_maxrss * scale / 1e6, proc.returncode


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stop", type=float, nargs="+", default=[1.0, 10.0, 60.0])
    ap.add_argument("--fmu-dir", default=str(ROOT / "fmus" / "native"))
    ap.add_argument("--variants", nargs="+", choices=VARIANTS, default=list(VARIANTS))
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    figures: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp_s:
        tmp = Path(tmp_s)
        for variant in args.variants:
            sc = scenario(tmp, variant)
            figures[variant] = {}
            for stop in args.stop:
                cmd = [*COSIM, "run", str(sc), "--fmu-dir", args.fmu_dir, "--stop-time",
                       repr(stop), "-q", "-o", str(tmp / f"out_{variant}_{stop:g}")]
                if variant != "plots":
                    cmd.append("--no-plots")
                mb, _ = peak_rss_mb(cmd)
                figures[variant][f"{stop:g}"] = mb
                print(f"{variant:8s} {stop:6g} s simulated: peak RSS {mb:7.1f} MB", flush=True)
    print()
    flat = True
    for variant, per_stop in figures.items():
        ratio = max(per_stop.values()) / min(per_stop.values())
        ok = ratio <= FLAT
        flat &= ok
        print(f"{variant:8s} largest / smallest peak: {ratio:.3f} "
              f"({'flat' if ok else 'grows'} by the {FLAT} rule)")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    return 0 if flat else 1


if __name__ == "__main__":
    sys.exit(main())
