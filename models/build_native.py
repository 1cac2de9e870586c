"""Build the native flavour of the five FMUs: Python-free C, sources inside, linux64 + win64.

For each model of models/interface.py (the declaration both flavours are built from) this
  1. writes variables.h (value references, start values, groups) from the declaration;
  2. compiles the model file (models/native/<Model>.c), the physics it needs
     (models/native/src, the C mirror of src/maglev) and the FMI 2 glue written once
     (models/native/fmi2) with the system C compiler (binaries/linux64/<Model>.so) and with
     mingw-w64 (binaries/win64/<Model>.dll), strict C99 with warnings as errors;
  3. writes modelDescription.xml: the pythonfmu flavour's interface variable for variable
     (names, value references, causalities, variabilities, units, descriptions, starts,
     default experiment), with its own GUID and generation tool, canGetAndSetFMUstate, and
     the <SourceFiles> a tool compiles when it builds the FMU from source;
  4. zips sources/ (flat: every .c and .h the model needs, not the FMI headers, which the
     importing tool provides) and documentation/build.txt with the command to compile them.
Unchanged sources skip the build (the hash is recorded in the FMU).

With fmi_version=3 the same model files are compiled with the FMI 3.0 glue
(models/native/fmi3) into FMI 3.0 co-simulation FMUs (fmus/native3/): an FMI 3
modelDescription.xml of the same interface (model_description_fmi3),
sources/buildDescription.xml, binaries/x86_64-linux/<Model>.so and
binaries/x86_64-windows/<Model>.dll. The FMI 2 path is untouched by it.
"""

from __future__ import annotations

import hashlib
import io
import os
import shutil
import subprocess
import tempfile
import textwrap
import uuid
import zipfile
from pathlib import Path
from typing import NamedTuple
from xml.etree import ElementTree as ET

from maglev.params import PAPER
from models.build import (
    UNITS,
    BuildError,
    model_structure_fmi2,
    recorded_hash,
    type_definitions_fmi2,
)
from models.interface import AUTHOR, CHOICES, INTERFACES, Interface, Variable, range_unit

ROOT = Path(__file__).resolve().parent.parent
NATIVE = ROOT / "models" / "native"
PHYSICS = NATIVE / "src"
GLUE = NATIVE / "fmi2"
CORE = NATIVE / "glue"      # the glue's core, for FMI 2 and 3, and model.h
HASH_FILE = "documentation/build_hash.txt"
GENERATION_TOOL = "maglev-cosim native build (C99, FMI 2 glue of models/native/fmi2)"
DEST = ROOT / "fmus" / "native"
GLUE3 = NATIVE / "fmi3"
GENERATION_TOOL3 = "maglev-cosim native build (C99, FMI 3 glue of models/native/fmi3)"
DEST3 = ROOT / "fmus" / "native3"
PLATFORMS3 = {"linux64": "x86_64-linux", "win64": "x86_64-windows"}   # FMI 3 binary folders

# the physics files each model needs besides its own file and the glue
PHYSICS_FILES = {
    "MaglevPlanarMotor": ["params.c", "noise.c", "wrench.c", "dynamics.c", "electrics.c",
                          "thermal.c", "domain.c", "plant.c", "power.c", "../ranges.c"],
    "PowerEstimator": ["params.c", "noise.c", "power.c", "../ranges.c"],
    "FalseGapController": ["params.c", "commutation.c", "strategy.c", "limits.c",
                           "controller.c", "../controller_ports.c", "../ranges.c"],
    "DesiredGapController": ["params.c", "commutation.c", "strategy.c", "limits.c",
                             "controller.c", "../controller_ports.c", "../ranges.c"],
    "ObserverController": ["params.c", "noise.c", "commutation.c", "limits.c", "observer.c",
                           "../ranges.c"],
}
# values a model needs that are not its FMI variables (one source: maglev.params)
CONSTANTS = {"MaglevPlanarMotor": {"PAPER_K2": PAPER.K2, "PAPER_K3": PAPER.K3}}

