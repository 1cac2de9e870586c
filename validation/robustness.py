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
    param: str | None             # the varied FMU parameter; None: points carry their sets
    points: tuple                 # (x, parameter value) or, with param None, (x, {sets})
    sets: dict = field(default_factory=dict)    # fixed for every point
    realistic: float | None = None   # the x a real machine sees (for the headline)
    scenario: Path = SCENARIO
    note: str = ""                # what the reader must know about this factor's runs

    def sweeps(self, outdir: Path) -> list[tuple[Path, float | None, dict]]:
        """(folder, x or None for a varied sweep, --set values) of each sweep this factor
        is made of: one sweep varying `param`, or one per point."""
        if self.param is not None:
            return [(outdir / self.name, None, dict(self.sets))]
        return [(outdir / self.name / f"p{k}", x, {**self.sets, **sets})
                for k, (x, sets) in enumerate(self.points)]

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
# the coil electrics the geometry gives (maglev.electrics: Neumann sums over nested filaments)
L_COIL, M_ADJACENT, M_OUTER = 1.4998e-3, -0.2814e-3, -0.0379e-3
CURRENT_LOOP = {"plant.amplifier": "current_loop", "plant.L_coil": L_COIL,
                "plant.M_adjacent": M_ADJACENT, "plant.M_outer": M_OUTER}
ADC_BITS = (12, 14, 16, 18, 20)
HALBACH_ORDER = 16      # equals order 32 within 0.3 % in touchdown speed (one seed, measured)
SHORT = ROOT / "scenarios" / "paper_short_sweep.json"

FACTORS = (
    Factor("r_hat", "Resistance the estimator assumes (R̂ = R (1 + α ΔT), α = 3.93e-3 /K)",
           "R̂ error [K of copper]", "estimator.R_hat",
           tuple((dT, _rhat(dT)) for dT in R_HAT_K), realistic=5.0),
    Factor("k_f", "Force constant of the plant off the controller's (K_f = K_f0 (1 + β ΔT), "
           "β = -1.2e-3 /K)", "magnet temperature error [K]", "plant.K_f0",
           tuple((dT, _kf(dT)) for dT in K_F_K), realistic=8.3),
    Factor("current_loop", "Coil inductance behind a PI current loop (L = 1.50 mH with the "
           "unit's mutual inductances, 100 kHz loop, 48 V supply)", "current-loop bandwidth "
           "[kHz]", None, tuple((f / 1e3, {"plant.loop_bandwidth": f})
                                for f in (500.0, 1000.0, 2000.0, 5000.0)),
           sets=CURRENT_LOOP, note="ideal sensing in the loop: the seeds only change the "
           "estimator's 0.1 % power error; the paper's 0.5 % amplifier error is not used"),
    Factor("thermal", "Coil self-heating during the flight (lumped thermal model, R̂ = R at "
           "20 °C, coils start at 20 °C)", "thermal model on", "plant.thermal",
           ((0.0, False), (1.0, True))),
    Factor("adc", "ADC resolution of the estimator's u and i (full scale 25 V, 5 A, 1 LSB rms "
           "input noise, one conversion per sample)", "ADC bits", None,
           tuple((float(b), {"estimator.adc_bits_u": b, "estimator.adc_bits_i": b})
                 for b in ADC_BITS),
           sets={"estimator.error_model": "adc", "estimator.adc_noise_u": 1.0,
                 "estimator.adc_noise_i": 1.0},
           note="the adc error model replaces the paper's 0.1 % power error"),
    Factor("halbach", "Field harmonics of a real 2D Halbach array (modes fitted to magpylib, "
           f"order {HALBACH_ORDER}; the fundamental as in the paper's model)",
           "field harmonics on", None,
           ((0.0, {"plant.field_model": "first_harmonic"}),
            (1.0, {"plant.field_model": "halbach", "plant.halbach_order": HALBACH_ORDER}))),
    Factor("turns", "Nested rectangular turns with end turns instead of four bars per coil",
           "nested turns on", "plant.coil_model", ((0.0, "bars"), (1.0, "turns"))),
    Factor("com", "Centre of mass above the coil plane with roll and pitch free, one "
           "amplifier error per coil (30 ms hover: the short scenario)",
           "centre of mass above the coil plane [mm]", None,
           tuple((c * 1e3, {"plant.com_z": c}) for c in (0.0, 0.01)),
           sets={"plant.free_roll": True, "plant.free_pitch": True,
                 "plant.amp_err_per_coil": True, "plant.foot_x": 0.1, "plant.foot_y": 0.1},
           scenario=SHORT, note="rotations free cost ~20 s per paper-length case in C (the "
           "basis is recomputed at every attitude), so these points use the short scenario "
           "(landing command 30 ms after the hover switch, stop at 0.2 s)"),
    Factor("combined", "All at once: current loop (L, M, 2 kHz, 0.5 % gain, 1 mA offset, "
           "1 mA noise), self-heating, magnet 1 K warm, 16-bit ADC with 1 LSB noise, nested "
           "turns", "combined", None, ((1.0, {}),),
           sets={**CURRENT_LOOP, "plant.loop_bandwidth": 2000.0, "plant.gain_err": 0.005,
                 "plant.offset_err": 1e-3, "plant.noise_rms": 1e-3, "plant.thermal": True,
                 "plant.T_magnet0": 294.15, "plant.coil_model": "turns",
                 "estimator.error_model": "adc", "estimator.adc_noise_u": 1.0,
                 "estimator.adc_noise_i": 1.0},
           note="the field stays first-harmonic (the Halbach field costs 14 s per case)"),
)
BY_NAME = {f.name: f for f in FACTORS}


