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
Set TOL_REPORT=1 (pytest -s) to print each comparison's observed ulps against its budget.
"""

from __future__ import annotations

import os

import numpy as np

EPS = float(np.finfo(float).eps)      # 2.2e-16: one ulp of 1.0


# C vs Python over an integrated run (<= 6000 steps of 10 us): a step's sums round within a
# few ulp of their block's largest term; a stable or free-falling motion carries that forward
# at most linearly in velocity (N h g / v_max x 4 ulp ~ 14 ulp for 3000 steps) and
# quadratically in height ((N h)^2 g / 2 z_max x 4 ulp ~ 50 ulp): 256 leaves a factor 5.
RUN_ULPS = 256


def sum_ulps(n_terms: int, ratio: float = 1.0) -> float:
    """Budget for two computations of one n-term sum that may round differently (another
    order, FMA or not: a BLAS kernel picked at run time): each lies within n_terms ulp of
    the sum of |terms| (Higham's gamma_n), so they differ by <= 2 n_terms; ratio: the sum of
    |terms| over the scale the test passes (> 1 where the sum cancels)."""
    return 2 * n_terms * ratio


# The power meter's P_z = u.i - R_hat i.i (- L_hat i di/dt): 12 products whose |terms| sum
# to at most twice the largest output of a run of random samples (1.2x seen).
METER_ULPS = sum_ulps(12, 2)


def column_scale(b) -> np.ndarray:
    """The largest |b| of each column of a 2-D array (a run: rows are steps)."""
    return np.max(np.abs(np.asarray(b, dtype=float)), axis=0)


def block_scale(b, *blocks: slice) -> np.ndarray:
    """Per-column scale of a run: the largest |b| over the column's block, a block being the
    columns of one quantity whose sums share terms (the 6 wrench components: a torque that
    is 0 by symmetry carries the rounding of its force-sized terms); other columns: their
    own largest |b|."""
    scale = column_scale(b)
    for blk in blocks:
        scale[blk] = scale[blk].max()
    return scale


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
    unit = EPS * np.broadcast_to(np.asarray(scale, dtype=float), a.shape)   # one ulp
    tol = ulps * unit
    err = np.abs(a - b)
    if os.environ.get("TOL_REPORT") and a.size:
        with np.errstate(divide="ignore", invalid="ignore"):
            seen = np.max(np.where(err > 0, err / unit, 0.0))
        print(f"\nTOL_REPORT {what}: {seen:.3g} of {ulps:g} ulp")
    bad = err > tol
    if np.any(bad):
        k = np.unravel_index(np.argmax(np.where(bad, err - tol, -np.inf)), a.shape)
        raise AssertionError(
            f"{what or 'values'} differ beyond {ulps:g} ulp of the scale at {tuple(map(int, k))}: "
            f"{a[k]!r} vs {b[k]!r}, |diff| = {err[k]:.3g} > {tol[k]:.3g}; "
            f"{int(bad.sum())} of {a.size} elements")