WARNINGS = ["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror"]
# -ffp-contract=off: no fused multiply-add, so every compiler rounds as src/maglev does
OPTIMISE = ["-O2", "-ffp-contract=off"]
COMPILERS = {  # platform -> (compiler names to try, flags, binary suffix)
    "linux64": (["gcc", "cc"], ["-fPIC", "-fvisibility=hidden"], ".so"),
    "win64": (["x86_64-w64-mingw32-gcc"], ["-static-libgcc"], ".dll"),
}
BUILD_COMMAND = ("cc -std=c99 -O2 -ffp-contract=off -shared -fPIC -I<FMI {v} headers> "
                 "-Isources sources/*.c -o {name}.so -lm")


def fmi_headers() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def xml_start(v: Variable) -> str:
    """The start attribute as pythonfmu writes it (so both flavours' XML agree)."""
    if v.type == "Real":
        text = f"{v.start:.16g}"
        return text if float(text) == v.start else repr(v.start)
    if v.type == "Boolean":
        return "true" if v.start else "false"
    return str(v.start_value)       # an Enumeration: its item's value


def range_attributes(v: Variable) -> dict[str, str]:
    """min and max of a ranged Real (interface.RANGES), as pythonfmu writes numbers."""
    if v.min is None:
        return {}
    return {"min": f"{v.min:.16g}", "max": f"{v.max:.16g}"}


def variables_header(iface: Interface, guid: str) -> str:
    """variables.h: what models/native/glue/model.h says it holds."""
    vs = iface.variables
    strings = [v for v in vs if v.type == "String"]
    lines = [f"/* generated by models/build_native.py from models/interface.py: {iface.name} */",
             "#ifndef VARIABLES_H", "#define VARIABLES_H", "",
             f"#define MODEL_IDENTIFIER_STRING {_c_string(iface.name)}",
             f"#define MODEL_GUID {_c_string(guid)}",
             f"#define N_VARIABLES {len(vs)}", f"#define N_STRINGS {len(strings)}", ""]
    lines += [f"#define VR_{v.name} {vr}" for vr, v in enumerate(vs)]
    lines += [f"#define SLOT_{v.name} {j}" for j, v in enumerate(strings)]
    for g, members in iface.groups().items():
        first = vs.index(members[0])
        if [vs.index(m) for m in members] != list(range(first, first + len(members))):
            raise BuildError(f"{iface.name}: group {g} is not consecutive")
        lines += [f"#define GROUP_{g} {first}", f"#define GROUP_{g}_SIZE {len(members)}"]
    for name, value in CONSTANTS.get(iface.name, {}).items():
        lines.append(f"#define {name} ({value!r})")
    # an Enumeration is an Integer to the glue (FMI 2 sets it with fmi2SetInteger; FMI 3's
    # fmi3SetInt64 goes to the same int)
    types = {"Real": "TYPE_REAL", "Integer": "TYPE_INTEGER", "Enumeration": "TYPE_INTEGER",
             "Boolean": "TYPE_BOOLEAN", "String": "TYPE_STRING"}
    lines += choices_header(iface)
    lines += ["", "static const VariableInfo VARIABLES[N_VARIABLES] = {"]
    for v in vs:
        real = repr(float(v.start)) if v.type == "Real" else "0.0"
        integer = str(int(v.start_value)) if v.type in ("Integer", "Boolean", "Enumeration") \
            else "0"
        string = _c_string(v.start) if v.type == "String" else "NULL"
        slot = strings.index(v) if v.type == "String" else -1
        lines.append(f"    {{{_c_string(v.name)}, {types[v.type]}, "
                     f"CAUSALITY_{v.causality.upper()}, {real}, {integer}, {string}, {slot}}},")
    lines += ["};"]
    ranged = [(vr, v) for vr, v in enumerate(vs) if v.min is not None]
    lines += ["", f"#define N_RANGES {len(ranged)}",
              f"static const RangeInfo RANGES[{max(len(ranged), 1)}] = {{"]
    lines += [f"    {{{vr}, {v.min!r}, {v.max!r}, {_c_string(range_unit(v))}}},"
              for vr, v in ranged] or ["    {-1, 0.0, 0.0, \"\"},"]
    lines += ["};", "", "#endif", ""]
    return "\n".join(lines)


