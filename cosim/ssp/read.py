"""Read an SSP 1.0 package (System Structure and Parameterization) as a scenario.

`cosim run system.ssp` and `cosim check system.ssp` go through scenario_from_ssp: the
package is unpacked into a private folder, its SystemStructure.ssd becomes the same scenario
document a JSON file gives, and everything after that (checks, stepping, results) is shared.

What is read, as SSP 1.0 writes it and as tools write it:
  ssd:System/ssd:Elements/ssd:Component   an FMU instance: name, source (a path inside the
                                          package, or relative to the .ssp), type
                                          application/x-fmu-sharedlibrary (or absent)
  ssd:Connector (of a Component)          kind, and the unit of its ssc:Real, checked
                                          against the FMU's own unit for that variable
  ssd:ParameterBinding                    inline ssd:ParameterValues/ssv:ParameterSet or a
                                          source= .ssv file; prefix= is honoured
  ssv:Parameter                           ssv:Real/Integer/Boolean/String/Enumeration value
                                          (an Enumeration's by item name, as SSP 1.0 writes
                                          it, or by value; the checks resolve the name)
  ssd:Connection                          startElement.startConnector -> endElement.endConnector
  ssd:DefaultExperiment                   startTime, stopTime; cosim's own annotation (what
                                          `cosim export-ssp` writes) adds stepSize, algorithm,
                                          order, events and the parameter set to use
Not supported (a clear error): nested systems, connections to the system's own connectors,
signal dictionaries, parameter mappings. Without cosim's annotation the step comes from
--step and the algorithm is Jacobi, which is what other SSP masters (ecos, libcosim) do.
"""

from __future__ import annotations

import atexit
import hashlib
import math
import shutil
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from ..errors import BadInput, Issue, shown
from ..owned_dirs import make_dir
from ..units import PREFIXES
from .format import ANNOTATION_TYPE, COSIM_NS, FMU_MIME, NS

SSD = "SystemStructure.ssd"
VALUE_TAGS = ("Real", "Integer", "Boolean", "String", "Enumeration")


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _unpack(path: Path) -> Path:
    """The package unpacked into a private folder that lives until the process ends."""
    try:
        z = zipfile.ZipFile(path)
    except FileNotFoundError:
        raise BadInput(Issue("SSP file not found", file=str(path))) from None
    except (zipfile.BadZipFile, OSError) as e:
        raise BadInput(Issue(f"not an SSP package (zip): {e}", file=str(path))) from None
    folder = Path(make_dir("ssp"))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    with z:
        for item in z.infolist():
            target = (folder / item.filename).resolve()
            if not target.is_relative_to(folder.resolve()):
                raise BadInput(Issue(f"unsafe path in the package: {item.filename}",
                                     file=str(path)))
        z.extractall(folder)
    if not (folder / SSD).is_file():
        raise BadInput(Issue(f"the package has no {SSD}", file=str(path)))
    return folder


def _number(text: str, where: str, label: str) -> float:
    """A finite number from an XML attribute (BadInput naming the element otherwise)."""
    try:
        x = float(text)
    except (TypeError, ValueError):
        raise BadInput(Issue(f"{shown(text)} is not a number", file=label,
                             json_path=where)) from None
    if not math.isfinite(x):
        raise BadInput(Issue(f"{shown(text)} is not a finite number", file=label,
                             json_path=where))
    return x


def _in_fmu_unit(value: float, unit: str, own: str | None) -> float | None:
    """A value given in `unit` as the FMU's unit `own` wants it, when `unit` is `own` with
    an SI prefix (mm for m: the value / 1000, exact to the last bit as a division by an exact
    integer is); None when it is not."""
    if unit == own:
        return value
    for prefix, factor in PREFIXES.items():
        if own and prefix and unit == prefix + own:
            return value * factor if factor >= 1 else value / round(1 / factor)
    return None


