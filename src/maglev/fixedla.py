"""Small products with a fixed rounding, for the stepping path: the same bits on every CPU.

Rule (docs/native.md, "CPU dispatch"): nothing a simulation step computes may depend on the
CPU's run-time dispatch. Hence, in the step path:
- no BLAS (`@`, np.dot, matmul, tensordot, einsum's BLAS paths, np.linalg): OpenBLAS picks a
  kernel per CPU (OPENBLAS_CORETYPE), and its summation order and fused multiply-adds change
  with it. Sums are written out here, in the order of the C flavour's loops
  (`s = 0.0; for (j...) s += a[j] * b[j];`), which makes the two flavours equal bit for bit;
- no complex128 ufuncs: numpy's multiply, absolute and square of complex128 have fused
  multiply-add kernels (X86_V3: AVX2 + FMA, measured to change the last bit). Complex
  arithmetic is written on (re, im) pairs of float64, as models/native/src/cplx.h;
- no float64 transcendental ufuncs (exp, log, sin, cos, expm1, arcsinh, power, ...): numpy
  has SIMD approximations of them for X86_V3 and X86_V4 (AVX-512, SVML), ulps away from
  libm. The step path calls math.* (libm, as the C flavour) on scalars, or `libm` below.
numpy kernels that are dispatch-independent (used freely): elementwise float64 +, -, *, /,
sqrt, abs, negative, rint, clip, comparisons and where (each element one correctly rounded
IEEE operation; numpy's SIMD loops for them never fuse a multiply and an add), and
np.add.accumulate, which adds in index order by definition. np.sum's pairwise order is fixed
too but is not the C loop's, so sums that C mirrors use `dot`, `mat_vec`, `vec_mat`.
"""

from __future__ import annotations

import math

import numpy as np


def dot(a, b) -> float:
    """sum_j a_j b_j from 0.0 in index order (Python floats)."""
    s = 0.0
    for x, y in zip(a, b, strict=True):
        s += x * y
    return s


def mat_vec(A: np.ndarray, x) -> np.ndarray:
    """A x (A (..., n, m) array), each row summed from 0.0 in column order (the C loop over
    j). Adding 0.0 at the end turns the one result that np.add.accumulate can give and the C
    loop cannot, -0.0 (every term -0.0), into the C loop's +0.0."""
    p = A * x
    return _accumulate(p, axis=-1, out=p)[..., -1] + 0.0


def vec_mat(x, A: np.ndarray) -> np.ndarray:
    """x^T A = sum_k x_k A[k] (A (n, ...) array), summed from 0.0 in row order (the C loop
    over k)."""
    p = A * np.asarray(x, float).reshape((-1,) + (1,) * (A.ndim - 1))
    return _accumulate(p, axis=0, out=p)[-1] + 0.0


_accumulate = np.add.accumulate


def libm(f, *xs) -> np.ndarray:
    """f (a math function: libm, as the C flavour) elementwise over arrays (broadcast)."""
    if len(xs) == 1:
        x = np.asarray(xs[0], float)
        return np.fromiter(map(f, x.ravel().tolist()), float, x.size).reshape(x.shape)
    xs = [np.asarray(x, float) for x in xs]
    shape = np.broadcast_shapes(*(x.shape for x in xs))
    flat = (np.broadcast_to(x, shape).ravel().tolist() for x in xs)
    return np.fromiter(map(f, *flat), float, math.prod(shape)).reshape(shape)
