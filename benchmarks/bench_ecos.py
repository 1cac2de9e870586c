"""Per-step cost of a scenario in cosim (Gauss-Seidel, Jacobi) and in ecos (Python API in
process, standalone CLI), the same FMUs through `cosim export-ssp`.

    .venv/bin/python benchmarks/bench_ecos.py [SCENARIO] [--stop T]

Needs ecospy (pip) and libtbb12 (Debian). Prints one line per host; figures in docs/interop.md.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from interop_ecos import ecos_binary, ecos_env, run_ecos_python  # noqa: E402

from cosim.api import check, run_scenario  # noqa: E402
from cosim.ssp.export import PARAMETER_SET, export_ssp  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario", nargs="?",
                    default=str(ROOT / "scenarios" / "paper_takeoff_hover_landing.json"))
    ap.add_argument("--stop", type=float, help="override the stop time")
    a = ap.parse_args(argv)
    kw = {"stop_time": a.stop} if a.stop else {}
    out = {}
    for alg in ("gauss-seidel", "jacobi"):
        res = run_scenario(a.scenario, algorithm=alg, plots=False, **kw)
        n = res.summary["steps_done"]
        out[f"cosim {alg}"] = res.summary["wall_time_s"] / n
    ck = check(a.scenario, algorithm="jacobi", **kw)
    n, h = ck.n_steps, ck.scenario.step
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        files = export_ssp(ck, tmp / "system.ssp")
        r = run_ecos_python(files["ssp"], h, n, files.get("events"), record=[], tmp=tmp)
        out["ecos Python API (in process)"] = r["wall_step_s"] / n
        cmd = [str(ecos_binary()), "simulate", "--path", files["ssp"], "--stepSize", repr(h),
               "--stopTime", repr(ck.scenario.stop), "--parameterSet", PARAMETER_SET,
               "--noCsv", "-l", "info"]
        if "events" in files:
            cmd += ["--scenarioConfig", files["events"]]
        t0 = time.perf_counter()
        p = subprocess.run(cmd, cwd=tmp, env=ecos_env(), capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            print(p.stdout[-2000:], p.stderr[-2000:])
            raise SystemExit(f"ecos CLI failed: {p.returncode}")
        m = re.findall(r"simulated ([\d.]+)s in ([\d.]+)s", p.stdout + p.stderr)
        loop = float(m[-1][1]) if m else wall
        out["ecos CLI (loop)"] = loop / n
        out["ecos CLI (whole process)"] = wall / n
    for k, v in out.items():
        print(f"{k:32s} {v * 1e6:8.1f} us/step")
    print(json.dumps({"steps": n, "us_per_step": {k: round(v * 1e6, 1) for k, v in out.items()},
                      "cpus": os.cpu_count()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
