"""Benchmark: the cost of one plant doStep per plant option (issue 22 items 1 and 4).

    .venv/bin/python benchmarks/bench_dostep_options.py [--pairs 3] [--before REV]
        [--budget 2.0] [--only NAME ...] [--json FILE]

The paper scenario (scenarios/paper_takeoff_hover_landing.json: from t = 0, the takeoff)
with each option's plant parameters, stepped by the C host of benchmarks/native_host.py
(one clock_gettime pair per call); the figure is the median fmi2DoStep of the plant over
the run's steps. Flavours: the native FMUs built from this tree, the pythonfmu FMUs, and
with --before REV the native FMUs built from that commit (a git worktree in a temporary
folder), so that before and after alternate within each round (before, after, pythonfmu).
Each run is a process of its own (the native FMUs of two commits export the same names).
Steps per run and flavour: as many as fit in --budget seconds by 3- and 8-step probes (at
least 3, at most 3000), every run from t = 0.

Prints option -> native median, pythonfmu median, ratio to the default (native), and with
--before the before median and before / after.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PAPER = ROOT / "scenarios" / "paper_takeoff_hover_landing.json"
STEP = 1e-5

_LOOP = {"plant.amplifier": "current_loop", "plant.L_coil": 1.4998e-3,
         "plant.M_adjacent": -0.2814e-3, "plant.M_outer": -0.0379e-3}
_ROT = {"plant.free_roll": True, "plant.free_pitch": True, "plant.free_yaw": True}
# a mover that really tilts from the first step: centre of mass 10 mm above the coils and one
# amplifier error per coil (the paper's symmetric currents alone leave the angles ~1e-20 rad;
# an initial roll or pitch is refused at z = 0, the coils would sit below the surface)
_TILTING = _ROT | {"plant.com_z": 0.01, "plant.amp_err_per_coil": True}
_H32 = {"plant.field_model": "halbach", "plant.halbach_order": 32}
OPTIONS = {
    "default": {},
    "halbach order 16, attitude held": {"plant.field_model": "halbach",
                                        "plant.halbach_order": 16},
    "halbach order 32, attitude held": _H32,
    "first harmonic, roll pitch yaw free, tilting": _TILTING,
    "halbach order 32, roll pitch yaw free, tilting": _H32 | _TILTING,
    "halbach order 32, roll pitch free, tilting": _H32 | _TILTING
                                                  | {"plant.free_yaw": False},
    "nested turns": {"plant.coil_model": "turns"},
    "thermal": {"plant.thermal": True},
    "current loop with L and M": _LOOP,
    "full fidelity (all of them, com_z 10 mm, sensing errors, magnet 1 K warm)":
        _LOOP | _H32 | _ROT | {"plant.coil_model": "turns", "plant.thermal": True,
                               "plant.com_z": 0.01, "plant.foot_x": 0.1, "plant.foot_y": 0.1,
                               "plant.loop_bandwidth": 2000.0, "plant.gain_err": 0.005,
                               "plant.offset_err": 1e-3, "plant.noise_rms": 1e-3,
                               "plant.T_magnet0": 294.15},
}
# issue 22 item 1: targets of the native plant doStep [us]
TARGETS_US = {"default": 0.38, "halbach order 32, attitude held": 10.0,
              "halbach order 32, roll pitch yaw free, tilting": 50.0,
              "halbach order 32, roll pitch free, tilting": 50.0,
              "first harmonic, roll pitch yaw free, tilting": 5.0}

# one run in a fresh process: the plant's doStep median [us], the run's wall time and the
# time inside the FMUs' functions [s]
RUN = r'''
import json, sys, time
sys.path[:0] = [sys.argv[1], sys.argv[1] + "/benchmarks", sys.argv[1] + "/tests"]
from native_host import NativePlan
from cosim.api import check
from cosim.stepping import Master
scenario, fmu_dir, sets = sys.argv[2], sys.argv[3], json.loads(sys.argv[4])
steps, step = int(sys.argv[5]), float(sys.argv[6])
ck = check(scenario, sets=sets, stop_time=steps * step, fmu_dir=fmu_dir)
m = Master(ck)
m.initialize()
plan = NativePlan(m)
t0 = time.perf_counter()
plan.run()
wall = time.perf_counter() - t0
print(json.dumps({"plant_us": plan.step_median_us()["plant"], "wall_s": wall,
                  "inside_s": plan.inside_s(), "steps": ck.n_steps}))
sys.stdout.flush()
import os
os._exit(0)
'''


def run_once(fmu_dir: Path, sets: dict, steps: int) -> dict:
    p = subprocess.run([sys.executable, "-c", RUN, str(ROOT), str(PAPER), str(fmu_dir),
                        json.dumps(sets), str(steps), repr(STEP)], capture_output=True,
                       text=True, cwd=ROOT)
    if p.returncode != 0 or not p.stdout.strip():
        raise RuntimeError(f"run of {fmu_dir} {sets} failed:\n{p.stderr[-3000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def build_native(dest: Path, tree: Path = ROOT) -> Path:
    """models.build_native.build_all(dest) of the sources in `tree`, in a fresh process."""
    code = ("import sys; sys.path[:0] = [sys.argv[2], sys.argv[2] + '/src']; "
            "from models.build_native import build_all; "
            "build_all(sys.argv[1], force=True, log=lambda *a: None)")
    p = subprocess.run([sys.executable, "-c", code, str(dest), str(tree)], capture_output=True,
                       text=True, cwd=tree)
    if p.returncode != 0:
        raise RuntimeError(f"building the native FMUs of {tree} failed:\n{p.stderr[-3000:]}")
    return dest


def build_python(dest: Path) -> Path:
    sys.path.insert(0, str(ROOT / "tests"))
    from interop_ecos import build_fmus

    return build_fmus(dest)


def build_before(rev: str, tmp: Path, log) -> Path:
    """The native FMUs of commit `rev`: a detached git worktree in tmp, removed after."""
    tree = tmp / "before-tree"
    subprocess.run(["git", "worktree", "add", "--detach", str(tree), rev], cwd=ROOT,
                   check=True, capture_output=True)
    try:
        log(f"building the native FMUs of {rev}")
        return build_native(tmp / "before", tree)
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT,
                       capture_output=True)


def steps_for(fmu_dir: Path, sets: dict, budget: float) -> int:
    """Steps that take about `budget` s: the cost per step from 3- and 8-step probes (the
    first steps' set-up, the basis of the Halbach field, left out)."""
    w3 = run_once(fmu_dir, sets, 3)["inside_s"]
    if w3 > budget:                  # a second or more per step: the fewest steps
        return 3
    per_step = max((run_once(fmu_dir, sets, 8)["inside_s"] - w3) / 5, 1e-7)
    return max(3, min(3000, int(budget / per_step)))


def compare(pairs: int, flavours: dict[str, Path], options: dict, budget: float,
            log) -> dict:
    """{option: {"steps": {flavour: n}, flavour: [plant doStep median us per round]}}."""
    out = {}
    for name, sets in options.items():
        n = {f: steps_for(d, sets, budget) for f, d in flavours.items()}
        out[name] = {"sets": sets, "steps": n} | {f: [] for f in flavours}
        for r in range(pairs):
            for f, d in flavours.items():
                log(f"dostep round {r + 1}/{pairs}: {name}, {f}, {n[f]} steps")
                out[name][f].append(run_once(d, sets, n[f])["plant_us"])
    return out


def measure(pairs: int, before: str | None, budget: float, tmp: Path, log,
            only=None, native: Path | None = None, python: Path | None = None) -> dict:
    """The dostep part of benchmarks/run_all.py (and this script's): the flavours built
    (unless given), every option measured."""
    flavours = {}
    if before:
        flavours["before"] = build_before(before, tmp, log)
    if native is None:
        log("building the native FMUs")
        native = build_native(tmp / "native")
    flavours["native"] = native
    if python is None:
        log("building the pythonfmu FMUs (fresh interpreter)")
        python = build_python(tmp / "python")
    flavours["pythonfmu"] = python
    options = {k: v for k, v in OPTIONS.items() if not only or k in only}
    res = compare(pairs, flavours, options, budget, log)
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                         capture_output=True, text=True).stdout.strip()
    return {"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                        "load_avg_start": list(os.getloadavg())},
            "head": rev, "before": before, "step": STEP, "options": res}


