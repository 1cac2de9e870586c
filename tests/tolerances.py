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
import re

import numpy as np

EPS = float(np.finfo(float).eps)      # 2.2e-16: one ulp of 1.0


# Integrated runs compared step by step (C vs Python, two FMU flavours), each quantity
# against the largest magnitude of its block (block_scale, RESULT_BLOCKS):
# - computed in a step from the state (u, i, wrench, power): sums of up to ~12 terms of the
#   block's magnitude, a few roundings per flavour (<= 10 ulp seen); 64 leaves a margin;
STEP_ULPS = 64
# - the state (position, speed, impact speed): the per-step force rounding (<= 8 ulp of
#   F_z ~ m g) integrated coherently over a run of T <= 60 ms gives a height error
#   <= 8 eps g T^2 / 2, <= 400 ulp of the smallest height range (0.17 mm) of the runs
#   compared (52 ulp seen over 20 ms); 1024 leaves a factor 2.5 on that worst case.
STATE_ULPS = 1024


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


# Result-table columns that form one block (per FMU instance), by name ("plant.z" or "z").
RESULT_BLOCKS = tuple(r"(^|\.)" + p for p in (
    r"(x|y|z)$", r"(roll|pitch|yaw)$", r"v[xyz]$", r"w[xyz]$", r"u_[A-D][123]$",
    r"i(_meas)?_[A-D][123]$", r"[FT][xyz]$", r"P_(z|elec|R)$"))
STATE_COLUMNS = (r"(^|\.)(x|y|z|roll|pitch|yaw|v[xyz]|w[xyz]|v_impact|z_hat|v_hat"
                 r"|T_[A-D][123]|T_magnet)$")


def block_scale(b, *blocks: slice) -> np.ndarray:
    """Per-column scale of a run: the largest |b| over the column's block, a block being the
    columns of one quantity whose sums share terms (the 6 wrench components: a torque that
    is 0 by symmetry carries the rounding of its force-sized terms); other columns: their
    own largest |b|."""
    scale = column_scale(b)
    for blk in blocks:
        scale[blk] = scale[blk].max()
    return scale


def wave_scale(pose, params, i=None) -> float:
    """The largest sum over the plane waves of |exp(w_m . p) G_m| (or |exp(w_m . p) G_m i|):
    the magnitude that the wave sum of Gamma (or of the held wrench) rounds against; up to
    ~12x the largest entry of Gamma for the Halbach field's 800 waves."""
    from maglev import wrench

    G = wrench.wrench_basis(wrench.rotation(*pose[3:6]), params)
    ph = np.abs(wrench.phase(pose[:3], params))
    terms = ph[:, None, None] * np.abs(G) if i is None else ph[:, None] * np.abs(G @ i)
    return float(terms.sum(0).max())


def assert_close_rel(a, b, ulps, scale=None, what: str = "") -> None:
    """|a - b| <= ulps * EPS * scale elementwise, ulps and scale broadcast against a and b
    (scale by default the largest |b|). NaNs must sit in the same places."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    assert a.shape == b.shape, f"{what}: shapes {a.shape} and {b.shape}"
    nan = np.isnan(a)
    assert np.array_equal(nan, np.isnan(b)), f"{what}: NaNs in different places"
    a, b = np.where(nan, 0.0, a), np.where(nan, 0.0, b)
    if scale is None:
        scale = np.max(np.abs(b)) if b.size else 0.0
    unit = EPS * np.broadcast_to(np.asarray(scale, dtype=float), a.shape)   # one ulp
    budget = np.broadcast_to(np.asarray(ulps, dtype=float), a.shape)
    tol = budget * unit
    err = np.abs(a - b)
    if os.environ.get("TOL_REPORT") and a.size:
        with np.errstate(divide="ignore", invalid="ignore"):
            seen = np.where(err > 0, err / unit, 0.0)
            used = np.where(budget > 0, seen / budget, np.where(seen > 0, np.inf, 0.0))
        k = np.unravel_index(np.argmax(used), a.shape)
        print(f"\nTOL_REPORT {what}: {seen[k]:.3g} of {budget[k]:g} ulp")
    bad = err > tol
    if np.any(bad):
        k = np.unravel_index(np.argmax(np.where(bad, err - tol, -np.inf)), a.shape)
        raise AssertionError(
            f"{what or 'values'} differ beyond {budget[k]:g} ulp of the scale at "
            f"{tuple(map(int, k))}: "
            f"{a[k]!r} vs {b[k]!r}, |diff| = {err[k]:.3g} > {tol[k]:.3g}; "
            f"{int(bad.sum())} of {a.size} elements")


def assert_results_close(a, b, what: str = "") -> None:
    """Two result tables with the same columns (cosim Results, or fmpy's structured arrays):
    the time grids equal, every other column within STATE_ULPS (the state) or STEP_ULPS (the
    rest) of the largest magnitude of its block (RESULT_BLOCKS, per instance) over the run."""
    names = list(b.columns) if hasattr(b, "columns") else list(b.dtype.names)
    assert (list(a.columns) if hasattr(a, "columns") else list(a.dtype.names)) == names, what
    time = (a.time, b.time) if hasattr(b, "time") else (a["time"], b["time"])
    assert np.array_equal(*time), f"{what}: the time grids differ"
    cols = [c for c in names if c != "time"]
    mag = {c: float(np.max(np.abs(np.asarray(b[c], dtype=float)), initial=0.0)) for c in cols}
    scale = dict(mag)
    for pat in RESULT_BLOCKS:
        groups: dict[str, list[str]] = {}
        for c in cols:
            if re.search(pat, c):
                groups.setdefault(c.rpartition(".")[0], []).append(c)
        for members in groups.values():
            top = max(mag[c] for c in members)
            scale.update(dict.fromkeys(members, top))
    for c in cols:
        ulps = STATE_ULPS if re.search(STATE_COLUMNS, c) else STEP_ULPS
        assert_close_rel(a[c], b[c], ulps, scale[c], f"{what} {c}")
