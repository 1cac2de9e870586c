"""`cosim build`: build the project's FMUs (models.build, or models.build_native with
--native). A command of the project, plugged into the generic `cosim` CLI through the
entry-point group `cosim.commands` (pyproject.toml)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

from cosim.commands._common import project_root

NAME = "build"
HELP = "build the project's FMUs (pythonfmu flavour; --native: the portable C flavour)"
DESCRIPTION = """Build the project's FMUs by calling build_all(dest, force=...) of
models.build (the pythonfmu flavour, into fmus/) or, with --native, of models.build_native
(Python-free C FMUs with sources, linux64 and win64 binaries, into fmus/native/; with
--native --fmi3 the same C models as FMI 3.0 co-simulation FMUs, into fmus/native3/). With
--native the plant is also built as a Model Exchange FMU, MaglevPlanarMotorME.fmu, into a
folder of its own beside: fmus/native_me/, fmus/native3_me/ (<DIR>_me with --dest DIR). The
project root is the nearest directory holding pyproject.toml, searched from --scenario's
directory or the current directory."""


def add_arguments(p) -> None:
    p.add_argument("--dest", metavar="DIR",
                   help="where to put the .fmu files (default: <project root>/fmus, or "
                        "<project root>/fmus/native with --native)")
    p.add_argument("--native", action="store_true",
                   help="build the native C flavour (needs a C compiler; mingw-w64 for the "
                        "win64 binaries)")
    p.add_argument("--fmi3", action="store_true",
                   help="with --native only: build FMI 3.0 co-simulation FMUs (the FMI 3 "
                        "glue of models/native/fmi3) into <project root>/fmus/native3")
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    p.add_argument("--scenario", metavar="SCENARIO",
                   help="find the project root from this scenario file's directory")


def run(args) -> int:
    from cosim.errors import EXIT_BAD_INPUT, EXIT_RUN_FAILED

    start = Path(args.scenario).resolve().parent if args.scenario else Path.cwd()
    root = project_root(start)
    fmi3 = args.fmi3
    if fmi3 and not args.native:
        print("cosim build: --fmi3 needs --native (the pythonfmu flavour is FMI 2 only)",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    sub = ("native3" if fmi3 else "native") if args.native else ""
    dest = Path(args.dest) if args.dest else root / "fmus" / sub
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    module = "models.build_native" if args.native else "models.build"
    try:
        build_all = importlib.import_module(module).build_all
    except ModuleNotFoundError as e:
        if e.name in ("models", module):
            print(f"cosim build: {module} is not available (yet): {e}. It must define "
                  f"build_all(dest, force=False).", file=sys.stderr)
        else:
            print(f"cosim build: importing {module} failed: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ImportError as e:
        print(f"cosim build: {module} has no usable build_all: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    # the native plant's Model Exchange FMU: a folder of its own beside dest
    me = {"me_dest": dest.parent / f"{dest.name}_me"} if args.native else {}
    try:
        if fmi3:
            build_all(dest, force=args.force, fmi_version=3, **me)
        else:
            build_all(dest, force=args.force, **me)  # it reports each FMU (built / up to date)
    except Exception as e:
        print(f"cosim build: build_all failed: {type(e).__name__}: {e}", file=sys.stderr)
        return EXIT_RUN_FAILED
    return 0
