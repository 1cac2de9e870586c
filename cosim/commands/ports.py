"""cosim ports: Markdown port tables from FMUs, kept in a document between markers."""

from __future__ import annotations

NAME = "ports"
HELP = "print or regenerate Markdown port tables of FMUs (variable, causality, type, unit)"
DESCRIPTION = """Render each FMU's inputs, outputs and parameters as a Markdown table (variable,
causality, type, unit, description) from its modelDescription.xml.

  cosim ports FMU...                      print the tables
  cosim ports FMU... --update DOC.md      replace the text between <!-- ports:begin -->
                                          and <!-- ports:end --> in DOC.md
  cosim ports FMU... --check DOC.md       exit 1 when DOC.md differs from the FMUs

An input is fed by a connection in a scenario or given a value by the master, as FMI lets a
master do (set before initialization, held for the run, changed by an event): in
fmus.<inst>.parameters or with --set inst.input=value, like a parameter. An input that is
neither is an error unless experiment.unconnected_inputs is "use-start" (then the FMU's
start value, which `cosim info FMU` shows, is used)."""


def add_arguments(p) -> None:
    p.add_argument("fmus", nargs="+", metavar="FMU", help=".fmu files (FMI 2.0 or 3.0)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--update", metavar="DOC", help="rewrite the tables in DOC")
    g.add_argument("--check", metavar="DOC", help="exit 1 when DOC is out of date")


def run(args) -> int:
    import sys

    from ..porttable import render_section, update_document

    if args.update:
        changed = update_document(args.update, args.fmus)
        print(f"{args.update}: {'updated' if changed else 'up to date'}")
        return 0
    if args.check:
        if update_document(args.check, args.fmus, check=True):
            print(f"{args.check} differs from the FMUs' model descriptions; regenerate it: "
                  f"cosim ports {' '.join(args.fmus)} --update {args.check}", file=sys.stderr)
            return 1
        print(f"{args.check}: up to date")
        return 0
    print(render_section(args.fmus))
    return 0