def choices_header(iface: Interface) -> list[str]:
    """variables.h's choice parameters (FMI Enumerations, read as ints): per choice the item
    names by value (ITEMS_<name>[value - 1]), CHOICE_NAME(v, name) the name of its value, and
    the CHOICES table ranges.c checks the values against (a value not 1 .. n is refused at
    initialisation, as interface.choice_error says)."""
    choices = [(vr, v) for vr, v in enumerate(iface.variables) if v.choice]
    lines = [""]
    for _, v in choices:
        names = ", ".join(_c_string(n) for n in v.items)
        lines.append(f"static const char *const ITEMS_{v.name}[{len(v.items)}] = {{{names}}};")
    lines += ["#define CHOICE_NAME(v, name) (ITEMS_##name[(v)->i[VR_##name] - 1])",
              "typedef struct { int vr; int n; const char *const *items; } ChoiceInfo;",
              f"#define N_CHOICES {len(choices)}",
              f"static const ChoiceInfo CHOICES[{max(len(choices), 1)}] = {{"]
    lines += [f"    {{{vr}, {len(v.items)}, ITEMS_{v.name}}}," for vr, v in choices] \
        or ["    {-1, 0, NULL},"]
    return lines + ["};"]


def insert_after(root, tag: str, el) -> None:
    """Put `el` (if any) right after root's child `tag` (the schemas' element order)."""
    if el is not None:
        root.insert(list(root).index(root.find(tag)) + 1, el)


def common_elements(root, iface: Interface, prefix: str, extra_units=frozenset()) -> None:
    """UnitDefinitions, LogCategories and DefaultExperiment: the same in FMI 2 and 3."""
    units = ET.SubElement(root, "UnitDefinitions")
    for u in sorted({v.unit for v in iface.variables if v.type == "Real"} | set(extra_units)):
        if u not in UNITS:
            raise BuildError(f"{iface.name}: unit {u!r} not in UnitDefinitions")
        ET.SubElement(ET.SubElement(units, "Unit", name=u), "BaseUnit",
                      {k: str(e) for k, e in UNITS[u].items()})
    cats = ET.SubElement(root, "LogCategories")
    for name in ("Warning", "Discard", "Error", "Fatal"):
        ET.SubElement(cats, "Category", name=f"logStatus{name}",
                      description=f"Log messages with {prefix}{name} status.")
    ET.SubElement(cats, "Category", name="logAll", description="Log all messages.")
    ET.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime=str(iface.stop_time),
                  stepSize=str(iface.step_size))


def model_description(iface: Interface, guid: str, sources: list[str]) -> bytes:
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": iface.name, "guid": guid,
        "generationTool": GENERATION_TOOL, "variableNamingConvention": "structured",
        "description": iface.description, "author": AUTHOR})
    cs = ET.SubElement(root, "CoSimulation", {
        "needsExecutionTool": "false", "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "false", "canBeInstantiatedOnlyOncePerProcess": "false",
        "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
        "modelIdentifier": iface.name, "canNotUseMemoryManagementFunctions": "true"})
    files = ET.SubElement(cs, "SourceFiles")
    for f in sources:
        ET.SubElement(files, "File", name=f)
    common_elements(root, iface, "fmi2")
    insert_after(root, "UnitDefinitions", type_definitions_fmi2(iface))
    mv = ET.SubElement(root, "ModelVariables")
    for vr, v in enumerate(iface.variables):
        sv = ET.SubElement(mv, "ScalarVariable", {
            "name": v.name, "valueReference": str(vr), "description": v.description,
            "causality": v.causality, "variability": v.variability})
        attrs = {}
        if v.causality != "output":
            attrs["start"] = xml_start(v)
        if v.type == "Real":
            attrs["unit"] = v.unit
            attrs.update(range_attributes(v))
        if v.choice:
            attrs["declaredType"] = v.choice
        ET.SubElement(sv, v.type, attrs)
    model_structure_fmi2(ET.SubElement(root, "ModelStructure"), iface,
                         {v.name: vr + 1 for vr, v in enumerate(iface.variables)})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def source_files(name: str, fmi_version: int = 2) -> list[Path]:
    """The .c files of one FMU, then every header they may include."""
    glue = GLUE / "fmi2_glue.c" if fmi_version == 2 else GLUE3 / "fmi3_glue.c"
    c_files = [NATIVE / f"{name}.c", glue, CORE / "core.c"]
    c_files += [(PHYSICS / f).resolve() for f in PHYSICS_FILES[name]]
    headers = sorted(PHYSICS.glob("*.h")) + [CORE / "model.h", CORE / "core.h"]
    if any("controller_ports" in f for f in PHYSICS_FILES[name]):
        headers.append(NATIVE / "controller_ports.h")
    headers.append(NATIVE / "ranges.h")
    return c_files + headers


