"""Scenario files: loading, JSON Schema validation, command-line overrides.

A scenario is a JSON document (format "1.0", schema in cosim/schema/scenario.schema.json).
This module only deals with the document itself; checks against the FMUs live in checks.py.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema

from .errors import BadInput, Issue, shorten, shown
from .names import closest_hint
from .plotspec import PlotSpec, parse_plots

FORMAT_VERSION = "1.0"
ALGORITHMS = ("gauss-seidel", "jacobi")


def schema() -> dict:
    """The published JSON Schema of the scenario format."""
    text = resources.files("cosim").joinpath("schema/scenario.schema.json").read_text("utf-8")
    return json.loads(text)


def json_path(parts) -> str:
    out = "$"
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if re.match(r"^\w+$", p)
                                                    else f"[{json.dumps(p)}]")
    return out


# ---------------------------------------------------------------------------------------------
@dataclass
class Overrides:
    """Command-line style changes applied on top of a scenario (all optional)."""

    set: dict[str, Any] = field(default_factory=dict)  # "instance.variable" -> value
    fmu: dict[str, str] = field(default_factory=dict)  # instance -> .fmu path (relative to cwd)
    stop_time: float | None = None
    step: float | None = None
    algorithm: str | None = None
    fmu_dir: str | None = None  # load every FMU not swapped by --fmu from this folder

    @classmethod
    def from_cli(cls, set_args=(), fmu_args=(), stop_time=None, step=None, algorithm=None,
                 fmu_dir=None):
        issues = []
        sets: dict[str, Any] = {}
        for s in set_args or ():
            name, eq, text = s.partition("=")
            if not eq or "." not in name or not name.split(".", 1)[1]:
                issues.append(Issue(f"expected instance.variable=value, got {s!r}",
                                    json_path="--set"))
                continue
            value = parse_value(text.strip())
            if isinstance(value, float) and not math.isfinite(value):
                issues.append(Issue(f"{shown(text.strip())} is not a finite number (the JSON "
                                    "of a scenario has no NaN or Infinity either)",
                                    json_path=f"--set {name.strip()}"))
                continue
            sets[name.strip()] = value
        fmus: dict[str, str] = {}
        for s in fmu_args or ():
            name, eq, path = s.partition("=")
            if not eq or not name or not path:
                issues.append(Issue(f"expected instance=path.fmu, got {s!r}", json_path="--fmu"))
                continue
            fmus[name.strip()] = path.strip()
        if issues:
            raise BadInput(issues)
        return cls(set=sets, fmu=fmus, stop_time=stop_time, step=step, algorithm=algorithm,
                   fmu_dir=fmu_dir)


def parse_value(text: str):
    """Value of a --set: true/false, integer, float, or string ('"..."' forces a string)."""
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "\"'":
        return text[1:-1]
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


# ---------------------------------------------------------------------------------------------
@dataclass
class InstanceSpec:
    name: str
    path: Path  # resolved
    path_origin: str  # where the path came from: JSON path or "--fmu name=..."
    parameters: dict[str, tuple[Any, str]]  # variable -> (value, origin)
    swapped: bool = False  # path replaced by --fmu


@dataclass
class ConnectionSpec:
    src: str  # "instance.variable" (may contain '*')
    dst: str
    origin: str  # JSON path


@dataclass
class EventSpec:
    time: float
    variable: str  # instance.variable
    value: Any
    origin: str


@dataclass
class Scenario:
    """A scenario document after schema validation and overrides (not yet checked vs FMUs)."""

    file: str  # label used in messages: the path, or "<dict>"
    base_dir: Path
    doc: dict  # the effective document (overrides applied)
    sha256: str  # of the scenario file bytes (or canonical JSON for dicts)
    effective_sha256: str  # of the canonical effective document
    instances: dict[str, InstanceSpec]
    connections: list[ConnectionSpec]
    start: float
    stop: float
    step: float
    algorithm: str
    order: list[str] | None
    unconnected_inputs: str
    one_sided_units: str
    events: list[EventSpec]
    record: list[tuple[str, str]]  # (pattern, origin); empty list = all outputs
    decimation: int
    results_file: str
    plots: list[PlotSpec]
    overrides: Overrides


def _read(source, base_dir, step=None, stop=None) -> tuple[dict, str, Path, str]:
    if isinstance(source, dict):
        doc = copy.deepcopy(source)
        text = json.dumps(doc, sort_keys=True, separators=(",", ":"))
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        return doc, "<dict>", base.resolve(), hashlib.sha256(text.encode()).hexdigest()
    path = Path(source)
    label = str(path)
    if path.suffix.lower() == ".ssp":             # an SSP package: the same document
        from .ssp.read import scenario_from_ssp

        doc, folder, sha = scenario_from_ssp(path, step=step, stop=stop)
        return doc, label, Path(base_dir) if base_dir is not None else folder, sha
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise BadInput(Issue("scenario file not found", file=label)) from None
    except OSError as e:
        raise BadInput(Issue(f"cannot read scenario file: {e.strerror}", file=label)) from None
    doc = parse_json(raw, label)
    base = Path(base_dir) if base_dir is not None else path.resolve().parent
    return doc, label, base, hashlib.sha256(raw).hexdigest()


MAX_DEPTH = 64      # levels of nesting a scenario may have (it needs about 6)


def parse_json(raw: bytes, label: str):
    """A JSON document as cosim reads it: UTF-8, no duplicate keys, no NaN or Infinity, no
    number beyond a double's range, at most MAX_DEPTH levels deep; else BadInput."""
    try:
        doc = json.loads(raw.decode("utf-8"), parse_constant=_NonFinite,
                         parse_float=_float, object_pairs_hook=_object)
    except UnicodeDecodeError as e:
        raise BadInput(Issue(f"not UTF-8 text: {e}", file=label)) from None
    except json.JSONDecodeError as e:
        raise BadInput(Issue(f"invalid JSON at line {e.lineno} column {e.colno}: {e.msg}",
                             file=label)) from None
    except RecursionError:
        doc = None
    if doc is None or _depth(doc) > MAX_DEPTH:
        raise BadInput(Issue(f"the JSON is nested too deeply (more than {MAX_DEPTH} levels)",
                             file=label))
    bad = [Issue(msg, file=label, json_path=json_path(where)) for where, msg in _suspect(doc)]
    if bad:
        raise BadInput(bad)
    return doc


