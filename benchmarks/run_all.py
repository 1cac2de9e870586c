"""All speed figures in one run: paired, alternated measurements (A B A B ...), each
comparison reported as the median of its pairwise ratios with min and max.

    .venv/bin/python benchmarks/run_all.py [--pairs 5] [--stop T] [--trivial-steps N]
                                           [--overhead-steps N]
                                           [--only paper|trivial|native|overhead|recording|
                                                   sweep|dostep]
                                           [--skip ...] [--dostep-before REV]
                                           [--json benchmarks/results.json] [--readme README.md]

Both flavours of the FMUs are built into temporary folders first (the pythonfmu flavour by
models.build.build_all in a fresh interpreter, the native C flavour by
models.build_native.build_all); fmus/ is not used.

1. the paper scenario (scenarios/paper_takeoff_hover_landing.json, 3 FMUs): `cosim run`
   (whole process, writing the CSV of the recorded variables; plots off) against ecos's CLI
   running the SSP that `cosim export-ssp` makes of the same scenario (same FMUs, step, stop
   time, events, and the same recorded variables through an ecos CSV config), and against
   ecos's Python API (same SSP, same CSV); in process, cosim's loop (its C loop, and its
   Python loop) against the time spent inside the FMUs' own functions (the same call plan run
   from a C loop that clocks every call, native_host.py);
2. three trivial pythonfmu FMUs (benchmarks/bench_master.py, with the project's native front
   so that non-Python hosts can load them), per FMU-step: cosim's master loop (C loop and
   Python loop), the same calls from a raw Python ctypes loop, from a bare C loop
   (native_host.py, timed=False), ecos's Python API, ecos's CLI;
3. per FMU, the median time of one fmi2DoStep within the paper scenario (C loop, realistic
   inputs: the scenario's own);
4. the floor: the same physics as one monolithic loop (maglev.closed_loop.simulate), no FMI;
5. the native flavour (Python-free C FMUs, same interface): per FMU the median fmi2DoStep
   (as in 3, next to the pythonfmu flavour's, measured in the same round), and the paper
   scenario through `cosim run --fmu-dir <native>` (whole process, CSV, plots off) against
   `cosim run` on the pythonfmu set and, side by side on the native SSP (`cosim export-ssp
   --fmu-dir <native>`), against ecos's CLI, ecos's Python API and OSP's libcosim
   (libcosimpy, in a process of its own; it steps Jacobi), whole process and stepping only;
   cosim's own figures: timings.stepping_s of summary.json per simulated second, the whole
   `cosim run` process (CSV, --no-plots), and plots' own time (timings.plots_s of a run
   with plots);
6. the master's own cost per FMU-step: bench_master.nullify() swaps every FMI function of
   the plan for a no-op C function; cosim's Master.loop with its C loop and with its Python
   loop against a bare C loop over the same (nullified) plan (native_host.py, timed=False).

7. recording (native flavour, `cosim run --no-plots`, alternating in each round): the paper
   scenario recording its variables every step, with `outputs.decimation = 1000` (101 rows),
   and with no recording to speak of (decimation = the number of steps: the first and last
   rows only); summary.json's timings (stepping_s, loop_s, recording_s: the CSV writer
   thread's time beside the loop, recording_wait_s: the loop waiting for it), and in process
   the time inside the FMUs' functions (native_host.py, the same plan) that the loop is
   compared with.

8. sweeps (benchmarks/bench_sweep_isolation.py): `cosim sweep`'s run_sweep with long-lived
   workers (--isolation worker) against a process per case (--isolation process), the two
   alternating in each round, 2 local workers: the paper scenario with the native FMUs over 8
   and 40 seeds (cases per second), and with the pythonfmu FMUs to 0.02 s over 4 seeds.

9. the plant doStep per plant option (benchmarks/bench_dostep_options.py: default, Halbach
   order 16 and 32, rotations free, nested turns, thermal, current loop, everything at once):
   the median plant doStep of the paper scenario's first steps, native and pythonfmu, and
   with --dostep-before REV the native FMUs of that commit, alternating in each round.

`--only native` measures item 5 alone (with the pythonfmu runs it is compared with).
`--only` with some parts keeps the other parts' figures of the --json file and fills in the
measured ones (each part's own date and machine kept with it).

Every round runs each command once, in a fixed order; ratios are taken within a round.
Prints one table, writes the JSON (all samples) and, with --readme, the block between
<!-- figures:begin --> and <!-- figures:end --> of that file.
"""

from __future__ import annotations

import argparse
import datetime
import io
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(HERE))

import bench_master  # noqa: E402
import numpy as np  # noqa: E402
from interop_ecos import build_fmus, ecos_binary, ecos_env  # noqa: E402
from native_host import NativePlan  # noqa: E402

from cosim.api import check  # noqa: E402
from cosim.ssp.export import PARAMETER_SET, export_ssp  # noqa: E402
from cosim.stepping import Master  # noqa: E402

PAPER = ROOT / "scenarios" / "paper_takeoff_hover_landing.json"
# item 5: median fmi2DoStep of the native flavour, per FMU [us]
NATIVE_TARGETS_US = {"plant": 2.0, "estimator": 0.3, "controller": 0.3}
STEPPING_PER_SIM_S = 0.1      # item 5: cosim run's stepping_s per simulated second, native
NATIVE_PROCESS_S = 1.5        # item 5: the whole `cosim run` process (CSV, no plots), native
INSIDE_RATIO = 1.02           # item 1: cosim (C loop) / time inside the FMUs' functions
OVERHEAD_C_US = 0.05          # item 6: C loop minus the bare C loop, per FMU-step
RECORD_PER_SIM_S = 0.1        # item 7: stepping_s per simulated second, every step recorded
RECORD_INSIDE_RATIO = 1.5     # item 7: loop_s / time inside the FMUs' functions
RECORD_DECIMATED_RATIO = 1.3  # item 7: stepping_s every step / stepping_s decimation 1000
BEGIN, END = "<!-- figures:begin -->", "<!-- figures:end -->"
PARTS = ["paper", "trivial", "native", "overhead", "recording", "sweep", "dostep"]
SWEEP_RATIO_NATIVE = 5.0      # item 8: worker / process cases per second, native paper sweep
SWEEP_NATIVE_SEEDS = (8, 40)  # item 8: the native sweeps' sizes (2 workers)

# ecos's Python API in a fresh process: the SSP, its events, a CSV of the given variables
ECOS_PY = r'''
import ctypes, json, sys, time
from ecospy import EcosLib, EcosSimulation
from ecospy.lib import dll

ssp, h, n, events, parameter_set, out, csv = sys.argv[1:8]
record = sys.argv[8:]
h, n = float(h), int(n)
EcosLib.set_log_level("warn")
sim = EcosSimulation(h, ssp_path=ssp)
if events:
    load = dll.ecos_scenario_load
    load.argtypes, load.restype = [ctypes.c_char_p], ctypes.c_void_p
    sim._add_listener(sim.sim, b"scenario", load(events.encode()))
if csv:
    sim.add_csv_writer(csv, identifiers=record)
t0 = time.perf_counter()
if not sim.init(0.0, parameter_set):
    raise SystemExit("ecos init failed: " + EcosLib.get_last_error())
t1 = time.perf_counter()
sim.step(n)
t2 = time.perf_counter()
sim.terminate()
sim.free()
t3 = time.perf_counter()
json.dump({"init_s": t1 - t0, "loop_s": t2 - t1, "total_s": t3 - t0}, open(out, "w"))
'''

