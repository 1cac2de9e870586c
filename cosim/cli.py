"""`cosim` command line: a thin dispatcher over the subcommands in cosim/commands/.

Each module in cosim/commands/ that defines NAME, HELP, add_arguments(parser) and
run(args) -> int is a subcommand (discovered automatically, sorted by name); to add one
(e.g. validate, export-ssp, doctor, sweep) drop a module there.

Exit codes: 0 ok, 1 run failed, 2 bad input (see docs/master.md).
"""

from __future__ import annotations

import argparse
import logging
import os
import re
import sys

from .commands import discover
from .errors import EXIT_BAD_INPUT, EXIT_OK, EXIT_RUN_FAILED, BadInput, CosimError, RunFailure

EPILOG = "exit codes: 0 ok, 1 run failed (an FMU failed or the run was interrupted), 2 bad input"


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; with `command`, only that subcommand's options are built (another's
    add_arguments may import heavy packages: `cosim run` must not pay for `cosim validate`)."""
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="cosim",
        description="Generic FMI 2.0 / 3.0 co-simulation master (fixed step, "
                    "Gauss-Seidel/Jacobi).",
        epilog=EPILOG,
    )
    parser.add_argument("--version", action="version", version=f"cosim {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true",
                        help="show debug messages, including every FMU log message")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for mod in discover():
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=getattr(mod, "DESCRIPTION",
                           mod.HELP), epilog=EPILOG,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        if command is None or command == mod.NAME:
            mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def setup_logging(verbose: bool) -> None:
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("cosim: %(levelname)s: %(message)s"))
    root = logging.getLogger("cosim")
    root.handlers[:] = [handler]
    root.setLevel(logging.DEBUG if verbose else logging.INFO)
    root.propagate = False


def main(argv=None) -> int:
    """Entry point. Called without argv (the console script), it leaves via os._exit when an
    FMU runtime with a broken exit-time destructor was loaded, so the exit code is reliable."""
    rc = _main(argv)
    if argv is None:
        from .fmu import hard_exit, needs_hard_exit

        if needs_hard_exit():
            hard_exit(rc)
    return rc


def _command_of(argv) -> str | None:
    """The subcommand named on the command line (the first word that is not an option)."""
    words = sys.argv[1:] if argv is None else list(argv)
    return next((w for w in words if not w.startswith("-")), None)


_NEGATIVE = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def _glue_negative_values(argv: list[str]) -> list[str]:
    """`--step -1e-5` -> `--step=-1e-5`: argparse takes "-1e-5" for an option (its own test
    for negative numbers knows no exponents), so the value would be lost with a usage error
    instead of reaching the check that says what is wrong with it."""
    out: list[str] = []
    for word in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and _NEGATIVE.match(word):
            out[-1] = f"{out[-1]}={word}"
        else:
            out.append(word)
    return out


def _main(argv=None) -> int:
    argv = _glue_negative_values(sys.argv[1:] if argv is None else list(argv))
    parser = build_parser(_command_of(argv))
    args = parser.parse_args(argv)
    setup_logging(args.verbose)
    try:
        return int(args._run(args) or 0)
    except BadInput as e:
        print(e.report(), file=sys.stderr)
        return EXIT_BAD_INPUT
    except RunFailure as e:
        print(e.report(), file=sys.stderr)
        return EXIT_RUN_FAILED
    except CosimError as e:
        print(f"error: {e}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_RUN_FAILED
    except BrokenPipeError:         # `cosim check ... | head`: the reader has had enough
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
