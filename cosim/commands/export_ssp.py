"""cosim export-ssp: a scenario as an SSP 1.0 package carrying its FMUs."""

from __future__ import annotations

import re
import sys
from pathlib import Path

from ._common import add_override_arguments, overrides_from_args

IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
NAME = "export-ssp"
HELP = "write a scenario as an SSP 1.0 package (.ssp) with its FMUs"
DESCRIPTION = """Write a scenario as an SSP 1.0 package for other FMI importers (ecos, OMSimulator,
...). Every check of `cosim check` runs first; nothing is written when one fails (exit 2).

The package holds SystemStructure.ssd (one component per FMU instance with its inputs,
outputs and parameters as connectors with units, the connections with patterns expanded,
the scenario's parameter values as the parameter set "scenario", the FMUs' enumeration
types, the unit definitions, and
a DefaultExperiment with start and stop; step size, algorithm, order and events go in an
annotation, as SSP 1.0 has no place for them) and the FMUs under resources/.

An FMI Enumeration's connector is ssc:Integer and its value ssv:Integer (FMI sets it through
the Integer functions), which every tested host loads; --enumeration-connectors writes the
connector as ssc:Enumeration of the SSD's enumeration types instead (SSP's own typing; cosim
and ecos read it, libcosim aborts on it).

SSP has no events: when the scenario has some, they are also written beside the package as
<name>.events.xml in the scenario format of ecos (for `ecos simulate --scenarioConfig`) and
inside it as resources/events.xml.

OpenModelica's annotation on the system and the experiment tells OMSimulator the kind of
system, its master (oms-ma) and step, and a result file.

Run it in ecos or OMSimulator (see docs/interop.md):
  ecos simulate --path system.ssp --stepSize H --stopTime T --parameterSet scenario \\
      [--scenarioConfig system.events.xml]
  OMSimulator --stopTime=T --resultFile=system_res.csv system.ssp
Both step every FMU at once (Jacobi): compare with `cosim run --algorithm jacobi`."""


def add_arguments(p) -> None:
    p.add_argument("scenario", metavar="SCENARIO", help="scenario JSON file")
    p.add_argument("-o", "--output", metavar="FILE.ssp", required=True,
                   help="the package to write (its directory is created if needed)")
    p.add_argument("--name", metavar="NAME",
                   help="system name in the SSD (default: the scenario file's stem)")
    p.add_argument("--enumeration-connectors", action="store_true",
                   help="connectors of Enumeration variables as ssc:Enumeration (default "
                        "ssc:Integer; libcosim aborts on ssc:Enumeration)")
    add_override_arguments(p)


def run(args) -> int:
    from ..checks import check_scenario
    from ..errors import EXIT_OK, BadInput, Issue
    from ..scenario import load_scenario
    from ..ssp.export import export_ssp

    out = Path(args.output)
    if out.suffix.lower() != ".ssp":
        raise BadInput(Issue(f"output file must end in .ssp, got {str(out)!r}",
                             json_path="--output"))
    if out.is_dir():
        raise BadInput(Issue(f"output {str(out)!r} is a directory", json_path="--output"))
    sc = load_scenario(args.scenario, overrides_from_args(args))
    ck = check_scenario(sc)
    for w in ck.warnings:
        print(w.format(), file=sys.stderr)
    name = args.name or Path(args.scenario).stem
    for what, n in [("system name", name)] + [("instance", i) for i in ck.infos]:
        if not IDENT.fullmatch(n):
            print(f"warning: {what} {n!r} is not an identifier (letters, digits, _): "
                  f"OMSimulator refuses it", file=sys.stderr)
    try:
        written = export_ssp(ck, out, name=name, enumerations=args.enumeration_connectors)
    except OSError as e:
        raise BadInput(Issue(f"cannot write {str(out)!r}: {e.strerror or e}",
                             json_path="--output")) from None
    print(f"SSP -> {written['ssp']} ({len(ck.infos)} components, "
          f"{len(ck.connections)} connections)")
    if "events" in written:
        print(f"events ({len(ck.events)}) -> {written['events']} "
              f"(ecos: --scenarioConfig)")
    return EXIT_OK
