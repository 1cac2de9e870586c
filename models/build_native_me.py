"""Build the plant as a Model Exchange FMU (native flavour, FMI 2 and FMI 3):
MaglevPlanarMotorME.fmu.

An FMU of its own beside the co-simulation MaglevPlanarMotor.fmu (cosim, a co-simulation
master, refuses it; fmpy, FMPy's GUI, OpenModelica, Dymola integrate it with their solvers).
Its variables are the co-simulation plant's (models/interface.py, same names and value
references) followed by the ME ones: the parameter amp_sample, the generalised velocities
qd_* (states; the derivatives of the pose), der(qd_*), der(T_*) and the two event
indicators. The continuous states, in the order of the derivatives' listing: x..yaw,
qd_x..qd_yaw, T_A1..T_D3, i_coil_A1..i_coil_D3 (maglev.plant_me).

The sources are models/native/MaglevPlanarMotorME.c (which compiles the co-simulation model
file in, as MaglevPlanarMotor_cs.inc), models/native/me/ (the ME entry points: me_core.c
once, me2.c / me3.c the signatures) and the co-simulation FMU's others (the FMI glue, its
core, the physics, plant_me.c); the modelDescription is the co-simulation one's
(models/build_native) turned into Model Exchange: its <ModelExchange> element, the states,
their derivatives and the event indicators, outputs depending on states and inputs.

    python -m models.build_native_me [--fmi3] [dest]   (default fmus/native_me, native3_me)
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import os
import shutil
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from maglev.plant_me import N_INDICATORS, N_STATES
from models import build_native as nb
from models.build import UNITS, BuildError, recorded_hash
from models.interface import COILS, DOFS, INTERFACES, Variable

NAME = "MaglevPlanarMotorME"
CS_NAME = "MaglevPlanarMotor"
ME_DIR = nb.NATIVE / "me"
DEST = {2: nb.ROOT / "fmus" / "native_me", 3: nb.ROOT / "fmus" / "native3_me"}
GENERATION_TOOL = "maglev-cosim native build (C99, FMI {v} Model Exchange of models/native/me)"
INCLUDED_MODEL = "MaglevPlanarMotor_cs.inc"      # the CS model file, compiled into ours
UNITS.setdefault("rad/s2", {"rad": 1, "s": -2})  # der(qd_roll) ...: only ME has these
UNITS.setdefault("A/s", {"A": 1, "s": -1})        # der(i_coil_A1) ...


def _der(name: str) -> str:
    return f"der({name})"


def _c_name(name: str) -> str:
    """A variable's C-safe spelling in variables.h: der(qd_x) -> der_qd_x."""
    return name.replace("(", "_").replace(")", "")


def me_variables() -> list[Variable]:
    """The ME variables after the plant's (C-safe names; der_* become der(*) in the XML)."""
    v = [Variable("amp_sample", "parameter", 1e-5, "s",
                  "period of the ideal amplifier error's draws (time events; none when amp_err = "
                   "0; the current loop's are every 1 / loop_rate)")]
    v += [Variable(f"qd_{d}", "output", 0.0, "m/s" if j < 3 else "rad/s",
                   f"d{d}/dt (state; the derivative of {d})", "qd") for j, d in enumerate(DOFS)]
    v += [Variable(_c_name(_der(f"qd_{d}")), "output", 0.0, "m/s2" if j < 3 else "rad/s2",
                   f"d2{d}/dt2", "der_qd") for j, d in enumerate(DOFS)]
    v += [Variable(_c_name(_der(f"T_{c}")), "output", 0.0, "K/s",
                   f"dT/dt of coil {c}", "der_T") for c in COILS]
    v += [Variable(f"i_coil_{c}", "output", 0.0, "A", f"current of coil {c} (state with "
                   f"amplifier = current_loop, = i_meas_{c}; 0 with the ideal amplifier, whose "
                   "currents are imposed)", "i_coil") for c in COILS]
    v += [Variable(_c_name(_der(f"i_coil_{c}")), "output", 0.0, "A/s",
                   f"di/dt of coil {c}", "der_i_coil") for c in COILS]
    v += [Variable("touchdown_indicator", "output", 0.0, "m", "event indicator: the gap "
                   "z - z_floor while flying (1 while resting)", "indicators"),
          Variable("liftoff_indicator", "output", 0.0, "N", "event indicator: m g - F_z while "
                   "resting (1 while flying)", "indicators")]
    return v


def me_interface():
    cs = INTERFACES[CS_NAME]
    return dataclasses.replace(cs, name=NAME, variables=(*cs.variables, *me_variables()),
                               description=cs.description + " (Model Exchange)")


