"""Export a checked scenario as an SSP 1.0 package (System Structure and Parameterization).

The package is a zip holding
  SystemStructure.ssd   one ssd:System with a ssd:Component per FMU instance (its inputs,
                        outputs and parameters as connectors, with units; an Enumeration's
                        as ssc:Integer, see ssc_type), one ssd:Connection
                        per resolved connection (patterns expanded), the scenario's parameter
                        values as one inline parameter set (PARAMETER_SET), the FMUs'
                        enumeration types with their items (ssd:Enumerations), the unit
                        definitions (ssd:Units, from the FMUs' UnitDefinitions) and a
                        ssd:DefaultExperiment (start, stop; step size, algorithm, stepping
                        order and events as an annotation, since SSP 1.0 has no place for them);
                        OpenModelica's annotation on the system and the experiment (the kind
                        of system, its master and step, a result file), which OMSimulator's
                        command line needs to run the package
  resources/<file>.fmu  the FMUs (one copy per distinct file)
  resources/events.xml  the scenario's events in the scenario format of ecos (only when the
                        scenario has events); also written beside the .ssp (see export_ssp)

Nothing here knows any particular model: the scenario and the FMUs' model descriptions are
the only inputs.
"""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from ..checks import Checked
from ..enums import name_of
from ..fmi import SSC_TYPE, SSC_TYPE3
from .format import (
    ANNOTATION_TYPE,
    COSIM_NS,
    FMU_MIME,
    NS,
    OMS_ANNOTATION_TYPE,
    OMS_MASTER,
    OMS_NS,
    OMS_PREFIX,
    PARAMETER_SET,
)

ECOS_NS = "http://github.com/Ecos-platform/ecos"
CONNECTOR_CAUSALITIES = ("input", "output", "parameter", "calculatedParameter")


def ssc_type(v, enumerations: bool = False) -> str | None:
    """The SSP connector type of an FMI 2 or FMI 3 variable (None: not a connector).

    An Enumeration's is ssc:Integer, as FMI sets it through its Integer (FMI 3: Int64)
    functions: libcosim aborts on an ssc:Enumeration connector ("Don't know how to handle
    Enumeration type"). enumerations=True gives SSP's own ssc:Enumeration of the SSD's
    enumeration types instead (cosim and ecos read either)."""
    if getattr(v, "shape", ()):
        return None
    if enumerations and _is_enumeration(v):
        return "Enumeration"
    return (SSC_TYPE3 if getattr(v, "fmi", 2) == 3 else SSC_TYPE).get(v.type)


def _is_enumeration(v) -> bool:
    """An FMI Enumeration with its items (a scalar one: a connector)."""
    return bool(getattr(v, "items", ())) and not getattr(v, "shape", ())

for _p, _u in NS.items():
    ET.register_namespace(_p, _u)
ET.register_namespace("cosim", COSIM_NS)
ET.register_namespace(OMS_PREFIX, OMS_NS)


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _num(x: float) -> str:
    """Shortest text that reads back as the same double."""
    return repr(float(x))


def _value_text(vtype: str, value, v=None) -> str:
    """A value as SSP writes it; an Enumeration (of variable v) by its item's name."""
    if vtype == "Real":
        return _num(value)
    if vtype == "Enumeration":
        return name_of(v, value)
    if vtype == "Integer":
        return str(int(value))
    if vtype == "Boolean":
        return "true" if value else "false"
    return str(value)


def _oms_annotation(parent: ET.Element, **information: str) -> ET.Element:
    """OpenModelica's annotation as the first of `parent`'s annotations (OMSimulator reads only
    the first); returns its oms:SimulationInformation."""
    anns = ET.SubElement(parent, _q("ssd", "Annotations"))
    ann = ET.SubElement(anns, _q("ssc", "Annotation"), {"type": OMS_ANNOTATION_TYPE})
    oms = ET.SubElement(ann, f"{{{OMS_NS}}}Annotations")
    return ET.SubElement(oms, f"{{{OMS_NS}}}SimulationInformation", information)


def unit_definitions(fmu: Path) -> dict[str, dict[str, str]]:
    """unit name -> BaseUnit attributes, from an FMU's modelDescription UnitDefinitions."""
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    out = {}
    for u in root.iter("Unit"):
        base = u.find("BaseUnit")
        out[u.get("name")] = dict(base.attrib) if base is not None else {}
    return out


