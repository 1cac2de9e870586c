"""The tolerance rule of tests/, written once.

A comparison of two computed floats is one of three kinds:
- exact by design (same code path on the same inputs, integer or copied data, the same
  deterministic sequence of operations): the test asserts equality and says why;
- a rounding comparison (two computations of one quantity that round differently): the
  difference is bounded relative to the magnitude compared, |a - b| <= ulps * EPS * scale,
  with scale the magnitude of the compared quantity (the largest |b| unless a physical
  scale is named) and ulps a few ulps times the condition number stated at the call;
- a physics tolerance (model or integration accuracy): stated in the test, relative to
  the magnitude or in a named engineering unit.
"""

from __future__ import annotations

import numpy as np

EPS = float(np.finfo(float).eps)      # 2.2e-16: one ulp of 1.0


def column_scale(b) -> np.ndarray:
    """The largest |b| of each column of a 2-D array (a run: rows are steps)."""
    return np.max(np.abs(np.asarray(b, dtype=float)), axis=0)


def assert_close_rel(a, b, ulps: float, scale=None, what: str = "") -> None:
    """|a - b| <= ulps * EPS * scale elementwise, scale broadcast against a and b (default:
    the largest |b|). NaNs must sit in the same places."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    assert a.shape == b.shape, f"{what}: shapes {a.shape} and {b.shape}"
    nan = np.isnan(a)
    assert np.array_equal(nan, np.isnan(b)), f"{what}: NaNs in different places"
    a, b = np.where(nan, 0.0, a), np.where(nan, 0.0, b)
    if scale is None:
        scale = np.max(np.abs(b)) if b.size else 0.0
    tol = ulps * EPS * np.broadcast_to(np.asarray(scale, dtype=float), a.shape)
    err = np.abs(a - b)
    bad = err > tol
    if np.any(bad):
        k = np.unravel_index(np.argmax(np.where(bad, err - tol, -np.inf)), a.shape)
        raise AssertionError(
            f"{what or 'values'} differ beyond {ulps:g} ulp of the scale at {tuple(map(int, k))}: "
            f"{a[k]!r} vs {b[k]!r}, |diff| = {err[k]:.3g} > {tol[k]:.3g}; "
            f"{int(bad.sum())} of {a.size} elements")
