"""Hosting pythonfmu FMUs, in one place: the contract of the native front that loads Python
by itself (HOST_FILE, INNER_SUFFIX; loader.c, which models/build.py compiles into every
pythonfmu FMU), the interpreter running cosim as such a host (this_python_host, check_imports)
and the pystart preload library a plain C host loads first (pystart.c, pystart_library);
`cosim doctor` (cosim/doctor.py) diagnoses FMUs with these facts."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from ..errors import BadInput, Issue

HERE = Path(__file__).resolve().parent
LOADER_C = HERE / "loader.c"      # the native front (compiled by models/build.py)
PYSTART_C = HERE / "pystart.c"    # the preload library for plain C hosts

# The contract of a native front that loads Python by itself (LOADER_C, the front of the
# project's pythonfmu FMUs, follows it): beside binaries/<platform>/<id>.so, pythonfmu's own
# binary as <id>.pythonfmu.so, and HOST_FILE with lines libpython=, pythonhome=, pythonpath= and
# override_env= (the environment variable that, when set, names another libpython).
HOST_FILE = "resources/python_host.txt"
INNER_SUFFIX = ".pythonfmu.so"


def parse_host_file(text: str) -> dict[str, str]:
    out = {}
    for line in text.splitlines():
        k, eq, v = line.partition("=")
        if eq:
            out[k.strip()] = v.strip()
    return out


def python_version_of(libpython: str) -> str | None:
    m = re.search(r"libpython(\d+\.\d+)", os.path.basename(libpython))
    return m.group(1) if m else None


def this_python_host() -> dict[str, str]:
    """libpython, home and site-packages of the interpreter running cosim."""
    import sysconfig

    lib = ""
    if sysconfig.get_config_var("Py_ENABLE_SHARED"):
        lib = os.path.join(sysconfig.get_config_var("LIBDIR") or "",
                           sysconfig.get_config_var("INSTSONAME")
                           or sysconfig.get_config_var("LDLIBRARY") or "")
    paths = sysconfig.get_paths()
    site = os.pathsep.join(dict.fromkeys([paths["purelib"], paths["platlib"]]))
    return {"libpython": lib, "pythonhome": sys.base_prefix, "pythonpath": site}


def check_imports(host: dict[str, str], packages: list[str]) -> dict[str, str | None]:
    """package -> version (or "" if it has none) when the recorded Python imports it with
    that PYTHONHOME/PYTHONPATH, None when it cannot; {} when no interpreter is found."""
    ver = python_version_of(host.get("libpython", "")) or ""
    home = host.get("pythonhome", "")
    exe = None
    for cand in (f"python{ver}", "python3") if ver else ("python3",):
        p = Path(home) / "bin" / cand
        if p.is_file() and os.access(p, os.X_OK):
            exe = str(p)
            break
    if exe is None or not packages:
        return {}
    code = ("import importlib, json, sys\nout = {}\nfor n in sys.argv[1:]:\n"
            "    try:\n        m = importlib.import_module(n)\n"
            "        out[n] = str(getattr(m, '__version__', ''))\n"
            "    except Exception:\n        out[n] = None\nprint(json.dumps(out))\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONHOME", "PYTHONPATH")}
    env.update({"PYTHONHOME": home, "PYTHONPATH": host.get("pythonpath", ""),
                "PYTHONNOUSERSITE": "1"})
    try:
        res = subprocess.run([exe, "-s", "-c", code, *packages], env=env,
                             capture_output=True, text=True, timeout=120)
        return json.loads(res.stdout.strip().splitlines()[-1])
    except (OSError, ValueError, IndexError, subprocess.TimeoutExpired):
        return {}


def pystart_library(libpython: str) -> Path | None:
    """pystart.c (beside this file) built against `libpython` (cached under ~/.cache/cosim),
    or None when there is no C compiler."""
    import hashlib

    src = PYSTART_C
    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None or not sys.platform.startswith("linux"):
        return None
    key = hashlib.sha256(src.read_bytes() + libpython.encode()).hexdigest()[:16]
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "cosim"
    out = cache / f"pystart-{key}.so"
    if out.is_file():
        return out
    cache.mkdir(parents=True, exist_ok=True)
    lib = Path(libpython)
    tmp = out.with_name(out.name + f".{os.getpid()}.part")
    cmd = [gcc, "-shared", "-fPIC", "-O2", str(src), "-o", str(tmp), "-Wl,--no-as-needed",
           f"-L{lib.parent}", f"-l:{lib.name}", f"-Wl,-rpath,{lib.parent}"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise BadInput(Issue(f"building {src} against {libpython} failed:\n{res.stderr}"))
    os.replace(tmp, out)
    return out


__all__ = ["HOST_FILE", "INNER_SUFFIX", "LOADER_C", "PYSTART_C", "parse_host_file",
           "python_version_of", "this_python_host", "check_imports", "pystart_library"]
