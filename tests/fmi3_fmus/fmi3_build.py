"""Build the FMI 3.0 co-simulation test FMUs of this folder (C99, x86_64-linux) with gcc.

Each model is declared once here (MODELS: its variables with types, causalities, units,
start values, and its default experiment). build(name, dest) writes from the declaration
model_vars.h (value references, per-type indices and start values for fmi3_glue.c) and
modelDescription.xml, compiles <name>.c with fmi3_glue.c against the FMI 3 headers that fmpy
ships (fmpy/c-code) with -std=c99 -Wall -Wextra -pedantic -Werror, and zips the FMU (binary
and sources). build_all(dest) builds every model: name -> .fmu path.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

HERE = Path(__file__).resolve().parent
TYPES = ("Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64",
         "UInt64", "Boolean", "String", "Binary")
INT_TYPES = {t: np.dtype(t.lower()) for t in TYPES if "Int" in t}
C_ENUM = {"parameter": "C_PARAMETER", "input": "C_INPUT", "output": "C_OUTPUT",
          "local": "C_LOCAL", "independent": "C_INDEPENDENT"}
# SI base-unit exponents of the units the models use
UNITS = {"m": {"m": 1}, "s": {"s": 1}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2},
         "1/s": {"s": -1}, "1": {}}
CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-O2", "-ffp-contract=off",
          "-shared", "-fPIC", "-fvisibility=hidden"]


@dataclass
class Var:
    name: str
    type: str
    causality: str  # parameter input output
    start: object = None  # None: initial="calculated" (outputs only)
    unit: str | None = None
    description: str = ""
    variability: str | None = None  # default: fixed parameters, continuous floats, discrete

    def kind(self) -> str:
        if self.variability:
            return self.variability
        if self.causality == "parameter":
            return "fixed"
        return "continuous" if self.type.startswith("Float") else "discrete"

    def initial(self) -> str | None:
        if self.causality != "output":
            return None
        return "calculated" if self.start is None else "exact"


@dataclass
class Model:
    name: str
    description: str
    variables: list[Var]
    experiment: dict  # startTime, stopTime, stepSize
    might_return_early: bool = False
    dependencies: dict = field(default_factory=dict)  # output -> inputs it depends on


def _feedthrough() -> Model:
    vs = []
    examples = {"Float32": 1.5, "Float64": 2.25, "Int8": -8, "UInt8": 8, "Int16": -16,
                "UInt16": 16, "Int32": -32, "UInt32": 32, "Int64": -64, "UInt64": 64,
                "Boolean": True, "String": "a parameter", "Binary": b"\x00\x01\xfe\xff"}
    deps = {}
    for t in TYPES:
        zero = {"Boolean": False, "String": "", "Binary": b""}.get(t, 0)
        unit = "1" if t.startswith("Float") else None
        vs.append(Var(f"{t}_input", t, "input", zero, unit, f"{t} input"))
        vs.append(Var(f"{t}_output", t, "output", None, unit, f"equals {t}_input"))
        vs.append(Var(f"{t}_parameter", t, "parameter", examples[t], unit,
                      f"a fixed {t} parameter"))
        deps[f"{t}_output"] = [f"{t}_input"]
    return Model("Feedthrough", "Every FMI 3 type: an output equal to its input, a parameter",
                 vs, {"startTime": 0.0, "stopTime": 1.0, "stepSize": 0.1}, dependencies=deps)


MODELS = {m.name: m for m in [
    Model("BouncingBall", "A bouncing ball; the impacts are state events handled in "
          "fmi3DoStep", [
              Var("h", "Float64", "output", 1.0, "m", "height of the ball above the floor"),
              Var("v", "Float64", "output", 0.0, "m/s", "velocity of the ball (up)"),
              Var("bounces", "Int32", "output", None, None, "impacts so far"),
              Var("g", "Float64", "parameter", 9.81, "m/s2", "gravity acceleration"),
              Var("e", "Float64", "parameter", 0.7, "1", "coefficient of restitution"),
              Var("v_min", "Float64", "parameter", 0.1, "m/s",
                  "the ball stays on the floor when it would leave it slower than this"),
          ], {"startTime": 0.0, "stopTime": 3.0, "stepSize": 0.01}),
    Model("VanDerPol", "The Van der Pol oscillator, RK4 substeps inside fmi3DoStep", [
        Var("x0", "Float64", "output", 2.0, "1", "position x0"),
        Var("x1", "Float64", "output", 0.0, "1/s", "velocity x1 = der(x0)"),
        Var("mu", "Float64", "parameter", 1.0, "1/s", "damping parameter"),
        Var("h_max", "Float64", "parameter", 1e-3, "s", "longest internal RK4 substep"),
    ], {"startTime": 0.0, "stopTime": 20.0, "stepSize": 0.01}),
    _feedthrough(),
    Model("Terminator", "Asks the importer to terminate the simulation at t_stop", [
        Var("t_stop", "Float64", "parameter", 1.0, "s",
            "time at which the FMU asks to terminate the simulation"),
        Var("time_reached", "Float64", "output", None, "s", "the time reached"),
        Var("steps", "Int32", "output", None, None, "fmi3DoStep calls so far"),
    ], {"startTime": 0.0, "stopTime": 2.0, "stepSize": 0.1}, might_return_early=True),
]}


# ---- values in C and in XML --------------------------------------------------------------
def _c_literal(t: str, value) -> str:
    if t == "Float32":
        return repr(float(np.float32(value))) + "f"
    if t == "Float64":
        return repr(float(value))
    if t == "Boolean":
        return "true" if value else "false"
    if t == "String":
        return '"' + "".join(c if c.isalnum() or c in " _-.," else f"\\{ord(c):03o}"
                             for c in str(value)) + '"'
    if t == "Binary":
        return '"' + "".join(f"\\{b:03o}" for b in value) + '"'
    info = np.iinfo(INT_TYPES[t])
    if int(value) == info.min and info.min < 0:
        return f"{t.upper()}_MIN"
    if t in ("Int64", "UInt64"):
        return f"{t.upper()}_C({int(value)})"
    return str(int(value))


def _xml_start(t: str, value) -> str:
    if t == "Float32":
        return repr(float(np.float32(value)))
    if t == "Float64":
        return repr(float(value))
    if t == "Boolean":
        return "true" if value else "false"
    if t == "Binary":
        return value.hex()
    if t == "String":
        return str(value)
    return str(int(value))


def _zero(t: str):
    return {"Boolean": False, "String": "", "Binary": b""}.get(t, 0)


def _layout(model: Model) -> list[tuple[int, int, Var]]:
    """(value reference, index in its type's array, variable); time is value reference 0."""
    counters = dict.fromkeys(TYPES, 0)
    out = []
    for vr, v in enumerate(model.variables, start=1):
        out.append((vr, counters[v.type], v))
        counters[v.type] += 1
    return out


def guid(model: Model) -> str:
    text = repr([(model.name, model.experiment, model.might_return_early)] +
                [(v.name, v.type, v.causality, v.start, v.unit, v.kind())
                 for v in model.variables])
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "maglev-cosim/tests/fmi3_fmus/" + text)) + "}"