def _value_arg(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v) if isinstance(v, float) else str(v)


def sweep_argv(f: Factor, seeds: int, outdir: Path, sets: dict, fmu_dir: Path,
               workers: int) -> list[str]:
    argv = ["sweep", str(f.scenario), "--fmu-dir", str(fmu_dir), "--seeds", str(seeds),
            "--metrics", METRICS, "-o", str(outdir), "--workers", str(workers), "-q"]
    for p in SEED_PARAMS:
        argv += ["--seed-param", p]
    for c in SUCCESS:
        argv += ["--success", c]
    if f.param is not None:
        argv += ["--vary", f"{f.param}=" + ",".join(_value_arg(v) for _, v in f.points)]
    for k, v in sets.items():
        argv += ["--set", f"{k}={_value_arg(v)}"]
    return argv


def run_factor(f: Factor, seeds: int, outdir: Path, fmu_dir: Path, workers: int,
               report_only: bool = False, retry_failed: bool = False) -> int:
    from cosim.cli import main

    for folder, _, sets in f.sweeps(outdir):
        argv = sweep_argv(f, seeds, folder, sets, fmu_dir, workers)
        if report_only:
            argv.append("--report-only")
        if retry_failed:
            argv.append("--retry-failed")
        print(f"robustness: {f.name}: cosim {' '.join(argv)}", flush=True)
        rc = main(argv)
        if rc:
            return rc
    return 0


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
    groups: dict[float, list[dict]] = {}
    for folder, x, _ in f.sweeps(outdir):
        with open(folder / "results.csv", newline="") as fh:
            for r in csv.DictReader(fh):
                groups.setdefault(f.x_of(r[f.param]) if x is None else x, []).append(r)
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
            "max [mm/s] | hover mean - z_ce median / p95 / max [µm] | hover max abs(z - z_ce): "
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
    for ax, metric, scale_to, limit, label in (
            (a2, "touchdown", 1e3, SOFT, "touchdown speed [mm/s]"),
            (a3, "ripple", 1e6, HOVER_BAND, "hover max |z - z_ce| [µm]")):
        for q, style in ((50, "o-"), (95, "s--")):
            vals = [getattr(p, metric) for p in pts]
            ax.plot(xs, [np.nanpercentile(v, q) * scale_to if np.isfinite(v).any() else np.nan
                         for v in vals], style, label=f"p{q}")
        ax.axhline(limit * scale_to, color="grey", ls=":")
        ax.set_ylabel(label)
        ax.legend()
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


