"""Display units for plots: the scale from an FMU's unit to an SI-prefixed one."""

from __future__ import annotations

PREFIXES = {"G": 1e9, "M": 1e6, "k": 1e3, "": 1.0, "c": 1e-2, "m": 1e-3, "u": 1e-6,
            "µ": 1e-6, "n": 1e-9}


def display_scale(unit: str | None, display: str) -> float | None:
    """Factor that turns a value in `unit` into one in `display`, when `display` is `unit`
    with an SI prefix on its first factor (m -> mm, m/s -> mm/s, W -> mW, s -> ms);
    None when that is not the case (then the scale must be given)."""
    if not unit:
        return None
    for prefix, value in PREFIXES.items():
        if display == prefix + unit:
            return 1.0 / value
    return None
