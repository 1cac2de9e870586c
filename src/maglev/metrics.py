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


# --- The same measures from a trajectory read in blocks (bounded memory) -------------------

HOVER_FIT_WINDOW = 2.0   # s of hover a Scan keeps for the oscillation fit (the paper's: 0.8 s)


class Scan:
    """hover(), landing() and the switch times of a trajectory fed in consecutive blocks of
    samples (feed), in memory bounded by the block and the fit window, not the run's length;
    the figures are those of the whole-array functions, to the bit, with one cap: a hover
    longer than `fit_window` seconds fits its frequency on its first `fit_window` seconds
    (and needs a second pass, feed_hover, for its mean: needs_hover_pass)."""

    def __init__(self, fit_window: float = HOVER_FIT_WINDOW):
        if not fit_window > 0:
            raise ValueError(f"fit_window must be positive, not {fit_window!r}")
        self.fit_window = fit_window
        self.n = 0                      # samples fed
        self._prev = None               # the last sample fed, as 1-sample arrays
        # first entry into a mode [s] (start_time); switches: (sample k, t[k-1], z[k-1])
        self.rise_start = self.descent_start = None
        self.hover_start = self.hover_end = self.first_landing = self.last_landing = None
        self._onset_speed = None        # v_impact at the last contact onset
        self.last = None                # (mode, z, v_impact) of the last sample
        self._window: list[tuple] = []  # the hover's first rows (t, z, mode), from k0 - 1
        self._window_next = 0           # the next row the window takes
        self._window_open = True
        self._capped = False            # the hover outlasts the fit window
        self._low = self._high = None   # running min / max of the hover's z
        self._hover_sum = None          # PairwiseSum of the hover's z (second pass)
        self._hover_fed = 0

    def feed(self, t, z, mode, v_impact, contact=None) -> None:
        cur = [np.asarray(a, float) for a in (t, z, mode, v_impact)]
        cur.append(np.zeros(len(cur[0])) if contact is None else np.asarray(contact, float))
        if not len(cur[0]):
            return
        prev, self._prev = self._prev, [a[-1:] for a in cur]
        # the previous block's last sample first: a switch across blocks is seen once
        te, ze, me, ve, ce = cur if prev is None else [np.concatenate(p) for p in
                                                       zip(prev, cur, strict=True)]
        base = self.n - (prev is not None)          # the sample number of te[0]
        self.n += len(cur[0])

        def found(mask) -> np.ndarray:              # sample numbers k where mask[k - 1]
            return np.flatnonzero(mask) + 1 + base

        def at(k: int) -> tuple[int, float, float]:  # a switch seen at k: (k, t, z at k - 1)
            return k, float(te[k - 1 - base]), float(ze[k - 1 - base])

        def entered(mode: int) -> float | None:     # start_time(t, mode, after=mode)
            k = found((m1 == mode) & (m0 != mode))
            return at(int(k[0]))[1] if len(k) else None

        m0, m1 = me[:-1], me[1:]
        if self.rise_start is None:
            self.rise_start = entered(RISING)
        if self.descent_start is None:
            self.descent_start = entered(DESCENDING)
        if self.hover_start is None:
            k = found((m0 == RISING) & (m1 == HOVERING))
            self.hover_start = at(int(k[0])) if len(k) else None
        if self.hover_start is not None and self.hover_end is None:
            k = found((m0 == HOVERING) & (m1 == DESCENDING))
            k = k[k >= self.hover_start[0]]
            self.hover_end = at(int(k[0])) if len(k) else None
        landings = found((m0 == DESCENDING) & (m1 == LANDED))
        if len(landings):
            if self.first_landing is None:
                self.first_landing = at(int(landings[0]))
            self.last_landing = at(int(landings[-1]))
        onsets = found((ce[1:] != 0) & (ce[:-1] == 0))
        if len(onsets):
            self._onset_speed = float(ve[onsets[-1] - base])
        self.last = (float(me[-1]), float(ze[-1]), float(ve[-1]))
        if self.hover_start is not None:
            self._hover_rows(base, te, ze, me)

    def _hover_rows(self, base: int, te, ze, me) -> None:
        """The hover's running extremes, and its first rows into the fit window."""
        k0 = self.hover_start[0]
        k1 = self.hover_end[0] if self.hover_end is not None else base + len(te)
        a, b = max(k0 - base, 0), max(min(k1, base + len(te)) - base, 0)
        if a < b:
            low, high = ze[a:b].min(), ze[a:b].max()
            self._low = low if self._low is None else np.minimum(self._low, low)
            self._high = high if self._high is None else np.maximum(self._high, high)
        if not self._window_open:
            return
        a = max(self._window_next, k0 - 1) - base
        b = len(te) if self.hover_end is None else min(k1 + 1 - base, len(te))
        # hover rows within fit_window of the switch, and the descent's first row after them
        late = np.flatnonzero(te[a:b] - self.hover_start[1] > self.fit_window)
        if len(late) and a + late[0] < min(k1 - base, b):
            b, self._capped, self._window_open = a + late[0], True, False
        elif self.hover_end is not None and b == k1 + 1 - base:
            self._window_open = False
        if a < b:
            self._window.append((te[a:b].copy(), ze[a:b].copy(), me[a:b].copy()))
            self._window_next = base + b

    @property
    def needs_hover_pass(self) -> bool:
        """The hover outlasted the fit window: its mean needs its z fed again (feed_hover)."""
        return self._capped

    def feed_hover(self, z) -> None:
        """Second pass (needs_hover_pass): the trajectory's z again, in blocks from sample 0;
        the hover's samples go into its mean, summed as numpy sums the whole hover."""
        k0 = self.hover_start[0]
        k1 = self.hover_end[0] if self.hover_end is not None else self.n
        if self._hover_sum is None:
            self._hover_sum = PairwiseSum(k1 - k0)
        z = np.asarray(z, float)
        a, b = self._hover_fed, self._hover_fed + len(z)
        self._hover_fed = b
        if a < k1 and b > k0:
            self._hover_sum.feed(z[max(k0 - a, 0):min(k1, b) - a])

    def hover(self, z_ce: float, strict: bool = True) -> Hover:
        """As hover(t, z, mode, z_ce, strict) of the whole trajectory (see the class)."""
        if self.hover_start is None:
            raise ValueError("the trajectory never switches from rising to hovering")
        t, z, mode = (np.concatenate(c) for c in zip(*self._window, strict=True))
        h = hover(t, z, mode, z_ce, strict)
        if not self._capped:
            return h
        if self._hover_sum is None or not self._hover_sum.done:
            raise RuntimeError("a hover longer than the fit window needs feed_hover first")
        mean = np.float64(self._hover_sum.value) / self._hover_sum.n
        return h._replace(ripple_low=float(self._low - z_ce),
                          ripple_high=float(self._high - z_ce), mean=float(mean - z_ce))

    def landing(self) -> Landing:
        """As landing(t, z, mode, v_impact, contact) of the whole trajectory (contact as
        fed)."""
        if self.last_landing is None:
            raise ValueError("the trajectory never switches from descending to landed")
        speed = self.last[2] if self._onset_speed is None else self._onset_speed
        return Landing(self.last_landing[1], self.last_landing[2], speed)