# OSP's libcosim (libcosimpy) in a fresh process, as tests/interop_libcosim.py runs it (step in
# integer ns, events through the override manipulator before the step at their grid point),
# but stepping whole segments between events (ex.step(n)) rather than one ex.step(1) per step
# from Python, and recording through libcosim's own file observer (a LogConfig.xml of the
# scenario's recorded variables, every step): its loop runs in C++ as cosim's runs in C.
LIBCOSIM_PY = r'''
import json, sys, time
from ctypes import POINTER, c_char_p
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy._internal import libcosimc, wrap_function

ssp, h_ns, n, events, out, logdir, cfg = sys.argv[1:8]
h_ns, n = int(h_ns), int(n)
log_output_level(CosimLogLevel.WARNING)
obs = None
t0 = time.perf_counter()
ex = CosimExecution.from_ssp_file(ssp, step_size=h_ns)
index = {i.name.decode(): i.index for i in ex.slave_infos()}
refs = {(inst, v.name.decode()): v.reference
        for inst, i in index.items() for v in ex.slave_variables(i)}
if logdir:   # libcosimpy 0.0.6 does not wrap the config variant of the file observer
    create = wrap_function(lib=libcosimc(), funcname="cosim_file_observer_create_from_cfg",
                           argtypes=[c_char_p, c_char_p], restype=POINTER(CosimObserver))
    obs = CosimObserver(CosimObserver._CosimObserver__create_key,
                        create(logdir.encode(), cfg.encode()))
    ex.add_observer(obs)
man = CosimManipulator.create_override()
ex.add_manipulator(man)
setters = {bool: man.slave_boolean_values, int: man.slave_integer_values,
           float: man.slave_real_values}
by_step = {}
for step, qname, value in json.loads(events):
    by_step.setdefault(step, []).append(qname.split(".", 1) + [value])

def apply(k):
    for inst, var, value in by_step.get(k, ()):
        setters[type(value)](index[inst], [refs[(inst, var)]], [value])

apply(0)
t1 = time.perf_counter()
k = 0
for cut in sorted({s for s in by_step if 0 < s < n} | {n}):
    if not ex.step(cut - k):
        raise SystemExit("libcosim: step failed")
    k = cut
    apply(k)
t2 = time.perf_counter()
del ex, obs, man
t3 = time.perf_counter()
json.dump({"init_s": t1 - t0, "loop_s": t2 - t1, "total_s": t3 - t0}, open(out, "w"))
'''


# -- small helpers ----------------------------------------------------------------------------

def machine() -> dict:
    import numpy

    return {"platform": platform.platform(), "machine": platform.machine(),
            "cpus": os.cpu_count(), "load_avg_start": list(os.getloadavg()),
            "python": platform.python_version(), "numpy": numpy.__version__}


def stats(xs):
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs)}


def ratios(a, b):
    return [x / y for x, y in zip(a, b, strict=True)]


def csv_config(ck) -> str:
    """An ecos CSV config recording exactly the scenario's recorded variables."""
    by: dict[str, list[str]] = {}
    for inst, v in ck.record:
        by.setdefault(inst, []).append(v.name)
    comps = "".join(f'<ecos:component name="{i}">' +
                    "".join(f'<ecos:variable name="{n}"/>' for n in names) +
                    "</ecos:component>" for i, names in by.items())
    return ('<ecos:CsvConfig xmlns:ecos="http://github.com/Ecos-platform/libecos/resources/'
            f'schema/CsvConfig" decimationFactor="{ck.scenario.decimation}">'
            f"<ecos:components>{comps}</ecos:components></ecos:CsvConfig>\n")


CRASHES: list[dict] = []   # other masters' runs killed by a signal, then run again


def run_timed(cmd, label: str, retries: int = 2, **kw):
    """subprocess.run(cmd) timed; a run killed by a signal (ecos's Python API segfaults about
    once in ten runs of the trivial pythonfmu FMUs) is logged in CRASHES and run again, up
    to `retries` times. Returns (completed process, wall seconds of the run that counted)."""
    for attempt in range(retries + 1):
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True, **kw)
        wall = time.perf_counter() - t0
        if p.returncode >= 0 or attempt == retries:
            return p, wall
        CRASHES.append({"run": label, "returncode": p.returncode, "after_s": wall})
        print(f"  {label}: killed by signal {-p.returncode}; running it again",
              file=sys.stderr, flush=True)
    raise AssertionError("unreachable")


class EcosRunner:
    """ecos's CLI and Python API on the SSP of a checked scenario."""

    def __init__(self, ck, tmp: Path, record: bool):
        self.ck, self.tmp, self.record = ck, tmp, record
        tmp.mkdir(parents=True, exist_ok=True)
        self.files = export_ssp(ck, tmp / "system.ssp")
        self.ids = [f"{i}::{v.name}" for i, v in ck.record]
        if record:
            (tmp / "csv.xml").write_text(csv_config(ck))

    def cli(self) -> dict:
        ck = self.ck
        cmd = [str(ecos_binary()), "simulate", "--path", self.files["ssp"], "--stepSize",
               repr(ck.scenario.step), "--stopTime", repr(ck.scenario.stop),
               "--parameterSet", PARAMETER_SET, "-l", "info"]
        cmd += ["--csvConfig", str(self.tmp / "csv.xml")] if self.record else ["--noCsv"]
        if "events" in self.files:
            cmd += ["--scenarioConfig", self.files["events"]]
        p, wall = run_timed(cmd, "ecos CLI", cwd=self.tmp, env=ecos_env())
        if p.returncode != 0:
            raise RuntimeError(f"ecos CLI failed ({p.returncode}): {p.stderr[-2000:]}")
        m = re.findall(r"simulated ([\d.e+-]+)s in ([\d.e+-]+)s", p.stdout + p.stderr)
        return {"process_s": wall, "loop_s": float(m[-1][1]) if m else float("nan")}

    def python(self) -> dict:
        out = self.tmp / "ecos_py.json"
        csv = str(self.tmp / "ecos_py.csv") if self.record else ""
        cmd = [sys.executable, "-c", ECOS_PY, self.files["ssp"], repr(self.ck.scenario.step),
               str(self.ck.n_steps), self.files.get("events", ""), PARAMETER_SET, str(out),
               csv, *self.ids]
        p, wall = run_timed(cmd, "ecos Python API", env=ecos_env(), cwd=self.tmp)
        if p.returncode != 0:
            raise RuntimeError(f"ecos Python API failed ({p.returncode}): {p.stderr[-2000:]}")
        r = json.loads(out.read_text())
        r["process_s"] = wall
        return r


class LibcosimRunner:
    """OSP's libcosim on an SSP exported by cosim (LIBCOSIM_PY, a process of its own),
    recording the scenario's recorded variables every step with its file observer."""

    def __init__(self, ck, ssp: str, tmp: Path):
        self.ck, self.ssp, self.tmp = ck, ssp, tmp
        tmp.mkdir(parents=True, exist_ok=True)
        self.h_ns = round(ck.scenario.step * 1e9)
        if abs(self.h_ns * 1e-9 - ck.scenario.step) > 1e-15:
            raise ValueError(f"libcosim steps in whole nanoseconds; {ck.scenario.step} s "
                             "is not one")
        self.events = json.dumps([[e.step, f"{e.instance}.{e.var.name}", e.value]
                                  for e in ck.events])
        by: dict[str, list[str]] = {}
        for inst, v in ck.record:
            by.setdefault(inst, []).append(v.name)
        dec = ck.scenario.decimation
        (tmp / "LogConfig.xml").write_text(
            "<simulators>" + "".join(
                f'<simulator name="{i}" decimationFactor="{dec}">'
                + "".join(f'<variable name="{n}"/>' for n in names) + "</simulator>"
                for i, names in by.items()) + "</simulators>\n")
        self.runs = 0

    def run(self) -> dict:
        import shutil

        out, logdir = self.tmp / "libcosim.json", self.tmp / f"log{self.runs}"
        self.runs += 1
        cmd = [sys.executable, "-c", LIBCOSIM_PY, self.ssp, str(self.h_ns),
               str(self.ck.n_steps), self.events, str(out), str(logdir),
               str(self.tmp / "LogConfig.xml")]
        p, wall = run_timed(cmd, "libcosim", cwd=self.tmp)
        if p.returncode != 0:
            raise RuntimeError(f"libcosim failed ({p.returncode}): {p.stderr[-2000:]}")
        r = json.loads(out.read_text())
        r["process_s"] = wall
        plant = sorted(logdir.glob("plant_*.csv"))
        r["final_z"] = last_value(plant[0], "z") if plant else float("nan")
        with open(plant[0] if plant else os.devnull) as f:
            r["rows"] = max(sum(1 for _ in f) - 1, 0)
        shutil.rmtree(logdir, ignore_errors=True)
        return r


