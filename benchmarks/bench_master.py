"""Master overhead per FMU per step, with trivial pythonfmu FMUs (not a test).

Three trivial FMUs in a loop (a.y -> b.u -> ... -> a.u), each with W Real inputs/outputs
(do_step copies u to y). Measured in one process, alternating repeats, median of each:

  master  cosim's Gauss-Seidel loop (Master.loop), recording every step
  raw     the same fmi2 calls (SetReal, DoStep, GetReal per FMU) made by a hand-unrolled loop
          over ctypes function pointers with preallocated arrays: the FMI cost floor
  fmpy    FMPy's high-level calls (fmu.setReal / doStep / getReal) in a plain loop

master overhead = (master - raw) / (FMUs * steps): wall time the master spends outside the
FMUs' FMI functions.

    python benchmarks/bench_master.py [--steps 4000] [--repeats 21] [--width 1 12]
"""

from __future__ import annotations

import argparse
import ctypes
import statistics
import sys
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SOURCE = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class Trivial{W}(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for i in range({W}):
            setattr(self, f"u{{i}}", 0.0)
            setattr(self, f"y{{i}}", 0.0)
            self.register_variable(Real(f"u{{i}}", causality=Fmi2Causality.input))
            self.register_variable(Real(f"y{{i}}", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        for i in range({W}):
            setattr(self, f"y{{i}}", getattr(self, f"u{{i}}") + 1.0)
        return True
'''


def build_fmu(width: int, dest: Path) -> Path:
    from pythonfmu.builder import FmuBuilder

    src = dest / f"Trivial{width}.py"
    src.write_text(textwrap.dedent(SOURCE.format(W=width)))
    return Path(FmuBuilder.build_FMU(src, dest=dest))


def scenario(fmu: Path, n_fmus: int, width: int, n_steps: int, h: float) -> dict:
    names = [f"f{i}" for i in range(n_fmus)]
    conns = []
    for i, n in enumerate(names):
        nxt = names[(i + 1) % n_fmus]
        conns.append({"from": f"{n}.y*", "to": f"{nxt}.u*"})
    return {
        "format": "1.0",
        "fmus": {n: {"path": str(fmu)} for n in names},
        "connections": conns,
        "experiment": {"start": 0.0, "stop": n_steps * h, "step": h},
        "outputs": {"variables": [f"{n}.y*" for n in names], "decimation": 1},
    }


def make_master(doc):
    from cosim import check
    from cosim.stepping import Master

    m = Master(check(doc))
    m.initialize()
    return m


def raw_setup(doc):
    """Separate instances + preallocated ctypes arrays for the raw and fmpy loops."""
    m = make_master(doc)  # reuse the master's instantiation/initialization only
    fmus = []
    for name in m.ck.order:
        inst = m.instances[name]
        info = inst.info
        ins = [v.vr for v in info.by_causality("input")]
        outs = [v.vr for v in info.by_causality("output")]
        n = len(ins)
        fmus.append(dict(
            slave=inst.slave, c=inst.component,
            set=inst.raw("fmi2SetReal"), step=inst.raw("fmi2DoStep"), get=inst.raw("fmi2GetReal"),
            vin=(ctypes.c_uint * n)(*ins), vout=(ctypes.c_uint * n)(*outs), n=n,
            bin=(ctypes.c_double * n)(), bout=(ctypes.c_double * n)(), ins=ins, outs=outs))
    return m, fmus


def raw_loop(fmus, k0, k1, h):
    """Hand-unrolled for three FMUs; inputs read the previous FMU's output buffer directly."""
    a, b, c = fmus
    sa, da, ga, ca, via, voa, na, ba = (a["set"], a["step"], a["get"], a["c"], a["vin"],
                                        a["vout"], a["n"], a["bout"])
    sb, db, gb, cb, vib, vob, nb, bb = (b["set"], b["step"], b["get"], b["c"], b["vin"],
                                        b["vout"], b["n"], b["bout"])
    sc, dc, gc, cc, vic, voc, nc, bc = (c["set"], c["step"], c["get"], c["c"], c["vin"],
                                        c["vout"], c["n"], c["bout"])
    for k in range(k0, k1):
        t = k * h
        sa(ca, via, na, bc)
        da(ca, t, h, 1)
        ga(ca, voa, na, ba)
        sb(cb, vib, nb, ba)
        db(cb, t, h, 1)
        gb(cb, vob, nb, bb)
        sc(cc, vic, nc, bb)
        dc(cc, t, h, 1)
        gc(cc, voc, nc, bc)


def fmpy_loop(fmus, k0, k1, h):
    a, b, c = fmus
    ya = [0.0] * a["n"]
    yb = [0.0] * b["n"]
    yc = [0.0] * c["n"]
    for k in range(k0, k1):
        t = k * h
        a["slave"].setReal(a["ins"], yc)
        a["slave"].doStep(t, h)
        ya = a["slave"].getReal(a["outs"])
        b["slave"].setReal(b["ins"], ya)
        b["slave"].doStep(t, h)
        yb = b["slave"].getReal(b["outs"])
        c["slave"].setReal(c["ins"], yb)
        c["slave"].doStep(t, h)
        yc = c["slave"].getReal(c["outs"])


NOOP_C = """
#include <stddef.h>
int noop_io(void *c, const unsigned *vr, size_t n, void *v) { return 0; }
int noop_step(void *c, double t, double h, int flag) { return 0; }
"""


def build_noop(dest: Path):
    """A shared library with no-op functions of the fmi2Set/Get/DoStep signatures (or None)."""
    import shutil
    import subprocess

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        return None
    src, lib = dest / "noop.c", dest / "libnoop.so"
    src.write_text(NOOP_C)
    if subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", str(lib), str(src)]).returncode:
        return None
    return ctypes.CDLL(str(lib))


def nullify(master, fmus, noop):
    """Swap every fmi2 call of the master's plan and of the raw loop for a no-op C function
    with the same ctypes signature: what remains is the loops' own cost."""
    def io(fn):
        f = ctypes.CFUNCTYPE(ctypes.c_int, *fn.argtypes)(("noop_io", noop))
        return f

    from dataclasses import replace

    step_t = None
    plan = master.plan
    for name, inst in master.instances.items():
        ds = inst.raw("fmi2DoStep")
        step_t = ctypes.CFUNCTYPE(ctypes.c_int, *ds.argtypes)(("noop_step", noop))
        inst.slave._functions = dict(inst.slave._functions, fmi2DoStep=step_t)
        plan.steps[name] = replace(plan.steps[name], fn=step_t)
        plan.sets[name] = [replace(tr, fn=io(tr.fn)) for tr in plan.sets[name]]
        plan.gets[name] = [replace(tr, fn=io(tr.fn)) for tr in plan.gets[name]]
    master._loop_fn = None  # rebuild the loop with the no-ops
    for f in fmus:
        f["set"], f["get"], f["step"] = io(f["set"]), io(f["get"]), step_t


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4000, help="steps per repeat")
    ap.add_argument("--repeats", type=int, default=21)
    ap.add_argument("--width", type=int, nargs="*", default=[1, 12],
                    help="Real ports per FMU (one run per width)")
    args = ap.parse_args(argv)
    n_fmus, h, K, R = 3, 1e-5, args.steps, args.repeats
    tmp = Path(tempfile.mkdtemp(prefix="bench-master-"))
    noop = build_noop(tmp)
    print(f"{n_fmus} trivial pythonfmu FMUs in a loop, {K} steps x {R} repeats, "
          f"median; per FMU-step = per FMU per step (set + doStep + get)")
    for width in args.width:
        fmu = build_fmu(width, tmp)
        total = K * (R + 1) + 5 * K * R
        doc = scenario(fmu, n_fmus, width, total, h)
        master = make_master(doc)
        _, fmus = raw_setup(doc)
        ms, rs, fs = [], [], []
        k = 0
        # warm-up
        master.loop(0, K // 10)
        raw_loop(fmus, 0, K // 10, h)
        fmpy_loop(fmus, 0, K // 10, h)
        for _r in range(R):
            t0 = time.perf_counter()
            master.loop(k, k + K)
            t1 = time.perf_counter()
            raw_loop(fmus, k, k + K, h)
            t2 = time.perf_counter()
            fmpy_loop(fmus, k, k + K, h)
            t3 = time.perf_counter()
            k += K
            ms.append((t1 - t0) / (K * n_fmus) * 1e6)
            rs.append((t2 - t1) / (K * n_fmus) * 1e6)
            fs.append((t3 - t2) / (K * n_fmus) * 1e6)
        m, r, f = statistics.median(ms), statistics.median(rs), statistics.median(fs)
        over = statistics.median([a - b for a, b in zip(ms, rs, strict=True)])
        print(f"\nwidth {width} Real port(s) per FMU:")
        print(f"  raw ctypes (FMI cost floor) {r:8.2f} us per FMU-step")
        print(f"  cosim master loop           {m:8.2f} us per FMU-step   ({m / r:.2f} x raw)")
        print(f"  fmpy high-level calls       {f:8.2f} us per FMU-step   ({f / r:.2f} x raw, "
              f"{f / m:.2f} x master)")
        q = statistics.quantiles([a - b for a, b in zip(ms, rs, strict=True)], n=4)
        print(f"  master overhead             {over:8.2f} us per FMU-step   "
              f"(median of paired repeats; quartiles {q[0]:.2f} .. {q[2]:.2f})")
        if noop is None:
            continue
        # the same loops with every fmi2 function a C no-op: the master's own cost, precisely
        nullify(master, fmus, noop)
        nm, nr = [], []
        KN = K * 5
        for _r in range(R):
            t0 = time.perf_counter()
            master.loop(k, k + KN)
            t1 = time.perf_counter()
            raw_loop(fmus, k, k + KN, h)
            t2 = time.perf_counter()
            k += KN
            nm.append((t1 - t0) / (KN * n_fmus) * 1e6)
            nr.append((t2 - t1) / (KN * n_fmus) * 1e6)
        dm, dr = statistics.median(nm), statistics.median(nr)
        print(f"  with no-op C functions in place of the FMI calls ({KN} steps x {R}):")
        print(f"    raw loop {dr:6.2f} us, master loop {dm:6.2f} us per FMU-step -> master "
              f"overhead {statistics.median([a - b for a, b in zip(nm, nr, strict=True)]):.2f}"
              f" us per FMU-step")
    return 0


if __name__ == "__main__":
    rc = main()
    from cosim.fmu import hard_exit, needs_hard_exit

    if needs_hard_exit():  # PythonFMU's exit-time destructor can abort the process
        hard_exit(rc)
    sys.exit(rc)
