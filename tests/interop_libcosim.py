"""Helpers of the libcosim interoperability tests (and benchmarks): OSP's libcosim (PyPI
libcosimpy) as a third independent master, run in a process of its own.

libcosim reads our SSP (cosim export-ssp) with `from_ssp_file(path, step_size)`, where the
step is an integer number of nanoseconds (libcosimpy's float argument is truncated to an int:
1e-5 would become 0; without a step it segfaults). It steps Jacobi. Events go through its
override manipulator, set before the step that starts at the event's grid point. Its time is
integer nanoseconds and the step it passes to fmi2DoStep a difference of doubles, so it
matches cosim's Jacobi to ~1e-17 m on z, not bit for bit.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

RUNNER = r'''
import json, sys, time
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver

ssp, h_ns, n, events, out = sys.argv[1:6]
h_ns, n, record = int(h_ns), int(n), sys.argv[6:]
log_output_level(CosimLogLevel.WARNING)
ex = CosimExecution.from_ssp_file(ssp, step_size=h_ns)
index = {i.name.decode(): i.index for i in ex.slave_infos()}
refs = {}
for inst, i in index.items():
    for v in ex.slave_variables(i):
        refs[(inst, v.name.decode())] = v.reference
obs = CosimObserver.create_last_value()
ex.add_observer(obs)
man = CosimManipulator.create_override()
ex.add_manipulator(man)
setters = {bool: man.slave_boolean_values, int: man.slave_integer_values,
           float: man.slave_real_values}
by_step = {}
for step, qname, value in json.loads(events):
    by_step.setdefault(step, []).append((qname, value))

def apply(k):
    for qname, value in by_step.get(k, ()):
        inst, var = qname.split(".", 1)
        setters[type(value)](index[inst], [refs[(inst, var)]], [value])

def sample():
    return [obs.last_real_values(index[q.split(".", 1)[0]],
                                 [refs[tuple(q.split(".", 1))]])[0] for q in record]

apply(0)
rows = [sample()]
t0 = time.perf_counter()
for k in range(n):
    if k > 0:
        apply(k)
    ex.step(1)
    if record:
        rows.append(sample())
wall = time.perf_counter() - t0
json.dump({"rows": rows, "wall_step_s": wall}, open(out, "w"))
'''


def run_libcosim(ssp, h: float, n: int, events=(), record=(), tmp=None) -> dict:
    """n steps of h (a whole number of nanoseconds) of an SSP in libcosim, in a fresh
    process; events: [(step, "inst.var", value)]; returns {"rows": [[values of record] per
    grid point 0..n], "wall_step_s": ...}."""
    h_ns = round(h * 1e9)
    if abs(h_ns * 1e-9 - h) > 1e-15 * max(h, 1.0):
        raise ValueError(f"libcosim steps in whole nanoseconds; {h} s is not one")
    out = Path(tmp) / "libcosim.json"
    cmd = [sys.executable, "-c", RUNNER, str(ssp), str(h_ns), str(n),
           json.dumps([list(e) for e in events]), str(out), *record]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    if p.returncode != 0:
        raise RuntimeError(f"libcosim run failed ({p.returncode}):\n{p.stderr[-3000:]}")
    return json.loads(out.read_text())