def state_names() -> list[tuple[str, str]]:
    """(state, its derivative) in the order of the state vector."""
    return ([(d, f"qd_{d}") for d in DOFS] + [(f"qd_{d}", _der(f"qd_{d}")) for d in DOFS]
            + [(f"T_{c}", _der(f"T_{c}")) for c in COILS]
            + [(f"i_coil_{c}", _der(f"i_coil_{c}")) for c in COILS])


def variables_header(iface, guid: str) -> str:
    text = nb.variables_header(iface, guid)
    for v in me_variables():                 # the names the glue's messages use
        if v.name.startswith("der_"):
            xml = v.name.replace("der_", "der(", 1) + ")"
            text = text.replace(f'{{"{v.name}", ', f'{{"{xml}", ')
    extra = [f"#define ME_STATES {N_STATES}", f"#define ME_INDICATORS {N_INDICATORS}"]
    extra += [f"#define {n} ({v!r})" for n, v in nb.CONSTANTS.get(CS_NAME, {}).items()]
    return text.replace("#endif\n", "\n".join(extra) + "\n\n#endif\n")


def model_description(iface, guid: str, sources: list[str]) -> bytes:
    """The co-simulation modelDescription of the same variables, turned Model Exchange."""
    root = ET.fromstring(nb.model_description(iface, guid, sources))
    root.set("generationTool", GENERATION_TOOL.format(v=2))
    root.set("numberOfEventIndicators", str(N_INDICATORS))
    cs = root.find("CoSimulation")
    me = ET.Element("ModelExchange", {
        "modelIdentifier": NAME, "needsExecutionTool": "false",
        "completedIntegratorStepNotNeeded": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "true", "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true", "providesDirectionalDerivative": "false"})
    me.extend(list(cs))                                # <SourceFiles>
    root.insert(list(root).index(cs), me)
    root.remove(cs)
    svs = root.find("ModelVariables").findall("ScalarVariable")
    index = {sv.get("name"): k + 1 for k, sv in enumerate(svs)}
    for sv in svs:                                     # C-safe names back to der(...)
        name = sv.get("name")
        if name.startswith("der_"):
            sv.set("name", name.replace("der_", "der(", 1) + ")")
    index = {sv.get("name"): k + 1 for k, sv in enumerate(svs)}
    locals_ = {v.name for v in me_variables() if v.causality == "output"}
    for sv in svs:
        if _c_name(sv.get("name")) in locals_:
            sv.set("causality", "local")
    for state, der in state_names():
        svs[index[der] - 1].find("Real").set("derivative", str(index[state]))
    ms = root.find("ModelStructure")
    outputs = ms.find("Outputs")
    for el in list(outputs):                            # outputs: states and inputs known
        if _c_name(svs[int(el.get("index")) - 1].get("name")) in locals_:
            outputs.remove(el)
        else:
            el.attrib.pop("dependencies", None)
    derivs = ET.Element("Derivatives")
    for _, der in state_names():
        ET.SubElement(derivs, "Unknown", index=str(index[der]))
    ms.insert(list(ms).index(outputs) + 1, derivs)
    initial = ms.find("InitialUnknowns")
    wanted = {int(el.get("index")) for el in outputs}
    wanted |= {index[s] for s, _ in state_names()} | {index[d] for _, d in state_names()}
    for el in list(initial):
        initial.remove(el)
    for k in sorted(wanted):                            # every known may matter at start
        ET.SubElement(initial, "Unknown", index=str(k))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def model_description_fmi3(iface, guid: str, sources: list[str]) -> bytes:
    """The FMI 3 co-simulation modelDescription of the same variables, turned Model
    Exchange (value references throughout, as FMI 3 names them)."""
    root = ET.fromstring(nb.model_description_fmi3(iface, guid, sources))
    root.set("generationTool", GENERATION_TOOL.format(v=3))
    cs = root.find("CoSimulation")
    me = ET.Element("ModelExchange", {
        "modelIdentifier": NAME, "needsExecutionTool": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true", "providesDirectionalDerivatives": "false",
        "providesAdjointDerivatives": "false", "needsCompletedIntegratorStep": "true"})
    root.insert(list(root).index(cs), me)
    root.remove(cs)
    els = [el for el in root.find("ModelVariables") if el.get("name") != "time"]
    for el in els:
        name = el.get("name")
        if name.startswith("der_"):
            el.set("name", name.replace("der_", "der(", 1) + ")")
    vr = {el.get("name"): el.get("valueReference") for el in els}
    locals_ = {v.name for v in me_variables() if v.causality == "output"}
    for el in els:
        if _c_name(el.get("name")) in locals_:
            el.set("causality", "local")
    for state, der in state_names():
        next(el for el in els if el.get("name") == der).set("derivative", vr[state])
    ms = root.find("ModelStructure")
    outputs = [el for el in ms if el.tag == "Output"]
    for el in list(ms):
        ms.remove(el)
    local_vrs = {vr[n] for n in vr if _c_name(n) in locals_}
    outputs = [el.get("valueReference") for el in outputs
               if el.get("valueReference") not in local_vrs]
    for v in outputs:                                  # outputs: states and inputs known
        ET.SubElement(ms, "Output", valueReference=v)
    for _, der in state_names():
        ET.SubElement(ms, "ContinuousStateDerivative", valueReference=vr[der])
    initial = set(outputs) | {vr[s] for s, _ in state_names()} | {vr[d] for _, d in
                                                                   state_names()}
    for v in sorted(initial, key=int):
        ET.SubElement(ms, "InitialUnknown", valueReference=v)
    for name in ("touchdown_indicator", "liftoff_indicator"):
        ET.SubElement(ms, "EventIndicator", valueReference=vr[name])
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def source_files(fmi_version: int = 2) -> list[tuple[Path, str]]:
    """(file, its name in sources/): the CS plant's sources with our model file and the ME
    entry points in place of the CS model file, which is compiled in as INCLUDED_MODEL."""
    cs = nb.source_files(CS_NAME, fmi_version)
    model = nb.NATIVE / f"{CS_NAME}.c"
    files = [(nb.NATIVE / f"{NAME}.c", f"{NAME}.c"), (model, INCLUDED_MODEL),
             (ME_DIR / f"me{fmi_version}.c", f"me{fmi_version}.c")]
    files += [(ME_DIR / f, f) for f in ("me_core.c", "me_core.h", "model_me.h")]
    files.append((nb.PHYSICS / "plant_me.c", "plant_me.c"))
    return files + [(f, f.name) for f in cs if f != model]