def find_compiler(platform: str) -> str | None:
    names, _, _ = COMPILERS[platform]
    return next((p for p in map(shutil.which, names) if p), None)


def source_hash(name: str, fmi_version: int = 2) -> str:
    h = hashlib.sha256()
    if fmi_version != 2:
        h.update(f"fmi{fmi_version}".encode())
    for f in [*source_files(name, fmi_version), Path(__file__), ROOT / "models" / "interface.py",
              ROOT / "src" / "maglev" / "params.py"]:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    for platform in COMPILERS:
        cc = find_compiler(platform)
        h.update(f"{platform}={cc}".encode())
    return h.hexdigest()


def compile_sources(src_dir: Path, out: Path, platform: str, extra: list[str] = ()) -> None:
    """Compile every .c of src_dir (flat, as in the FMU's sources/) into one shared library."""
    cc = find_compiler(platform)
    if cc is None:
        raise BuildError(f"no compiler for {platform}: {' or '.join(COMPILERS[platform][0])}")
    _, flags, _ = COMPILERS[platform]
    cmd = [cc, *WARNINGS, *OPTIMISE, "-shared", *flags, f"-I{src_dir}", f"-I{fmi_headers()}",
           *extra, *sorted(str(p) for p in src_dir.glob("*.c")), "-o", str(out), "-lm"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise BuildError(f"{platform} compile failed:\n{' '.join(cmd)}\n{res.stderr}")


def build_one(name: str, dest: Path, force: bool = False, log=print,
              fmi_version: int = 2) -> Path:
    """One native FMU of FMI version 2 or 3: the model file unchanged, with that glue."""
    fl = flavour(fmi_version)
    iface = INTERFACES[name]
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    target = dest / f"{name}.fmu"
    digest = source_hash(name, fmi_version)
    if not force and target.exists() and recorded_hash(target, HASH_FILE) == digest:
        log(f"{target}: up to date")
        return target
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"{fl.guid_space}/{name}/{digest}")) + "}"
    with tempfile.TemporaryDirectory(prefix=f"maglev_native{fmi_version}_{name}_") as tmp:
        src = Path(tmp) / "sources"
        src.mkdir()
        for f in source_files(name, fmi_version):
            shutil.copyfile(f, src / f.name)
        (src / "variables.h").write_text(variables_header(iface, guid))
        binaries = {}
        for platform, (_, _, suffix) in COMPILERS.items():
            if find_compiler(platform) is None:
                log(f"warning: {name}: no {COMPILERS[platform][0][0]}: no {platform} binary")
                continue
            out = Path(tmp) / f"{name}{suffix}"
            compile_sources(src, out, platform)
            binaries[f"binaries/{fl.platforms[platform]}/{name}{suffix}"] = out
        sources = sorted(p.name for p in src.glob("*.c"))
        if fl.build_description is not None:
            (src / "buildDescription.xml").write_bytes(fl.build_description(name, sources))
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", fl.model_description(iface, guid, sources))
            for arcname, path in binaries.items():
                z.write(path, arcname)
            for p in sorted(src.iterdir()):
                z.write(p, f"sources/{p.name}")
            z.writestr("documentation/build.txt", build_text(name, fmi_version))
            z.writestr(HASH_FILE, digest + "\n")
        partial = target.with_suffix(".fmu.part")
        partial.write_bytes(buf.getvalue())
        os.replace(partial, target)       # never leave a half-written FMU behind
    built = ", ".join(p.split("/")[1] for p in binaries) or "sources only"
    log(f"{target}: built {fl.label}({built})")
    return target


