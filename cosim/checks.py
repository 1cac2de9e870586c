"""Every check done before any FMU is stepped; the result is a fully resolved scenario.

Policies (documented in docs/master.md):
- connections go from an output to an input, between variables of the same kind of value
  (FMI 2 Real = FMI 3 Float64, FMI 2 Integer = FMI 3 Int32, Boolean = Boolean, an FMI 3
  integer or Float32 type only with itself, an Enumeration only with the same enumeration of
  the same FMI version; String, Binary, Clock and arrays are not connected); no conversion of
  values (FMI 3's one-byte Booleans and FMI 2's int Booleans carry the same 0/1);
- units: equal units pass, no unit on both sides passes, different units fail; a unit on one
  side only gives a warning (experiment.one_sided_units = "error" makes it an error);
- every input is connected or given a value in fmus.<name>.parameters (or --set), never both,
  and never fed by two connections (experiment.unconnected_inputs = "use-start" downgrades an
  unconnected input without value to a warning and keeps the FMU's start value);
- events may set unconnected inputs and tunable parameters, on grid points only.
"""

from __future__ import annotations

import math
import posixpath
import re
from dataclasses import dataclass, field

from .arrays import array_size, elements, recordable_array
from .connections import Connection, ConnectionChecks
from .enums import resolve as resolve_enum
from .errors import BadInput, Issue, shown
from .modeldesc import FmuReadError, ModelInfo, Variable, read_model_info
from .names import closest, expand_pattern, is_pattern, split_name
from .plotspec import check_plots
from .scenario import Scenario
from .values import a_or_an, as_json, connectable, json_kind, range_note, type_words, value_fits

GRID_TOL = 1e-6  # tolerance, in steps, for a time to count as a grid point
MAX_STEPS = 10**9  # a run of more steps would not end in any sensible time (~1e7 steps/s)


@dataclass
class Event:
    step: int
    time: float
    instance: str
    var: Variable
    value: object
    origin: str


@dataclass
class Checked:
    """A scenario that passed every check, resolved against its FMUs."""

    scenario: Scenario
    infos: dict[str, ModelInfo]
    connections: list[Connection]
    order: list[str]  # stepping order (declaration order for Jacobi unless given)
    order_derived: bool
    n_steps: int
    events: list[Event]
    record: list[tuple[str, Variable]]  # recorded variables, in column order
    start_values: dict[str, list[tuple[Variable, object]]]  # instance -> [(var, value)]
    warnings: list[Issue] = field(default_factory=list)

    def time_of(self, k: int) -> float:
        return self.scenario.start + k * self.scenario.step



