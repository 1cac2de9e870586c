"""cosim check: every check of `cosim run`, no stepping; shows the resolved scenario."""

from __future__ import annotations

import sys

from ..fmi import STATUS_NAMES
from ._common import add_override_arguments, overrides_from_args

NAME = "check"
HELP = "check a scenario against its FMUs without stepping"
DESCRIPTION = """Check a scenario: schema, FMU files, variables, causality, types, units,
inputs fed twice or not at all, events; then instantiate and initialise every FMU with the
scenario's values (an FMU that refuses a parameter says so here, with its own message;
--no-init skips this). Prints the resolved scenario (expanded connections, stepping order,
events as step indices, recorded columns). Exit 0 when fine, 2 otherwise."""


def add_arguments(p) -> None:
    p.add_argument("scenario", metavar="SCENARIO",
                   help="scenario JSON file, or an SSP 1.0 package (.ssp)")
    add_override_arguments(p)
    p.add_argument("--no-init", action="store_true",
                   help="do not instantiate and initialise the FMUs (only the static checks)")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing when fine")


def run(args) -> int:
    from ..checks import check_scenario
    from ..scenario import load_scenario

    ck = check_scenario(load_scenario(args.scenario, overrides_from_args(args)))
    for w in ck.warnings:
        print(w.format(), file=sys.stderr)
    if not args.no_init:
        from ..errors import BadInput, Issue
        from ..master import initialise_only

        refused = initialise_only(ck)
        if refused is not None:
            log = "; ".join(refused.log) or "(the FMU logged no message)"
            raise BadInput(Issue(f"{refused.function} returned "
                                 f"{STATUS_NAMES.get(refused.status, refused.status)}: {log}",
                                 file=ck.scenario.file, fmu=refused.instance))
    if args.quiet:
        return 0
    sc = ck.scenario
    print(f"{sc.file}: ok" + ("" if args.no_init else " (every FMU initialised)"))
    print(f"experiment: {sc.start!r} .. {sc.stop!r} s, step {sc.step!r} s, {ck.n_steps} steps, "
          f"{sc.algorithm}")
    how = "derived from the connections" if ck.order_derived else "declared"
    print(f"order ({how}): {' -> '.join(ck.order)}")
    print("instances:")
    for name, info in ck.infos.items():
        print(f"  {name}: {info.path} (model {info.model_name}, FMI {info.fmi_version}, "
              f"guid {info.guid})")
    print(f"connections ({len(ck.connections)} after expansion):")
    for c in ck.connections:
        extra = f"   [{c.origin}: {c.pattern}]" if c.pattern else f"   [{c.origin}]"
        print(f"  {c.label}{extra}")
    if ck.events:
        print("events:")
        for e in ck.events:
            print(f"  step {e.step} (t={e.time!r}): {e.instance}.{e.var.name} = {e.value!r}")
    print(f"recorded ({len(ck.record)} columns, every {sc.decimation} step(s)): "
          + ", ".join(f"{i}.{v.name}" for i, v in ck.record))
    return 0