def _event(e: ET.Element, where: str, label: str) -> dict:
    """One cosim:Event of cosim's annotation: time, variable, type, value."""
    if e.get("time") is None:
        raise BadInput(Issue("an event without a time", file=label, json_path=where))
    time = _number(e.get("time"), f"{where}/@time", label)
    variable, vtype, text = e.get("variable"), e.get("type"), e.get("value")
    for attr, v in (("variable", variable), ("type", vtype), ("value", text)):
        if v is None:
            raise BadInput(Issue(f"an event without a {attr}", file=label, json_path=where))
    at = f"{where}/@value"
    if vtype == "Boolean":
        if text not in ("true", "false", "1", "0"):
            raise BadInput(Issue(f"{shown(text)} is not a Boolean (true, false, 1, 0)",
                                 file=label, json_path=at))
        value = text in ("true", "1")
    elif vtype == "Real":
        value = _number(text, at, label)
    elif vtype == "Enumeration":
        value = _enumeration(text)
    elif vtype == "Integer":
        try:
            value = int(text)
        except ValueError:
            raise BadInput(Issue(f"{shown(text)} is not an integer", file=label,
                                 json_path=at)) from None
    elif vtype == "String":
        value = text
    else:
        raise BadInput(Issue(f"unknown event type {shown(vtype)} (Real, Integer, "
                             "Enumeration, Boolean, String)", file=label,
                             json_path=f"{where}/@type"))
    return {"time": time, "variable": variable, "value": value}


def _enumeration(text: str):
    """An Enumeration's value as SSP gives it: the item's name (SSP 1.0), or its value as
    some tools write it; the checks turn a name into the FMU's value (cosim/enums.py)."""
    try:
        return int(text)
    except ValueError:
        return text


def _value(el: ET.Element, where: str, label: str):
    for tag in VALUE_TAGS:
        v = el.find(_q("ssv", tag))
        if v is None:
            continue
        text = v.get("value")
        if text is None:
            raise BadInput(Issue(f"{tag} without a value", file=label, json_path=where))
        try:
            if tag == "Real":
                return _number(text, where, label), v.get("unit")
            if tag == "Enumeration":
                return _enumeration(text), None
            if tag == "Integer":
                return int(text), None
            if tag == "Boolean":
                if text not in ("true", "false", "1", "0"):
                    raise ValueError(text)
                return text in ("true", "1"), None
        except ValueError:
            raise BadInput(Issue(f"{tag} value {text!r} is not a valid {tag}", file=label,
                                 json_path=where)) from None
        return text, None
    raise BadInput(Issue("parameter without a value of type "
                         f"{'/'.join(VALUE_TAGS)}", file=label, json_path=where))


def _parameter_sets(binding: ET.Element, folder: Path, label: str, where: str):
    """(name, [(parameter name, value, unit, where)]) of one ssd:ParameterBinding."""
    source = binding.get("source")
    if source:
        file = (folder / source).resolve()
        try:
            root = ET.parse(file).getroot()
        except (OSError, ET.ParseError) as e:
            raise BadInput(Issue(f"parameter values {source}: {e}", file=label,
                                 json_path=where)) from None
        sets, set_label = [root] if root.tag == _q("ssv", "ParameterSet") else \
            root.findall(f".//{_q('ssv', 'ParameterSet')}"), source
    else:
        sets = binding.findall(f"{_q('ssd', 'ParameterValues')}/{_q('ssv', 'ParameterSet')}")
        set_label = label
    out = []
    for ps in sets:
        values = []
        for p in ps.iter(_q("ssv", "Parameter")):
            name = p.get("name")
            pw = f"{where}/ssv:ParameterSet[@name='{ps.get('name')}']/ssv:Parameter[@name='{name}']"
            value, unit = _value(p, pw, set_label)
            values.append((name, value, unit, pw))
        out.append((ps.get("name"), values))
    return out


def _fmu_units(fmu: Path) -> dict[str, str | None]:
    """variable name -> unit of a Real (FMI 2) or Float32/Float64 (FMI 3) variable, from the
    FMU's modelDescription.xml (the variable's own unit attribute)."""
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    out = {}
    if root.get("fmiVersion", "").startswith("3."):
        mv = root.find("ModelVariables")
        for v in list(mv) if mv is not None else []:
            out[v.get("name")] = v.get("unit") if v.tag in ("Float32", "Float64") else None
        return out
    for sv in root.iter("ScalarVariable"):
        real = sv.find("Real")
        out[sv.get("name")] = real.get("unit") if real is not None else None
    return out


