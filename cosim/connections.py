"""The connections of a scenario: their checks against the FMUs (mixed into the checker of
checks.py: patterns expanded, causality, kinds of value, units, every input fed once) and the
stepping order they give."""

from __future__ import annotations

from dataclasses import dataclass

from .fmi import type_label
from .modeldesc import Variable
from .names import closest, expand_pattern, is_pattern, split_name, substitute, wildcard_count
from .values import a_or_an, connectable, same_kind_note


@dataclass
class Connection:
    src: str  # instance
    src_var: Variable
    dst: str
    dst_var: Variable
    origin: str  # JSON path of the scenario entry
    pattern: str | None = None  # "a.x_* -> b.x_*" when expanded from a pattern

    @property
    def label(self) -> str:
        return f"{self.src}.{self.src_var.name} -> {self.dst}.{self.dst_var.name}"



def derive_order(names: list[str], edges: list[tuple[str, str]]) -> list[str]:
    """Topological order of the instances along connections (Kahn); on a cycle, the first
    remaining instance in declaration order goes next. Deterministic."""
    preds = {n: set() for n in names}
    for s, d in edges:
        if s != d:
            preds[d].add(s)
    order: list[str] = []
    left = list(names)
    while left:
        ready = [n for n in left if not (preds[n] & set(left))]
        nxt = ready[0] if ready else left[0]
        order.append(nxt)
        left.remove(nxt)
    return order



