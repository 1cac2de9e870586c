"""Subcommands of the `cosim` CLI, one module each (see cosim/cli.py).

A module here that defines NAME, HELP, add_arguments(parser) and run(args) -> int is a
subcommand; so is a module that an installed package names in the entry-point group
`cosim.commands` (how a project adds its own commands, e.g. `build`, `validate`, without
cosim knowing it). A module that fails to import does not break the other commands: it shows
up as a command that reports the import error (exit 2).
"""

from __future__ import annotations

import importlib
import importlib.metadata
import pkgutil
import types

ENTRY_POINTS = "cosim.commands"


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


def _plugins():
    """(name, loader) of the commands installed packages add through the entry points."""
    try:
        eps = importlib.metadata.entry_points(group=ENTRY_POINTS)
    except Exception:  # pragma: no cover - a broken distribution's metadata
        return []
    return [(ep.name, ep.load) for ep in eps]


def discover():
    mods = []
    found = [(info.name, lambda n=info.name: importlib.import_module(f"{__name__}.{n}"))
             for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name)
             if not info.name.startswith("_")]
    builtin = {name for name, _ in found}
    found += [(name, load) for name, load in _plugins() if name not in builtin]
    for name, load in found:
        try:
            mod = load()
        except Exception as e:  # a broken command must not take the others down
            mods.append(_broken(name, e))
            continue
        if all(hasattr(mod, a) for a in ("NAME", "HELP", "add_arguments", "run")):
            mods.append(mod)
    return sorted(mods, key=lambda m: m.NAME)
