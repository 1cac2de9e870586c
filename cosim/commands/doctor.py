"""cosim doctor: what a host needs to run given FMUs, and a way to launch one with it."""

from __future__ import annotations

import argparse
import os
import shlex
import sys

NAME = "doctor"
HELP = "say what a host needs to run FMUs (libpython, environment, packages)"
DESCRIPTION = """Inspect FMUs and say what a host needs to run them: the binary's kind and the
libraries it needs, whether it embeds Python (pythonfmu) and how that Python is found, which
libpython, PYTHONHOME and PYTHONPATH a host without Python needs, which packages the FMU's
Python code imports and whether that Python imports them.

  cosim doctor fmus/*.fmu                        report (exit 0 ready, 1 something missing)
  cosim doctor fmus/*.fmu --env                  the shell exports a host needs (eval them)
  cosim doctor fmus/*.fmu --exec HOST ARGS...    run HOST with that environment

FMUs with the project's native front (resources/python_host.txt) need nothing: they load
Python by themselves. Plain pythonfmu FMUs need libpython loaded with global scope before
them (LD_PRELOAD) and PYTHONHOME/PYTHONPATH; --env and --exec supply those. See
docs/interop.md."""


def add_arguments(p) -> None:
    p.add_argument("fmus", nargs="+", metavar="FMU",
                   help="FMU files (an .ssp stands for the FMUs it carries)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--env", action="store_true",
                   help="print only the shell exports a non-Python host needs")
    g.add_argument("--json", action="store_true", help="print the findings as JSON")
    g.add_argument("--exec", dest="exec_cmd", nargs=argparse.REMAINDER, metavar="HOST",
                   help="run HOST ARGS... with the environment these FMUs need "
                        "(must come last)")


def run(args) -> int:
    from ..doctor import combined_env, diagnose_all, report
    from ..errors import EXIT_OK, EXIT_RUN_FAILED, BadInput, Issue

    diags = diagnose_all(args.fmus)
    ready = all(d.ok for d in diags)
    if args.exec_cmd is not None:
        if not args.exec_cmd:
            raise BadInput(Issue("--exec needs a command to run", json_path="--exec"))
        if not ready:
            for d in diags:
                if not d.ok:
                    print(report(d), file=sys.stderr)
            return EXIT_RUN_FAILED
        env = dict(os.environ)
        env.update(combined_env(diags))
        sys.stdout.flush()
        sys.stderr.flush()
        try:
            os.execvpe(args.exec_cmd[0], args.exec_cmd, env)
        except OSError as e:
            raise BadInput(Issue(f"cannot run {args.exec_cmd[0]!r}: {e.strerror or e}",
                                 json_path="--exec")) from None
    if args.env:
        env = combined_env(diags)
        if not env:
            print("# these FMUs need no environment in a host without Python")
        for k, v in env.items():
            print(f"export {k}={shlex.quote(v)}")
        return EXIT_OK if ready else EXIT_RUN_FAILED
    if args.json:
        import json

        print(json.dumps([{
            "fmu": str(d.fmu), "kind": d.kind, "binary": d.binary,
            "needed": d.elf.needed if d.elf else None,
            "python_api_symbols": len(d.elf.python_api) if d.elf else None,
            "python": d.host if d.needs_python else None, "python_source": d.host_source,
            "packages": d.packages, "host_env": d.host_env(), "ready": d.ok,
            "checks": [{"what": c.what, "ok": c.ok, "detail": c.detail} for c in d.checks],
        } for d in diags], indent=2))
        return EXIT_OK if ready else EXIT_RUN_FAILED
    print("\n\n".join(report(d) for d in diags))
    return EXIT_OK if ready else EXIT_RUN_FAILED