class ConnectionChecks:
    """The checker's connection checks; the checker gives sc, infos, err, instance and
    variable (checks.py)."""

    def check_order(self, conns: list[Connection]) -> tuple[list[str], bool]:
        names = list(self.sc.instances)
        if self.sc.order is not None:
            bad = False
            for i, n in enumerate(self.sc.order):
                if n not in names:
                    bad = True
                    hint = closest(n, names)
                    self.err(f"order names unknown instance {n!r}"
                             + (f" (closest: {', '.join(hint)})" if hint else ""),
                             f"$.experiment.order[{i}]", fmu=n)
            missing = [n for n in names if n not in self.sc.order]
            if missing:
                bad = True
                self.err(f"order must list every instance; missing: {', '.join(missing)}",
                         "$.experiment.order")
            return (names if bad else list(self.sc.order)), False
        return derive_order(names, [(c.src, c.dst) for c in conns]), True

    def check_connections(self) -> list[Connection]:
        conns: list[Connection] = []
        for c in self.sc.connections:
            si, sv = split_name(c.src)
            di, dv = split_name(c.dst)
            if is_pattern(si) or is_pattern(di):
                self.err("wildcards are allowed in the variable part only", c.origin)
                continue
            s_info = self.instance(si, c.origin + ".from")
            d_info = self.instance(di, c.origin + ".to")
            if is_pattern(sv) or is_pattern(dv):
                if wildcard_count(sv) != wildcard_count(dv):
                    self.err(f"pattern {c.src!r} -> {c.dst!r}: both sides need the same "
                             f"number of wildcards", c.origin)
                    continue
                if s_info is None or d_info is None:
                    continue
                conns += self.expand(c, si, sv, s_info, di, dv, d_info)
                continue
            s = self.variable(si, sv, c.origin + ".from", "output")
            d = self.variable(di, dv, c.origin + ".to", "input")
            if s is None or d is None:
                continue
            conn = Connection(si, s, di, d, c.origin)
            if self.check_pair(conn):
                conns.append(conn)
        return conns

    def expand(self, c, si, sv, s_info, di, dv, d_info) -> list[Connection]:
        label = f"{c.src} -> {c.dst}"
        srcs = expand_pattern(sv, [v.name for v in s_info.by_causality("output")])
        dsts = expand_pattern(dv, [v.name for v in d_info.by_causality("input")])
        if not srcs and not dsts:
            self.err(f"pattern {label} matches no output of {si} and no input of {di}",
                     c.origin)
            return []
        out = []
        for cap, sname in srcs.items():
            if cap not in dsts:
                self.pattern_missing(di, substitute(dv, cap), d_info, c.origin + ".to", label,
                                     f"{si}.{sname}", "input")
                continue
            conn = Connection(si, s_info.variables[sname], di, d_info.variables[dsts[cap]],
                              c.origin, pattern=label)
            if self.check_pair(conn):
                out.append(conn)
        for cap, dname in dsts.items():
            if cap not in srcs:
                self.pattern_missing(si, substitute(sv, cap), s_info, c.origin + ".from", label,
                                     f"{di}.{dname}", "output")
        return out

    def pattern_missing(self, inst, var, info, origin, label, partner, wanted):
        if self.sc.instances[inst].swapped:
            self.swap_missing.setdefault(inst, []).append((var, origin))
            return
        names = [v.name for v in info.by_causality(wanted)]
        hint = closest(var, names)
        self.err(f"pattern {label}: {partner} has no partner: no {wanted} {var!r} in FMU "
                 f"{info.path.name}" + (f"; closest names: {', '.join(hint)}" if hint else ""),
                 origin, inst, var)

    def check_pair(self, c: Connection) -> bool:
        ok = True
        where = c.origin + (f" (pattern {c.pattern})" if c.pattern else "")
        s, d = c.src_var, c.dst_var
        if s.causality != "output":
            self.err(f"causality: {c.label}: the source is {a_or_an(s.causality)}; connections go "
                     f"from an output to an input", where, c.src, s.name)
            ok = False
        if d.causality != "input":
            self.err(f"causality: {c.label}: the destination is {a_or_an(d.causality)}; "
                     f"connections go from an output to an input", where, c.dst, d.name)
            ok = False
        if not ok:
            return False
        fmi3 = 3 in (s.fmi, d.fmi)
        label = type_label if fmi3 else (lambda v: v.type)   # FMI 2 only: the old words
        if not fmi3 and not connectable(s):
            self.err(f"{c.label}: {s.type} connections are not supported", where, c.src, s.name)
            return False
        for v, inst in ((s, c.src), (d, c.dst)):
            if fmi3 and not connectable(v):
                self.err(f"{c.label}: {type_label(v)} connections are not supported "
                         f"({inst}.{v.name} is {a_or_an(type_label(v))}; connectable: FMI 2 Real, "
                         f"Integer, Enumeration, Boolean; FMI 3 Float32/64, (U)Int8..64, "
                         f"Enumeration, Boolean, not arrays)", where, inst, v.name)
                return False
        if s.kind != d.kind or (s.type == "Enumeration") != (d.type == "Enumeration") or \
                not connectable(d):
            note = f"; {same_kind_note(s, d)}" if fmi3 else ""
            self.err(f"type mismatch: {c.label}: {label(s)} -> {label(d)} (no conversion is "
                     f"done{note})", where, c.dst, d.name)
            return False
        if s.type == "Enumeration" and s.declared_type != d.declared_type:
            self.err(f"type mismatch: {c.label}: enumeration {s.declared_type} -> "
                     f"{d.declared_type}", where, c.dst, d.name)
            return False
        if s.unit != d.unit:
            if s.unit and d.unit:
                self.err(f"unit mismatch: {c.label}: {s.unit!r} -> {d.unit!r} "
                         f"(no conversion is done)", where, c.dst, d.name)
                return False
            sev = "error" if self.sc.one_sided_units == "error" else "warning"
            self.err(f"unit on one side only: {c.label}: {s.unit or 'no unit'} -> "
                     f"{d.unit or 'no unit'}", where, c.dst, d.name, severity=sev)
            return sev == "warning"
        return True

    def check_inputs(self, conns, start_values) -> None:
        fed: dict[tuple[str, str], Connection] = {}
        for c in conns:
            key = (c.dst, c.dst_var.name)
            if key in fed:
                first = fed[key]
                self.err(f"input fed twice: by {first.src}.{first.src_var.name} "
                         f"({first.origin}) and by {c.src}.{c.src_var.name} ({c.origin})",
                         c.origin, c.dst, c.dst_var.name)
            else:
                fed[key] = c
        for inst, values in start_values.items():
            for v, _ in values:
                if (inst, v.name) in fed:
                    c = fed[(inst, v.name)]
                    origin = self.sc.instances[inst].parameters[v.name][1]
                    self.err(f"input fed twice: connected from {c.src}.{c.src_var.name} "
                             f"({c.origin}) and given a value here", origin, inst, v.name)
        unread = set(self.sc.instances) - set(self.infos)
        fed_by_unread = {c.dst.split(".", 1)[0] for c in self.sc.connections
                         if c.src.split(".", 1)[0] in unread}
        for inst, info in self.infos.items():
            if inst in fed_by_unread:
                continue    # fed by an FMU that could not be read: that error says it all
            given = {v.name for v, _ in start_values.get(inst, [])}
            given |= set(self.sc.instances[inst].parameters)  # bad ones were reported already
            loose = [v.name for v in info.by_causality("input")
                     if (inst, v.name) not in fed and v.name not in given]
            if not loose:
                continue
            if self.sc.unconnected_inputs == "use-start":
                self.err(f"inputs neither connected nor given a value, using the FMU's start "
                         f"values: {', '.join(loose)}", f"$.fmus.{inst}", inst,
                         severity="warning")
            else:
                self.err(f"inputs neither connected nor given a value: {', '.join(loose)} "
                         f"(connect them, give them a value in fmus.{inst}.parameters, or set "
                         f"experiment.unconnected_inputs to \"use-start\")", f"$.fmus.{inst}",
                         inst)
        self._fed = fed


__all__ = ["Connection", "ConnectionChecks", "derive_order"]
