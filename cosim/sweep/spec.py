"""What a sweep is: the parsed options (--vary grids, --success conditions), the SweepSpec
built from them, the defaults next to the scenario (SCENARIO_STEM.sweep.json), the base values
of a one-at-a-time sweep, and the checks made before any case runs."""

from __future__ import annotations

import math
import operator
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import BadInput, Issue
from ..plugins import load_function
from ..scenario import parse_json, parse_value
from .cases import Case, Vary, expand
from .fingerprint import fingerprint, legacy_fingerprint

DEFAULT_METRICS = "cosim.sweep.case:final_values"
NAME_RE = re.compile(r"^[A-Za-z_][\w-]*\.[^\s=]+$")


# --- --vary ----------------------------------------------------------------------------------

def _number(text: str, what: str, arg: str):
    v = parse_value(text.strip())
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise BadInput(Issue(f"{what} must be a number, got {text!r} in {arg!r}",
                             json_path="--vary"))
    return v


def parse_vary(text: str) -> Vary:
    """'inst.var=start:stop:num' (num values, evenly spaced, ends included) or
    'inst.var=v1,v2,...' (a list: numbers, true/false or strings)."""
    name, eq, spec = text.partition("=")
    name = name.strip()
    if not eq or not NAME_RE.match(name) or not spec.strip():
        raise BadInput(Issue(f"expected instance.variable=start:stop:num or "
                             f"instance.variable=v1,v2,..., got {text!r}", json_path="--vary"))
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise BadInput(Issue(f"expected start:stop:num, got {spec!r} in {text!r}",
                                 json_path="--vary"))
        start = _number(parts[0], "start", text)
        stop = _number(parts[1], "stop", text)
        num = _number(parts[2], "num", text)
        if not isinstance(num, int) or num < 1:
            raise BadInput(Issue(f"num must be a positive integer, got {parts[2]!r} in "
                                 f"{text!r}", json_path="--vary"))
        if num == 1:
            vals = [start]
        else:
            grid = np.linspace(float(start), float(stop), num)
            if (isinstance(start, int) and isinstance(stop, int)
                    and all(float(g).is_integer() for g in grid)):
                vals = [int(round(float(g))) for g in grid]
            else:
                vals = [float(g) for g in grid]
                vals[0], vals[-1] = float(start), float(stop)
    else:
        vals = [parse_value(p.strip()) for p in spec.split(",")]
        if any(p.strip() == "" for p in spec.split(",")):
            raise BadInput(Issue(f"empty value in {text!r}", json_path="--vary"))
    seen: list = []
    for v in vals:
        if v not in seen:
            seen.append(v)
    return Vary(name, tuple(seen), text)


# --- --success -------------------------------------------------------------------------------

OPS = {"<=": operator.le, ">=": operator.ge, "==": operator.eq, "!=": operator.ne,
       "<": operator.lt, ">": operator.gt}
COND_RE = re.compile(r"^\s*([A-Za-z_][\w.]*)\s*(<=|>=|==|!=|<|>)?\s*(.*?)\s*$")


@dataclass(frozen=True)
class Condition:
    metric: str
    op: str | None
    value: float | None
    text: str

    def holds(self, metrics: dict) -> bool:
        v = metrics.get(self.metric)
        if v is None:
            return False
        if self.op is None:
            return bool(v) and not (isinstance(v, float) and math.isnan(v))
        try:
            return bool(OPS[self.op](float(v), self.value))
        except (TypeError, ValueError):
            return False


def parse_condition(text: str) -> Condition:
    """'metric<value' (<, <=, >, >=, ==, !=) or a bare metric name (true when truthy)."""
    m = COND_RE.match(text)
    if not m or (m.group(2) is None) != (m.group(3) == ""):
        raise BadInput(Issue(f"expected metric<value (or <=, >, >=, ==, !=) or a metric name, "
                             f"got {text!r}", json_path="--success"))
    if m.group(2) is None:
        return Condition(m.group(1), None, None, text)
    try:
        value = float(m.group(3))
    except ValueError:
        raise BadInput(Issue(f"threshold must be a number, got {m.group(3)!r} in {text!r}",
                             json_path="--success")) from None
    return Condition(m.group(1), m.group(2), value, text)


def success_of(rec: dict, conditions: list[Condition]) -> bool | None:
    if not conditions:
        return None
    return rec.get("status") == "ok" and all(c.holds(rec.get("metrics", {}))
                                              for c in conditions)


# --- the sweep's definition ------------------------------------------------------------------