def cosim_cli(scenario: Path, stop, outdir: Path, fmu_dir=None, plots=False) -> dict:
    cmd = [sys.executable, "-m", "cosim.cli", "run", str(scenario), "-o", str(outdir), "-q"]
    if not plots:
        cmd.append("--no-plots")
    if stop is not None:
        cmd += ["--stop-time", repr(stop)]
    if fmu_dir is not None:
        cmd += ["--fmu-dir", str(fmu_dir)]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"cosim run failed ({p.returncode}): {p.stderr[-2000:]}")
    s = json.loads((outdir / "summary.json").read_text())
    tm = s["timings"]
    return {"process_s": wall, "run_s": tm["stepping_s"], "csv_s": tm.get("csv_s"),
            "plots_s": tm.get("plots_s"), "timings": tm, "loop": s["master"]["loop"],
            "steps": s["steps_done"], "csv": str(outdir / s["files"]["results"]),
            "generation_tools": sorted({f["generation_tool"] for f in s["fmus"].values()})}


def last_value(csv, column: str) -> float:
    """The last row's value of one column of a CSV written by cosim run."""
    with open(csv, "rb") as f:
        head = f.readline().decode().strip().split(",")
        f.seek(0, os.SEEK_END)
        f.seek(max(0, f.tell() - 8192))
        last = f.read().decode().strip().splitlines()[-1].split(",")
    return float(last[head.index(column)])


def build_flavours(dest: Path, log) -> dict[str, Path]:
    """Both flavours of the FMUs, built from the sources into dest/python and dest/native."""
    from models.build_native import build_all as build_native

    log("building the pythonfmu FMUs (fresh interpreter)")
    py = build_fmus(dest / "python")
    log("building the native FMUs")
    build_native(dest / "native", force=True, log=lambda *a: None)
    return {"python": py, "native": dest / "native"}


def cosim_loop(ck, loop: str = "c") -> tuple[float, Master]:
    """Instantiate and initialize (untimed), then time Master.loop over the whole run."""
    m = Master(ck, loop=loop)
    m.initialize()
    t0 = time.perf_counter()
    m.loop(0, ck.n_steps)
    wall = time.perf_counter() - t0
    if m.loop_kind != loop:
        raise RuntimeError(f"asked for cosim's {loop} loop, it stepped with {m.loop_kind}")
    return wall, m


def native_loop(ck, timed: bool = True) -> tuple[float, NativePlan]:
    m = Master(ck)
    m.initialize()
    plan = NativePlan(m, timed=timed)
    wall = plan.run()
    return wall, plan


def floor_loop(ck) -> tuple[float, float]:
    """maglev.closed_loop.simulate with the scenario's settings: (wall s, final z)."""
    from maglev.closed_loop import paper_setup, simulate
    from maglev.params import PAPER as P
    from maglev.params import PAPER_SCENARIO

    land = [e.time for e in ck.events if e.instance == "controller" and e.value is False]
    t_land = land[0] if land else ck.scenario.stop + 1.0
    ctl, plant, meter = paper_setup(P, PAPER_SCENARIO, plant_seed=1, meter_seed=2)
    t0 = time.perf_counter()
    out = simulate(ctl, plant, meter, ck.scenario.stop, ck.scenario.step, t_land)
    return time.perf_counter() - t0, float(out["z"][-1])


def trivial_fmu(dest: Path) -> Path:
    """bench_master's trivial FMU (width 1) with the project's native front, so that the
    ecos CLI loads it as it loads the project's FMUs."""
    from models.build import HOST_FILE, PLATFORM, compile_loader, python_host_config

    (dest / "raw").mkdir(parents=True, exist_ok=True)
    raw = bench_master.build_fmu(1, dest / "raw")
    loader = compile_loader(dest / "loader.so")
    out = dest / raw.name
    name = raw.stem
    binary = f"binaries/{PLATFORM}/{name}.so"
    buf = io.BytesIO()
    with zipfile.ZipFile(raw) as zin, zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == binary and loader is not None:
                zout.writestr(f"binaries/{PLATFORM}/{name}.pythonfmu.so", data)
                data = loader.read_bytes()
            zout.writestr(item, data)
        if loader is not None:
            zout.writestr(HOST_FILE, python_host_config())
    out.write_bytes(buf.getvalue())
    return out


# -- the two parts ----------------------------------------------------------------------------

def paper_part(pairs: int, stop, tmp: Path, log, fmus: dict[str, Path],
               parts: set[str]) -> dict:
    """Items 1, 3, 4 ("paper" in parts) and 5 ("native" in parts), all in the same rounds:
    each round runs every command of both once, so the pythonfmu `cosim run` and the
    pythonfmu per-FMU doStep medians that item 5 compares with are the same samples."""
    full, nat = "paper" in parts, "native" in parts
    ck = check(PAPER, stop_time=stop, fmu_dir=fmus["python"])
    ck_n = check(PAPER, stop_time=stop, fmu_dir=fmus["native"]) if nat else None
    n = ck.n_steps
    ecos = EcosRunner(ck, tmp / "paper_ecos", record=True) if full else None
    ecos_n = EcosRunner(ck_n, tmp / "paper_ecos_native", record=True) if nat else None
    lc_n = (LibcosimRunner(ck_n, ecos_n.files["ssp"], tmp / "paper_libcosim_native")
            if nat else None)
    keys = ("cosim_run", "ecos_cli", "ecos_py", "cosim_loop", "cosim_loop_py", "native",
            "floor", "cosim_run_native", "ecos_cli_native", "ecos_py_native",
            "libcosim_native", "cosim_run_native_plots", "native_plan_native",
            "cosim_loop_native")
    S: dict[str, list] = {k: [] for k in keys}
    inside, per_fmu, medians, checks = [], [], [], []
    inside_n, per_fmu_n, medians_n = [], [], []
    for r in range(pairs):
        chk: dict = {}
        log(f"paper round {r + 1}/{pairs}: cosim run (pythonfmu)")
        S["cosim_run"].append(cosim_cli(PAPER, stop, tmp / f"paper_cosim_{r}",
                                        fmus["python"]))
        if nat:
            log("  cosim run (native)")
            S["cosim_run_native"].append(cosim_cli(PAPER, stop, tmp / f"paper_native_{r}",
                                                   fmus["native"]))
        if full:
            log("  ecos CLI")
            S["ecos_cli"].append(ecos.cli())
        if nat:
            log("  ecos CLI (native SSP)")
            S["ecos_cli_native"].append(ecos_n.cli())
        if full:
            log("  ecos Python API")
            S["ecos_py"].append(ecos.python())
        if nat:
            log("  ecos Python API (native SSP)")
            S["ecos_py_native"].append(ecos_n.python())
            log("  libcosim (native SSP)")
            S["libcosim_native"].append(lc_n.run())
            log("  cosim run (native, with plots)")
            S["cosim_run_native_plots"].append(cosim_cli(
                PAPER, stop, tmp / f"paper_native_plots_{r}", fmus["native"], plots=True))
        def host():
            log("  native C loop over the same plan (pythonfmu FMUs)")
            wall, plan = native_loop(ck)
            store = plan.m.store_np["Real"].copy()
            plan.m.close()
            S["native"].append(wall)
            inside.append(plan.inside_s())
            per_fmu.append(plan.per_fmu_inside_s())
            medians.append(plan.step_median_us())
            return store

        # cosim's C loop and the clocked C host on the pythonfmu FMUs: back to back, in
        # alternating order (odd rounds host first), so that drift does not favour either
        if full and r % 2 == 0:
            log("  cosim loop in process (C loop)")
            wall, m = cosim_loop(ck, "c")
            rec = m.recording()
            z_cosim = float(rec.values[-1, rec.columns.index("plant.z")])
            store_a = m.store_np["Real"].copy()
            m.close()
            S["cosim_loop"].append(wall)
            store_h = host()
        elif full:
            store_h = host()
            log("  cosim loop in process (C loop)")
            wall, m = cosim_loop(ck, "c")
            rec = m.recording()
            z_cosim = float(rec.values[-1, rec.columns.index("plant.z")])
            store_a = m.store_np["Real"].copy()
            m.close()
            S["cosim_loop"].append(wall)
        else:
            store_h = host()
        if full:
            chk["native_equals_cosim"] = bool(np.array_equal(store_a, store_h))
            log("  cosim loop in process (Python loop)")
            wall, m = cosim_loop(ck, "python")
            chk["python_loop_equals_c_loop"] = bool(np.array_equal(store_a,
                                                                   m.store_np["Real"]))
            m.close()
            S["cosim_loop_py"].append(wall)
        if nat:
            log("  cosim loop in process (C loop, native FMUs)")
            wall, m = cosim_loop(ck_n, "c")
            m.close()
            S["cosim_loop_native"].append(wall)
            log("  native C loop over the plan (native FMUs)")
            wall, plan = native_loop(ck_n)
            plan.m.close()
            S["native_plan_native"].append(wall)
            inside_n.append(plan.inside_s())
            per_fmu_n.append(plan.per_fmu_inside_s())
            medians_n.append(plan.step_median_us())
        if full:
            log("  floor (closed_loop.simulate)")
            wall, z_floor = floor_loop(ck)
            S["floor"].append(wall)
            chk["floor_z_equals_cosim"] = z_floor == z_cosim
        chk["cosim_run_loops"] = sorted({x["loop"] for k in ("cosim_run", "cosim_run_native",
                                                              "cosim_run_native_plots")
                                         for x in S[k][-1:]})
        if nat:
            a, b = S["cosim_run"][-1], S["cosim_run_native"][-1]
            lc = S["libcosim_native"][-1]
            chk["steps_done"] = [a["steps"], b["steps"]]
            chk["native_run_tools"] = b["generation_tools"]
            z_native = last_value(b["csv"], "plant.z")
            chk["final_z_native_minus_pythonfmu_m"] = z_native - last_value(a["csv"],
                                                                            "plant.z")
            chk["libcosim_rows"] = lc["rows"]
            chk["final_z_libcosim_minus_cosim_native_m"] = lc["final_z"] - z_native
        checks.append(chk)
    out = {"steps": n, "stop": ck.scenario.stop, "step": ck.scenario.step,
           "parts": sorted(parts & {"paper", "native"}), "samples": S,
           "inside_fmu_s": inside, "inside_per_fmu_s": per_fmu, "dostep_median_us": medians,
           "checks": checks, "recorded": [f"{i}.{v.name}" for i, v in ck.record]}
    if nat:
        out["native_flavour"] = {"inside_fmu_s": inside_n, "inside_per_fmu_s": per_fmu_n,
                                 "dostep_median_us": medians_n}
    return out


