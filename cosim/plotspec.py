"""A scenario's plots as its document gives them (outputs.plots, outputs.plot_events,
outputs.plot_parameters), and their checks against the FMUs (check_plots), which resolve
before the run what the drawing needs: display scales, reference values read from
parameters, the markers' event definitions and each plot's caption. cosim/plots.py draws
them; nothing here knows what a variable means.

Display value = scale * (value - offset): references, bands and y limits are given in the
variables' own unit and shown like the series.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .enums import ticks as enum_ticks

Value = float | str   # a number, or "instance.parameter": its value in the scenario or FMU

VIEW_KEYS = ("unit", "offset", "ylabel", "ylim", "time_unit")


@dataclass
class Series:
    """One plotted variable: display value = scale * value, in `unit` (None: the FMU's)."""

    variable: str
    unit: str | None = None
    scale: float | None = None
    label: str | None = None


@dataclass
class View:
    """How a panel shows its values (a zoom window inherits its plot's view)."""

    unit: str | None = None        # display unit of every series (None: each series' own)
    offset: Value | None = None    # subtracted before scaling (z - z_ce)
    ylabel: str | None = None
    ylim: tuple[float, float] | None = None   # in the variables' unit, before offset and scale
    time_unit: str | None = None   # "ms", "us", ... (None: s)
    # resolved by check_plots
    scales: list[float] = field(default_factory=list)   # one per series
    offset_value: float = 0.0
    time_scale: float = 1.0

    def shown(self, value: float, i: int = 0) -> float:
        return self.scales[i] * (value - self.offset_value)


@dataclass
class Window:
    start: float
    stop: float
    title: str | None = None
    view: View = field(default_factory=View)


@dataclass
class Reference:
    """A horizontal line at `value`, or a band value +- half_width (variables' unit)."""

    value: Value
    label: str | None
    origin: str
    half_width: Value | None = None
    resolved: float | None = None
    resolved_half: float | None = None


@dataclass
class PlotEvent:
    """Where a marker goes: each row at which `variable` changes (to one of `becomes`, when
    given), moved by sum(scale * value at that row) of the `after` variables; or, with
    `event`, the time of each of the scenario's timed events that sets that variable (to one
    of `becomes`), e.g. a command input, which is not recorded."""

    name: str
    variable: str | None
    becomes: list | None
    after: list[tuple[str, float]]
    origin: str
    event: str | None = None
    times: list[float] = field(default_factory=list)    # resolved for `event`


@dataclass
class PlotSpec:
    file: str
    series: list[Series]
    title: str | None
    origin: str
    ticks: dict[int, str] = field(default_factory=dict)    # named values of the y axis
    zoom: list[Window] = field(default_factory=list)        # extra panels: time windows
    view: View = field(default_factory=View)
    references: list[Reference] = field(default_factory=list)
    markers: list[str] = field(default_factory=list)        # names of plot events
    events: list[PlotEvent] = field(default_factory=list)   # the scenario's plot events
    parameters: list[str] = field(default_factory=list)     # named in the caption
    # resolved by check_plots
    marker_events: list[PlotEvent] = field(default_factory=list)
    caption: str = ""

    @property
    def variables(self) -> list[str]:
        return [s.variable for s in self.series]

    @property
    def ylabel(self) -> str | None:
        return self.view.ylabel


def _view(d: dict, base: View | None = None) -> View:
    given = {k: d[k] for k in VIEW_KEYS if k in d}
    if "ylim" in given:
        given["ylim"] = (float(given["ylim"][0]), float(given["ylim"][1]))
    if base is None:
        return View(**given)
    return View(**{k: given.get(k, getattr(base, k)) for k in VIEW_KEYS})


def parse_plots(outputs: dict) -> list[PlotSpec]:
    """The PlotSpecs of a schema-valid `outputs` section."""
    events = [PlotEvent(e["name"], e.get("variable"),
                        None if "becomes" not in e else
                        (e["becomes"] if isinstance(e["becomes"], list) else [e["becomes"]]),
                        [(a["variable"], float(a.get("scale", 1.0))) for a in e.get("after", [])],
                        f"$.outputs.plot_events[{i}]", e.get("event"))
              for i, e in enumerate(outputs.get("plot_events", []))]
    params = list(outputs.get("plot_parameters", []))
    plots = []
    for i, p in enumerate(outputs.get("plots", [])):
        origin = f"$.outputs.plots[{i}]"
        view = _view(p)
        refs = [Reference(r["value"], r.get("label"), f"{origin}.lines[{j}]")
                for j, r in enumerate(p.get("lines", []))]
        refs += [Reference(b["around"], b.get("label"), f"{origin}.bands[{j}]",
                           b["half_width"])
                 for j, b in enumerate(p.get("bands", []))]
        plots.append(PlotSpec(
            p["file"],
            [Series(v) if isinstance(v, str) else
             Series(v["variable"], v.get("unit"), v.get("scale"), v.get("label"))
             for v in p["variables"]],
            p.get("title"), origin,
            {int(k): name for k, name in p.get("ticks", {}).items()},
            [Window(w["start"], w["stop"], w.get("title"), _view(w, view))
             for w in p.get("zoom", [])],
            view, refs, list(p.get("markers", [])), events, params))
    return plots


# ---------------------------------------------------------------------------------------------
# Checks against the FMUs

class _PlotChecker:
    """check_plots' helpers over the checker's lookups: variable(inst, var, where) -> Variable
    or None (reported), err(message, where, inst, var, severity=...), add(inst, v) (record),
    infos: instance -> ModelInfo."""

    def __init__(self, sc, variable, err, add, infos):
        self.sc, self.variable, self.err, self.add, self.infos = sc, variable, err, add, infos

    def offered(self, qname: str, where: str) -> bool:
        """Whether a plot's decoration (reference, offset, marker, caption parameter) can be
        drawn: an FMU swapped in by --fmu may lack its variable, and the plot then goes
        without it (a warning) instead of refusing the run."""
        from .names import split_name

        inst, var = split_name(qname)
        spec, info = self.sc.instances.get(inst), self.infos.get(inst)
        if spec is None or not spec.swapped or info is None or var in info.variables:
            return True
        self.err(f"FMU {info.path.name} (swapped in for {inst}) has no {var!r}; the plot goes "
                 "without it", where, inst, var, severity="warning")
        return False

    def recorded(self, qname: str, where: str, what: str = "plotted"):
        """The variable, added to the recording (None when it cannot be)."""
        from .names import split_name
        from .values import connectable, type_words

        inst, var = split_name(qname)
        v = self.variable(inst, var, where)
        if v is None:
            return None
        if not connectable(v):
            self.err(f"{type_words(v)} variables cannot be {what}", where, inst, var)
            return None
        self.add(inst, v)
        return v

    def value(self, value: Value, where: str) -> float | None:
        """A number, or a parameter's value: given in the scenario (or by --set), else the
        FMU's start value."""
        if not isinstance(value, str):
            return float(value)
        if not self.offered(value, where):
            return None
        from .names import split_name

        inst, var = split_name(value)
        v = self.variable(inst, var, where)
        if v is None:
            return None
        if v.causality not in ("parameter", "calculatedParameter", "structuralParameter") \
                and v.variability != "constant":
            self.err(f"{value} is {v.causality}: a plotted reference value must be a "
                     "parameter or constant (its value is read before the run)", where, inst,
                     var)
            return None
        given = self.sc.instances[inst].parameters.get(var)
        raw = given[0] if given is not None else v.start
        try:
            number = float(raw)
        except (TypeError, ValueError):
            number = math.nan
        if isinstance(raw, bool) or not math.isfinite(number):
            self.err(f"{value} has no finite numeric value ({raw!r}) to plot", where, inst, var)
            return None
        return number

    def scale(self, unit: str, v, where: str, inst: str) -> float | None:
        from .units import display_scale

        scale = display_scale(v.unit, unit)
        if scale is None:
            self.err(f"display unit {unit!r} is not an SI prefix of the variable's unit "
                     f"{v.unit!r}: give a scale", where, inst, v.name)
        return scale

    def series(self, s: Series, v, where: str, inst: str) -> None:
        """A display unit needs a scale: from an SI prefix of the FMU's unit, or given."""
        if s.scale is not None:
            if not (math.isfinite(s.scale) and s.scale != 0):
                self.err(f"scale {s.scale!r} must be a finite non-zero number",
                         f"{where}.scale", inst, v.name)
            return
        if s.unit is None or s.unit == v.unit:
            s.scale = 1.0
            return
        s.scale = self.scale(s.unit, v, f"{where}.unit", inst)

    def view(self, view: View, found: list, where: str) -> None:
        """Resolve a panel's scales, offset and time unit (found: (series, Variable|None))."""
        from .units import display_scale

        view.scales = []
        for s, v in found:
            if view.unit is None or v is None:
                view.scales.append(s.scale if s.scale is not None else 1.0)
            else:
                inst = s.variable.partition(".")[0]
                got = (1.0 if view.unit == v.unit
                       else self.scale(view.unit, v, f"{where}.unit", inst))
                view.scales.append(got if got is not None else 1.0)
        if view.offset is not None:
            off = self.value(view.offset, f"{where}.offset")
            view.offset_value = off if off is not None else 0.0
        if view.ylim is not None and not view.ylim[0] < view.ylim[1]:
            self.err(f"ylim {list(view.ylim)!r} must be [low, high] with low < high",
                     f"{where}.ylim")
        if view.time_unit is not None:
            ts = display_scale("s", view.time_unit)
            if ts is None:
                self.err(f"time unit {view.time_unit!r} is not an SI prefix of s (ms, us, ...)",
                         f"{where}.time_unit")
            view.time_scale = ts if ts is not None else 1.0

    def events(self, events: list[PlotEvent]) -> dict[str, PlotEvent]:
        out: dict[str, PlotEvent] = {}
        for e in events:
            if e.name in out:
                self.err(f"plot event {e.name!r} is also defined at {out[e.name].origin} "
                         "(give each its own name)", f"{e.origin}.name")
                continue
            if e.event is not None:
                if self.scheduled(e):
                    out[e.name] = e
                continue
            names = [(e.variable, f"{e.origin}.variable")] + [
                (var, f"{e.origin}.after[{j}].variable") for j, (var, _) in enumerate(e.after)]
            if not all([self.offered(q, where) for q, where in names]):
                continue                       # no marker of it (warned)
            out[e.name] = e
            self.recorded(e.variable, f"{e.origin}.variable", "marked")
            for j, (var, scale) in enumerate(e.after):
                if not math.isfinite(scale):
                    self.err(f"scale {scale!r} must be finite", f"{e.origin}.after[{j}].scale")
                self.recorded(var, f"{e.origin}.after[{j}].variable", "added to a time")
        return out

    def scheduled(self, e: PlotEvent) -> bool:
        """An event marker: the times of the scenario's events that set e.event."""
        if e.after:
            self.err("after needs a recorded row: give variable instead of event",
                     f"{e.origin}.after")
            return False
        e.times = sorted(ev.time for ev in self.sc.events if ev.variable == e.event
                         and (e.becomes is None or any(_same(ev.value, b) for b in e.becomes)))
        if not e.times:     # e.g. a variant that feeds the input by a connection instead
            wanted = "" if e.becomes is None else f" to {' or '.join(map(str, e.becomes))}"
            self.err(f"no timed event ($.events) sets {e.event}{wanted}: no marker",
                     f"{e.origin}.event", severity="warning")
        return True

    def caption(self, parameters: list[str]) -> str:
        """The scenario's name, the parameters the plot names and whatever the command line
        changed (--set, --fmu, --stop-time, --step, --algorithm)."""
        from pathlib import Path

        parts = [] if self.sc.file.startswith("<") else [Path(self.sc.file).name]  # <dict>
        named = []
        for j, q in enumerate(parameters):
            v = self.value(q, f"$.outputs.plot_parameters[{j}]")
            if v is not None:
                named.append(f"{q}={_number(v)}")
        if named:
            parts.append(", ".join(named))
        ov = self.sc.overrides
        changed = [f"{q}={_number(v)}" for q, v in ov.set.items()]
        changed += [f"{inst}={Path(path).name}" for inst, path in ov.fmu.items()]
        changed += [f"{k}={v}" for k, v in (("stop", ov.stop_time), ("step", ov.step),
                                             ("algorithm", ov.algorithm)) if v is not None]
        if changed:
            parts.append("changed: " + ", ".join(changed))
        return "; ".join(parts)


def _same(a, b) -> bool:
    """JSON values equal as JSON sees them (true is not 1)."""
    return a == b and isinstance(a, bool) == isinstance(b, bool)


def _number(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def check_plots(sc, variable, err, add, infos: dict) -> None:
    """Check sc.plots against the FMUs and resolve them (scales, reference values, markers,
    captions); every variable they read joins the recording (add)."""
    from .names import closest_hint

    if not sc.plots:
        return
    c = _PlotChecker(sc, variable, err, add, infos)
    events = c.events(sc.plots[0].events)
    dropped = {e.name for e in sc.plots[0].events} - set(events)
    caption = c.caption(sc.plots[0].parameters)
    for p in sc.plots:
        found = []
        for i, s in enumerate(p.series):
            where = f"{p.origin}.variables[{i}]"
            v = c.recorded(s.variable, where)
            if v is not None:
                c.series(s, v, where, s.variable.partition(".")[0])
            found.append((s, v))
        if not p.ticks:     # Enumerations of one type: their item names on the axis
            p.ticks = enum_ticks(v for _, v in found if v is not None)
        c.view(p.view, found, p.origin)
        for i, w in enumerate(p.zoom):
            where = f"{p.origin}.zoom[{i}]"
            if not sc.start <= w.start < w.stop <= sc.stop:
                err(f"zoom window {w.start!r} .. {w.stop!r} s must lie inside the run "
                    f"({sc.start!r} .. {sc.stop!r} s) with start < stop", where,
                    severity="warning" if w.start < w.stop else "error")
            c.view(w.view, found, where)
        for r in p.references:
            band = r.half_width is not None
            r.resolved = c.value(r.value, f"{r.origin}.{'around' if band else 'value'}")
            if band:
                r.resolved_half = c.value(r.half_width, f"{r.origin}.half_width")
                if r.resolved_half is not None and not r.resolved_half > 0:
                    err(f"half_width {r.half_width} = {r.resolved_half!r} must be > 0",
                        f"{r.origin}.half_width")
                    r.resolved_half = None
        p.marker_events = []
        for j, name in enumerate(p.markers):
            if name in dropped:
                continue
            if name not in events:
                err(f"unknown plot event {name!r}; $.outputs.plot_events defines: "
                    f"{', '.join(events) or 'none'}{closest_hint(name, events)}",
                    f"{p.origin}.markers[{j}]")
                continue
            p.marker_events.append(events[name])
        p.caption = caption