def source_hash(fmi_version: int = 2) -> str:
    h = hashlib.sha256(f"me{fmi_version}".encode())
    for f, name in source_files(fmi_version):
        h.update(name.encode())
        h.update(f.read_bytes())
    h.update(nb.source_hash(CS_NAME, fmi_version).encode())   # the CS build's inputs, compilers
    h.update(Path(__file__).read_bytes())
    return h.hexdigest()


def build_me(dest: Path | str | None = None, force: bool = False, log=print,
             fmi_version: int = 2) -> Path:
    """MaglevPlanarMotorME.fmu of FMI 2 or 3 into dest (default fmus/native_me,
    fmus/native3_me); unchanged: skipped."""
    fl = nb.flavour(fmi_version)
    dest = Path(dest) if dest is not None else DEST[fmi_version]
    dest.mkdir(parents=True, exist_ok=True)
    target = dest / f"{NAME}.fmu"
    digest = source_hash(fmi_version)
    if not force and target.exists() and recorded_hash(target, nb.HASH_FILE) == digest:
        log(f"{target}: up to date")
        return target
    iface = me_interface()
    space = f"maglev-cosim/native-me{'' if fmi_version == 2 else fmi_version}"
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"{space}/{digest}")) + "}"
    with tempfile.TemporaryDirectory(prefix="maglev_native_me_") as tmp:
        src = Path(tmp) / "sources"
        src.mkdir()
        for f, name in source_files(fmi_version):
            shutil.copyfile(f, src / name)
        (src / "variables.h").write_text(variables_header(iface, guid))
        binaries = {}
        for platform, (_, _, suffix) in nb.COMPILERS.items():
            if nb.find_compiler(platform) is None:
                log(f"warning: {NAME}: no {nb.COMPILERS[platform][0][0]}: no {platform} binary")
                continue
            out = Path(tmp) / f"{NAME}{suffix}"
            nb.compile_sources(src, out, platform)
            binaries[f"binaries/{fl.platforms[platform]}/{NAME}{suffix}"] = out
        sources = sorted(p.name for p in src.glob("*.c"))
        if fmi_version == 3:
            (src / "buildDescription.xml").write_bytes(nb.build_description_fmi3(NAME, sources))
        describe = model_description if fmi_version == 2 else model_description_fmi3
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", describe(iface, guid, sources))
            for arcname, path in binaries.items():
                z.write(path, arcname)
            for p in sorted(src.iterdir()):
                z.write(p, f"sources/{p.name}")
            z.writestr("documentation/build.txt",
                       nb.build_text(NAME, fmi_version).replace("co-simulation",
                                                                "Model Exchange"))
            z.writestr(nb.HASH_FILE, digest + "\n")
        partial = target.with_suffix(".fmu.part")
        partial.write_bytes(buf.getvalue())
        os.replace(partial, target)
    log(f"{target}: built FMI {fmi_version} Model Exchange "
        f"({', '.join(p.split('/')[1] for p in binaries)})")
    return target


if __name__ == "__main__":
    args = sys.argv[1:]
    version = 3 if "--fmi3" in args else 2
    args = [a for a in args if a != "--fmi3"]
    try:
        build_me(args[0] if args else None, fmi_version=version)
    except BuildError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