class _Checker(ConnectionChecks):
    def __init__(self, sc: Scenario):
        self.sc = sc
        self.issues: list[Issue] = []
        self.infos: dict[str, ModelInfo] = {}
        self.swap_missing: dict[str, list[tuple[str, str]]] = {}  # inst -> [(var, origin)]

    def err(self, message, json_path=None, fmu=None, variable=None, severity="error"):
        self.issues.append(Issue(message, file=self.sc.file, json_path=json_path, fmu=fmu,
                                 variable=variable, severity=severity))

    # -- lookups ------------------------------------------------------------------------------
    def instance(self, name: str, origin: str) -> ModelInfo | None:
        """ModelInfo of an instance, or None (after reporting) when unknown/unreadable."""
        if name in self.infos:
            return self.infos[name]
        if name not in self.sc.instances:
            hint = closest(name, self.sc.instances)
            self.err(f"unknown FMU instance {name!r}; instances: "
                     f"{', '.join(self.sc.instances)}"
                     + (f" (closest: {', '.join(hint)})" if hint else ""), origin, fmu=name)
        return None  # unreadable FMUs were reported already

    def variable(self, inst: str, var: str, origin: str, wanted: str = "variable"):
        info = self.instance(inst, origin)
        if info is None:
            return None
        v = info.variables.get(var)
        if v is None:
            if self.sc.instances[inst].swapped:
                self.swap_missing.setdefault(inst, []).append((var, origin))
                return None
            hint = closest(var, info.variables)
            self.err(f"unknown {wanted} {var!r} in FMU {info.path.name}"
                     + (f"; closest names: {', '.join(hint)}" if hint else ""),
                     origin, fmu=inst, variable=var)
        return v

    # -- the checks ---------------------------------------------------------------------------
    def load_fmus(self):
        for name, spec in self.sc.instances.items():
            try:
                info = self.infos[name] = read_model_info(spec.path)
            except FmuReadError as e:
                self.err(str(e), spec.path_origin, fmu=name)
                continue
            for prob in info.problems:
                self.err(f"FMU validation ({info.path.name}): {prob}", spec.path_origin,
                         fmu=name, severity="warning")

    def check_experiment(self) -> int | None:
        sc = self.sc
        ov = sc.overrides
        # an error caused by the command line names the option, not the file's value
        stop_at = "--stop-time" if ov.stop_time is not None else "$.experiment.stop"
        step_at = "--step" if ov.step is not None else "$.experiment.step"
        bad = [(what, x, at) for what, x, at in (
            ("start", sc.start, "$.experiment.start"), ("stop", sc.stop, stop_at),
            ("step size", sc.step, step_at)) if not math.isfinite(x)]
        for what, x, at in bad:
            self.err(f"{what} ({x!r}) must be a finite number", at)
        if bad:
            return None
        span = sc.stop - sc.start
        if span <= 0:
            self.err(f"stop ({sc.stop!r}) must be greater than start ({sc.start!r})", stop_at)
            return None
        x = span / sc.step
        n = round(x)
        if n < 1 or abs(x - n) > GRID_TOL:
            self.err(f"stop - start = {span!r} is not a whole number of steps of {sc.step!r} "
                     f"({x!r} steps); choose stop = {sc.start + max(n, 1) * sc.step!r} "
                     f"or another step", step_at if ov.step is not None or
                     ov.stop_time is None else stop_at)
            return None
        if n > MAX_STEPS:
            steps = str(n) if n < 10**16 else f"{x:.3e}"      # not 300 digits
            self.err(f"stop - start = {span!r} s is {steps} steps of {sc.step!r} s; cosim runs "
                     f"at most {MAX_STEPS} steps: choose a larger step or a shorter run", stop_at)
            return None
        return n

    def check_parameters(self) -> dict[str, list[tuple[Variable, object]]]:
        out: dict[str, list[tuple[Variable, object]]] = {}
        for inst, spec in self.sc.instances.items():
            out[inst] = []
            for var, (value, origin) in spec.parameters.items():
                v = self.variable(inst, var, origin, "parameter")
                if v is None:
                    continue
                if v.causality == "structuralParameter":
                    self.err("cannot be given a value: it is a structural parameter (FMI 3), "
                             "which needs configuration mode; cosim does not support it",
                             origin, inst, var)
                    continue
                if v.shape:
                    self.err(f"cannot be given a value: it is an array {list(v.shape)} "
                             f"(cosim records FMI 3 arrays but sets no array values)",
                             origin, inst, var)
                    continue
                if v.causality not in ("parameter", "input"):
                    self.err(f"cannot be given a start value: it is {a_or_an(v.causality)} "
                             f"(only parameters and inputs can)", origin, inst, var)
                    continue
                if v.variability == "constant":
                    self.err("cannot be given a value: it is a constant", origin, inst, var)
                    continue
                if v.initial == "calculated":
                    self.err("cannot be given a value: it is calculated by the FMU "
                             "(initial=calculated)", origin, inst, var)
                    continue
                # an item's name gives its value
                value, why = resolve_enum(v, value, self.infos[inst].path.name)
                if why:
                    self.err(why, origin, inst, var)
                    continue
                if not value_fits(v, value):
                    self.err(f"type mismatch: value {as_json(value)} ({json_kind(value)}) "
                             f"for {v.type} variable{range_note(v, value)} (no conversion is "
                             f"done)", origin, inst, var)
                    continue
                out[inst].append((v, value))
        return out


    def check_events(self, n_steps: int | None) -> list[Event]:
        sc = self.sc
        events: list[Event] = []
        seen: dict[tuple[int, str], str] = {}
        for e in sc.events:
            inst, var = split_name(e.variable)
            v = self.variable(inst, var, e.origin + ".variable")
            if v is None:
                continue
            path = e.origin + ".variable"
            if v.causality == "input":
                c = self._fed.get((inst, var))
                if c is not None:
                    self.err(f"an event cannot set a connected input (the connection from "
                             f"{c.src}.{c.src_var.name}, {c.origin}, overwrites it every step)",
                             path, inst, var)
                    continue
            elif v.causality == "parameter":
                if v.variability != "tunable":
                    self.err(f"an event cannot set a {v.variability} parameter (only tunable "
                             f"parameters and inputs can change during the run)", path, inst, var)
                    continue
            else:
                self.err(f"an event cannot set a variable of causality {v.causality} "
                         f"(only inputs and tunable parameters)", path, inst, var)
                continue
            value, why = resolve_enum(v, e.value, self.infos[inst].path.name)
            if why:
                self.err(why, e.origin + ".value", inst, var)
                continue
            if not value_fits(v, value):
                self.err(f"type mismatch: event value {as_json(e.value)} ({json_kind(e.value)}) "
                         f"for {v.type} variable{range_note(v, e.value)} (no conversion is "
                         f"done)", e.origin + ".value", inst, var)
                continue
            if n_steps is None:
                continue
            x = (e.time - sc.start) / sc.step
            k = round(x)
            if abs(x - k) > GRID_TOL:
                lo = int(x // 1)
                self.err(f"event time {e.time!r} is not on the step grid (start {sc.start!r}, "
                         f"step {sc.step!r}); nearest grid points: {sc.start + lo * sc.step!r} "
                         f"(step {lo}) and {sc.start + (lo + 1) * sc.step!r} (step {lo + 1})",
                         e.origin + ".time", inst, var)
                continue
            if k < 0:
                self.err(f"event time {e.time!r} is before the start ({sc.start!r})",
                         e.origin + ".time", inst, var)
                continue
            if k > n_steps:  # e.g. after --stop-time shortened the run
                self.err(f"event time {e.time!r} is after the stop ({sc.stop!r}): it is ignored",
                         e.origin + ".time", inst, var, severity="warning")
                continue
            key = (k, e.variable)
            if key in seen:
                self.err(f"two events set the same variable at the same time ({seen[key]} and "
                         f"{e.origin})", e.origin, inst, var)
                continue
            seen[key] = e.origin
            events.append(Event(k, sc.start + k * sc.step, inst, v, value, e.origin))
        events.sort(key=lambda ev: ev.step)  # stable: same-step events keep file order
        return events

    def check_record(self) -> list[tuple[str, Variable]]:
        rec: list[tuple[str, Variable]] = []
        seen = set()

        def add(inst, v):
            if (inst, v.name) not in seen:
                seen.add((inst, v.name))
                rec.append((inst, v))

        def add_array(inst, v, origin) -> None:
            """An FMI 3 array: each element a column (cosim/arrays.py)."""
            dims = array_size(self.infos[inst], v)
            if isinstance(dims, str):
                self.err(f"array {v.name} cannot be recorded: {dims}", origin, inst, v.name)
                return
            for e in elements(v, dims):
                add(inst, e)

        if not self.sc.record:
            for inst, info in self.infos.items():
                for v in info.by_causality("output"):
                    if connectable(v):
                        add(inst, v)
                    elif recordable_array(v):
                        add_array(inst, v, "$.outputs.variables")
        for pat, origin in self.sc.record:
            inst, var = split_name(pat)
            if is_pattern(inst):
                self.err("wildcards are allowed in the variable part only", origin)
                continue
            if is_pattern(var):
                info = self.instance(inst, origin)
                if info is None:
                    continue
                hits = expand_pattern(var, list(info.variables))
                hits = {c: n for c, n in hits.items()
                        if connectable(info.variables[n])
                        or recordable_array(info.variables[n])}
                if not hits:
                    self.err(f"pattern {var!r} matches no numeric variable of FMU "
                             f"{info.path.name}", origin, inst)
                for n in hits.values():
                    if info.variables[n].shape:
                        add_array(inst, info.variables[n], origin)
                    else:
                        add(inst, info.variables[n])
                continue
            v = self.variable(inst, var, origin)
            if v is None:
                continue
            if recordable_array(v):
                add_array(inst, v, origin)
                continue
            if not connectable(v):
                self.err(f"{type_words(v)} variables cannot be recorded", origin, inst, var)
                continue
            add(inst, v)
        check_plots(self.sc, self.variable, self.err, add, self.infos)
        return rec

    def check_outputs(self) -> None:
        """The results file and the plots: names inside the output directory (relative, no
        '..' out of it), one file each."""
        sc = self.sc
        files = [(sc.results_file, "$.outputs.file")] + [(p.file, f"{p.origin}.file")
                                                         for p in sc.plots]
        seen: dict[str, str] = {}
        for name, where in files:
            norm = posixpath.normpath(name.replace("\\", "/"))
            if (posixpath.isabs(norm) or re.match(r"^[A-Za-z]:", norm) or norm == ".."
                    or norm.startswith("../") or norm in (".", "")):
                self.err(f"{shown(name)} is outside the output directory (give a file name "
                         "relative to it, without ..)", where)
                continue
            if norm in seen:
                self.err(f"{shown(norm)} is also the file of {seen[norm]} (give each its own "
                         "file)", where)
                continue
            seen[norm] = where

    def report_swaps(self):
        for inst, missing in self.swap_missing.items():
            info = self.infos[inst]
            spec = self.sc.instances[inst]
            lines = []
            for var, origin in missing:
                hint = closest(var, info.variables)
                lines.append(f"  {var} (used at {origin}); it has instead: "
                             + (", ".join(hint) if hint else "no similar name"))
            names = sorted({m[0] for m in missing})
            self.err(f"the FMU given by {spec.path_origin} ({info.path.name}) lacks "
                     f"{len(names)} port(s) the scenario uses: {', '.join(names)}\n"
                     + "\n".join(lines), spec.path_origin, inst)

    def run(self) -> Checked:
        self.load_fmus()
        n_steps = self.check_experiment()
        start_values = self.check_parameters()
        conns = self.check_connections()
        self.check_inputs(conns, start_values)
        events = self.check_events(n_steps)
        record = self.check_record()
        order, derived = self.check_order(conns)
        self.check_outputs()
        self.report_swaps()
        errors = [i for i in self.issues if i.severity == "error"]
        if errors:
            raise BadInput(self.issues)
        return Checked(self.sc, self.infos, conns, order, derived, n_steps, events, record,
                       start_values, warnings=list(self.issues))


def check_scenario(sc: Scenario) -> Checked:
    """Run every check; raise BadInput listing all problems, or return the resolved scenario."""
    return _Checker(sc).run()