def trivial_part(pairs: int, steps: int, tmp: Path, log) -> dict:
    h = 1e-5
    fmu = trivial_fmu(tmp / "trivial")
    doc = bench_master.scenario(fmu, 3, 1, steps, h)
    ck = check(doc)
    ecos = EcosRunner(ck, tmp / "trivial_ecos", record=False)
    keys = ("cosim_loop", "cosim_loop_py", "raw_ctypes", "native", "ecos_py", "ecos_cli")
    S: dict[str, list] = {k: [] for k in keys}
    for r in range(pairs):
        log(f"trivial round {r + 1}/{pairs}")
        wall, m = cosim_loop(ck, "c")
        m.close()
        S["cosim_loop"].append(wall)
        wall, m = cosim_loop(ck, "python")
        m.close()
        S["cosim_loop_py"].append(wall)
        m, fmus = bench_master.raw_setup(doc)
        t0 = time.perf_counter()
        bench_master.raw_loop(fmus, 0, steps, h)
        S["raw_ctypes"].append(time.perf_counter() - t0)
        m.close()
        wall, plan = native_loop(ck, timed=False)
        plan.m.close()
        S["native"].append(wall)
        S["ecos_py"].append(ecos.python())
        S["ecos_cli"].append(ecos.cli())
    return {"steps": steps, "fmus": 3, "samples": S}