def build_text(name: str, fmi_version: int = 2) -> str:
    """documentation/build.txt: the command that compiles sources/ (what a tool does)."""
    v = fmi_version
    headers = {2: "fmi2Functions.h, fmi2FunctionTypes.h, fmi2TypesPlatform.h",
               3: "fmi3Functions.h, fmi3FunctionTypes.h, fmi3PlatformTypes.h"}[v]
    also = "\n(sources/buildDescription.xml lists the same files)" if v == 3 else ""
    return (f"{name}: a source-code FMU (FMI {v}.0 co-simulation), plain C99 with libm.\n"
            f"Compile every .c file of sources/ into one shared library, with the FMI {v} "
            f"headers\n({headers}) on the include path{also}:\n"
            f"    {BUILD_COMMAND.format(name=name, v=v)}\n"
            f"Windows (MSVC): cl /O2 /LD /fp:strict /I<FMI {v} headers> /Isources sources\\*.c "
            f"/Fe{name}.dll\n"
            "-ffp-contract=off (/fp:strict) keeps the numbers equal to the shipped binaries.\n")


def build_all(dest: Path | str | None = None, force: bool = False, log=print,
              fmi_version: int = 2, me_dest: Path | str | None = None) -> list[Path]:
    """Build every model's native FMU into `dest` (default fmus/native, or fmus/native3 for
    fmi_version=3), and the plant's Model Exchange FMU (models/build_native_me) into its own
    folder `me_dest` (with the default dest: fmus/native_me, fmus/native3_me; with a dest of
    the caller's: only when me_dest is given), so that a folder holds one FMU per interface;
    unchanged ones are skipped unless `force`."""
    from models import build_native_me

    flavour(fmi_version)               # refuses another version
    if dest is None:
        dest = DEST if fmi_version == 2 else DEST3
        me_dest = build_native_me.DEST[fmi_version] if me_dest is None else me_dest
    if find_compiler("linux64") is None:
        raise BuildError("no C compiler (gcc or cc) found: the native FMUs need one")
    built = [build_one(name, Path(dest), force=force, log=log, fmi_version=fmi_version)
             for name in INTERFACES]
    if me_dest is not None:
        built.append(build_native_me.build_me(me_dest, force=force, log=log,
                                              fmi_version=fmi_version))
    return built


# ---- FMI 3.0 ---------------------------------------------------------------------------------

FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String",
              "Enumeration": "Enumeration"}


def type_definitions_fmi3(iface: Interface):
    """FMI 3 <TypeDefinitions>: an <EnumerationType> of Items per choice type the interface
    uses (the same items and values as type_definitions_fmi2), or None."""
    used = list(dict.fromkeys(v.choice for v in iface.variables if v.choice))
    if not used:
        return None
    el = ET.Element("TypeDefinitions")
    for name in used:
        enum = ET.SubElement(el, "EnumerationType", name=name)
        for k, item in enumerate(CHOICES[name], 1):
            ET.SubElement(enum, "Item", name=item, value=str(k))
    return el


