"""What a host needs to run an FMU: `cosim doctor`.

For each FMU: its binary for this platform (ELF NEEDED entries, whether they resolve,
whether it uses the Python C API without linking libpython), whether it embeds Python
(pythonfmu: resources/slavemodule.txt), whether a native front loads Python by itself
(resources/python_host.txt with libpython, pythonhome, pythonpath beside a
binaries/<platform>/<id>.pythonfmu.so), which packages the Python code in its resources
imports and whether the recorded Python can import them.

Generic: nothing here knows a particular model; the facts come from the FMU file.
"""

from __future__ import annotations

import ast
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from .errors import BadInput, Issue
from .modeldesc import FmuReadError, read_model_info
from .pyhost import (
    HOST_FILE,
    INNER_SUFFIX,
    check_imports,
    parse_host_file,
    pystart_library,
    python_version_of,
    this_python_host,
)

KIND_NATIVE = "native"  # plain compiled FMU, no Python
KIND_PYTHONFMU = "pythonfmu"  # pythonfmu's binary: needs Python in the process
KIND_SELF_LOADING = "self-loading"  # native front that loads Python by itself
KIND_LINKS_PYTHON = "links-libpython"  # binary linked against libpython (NEEDED)


# ---------------------------------------------------------------------------------------------
# ELF

@dataclass
class ElfInfo:
    needed: list[str]
    runpath: list[str]
    undefined: list[str]  # undefined dynamic symbols

    @property
    def python_api(self) -> list[str]:
        return [s for s in self.undefined if re.match(r"^_?Py", s)]


