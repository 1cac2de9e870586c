"""The controllers' command limit (issue 28 item 4): every coil current within +-i_max.

A command above the limit is scaled down as a whole, all 12 currents by one factor, so the
current distribution of Eqs (1)-(4) keeps its shape (the wrench keeps its direction, torques
stay cancelled) and the force command becomes what the limited currents give at the assumed
height: F_z scaled by the same factor. A command that is not finite (a diverged estimate)
becomes no current and no force. Either way the command is reported as saturated.

The default limit is the amplifier's: the current its supply drives through a coil at rest,
U_max / R = 48 V / 2.65 ohm = 18.1 A (U_MAX, the current loop's default supply, and
params.MotorParams.R). The paper's runs stay far below it (3.6 A at the hover).
"""

from __future__ import annotations

import math

from .params import PAPER

U_MAX = 48.0                          # [V] the amplifier's supply (plant.LoopOptions.U_max)
I_MAX = U_MAX / PAPER.R               # [A] the default limit of every coil's current


def check_limit(i_max: float) -> None:
    if not (isinstance(i_max, (int, float)) and math.isfinite(i_max) and i_max > 0):
        raise ValueError(f"parameter i_max = {i_max!r} must be a finite number > 0")


def limit_command(currents, F_z: float, i_max: float):
    """(currents, F_z, saturated): the command itself when every |i_j| <= i_max, else both
    scaled by i_max / max |i_j| (a list), or zeros and 0 N when a current is not finite."""
    peak = 0.0
    for v in currents:
        if not math.isfinite(v):
            return [0.0] * len(currents), 0.0, True
        a = abs(v)
        if a > peak:
            peak = a
    if peak <= i_max:
        return currents, F_z, False
    scale = i_max / peak
    return [v * scale for v in currents], F_z * scale, True
