"""`cosim validate`: the paper's results through the FMUs and the master.

A command of the project, plugged into the generic `cosim` CLI through the entry-point group
`cosim.commands` (pyproject.toml). Light on import: the cases load when the command runs.
"""

from __future__ import annotations

NAME = "validate"
HELP = "reproduce the paper's results through the FMUs and print a pass/fail table"
DESCRIPTION = """Run the paper's cases (z_cf table, Fig 3 naive controller, Fig 4 power curves,
Figs 6-8 takeoff-hover-landing over N seeds, the error-free rise against Eq 9) through the
built FMUs and the master, print one table (quantity, paper value, value from the equations,
simulated value, tolerance, pass/fail) and, with --report, write a Markdown report with
figures. --case observer (not in the default run) runs ObserverController beside the paper
strategy against the targets of issue 14 (docs/observer.md). Exit code 1 if any check
fails, 2 for bad input (unknown case, missing FMU, unwritable report directory)."""


def add_arguments(p) -> None:
    from .command import add_arguments as add

    add(p)


def run(args) -> int:
    from .command import run as run_validation

    return run_validation(args)