def read_elf(data: bytes) -> ElfInfo:
    """DT_NEEDED, DT_RUNPATH/RPATH and undefined dynamic symbols of an ELF64 LE object."""
    if data[:4] != b"\x7fELF":
        raise ValueError("not an ELF file")
    if data[4] != 2 or data[5] != 1:
        raise ValueError("only 64-bit little-endian ELF is supported")
    shoff, = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", data, 0x3A)
    sections = [struct.unpack_from("<IIQQQQIIQQ", data, shoff + i * shentsize)
                for i in range(shnum)]

    def strtab(idx, off):
        base = sections[idx][4]
        end = data.index(b"\0", base + off)
        return data[base + off:end].decode("utf-8", "replace")

    needed, runpath, undefined = [], [], []
    for _name, stype, _fl, _addr, off, size, link, _info, _al, entsize in sections:
        if stype == 6:  # SHT_DYNAMIC
            for j in range(size // 16):
                tag, val = struct.unpack_from("<qQ", data, off + 16 * j)
                if tag == 0:
                    break
                if tag == 1:
                    needed.append(strtab(link, val))
                elif tag in (15, 29):
                    runpath += strtab(link, val).split(":")
        elif stype == 11:  # SHT_DYNSYM
            for j in range(1, size // (entsize or 24)):
                st_name, _st_info, _other, shndx, _v, _s = struct.unpack_from(
                    "<IBBHQQ", data, off + j * (entsize or 24))
                if shndx == 0 and st_name:
                    undefined.append(strtab(link, st_name))
    return ElfInfo(needed, runpath, undefined)


def unresolved_libraries(so_bytes: bytes) -> list[str] | None:
    """NEEDED libraries `ldd` cannot find (None when ldd is unavailable)."""
    ldd = shutil.which("ldd")
    if ldd is None:
        return None
    with tempfile.NamedTemporaryFile(suffix=".so") as f:
        f.write(so_bytes)
        f.flush()
        res = subprocess.run([ldd, f.name], capture_output=True, text=True)
    return [ln.split("=>")[0].strip() for ln in res.stdout.splitlines() if "not found" in ln]


# ---------------------------------------------------------------------------------------------
# Python in an FMU

def imported_packages(z: zipfile.ZipFile) -> list[str]:
    """Top-level modules the Python files under resources/ import that are neither in the
    standard library nor shipped in resources/ themselves."""
    names = [n for n in z.namelist() if n.startswith("resources/")]
    shipped = set()
    for n in names:
        rel = n[len("resources/"):]
        if not rel:
            continue
        top = rel.split("/")[0]
        shipped.add(top[:-3] if top.endswith(".py") else top)
    found: set[str] = set()
    for n in names:
        if not n.endswith(".py"):
            continue
        try:
            tree = ast.parse(z.read(n).decode("utf-8", "replace"))
        except SyntaxError:
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    std = set(getattr(sys, "stdlib_module_names", ())) | {"__future__"}
    return sorted(m for m in found if m not in std and m not in shipped)


# ---------------------------------------------------------------------------------------------
@dataclass
class Check:
    what: str
    ok: bool | None  # None: could not be checked
    detail: str = ""


@dataclass
class Diagnosis:
    fmu: Path
    model_name: str
    generation_tool: str | None
    binary: str
    kind: str
    elf: ElfInfo | None
    host: dict[str, str]  # libpython, pythonhome, pythonpath (empty when no Python)
    host_source: str  # where host came from
    packages: list[str]
    checks: list[Check] = field(default_factory=list)

    @property
    def needs_python(self) -> bool:
        return self.kind in (KIND_PYTHONFMU, KIND_SELF_LOADING, KIND_LINKS_PYTHON)

    @property
    def ok(self) -> bool:
        return all(c.ok is not False for c in self.checks)

    def host_env(self) -> dict[str, str]:
        """Environment a non-Python host needs for this FMU (empty: none)."""
        if self.kind != KIND_PYTHONFMU:
            return {}
        lib = self.host.get("libpython", "")
        shim = pystart_library(lib) if lib else None
        env = {"LD_PRELOAD": str(shim) if shim else lib}
        if self.host.get("pythonhome"):
            env["PYTHONHOME"] = self.host["pythonhome"]
        if self.host.get("pythonpath"):
            env["PYTHONPATH"] = self.host["pythonpath"]
        return env


def diagnose(path: str | os.PathLike) -> Diagnosis:
    """Inspect one FMU; raise BadInput when it is missing or not an FMU."""
    path = Path(path)
    try:
        info = read_model_info(path)
    except FmuReadError as e:
        raise BadInput(Issue(str(e), file=str(path))) from None
    ident = info.model_identifier
    binary = info.binary     # binaries/<platform>/ (FMI 2) or binaries/<arch-os>/ (FMI 3)
    inner_name = f"{binary.rsplit('/', 1)[0]}/{ident}{INNER_SUFFIX}"
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        so = z.read(binary)
        inner = z.read(inner_name) if inner_name in names else None
        host_text = z.read(HOST_FILE).decode("utf-8", "replace") if HOST_FILE in names else None
        embeds_python = "resources/slavemodule.txt" in names
        packages = imported_packages(z) if embeds_python else []
    elf = None
    checks: list[Check] = []
    try:
        elf = read_elf(so)
    except (ValueError, struct.error) as e:
        checks.append(Check("binary is a readable ELF shared library", False, str(e)))
    links_python = bool(elf and any(n.startswith("libpython") for n in elf.needed))
    if inner is not None and host_text is not None:
        kind = KIND_SELF_LOADING
    elif links_python:
        kind = KIND_LINKS_PYTHON
    elif embeds_python or (elf and elf.python_api):
        kind = KIND_PYTHONFMU
    else:
        kind = KIND_NATIVE
    if host_text is not None:
        host, source = parse_host_file(host_text), HOST_FILE
    elif kind in (KIND_PYTHONFMU, KIND_LINKS_PYTHON):
        host = this_python_host()
        source = (f"not recorded in the FMU: the interpreter running cosim ({sys.executable});"
                  " the FMU's Python code needs the packages below there")
    else:
        host, source = {}, ""
    override = host.get("override_env")
    if override and os.environ.get(override) and kind == KIND_SELF_LOADING:
        host = dict(host, libpython=os.environ[override])
        source += f" (libpython overridden by ${override})"
    d = Diagnosis(path, info.model_name, info.generation_tool, binary, kind, elf, host, source,
                  packages, checks)
    for label, blob in ((binary, so), (inner_name, inner)):
        if blob is None:
            continue
        missing = unresolved_libraries(blob)
        if missing is None:
            d.checks.append(Check(f"libraries {label} needs resolve", None, "no ldd"))
        else:
            d.checks.append(Check(f"libraries {label} needs resolve", not missing,
                                  "missing: " + ", ".join(missing) if missing else ""))
    if d.needs_python:
        lib = host.get("libpython", "")
        if not lib:
            d.checks.append(Check("a shared libpython", False,
                                  "the Python recorded has no shared libpython (built without "
                                  "--enable-shared): non-Python hosts cannot run this FMU"))
        else:
            d.checks.append(Check(f"libpython {lib}", Path(lib).is_file(),
                                  "" if Path(lib).is_file() else "no such file"))
        home = host.get("pythonhome", "")
        ver = python_version_of(lib)
        if home:
            stdlib = Path(home) / "lib" / f"python{ver}" / "os.py" if ver else None
            ok = stdlib.is_file() if stdlib else Path(home).is_dir()
            d.checks.append(Check(f"PYTHONHOME {home}", ok,
                                  f"standard library at {stdlib.parent}" if ok and stdlib
                                  else ("" if ok else f"no standard library at "
                                        f"{stdlib.parent if stdlib else home}")))
        for p in filter(None, host.get("pythonpath", "").split(os.pathsep)):
            d.checks.append(Check(f"PYTHONPATH entry {p}", Path(p).is_dir(),
                                  "" if Path(p).is_dir() else "no such directory"))
        if packages:
            found = check_imports(host, packages)
            for pkg in packages:
                if not found:
                    d.checks.append(Check(f"package {pkg}", None,
                                          "no interpreter found in PYTHONHOME to try it"))
                else:
                    v = found.get(pkg)
                    d.checks.append(Check(f"package {pkg}", v is not None,
                                          (f"imports ({pkg} {v})" if v else "imports")
                                          if v is not None else
                                          "cannot be imported with that PYTHONHOME/PYTHONPATH"))
    return d


KIND_TEXT = {
    KIND_NATIVE: "compiled FMU without Python: any FMI host of its version runs it",
    KIND_SELF_LOADING: "native front in front of pythonfmu: it loads Python by itself in a "
                       "host without Python",
    KIND_PYTHONFMU: "pythonfmu binary: uses the Python C API but does not link libpython",
    KIND_LINKS_PYTHON: "binary linked against libpython",
}


def _mark(ok):
    return {True: "ok", False: "MISSING", None: "unchecked"}[ok]


def report(d: Diagnosis) -> str:
    lines = [f"{d.fmu}: {d.model_name} (generated by {d.generation_tool or 'unknown tool'})",
             f"  binary: {d.binary}: {KIND_TEXT[d.kind]}"]
    if d.elf is not None:
        lines.append(f"    needs: {', '.join(d.elf.needed) or '(nothing)'}")
        if d.elf.python_api:
            lines.append(f"    undefined Python C-API symbols: {len(d.elf.python_api)} "
                         f"(e.g. {', '.join(d.elf.python_api[:3])})")
    if d.needs_python:
        lines.append(f"  Python ({d.host_source}):")
        for k in ("libpython", "pythonhome", "pythonpath"):
            lines.append(f"    {k} = {d.host.get(k, '')}")
        if d.packages:
            lines.append(f"    packages its code imports: {', '.join(d.packages)}")
    lines.append("  checks:")
    for c in d.checks:
        lines.append(f"    [{_mark(c.ok)}] {c.what}" + (f": {c.detail}" if c.detail else ""))
    lines.append("  a Python host (fmpy, cosim): " + (
        "nothing needed" if d.kind == KIND_NATIVE else
        "Python is already there; its packages must include the ones above"))
    if d.kind == KIND_NATIVE:
        lines.append("  a non-Python host (ecos, Simulink, OpenModelica): nothing needed")
    elif d.kind == KIND_SELF_LOADING:
        lines.append("  a non-Python host (ecos, Simulink, OpenModelica): nothing needed; the "
                     "FMU loads the libpython above with global scope and sets PYTHONHOME and "
                     "PYTHONPATH unless the environment sets them" + (
                         f" (override the library with ${d.host['override_env']})"
                         if d.host.get("override_env") else ""))
    elif d.kind == KIND_LINKS_PYTHON:
        lines.append("  a non-Python host: the libpython above on the library path, and "
                     "PYTHONHOME / PYTHONPATH as above")
    else:
        env = d.host_env()
        lines.append("  a non-Python host (ecos, Simulink, OpenModelica): libpython loaded "
                     "with global symbol scope before the FMU, Python started before pythonfmu "
                     "starts it (else the host may crash on exit), PYTHONHOME / PYTHONPATH; "
                     "cosim's pystart library (cosim/pyhost/pystart.c, built on demand, links "
                     "the libpython above) does the first two when preloaded:")
        lines.append("    env " + " ".join(f"{k}={v}" for k, v in env.items()) + " HOST ...")
        lines.append("    or: cosim doctor FMU... --exec HOST ...")
    lines.append("  verdict: " + ("ready" if d.ok else "NOT READY (see MISSING above)"))
    return "\n".join(lines)


def diagnose_all(paths) -> list[Diagnosis]:
    """Diagnose FMU files; an .ssp stands for the FMUs it carries (its source attributes)."""
    out = []
    for p in map(Path, paths):
        if p.suffix.lower() != ".ssp":
            out.append(diagnose(p))
            continue
        if not p.is_file():
            raise BadInput(Issue("SSP file not found", file=str(p)))
        try:
            with zipfile.ZipFile(p) as z:
                ssd = z.read("SystemStructure.ssd").decode("utf-8", "replace")
                sources = sorted(set(re.findall(r'source="([^"]+\.fmu)"', ssd)))
                with tempfile.TemporaryDirectory(prefix="cosim-doctor-") as tmp:
                    for src in sources:
                        f = Path(tmp) / Path(src).name
                        f.write_bytes(z.read(src))
                        d = diagnose(f)
                        d.fmu = Path(f"{p}!{src}")
                        out.append(d)
        except (zipfile.BadZipFile, KeyError, OSError) as e:
            raise BadInput(Issue(f"not a readable SSP package: {e}", file=str(p))) from None
    return out


def combined_env(diags: list[Diagnosis]) -> dict[str, str]:
    """One environment for a host that loads all these FMUs; BadInput if they disagree."""
    env: dict[str, str] = {}
    issues = []
    for d in diags:
        for k, v in d.host_env().items():
            if k in env and env[k] != v:
                issues.append(Issue(f"{k}: {v!r} differs from {env[k]!r} needed by another "
                                    f"FMU; one process can hold one Python", file=str(d.fmu)))
            env.setdefault(k, v)
    if issues:
        raise BadInput(issues)
    return env


__all__ = ["diagnose", "diagnose_all", "report", "combined_env", "read_elf", "imported_packages",
           "pystart_library", "Diagnosis"]