def vars_header(model: Model) -> str:
    layout = _layout(model)
    lines = [f"/* generated by tests/fmi3_fmus/fmi3_build.py for {model.name} */",
             "#include <stdint.h>", f'#define MODEL_GUID "{guid(model)}"',
             f"#define N_VARS {len(layout) + 1}"]
    for vr, ix, v in layout:
        lines += [f"#define VR_{v.name} {vr}", f"#define IX_{v.name} {ix}"]
    for t in TYPES:
        lines.append(f"#define N_{t.upper()} {sum(v.type == t for _, _, v in layout)}")
    lines.append("#ifdef FMI3_GLUE_TABLES")
    rows = ['    {T_FLOAT64, -1, C_INDEPENDENT, V_CONTINUOUS, I_NONE, "time"}']
    for _, ix, v in layout:
        init = {None: "I_NONE", "exact": "I_EXACT", "calculated": "I_CALCULATED"}[v.initial()]
        rows.append(f"    {{T_{v.type.upper()}, {ix}, {C_ENUM[v.causality]}, "
                    f"V_{v.kind().upper()}, {init}, \"{v.name}\"}}")
    lines.append("static const VarInfo VARS[N_VARS] = {\n" + ",\n".join(rows) + "\n};")
    for t in TYPES:
        vs = [v for _, _, v in layout if v.type == t]
        vals = [_c_literal(t, _zero(t) if v.start is None else v.start) for v in vs]
        vals.append(_c_literal(t, _zero(t)))  # the arrays have N + 1 entries
        ctype = {"String": "char *const", "Binary": "char *const"}.get(t, f"fmi3{t}")
        lines.append(f"static const {ctype} START_{t.upper()}[N_{t.upper()} + 1] = "
                     f"{{{', '.join(vals)}}};")
        if t == "Binary":
            sizes = [str(len(v.start or b"")) for v in vs] + ["0"]
            lines.append(f"static const size_t START_BINARY_SIZE[N_BINARY + 1] = "
                         f"{{{', '.join(sizes)}}};")
    lines.append("#endif")
    return "\n".join(lines) + "\n"