def _fmu_names(ck: Checked) -> dict[str, str]:
    """instance -> archive path of its FMU, one copy per distinct file, unique names."""
    by_file: dict[Path, str] = {}
    used: set[str] = set()
    out = {}
    for inst, info in ck.infos.items():
        p = Path(info.path).resolve()
        if p not in by_file:
            stem, n = p.stem, 1
            name = f"{stem}.fmu"
            while name in used:
                n += 1
                name = f"{stem}_{n}.fmu"
            used.add(name)
            by_file[p] = f"resources/{name}"
        out[inst] = by_file[p]
    return out


def _enumeration_names(ck: Checked) -> dict[tuple, str]:
    """(declared type, items) -> its name in the SSD's ssd:Enumerations, one per distinct
    enumeration of the FMUs' variables (a name two different ones share gets _2, _3)."""
    out: dict[tuple, str] = {}
    for info in ck.infos.values():
        for v in info.variables.values():
            key = (v.declared_type, v.items)
            if not _is_enumeration(v) or key in out:
                continue
            base = v.declared_type or "Enumeration"
            name, n = base, 1
            while name in out.values():
                n += 1
                name = f"{base}_{n}"
            out[key] = name
    return out


def system_structure(ck: Checked, name: str | None = None,
                     enumerations: bool = False) -> bytes:
    """The SystemStructure.ssd of a checked scenario; enumerations: Enumeration connectors as
    ssc:Enumeration (see ssc_type)."""
    sc = ck.scenario
    enums = _enumeration_names(ck)
    sys_name = name or (Path(sc.file).stem if sc.file != "<dict>" else "system")
    sources = _fmu_names(ck)
    root = ET.Element(_q("ssd", "SystemStructureDescription"),
                      {"name": sys_name, "version": "1.0", "generationTool": "cosim"})
    desc = sc.doc.get("description")
    system = ET.SubElement(root, _q("ssd", "System"), {"name": sys_name})
    if desc:
        system.set("description", desc)
    elements = ET.SubElement(system, _q("ssd", "Elements"))
    used_units: dict[str, dict[str, str]] = {}
    for inst in sc.instances:
        info = ck.infos[inst]
        units = unit_definitions(info.path)
        comp = ET.SubElement(elements, _q("ssd", "Component"),
                             {"name": inst, "type": FMU_MIME, "source": sources[inst]})
        conns = ET.SubElement(comp, _q("ssd", "Connectors"))
        for v in info.variables.values():
            vt = ssc_type(v, enumerations)
            if v.causality not in CONNECTOR_CAUSALITIES or vt is None:
                continue
            c = ET.SubElement(conns, _q("ssd", "Connector"), {"name": v.name,
                                                             "kind": v.causality})
            if v.description:
                c.set("description", v.description)
            t = ET.SubElement(c, _q("ssc", vt))
            if vt == "Enumeration":
                t.set("name", enums[(v.declared_type, v.items)])
            if vt == "Real" and v.unit:
                t.set("unit", v.unit)
                used_units[v.unit] = units.get(v.unit, {})
        values = ck.start_values.get(inst, [])
        if values:
            binds = ET.SubElement(comp, _q("ssd", "ParameterBindings"))
            bind = ET.SubElement(binds, _q("ssd", "ParameterBinding"))
            pv = ET.SubElement(bind, _q("ssd", "ParameterValues"))
            ps = ET.SubElement(pv, _q("ssv", "ParameterSet"),
                               {"version": "1.0", "name": PARAMETER_SET})
            params = ET.SubElement(ps, _q("ssv", "Parameters"))
            for v, value in values:
                p = ET.SubElement(params, _q("ssv", "Parameter"), {"name": v.name})
                vt = ssc_type(v)    # an Enumeration by value: ecos refuses ssv:Enumeration
                el = ET.SubElement(p, _q("ssv", vt), {"value": _value_text(vt, value)})
                if vt == "Real" and v.unit:
                    el.set("unit", v.unit)
                    used_units[v.unit] = units.get(v.unit, {})
    connections = ET.SubElement(system, _q("ssd", "Connections"))
    for c in ck.connections:
        ET.SubElement(connections, _q("ssd", "Connection"), {
            "startElement": c.src, "startConnector": c.src_var.name,
            "endElement": c.dst, "endConnector": c.dst_var.name})
    # every component is a co-simulation FMU, stepped at the scenario's step
    info = _oms_annotation(system)
    ET.SubElement(info, f"{{{OMS_NS}}}FixedStepMaster",
                  {"description": OMS_MASTER, "stepSize": _num(sc.step)})
    if enums:                           # SSP 1.0: after the system, before the units
        enums_el = ET.SubElement(root, _q("ssd", "Enumerations"))
        for (_, items), ename in enums.items():
            e = ET.SubElement(enums_el, _q("ssc", "Enumeration"), {"name": ename})
            for item, value in items:
                ET.SubElement(e, _q("ssc", "Item"), {"name": item, "value": str(value)})
    if used_units:
        units_el = ET.SubElement(root, _q("ssd", "Units"))
        for uname in sorted(used_units):
            u = ET.SubElement(units_el, _q("ssc", "Unit"), {"name": uname})
            ET.SubElement(u, _q("ssc", "BaseUnit"), used_units[uname])
    exp = ET.SubElement(root, _q("ssd", "DefaultExperiment"),
                        {"startTime": _num(sc.start), "stopTime": _num(sc.stop)})
    # OMSimulator writes no results unless told a file (its --resultFile overrides this one)
    _oms_annotation(exp, resultFile=f"{sys_name}_res.csv", loggingInterval="0",
                    bufferSize="10")
    anns = exp.find(_q("ssd", "Annotations"))
    ann = ET.SubElement(anns, _q("ssc", "Annotation"), {"type": ANNOTATION_TYPE})
    ex = ET.SubElement(ann, f"{{{COSIM_NS}}}Experiment",
                       {"stepSize": _num(sc.step), "algorithm": sc.algorithm,
                        "order": " ".join(ck.order), "parameterSet": PARAMETER_SET})
    for e in ck.events:                 # cosim's own: an Enumeration's by item name
        et = ssc_type(e.var, enumerations=True)
        ET.SubElement(ex, f"{{{COSIM_NS}}}Event",
                      {"time": _num(e.time), "variable": f"{e.instance}.{e.var.name}",
                       "type": et, "value": _value_text(et, e.value, e.var)})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def ecos_scenario(ck: Checked) -> bytes | None:
    """The scenario's events as an ecos scenario file (None when there are none).

    ecos applies an action at the first step whose time t satisfies t > time or
    |t - time| < eps; eps is half a step, so the action lands on the event's grid point
    whatever rounding ecos's accumulated time has."""
    if not ck.events:
        return None
    tags = {"Real": "real", "Integer": "integer", "Boolean": "boolean", "String": "string"}
    ET.register_namespace("ecos", ECOS_NS)
    root = ET.Element(f"{{{ECOS_NS}}}Scenario")
    eps = _num(ck.scenario.step / 2)
    for e in ck.events:
        a = ET.SubElement(root, f"{{{ECOS_NS}}}action", {"t": _num(e.time), "eps": eps})
        var = ET.SubElement(a, f"{{{ECOS_NS}}}variable", {"id": f"{e.instance}::{e.var.name}"})
        vt = ssc_type(e.var)            # ecos sets an Enumeration by its value
        ET.SubElement(var, f"{{{ECOS_NS}}}{tags[vt]}", {"value": _value_text(vt, e.value)})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def export_ssp(ck: Checked, out: str | os.PathLike, name: str | None = None,
               enumerations: bool = False) -> dict:
    """Write the SSP package for a checked scenario to `out` (a .ssp file); enumerations:
    Enumeration connectors as ssc:Enumeration (see ssc_type).

    When the scenario has events, they are also written beside it as <stem>.events.xml
    (ecos's --scenarioConfig needs a file on disk). Returns the paths written."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    ssd = system_structure(ck, name, enumerations)
    events = ecos_scenario(ck)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        done = set()
        for inst, arc in _fmu_names(ck).items():
            if arc not in done:
                done.add(arc)
                z.write(ck.infos[inst].path, arc)
        if events is not None:
            z.writestr("resources/events.xml", events)
    tmp = out.with_name(out.name + ".part")
    tmp.write_bytes(buf.getvalue())
    os.replace(tmp, out)
    written = {"ssp": str(out)}
    if events is not None:
        ev = out.with_name(out.stem + ".events.xml")
        ev.write_bytes(events)
        written["events"] = str(ev)
    return written


__all__ = ["export_ssp", "system_structure", "ecos_scenario", "PARAMETER_SET",
           "unit_definitions"]