class _NonFinite(str):
    """NaN, Infinity or -Infinity as Python's json module reads them (JSON has none)."""


class _Overflow(str):
    """A number beyond a double's range (1e400), which float() reads as infinity."""


class _Object(dict):
    """A JSON object; `twice`: the keys it had more than once (json keeps the last)."""

    twice: list


def _float(text: str):
    x = float(text)
    return _Overflow(text) if math.isinf(x) else x


def _object(pairs):
    obj = _Object(pairs)
    obj.twice = []
    if len(obj) != len(pairs):
        seen = set()
        obj.twice = [k for k, _ in pairs if k in seen or seen.add(k)]
    return obj


def _depth(doc) -> int:
    """Levels of nesting, counted without recursion (a deep document must not blow the
    stack of the code that reads it)."""
    deepest, stack = 0, [(doc, 1)]
    while stack:
        node, d = stack.pop()
        if isinstance(node, (dict, list)):
            deepest = max(deepest, d)
            stack.extend((v, d + 1) for v in (node.values() if isinstance(node, dict)
                                             else node))
    return deepest


def _suspect(node, where=()):
    """(path, message) of every value JSON or a double cannot hold, every duplicate key."""
    if isinstance(node, _NonFinite):
        yield list(where), f"{node} is not a number JSON allows (write a finite number)"
    elif isinstance(node, _Overflow):
        yield list(where), f"{shorten(str(node))} is beyond a double's range"
    elif isinstance(node, dict):
        for k in getattr(node, "twice", ()):
            yield list(where), f"duplicate key {json.dumps(shorten(k))} (give each key once)"
        for k, v in node.items():
            yield from _suspect(v, (*where, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _suspect(v, (*where, i))


def read_document(source) -> dict:
    """A scenario file's document, read and checked against the schema as `cosim run` reads
    it (BadInput otherwise); no overrides, no checks against the FMUs."""
    doc, label, _, _ = _read(source, None)
    issues = validate_schema(doc, label)
    if issues:
        raise BadInput(issues)
    return doc


def validate_schema(doc, label: str) -> list[Issue]:
    validator = jsonschema.Draft202012Validator(schema())
    issues = []
    for err in sorted(validator.iter_errors(doc), key=lambda e: list(map(str, e.absolute_path))):
        issues.append(Issue(f"schema: {err.message}", file=label,
                            json_path=json_path(err.absolute_path)))
    return issues


def load_scenario(source, overrides: Overrides | None = None, base_dir=None) -> Scenario:
    """Read a scenario (JSON path, SSP package path or dict), validate it against the schema
    and apply overrides.

    FMU paths are relative to the scenario file's directory (or base_dir, default cwd, for
    dicts); --fmu paths are relative to the current directory.
    """
    overrides = overrides or Overrides()
    doc, label, base, sha = _read(source, base_dir, overrides.step, overrides.stop_time)
    issues = validate_schema(doc, label)
    if issues:
        raise BadInput(issues)

    exp = doc["experiment"]
    if overrides.stop_time is not None:
        exp["stop"] = float(overrides.stop_time)
    if overrides.step is not None:
        exp["step"] = float(overrides.step)
    if overrides.algorithm is not None:
        if overrides.algorithm not in ALGORITHMS:
            raise BadInput(Issue(f"unknown algorithm {overrides.algorithm!r}; "
                                 f"use one of {', '.join(ALGORITHMS)}", json_path="--algorithm"))
        exp["algorithm"] = overrides.algorithm
    if exp["step"] <= 0:
        raise BadInput(Issue("step size must be > 0", file=label, json_path="--step"))

    instances: dict[str, InstanceSpec] = {}
    for name, spec in doc["fmus"].items():
        params = {k: (v, json_path(["fmus", name, "parameters", k]))
                  for k, v in spec.get("parameters", {}).items()}
        instances[name] = InstanceSpec(name, (base / spec["path"]).resolve(),
                                       json_path(["fmus", name, "path"]), params)
    bad = []
    if overrides.fmu_dir is not None:
        folder = Path(overrides.fmu_dir).resolve()
        if not folder.is_dir():
            raise BadInput(Issue(f"--fmu-dir {overrides.fmu_dir}: not a directory",
                                 json_path="--fmu-dir"))
        for name, inst in instances.items():
            inst.path = folder / inst.path.name
            inst.path_origin = f"--fmu-dir {overrides.fmu_dir} (file name from " \
                               f"{inst.path_origin})"
            doc["fmus"][name]["path"] = str(inst.path)
    for name, path in overrides.fmu.items():
        if name not in instances:
            bad.append(Issue(f"--fmu names unknown instance {name!r}; instances: "
                             f"{', '.join(instances)}{closest_hint(name, instances)}",
                             file=label, json_path="--fmu", fmu=None))
            continue
        instances[name].path = Path(path).resolve()
        instances[name].path_origin = f"--fmu {name}={path}"
        instances[name].swapped = True
        doc["fmus"][name]["path"] = str(Path(path).resolve())
    for qname, value in overrides.set.items():
        inst, var = qname.split(".", 1)
        if inst not in instances:
            bad.append(Issue(f"--set names unknown instance {inst!r}; instances: "
                             f"{', '.join(instances)}{closest_hint(inst, instances)}",
                             file=label, json_path=f"--set {qname}"))
            continue
        instances[inst].parameters[var] = (value, f"--set {qname}={value!r}")
        doc["fmus"][inst].setdefault("parameters", {})[var] = value
    if bad:
        raise BadInput(bad)

    connections = [ConnectionSpec(c["from"], c["to"], json_path(["connections", i]))
                   for i, c in enumerate(doc.get("connections", []))]
    events = [EventSpec(float(e["time"]), e["variable"], e["value"], json_path(["events", i]))
              for i, e in enumerate(doc.get("events", []))]
    out = doc.get("outputs", {})
    record = [(v, json_path(["outputs", "variables", i]))
              for i, v in enumerate(out.get("variables", []))]
    plots = parse_plots(out)
    canon = json.dumps(doc, sort_keys=True, separators=(",", ":"))
    return Scenario(
        file=label,
        base_dir=base,
        doc=doc,
        sha256=sha,
        effective_sha256=hashlib.sha256(canon.encode()).hexdigest(),
        instances=instances,
        connections=connections,
        start=float(exp.get("start", 0.0)),
        stop=float(exp["stop"]),
        step=float(exp["step"]),
        algorithm=exp.get("algorithm", "gauss-seidel"),
        order=list(exp["order"]) if "order" in exp else None,
        unconnected_inputs=exp.get("unconnected_inputs", "error"),
        one_sided_units=exp.get("one_sided_units", "warn"),
        events=events,
        record=record,
        decimation=int(out.get("decimation", 1)),
        results_file=out.get("file", "results.csv"),
        plots=plots,
        overrides=overrides,
    )