def overhead_part(pairs: int, steps: int, tmp: Path, log) -> dict:
    """Item 6: the master's own cost. Three trivial pythonfmu FMUs (instantiated and
    initialized for real), then every FMI function of the plan swapped for a no-op C function
    (bench_master.nullify): cosim's Master.loop with the C loop (`steps` steps) and with the
    Python loop (steps // 10) against a bare C loop over the C master's nullified plan
    (NativePlan(timed=False)), each once per round. Every run restarts at step 0 and
    records every step into the same (already touched) recording rows."""
    h = 1e-5
    dest = tmp / "overhead"
    dest.mkdir(parents=True, exist_ok=True)
    noop = bench_master.build_noop(dest)
    if noop is None:
        raise RuntimeError("no C compiler for the no-op functions")
    fmu = bench_master.build_fmu(1, dest)
    k_py = max(steps // 10, 1)

    def master(n, loop):
        m = Master(check(bench_master.scenario(fmu, 3, 1, n, h)), loop=loop)
        m.initialize()
        bench_master.nullify(m, [], noop)
        return m

    def timed(m, n):
        m._next_rec = 0                  # record from row 0 again (same rows every run)
        t0 = time.perf_counter()
        m.loop(0, n)
        return time.perf_counter() - t0

    m_c, m_py = master(steps, "c"), master(k_py, "python")
    bare = NativePlan(m_c, samples=False, timed=False)
    log("overhead: warm-up (no-op FMI functions)")
    timed(m_c, steps), timed(m_py, k_py), bare.run(0, steps)
    if (m_c.loop_kind, m_py.loop_kind) != ("c", "python"):
        raise RuntimeError(f"loops: {m_c.loop_kind}, {m_py.loop_kind}")
    S: dict[str, list] = {"bare_c": [], "cosim_c": [], "cosim_py": []}
    for r in range(pairs):
        log(f"overhead round {r + 1}/{pairs}")
        S["bare_c"].append(bare.run(0, steps))
        S["cosim_c"].append(timed(m_c, steps))
        S["cosim_py"].append(timed(m_py, k_py))
    ops = [type(op).__name__ for op in m_c.plan.ops()]
    m_c.close()
    m_py.close()
    return {"steps_c": steps, "steps_py": k_py, "fmus": 3, "samples": S,
            "ops_per_step": len(ops), "plan": ops}


RECORDINGS = {"every step": 1, "decimation 1000": 1000, "no recording": None}


def recording_part(pairs: int, stop, tmp: Path, log, native: Path) -> dict:
    """Item 7: `cosim run` of the paper scenario (native FMUs) recording every step, every
    1000th, and only the first and last rows, and the time inside the FMUs' functions, each
    once per round in that order."""
    doc = json.loads(PAPER.read_text())
    ck = check(PAPER, stop_time=stop, fmu_dir=native)
    files = {}
    for label, dec in RECORDINGS.items():
        d = json.loads(json.dumps(doc))
        d["outputs"]["decimation"] = dec or ck.n_steps
        d["outputs"]["plots"] = []
        files[label] = tmp / f"paper_recording_{dec or 0}.json"
        files[label].write_text(json.dumps(d))
    S: dict[str, list] = {label: [] for label in RECORDINGS} | {
        "inside_fmu_s": [], "native_plan_s": [], "clock_s": [], "bare_host_s": []}
    for r in range(pairs):
        for label, dec in RECORDINGS.items():
            log(f"recording round {r + 1}/{pairs}: cosim run, {label}")
            S[label].append(cosim_cli(files[label], stop, tmp / f"rec_{r}_{dec}", native))
        log("  time inside the FMUs' functions (native host over cosim's plan)")
        wall, plan = native_loop(ck)
        S["inside_fmu_s"].append(plan.inside_s())
        S["native_plan_s"].append(wall)
        S["clock_s"].append(plan.clock_s())
        log("  a bare native host over cosim's plan (no clocks)")
        S["bare_host_s"].append(native_loop(ck, timed=False)[0])
    return {"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "machine": machine(), "stop": ck.scenario.stop, "steps": ck.n_steps,
            "recorded": [f"{i}.{v.name}" for i, v in ck.record], "samples": S}


def recording_rows(R: dict, ratio_row, value_row) -> None:
    S, stop = R["samples"], R["stop"]
    every, dec, none = (S[k] for k in RECORDINGS)
    step = {k: [x["run_s"] for x in S[k]] for k in RECORDINGS}
    loop = {k: [x["timings"]["loop_s"] for x in S[k]] for k in RECORDINGS}
    value_row("7. recording every step, stepping per simulated second",
              "timings.stepping_s / stop", [x / stop for x in step["every step"]], "s",
              target=f"<= {RECORD_PER_SIM_S:g} s")
    for k in ("decimation 1000", "no recording"):
        ratio_row("7. recording every step / less, stepping", "every step (stepping_s)",
                  step["every step"], f"{k} (stepping_s)", step[k],
                  target=f"<= {RECORD_DECIMATED_RATIO:g}" if k == "decimation 1000" else None)
    ratio_row("7. recording: the loop / the FMUs' own functions", "every step (loop_s)",
              loop["every step"], "time inside the FMI calls", S["inside_fmu_s"])
    ratio_row("7. recording: the loop / the FMUs' own functions", "no recording (loop_s)",
              loop["no recording"], "time inside the FMI calls", S["inside_fmu_s"])
    if S.get("bare_host_s"):            # the per-call clocks inflate inside_fmu_s: compare
        # with the same calls made bare, and with the inside time less the clock pairs
        inside = [a - b for a, b in zip(S["inside_fmu_s"], S["clock_s"], strict=True)]
        ratio_row("7. recording: the loop / a bare native host", "every step (loop_s)",
                  loop["every step"], "bare C loop over the plan (no clocks)",
                  S["bare_host_s"], target=f"<= {RECORD_INSIDE_RATIO:g}")
        ratio_row("7. recording: the loop / a bare native host", "no recording (loop_s)",
                  loop["no recording"], "bare C loop over the plan (no clocks)",
                  S["bare_host_s"])
        value_row("7. recording: the FMUs' own functions", "time inside the FMI calls less "
                  "the clock pairs", inside, "s")
        value_row("7. recording: the FMUs' own functions", "the clock pairs (calibrated)",
                  S["clock_s"], "s")
    ratio_row("7. recording: stepping / the FMUs' own functions", "every step (stepping_s)",
              step["every step"], "time inside the FMI calls", S["inside_fmu_s"])
    for k, xs in (("every step", every), ("decimation 1000", dec), ("no recording", none)):
        value_row(f"7. recording {k}: where stepping_s goes", "initialisation_s",
                  [x["timings"]["initialisation_s"] for x in xs], "s")
        value_row(f"7. recording {k}: where stepping_s goes", "loop_s", loop[k], "s")
    value_row("7. recording every step: the CSV writer", "recording_s (its thread, beside "
              "the loop)", [x["timings"]["recording_s"] for x in every], "s")
    value_row("7. recording every step: the CSV writer", "recording_wait_s (the loop "
              "waiting for it)", [x["timings"]["recording_wait_s"] for x in every], "s")
    value_row("7. recording every step: the CSV writer", "csv_s (after the loop)",
              [x["csv_s"] for x in every], "s")


# -- the table --------------------------------------------------------------------------------

def sweep_part(pairs: int, log, fmus: dict[str, Path], tmp: Path) -> dict:
    """Item 8: sweep throughput, workers against a process per case (bench_sweep_isolation)."""
    import bench_sweep_isolation as bs

    out = {"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
           "machine": machine(), "workers": 2, "python_stop": 0.02}
    for seeds in SWEEP_NATIVE_SEEDS:
        log(f"sweep: native paper scenario, {seeds} seeds")
        out[f"native_{seeds}"] = bs.compare(f"native_{seeds}",
                                            bs.spec_of(fmus["native"], seeds, None), 2,
                                            pairs, tmp)
    log("sweep: pythonfmu paper scenario to 0.02 s, 4 seeds")
    out["pythonfmu"] = bs.compare("pythonfmu", bs.spec_of(fmus["python"], 4, 0.02), 2, pairs,
                                  tmp)
    return out


def dostep_part(pairs: int, log, fmus: dict[str, Path], tmp: Path, before) -> dict:
    """Item 9: the plant doStep per option (bench_dostep_options), on the flavours built."""
    import bench_dostep_options as bd

    return bd.measure(pairs, before, 2.0, tmp, log, native=fmus["native"],
                      python=fmus["python"])


def dostep_rows(D: dict, ratio_row) -> None:
    import bench_dostep_options as bd

    opts = D["options"]
    for name, o in opts.items():
        t = bd.TARGETS_US.get(name)
        ratio_row(f"9. plant doStep, {name}", "native", o["native"], "pythonfmu",
                  o["pythonfmu"], unit="us", target=f"native <= {t:g} us" if t else None)
        if "default" in opts and name != "default":
            ratio_row(f"9. plant doStep, {name} / default", "native", o["native"],
                      "native default", opts["default"]["native"], unit="us")
        if "before" in o:
            ratio_row(f"9. plant doStep, {name}, before / after", f"native at {D['before']}",
                      o["before"], f"native at {D['head']}", o["native"], unit="us")


def sweep_rows(W: dict, ratio_row) -> None:
    for key in sorted((k for k in W if k.startswith("native_")), key=lambda k: W[k]["cases"]):
        r = W[key]
        ratio_row(f"8. sweep, native paper scenario, {r['cases']} cases on 2 workers",
                  "worker isolation", r["cases_per_s"]["worker"], "a process per case",
                  r["cases_per_s"]["process"], unit="cases/s",
                  target=f">= {SWEEP_RATIO_NATIVE:g}")
    r = W["pythonfmu"]
    ratio_row(f"8. sweep, pythonfmu paper scenario to {W['python_stop']:g} s, {r['cases']} "
              "cases on 2 workers", "worker isolation", r["cases_per_s"]["worker"],
              "a process per case", r["cases_per_s"]["process"], unit="cases/s", target=">= 1")


def rows_of(P: dict, T: dict, O: dict | None = None, R: dict | None = None,
            W: dict | None = None, D: dict | None = None) -> list[dict]:
    rows = []

    def ratio_row(what, a_label, a, b_label, b, unit="s", target=None):
        r = stats(ratios(a, b))
        rows.append({"what": what, "A": a_label, "A_median": statistics.median(a),
                     "B": b_label, "B_median": statistics.median(b), "unit": unit, **r,
                     "target": target})

    def value_row(what, label, xs, unit, target=None):
        rows.append({"what": what, "A": label, "A_median": statistics.median(xs), "B": "",
                     "B_median": None, "unit": unit, **stats(xs), "target": target})

    if P and P["samples"].get("ecos_cli", True):
        S, n = P["samples"], P["steps"]
        cr = [x["process_s"] for x in S["cosim_run"]]
        ratio_row("1. paper, whole process", "cosim run", cr, "ecos CLI",
                  [x["process_s"] for x in S["ecos_cli"]], target="< 1")
        ratio_row("1. paper, stepping only", "cosim run (timings.stepping_s)",
                  [x["run_s"] for x in S["cosim_run"]], "ecos CLI (its own loop time)",
                  [x["loop_s"] for x in S["ecos_cli"]], target="< 1")
        ratio_row("1. paper, whole process", "cosim run", cr, "ecos Python API",
                  [x["process_s"] for x in S["ecos_py"]], target="< 1")
        ratio_row("1. paper, stepping only", "cosim loop in process", S["cosim_loop"],
                  "ecos Python API sim.step(n)", [x["loop_s"] for x in S["ecos_py"]],
                  target="< 1")
        ratio_row("1. paper, cosim / FMUs' own functions", "cosim loop in process",
                  S["cosim_loop"], "time inside the FMI calls (C loop)", P["inside_fmu_s"],
                  target=f"<= {INSIDE_RATIO:g}")
        if S.get("cosim_loop_py"):
            ratio_row("1. paper, cosim / FMUs' own functions", "cosim Python loop in process",
                      S["cosim_loop_py"], "time inside the FMI calls (C loop)",
                      P["inside_fmu_s"])
        ratio_row("1. paper, native host", "C loop over cosim's plan (wall)", S["native"],
                  "time inside the FMI calls", P["inside_fmu_s"])
        for name in P["dostep_median_us"][0]:
            value_row(f"3. {name} doStep, median per step", f"{name}",
                      [d[name] for d in P["dostep_median_us"]], "us")
        for name in P["inside_per_fmu_s"][0]:
            value_row(f"3. {name}: set + doStep + get, mean per step", f"{name}",
                      [d[name] / n * 1e6 for d in P["inside_per_fmu_s"]], "us")
        ratio_row("4. FMI boundary: cosim / floor", "cosim loop in process", S["cosim_loop"],
                  "closed_loop.simulate (no FMI)", S["floor"])
        ratio_row("4. FMI boundary: FMUs / floor", "time inside the FMI calls",
                  P["inside_fmu_s"], "closed_loop.simulate (no FMI)", S["floor"])
    if T:
        S, k = T["samples"], T["steps"] * T["fmus"]
        us = {key: [x / k * 1e6 if not isinstance(x, dict) else x["loop_s"] / k * 1e6
                    for x in v] for key, v in S.items()}
        ratio_row("2. trivial FMUs, per FMU-step", "cosim master loop (C)", us["cosim_loop"],
                  "raw Python ctypes loop", us["raw_ctypes"], unit="us")
        ratio_row("2. trivial FMUs, per FMU-step", "cosim master loop (C)", us["cosim_loop"],
                  "ecos Python API", us["ecos_py"], unit="us", target="< 1")
        ratio_row("2. trivial FMUs, per FMU-step", "cosim master loop (C)", us["cosim_loop"],
                  "ecos CLI (its loop time)", us["ecos_cli"], unit="us", target="< 1")
        ratio_row("2. trivial FMUs, per FMU-step", "cosim master loop (C)", us["cosim_loop"],
                  "bare C loop (native host)", us["native"], unit="us")
        ratio_row("2. trivial FMUs, per FMU-step", "raw Python ctypes loop", us["raw_ctypes"],
                  "bare C loop (native host)", us["native"], unit="us")
        if us.get("cosim_loop_py"):
            ratio_row("2. trivial FMUs, per FMU-step", "cosim master loop (Python)",
                      us["cosim_loop_py"], "raw Python ctypes loop", us["raw_ctypes"],
                      unit="us")
            over = [a - b for a, b in zip(us["cosim_loop_py"], us["raw_ctypes"], strict=True)]
            value_row("2. master overhead over raw ctypes calls", "cosim Python loop - raw "
                      "ctypes", over, "us per FMU-step", target="<= 2 us")
        over_n = [a - b for a, b in zip(us["cosim_loop"], us["native"], strict=True)]
        value_row("2. master overhead over a native host", "cosim C loop - bare C loop",
                  over_n, "us per FMU-step")
        proc = [x["process_s"] / k * 1e6 for x in S["ecos_cli"]]
        value_row("2. ecos CLI whole process, per FMU-step", "ecos CLI", proc, "us")
    if P and P.get("native_flavour"):
        S, NF = P["samples"], P["native_flavour"]
        for name in NF["dostep_median_us"][0]:
            ratio_row(f"5. {name} doStep, median per step", f"native {name}",
                      [d[name] for d in NF["dostep_median_us"]], f"pythonfmu {name}",
                      [d[name] for d in P["dostep_median_us"]], unit="us",
                      target=f"<= {NATIVE_TARGETS_US[name]:g} us")
        for key, label in (("process_s", "whole process"), ("run_s", "stepping only")):
            ratio_row(f"5. paper, {label}", "cosim run native",
                      [x[key] for x in S["cosim_run_native"]], "cosim run pythonfmu",
                      [x[key] for x in S["cosim_run"]])
        stop = P["stop"]
        crn = S["cosim_run_native"]
        value_row("5. paper native, cosim run stepping per simulated second",
                  "timings.stepping_s / stop", [x["run_s"] / stop for x in crn], "s",
                  target=f"<= {STEPPING_PER_SIM_S:g} s")
        value_row("5. paper native, cosim run whole process (CSV, --no-plots)",
                  "python -m cosim.cli run", [x["process_s"] for x in crn], "s",
                  target=f"<= {NATIVE_PROCESS_S:g} s")
        value_row("5. paper native, cosim run CSV tail", "timings.csv_s (rows stream to "
                  "the CSV while stepping)", [x["csv_s"] for x in crn], "s")
        if S.get("cosim_loop_native"):
            value_row("5. paper native, cosim loop in process per simulated second",
                      "Master.loop (C loop, no CSV)",
                      [x / stop for x in S["cosim_loop_native"]], "s")
            ratio_row("5. paper native, cosim / FMUs' own functions", "cosim loop in process",
                      S["cosim_loop_native"], "time inside the FMI calls (C loop)",
                      P["native_flavour"]["inside_fmu_s"])
        if S.get("cosim_run_native_plots"):
            crp = S["cosim_run_native_plots"]
            value_row("5. paper native, plots' own time (run with plots)", "timings.plots_s",
                      [x["plots_s"] for x in crp], "s")
            value_row("5. paper native, cosim run whole process with plots",
                      "python -m cosim.cli run", [x["process_s"] for x in crp], "s")
        others = [("ecos CLI", "ecos_cli_native", "its own loop time"),
                  ("ecos Python API", "ecos_py_native", "sim.step(n)"),
                  ("libcosim", "libcosim_native", "ex.step(n) between events")]
        for label, key, _loop in others:
            if S.get(key):
                ratio_row("5. paper native SSP, whole process", "cosim run native",
                          [x["process_s"] for x in crn], f"{label} native SSP",
                          [x["process_s"] for x in S[key]], target="< 1")
        for label, key, loop in others:
            if S.get(key):
                ratio_row("5. paper native SSP, stepping only",
                          "cosim run native (timings.stepping_s)",
                          [x["run_s"] for x in crn], f"{label} native SSP ({loop})",
                          [x["loop_s"] for x in S[key]], target="< 1")
    if O:
        S, k_c, k_py = O["samples"], O["steps_c"] * O["fmus"], O["steps_py"] * O["fmus"]
        bare = [x / k_c * 1e6 for x in S["bare_c"]]
        c = [x / k_c * 1e6 for x in S["cosim_c"]]
        py = [x / k_py * 1e6 for x in S["cosim_py"]]
        what = "6. no-op FMI functions, per FMU-step"
        ratio_row(what, "cosim Master.loop, C loop", c, "bare C loop over the same plan", bare,
                  unit="us")
        ratio_row(what, "cosim Master.loop, Python loop", py, "bare C loop over the same plan",
                  bare, unit="us")
        value_row("6. master overhead over a bare C loop", "C loop - bare C loop",
                  [a - b for a, b in zip(c, bare, strict=True)], "us per FMU-step",
                  target=f"<= {OVERHEAD_C_US:g} us")
        value_row("6. master overhead over a bare C loop", "Python loop - bare C loop",
                  [a - b for a, b in zip(py, bare, strict=True)], "us per FMU-step")
    if R:
        recording_rows(R, ratio_row, value_row)
    if W:
        sweep_rows(W, ratio_row)
    if D:
        dostep_rows(D, ratio_row)
    return rows


def targets(rows) -> list[tuple[str, bool, str]]:
    def find(what, a, b):
        return next((r for r in rows if r["what"] == what and r["A"] == a and r["B"] == b),
                    None)

    out = []
    r = find("1. paper, cosim / FMUs' own functions", "cosim loop in process",
             "time inside the FMI calls (C loop)")
    if r:
        out.append((f"paper (pythonfmu): cosim C loop <= {INSIDE_RATIO:g} x time inside the "
                    "FMUs' functions", r["median"] <= INSIDE_RATIO, f"{r['median']:.3f} x"))
    for b in ("ecos CLI", "ecos Python API"):
        r = find("1. paper, whole process", "cosim run", b)
        if r:
            out.append((f"paper: cosim run below {b} (whole process)", r["median"] < 1,
                        f"{r['median']:.3f} x"))
    for r in rows:
        m = re.fullmatch(r"5\. (\w+) doStep, median per step", r["what"])
        if m and m.group(1) in NATIVE_TARGETS_US:
            lim = NATIVE_TARGETS_US[m.group(1)]
            out.append((f"native flavour: {m.group(1)} doStep median <= {lim:g} µs",
                        r["A_median"] <= lim, f"{r['A_median']:.3f} µs"))
    r = find("5. paper native, cosim run stepping per simulated second",
             "timings.stepping_s / stop", "")
    if r:
        out.append((f"paper native: cosim stepping <= {STEPPING_PER_SIM_S:g} s per simulated "
                    "second", r["median"] <= STEPPING_PER_SIM_S, f"{r['median']:.3f} s"))
    r = find("5. paper native, cosim run whole process (CSV, --no-plots)",
             "python -m cosim.cli run", "")
    if r:
        out.append((f"paper native: whole cosim run process <= {NATIVE_PROCESS_S:g} s",
                    r["median"] <= NATIVE_PROCESS_S, f"{r['median']:.3f} s"))
    for r in rows:
        if r["what"].startswith("5. paper native SSP, "):
            kind = r["what"].split(", ", 1)[1]
            other = r["B"].split(" native SSP")[0]
            out.append((f"paper native: cosim faster than {other} ({kind})", r["median"] < 1,
                        f"{r['median']:.3f} x"))
    r = find("6. master overhead over a bare C loop", "C loop - bare C loop", "")
    if r:
        out.append((f"no-op FMUs: cosim C loop overhead <= {OVERHEAD_C_US:g} µs per FMU-step "
                    "over a bare C loop", r["median"] <= OVERHEAD_C_US,
                    f"{r['median']:.4f} µs"))
    r = next((x for x in rows if x["what"] == "2. master overhead over raw ctypes calls"), None)
    if r:
        out.append(("trivial FMUs: Python-loop master overhead <= 2 us per FMU-step above "
                    "the raw calls", r["median"] <= 2.0, f"{r['median']:.2f} us"))
    r = find("7. recording every step, stepping per simulated second",
             "timings.stepping_s / stop", "")
    if r:
        out.append((f"paper native, every step recorded: stepping <= {RECORD_PER_SIM_S:g} s "
                    "per simulated second", r["median"] <= RECORD_PER_SIM_S,
                    f"{r['median']:.3f} s"))
    # the per-call clocks inflate "time inside the FMI calls": the target is judged against
    # the same calls made bare when that figure exists
    r = (find("7. recording: the loop / a bare native host", "every step (loop_s)",
              "bare C loop over the plan (no clocks)")
         or find("7. recording: the loop / the FMUs' own functions", "every step (loop_s)",
                 "time inside the FMI calls"))
    if r:
        out.append((f"paper native, every step recorded: loop <= {RECORD_INSIDE_RATIO:g} x "
                    "the time inside the FMUs' functions", r["median"] <= RECORD_INSIDE_RATIO,
                    f"{r['median']:.3f} x"))
    for r in rows:
        if r["what"].startswith("8. sweep, "):
            lim = SWEEP_RATIO_NATIVE if "native" in r["what"] else 1.0
            out.append((f"{r['what'][len('8. '):]}: workers >= {lim:g} x the cases per "
                        "second of a process per case", r["median"] >= lim,
                        f"{r['median']:.2f} x"))
    r = find("7. recording every step / less, stepping", "every step (stepping_s)",
             "decimation 1000 (stepping_s)")
    if r:
        out.append((f"paper native: stepping every step recorded <= "
                    f"{RECORD_DECIMATED_RATIO:g} x decimation 1000",
                    r["median"] <= RECORD_DECIMATED_RATIO, f"{r['median']:.3f} x"))
    for r in rows:
        m = re.fullmatch(r"9\. plant doStep, (.+)", r["what"])
        if m and r["target"]:
            lim = float(r["target"].split("<= ")[1].split()[0])
            out.append((f"native plant doStep, {m.group(1)}: <= {lim:g} µs",
                        r["A_median"] <= lim, f"{r['A_median']:.3f} µs"))
    return out


def num(x) -> str:
    if abs(x) < 0.01:
        return f"{x:.4f}"
    return f"{x:.3f}" if abs(x) < 1 else f"{x:.2f}"


def fmt(x, unit):
    if x is None:
        return ""
    return f"{num(x)} {unit.replace('us', 'µs')}"


def table_lines(rows, markdown: bool) -> list[str]:
    head = ["what", "A", "B", "median", "min", "max", "target"]
    body = []
    for r in rows:
        a = f"{r['A']} {fmt(r['A_median'], r['unit'])}"
        if r["B"]:
            b = f"{r['B']} {fmt(r['B_median'], r['unit'])}"
            nums = [f"{r['median']:.3f} x", f"{r['min']:.3f}", f"{r['max']:.3f}"]
        else:
            b = ""
            nums = [fmt(r["median"], r["unit"]), num(r["min"]), num(r["max"])]
        body.append([r["what"], a, b, *nums, (r.get("target") or "").replace("us", "µs")])
    if markdown:
        return ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)] + [
            "| " + " | ".join(c.replace("|", "/") for c in row) + " |" for row in body]
    w = [max(len(row[i]) for row in [head] + body) for i in range(len(head))]
    return ["  ".join(c.ljust(w[i]) for i, c in enumerate(row)) for row in [head] + body]


