"""The time inside the native FMUs' FMI calls on the paper scenario, split into doStep and
the get/set calls: what the glue (models/native/glue) costs per call.

    .venv/bin/python benchmarks/bench_glue_calls.py fmus/native [other/fmu/dir ...] --rounds 3

Each round runs every given FMU folder once, alternating, through native_host.NativePlan
(cosim's own call plan from a C loop that clocks every call); printed per folder: the
medians over the rounds of the seconds inside doStep and inside the get/set calls per
simulated second, and the get/set calls' mean ns per call (the clock's own cost included;
printed first: what the same pair of clock readings around an empty call measures), and
the get/set calls' cost without those clocks: each of the plan's get/set calls repeated
REPEAT times in a C loop timed as a whole, after the run.
"""

from __future__ import annotations

import argparse
import ctypes
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE))

from native_host import NativePlan  # noqa: E402

from cosim.api import check  # noqa: E402
from cosim.stepping import Master  # noqa: E402

PAPER = ROOT / "scenarios" / "paper_takeoff_hover_landing.json"


CLOCK_FLOOR = r"""
#include <time.h>
static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}
static int nothing(void *c) { return c != 0; }
int (*volatile call)(void *) = nothing;
typedef int (*io_fn)(void *, const unsigned *, size_t, void *);
double repeat_ns(void *fn, void *comp, const unsigned *vr, size_t n, void *buf, long m) {
    double a = now_ns();
    for (long k = 0; k < m; k++) ((io_fn)fn)(comp, vr, n, buf);
    return (now_ns() - a) / m;
}
double floor_ns(long n) {
    double sum = 0.0;
    for (long k = 0; k < n; k++) {
        double a = now_ns();
        call(0);
        sum += now_ns() - a;
    }
    return sum / n;
}
"""


REPEAT = 20000
_LIB = None


def lib():
    global _LIB
    if _LIB is not None:
        return _LIB
    d = Path(tempfile.mkdtemp(prefix="glue-calls-"))
    (d / "floor.c").write_text(CLOCK_FLOOR)
    subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-o", str(d / "floor.so"),
                    str(d / "floor.c")], check=True)
    _LIB = ctypes.CDLL(str(d / "floor.so"))
    _LIB.floor_ns.restype = _LIB.repeat_ns.restype = ctypes.c_double
    _LIB.floor_ns.argtypes = [ctypes.c_long]
    _LIB.repeat_ns.argtypes = [ctypes.c_void_p] * 3 + [ctypes.c_size_t, ctypes.c_void_p,
                                                       ctypes.c_long]
    return _LIB


def clock_floor_ns(n: int = 2_000_000) -> float:
    """ns that native_host's clocks measure around a call that does nothing"""
    return lib().floor_ns(n)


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
    bare = sum(lib().repeat_ns(o.fn, o.comp, o.vr, o.n, o.buf, REPEAT)
               for o, (kind, _, _) in zip(plan.c_ops, plan.ops, strict=True) if kind != 1)
    m.close()
    return {"dostep_s": step * 1e-9 / stop, "getset_s": io * 1e-9 / stop,
            "ns_per_getset": io / n_io, "bare_getset_s": bare * ck.n_steps * 1e-9 / stop,
            "bare_ns": bare * ck.n_steps / n_io}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fmu_dirs", nargs="+")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args(argv)
    runs: dict[str, list[dict]] = {d: [] for d in a.fmu_dirs}
    floors = []
    for _ in range(a.rounds):
        floors.append(clock_floor_ns())
        for d in a.fmu_dirs:
            runs[d].append(one_run(d))
    print(f"clocks around an empty call: {statistics.median(floors):.1f} ns (median of "
          f"{len(floors)})")
    for d, rs in runs.items():
        med = {k: statistics.median(r[k] for r in rs) for k in rs[0]}
        print(f"{d}: doStep {med['dostep_s']:.4f} s, get/set {med['getset_s']:.4f} s per "
              f"simulated second; {med['ns_per_getset']:.1f} ns per get/set call "
              f"(medians of {len(rs)}); without the clocks: get/set {med['bare_getset_s']:.4f} s "
              f"per simulated second, {med['bare_ns']:.1f} ns per call (fastest round "
              f"{min(r['bare_ns'] for r in rs):.1f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
