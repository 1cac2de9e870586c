"""The paper strategy against the plant options of the realism issue, one factor at a time
and combined: `cosim sweep` runs, then docs/robustness.md.

    .venv/bin/python -m validation.robustness [--seeds 100] [--only NAME ...]
        [--report-only] [--workers 2] [--fmu-dir fmus/native] [-o sweeps/realism]
        [--report docs/robustness.md]

Every factor is one sweep of the shipped paper scenario (full 0.8 s hover) with the native
FMUs: one parameter varied over the factor's points, the factor's other settings fixed with
--set, seeds 0..N-1 (the same noise at every point). Success, as the issue defines it: landed,
touchdown below 10 mm/s, hover within +-5 um of z_ce (`ripple`, the largest |z - z_ce| while
hovering). The physical axis of each factor (K of copper, K of magnet, ...) is converted to
the FMU parameter here, once.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from maglev.params import PAPER
from validation.sweep_findings import wilson

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "paper_takeoff_hover_landing.json"
METRICS = "validation.sweep_metrics:realism"
SEED_PARAMS = ("plant.seed", "estimator.seed")
SOFT = 0.01           # touchdown speed limit [m/s]
HOVER_BAND = 5e-6     # hover within +-5 um of z_ce
SUCCESS = ("landed", f"touchdown_speed<{SOFT:g}", f"ripple<{HOVER_BAND:g}")
ALPHA_CU = 3.93e-3    # copper resistance temperature coefficient [1/K]
BETA_NDFEB = -1.2e-3  # NdFeB remanence temperature coefficient [1/K]


@dataclass(frozen=True)
class Factor:
    name: str                     # folder under the output directory
    title: str
    axis: str                     # the physical quantity on the x axis, with its unit
    param: str | None             # the varied FMU parameter (None: one point)
    points: tuple                 # (x, parameter value) pairs
    sets: dict = field(default_factory=dict)
    realistic: float | None = None   # the x a real machine sees (for the headline)

    def x_of(self, value) -> float:
        """The physical x of a parameter value as results.csv writes it."""
        for x, pv in self.points:
            if isinstance(pv, str) or isinstance(pv, bool):
                if str(value).lower() == str(pv).lower():
                    return x
            elif math.isclose(float(pv), _num(value), rel_tol=1e-12):
                return x
        raise KeyError(f"{self.param} = {value!r} is not a point of factor {self.name}")


def _rhat(dT: float) -> float:
    return PAPER.R * (1 + ALPHA_CU * dT)


def _kf(dT: float) -> float:
    return PAPER.K_f0 * (1 + BETA_NDFEB * dT)


R_HAT_K = (-1.0, -0.1, -0.03, -0.01, -0.003, 0.0, 0.003, 0.01, 0.03, 0.1, 1.0)
K_F_K = (-2.0, -1.0, -0.5, -0.25, -0.1, 0.0, 0.1, 0.25, 0.5, 1.0, 2.0)

FACTORS = (
    Factor("r_hat", "Resistance the estimator assumes (R̂ = R (1 + α ΔT), α = 3.93e-3 /K)",
           "R̂ error [K of copper]", "estimator.R_hat",
           tuple((dT, _rhat(dT)) for dT in R_HAT_K), realistic=5.0),
    Factor("k_f", "Force constant of the plant off the controller's (K_f = K_f0 (1 + β ΔT), "
           "β = -1.2e-3 /K)", "magnet temperature error [K]", "plant.K_f0",
           tuple((dT, _kf(dT)) for dT in K_F_K), realistic=8.3),
)
BY_NAME = {f.name: f for f in FACTORS}


def _value_arg(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v) if isinstance(v, float) else str(v)


def sweep_argv(f: Factor, seeds: int, outdir: Path, fmu_dir: Path, workers: int) -> list[str]:
    argv = ["sweep", str(SCENARIO), "--fmu-dir", str(fmu_dir), "--seeds", str(seeds),
            "--metrics", METRICS, "-o", str(outdir), "--workers", str(workers), "-q"]
    for p in SEED_PARAMS:
        argv += ["--seed-param", p]
    for c in SUCCESS:
        argv += ["--success", c]
    if f.param is not None:
        argv += ["--vary", f"{f.param}=" + ",".join(_value_arg(v) for _, v in f.points)]
    for k, v in f.sets.items():
        argv += ["--set", f"{k}={_value_arg(v)}"]
    return argv


def run_factor(f: Factor, seeds: int, outdir: Path, fmu_dir: Path, workers: int,
               report_only: bool = False) -> int:
    from cosim.cli import main

    argv = sweep_argv(f, seeds, outdir / f.name, fmu_dir, workers)
    if report_only:
        argv.append("--report-only")
    print(f"robustness: {f.name}: cosim {' '.join(argv)}", flush=True)
    return main(argv)


# --- the report ----------------------------------------------------------------------------
def _num(s) -> float:
    if s in ("", None, "nan"):
        return math.nan
    if s in ("true", "True"):
        return 1.0
    if s in ("false", "False"):
        return 0.0
    return float(s)


@dataclass
class Point:
    x: float
    n: int
    failed: int
    successes: int
    landed: int
    touchdown: np.ndarray         # [m/s], landed cases
    hover_mean: np.ndarray        # [m]
    ripple: np.ndarray            # [m]
    hover_zero_power: float       # fraction of the hover switches made by zero power
    landing_zero_power: float
    first_error: str = ""

    @property
    def rate(self) -> float:
        return self.successes / self.n if self.n else math.nan


def _stats(a: np.ndarray, scale: float) -> str:
    a = a[np.isfinite(a)]
    if not len(a):
        return "-"
    return (f"{np.median(a) * scale:.2f} / {np.percentile(a, 95) * scale:.2f} / "
            f"{np.max(a) * scale:.2f}")


def points_of(f: Factor, outdir: Path) -> list[Point]:
    path = outdir / f.name / "results.csv"
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    groups: dict[float, list[dict]] = {}
    for r in rows:
        if f.param is None:
            x = 0.0
        else:
            x = f.x_of(r[f.param])
        groups.setdefault(x, []).append(r)
    out = []
    for x in sorted(groups):
        rs = groups[x]
        ok = [r for r in rs if r["status"] == "ok"]

        def col(name, rows=ok):
            return np.array([_num(r.get(name)) for r in rows], float)

        def frac(name):
            a = col(name)
            a = a[np.isfinite(a)]
            return float(a.mean()) if len(a) else math.nan

        errors = [r["error"] for r in rs if r["status"] != "ok" and r.get("error")]
        out.append(Point(x, len(rs), len(rs) - len(ok),
                         sum(r["success"] == "true" for r in rs),
                         int(np.nansum(col("landed"))), col("touchdown_speed"),
                         col("hover_mean"), col("ripple"), frac("hover_by_zero_power"),
                         frac("landing_by_zero_power"), errors[0] if errors else ""))
    return out


def tolerated(points: list[Point], side: int, rate: float = 0.95) -> float:
    """The largest |x| on one side of 0 (side +1 or -1) up to which every point succeeds at
    least `rate` of the time (0 if the point next to 0 already fails)."""
    best = 0.0
    for p in sorted((p for p in points if p.x * side >= 0), key=lambda p: abs(p.x)):
        if p.rate < rate:
            break
        best = abs(p.x)
    return best


def table(f: Factor, pts: list[Point]) -> str:
    head = (f"| {f.axis} | cases | failed | success (95 % CI) | landed | touchdown median / p95 / "
            "max [mm/s] | hover mean - z_ce median / p95 / max [µm] | hover |z - z_ce| max: "
            "median / p95 / max [µm] | hover / landing switch by zero power |")
    lines = [head, "|" + "---|" * 9]
    for p in pts:
        lo, hi = wilson(p.successes, p.n)
        lines.append(
            f"| {p.x:g} | {p.n} | {p.failed} | {p.successes}/{p.n} = {p.rate:.0%} "
            f"({lo:.0%}-{hi:.0%}) | {p.landed} | {_stats(p.touchdown, 1e3)} | "
            f"{_stats(p.hover_mean, 1e6)} | {_stats(p.ripple, 1e6)} | "
            f"{p.hover_zero_power:.0%} / {p.landing_zero_power:.0%} |")
    errs = sorted({(p.x, p.first_error) for p in pts if p.first_error})
    for x, e in errs:
        lines.append(f"\n- {f.axis} = {x:g}: failed cases, first message: `{e[:300]}`")
    return "\n".join(lines)


def figure(f: Factor, pts: list[Point], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xs = np.array([p.x for p in pts])
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(13, 3.6))
    a1.plot(xs, [100 * p.rate for p in pts], "o-")
    a1.axhline(95, color="grey", ls=":")
    a1.set_ylabel("success [%]")
    for q, style in ((50, "o-"), (95, "s--")):
        a2.plot(xs, [np.nanpercentile(p.touchdown, q) * 1e3 if np.isfinite(p.touchdown).any()
                     else np.nan for p in pts], style, label=f"p{q}")
    a2.axhline(SOFT * 1e3, color="grey", ls=":")
    a2.set_ylabel("touchdown speed [mm/s]")
    a2.legend()
    for q, style in ((50, "o-"), (95, "s--")):
        a3.plot(xs, [np.nanpercentile(p.ripple, q) * 1e6 if np.isfinite(p.ripple).any()
                     else np.nan for p in pts], style, label=f"p{q}")
    a3.axhline(HOVER_BAND * 1e6, color="grey", ls=":")
    a3.set_ylabel("hover max |z - z_ce| [µm]")
    a3.legend()
    scale = "symlog" if len(xs) > 2 and np.ptp(np.abs(xs[xs != 0])) > 30 * np.min(
        np.abs(xs[xs != 0])) else "linear"
    for a in (a1, a2, a3):
        a.set_xlabel(f.axis)
        if scale == "symlog":
            a.set_xscale("symlog", linthresh=float(np.min(np.abs(xs[xs != 0]))))
        a.grid(alpha=0.3)
    fig.suptitle(f.title, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def report(factors, outdir: Path, report_path: Path, seeds: int) -> str:
    img = report_path.parent / "img"
    parts, heads = [], []
    for f in factors:
        if not (outdir / f.name / "results.csv").exists():
            continue
        pts = points_of(f, outdir)
        fig_path = img / f"robustness_{f.name}.png"
        figure(f, pts, fig_path)
        parts.append(f"### {f.title}\n\n![{f.name}](img/{fig_path.name})\n\n{table(f, pts)}\n")
        if f.param is not None and any(p.x < 0 for p in pts) and any(p.x > 0 for p in pts):
            heads.append((f, tolerated(pts, -1), tolerated(pts, +1)))
    lines = [f"Seeds per point: {seeds}; success = {' and '.join(SUCCESS)}.", ""]
    for f, lo, hi in heads:
        lines.append(f"- {f.axis}: ≥ 95 % success from -{lo:g} to +{hi:g} "
                     f"(a real machine sees about ±{f.realistic:g})")
    return "\n".join(lines) + "\n\n" + "\n".join(parts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation.robustness", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=100, help="seeds per point (default 100)")
    ap.add_argument("--only", nargs="+", choices=sorted(BY_NAME), help="these factors only")
    ap.add_argument("--report-only", action="store_true", help="run nothing, write the report")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--fmu-dir", type=Path, default=ROOT / "fmus" / "study",
                    help="the FMUs the sweeps load (default fmus/study: a copy of fmus/native "
                         "made for the study, so that rebuilding fmus/native cannot change a "
                         "sweep halfway)")
    ap.add_argument("-o", "--outdir", type=Path, default=ROOT / "sweeps" / "realism")
    ap.add_argument("--report", type=Path, default=ROOT / "docs" / "robustness.md",
                    help="the Markdown report: its measured part between the markers is "
                         "rewritten")
    a = ap.parse_args(argv)
    factors = [BY_NAME[n] for n in a.only] if a.only else list(FACTORS)
    for f in factors:
        rc = run_factor(f, a.seeds, a.outdir, a.fmu_dir, a.workers, a.report_only)
        if rc:
            print(f"robustness: factor {f.name}: cosim sweep exited with {rc}", file=sys.stderr)
            return rc
    text = report(FACTORS, a.outdir, a.report, a.seeds)
    write_between_markers(a.report, text)
    print(text.split("\n\n")[0])
    return 0


BEGIN, END = "<!-- robustness:begin -->", "<!-- robustness:end -->"


def write_between_markers(path: Path, text: str) -> None:
    if path.exists():
        doc = path.read_text()
        if BEGIN in doc and END in doc:
            head, rest = doc.split(BEGIN, 1)
            tail = rest.split(END, 1)[1]
            path.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")
            return
    path.write_text(f"# Robustness of the paper strategy\n\n{BEGIN}\n{text}\n{END}\n")


if __name__ == "__main__":
    sys.exit(main())