class PairwiseSum:
    """The sum of n values fed in consecutive pieces, equal to numpy's sum of the n values
    in one array: numpy sums pairwise, halving a range of more than 128 values at
    n // 2 - (n // 2) % 8, so the ranges of at most `most` values on that tree are summed by
    numpy itself (each a sum of its own length) and joined in the tree's order."""

    def __init__(self, n: int, most: int = 1 << 16):
        if most < 128:
            raise ValueError("most must be at least 128 (numpy's pairwise block)")
        self.n, self.most = n, most
        self._sizes = iter(_leaves(n, most))
        self._size = next(self._sizes, None)
        self._buf: list[np.ndarray] = []
        self._buffered = 0
        self._sums: list[float] = []
        self.fed = 0

    def feed(self, x) -> None:
        x = np.asarray(x, float)
        self.fed += len(x)
        if self.fed > self.n:
            raise ValueError(f"more than the {self.n} values announced")
        while len(x):
            take = min(self._size - self._buffered, len(x))
            self._buf.append(x[:take])
            self._buffered += take
            x = x[take:]
            if self._buffered == self._size:
                self._sums.append(np.concatenate(self._buf).sum())
                self._buf, self._buffered = [], 0
                self._size = next(self._sizes, None)

    @property
    def done(self) -> bool:
        return self.fed == self.n

    @property
    def value(self) -> float:
        if not self.done:
            raise ValueError(f"{self.fed} of {self.n} values fed")
        if self.n == 0:
            return 0.0
        return _join(self.n, self.most, iter(self._sums))


def _leaves(n: int, most: int):
    """The sizes of the ranges of at most `most` values on numpy's pairwise tree of n."""
    if n <= most:
        yield n
        return
    half = n // 2 - (n // 2) % 8
    yield from _leaves(half, most)
    yield from _leaves(n - half, most)


def _join(n: int, most: int, sums) -> float:
    if n <= most:
        return next(sums)
    half = n // 2 - (n // 2) % 8
    return _join(half, most, sums) + _join(n - half, most, sums)