@dataclass
class SweepSpec:
    scenario: Path
    base_dir: Path
    varies: list[Vary]
    n_seeds: int = 1
    seed_params: list[str] = field(default_factory=list)
    one_at_a_time: bool = False
    base: dict = field(default_factory=dict)    # base values (one at a time)
    sets: dict = field(default_factory=dict)    # fixed --set values
    fmus: dict = field(default_factory=dict)
    stop_time: float | None = None
    step: float | None = None
    algorithm: str | None = None
    metrics: str = DEFAULT_METRICS
    success: list[Condition] = field(default_factory=list)
    timeout: float | None = None

    def _overrides(self) -> dict:
        return {"sets": self.sets, "fmus": self.fmus, "stop_time": self.stop_time,
                "step": self.step, "algorithm": self.algorithm}

    def fingerprint(self) -> dict:
        """What the case ids hash besides each case's values (sweep/fingerprint.py)."""
        return fingerprint(self.scenario, self._overrides())

    def cases(self) -> list[Case]:
        """The cases, each with its id and the id a sweep before the results form gave it."""
        return expand(self.varies, self.n_seeds, self.seed_params, self.fingerprint(),
                      self.one_at_a_time, self.base,
                      legacy_fingerprint(self.scenario, self._overrides()))

    def case_spec(self, case: Case) -> dict:
        return {"scenario": str(self.scenario), "base_dir": str(self.base_dir),
                "sets": {**self.sets, **case.sets()}, "fmus": self.fmus,
                "stop_time": self.stop_time, "step": self.step, "algorithm": self.algorithm,
                "metrics": self.metrics, "pythonpath": [os.getcwd()], "cwd": os.getcwd()}

    def describe(self) -> dict:
        return {"scenario": str(self.scenario), "varies": [v.text for v in self.varies],
                "values": {v.name: list(v.values) for v in self.varies},
                "one_at_a_time": self.one_at_a_time, "base": self.base,
                "seeds": self.n_seeds, "seed_params": self.seed_params,
                "sets": self.sets, "fmus": self.fmus, "stop_time": self.stop_time,
                "step": self.step, "algorithm": self.algorithm, "metrics": self.metrics,
                "success": [c.text for c in self.success], "fingerprint": self.fingerprint()}


def sidecar(scenario: Path) -> tuple[dict, Path | None]:
    """Defaults from SCENARIO_STEM.sweep.json next to the scenario (if present)."""
    p = scenario.with_name(scenario.stem + ".sweep.json")
    if not os.path.isfile(p):          # False also for a name too long to exist
        return {}, None
    doc = parse_json(p.read_bytes(), str(p))
    if not isinstance(doc, dict):
        raise BadInput(Issue("expected an object", file=str(p)))
    known = {"metrics", "seed_params", "success", "description"}
    unknown = sorted(set(doc) - known)
    if unknown:
        raise BadInput(Issue(f"unknown key(s) {', '.join(unknown)}; known: "
                             f"{', '.join(sorted(known))}", file=str(p)))
    return doc, p


def base_values(doc: dict, varies: list[Vary], sets: dict, file: str) -> dict:
    """The scenario's value of each varied parameter (one-at-a-time sweeps)."""
    base, issues = {}, []
    for v in varies:
        if v.name in sets:
            base[v.name] = sets[v.name]
            continue
        inst, _, var = v.name.partition(".")
        params = (doc.get("fmus", {}).get(inst) or {}).get("parameters") or {}
        if var in params:
            base[v.name] = params[var]
        else:
            issues.append(Issue(f"--one-at-a-time needs the base value of {v.name}: give it "
                                f"in the scenario's parameters or with --set", file=file,
                                json_path=f"$.fmus.{inst}.parameters"))
    if issues:
        raise BadInput(issues)
    return base


def check_spec(spec: SweepSpec) -> None:
    """Bad input before anything runs: the scenario, the variables, the metrics function."""
    from ..api import check
    from ..finishing import load_metrics
    from ..fmi import INT_TYPES

    issues = []
    for name in spec.seed_params:
        if not NAME_RE.match(name):
            issues.append(Issue(f"expected instance.variable, got {name!r}",
                                json_path="--seed-param"))
    clash = sorted({v.name for v in spec.varies} & set(spec.seed_params))
    if clash:
        issues.append(Issue(f"{', '.join(clash)} is both varied and a seed parameter",
                            json_path="--vary"))
    names = [v.name for v in spec.varies]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        issues.append(Issue(f"{', '.join(dup)} varied twice", json_path="--vary"))
    try:
        load_function(spec.metrics)
    except ValueError as e:
        issues.append(Issue(f"metrics function: {e}", json_path="--metrics"))
    if issues:
        raise BadInput(issues)
    first = spec.cases()[0] if spec.n_seeds > 0 else None
    sets = {**spec.sets, **(first.sets() if first else {})}
    for v in spec.varies:        # every varied variable, with its first grid value
        sets.setdefault(v.name, v.values[0])
    ck = check(spec.scenario, sets=sets, fmus=spec.fmus, stop_time=spec.stop_time,
               step=spec.step, algorithm=spec.algorithm, base_dir=spec.base_dir)
    if ck.scenario.doc.get("metrics"):   # each case's run loads it: else every case fails
        try:
            load_metrics(ck.scenario.doc["metrics"], ck.scenario.file)
        except BadInput as e:
            issues.extend(e.issues)
    for name in spec.seed_params:        # a seed is an integer: a Real would take it as well
        inst, _, var = name.partition(".")
        v = ck.infos[inst].variables[var]
        if v.type not in INT_TYPES:
            issues.append(Issue(f"a seed parameter must be an integer parameter; {var} is "
                                f"{'an' if v.type[0] in 'AEIOU' else 'a'} {v.type}",
                                json_path="--seed-param", fmu=inst, variable=var))
    if issues:
        raise BadInput(issues)
