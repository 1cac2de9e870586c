"""Fit the harmonic table of the stator's 2D Halbach array to a magpylib model of it.

The array (the paper's topology, docs/physics.md "Stator field": origin at the top-surface
centre of an N magnet, first harmonic Bz = B0 e^{-kz} (cos kx + cos ky), k = pi/tau): in the
magnets' own axes (u, v), at 45 degrees to the coil axes (x, y), N and S magnets alternate in a
checkerboard of pitch p = sqrt(2) tau = 25.0 mm, Halbach magnets (magnetised horizontally,
from the S towards the N neighbour) sit between them and the squares between four Halbach
magnets are empty:
    N/S magnets        15.0 x 15.0 mm (a = 0.6 p), magnetised +-z
    Halbach magnets    10.0 x 15.0 mm (p - a by a), magnetised along u or v
    empty squares      10.0 x 10.0 mm
    height             10 mm (the paper's magnet thickness), top surface at z = 0
    remanence          Br = 1.10 T (NdFe30: N30 grade, 1.08-1.12 T)
a/p = 0.6: round magnet sizes, a fundamental within 3 % of its largest value over a/p
(at a/p ~ 0.7) with about half the oblique (2, 1) harmonic of a/p = 0.7.

Above the surface of a periodic array the field is exactly a sum of decaying modes.
The array is periodic with 2 tau along x and y, changes sign under a shift by (tau, tau)
(so m + n is odd) and is symmetric under x -> -x, y -> -y and x <-> y, so
    Bz = sum a_mn cos(m k x) cos(n k y) e^{-k_mn z},  k_mn = k sqrt(m^2 + n^2),
    Bx = sum a_mn (m k / k_mn) sin(m k x) cos(n k y) e^{-k_mn z},
    By = sum a_mn (n k / k_mn) cos(m k x) sin(n k y) e^{-k_mn z},  a_mn = a_nm,
with every (m, n), m + n odd, m^2 + n^2 <= ORDER^2. The a_mn are the linear
least-squares fit of that sum (decay rates fixed) to magpylib's B of a finite array of
(4 CELLS + 1)^2 positions over one period in x and y and 0.5-3 mm in z; the finite array's
edges change B in the fitted region by ~1e-5 T (CELLS = 6 vs 9).

Writes src/maglev/halbach_modes.py and models/native/src/halbach_modes.h (the same numbers,
17 significant digits, so both flavours read the same doubles). Run:
    .venv/bin/python tools/fit_halbach.py [--order 28]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import magpylib as magpy
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
TAU = 17.68e-3
K = math.pi / TAU
PITCH = math.sqrt(2) * TAU          # N-to-S distance in the magnets' axes
A_FRAC = 0.6                        # N/S magnet side / PITCH
HEIGHT = 10e-3
BR = 1.10
CELLS = 6
Z_FIT = np.array([0.5, 0.6, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0]) * 1e-3
GRID = 96                           # points per period along x and along y
ORDER = 32


def magnet_array(cells: int = CELLS) -> magpy.Collection:
    """The array in the magnets' axes (u, v, z), centred on an N magnet."""
    a, w, h = A_FRAC * PITCH, PITCH - A_FRAC * PITCH, HEIGHT
    mags = []
    sign = lambda i, j: 1 if (i // 2 + j // 2) % 2 == 0 else -1  # noqa: E731 (N +1, S -1)
    for i in range(-2 * cells, 2 * cells + 1):
        for j in range(-2 * cells, 2 * cells + 1):
            pos = (i * PITCH / 2, j * PITCH / 2, -h / 2)
            if i % 2 == 0 and j % 2 == 0:
                mags.append(magpy.magnet.Cuboid(polarization=(0, 0, sign(i, j) * BR),
                                                dimension=(a, a, h), position=pos))
            elif j % 2 == 0:        # between i - 1 and i + 1 along u: points to the N one
                mags.append(magpy.magnet.Cuboid(polarization=(-sign(i - 1, j) * BR, 0, 0),
                                                dimension=(w, a, h), position=pos))
            elif i % 2 == 0:
                mags.append(magpy.magnet.Cuboid(polarization=(0, -sign(i, j - 1) * BR, 0),
                                                dimension=(a, w, h), position=pos))
    return magpy.Collection(*mags)


def field_xy(array: magpy.Collection, pts: np.ndarray) -> np.ndarray:
    """magpylib's B [T] at points (..., 3) given in the coil axes (x, y, z) [m]."""
    c = 1 / math.sqrt(2)
    x, y, z = pts[..., 0], pts[..., 1], pts[..., 2]
    obs = np.stack([c * (x + y), c * (y - x), z], -1)
    Bm = array.getB(obs.reshape(-1, 3)).reshape(obs.shape)
    return np.stack([c * (Bm[..., 0] - Bm[..., 1]), c * (Bm[..., 0] + Bm[..., 1]),
                     Bm[..., 2]], -1)


def mode_list(order: int) -> list[tuple[int, int]]:
    """Unordered (m, n), m <= n, m + n odd, m^2 + n^2 <= order^2, by decay rate."""
    out = [(m, n) for m in range(order + 1) for n in range(m, order + 1)
           if (m + n) % 2 == 1 and m * m + n * n <= order * order]
    return sorted(out, key=lambda mn: (mn[0] ** 2 + mn[1] ** 2, mn))


def design(pts: np.ndarray, modes) -> np.ndarray:
    x, y, z = pts.T
    cols = []
    for m, n in modes:
        col = np.zeros((len(x), 3))
        for a, b in {(m, n), (n, m)}:
            kap = K * math.hypot(a, b)
            e = np.exp(-kap * z)
            col[:, 0] += e * (a * K / kap) * np.sin(a * K * x) * np.cos(b * K * y)
            col[:, 1] += e * (b * K / kap) * np.cos(a * K * x) * np.sin(b * K * y)
            col[:, 2] += e * np.cos(a * K * x) * np.cos(b * K * y)
        cols.append(col.ravel())
    return np.array(cols).T


def fit(order: int = ORDER, log=print):
    arr = magnet_array()
    xs = (np.arange(GRID) + 0.5) / GRID * 2 * TAU - TAU
    pts = np.stack(np.meshgrid(xs, xs, Z_FIT, indexing="ij"), -1).reshape(-1, 3)
    log(f"magpylib: {len(arr.children)} magnets, {len(pts)} points ...")
    B = field_xy(arr, pts)
    modes = mode_list(order)
    A = design(pts, modes)
    coef, *_ = np.linalg.lstsq(A, B.ravel(), rcond=None)
    # the error on points the fit did not see (a shifted grid) and its worst place
    test = pts + np.array([TAU / GRID, 0.37 * TAU / GRID, 0.0])
    Bt = field_xy(arr, test)
    err = np.linalg.norm((design(test, modes) @ coef).reshape(-1, 3) - Bt, axis=1)
    rows = []
    for z in Z_FIT:
        s = test[:, 2] == z
        peak = np.linalg.norm(Bt[s], axis=1).max()
        j = np.flatnonzero(s)[err[s].argmax()]
        rows.append((z, err[s].max() / peak, test[j], peak))
        log(f"  z = {z * 1e3:.2f} mm: worst |dB| = {100 * err[s].max() / peak:.3f} % of the "
            f"peak |B| {peak:.4f} T at (x, y) = ({test[j, 0] * 1e3:.2f}, {test[j, 1] * 1e3:.2f})"
            " mm")
    return modes, coef, rows


def write(modes, coef, rows, order):
    a10 = coef[0]
    assert modes[0] == (0, 1)
    worst = max(rows, key=lambda r: r[1])
    lines = [f"    ({m}, {n}, {float(c / a10)!r})," for (m, n), c in zip(modes, coef, strict=True)]
    doc = (f'"""The stator\'s 2D Halbach array as decaying modes, fitted by tools/fit_halbach.py '
           f"to magpylib\n(generated: do not edit; see that script for the magnets).\n\n"
           f"MODES: (m, n, a_mn / a_01), m <= n, m + n odd, m^2 + n^2 <= {order}^2, each "
           f"standing for\nBz = a_mn [cos(mkx) cos(nky) + cos(nkx) cos(mky)] e^{{-k_mn z}} "
           f"(one term if m = n) with\nits Bx, By (tools/fit_halbach.py); the fundamental (0, 1)"
           f" is 1. A01_T: magpylib's\nfundamental amplitude at z = 0 [T] (Br = {BR} T). Worst "
           f"|B| error against magpylib over\n0.5-3 mm: {100 * worst[1]:.2f} % of the peak |B| "
           f"at z = {worst[0] * 1e3:.2f} mm.\n" + '"""\n')
    py = (doc + f"\nORDER = {order}\nA01_T = {float(a10)!r}\nWORST_ERROR = "
          f"{float(worst[1])!r}\nMODES = (\n" + "\n".join(lines) + "\n)\n")
    (ROOT / "src" / "maglev" / "halbach_modes.py").write_text(py)
    cl = [f"    {{{m}, {n}, {float(c / a10)!r}}}," for (m, n), c in zip(modes, coef,
                                                                       strict=True)]
    h = ("/* The stator's 2D Halbach array as decaying modes (generated by tools/fit_halbach.py;"
         "\n * the same table as src/maglev/halbach_modes.py: (m, n, a_mn / a_01)). */\n"
         "#ifndef HALBACH_MODES_H\n#define HALBACH_MODES_H\n\n"
         f"#define HALBACH_ORDER {order}\n#define HALBACH_N_MODES {len(modes)}\n\n"
         "typedef struct { int m, n; double a; } HalbachMode;\n\n"
         "static const HalbachMode HALBACH_MODES[HALBACH_N_MODES] = {\n" + "\n".join(cl)
         + "\n};\n\n#endif\n")
    (ROOT / "models" / "native" / "src" / "halbach_modes.h").write_text(h)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--order", type=int, default=ORDER)
    args = ap.parse_args()
    modes, coef, rows = fit(args.order)
    print(f"{len(modes)} modes; a01 = {coef[0]:.5f} T; (1, 2)/(0, 1) = {coef[1] / coef[0]:.4f}")
    write(modes, coef, rows, args.order)


if __name__ == "__main__":
    main()
