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
from scipy.optimize import curve_fit
from scipy.signal import find_peaks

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


def hover(t, z, mode, z_ce: float) -> Hover:
    """Metrics of the hover phase (from the rise's end to the landing command)."""
    t, z, mode = map(np.asarray, (t, z, mode))
    k0 = switch_index(mode, RISING, HOVERING)
    if k0 is None:
        raise ValueError("the trajectory never switches from rising to hovering")
    k1 = switch_index(mode, HOVERING, DESCENDING, k0)
    k1 = len(t) if k1 is None else k1
    zh = z[k0:k1]
    return Hover(float(t[k0 - 1]), float(z[k0 - 1]), float(zh.min() - z_ce),
                 float(zh.max() - z_ce), oscillation_frequency(t[k0:k1], zh))


def oscillation_frequency(t, z) -> float:
    """Frequency [Hz] of a least-squares fit c + a sin(2 pi f t) + b cos(2 pi f t).

    Started from the peak of a 16x zero-padded spectrum: a plain FFT bin over 0.8 s
    (1.25 Hz) would be far too coarse for a 10 % test; the fit then refines it.
    """
    t, z = np.asarray(t, float), np.asarray(z, float)
    if len(t) < 8:
        raise ValueError("too few samples to fit an oscillation")
    x = z - z.mean()
    dt = (t[-1] - t[0]) / (len(t) - 1)
    n = 16 * len(x)
    spec = np.abs(np.fft.rfft(x * np.hanning(len(x)), n))
    spec[0] = 0.0
    f0 = float(np.fft.rfftfreq(n, dt)[np.argmax(spec)])
    tt = t - t[0]
    scale = max(np.abs(x).max(), 1e-30)

    def model(tt, f, a, b, c):
        w = 2 * math.pi * f * tt
        return c + a * np.sin(w) + b * np.cos(w)

    best = None
    for f_start in (f0 * 0.8, f0, f0 * 1.25):
        try:
            p, _ = curve_fit(model, tt, x / scale, p0=[f_start, 1.0, 0.0, 0.0], maxfev=5000)
        except RuntimeError:
            continue
        res = np.sum((model(tt, *p) - x / scale) ** 2)
        if best is None or res < best[0]:
            best = (res, abs(p[0]))
    if best is None:
        raise ValueError("the oscillation fit did not converge")
    return float(best[1])


def landing(t, z, mode, v_impact) -> Landing:
    """The last descent: height at the current cut-off and the touchdown speed after it."""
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
    return Landing(float(t[k - 1]), float(z[k - 1]), float(v_impact[-1]))


class Oscillation(NamedTuple):
    peak_height: float   # largest z [m]
    peaks: int           # maxima in the record
    period: float        # mean spacing of the maxima [s]


def free_oscillation(t, z, min_height: float) -> Oscillation:
    """Peaks above min_height of an undamped bounce (Fig 3), a peak cut by the record's
    end included; maxima located to sub-sample by a parabola."""
    t, z = np.asarray(t, float), np.asarray(z, float)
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
