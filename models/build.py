"""Build the project's FMUs into fmus/: pythonfmu, then a standard-clean model description.

For each model script in models/ (one FMU each) this
  1. runs pythonfmu's builder with src/maglev and the shared glue as resources, so the FMU
     runs with the project not installed (a Python with numpy, scipy and pythonfmu's
     runtime is enough);
  2. rewrites modelDescription.xml: SI units (UnitDefinitions) and descriptions on every
     variable, each choice parameter (registered as an Integer: pythonfmu has no
     Enumeration) as an Enumeration of its type in TypeDefinitions, the ModelStructure
     with the declared dependencies (pythonfmu writes none, which FMI reads as every output
     depending on every input, and no InitialUnknowns), a GUID derived from the sources
     (same sources, same GUID);
  3. puts the native loader (cosim/pyhost/loader.c, compiled with gcc) in front of
     pythonfmu's Linux binary: it loads libpython into hosts that have none and reports
     fmi2Error (not pythonfmu's fmi2Fatal) for a Python exception such as a bad parameter;
  4. records the source hash inside the FMU, so a later build with unchanged sources
     skips it (idempotent).
"""

from __future__ import annotations

import hashlib
import io
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from cosim.pyhost import HOST_FILE, INNER_SUFFIX, LOADER_C  # the front's contract, once

ROOT = Path(__file__).resolve().parent.parent
MODELS_DIR = ROOT / "models"
MAGLEV_DIR = ROOT / "src" / "maglev"
NATIVE_DIR = MODELS_DIR / "native"
GLUE = [MODELS_DIR / "fmu_glue.py", MODELS_DIR / "interface.py"]
HASH_FILE = "resources/build_hash.txt"
OVERRIDE_ENV = "MAGLEV_LIBPYTHON"  # the loader reads it from the host file, doctor too
PLATFORM = "linux64"

# model name -> extra glue modules it needs besides fmu_glue.py and interface.py
MODELS = {
    "MaglevPlanarMotor": [],
    "PowerEstimator": [],
    "FalseGapController": ["controller_ports.py"],
    "DesiredGapController": ["controller_ports.py"],
    "ObserverController": [],
}

# SI units as FMI 2 BaseUnit exponents
UNITS = {
    "1": {}, "m": {"m": 1}, "rad": {"rad": 1}, "s": {"s": 1}, "kg": {"kg": 1},
    "A": {"A": 1}, "m/s": {"m": 1, "s": -1}, "rad/s": {"rad": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2}, "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2}, "W": {"kg": 1, "m": 2, "s": -3},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1}, "Ohm": {"kg": 1, "m": 2, "s": -3, "A": -2},
    "N/A": {"kg": 1, "m": 1, "s": -2, "A": -1}, "H": {"kg": 1, "m": 2, "s": -2, "A": -2},
    "kg.m2": {"kg": 1, "m": 2}, "1/s": {"s": -1},
    "K": {"K": 1}, "1/K": {"K": -1}, "K/s": {"K": 1, "s": -1}, "Hz": {"s": -1},
    "K/W": {"kg": -1, "m": -2, "s": 3, "K": 1}, "J/K": {"kg": 1, "m": 2, "s": -2, "K": -1},
}


class BuildError(RuntimeError):
    pass


def python_host_config() -> str:
    """What a host without Python needs to run this build's FMUs (resources/python_host.txt):
    the libpython of this interpreter, its home, and the site-packages holding numpy, scipy
    and pythonfmu."""
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    ldlib = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY") or ""
    libpython = os.path.join(libdir, ldlib) if sysconfig.get_config_var("Py_ENABLE_SHARED") \
        else ""
    paths = sysconfig.get_paths()
    site = os.pathsep.join(dict.fromkeys([paths["purelib"], paths["platlib"]]))
    return (f"libpython={libpython}\npythonhome={sys.base_prefix}\npythonpath={site}\n"
            f"override_env={OVERRIDE_ENV}\n")