def table(D: dict) -> list[dict]:
    """One row per option: the medians over the rounds, ratios to the default (native)."""
    opts = D["options"]
    base = statistics.median(opts["default"]["native"]) if "default" in opts else None
    rows = []
    for name, o in opts.items():
        nat, py = statistics.median(o["native"]), statistics.median(o["pythonfmu"])
        row = {"option": name, "steps": "/".join(str(v) for v in o["steps"].values()),
               "native_us": nat, "pythonfmu_us": py,
               "native_over_default": nat / base if base else None,
               "target_us": TARGETS_US.get(name)}
        if "before" in o:
            b = statistics.median(o["before"])
            ratios = [x / y for x, y in zip(o["before"], o["native"], strict=True)]
            row |= {"before_us": b, "before_over_after": statistics.median(ratios)}
        rows.append(row)
    return rows


def table_lines(rows, markdown: bool = False) -> list[str]:
    head = ["option", "native doStep", "pythonfmu doStep", "native / default", "before",
            "before / after", "target", "steps"]
    body = []
    for r in rows:
        t = r["target_us"]
        met = "" if t is None else f"<= {t:g} µs " + ("met" if r["native_us"] <= t
                                                     else "MISSED")
        body.append([r["option"], f"{r['native_us']:.3g} µs", f"{r['pythonfmu_us']:.4g} µs",
                     "" if r["native_over_default"] is None
                     else f"{r['native_over_default']:.3g} x",
                     f"{r['before_us']:.4g} µs" if "before_us" in r else "",
                     f"{r['before_over_after']:.3g} x" if "before_us" in r else "",
                     met, str(r["steps"])])
    if markdown:
        return ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)] + [
            "| " + " | ".join(row) + " |" for row in body]
    w = [max(len(row[i]) for row in [head] + body) for i in range(len(head))]
    return ["  ".join(c.ljust(w[i]) for i, c in enumerate(row)) for row in [head] + body]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=3, help="rounds")
    ap.add_argument("--before", metavar="REV", help="also the native FMUs of this commit")
    ap.add_argument("--budget", type=float, default=2.0,
                    help="seconds per run of the slowest flavour (sets the steps)")
    ap.add_argument("--only", action="append", choices=list(OPTIONS), default=[])
    ap.add_argument("--json", help="write the samples and the table here")
    a = ap.parse_args(argv)

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    with tempfile.TemporaryDirectory(prefix="bench-dostep-") as tmp:
        D = measure(a.pairs, a.before, a.budget, Path(tmp), log, a.only)
    D["rows"] = table(D)
    print("\n".join(table_lines(D["rows"])))
    if a.json:
        Path(a.json).write_text(json.dumps(D, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
