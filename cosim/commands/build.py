"""cosim build: build the project's FMUs via models.build.build_all (written elsewhere)."""

from __future__ import annotations

import sys
from pathlib import Path

from ._common import project_root

NAME = "build"
HELP = "build the project's FMUs (calls models.build.build_all)"
DESCRIPTION = """Build the project's FMUs by calling models.build.build_all(dest, force=...).
The default destination is fmus/ under the project root (the nearest directory holding
pyproject.toml, searched from --scenario's directory or the current directory)."""


def add_arguments(p) -> None:
    p.add_argument("--dest", metavar="DIR",
                   help="where to put the .fmu files (default: <project root>/fmus)")
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    p.add_argument("--scenario", metavar="SCENARIO",
                   help="find the project root from this scenario file's directory")


def run(args) -> int:
    from ..errors import EXIT_BAD_INPUT, EXIT_RUN_FAILED

    start = Path(args.scenario).resolve().parent if args.scenario else Path.cwd()
    root = project_root(start)
    dest = Path(args.dest) if args.dest else root / "fmus"
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    try:
        from models.build import build_all
    except ModuleNotFoundError as e:
        if e.name in ("models", "models.build"):
            print(f"cosim build: models.build is not available (yet): {e}. It must define "
                  f"build_all(dest, force=False).", file=sys.stderr)
        else:
            print(f"cosim build: importing models.build failed: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ImportError as e:
        print(f"cosim build: models.build has no usable build_all: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        build_all(dest, force=args.force)      # it reports each FMU (built / up to date)
    except Exception as e:
        print(f"cosim build: build_all failed: {type(e).__name__}: {e}", file=sys.stderr)
        return EXIT_RUN_FAILED
    return 0
