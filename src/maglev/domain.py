"""Where the plant model holds, and how a state that left it is reported (issue 28).

The wrench model is the field of the magnet array above its surface z = 0: below it (inside
the magnets) the decaying modes grow instead, and nothing in the model keeps the coils out
of the stator except the contact of the footprint. A step ends outside the valid domain when
- a state variable is not finite (the integration diverged),
- the footprint's lowest point (the corners, or the origin) is below the stator surface by
  more than BELOW_TOL (the contact failed to hold it),
- the footprint holds but the coils' lowest point is below the surface by more than
  BELOW_TOL: tilted beyond the footprint (a footprint smaller than the coil array, or the
  origin alone, lets the coil edges dip into the magnets),
- z is beyond Z_MAX, the range the infinite-array field model is used over.
BELOW_TOL is the depth at which the fundamental extrapolated below the surface is 1 % above
its surface value: ln(1.01) / k = 56 um for the paper's tau. Z_MAX is one pole pitch (17.7
mm, 17.7 x the paper's hover gap): the fundamental is down to e^-pi = 4 % there, so no
current the amplifier gives lifts the mover that far; a run that gets there has diverged,
and the gap is no longer small against the mover, where the infinite array stops being the
field.

The messages are written alike by the C mirror (models/native/src/domain.c).
"""

from __future__ import annotations

import math

from .geometry import COIL_NAMES
from .params import MotorParams

FIELD_EXCESS = 0.01       # the field extrapolated below the surface: at most 1 % too large
POSE = ("x", "y", "z", "roll", "pitch", "yaw")
RATES = ("vx", "vy", "vz", "wx", "wy", "wz")


def below_tolerance(p: MotorParams) -> float:
    """BELOW_TOL [m]: the depth below z = 0 where e^{k d} = 1 + FIELD_EXCESS."""
    return math.log1p(FIELD_EXCESS) / p.k


def z_max(p: MotorParams) -> float:
    """Z_MAX [m]: one pole pitch."""
    return p.tau


def coil_outline(p: MotorParams) -> tuple[tuple[float, float], ...]:
    """The corners (x, y) of each unit's bounding rectangle on the bottom face (mover frame),
    units A, B, C, D, each corner (+,+), (-,+), (-,-), (+,-) about the unit's centre. Their
    convex hull holds every conductor (bars and nested turns alike), so the lowest of them is
    the coils' lowest point at any attitude."""
    along = p.L_side / 2 + p.c_bundle / 2                        # along the straight sides
    across = 4 * p.tau / 3 + p.side_spacing / 2 + p.c_bundle / 2  # three coils side by side
    out = []
    for cx, cy, hx, hy in ((0.0, p.Y0, across, along), (p.X0, 0.0, along, across),
                           (0.0, -p.Y0, across, along), (-p.X0, 0.0, along, across)):
        out += [(cx + hx, cy + hy), (cx - hx, cy + hy), (cx - hx, cy - hy), (cx + hx, cy - hy)]
    return tuple(out)


def drop(roll: float, pitch: float, points) -> float:
    """How far the lowest of the bottom-face points (x, y) sits below the origin [m]: the
    largest of sin(pitch) x - cos(pitch) sin(roll) y (dynamics.corner_gap's terms)."""
    a, b = math.cos(pitch) * math.sin(roll), math.sin(pitch)
    d = -math.inf
    for x, y in points:
        v = b * x - a * y
        if v > d:
            d = v
    return d


def current_error(i_cmd) -> str | None:
    """The first commanded current that is not finite, as 'input i_A1 = nan is not
    finite', or None."""
    for name, v in zip(COIL_NAMES, i_cmd, strict=True):
        if not math.isfinite(v):
            return f"input i_{name} = {float(v)!r} is not finite"
    return None


def state_error(p: MotorParams, q, twist, footprint, coils) -> str | None:
    """Why the pose q (6) and twist (6) lie outside the valid domain, or None; footprint:
    the contact points of the bottom face (dynamics.Body.corners), coils: coil_outline."""
    for names, values in ((POSE, q), (RATES, twist)):
        for name, v in zip(names, values, strict=True):
            if not math.isfinite(v):
                return f"{name} = {float(v)!r} is not finite (the integration diverged)"
    z, roll, pitch = float(q[2]), float(q[3]), float(q[4])
    tol = below_tolerance(p)
    low = drop(roll, pitch, footprint) - z
    if low > tol:
        return (f"z = {z:.6g} m: the footprint's lowest point is {low:.3g} m below the stator "
                f"surface (the contact failed; tolerance {tol:.3g} m)")
    low = drop(roll, pitch, coils) - z
    if low > tol:
        return (f"roll = {roll:.6g} rad, pitch = {pitch:.6g} rad: tilt beyond the footprint, "
                f"the coils' lowest point is {low:.3g} m below the stator surface (the field "
                f"model holds above the magnets; tolerance {tol:.3g} m)")
    if z > z_max(p):
        return f"z = {z:.6g} m is beyond the field model's range (z <= tau = {z_max(p):.6g} m)"
    return None