def headline(done: list[tuple[Factor, list[Point]]], seeds: int) -> str:
    """One line per factor: the tolerated range of the two-sided ones, every point's success
    count for the others."""
    lines = [f"Seeds per point: {seeds}; success = {' and '.join(SUCCESS)}."]
    for f, pts in done:
        counts = ", ".join(f"{p.x:g}: {p.successes}/{p.n}" for p in pts)
        if any(p.x < 0 for p in pts) and any(p.x > 0 for p in pts):
            lo, hi = tolerated(pts, -1), tolerated(pts, +1)
            lines.append(f"- {f.axis}: ≥ 95 % success from -{lo:g} to +{hi:g} (a real "
                         f"machine sees about ±{f.realistic:g}); per point {counts}")
        else:
            lines.append(f"- {f.axis}: {counts}")
    return "\n".join(lines)


def report(factors, outdir: Path, report_path: Path, seeds: int) -> tuple[str, str]:
    """(headline, the whole measured part of the report) from the stored sweeps; figures
    into the report's img/ folder."""
    img = report_path.parent / "img"
    parts, done = [], []
    for f in factors:
        if not all((d / "results.csv").exists() for d, _, _ in f.sweeps(outdir)):
            continue
        pts = points_of(f, outdir)
        done.append((f, pts))
        fig_path = img / f"robustness_{f.name}.png"
        figure(f, pts, fig_path)
        note = f"{f.note[0].upper()}{f.note[1:]}.\n\n" if f.note else ""
        parts.append(f"### {f.title}\n\n{note}![{f.name}](img/{fig_path.name})\n\n"
                     f"{table(f, pts)}\n")
    head = headline(done, seeds)
    return head, head + "\n\n" + "\n".join(parts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation.robustness", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=100, help="seeds per point (default 100)")
    ap.add_argument("--only", nargs="+", choices=sorted(BY_NAME), help="these factors only")
    ap.add_argument("--report-only", action="store_true", help="run nothing, write the report")
    ap.add_argument("--retry-failed", action="store_true",
                    help="run the failed cases of the stored sweeps again")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--fmu-dir", type=Path, default=ROOT / "fmus" / "study",
                    help="the FMUs the sweeps load (default fmus/study: a copy of fmus/native "
                         "made for the study, so that rebuilding fmus/native cannot change a "
                         "sweep halfway)")
    ap.add_argument("-o", "--outdir", type=Path, default=ROOT / "sweeps" / "realism")
    ap.add_argument("--report", type=Path, default=ROOT / "docs" / "robustness.md",
                    help="the Markdown report: its measured part between the markers is "
                         "rewritten")
    ap.add_argument("--readme", type=Path, default=None,
                    help="also write the headline between the robustness-headline markers "
                         "of this file (README.md)")
    a = ap.parse_args(argv)
    factors = [BY_NAME[n] for n in a.only] if a.only else list(FACTORS)
    for f in factors:
        rc = run_factor(f, a.seeds, a.outdir, a.fmu_dir, a.workers, a.report_only,
                        a.retry_failed)
        if rc:
            print(f"robustness: factor {f.name}: cosim sweep exited with {rc}", file=sys.stderr)
            return rc
    head, text = report(FACTORS, a.outdir, a.report, a.seeds)
    write_between_markers(a.report, text)
    if a.readme is not None:
        write_between_markers(a.readme, head, README_BEGIN, README_END)
    print(head)
    return 0


BEGIN, END = "<!-- robustness:begin -->", "<!-- robustness:end -->"
README_BEGIN, README_END = "<!-- robustness-headline:begin -->", "<!-- robustness-headline:end -->"


def write_between_markers(path: Path, text: str, begin: str = BEGIN, end: str = END) -> None:
    """Replace what stands between the two markers of `path` (a new report if it has none)."""
    if path.exists():
        doc = path.read_text()
        if begin in doc and end in doc:
            head, rest = doc.split(begin, 1)
            tail = rest.split(end, 1)[1]
            path.write_text(f"{head}{begin}\n{text}\n{end}{tail}")
            return
        if begin != BEGIN:
            raise SystemExit(f"robustness: {path} has no {begin} ... {end} markers")
    path.write_text(f"# Robustness of the paper strategy\n\n{begin}\n{text}\n{end}\n")


if __name__ == "__main__":
    sys.exit(main())
