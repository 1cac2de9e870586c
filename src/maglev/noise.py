"""Seeded random errors drawn every sample, in blocks (same seed, same sequence, bit for bit)."""

from __future__ import annotations

import numpy as np

DISTRIBUTIONS = ("uniform", "gaussian")


class ErrorStream:
    """Zero-mean random numbers of a given size: uniform on [-size, size] or gaussian with
    standard deviation `size`; `width` values per draw. size 0 gives zeros."""

    def __init__(self, size: float, distribution: str = "uniform", seed: int = 0,
                 width: int = 1, block: int = 4096):
        if not (np.isfinite(size) and size >= 0):
            raise ValueError(f"error size = {size!r} must be a finite number >= 0")
        if distribution not in DISTRIBUTIONS:
            raise ValueError(f"error distribution {distribution!r} is not one of "
                             f"{', '.join(DISTRIBUTIONS)}")
        self.size, self.distribution, self.width, self.block = size, distribution, width, block
        self.rng = np.random.Generator(np.random.PCG64(int(seed)))
        self._buf = np.zeros((0, width))
        self._pos = 0
        self._zero = np.zeros(width)

    def _refill(self):
        shape = (self.block, self.width)
        if self.distribution == "uniform":
            self._buf = self.rng.uniform(-self.size, self.size, shape)
        else:
            self._buf = self.rng.normal(0.0, self.size, shape)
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
