"""Helpers shared by subcommands."""

from __future__ import annotations

import sys
from pathlib import Path


def add_override_arguments(p) -> None:
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="INST.VAR=VALUE",
                   help="give a parameter or unconnected input a value (repeatable); "
                        "true/false, numbers, otherwise a string ('\"1\"' forces a string)")
    p.add_argument("--fmu", dest="fmus", action="append", default=[], metavar="INST=PATH.fmu",
                   help="use another FMU for an instance (path relative to the current "
                        "directory; repeatable)")
    p.add_argument("--fmu-dir", metavar="DIR",
                   help="load every FMU from DIR, by the file name the scenario gives it "
                        "(e.g. fmus/native for the native flavour); --fmu still wins")
    p.add_argument("--stop-time", type=float, metavar="T", help="override experiment.stop")
    p.add_argument("--step", type=float, metavar="H", help="override experiment.step")
    p.add_argument("--algorithm", choices=["gauss-seidel", "jacobi"],
                   help="override experiment.algorithm")


def overrides_from_args(args):
    from ..scenario import Overrides

    return Overrides.from_cli(args.sets, args.fmus, args.stop_time, args.step, args.algorithm,
                              args.fmu_dir)


def project_root(start: Path) -> Path:
    """The nearest directory at or above start holding pyproject.toml (else start)."""
    start = start.resolve()
    for d in [start, *start.parents]:
        if (d / "pyproject.toml").is_file():
            return d
    return start


def err(msg: str) -> None:
    print(msg, file=sys.stderr)