def model_description_fmi3(iface: Interface, guid: str, sources: list[str]) -> bytes:
    """The FMI 3.0 modelDescription.xml of the same interface (same names, value references,
    causalities, variabilities, starts, units, descriptions, default experiment). `sources`
    (the .c files) go to buildDescription.xml, not here: FMI 3 lists them there."""
    del sources
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": iface.name, "instantiationToken": guid,
        "description": iface.description, "author": AUTHOR,
        "generationTool": GENERATION_TOOL3, "variableNamingConvention": "structured"})
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": iface.name, "needsExecutionTool": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true", "providesDirectionalDerivatives": "false",
        "providesAdjointDerivatives": "false", "canHandleVariableCommunicationStepSize": "true",
        "maxOutputDerivativeOrder": "0", "providesIntermediateUpdate": "false",
        "canReturnEarlyAfterIntermediateUpdate": "false", "hasEventMode": "false",
        "providesEvaluateDiscreteStates": "false"})
    common_elements(root, iface, "fmi3", extra_units={"s"})     # s: the time variable
    insert_after(root, "UnitDefinitions", type_definitions_fmi3(iface))
    mv = ET.SubElement(root, "ModelVariables")
    # FMI 3 requires the independent variable; its value reference follows the interface's
    # (the glue's TIME_VR = N_VARIABLES), so every other one is the FMI 2 one
    ET.SubElement(mv, "Float64", name="time", valueReference=str(len(iface.variables)),
                  causality="independent", variability="continuous", unit="s",
                  description="simulation time")
    for vr, v in enumerate(iface.variables):
        attrs = {"name": v.name, "valueReference": str(vr), "causality": v.causality,
                 "variability": v.variability}
        if v.choice:
            attrs["declaredType"] = v.choice
        has_start = v.causality != "output"
        if has_start and v.type != "String":
            attrs["start"] = xml_start(v)
        if v.type == "Real":
            attrs["unit"] = v.unit
            attrs.update(range_attributes(v))
        attrs["description"] = v.description
        el = ET.SubElement(mv, FMI3_TYPES[v.type], attrs)
        if has_start and v.type == "String":
            ET.SubElement(el, "Start", value=str(v.start))
    model_structure_fmi3(ET.SubElement(root, "ModelStructure"), iface)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def model_structure_fmi3(ms, iface: Interface) -> None:
    """FMI 3 <Output> and <InitialUnknown> elements: every output with the dependencies its
    declaration gives (as model_structure_fmi2 does), as value references."""
    vr = {v.name: k for k, v in enumerate(iface.variables)}
    outputs = [v for v in iface.variables if v.causality == "output"]
    for tag, deps in (("Output", iface.feedthrough),
                      ("InitialUnknown", iface.initial_dependencies)):
        for v in outputs:
            known = sorted(vr[d.name] for d in deps(v))
            ET.SubElement(ms, tag, valueReference=str(vr[v.name]),
                          dependencies=" ".join(map(str, known)))


def build_description_fmi3(name: str, sources: list[str]) -> bytes:
    """sources/buildDescription.xml: how a tool compiles the source FMU."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    cfg = ET.SubElement(root, "BuildConfiguration", modelIdentifier=name,
                        description="C99 with libm; -ffp-contract=off (/fp:strict) keeps "
                                    "the numbers equal to the shipped binaries")
    files = ET.SubElement(cfg, "SourceFileSet", language="C99")
    for f in sources:
        ET.SubElement(files, "SourceFile", name=f)
    ET.SubElement(cfg, "Library", name="m", description="the C maths library (not on Windows)")
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


class Flavour(NamedTuple):
    """What differs between the FMI 2 and FMI 3 builds of the same model files."""

    label: str                     # in the build log
    guid_space: str                # the GUID (instantiation token) is uuid5 of this/name/hash
    platforms: dict                # our platform -> the binaries/ folder FMI names it
    model_description: object      # (iface, guid, sources) -> bytes
    build_description: object      # (name, sources) -> bytes, or None


def flavour(fmi_version: int) -> Flavour:
    if fmi_version == 2:
        return Flavour("", "maglev-cosim/native", {p: p for p in COMPILERS}, model_description,
                       None)
    if fmi_version == 3:
        return Flavour("FMI 3.0 ", "maglev-cosim/native-fmi3", PLATFORMS3,
                       model_description_fmi3, build_description_fmi3)
    raise BuildError(f"FMI version {fmi_version}: only 2 and 3 are built")


# ---- the constants the C mirror shares with src/maglev -------------------------------------

CONSTANTS_HEADER = PHYSICS / "constants.h"
# declared once, in src/maglev: (module, its names); a tuple or dict becomes one C name per
# entry (SHARED_SPREAD)
SHARED = [("dynamics", ["REST_SPEED", "SINGULAR", "TOUCH_GAP", "LCP_TOL", "MAX_EVENTS"]),
          ("thermal", ["T_REF"]),
          ("power", ["ADC_BITS_MAX", "ADC_SAMPLES_MAX"]),
          ("domain", ["FIELD_EXCESS"]),
          ("strategy", ["MUCH_SMALLER"]),
          ("plant", ["H_MAX_SLACK", "MAX_INTERNAL_STEPS"]),
          ("geometry", ["TURN_NODES"]),
          ("electrics", ["MU0", "COUPLING_CELLS"]),
          ("noise", ["TWO_PI", "STREAMS"]),
          ("wrench", ["SERIES", "BASIS_KEEP", "DECAY_SERIES", "MAX_DEGREE", "TILT_DEGREE",
                      "TILT_TAIL", "TILT_TERMS", "TILT_GROUPS", "TILT_Z_MARGIN",
                      "LAMBDA_TERMS"]),
          ("plant_me", ["N_STATES", "UNARMED", "SAMPLE_SLACK"]),
          ("observer", ["G_ROLL", "G_PITCH", "G_YAW", "RELEASE_START", "WINDOW_ITERATIONS",
                        "MASS_ITERATIONS", "MASS_START_EDGE", "MASS_EDGE", "WINDOW_EDGE",
                        "PHASE"])]
SHARED_SPREAD = {"COUPLING_CELLS": ["COUPLING_NR", "COUPLING_NZ"],     # radial x axial cells
                 "STREAMS": lambda key: f"STREAM_{key.upper()}",
                 "PHASE": lambda key: f"OBS_{key}"}


def _declared_comment(source: str, name: str) -> str:
    """The comment of `name = ...` in a module's source: on its line, else the lines above."""
    lines = source.splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith(f"{name} ="))
    if "  #" in lines[k]:
        return lines[k].split("  #", 1)[1].strip(" #")
    above = []
    while k > 0 and lines[k - 1].startswith("#") and not lines[k - 1].startswith("# ---"):
        k -= 1
        above.insert(0, lines[k].lstrip("# "))
    return " ".join(above)


