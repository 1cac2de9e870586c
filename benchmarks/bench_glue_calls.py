"""The time inside the native FMUs' FMI calls on the paper scenario, split into doStep and
the get/set calls: what the glue (models/native/glue) costs per call.

    .venv/bin/python benchmarks/bench_glue_calls.py fmus/native [other/fmu/dir ...] --rounds 3

Each round runs every given FMU folder once, alternating, through native_host.NativePlan
(cosim's own call plan from a C loop that clocks every call); printed per folder: the
medians over the rounds of the seconds inside doStep and inside the get/set calls per
simulated second, and the get/set calls' mean ns per call (the clock's own cost included).
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE))

from native_host import NativePlan  # noqa: E402

from cosim.api import check  # noqa: E402
from cosim.stepping import Master  # noqa: E402

PAPER = ROOT / "scenarios" / "paper_takeoff_hover_landing.json"


def one_run(fmu_dir: str) -> dict:
    ck = check(PAPER, fmu_dir=fmu_dir)
    m = Master(ck)
    m.initialize()
    plan = NativePlan(m, samples=False)
    plan.run()
    stop = ck.scenario.stop
    step = sum(ns for (kind, _, _), ns in zip(plan.ops, plan.op_ns, strict=True) if kind == 1)
    io = float(plan.op_ns.sum()) - step
    n_io = sum(1 for kind, _, _ in plan.ops if kind != 1) * ck.n_steps
    m.close()
    return {"dostep_s": step * 1e-9 / stop, "getset_s": io * 1e-9 / stop,
            "ns_per_getset": io / n_io}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fmu_dirs", nargs="+")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args(argv)
    runs: dict[str, list[dict]] = {d: [] for d in a.fmu_dirs}
    for _ in range(a.rounds):
        for d in a.fmu_dirs:
            runs[d].append(one_run(d))
    for d, rs in runs.items():
        med = {k: statistics.median(r[k] for r in rs) for k in rs[0]}
        print(f"{d}: doStep {med['dostep_s']:.4f} s, get/set {med['getset_s']:.4f} s per "
              f"simulated second; {med['ns_per_getset']:.1f} ns per get/set call "
              f"(medians of {len(rs)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