def _sources(name: str) -> list[Path]:
    files = [MODELS_DIR / f"{name}.py", *GLUE, Path(__file__), LOADER_C]
    files += [MODELS_DIR / f for f in MODELS[name]]
    files += sorted(MAGLEV_DIR.rglob("*.py"))
    return files


def source_hash(name: str) -> str:
    import pythonfmu

    h = hashlib.sha256(f"pythonfmu {pythonfmu.__version__}\n{python_host_config()}".encode())
    for f in _sources(name):
        h.update(str(f.relative_to(ROOT)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def _model_meta(name: str) -> dict:
    """name -> (unit, description, min, max) of every variable, from the interface
    declaration."""
    from models.interface import INTERFACES

    return {v.name: (v.unit, v.description, v.min, v.max) for v in INTERFACES[name].variables}


def model_structure_fmi2(ms, iface, index: dict[str, int]) -> None:
    """FMI 2 <Outputs> and <InitialUnknowns> into the ModelStructure element `ms`: every
    output with the dependencies its declaration gives (interface.Interface.feedthrough,
    initial_dependencies) as ScalarVariable indices; index: name -> index (from 1)."""
    outputs = [v for v in iface.variables if v.causality == "output"]
    for tag, deps in (("Outputs", iface.feedthrough),
                      ("InitialUnknowns", iface.initial_dependencies)):
        el = ET.SubElement(ms, tag)
        for v in outputs:
            known = sorted(index[d.name] for d in deps(v))
            ET.SubElement(el, "Unknown", index=str(index[v.name]),
                          dependencies=" ".join(map(str, known)))


def type_definitions_fmi2(iface):
    """FMI 2 <TypeDefinitions>: a SimpleType with an <Enumeration> of Items per choice type
    the interface uses (interface.CHOICES), or None when it has no choice parameter."""
    used = list(dict.fromkeys(v.choice for v in iface.variables if v.choice))
    if not used:
        return None
    from models.interface import CHOICES

    el = ET.Element("TypeDefinitions")
    for name in used:
        enum = ET.SubElement(ET.SubElement(el, "SimpleType", name=name), "Enumeration")
        for k, item in enumerate(CHOICES[name], 1):
            ET.SubElement(enum, "Item", name=item, value=str(k))
    return el


def fix_model_description(xml: bytes, meta: dict, guid: str, iface) -> bytes:
    root = ET.fromstring(xml)
    root.set("guid", "{" + guid + "}")
    used = set()
    choices = {v.name: v.choice for v in iface.variables}
    for sv in root.iter("ScalarVariable"):
        name = sv.get("name")
        if name not in meta:
            raise BuildError(f"variable {name} has no unit/description entry")
        unit, description, lo, hi = meta[name]
        if description and not sv.get("description"):
            sv.set("description", description)
        real = sv.find("Real")
        if real is not None:
            if unit is None:
                raise BuildError(f"Real variable {name} has no unit")
            if unit not in UNITS:
                raise BuildError(f"variable {name}: unit {unit!r} not in UnitDefinitions")
            real.set("unit", unit)
            if lo is not None:      # the physical range (interface.RANGES), as the native XML
                real.set("min", f"{lo:.16g}")
                real.set("max", f"{hi:.16g}")
            used.add(unit)
        choice = choices[name]
        if choice:                  # registered as an Integer holding the item's value
            sv.find("Integer").tag = "Enumeration"
            sv.find("Enumeration").set("declaredType", choice)
    # UnitDefinitions right after CoSimulation, then TypeDefinitions (schema order)
    units = ET.Element("UnitDefinitions")
    for u in sorted(used):
        el = ET.SubElement(units, "Unit", name=u)
        ET.SubElement(el, "BaseUnit", {k: str(v) for k, v in UNITS[u].items()})
    cs = root.find("CoSimulation")
    root.insert(list(root).index(cs) + 1, units)
    types = type_definitions_fmi2(iface)
    if types is not None:
        root.insert(list(root).index(units) + 1, types)
    index = {sv.get("name"): i + 1 for i, sv in enumerate(root.iter("ScalarVariable"))}
    ms = root.find("ModelStructure")
    for old in list(ms):
        ms.remove(old)
    model_structure_fmi2(ms, iface, index)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def compile_loader(out: Path) -> Path | None:
    """gcc the native loader; None (with the reason logged by the caller) if it cannot."""
    import fmpy

    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None or not sys.platform.startswith("linux"):
        return None
    headers = Path(fmpy.__file__).parent / "c-code"
    cmd = [gcc, "-shared", "-fPIC", "-O2", "-Wall", "-Wno-format-truncation", f"-I{headers}",
           f'-DHOST_FILE_NAME="{Path(HOST_FILE).name}"', f'-DINNER_SUFFIX="{INNER_SUFFIX}"',
           str(LOADER_C), "-o", str(out), "-ldl", "-lpthread",
           "-Wl,-z,nodelete"]  # never unmapped: pythonfmu objects keep its logger
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise BuildError(f"compiling {LOADER_C} failed:\n{res.stderr}")
    return out


def recorded_hash(fmu: Path, hash_file: str = HASH_FILE) -> str | None:
    """The source hash a build recorded inside an FMU (None: no FMU or no record)."""
    try:
        with zipfile.ZipFile(fmu) as z:
            return z.read(hash_file).decode().strip()
    except (OSError, KeyError, zipfile.BadZipFile):
        return None


def build_one(name: str, dest: Path, force: bool = False, log=print,
              loader: Path | None = None) -> Path:
    from pythonfmu.builder import FmuBuilder

    dest.mkdir(parents=True, exist_ok=True)
    target = dest / f"{name}.fmu"
    digest = source_hash(name)
    if not force and target.exists() and recorded_hash(target) == digest:
        log(f"{target}: up to date")
        return target
    with tempfile.TemporaryDirectory(prefix="maglev_build_") as tmp:
        tmp = Path(tmp)
        stage = tmp / "maglev"
        shutil.copytree(MAGLEV_DIR, stage, ignore=shutil.ignore_patterns("__pycache__"))
        extra = GLUE + [MODELS_DIR / f for f in MODELS[name]]
        raw = FmuBuilder.build_FMU(MODELS_DIR / f"{name}.py", dest=tmp / "raw",
                                   project_files=[stage, *extra])
        from models.interface import INTERFACES

        meta = _model_meta(name)
        guid = str(uuid.uuid5(uuid.NAMESPACE_URL, f"maglev-cosim/{name}/{digest}"))
        out = io.BytesIO()
        binary = f"binaries/{PLATFORM}/{name}.so"
        with zipfile.ZipFile(raw) as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                data = zin.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = fix_model_description(data, meta, guid, INTERFACES[name])
                if item.filename == binary and loader is not None:
                    zout.writestr(f"binaries/{PLATFORM}/{name}{INNER_SUFFIX}", data)
                    data = loader.read_bytes()
                zout.writestr(item, data)
            zout.writestr(HASH_FILE, digest + "\n")
            zout.writestr(HOST_FILE, python_host_config())
        partial = target.with_suffix(".fmu.part")
        partial.write_bytes(out.getvalue())
        os.replace(partial, target)       # never leave a half-written FMU behind
    log(f"{target}: built")
    return target


def build_all(dest: Path | str = ROOT / "fmus", force: bool = False, log=print) -> list[Path]:
    """Build every model into `dest`; unchanged ones are skipped unless `force`."""
    with tempfile.TemporaryDirectory(prefix="maglev_loader_") as tmp:
        loader = compile_loader(Path(tmp) / "loader.so")
        if loader is None:
            log("warning: no C compiler: the FMUs keep pythonfmu's own binary (Python hosts "
                "only; Python exceptions reported as fmi2Fatal)")
        return [build_one(name, Path(dest), force=force, log=log, loader=loader)
                for name in MODELS]
