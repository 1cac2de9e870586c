"""Cost of one evaluation of Gamma(q) (6 x 12) plus the back-EMF of all 12 coils.

Three paths, alternated in one run (A B C A B C ...), median of the repeats:
  general  - wrench_basis at a new attitude every call (tilted mover, all DOFs free)
  cached   - WrenchModel with the attitude held (the plant's output path)
  step     - one plant RK4 step on floats (4 force evaluations), attitude held
Usage: python benchmarks/bench_wrench.py [--repeats N] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time

import numpy as np

from maglev.dynamics import Body, Mover
from maglev.params import PAPER
from maglev.wrench import WrenchModel, rotation, wrench_basis


def _time(fn, n):
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--json", help="write the figures to this JSON file")
    a = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    poses = rng.uniform([-0.1, -0.1, 0, -0.01, -0.01, -0.01], [0.1, 0.1, 3e-3, .01, .01, .01],
                        (64, 6))
    twist = rng.normal(0, 0.01, 6)
    i = rng.normal(0, 3, 12)
    w = WrenchModel(PAPER).w
    state = {"n": 0}

    def general():
        q = poses[state["n"] % 64]
        state["n"] += 1
        G = wrench_basis(rotation(*q[3:6]), PAPER)
        gamma = (np.exp(w @ q[:3]) @ G.reshape(2, 72)).real.reshape(6, 12)
        return gamma @ i, gamma.T @ twist

    model = WrenchModel(PAPER)
    held = poses.copy()
    held[:, 3:] = 0.0

    def cached():
        q = held[state["n"] % 64]
        state["n"] += 1
        gamma = model.matrix(q)
        return gamma @ i, gamma.T @ twist

    mover = Mover(PAPER, Body.from_params(PAPER), [0, 0, 1e-3, 0, 0, 0])
    lift = np.full(12, -1.0)

    def step():
        mover.step(lift, 1e-5)

    res = {"general": [], "cached": [], "step": []}
    for _ in range(a.repeats):
        for name, fn in (("general", general), ("cached", cached), ("step", step)):
            res[name].append(_time(fn, a.calls))
    med = {k: statistics.median(v) for k, v in res.items()}
    print(f"machine: {platform.machine()} {platform.python_implementation()} "
          f"{platform.python_version()}, numpy {np.__version__}")
    print(f"{'path':<10}{'median us':>12}{'min':>10}{'max':>10}")
    for k, v in res.items():
        print(f"{k:<10}{med[k]:>12.2f}{min(v):>10.2f}{max(v):>10.2f}")
    print(f"ratio general/cached: {med['general'] / med['cached']:.1f}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"median_us": med, "all_us": res}, f, indent=1)


if __name__ == "__main__":
    main()
