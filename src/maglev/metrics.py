"""Measures of a takeoff / hover / landing trajectory, as the paper reads its figures.

Inputs are sampled arrays: time t [s], height z [m], controller mode (0 landed, 1 rising,
2 hovering, 3 descending) and, where needed, the touchdown speed v_impact [m/s]. mode[k] is
the mode that held over the sample interval ending at t[k] (a co-simulation records each
FMU's outputs after its step), so a switch seen at k was decided at t[k-1], with the mover
at z[k-1].
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .controller import DESCENDING, HOVERING, LANDED, RISING


def _first(mask: np.ndarray) -> int | None:
    idx = np.flatnonzero(mask)
    return int(idx[0]) if len(idx) else None


def switch_index(mode: np.ndarray, before: int, after: int, start: int = 0) -> int | None:
    """First sample k >= start with mode[k-1] == before and mode[k] == after."""
    m = np.asarray(mode)
    hits = np.flatnonzero((m[:-1] == before) & (m[1:] == after)) + 1
    hits = hits[hits >= start]
    return int(hits[0]) if len(hits) else None


class Landing(NamedTuple):
    switch_time: float    # controller cut the current (descending -> landed) [s]
    fall_height: float    # height at the cut-off: the last free fall [m]
    touchdown_speed: float  # |v_z| at the last touchdown [m/s]


class Hover(NamedTuple):
    switch_time: float     # rising -> hovering [s]
    switch_height: float   # z at that instant [m]
    ripple_low: float      # min(z) - z_ce while hovering [m]
    ripple_high: float     # max(z) - z_ce while hovering [m]
    frequency: float       # fitted oscillation frequency [Hz]
    mean: float            # mean(z) - z_ce while hovering [m]


def hover(t, z, mode, z_ce: float, strict: bool = True) -> Hover:
    """Metrics of the hover phase (from the rise's end to the landing command).

    Raises ValueError when the trajectory never switches from rising to hovering, and, if
    strict, when the hover is too short to fit its oscillation (strict=False: frequency NaN;
    the fit needs about a period, 0.16 s).
    """
    t, z, mode = map(np.asarray, (t, z, mode))
    k0 = switch_index(mode, RISING, HOVERING)
    if k0 is None:
        raise ValueError("the trajectory never switches from rising to hovering")
    k1 = switch_index(mode, HOVERING, DESCENDING, k0)
    k1 = len(t) if k1 is None else k1
    zh = z[k0:k1]
    try:
        f = oscillation_frequency(t[k0:k1], zh)
    except ValueError:
        if strict:
            raise
        f = math.nan
    return Hover(float(t[k0 - 1]), float(z[k0 - 1]), float(zh.min() - z_ce),
                 float(zh.max() - z_ce), f, float(zh.mean() - z_ce))


def oscillation_frequency(t, z, lag_time: float = 5e-3) -> float:
    """Natural frequency [Hz] of a noise-driven oscillation, from its dynamics.

    Least squares of the linear oscillator on samples Delta = lag_time apart:
        z_{k+1} + z_{k-1} = 2 cos(w Delta) z_k + c,   f = w / 2 pi.
    The hover motion is an undamped oscillator driven by the random force error: its
    amplitude and phase wander, which pulls a constant-amplitude sine fit off by 10 % and
    more over 0.8 s, and an FFT bin (1.25 Hz) is far too coarse; the oscillator's own
    recursion is what the noise does not change. 5 ms keeps w Delta ~ 0.2 rad, large enough
    against measurement noise, small enough against the forcing's correlation.
    """
    t, z = np.asarray(t, float), np.asarray(z, float)
    dt = (t[-1] - t[0]) / (len(t) - 1) if len(t) > 1 else 0.0
    lag = max(1, int(round(lag_time / dt))) if dt > 0 else 1
    zd = z[::lag]
    if len(zd) < 8:
        raise ValueError("too few samples to fit an oscillation")
    y = zd[2:] + zd[:-2]
    x = zd[1:-1] - zd[1:-1].mean()
    b = float(x @ (y - y.mean()) / (x @ x))
    if not -2.0 < b < 2.0:
        raise ValueError("the record does not oscillate")
    return math.acos(b / 2) / (lag * dt) / (2 * math.pi)


def touchdowns(contact) -> np.ndarray:
    """The samples of the touchdowns: the contact onsets. The plant's `contact` is true at
    every sample in whose interval the mover touched the stator (a bounce or a lift-off
    within the step included), and its `v_impact` records that touchdown at the same
    sample, so v_impact changes only at contact samples."""
    c = np.asarray(contact).astype(bool)
    return np.flatnonzero(c[1:] & ~c[:-1]) + 1


def landing(t, z, mode, v_impact, contact=None) -> Landing:
    """The last descent: height at the current cut-off and the touchdown speed after it:
    v_impact at the last contact onset when `contact` is given (and has one), else its last
    value; the two agree when the mover lands and stays."""
    t, z, mode, v_impact = map(np.asarray, (t, z, mode, v_impact))
    k = None
    start = 0
    while True:
        nxt = switch_index(mode, DESCENDING, LANDED, start)
        if nxt is None:
            break
        k, start = nxt, nxt + 1
    if k is None:
        raise ValueError("the trajectory never switches from descending to landed")
    speed = float(v_impact[-1])
    if contact is not None:
        onsets = touchdowns(contact)
        if len(onsets):
            speed = float(v_impact[onsets[-1]])
    return Landing(float(t[k - 1]), float(z[k - 1]), speed)


ZERO_POWER, WINDOW_END = "zero power", "window end"


def switch_cause(start_time: float, decision_time: float, t_run: float, dT: float) -> str:
    """How the window rule of section 3 switched: ZERO_POWER when |P_z| fell below P_zmin
    inside [t_run - dT, t_run + dT] after the start, WINDOW_END when the window closed
    (decision_time - start_time >= t_run + dT). Times are the controller's sample times."""
    s = decision_time - start_time
    return WINDOW_END if s >= t_run + dT - 1e-12 else ZERO_POWER


def start_time(t, mode, after: int, start: int = 0) -> float | None:
    """The sample time at which the controller decided to enter mode `after` (first from
    `start`): mode[k] holds over the interval ending at t[k], so the decision was at t[k-1]."""
    m = np.asarray(mode)
    hits = np.flatnonzero(m[1:] == after) + 1
    hits = hits[(hits >= start) & (m[hits - 1] != after)]
    return float(np.asarray(t)[hits[0] - 1]) if len(hits) else None


class Oscillation(NamedTuple):
    peak_height: float   # largest z [m]
    peaks: int           # maxima in the record
    period: float        # mean spacing of the maxima [s]


def free_oscillation(t, z, min_height: float) -> Oscillation:
    """Peaks above min_height of an undamped bounce (Fig 3), a peak cut by the record's
    end included; maxima located to sub-sample by a parabola."""
    t, z = np.asarray(t, float), np.asarray(z, float)
    from scipy.signal import find_peaks  # here: scipy.signal takes ~0.3 s to import

    idx, _ = find_peaks(z, height=min_height, prominence=min_height / 10)
    times = []
    for i in idx:
        if 0 < i < len(z) - 1:
            y0, y1, y2 = z[i - 1], z[i], z[i + 1]
            den = y0 - 2 * y1 + y2
            shift = 0.5 * (y0 - y2) / den if den != 0 else 0.0
            times.append(t[i] + shift * (t[i + 1] - t[i]))
    period = float(np.mean(np.diff(times))) if len(times) > 1 else math.nan
    return Oscillation(float(z.max()), len(idx), period)
