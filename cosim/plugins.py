"""Functions a scenario or a command line names as 'package.module:function' (a run's or a
sweep's metrics), loaded by name."""

from __future__ import annotations

import importlib


def load_function(ref: str):
    """'package.module:function' -> the callable (ValueError with a clear message)."""
    mod_name, colon, func_name = ref.partition(":")
    if not colon or not mod_name or not func_name:
        raise ValueError(f"expected module:function, got {ref!r}")
    try:
        mod = importlib.import_module(mod_name)
    except ImportError as e:
        raise ValueError(f"cannot import {mod_name!r}: {e}") from None
    func = getattr(mod, func_name, None)
    if not callable(func):
        raise ValueError(f"{mod_name!r} has no function {func_name!r}")
    return func