def model_description(model: Model) -> bytes:
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": model.name, "instantiationToken": guid(model),
        "description": model.description,
        "generationTool": "maglev-cosim tests/fmi3_fmus/fmi3_build.py (gcc)",
        "variableNamingConvention": "flat"})
    cs = {"modelIdentifier": model.name, "canHandleVariableCommunicationStepSize": "true",
          "hasEventMode": "false", "canGetAndSetFMUState": "false",
          "canSerializeFMUState": "false", "providesIntermediateUpdate": "false",
          "canBeInstantiatedOnlyOncePerProcess": "false"}
    if model.might_return_early:
        cs["mightReturnEarlyFromDoStep"] = "true"
    ET.SubElement(root, "CoSimulation", cs)
    units = sorted({"s"} | {v.unit for v in model.variables if v.unit})
    ud = ET.SubElement(root, "UnitDefinitions")
    for u in units:
        ET.SubElement(ET.SubElement(ud, "Unit", {"name": u}), "BaseUnit",
                      {k: str(e) for k, e in UNITS[u].items()})
    cats = ET.SubElement(root, "LogCategories")
    ET.SubElement(cats, "Category", {"name": "logEvents",
                                     "description": "events inside fmi3DoStep (logging on)"})
    ET.SubElement(cats, "Category", {"name": "logStatusError",
                                     "description": "errors: refused calls and values"})
    ET.SubElement(root, "DefaultExperiment",
                  {k: repr(float(x)) for k, x in model.experiment.items()})
    mv = ET.SubElement(root, "ModelVariables")
    ET.SubElement(mv, "Float64", {"name": "time", "valueReference": "0",
                                  "causality": "independent", "variability": "continuous",
                                  "description": "simulation time", "unit": "s"})
    layout = _layout(model)
    for vr, _, v in layout:
        attrs = {"name": v.name, "valueReference": str(vr), "description": v.description,
                 "causality": v.causality, "variability": v.kind()}
        if v.initial():
            attrs["initial"] = v.initial()
        if v.unit:
            attrs["unit"] = v.unit
        if v.start is not None and v.type not in ("String", "Binary"):
            attrs["start"] = _xml_start(v.type, v.start)
        el = ET.SubElement(mv, v.type, attrs)
        if v.start is not None and v.type in ("String", "Binary"):
            ET.SubElement(el, "Start", {"value": _xml_start(v.type, v.start)})
    vr_of = {v.name: vr for vr, _, v in layout}
    ms = ET.SubElement(root, "ModelStructure")
    outputs = [v for _, _, v in layout if v.causality == "output"]
    for v in outputs:
        attrs = {"valueReference": str(vr_of[v.name])}
        if v.name in model.dependencies:
            attrs["dependencies"] = " ".join(str(vr_of[d]) for d in model.dependencies[v.name])
            attrs["dependenciesKind"] = " ".join("constant" for _ in model.dependencies[v.name])
        ET.SubElement(ms, "Output", attrs)
    for v in outputs:
        if v.initial() == "calculated":
            attrs = {"valueReference": str(vr_of[v.name])}
            if v.name in model.dependencies:
                attrs["dependencies"] = " ".join(str(vr_of[d])
                                                 for d in model.dependencies[v.name])
            ET.SubElement(ms, "InitialUnknown", attrs)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def headers_dir() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


SOURCES = ("model.h", "fmi3_glue.c")


def build(name: str, dest: Path, extra_cflags: tuple[str, ...] = ()) -> Path:
    """Compile tests/fmi3_fmus/<name>.c with the glue into dest/<name>.fmu (extra_cflags: e.g.
    sanitizers, after the standard flags)."""
    model = MODELS[name]
    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        raise RuntimeError("no C compiler (gcc) found")
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"fmi3_{name}_") as tmp:
        tmp = Path(tmp)
        header = vars_header(model)
        (tmp / "model_vars.h").write_text(header)
        so = tmp / f"{name}.so"
        cmd = [gcc, *CFLAGS, *extra_cflags, f"-I{tmp}", f"-I{HERE}", f"-I{headers_dir()}",
               str(HERE / "fmi3_glue.c"), str(HERE / f"{name}.c"), "-o", str(so), "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(f"gcc failed for {name}:\n{' '.join(cmd)}\n{res.stderr}")
        out = dest / f"{name}.fmu"
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", model_description(model))
            z.write(so, f"binaries/x86_64-linux/{name}.so")
            z.writestr("sources/model_vars.h", header)
            for src in (*SOURCES, f"{name}.c"):
                z.write(HERE / src, f"sources/{src}")
            z.writestr("documentation/build.txt",
                       "cc " + " ".join(CFLAGS) + " -I<FMI 3 headers> -Isources "
                       f"sources/fmi3_glue.c sources/{name}.c -o {name}.so -lm\n")
    return out


def build_all(dest: Path, extra_cflags: tuple[str, ...] = ()) -> dict[str, Path]:
    return {name: build(name, dest, extra_cflags) for name in MODELS}