def readme_block(res: dict, rows) -> str:
    mc, cfg = res["machine"], res["config"]
    P, T, O, R = res.get("paper"), res.get("trivial"), res.get("overhead"), res.get("recording")
    W, D = res.get("sweep"), res.get("dostep")
    lines = [BEGIN, "",
             f"Generated by `{cfg['command']}` on {res['date']} (UTC).",
             f"Machine: `{mc['platform']}`, {mc['cpus']} CPUs (shared with other work), load "
             f"average at start {mc['load_avg_start'][0]:.2f} / {mc['load_avg_start'][1]:.2f} "
             f"/ {mc['load_avg_start'][2]:.2f} (1 / 5 / 15 min; "
             f"{mc.get('load_avg_end', [float('nan')])[0]:.2f} at the end), Python "
             f"{mc['python']}, numpy {mc['numpy']}; the whole run took "
             f"{res.get('elapsed_s', 0) / 60:.1f} min.", ""]
    if P:
        lines.append(f"Paper scenario: stop {P['stop']} s, {P['steps']} steps of "
                     f"{P['step'] * 1e6:g} µs, 3 FMUs, {cfg['pairs']} rounds, recorded "
                     f"{len(P['recorded'])} variables every step (cosim and ecos alike).")
    if P and P.get("native_flavour"):
        lines.append("Native flavour (5.): the same scenario with the Python-free C FMUs "
                     "(`cosim build --native`; `cosim run --fmu-dir`, ecos CLI on the SSP of "
                     "`cosim export-ssp --fmu-dir`), in the same rounds as the pythonfmu runs "
                     "it is compared with; doStep medians as in 3. (C loop, one "
                     "clock_gettime pair per call), A = native, B = pythonfmu. Side by side "
                     "on the native SSP: ecos's CLI and Python API, and OSP's libcosim "
                     "(libcosimpy: ex.step(n) between events, its file observer recording "
                     "the same variables every step; it steps Jacobi, cosim Gauss-Seidel); "
                     "each records the same variables every step. cosim's stepping time is "
                     "summary.json timings.stepping_s (instantiation and initialization "
                     "included), the others' their loop alone.")
    if T:
        lines.append(f"Trivial FMUs: 3 pythonfmu FMUs of one Real in/out each, "
                     f"{T['steps']} steps of 10 µs, {cfg['pairs']} rounds; cosim records "
                     "every step, ecos records nothing; the native host is the bare C loop.")
    if O:
        lines.append(f"No-op FMI functions (6.): the trivial FMUs' plan ({O['ops_per_step']} "
                     "calls per step) with every FMI function swapped for a no-op C function "
                     "(bench_master.nullify); cosim's Master.loop with its C loop "
                     f"({O['steps_c']} steps, recording every step) and its Python loop "
                     f"({O['steps_py']} steps) against a bare C loop over the same plan "
                     f"(native_host.py, no clocks, no recording), {cfg['pairs']} rounds.")
    if R:
        lines.append(f"Recording (7.): measured {R['date']} (load average at start "
                     f"{R['machine']['load_avg_start'][0]:.2f}): `cosim run --no-plots` of the "
                     f"paper scenario with the native FMUs ({R['steps']} steps), recording "
                     f"its {len(R['recorded'])} variables every step, every 1000th, or only "
                     "the first and last rows (decimation = the steps), then the time inside "
                     "the FMUs' functions (native_host.py), alternating in each round; "
                     "loop_s, recording_s (the C writer's thread beside the loop) and "
                     "recording_wait_s from summary.json's timings.")
    if W:
        lines.append(f"Sweeps (8.): measured {W['date']} (load average at start "
                     f"{W['machine']['load_avg_start'][0]:.2f}): `cosim sweep`'s run_sweep "
                     "(the cases and the table) with long-lived workers (`--isolation "
                     "worker`, A) and with a process per case (`--isolation process`, B), "
                     "alternating in each round, 2 local workers; cases per second.")
    if D:
        lines.append(f"Plant doStep per option (9.): measured {D['date']} (load average at "
                     f"start {D['machine']['load_avg_start'][0]:.2f}) at {D['head']}"
                     + (f", against the native FMUs of {D['before']}" if D["before"] else "")
                     + ": the paper scenario's first steps (from t = 0: the takeoff) with the "
                     "option's plant parameters, the median plant fmi2DoStep (native_host.py),"
                     " each run a process of its own, the flavours alternating in each round.")
    lines += ["",
              "Each round runs every command once (A B A B ...); \"median\" is the median of "
              "the per-round ratios A/B (or of the values), min and max over the rounds; "
              "A and B columns show the medians.", ""]
    crashes = res.get("crashes") or []
    if crashes:
        lines += [f"Runs of other masters killed by a signal and run again: {len(crashes)} ("
                  + ", ".join(f"{c['run']}, {c['returncode']}" for c in crashes) + ").", ""]
    lines += table_lines(rows, markdown=True)
    lines += ["", "Targets:", ""]
    for text, ok, val in targets(rows):
        lines.append(f"- {'met' if ok else 'MISSED'}: {text} ({val})")
    lines += ["", END]
    return "\n".join(lines)


