"""Run the paper scenario on the native FMUs in the small C host (tests/native_host/host.c):
on linux64 with the FMUs' .so files and on win64 with their .dll files under wine, then compare
the two traces with each other and with cosim's run of the same scenario.

    python tests/native_host/run_host.py FMU_DIR [--steps N] [--json OUT] [--work DIR]
                                         [--no-wine] [--no-cosim] [--tol T]

FMU_DIR holds the native FMUs (models.build_native.build_all). The steps:
  (a) unzip_fmus: unzip the scenario's three FMUs into a work folder, read their
      modelDescription.xml (GUID, model identifier, value references, types);
  (b) compile_host: compile host.c for linux64 (gcc) and win64 (x86_64-w64-mingw32-gcc), strict
      C99 with warnings as errors;
  (c) make_plan/write_plan + run_linux/run_wine: the plan is the text file the host reads (see
      the comment at the top of host.c): FMUs in stepping order, parameters, the expanded
      connections as value-reference slots, events as step indices, the recorded columns;
      Reals are written as IEEE bit patterns, so both C libraries read the same doubles;
  (d) compare_traces: max |dz| and whether the traces are bit-identical; compare_with_cosim does
      the same against the CSV of `cosim run SCENARIO --fmu-dir FMU_DIR`.

The wine prefix is cached (default ~/.cache/maglev-wine, or $MAGLEV_WINEPREFIX / --wineprefix);
creating it on the first wine start takes 30 s or more.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import urllib.parse
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
HOST_C = HERE / "host.c"
SCENARIO = ROOT / "scenarios" / "paper_takeoff_hover_landing.json"
RECORD = ["plant.z", "plant.vz", "estimator.P_z", "controller.mode"]
STRICT = ["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror"]
OPTIMISE = ["-O2", "-ffp-contract=off"]
PLATFORMS = {  # platform -> compiler, binary suffix of the FMUs, host file name, link flags
    "linux64": ("gcc", ".so", "host_linux64", ["-ldl"]),
    "win64": ("x86_64-w64-mingw32-gcc", ".dll", "host_win64.exe", ["-static"]),
}
KIND = {"Real": "R", "Integer": "I", "Enumeration": "I", "Boolean": "B", "String": "S"}
DEFAULT_WINEPREFIX = Path.home() / ".cache" / "maglev-wine"
RUN_TIMEOUT = 900  # s, per host run
WINE_MISSING = ("wine is not installed (no wine64 or wine on PATH, no /usr/lib/wine/wine64): "
                "install wine64 (Debian/Ubuntu: apt-get install wine64) to run the win64 host")


class HostError(RuntimeError):
    """A compile or host run failed (the message holds the command's output)."""


class WineMissing(HostError):
    pass


# --- (a) the FMUs ----------------------------------------------------------------------------
@dataclass
class Var:
    name: str
    vr: int
    type: str
    causality: str
    items: dict[str, int] = field(default_factory=dict)   # an Enumeration's: name -> value


@dataclass
class FmuInfo:
    instance: str
    fmu: Path
    unzipdir: Path
    guid: str
    model_identifier: str
    variables: dict[str, Var] = field(default_factory=dict)

    def library(self, platform: str) -> Path:
        suffix = PLATFORMS[platform][1]
        return self.unzipdir / "binaries" / platform / f"{self.model_identifier}{suffix}"

    def names(self, causality: str) -> list[str]:
        return [v.name for v in self.variables.values() if v.causality == causality]


def read_model_description(instance: str, fmu: Path, unzipdir: Path) -> FmuInfo:
    root = ET.parse(unzipdir / "modelDescription.xml").getroot()
    cs = root.find("CoSimulation")
    if root.get("fmiVersion") != "2.0" or cs is None:
        raise HostError(f"{fmu}: not an FMI 2.0 co-simulation FMU")
    info = FmuInfo(instance, fmu, unzipdir, root.get("guid"), cs.get("modelIdentifier"))
    enumerations = {t.get("name"): {i.get("name"): int(i.get("value"))
                                    for i in t.find("Enumeration")}
                    for t in root.iterfind("TypeDefinitions/SimpleType")
                    if t.find("Enumeration") is not None}
    for sv in root.find("ModelVariables"):
        el = next(c for c in sv if c.tag in KIND)
        info.variables[sv.get("name")] = Var(
            sv.get("name"), int(sv.get("valueReference")), el.tag,
            sv.get("causality", "local"), enumerations.get(el.get("declaredType"), {}))
    return info


def unzip_fmus(fmu_dir, work, scenario=SCENARIO) -> dict[str, FmuInfo]:
    """Unzip the scenario's FMUs (found in fmu_dir by their file names) into work/fmus/."""
    doc = json.loads(Path(scenario).read_text())
    infos = {}
    for inst, spec in doc["fmus"].items():
        fmu = Path(fmu_dir) / Path(spec["path"]).name
        if not fmu.is_file():
            raise HostError(f"{inst}: {fmu} not found")
        dest = Path(work) / "fmus" / inst
        shutil.rmtree(dest, ignore_errors=True)
        with zipfile.ZipFile(fmu) as z:
            z.extractall(dest)
        infos[inst] = read_model_description(inst, fmu, dest)
    return infos


# --- the plan --------------------------------------------------------------------------------
def real_text(x: float) -> str:
    return "b:" + struct.pack(">d", float(x)).hex()


def value_text(var: Var, value) -> str:
    if var.type == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise HostError(f"{var.name}: Real value expected, got {value!r}")
        return real_text(value)
    if var.type == "Enumeration" and isinstance(value, str):    # by item name
        if value not in var.items:
            raise HostError(f"{var.name}: {value!r} is not an item of its enumeration "
                            f"({', '.join(var.items)})")
        return str(var.items[value])
    if var.type in ("Integer", "Enumeration"):
        if isinstance(value, bool) or not isinstance(value, int):
            raise HostError(f"{var.name}: Integer value expected, got {value!r}")
        return str(value)
    if var.type == "Boolean":
        if not isinstance(value, bool):
            raise HostError(f"{var.name}: Boolean value expected, got {value!r}")
        return "true" if value else "false"
    if not isinstance(value, str) or "\n" in value:
        raise HostError(f"{var.name}: String value (one line) expected, got {value!r}")
    return value


def _pattern(p: str) -> re.Pattern:
    return re.compile("^" + "".join("(.*?)" if c == "*" else "(.)" if c == "?" else re.escape(c)
                                    for c in p) + "$")


def expand_connection(src: str, dst: str, infos) -> list[tuple[str, str, str, str]]:
    """'controller.i_*' -> 'plant.i_*': (src instance, output, dst instance, input) pairs; the
    wildcards (* any run, ? one character) pair outputs and inputs with equal captures."""
    si, sv = src.split(".", 1)
    di, dv = dst.split(".", 1)
    if not any(c in sv + dv for c in "*?"):
        pairs = [(sv, dv)]
    else:
        def matches(p, names):
            rx = _pattern(p)
            return {m.groups(): n for n in names if (m := rx.match(n))}

        outs = matches(sv, infos[si].names("output"))
        ins = matches(dv, infos[di].names("input"))
        if set(outs) != set(ins):
            raise HostError(f"connection {src} -> {dst}: unpaired variables "
                            f"{sorted(set(outs) ^ set(ins))}")
        pairs = [(outs[c], ins[c]) for c in outs]
    for s, d in pairs:
        vs, vd = infos[si].variables.get(s), infos[di].variables.get(d)
        if vs is None or vd is None or vs.causality != "output" or vd.causality != "input":
            raise HostError(f"connection {si}.{s} -> {di}.{d}: needs an output and an input")
        if vs.type != vd.type or vs.type == "String":
            raise HostError(f"connection {si}.{s} -> {di}.{d}: types {vs.type}, {vd.type}")
    return [(si, s, di, d) for s, d in pairs]


def stop_time(doc: dict, steps: int | None) -> tuple[float, int]:
    exp = doc["experiment"]
    start, h = float(exp.get("start", 0.0)), float(exp["step"])
    if steps is None:
        return float(exp["stop"]), round((float(exp["stop"]) - start) / h)
    return start + steps * h, steps


def make_plan(infos: dict[str, FmuInfo], platform: str, steps: int | None = None,
              scenario=SCENARIO, record=RECORD) -> str:
    """The host's plan for one platform (library paths and resource URIs in its form)."""
    doc = json.loads(Path(scenario).read_text())
    exp = doc["experiment"]
    if exp.get("algorithm", "gauss-seidel") != "gauss-seidel":
        raise HostError("the host implements Gauss-Seidel only")
    start, h = float(exp.get("start", 0.0)), float(exp["step"])
    stop, n = stop_time(doc, steps)
    order = exp.get("order") or list(doc["fmus"])
    lines = [f"# plan for {platform}: {Path(scenario).name}, {n} steps of {h!r} s from "
             f"{start!r} (stop {stop!r})",
             f"experiment {real_text(start)} {real_text(h)} {real_text(stop)} {n}"]
    for inst in order:
        info = infos[inst]
        lib, res = info.library(platform), info.unzipdir / "resources"
        if platform == "win64":
            lib_text = windows_path(lib)
            res_uri = "file:///Z:" + urllib.parse.quote(res.resolve().as_posix())
        else:
            lib_text, res_uri = str(lib.resolve()), res.resolve().as_uri()
        lines.append(f"fmu {inst} {info.guid} {res_uri} {lib_text}")

    def assignment(inst, name, value):
        v = infos[inst].variables[name]
        return (f"{inst} {KIND[v.type]} {v.vr} {value_text(v, value)}",
                f"# {inst}.{name} = {value!r}")

    for inst in order:
        for name, value in doc["fmus"][inst].get("parameters", {}).items():
            text, comment = assignment(inst, name, value)
            lines += [comment, f"param {text}"]
    slots: dict[tuple[str, str], int] = {}
    slot_lines, input_lines = [], []

    def slot(inst, name):
        if (inst, name) not in slots:
            v = infos[inst].variables[name]
            slots[(inst, name)] = len(slots)
            slot_lines.extend([f"# slot {len(slots) - 1}: {inst}.{name}",
                               f"slot {inst} {KIND[v.type]} {v.vr}"])
        return slots[(inst, name)]

    for c in doc.get("connections", []):
        for si, s, di, d in expand_connection(c["from"], c["to"], infos):
            v = infos[di].variables[d]
            input_lines.append(f"input {di} {KIND[v.type]} {v.vr} {slot(si, s)}")
    record_lines = []
    for q in record:
        inst, name = q.split(".", 1)
        record_lines.append(f"record {slot(inst, name)} {q}")
    lines += slot_lines + input_lines  # slots are declared before the inputs using them
    events = []
    for e in doc.get("events", []):
        k = round((float(e["time"]) - start) / h)
        if 0 <= k <= n:
            inst, name = e["variable"].split(".", 1)
            text, comment = assignment(inst, name, e["value"])
            events.append((k, f"# event at t = {e['time']!r}: {comment[2:]}", f"event {k} {text}"))
    for _, comment, text in sorted(events, key=lambda x: x[0]):
        lines += [comment, text]
    lines += record_lines
    return "\n".join(lines) + "\n"


def write_plan(path, text: str) -> Path:
    path = Path(path)
    path.write_text(text, encoding="utf-8", newline="\n")
    return path


def windows_path(p) -> str:
    """The path as a program under wine sees it (wine maps Z: to /)."""
    return "Z:" + str(Path(p).resolve()).replace("/", "\\")


# --- (b) compiling the host ------------------------------------------------------------------
def fmi_headers() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def compile_host(platform: str, out_dir) -> Path:
    cc, _, exe, libs = PLATFORMS[platform]
    if shutil.which(cc) is None:
        raise HostError(f"{cc} not found: cannot build the {platform} host")
    out = Path(out_dir) / exe
    cmd = [cc, *STRICT, *OPTIMISE, f"-I{fmi_headers()}", str(HOST_C), "-o", str(out), *libs]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0 or res.stderr.strip():
        raise HostError(f"{platform} host compile failed:\n{' '.join(cmd)}\n{res.stderr}")
    return out


# --- (c) running it --------------------------------------------------------------------------
@dataclass
class RunInfo:
    platform: str
    returncode: int
    wall_s: float
    stdout: str
    stderr: str
    trace: Path | None = None


def _run(cmd, env, log_stem: Path, platform: str, trace=None, timeout=RUN_TIMEOUT) -> RunInfo:
    # output into files, not pipes: wineserver outlives the run and would keep a pipe open
    out_p, err_p = log_stem.with_suffix(".stdout"), log_stem.with_suffix(".stderr")
    with open(out_p, "wb") as out, open(err_p, "wb") as err:
        t0 = time.perf_counter()
        rc = subprocess.run(cmd, env=env, stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                            timeout=timeout).returncode
        wall = time.perf_counter() - t0
    info = RunInfo(platform, rc, wall, out_p.read_text(errors="replace"),
                   err_p.read_text(errors="replace"), trace)
    if rc != 0:
        raise HostError(f"{platform} host failed (exit {rc}): {' '.join(map(str, cmd))}\n"
                        f"{info.stderr[-4000:]}")
    return info


def run_linux(exe, plan, trace) -> RunInfo:
    trace = Path(trace)
    return _run([str(exe), str(plan), str(trace)], dict(os.environ), trace.with_suffix(""),
                "linux64", trace)


def find_wine() -> str | None:
    """wine64 (on PATH or Debian's /usr/lib/wine/wine64), else the `wine` wrapper."""
    for name in ("wine64", "/usr/lib/wine/wine64", "wine"):
        p = shutil.which(name) if "/" not in name else (name if os.access(name, os.X_OK)
                                                         else None)
        if p:
            return p
    return None


def wine_prefix(prefix=None) -> Path:
    return Path(prefix or os.environ.get("MAGLEV_WINEPREFIX") or DEFAULT_WINEPREFIX)


def wine_env(prefix) -> dict:
    env = dict(os.environ)
    for var in ("DISPLAY", "WAYLAND_DISPLAY"):
        env.pop(var, None)
    env.update(WINEDEBUG="-all", WINEPREFIX=str(prefix), WINEARCH="win64",
               WINEDLLOVERRIDES="mscoree=;mshtml=")  # no Mono/Gecko installers in the prefix
    return env


def wine_start(exe, prefix=None) -> dict:
    """Start wine once with `host --version` (creates the prefix if missing): its wall time."""
    wine = find_wine()
    if wine is None:
        raise WineMissing(WINE_MISSING)
    prefix = wine_prefix(prefix)
    created = not (prefix / "system.reg").exists()
    prefix.parent.mkdir(parents=True, exist_ok=True)
    info = _run([wine, str(exe), "--version"], wine_env(prefix), Path(exe).with_name("wine_start"),
                "win64 (wine start)")
    return {"wine": wine, "prefix": str(prefix), "prefix_created": created,
            "wall_s": info.wall_s, "version": info.stdout.strip()}


def run_wine(exe, plan, trace, prefix=None) -> RunInfo:
    wine = find_wine()
    if wine is None:
        raise WineMissing(WINE_MISSING)
    prefix = wine_prefix(prefix)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    trace = Path(trace)
    return _run([wine, str(exe), windows_path(plan), windows_path(trace)], wine_env(prefix),
                trace.with_suffix(""), "win64", trace)


# --- (d) comparing ---------------------------------------------------------------------------
def read_trace(path) -> dict[str, np.ndarray]:
    """step and one float64 array per recorded column (parsed with float(): exact)."""
    with open(path, encoding="ascii") as f:
        header = f.readline().split()
        if header[:2] != ["#", "step"]:
            raise HostError(f"{path}: not a host trace")
        rows = [ln.split() for ln in f if ln.strip()]
    names = ["step", *header[2:]]
    cols = list(zip(*rows, strict=True)) if rows else [[] for _ in names]
    out = {"step": np.array([int(x) for x in cols[0]], dtype=np.int64)}
    for name, col in zip(names[1:], cols[1:], strict=True):
        out[name] = np.array([float(x) for x in col], dtype=np.float64)
    return out


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return a.shape == b.shape and bool(np.array_equal(a.view(np.uint64), b.view(np.uint64)))


def compare_columns(a: dict, b: dict, columns) -> dict:
    n = min(len(a[columns[0]]), len(b[columns[0]]))
    res = {"rows": [len(a[columns[0]]), len(b[columns[0]])], "columns": {}}
    for c in columns:
        x, y = np.asarray(a[c][:n], np.float64), np.asarray(b[c][:n], np.float64)
        diff = np.abs(x - y)
        bad = np.nonzero(x.view(np.uint64) != y.view(np.uint64))[0]
        res["columns"][c] = {
            "max_abs_diff": float(np.nanmax(diff)) if n else 0.0,
            "bit_identical": _same_bits(a[c], b[c]),
            "first_difference_row": int(bad[0]) if len(bad) else None,
        }
    res["max_abs_dz"] = res["columns"]["plant.z"]["max_abs_diff"]
    res["bit_identical"] = all(v["bit_identical"] for v in res["columns"].values())
    return res


def compare_traces(linux_trace, wine_trace) -> dict:
    a, b = read_trace(linux_trace), read_trace(wine_trace)
    res = compare_columns(a, b, RECORD)
    res["steps_equal"] = bool(np.array_equal(a["step"], b["step"]))
    res["byte_identical"] = _sha256(linux_trace) == _sha256(wine_trace)
    return res


def _sha256(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def run_cosim(fmu_dir, outdir, steps: int | None = None, scenario=SCENARIO) -> tuple[Path, float]:
    """`cosim run SCENARIO --fmu-dir FMU_DIR` (shortened with --stop-time for `steps`)."""
    doc = json.loads(Path(scenario).read_text())
    cmd = [sys.executable, "-m", "cosim.cli", "run", str(scenario), "--fmu-dir", str(fmu_dir),
           "-o", str(outdir), "--no-plots", "-q"]
    if steps is not None:
        cmd += ["--stop-time", repr(stop_time(doc, steps)[0])]
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=RUN_TIMEOUT)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise HostError(f"cosim run failed (exit {res.returncode}): {' '.join(cmd)}\n"
                        f"{res.stderr[-4000:]}")
    csv = Path(outdir) / doc.get("outputs", {}).get("file", "results.csv")
    return csv, wall


def compare_with_cosim(trace, csv) -> dict:
    from fmpy.util import read_csv

    a = read_trace(trace)
    rec = read_csv(str(csv))
    b = {c: rec[c] for c in RECORD}
    return compare_columns(a, b, RECORD)


def _identical_text(cmp: dict) -> str:
    same = [c for c, v in cmp["columns"].items() if v["bit_identical"]]
    differ = [c for c in cmp["columns"] if c not in same]
    if not differ:
        return f"yes (every column: {', '.join(same)})"
    return (f"no ({', '.join(differ)} differ" +
            (f"; {', '.join(same)} identical)" if same else ")"))


# --- everything ------------------------------------------------------------------------------
def run_all(fmu_dir, work, steps: int | None = None, wine: bool = True, cosim: bool = True,
            prefix=None, log=print) -> dict:
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    infos = unzip_fmus(fmu_dir, work)
    doc = json.loads(SCENARIO.read_text())
    n = stop_time(doc, steps)[1]
    out: dict = {"fmu_dir": str(fmu_dir), "work": str(work), "steps": n}
    linux_exe = compile_host("linux64", work)
    plan = write_plan(work / "plan_linux64.txt", make_plan(infos, "linux64", steps))
    r = run_linux(linux_exe, plan, work / "trace_linux64.txt")
    out["linux64"] = {"wall_s": r.wall_s, "trace": str(r.trace)}
    log(f"linux64 host: {n} steps in {r.wall_s:.3f} s wall")
    if wine:
        win_exe = compile_host("win64", work)
        start = wine_start(win_exe, prefix)
        log(f"wine start: {start['wall_s']:.3f} s wall ("
            f"{'prefix created' if start['prefix_created'] else 'prefix existed'}: "
            f"{start['prefix']})")
        plan_w = write_plan(work / "plan_win64.txt", make_plan(infos, "win64", steps))
        rw = run_wine(win_exe, plan_w, work / "trace_win64.txt", prefix)
        out["win64"] = {"wall_s": rw.wall_s, "trace": str(rw.trace), "wine_start": start}
        log(f"win64 host under wine: {n} steps in {rw.wall_s:.3f} s wall")
        cmp = compare_traces(r.trace, rw.trace)
        out["linux64_vs_win64"] = cmp
        log(f"linux64 vs win64: max |dz| = {cmp['max_abs_dz']!r} m; bit-identical: "
            f"{_identical_text(cmp)}; trace files byte-identical: "
            f"{'yes' if cmp['byte_identical'] else 'no'}")
        if not cmp["bit_identical"]:
            for c, v in cmp["columns"].items():
                log(f"    {c}: max |diff| {v['max_abs_diff']!r}, first difference at row "
                    f"{v['first_difference_row']}")
    if cosim:
        csv, wall = run_cosim(fmu_dir, work / "cosim", steps)
        cmp = compare_with_cosim(r.trace, csv)
        out["cosim"] = {"wall_s": wall, "csv": str(csv)}
        out["linux64_vs_cosim"] = cmp
        log(f"cosim run (Python master, same FMUs' .so): {wall:.3f} s wall")
        log(f"linux64 host vs cosim: max |dz| = {cmp['max_abs_dz']!r} m; bit-identical: "
            f"{_identical_text(cmp)}")
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("fmu_dir", metavar="FMU_DIR", help="folder of the native FMUs")
    p.add_argument("--steps", type=int, help="steps to run (default: the scenario's, 100000)")
    p.add_argument("--json", metavar="OUT", help="write the figures to this JSON file")
    p.add_argument("--work", metavar="DIR", help="work folder (default: a new temp folder)")
    p.add_argument("--wineprefix", metavar="DIR",
                   help=f"wine prefix (default $MAGLEV_WINEPREFIX or {DEFAULT_WINEPREFIX})")
    p.add_argument("--no-wine", action="store_true", help="skip the win64 host")
    p.add_argument("--no-cosim", action="store_true", help="skip the cosim comparison")
    p.add_argument("--tol", type=float, default=1e-9,
                   help="largest |dz| [m] accepted between linux64 and win64 (default 1e-9)")
    a = p.parse_args(argv)
    if a.steps is not None and a.steps < 1:
        p.error("--steps must be >= 1")
    work = Path(a.work) if a.work else Path(tempfile.mkdtemp(prefix="maglev-native-host-"))
    print(f"native FMUs: {a.fmu_dir}; work folder: {work}")
    try:
        out = run_all(a.fmu_dir, work, a.steps, wine=not a.no_wine, cosim=not a.no_cosim,
                      prefix=a.wineprefix)
    except HostError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    ok = True
    if "linux64_vs_win64" in out:
        dz = out["linux64_vs_win64"]["max_abs_dz"]
        ok &= math.isfinite(dz) and dz <= a.tol
    if "linux64_vs_cosim" in out:
        ok &= out["linux64_vs_cosim"]["bit_identical"]
    out["ok"] = bool(ok)
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2) + "\n")
        print(f"figures -> {a.json}")
    print("OK" if ok else "MISMATCH")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
