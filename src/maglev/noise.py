"""Seeded random errors drawn every sample, the same bit for bit in Python and in portable C
(models/native/src/noise.c).

Generator: SFC64 (Doty-Humphrey's small fast chaotic generator; numpy.random.SFC64 runs the
same recurrence, so blocks are drawn by numpy). State (a, b, c, w), one output:
    t = a + b + w;  w += 1;  a = b ^ (b >> 11);  b = c + (c << 3);  c = rotl(c, 24) + t.
Seeding (this project's, written so that C99 reproduces it): the key
    x = uint64(seed) XOR (stream << 32)
starts a splitmix64 sequence; its first three outputs are a, b, c; w = 1; the first 12
outputs are discarded. Every use has its own stream number (STREAMS), so two FMUs given the
same seed still draw independent errors.
Transforms: u = (raw >> 11) 2^-53 in [0, 1). Uniform error on [-size, size]:
size (2u - 1) (exact up to the last product). Gaussian error of standard deviation size:
Box-Muller from two consecutive uniforms, size sqrt(-2 ln(1 - u1)) cos(2 pi u2), with libm's
log, cos and sqrt (the same glibc gives the same bits; another libm may differ in the last
bit).
"""

from __future__ import annotations

import math

import numpy as np

DISTRIBUTIONS = ("uniform", "gaussian")
STREAMS = {"amplifier": 0, "power": 1, "noise_u": 2, "noise_i": 3,
           "adc_u": 20, "adc_i": 21,
           "amp_gain": 10, "amp_offset": 11, "amp_noise": 12,   # the current loop's errors
           "observer_meas": 30, "observer_adc_u": 31, "observer_adc_i": 32,
           "observer_offset": 33,                                # ObserverController's
           "power_offset": 4, "plant_offset": 13}   # reading offsets (power.reading_offsets)
MASK = (1 << 64) - 1
TWO_PI = 2 * math.pi


def splitmix64(x: int) -> tuple[int, int]:
    """(next state, output) of splitmix64."""
    x = (x + 0x9E3779B97F4A7C15) & MASK
    z = x
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return x, z ^ (z >> 31)


def sfc64_state(seed: int, stream: int) -> list[int]:
    """The SFC64 state (a, b, c, w) for a seed and stream, before the 12 discarded outputs."""
    x = (int(seed) & MASK) ^ ((int(stream) << 32) & MASK)
    abc = []
    for _ in range(3):
        x, out = splitmix64(x)
        abc.append(out)
    return [*abc, 1]


def generator(seed: int, stream: int) -> np.random.SFC64:
    """numpy's SFC64 with this project's seeding, warmed up (12 outputs discarded)."""
    bg = np.random.SFC64(0)
    bg.state = {"bit_generator": "SFC64",
                "state": {"state": np.array(sfc64_state(seed, stream), dtype=np.uint64)},
                "has_uint32": 0, "uinteger": 0}
    bg.random_raw(12)
    return bg


def uniforms(raw: np.ndarray) -> np.ndarray:
    """Doubles in [0, 1) from the top 53 bits of each raw output."""
    return (raw >> np.uint64(11)).astype(np.float64) * 2.0**-53


class ErrorStream:
    """Zero-mean random numbers of a given size: uniform on [-size, size] or gaussian with
    standard deviation `size`; `width` values per draw. size 0 gives zeros and draws
    nothing."""

    def __init__(self, size: float, distribution: str = "uniform", seed: int = 0,
                 width: int = 1, stream: int = 0, block: int = 4096):
        if not (np.isfinite(size) and size >= 0):
            raise ValueError(f"error size = {size!r} must be a finite number >= 0")
        if distribution not in DISTRIBUTIONS:
            raise ValueError(f"error distribution {distribution!r} is not one of "
                             f"{', '.join(DISTRIBUTIONS)}")
        self.size, self.distribution, self.width, self.block = size, distribution, width, block
        self.bg = generator(seed, stream)
        self._buf = np.zeros((0, width))
        self._pos = 0
        self._zero = np.zeros(width)

    def _refill(self):
        n = self.block * self.width
        if self.distribution == "uniform":
            vals = self.size * (2.0 * uniforms(self.bg.random_raw(n)) - 1.0)
        else:
            u = uniforms(self.bg.random_raw(2 * n)).tolist()
            s, log, cos, sqrt = self.size, math.log, math.cos, math.sqrt
            vals = np.array([s * (sqrt(-2.0 * log(1.0 - u[2 * j])) * cos(TWO_PI * u[2 * j + 1]))
                             for j in range(n)])
        self._buf = vals.reshape(self.block, self.width)
        self._pos = 0

    def draw(self) -> np.ndarray:
        """The next `width` values (a view: copy it to keep it)."""
        if self.size == 0:
            return self._zero
        if self._pos >= len(self._buf):
            self._refill()
        row = self._buf[self._pos]
        self._pos += 1
        return row