def update_readme(path: Path, block: str) -> None:
    text = path.read_text()
    i, j = text.index(BEGIN), text.index(END) + len(END)
    path.write_text(text[:i] + block + text[j:])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=5, help="rounds (pairs) per comparison")
    ap.add_argument("--stop", type=float, default=None,
                    help="stop time of the paper scenario (default: the scenario's, 1.0 s)")
    ap.add_argument("--trivial-steps", type=int, default=110_000)
    ap.add_argument("--overhead-steps", type=int, default=1_000_000,
                    help="steps of the no-op runs of item 6 (the Python loop runs a tenth)")
    ap.add_argument("--skip", choices=PARTS, action="append", default=[])
    ap.add_argument("--only", choices=PARTS, action="append", default=[],
                    help="measure only these parts (repeatable): paper = items 1, 3, 4; "
                         "trivial = item 2; native = item 5 (the native flavour); overhead "
                         "= item 6 (no-op FMI functions); recording = item 7; sweep = item 8 "
                         "(sweep throughput); dostep = item 9 (plant doStep per option)")
    ap.add_argument("--dostep-before", metavar="REV",
                    help="dostep: also the native FMUs of this commit (before / after)")
    ap.add_argument("--json", default=str(HERE / "results.json"))
    ap.add_argument("--readme", help="fill the figures block of this README")
    ap.add_argument("--render", metavar="JSON",
                    help="measure nothing: print the table of an earlier run's JSON (and fill "
                         "--readme from it)")
    a = ap.parse_args(argv)
    if a.render:
        res = json.loads(Path(a.render).read_text())
        rows = res["rows"]
        print("\n".join(table_lines(rows, markdown=False)))
        if a.readme:
            update_readme(Path(a.readme), readme_block(res, rows))
        return 0
    res = {"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
           "machine": machine(),
           "config": {"pairs": a.pairs, "stop": a.stop, "trivial_steps": a.trivial_steps,
                      "overhead_steps": a.overhead_steps,
                      "command": "benchmarks/run_all.py " + " ".join(
                          x for x in (argv if argv is not None else sys.argv[1:]))}}
    t0 = time.perf_counter()

    def log(msg):
        print(f"[{time.perf_counter() - t0:7.1f} s] {msg}", file=sys.stderr, flush=True)

    parts = (set(a.only) or set(PARTS)) - set(a.skip)
    if a.only and a.json and "native" in parts and "paper" not in parts:
        # items 1-5 share one "paper" entry measured in the same rounds: merging item 5 alone
        # into --json would drop items 1, 3, 4
        ap.error("--only native with --json needs --only paper too (one entry, the same "
                 "rounds)")
    res["config"]["parts"] = sorted(parts)
    with tempfile.TemporaryDirectory(prefix="bench-all-") as tmp:
        tmp = Path(tmp)
        fmus = (build_flavours(tmp / "fmus", log)
                if parts & {"paper", "native", "sweep", "dostep"} else None)
        if "recording" in parts:
            if fmus is None:
                from models.build_native import build_all as build_native

                log("building the native FMUs")
                build_native(tmp / "fmus" / "native", force=True, log=lambda *a: None)
            res["recording"] = recording_part(a.pairs, a.stop, tmp, log,
                                              tmp / "fmus" / "native")
        if "trivial" in parts:
            res["trivial"] = trivial_part(a.pairs, a.trivial_steps, tmp, log)
        if "overhead" in parts:
            res["overhead"] = overhead_part(a.pairs, a.overhead_steps, tmp, log)
        if parts & {"paper", "native"}:
            res["paper"] = paper_part(a.pairs, a.stop, tmp, log, fmus, parts)
        if "sweep" in parts:
            res["sweep"] = sweep_part(a.pairs, log, fmus, tmp)
        if "dostep" in parts:
            res["dostep"] = dostep_part(a.pairs, log, fmus, tmp, a.dostep_before)
    res["machine"]["load_avg_end"] = list(os.getloadavg())
    res["crashes"] = CRASHES
    res["elapsed_s"] = time.perf_counter() - t0
    if a.only and Path(a.json).is_file():     # the other parts' figures stay as they were
        old = json.loads(Path(a.json).read_text())
        res = old | {part: res[part] for part in parts if part in res}
    rows = rows_of(res.get("paper"), res.get("trivial"), res.get("overhead"),
                   res.get("recording"), res.get("sweep"), res.get("dostep"))
    res["rows"] = rows
    res["targets"] = [{"target": t, "met": ok, "value": v} for t, ok, v in targets(rows)]
    mc = res["machine"]
    print(f"{res['date']}  {mc['platform']}  {mc['cpus']} CPUs  load at start "
          f"{mc['load_avg_start'][0]:.2f}  Python {mc['python']}  numpy {mc['numpy']}")
    print("\n".join(table_lines(rows, markdown=False)))
    for text, ok, val in targets(rows):
        print(f"{'met   ' if ok else 'MISSED'} {text}: {val}")
    if res.get("paper"):
        print("checks:", res["paper"]["checks"])
    print(f"runs of other masters killed by a signal and run again: {len(CRASHES)}",
          *(f"{c['run']} ({c['returncode']})" for c in CRASHES))
    Path(a.json).write_text(json.dumps(res, indent=1) + "\n")
    if a.readme:
        update_readme(Path(a.readme), readme_block(res, rows))
    return 0


if __name__ == "__main__":
    rc = main()
    from cosim.fmu import hard_exit, needs_hard_exit

    if needs_hard_exit():  # PythonFMU's exit-time destructor can abort the process
        hard_exit(rc)
    sys.exit(rc)