def _c_define(name: str, value, comment: str) -> list[str]:
    """#define name value, its comment on the line if it fits in 96 columns, else above."""
    line = f"#define {name} {_c_number(value)}"
    if not comment:
        return [line]
    if len(line) + len(comment) + 9 <= 96:
        return [f"{line}   /* {comment} */"]
    text = textwrap.wrap(comment, 92)
    return ["/* " + text[0], *(" * " + t for t in text[1:])] + [" */", line] \
        if len(text) > 1 else [f"/* {text[0]} */", line]


def _c_number(value) -> str:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise BuildError(f"shared constant {value!r}: not a number")
    text = repr(value)         # shortest round trip: C reads back the same double
    return f"({text})" if text.startswith("-") else text


def constants_header() -> str:
    """models/native/src/constants.h: every constant of SHARED with its value and comment
    as src/maglev declares them (tests/test_native_constants.py holds the file to this)."""
    import importlib

    out = ["/* generated by models/build_native.py (constants_header) from the declarations in",
           " * src/maglev named below: the constants the C mirror shares with it. Do not edit:",
           " * change src/maglev and run `python -m models.build_native --constants`. */",
           "#ifndef CONSTANTS_H", "#define CONSTANTS_H"]
    for module, names in SHARED:
        mod = importlib.import_module(f"maglev.{module}")
        source = Path(mod.__file__).read_text()
        out += ["", f"/* {module}.py */"]
        for name in names:
            value, comment = getattr(mod, name), _declared_comment(source, name)
            if name in SHARED_SPREAD:
                spread = SHARED_SPREAD[name]
                pairs = (zip(spread, value, strict=True) if isinstance(spread, list)
                         else ((spread(k), v) for k, v in value.items()))
                pairs = list(pairs)
                out += _c_define(*pairs[0], f"{name}: {comment}" if comment else name)
                out += [line for c, v in pairs[1:] for line in _c_define(c, v, "")]
            else:
                out += _c_define(name, value, comment)
    out += ["", "#endif", ""]
    return "\n".join(out)


if __name__ == "__main__":
    import sys

    if sys.argv[1:] != ["--constants"]:
        sys.exit("usage: python -m models.build_native --constants  (writes "
                 f"{CONSTANTS_HEADER.relative_to(ROOT)})")
    CONSTANTS_HEADER.write_text(constants_header())
    print(f"wrote {CONSTANTS_HEADER.relative_to(ROOT)}")