def scenario_from_ssp(path, parameter_set: str | None = None,
                      step: float | None = None,
                      stop: float | None = None) -> tuple[dict, Path, str]:
    """(scenario document, folder its FMU paths are relative to, sha256 of the package).
    `step`, `stop`: what --step and --stop-time give (the package need not say)."""
    path = Path(path)
    label = str(path)
    folder = _unpack(path)
    sha = hashlib.sha256(path.read_bytes()).hexdigest()
    ssd_label = f"{label}:{SSD}"
    try:
        root = ET.parse(folder / SSD).getroot()
    except ET.ParseError as e:
        raise BadInput(Issue(f"invalid XML: {e}", file=ssd_label)) from None
    if root.tag != _q("ssd", "SystemStructureDescription"):
        raise BadInput(Issue(f"root element is {root.tag}, not ssd:SystemStructureDescription",
                             file=ssd_label))
    system = root.find(_q("ssd", "System"))
    if system is None:
        raise BadInput(Issue("no ssd:System", file=ssd_label))
    sys_where = f"ssd:System[@name='{system.get('name')}']"
    if system.find(_q("ssd", "Connectors")) is not None and \
            len(system.find(_q("ssd", "Connectors"))):
        raise BadInput(Issue("connectors of the system itself are not supported (only "
                             "connections between components)", file=ssd_label,
                             json_path=f"{sys_where}/ssd:Connectors"))
    issues: list[Issue] = []

    # annotation written by cosim export-ssp
    exp_el = root.find(_q("ssd", "DefaultExperiment"))
    ann = None
    if exp_el is not None:
        for a in exp_el.iter(_q("ssc", "Annotation")):
            if a.get("type") == ANNOTATION_TYPE:
                ann = a.find(f"{{{COSIM_NS}}}Experiment")
    wanted = parameter_set or (ann.get("parameterSet") if ann is not None else None)

    fmus: dict[str, dict] = {}
    units_of: dict[str, dict[str, tuple[str | None, str]]] = {}
    param_units: list[tuple[str, str, str, str]] = []     # (instance, variable, unit, where)
    elements = system.find(_q("ssd", "Elements"))
    for comp in (list(elements) if elements is not None else []):
        name = comp.get("name")
        where = f"{sys_where}/ssd:Elements/ssd:Component[@name='{name}']"
        if comp.tag == _q("ssd", "System"):
            issues.append(Issue("nested systems are not supported", file=ssd_label,
                                json_path=where))
            continue
        if comp.tag != _q("ssd", "Component"):
            continue
        ctype = comp.get("type", FMU_MIME)
        if ctype != FMU_MIME:
            issues.append(Issue(f"component type {ctype!r} is not an FMU ({FMU_MIME})",
                                file=ssd_label, json_path=where))
            continue
        source = comp.get("source")
        if not source:
            issues.append(Issue("component without a source", file=ssd_label, json_path=where))
            continue
        fmu = (folder / source) if (folder / source).is_file() else (path.parent / source)
        if not fmu.is_file():
            issues.append(Issue(f"FMU {source} is neither in the package nor beside it",
                                file=ssd_label, json_path=where))
            continue
        if name in fmus:
            issues.append(Issue(f"a second component named {shown(name)} (names must be "
                                "unique)", file=ssd_label, json_path=where))
            continue
        spec: dict = {"path": str(fmu.resolve())}
        units_of[name] = {}
        for c in comp.iter(_q("ssd", "Connector")):
            real = c.find(_q("ssc", "Real"))
            if real is not None and real.get("unit"):
                cw = f"{where}/ssd:Connectors/ssd:Connector[@name='{c.get('name')}']"
                units_of[name][c.get("name")] = (real.get("unit"), cw)
        params: dict = {}
        for binding in comp.iter(_q("ssd", "ParameterBinding")):
            prefix = binding.get("prefix", "")
            sets = _parameter_sets(binding, folder, ssd_label, f"{where}/ssd:ParameterBinding")
            # the set cosim's annotation names, else the binding's first
            chosen = sets[:1] if wanted is None else [s for s in sets if s[0] == wanted]
            if sets and not chosen:
                have = ", ".join(str(n) for n, _ in sets)
                issues.append(Issue(f"no parameter set {wanted!r} (have: {have})",
                                    file=ssd_label, json_path=f"{where}/ssd:ParameterBinding"))
            for _, values in chosen[:1]:
                for pname, value, unit, pw in values:
                    var = pname[len(prefix):] if prefix and pname.startswith(prefix) else pname
                    params[var] = value
                    if unit:
                        param_units.append((name, var, unit, pw))
        if params:
            spec["parameters"] = params
        fmus[name] = spec
    if not fmus:
        issues.append(Issue("the system has no FMU components", file=ssd_label,
                            json_path=f"{sys_where}/ssd:Elements"))

    # connector units must be the FMUs' own units; parameter values are converted to them
    own_units: dict[str, dict[str, str | None]] = {}
    for inst in fmus:
        try:
            own_units[inst] = _fmu_units(Path(fmus[inst]["path"]))
        except (OSError, KeyError, zipfile.BadZipFile, ET.ParseError):
            pass        # the FMU checks of the scenario say what is wrong with the file
    for inst, declared in units_of.items():
        own = own_units.get(inst)
        if own is None:
            continue
        for var, (unit, where) in declared.items():
            if var in own and own[var] is not None and own[var] != unit:
                issues.append(Issue(f"unit {unit!r} differs from the FMU's unit {own[var]!r}",
                                    file=ssd_label, json_path=where, fmu=inst, variable=var))
    for inst, var, unit, where in param_units:
        own = own_units.get(inst)
        if own is None or var not in own:
            continue    # unknown variables are reported by the checks, with closest names
        value = fmus[inst]["parameters"][var]
        converted = _in_fmu_unit(value, unit, own[var])
        if converted is None:
            has = f"the FMU's unit {own[var]!r}" if own[var] else "the FMU's unit (it has none)"
            issues.append(Issue(f"unit {shown(unit)} cannot be converted to {has} (only SI "
                                "prefixes of it)", file=ssd_label, json_path=where, fmu=inst,
                                variable=var))
        else:
            fmus[inst]["parameters"][var] = converted

    connections = []
    conns = system.find(_q("ssd", "Connections"))
    for j, c in enumerate(list(conns) if conns is not None else []):
        a, b = c.get("startElement"), c.get("endElement")
        where = f"{sys_where}/ssd:Connections/ssd:Connection[{j + 1}]"
        if not a or not b:
            issues.append(Issue("connections to the system's own connectors are not "
                                "supported", file=ssd_label, json_path=where))
            continue
        if c.find(_q("ssc", "LinearTransformation")) is not None or \
                c.find(_q("ssc", "MapTransformation")) is not None:
            issues.append(Issue("connection transformations are not supported",
                                file=ssd_label, json_path=where))
            continue
        missing = [k for k in ("startConnector", "endConnector") if not c.get(k)]
        if missing:
            issues.append(Issue(f"a connection without {' and '.join(missing)}",
                                file=ssd_label, json_path=where))
            continue
        connections.append({"from": f"{a}.{c.get('startConnector')}",
                            "to": f"{b}.{c.get('endConnector')}"})
    if issues:
        raise BadInput(issues)

    experiment: dict = {"algorithm": "jacobi"}
    events = []
    exp_where = "ssd:DefaultExperiment"
    ann_where = f"{exp_where}/ssd:Annotations/ssc:Annotation/cosim:Experiment"
    if exp_el is not None:
        for attr, key in (("startTime", "start"), ("stopTime", "stop")):
            if exp_el.get(attr) is not None:
                experiment[key] = _number(exp_el.get(attr), f"{exp_where}/@{attr}", ssd_label)
    if ann is not None:
        if ann.get("stepSize"):
            experiment["step"] = _number(ann.get("stepSize"), f"{ann_where}/@stepSize",
                                         ssd_label)
        if ann.get("algorithm"):
            experiment["algorithm"] = ann.get("algorithm")
        if ann.get("order"):
            experiment["order"] = ann.get("order").split()
        for j, e in enumerate(ann.findall(f"{{{COSIM_NS}}}Event")):
            events.append(_event(e, f"{ann_where}/cosim:Event[{j + 1}]", ssd_label))
    if step is not None:
        experiment["step"] = float(step)
    if stop is not None:
        experiment["stop"] = float(stop)
    missing = [k for k in ("stop", "step") if k not in experiment]
    if missing:
        raise BadInput(Issue(
            "the package gives no " + " and no ".join(
                {"stop": "stop time (ssd:DefaultExperiment stopTime)",
                 "step": "step size (SSP 1.0 has none; cosim export-ssp writes it in an "
                         "annotation)"}[k] for k in missing)
            + ": give " + " and ".join({"stop": "--stop-time T", "step": "--step H"}[k]
                                       for k in missing), file=ssd_label,
            json_path="ssd:DefaultExperiment"))
    doc = {"format": "1.0", "fmus": fmus, "connections": connections,
           "experiment": experiment, "outputs": {"file": f"{path.stem}.csv"}}
    if system.get("description"):
        doc["description"] = system.get("description")
    if events:
        doc["events"] = events
    return doc, folder, sha


__all__ = ["scenario_from_ssp"]
