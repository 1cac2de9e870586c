"""Subcommands of the `cosim` CLI, one module each (see cosim/cli.py).

A module here that defines NAME, HELP, add_arguments(parser) and run(args) -> int is a
subcommand. A module that fails to import does not break the other commands: it shows up as
a command that reports the import error (exit 2).
"""

from __future__ import annotations

import importlib
import pkgutil
import types


def _broken(mod_name: str, error: BaseException) -> types.SimpleNamespace:
    def add_arguments(p):
        p.add_argument("args", nargs="*", help="(unavailable)")

    def run(args):
        import sys

        print(f"cosim {mod_name.replace('_', '-')}: unavailable: cannot import "
              f"cosim.commands.{mod_name}: {type(error).__name__}: {error}", file=sys.stderr)
        return 2

    return types.SimpleNamespace(NAME=mod_name.replace("_", "-"),
                                 HELP=f"(unavailable: {type(error).__name__})",
                                 add_arguments=add_arguments, run=run)


def discover():
    mods = []
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        try:
            mod = importlib.import_module(f"{__name__}.{info.name}")
        except Exception as e:  # a broken command must not take the others down
            mods.append(_broken(info.name, e))
            continue
        if all(hasattr(mod, a) for a in ("NAME", "HELP", "add_arguments", "run")):
            mods.append(mod)
    return sorted(mods, key=lambda m: m.NAME)
