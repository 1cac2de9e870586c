"""The paper strategy (and ObserverController) against the plant options of the realism
issue, one factor at a time, combined and at full fidelity: `cosim sweep` runs, then
docs/robustness.md.

    .venv/bin/python -m validation.robustness [--seeds 100] [--only NAME ...]
        [--controllers paper observer] [--report-only] [--workers 2]
        [--isolation worker] [--stop-time T] [--fmu-dir fmus/study] [-o sweeps/realism]
        [--report docs/robustness.md]

Every factor is one sweep per controller of the shipped paper scenario (full 0.8 s hover;
ObserverController: its own scenario with the same plant and hover, see OBSERVER) with the
native FMUs: one parameter varied over the factor's points, the factor's other settings fixed
with --set, seeds 0..N-1 (the same noise at every point). Success, as the issue defines it:
landed, touchdown below 10 mm/s, hover within +-5 um of z_ce (`ripple`, the largest
|z - z_ce| while hovering). The physical axis of each factor (K of copper, K of magnet, ...)
is converted to the FMU parameter here, once. Factors that a later one supersedes (order 16,
the short scenario) keep their stored sweeps for the comparison and run only with --only, as
do the checks (controlled comparisons that test a reading of the study, fewer seeds).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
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
class Controller:
    """A takeoff/landing controller the study runs: its scenario (None: the factor's own, the
    paper strategy's), the metrics and seed parameters of its sweeps."""
    name: str                     # "paper": sweeps in outdir/<factor>; else outdir/<name>/<factor>
    label: str
    metrics: str
    seed_params: tuple[str, ...]
    scenario: Path | None = None


PAPER_STRATEGY = Controller("paper", "paper strategy", METRICS, SEED_PARAMS)
# the observer's scenario: the paper's plant and errors, identification from t = 0, takeoff
# command at 0.2 s, the same 0.8 s hover after t_run (docs/observer.md). The study runs a
# frozen copy of scenarios/observer_takeoff_hover_landing.json (its bytes at 384cd17): a case
# id hashes the scenario, so an edit of the shipped one (new controller inputs) would rerun
# every stored case, and its new ports would not load into the study's frozen FMUs
OBSERVER_SCENARIO = ROOT / "sweeps" / "realism" / "observer" / "observer_takeoff_hover_landing.json"
OBSERVER = Controller("observer", "ObserverController", "validation.robustness:observer_realism",
                      ("plant.seed", "controller.seed"), OBSERVER_SCENARIO)
CONTROLLERS = {c.name: c for c in (PAPER_STRATEGY, OBSERVER)}


@dataclass(frozen=True)
class Factor:
    name: str                     # folder under the output directory
    title: str
    axis: str                     # the physical quantity on the x axis, with its unit
    param: str | None             # the varied FMU parameter; None: points carry their sets
    points: tuple                 # (x, parameter value) or, with param None, (x, {sets})
    sets: dict = field(default_factory=dict)    # fixed for every point and controller
    realistic: float | None = None   # the x a real machine sees (for the headline)
    scenario: Path = SCENARIO     # the paper strategy's scenario
    note: str = ""                # what the reader must know about this factor's runs
    controllers: tuple[str, ...] = ("paper",)
    per_controller: dict = field(default_factory=dict)   # controller -> its own fixed --sets
    superseded_by: str = ""       # the factor that redoes this one at full fidelity
    checks: str = ""              # a claim this controlled comparison tests: not a factor of
    #                               the study (run with --only, left out of the headline)

    def folder(self, outdir: Path, controller: str = "paper") -> Path:
        return outdir / self.name if controller == "paper" else outdir / controller / self.name

    def sweeps(self, outdir: Path, controller: str = "paper"
               ) -> list[tuple[Path, float | None, dict]]:
        """(folder, x or None for a varied sweep, --set values) of each sweep this factor
        is made of for one controller: one sweep varying `param`, or one per point."""
        base = self.folder(outdir, controller)
        fixed = {**self.sets, **self.per_controller.get(controller, {})}
        if self.param is not None:
            return [(base, None, fixed)]
        return [(base / f"p{k}", x, {**fixed, **sets})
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


def observer_realism(result) -> dict:
    """ObserverController's sweep metrics (validation.observer_metrics.observer) under the
    names the report reads: ripple = hover_dev (the worst |z - z_ce| from 1.5 t_run after the
    takeoff command to the landing command); no window rule, so no switch causes."""
    from validation.observer_metrics import observer

    out = observer(result)
    out["ripple"] = out["hover_dev"]
    out["hover_by_zero_power"] = out["landing_by_zero_power"] = math.nan
    return out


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
HALBACH_ORDER = 32      # the fitted modes within 1 % of magpylib's |B| over 0.5-3 mm
HALBACH_ORDER_OLD = 16  # the first study's (superseded: its sweeps are kept for the comparison)
SHORT = ROOT / "scenarios" / "paper_short_sweep.json"
# centre of mass 10 mm above the coil plane of a 200 x 200 mm plate, roll and pitch free (yaw
# stays held: the planar stage's position loop, docs/physics.md)
ROTATIONS_FREE = {"plant.free_roll": True, "plant.free_pitch": True,
                  "plant.foot_x": 0.1, "plant.foot_y": 0.1}
COM_Z = 0.01
HALBACH = {"plant.field_model": "halbach", "plant.halbach_order": HALBACH_ORDER}
SENSED_LOOP = {**CURRENT_LOOP, "plant.loop_bandwidth": 2000.0, "plant.gain_err": 0.005,
               "plant.offset_err": 1e-3, "plant.noise_rms": 1e-3}
WARM = {"plant.thermal": True, "plant.T_magnet0": 294.15}
ESTIMATOR_ADC = {"estimator.error_model": "adc", "estimator.adc_bits_u": 16,
                 "estimator.adc_bits_i": 16, "estimator.adc_noise_u": 1.0,
                 "estimator.adc_noise_i": 1.0}
OBSERVER_ADC = {"controller.adc_bits": 16, "controller.adc_noise": 1.0}
OBSERVER_ATTITUDE = {"controller.attitude": True}   # it observes and holds the rotations
# ... but its attitude loops do not hold the current-loop plant yet (docs/observer.md, "Limits"):
# there it runs without them, roll and pitch being stiff (validation/observer_stage.REALISTIC)
OBSERVER_NO_ATTITUDE = {"controller.attitude": False}
# its planar position inputs (FMUs from 61aabdc on; the frozen scenario predates them): read 0,
# the mover at x_hat, y_hat, as the shipped scenario holds them. The halbach32 and com_full
# sweeps ran on FMUs without these inputs
OBSERVER_POSITION = {"controller.x_sensor": 0.0, "controller.y_sensor": 0.0}
BOTH = ("paper", "observer")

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
    Factor("halbach32", "Field harmonics of a real 2D Halbach array (modes fitted to "
           f"magpylib, order {HALBACH_ORDER}; the fundamental as in the paper's model)",
           "field harmonics on", None,
           ((0.0, {"plant.field_model": "first_harmonic"}), (1.0, HALBACH)),
           controllers=BOTH),
    Factor("turns", "Nested rectangular turns with end turns instead of four bars per coil",
           "nested turns on", "plant.coil_model", ((0.0, "bars"), (1.0, "turns"))),
    Factor("com_full", "Centre of mass above the coil plane with roll and pitch free, one "
           "amplifier error per coil (the full 0.8 s hover)",
           "centre of mass above the coil plane [mm]", None,
           tuple((c * 1e3, {"plant.com_z": c}) for c in (0.0, COM_Z)),
           sets={**ROTATIONS_FREE, "plant.amp_err_per_coil": True}, controllers=BOTH,
           per_controller={"observer": OBSERVER_ATTITUDE},
           note="yaw stays held (the planar stage's position loop); ObserverController runs "
           "with its attitude loops on (attitude = true)"),
    # -- checks: is com_full softer than the attitude-held baseline because the per-coil
    # amplifier errors average the lift error over the six lift coils? (20 seeds)
    Factor("per_coil", "One amplifier error per coil against one for all coils, roll and "
           "pitch free, centre of mass in the coil plane (com_full at 0 mm)",
           "one amplifier error per coil", "plant.amp_err_per_coil", ((0.0, False), (1.0, True)),
           sets={**ROTATIONS_FREE, "plant.com_z": 0.0},
           checks="com_full lands softer than the attitude-held baseline through the per-coil "
           "errors"),
    Factor("per_coil_held", "One amplifier error per coil against one for all coils, "
           "attitude held (the paper's plant)", "one amplifier error per coil",
           "plant.amp_err_per_coil", ((0.0, False), (1.0, True)),
           checks="the same with the rotations held: the per-coil errors alone"),
    Factor("combined", "All at once: current loop (L, M, 2 kHz, 0.5 % gain, 1 mA offset, "
           "1 mA noise), self-heating, magnet 1 K warm, 16-bit ADC with 1 LSB noise, nested "
           "turns", "combined", None, ((1.0, {}),),
           sets={**SENSED_LOOP, **WARM, "plant.coil_model": "turns", **ESTIMATOR_ADC},
           note="the field stays first-harmonic (the Halbach field cost 14 s per case then)"),
    Factor("full_fidelity", "Full fidelity, every option at once: current loop (L, M within "
           "and between units, 2 kHz, 0.5 % gain, 1 mA offset, 1 mA noise), self-heating, "
           f"magnet 1 K warm, Halbach field order {HALBACH_ORDER}, nested turns, centre of "
           "mass 10 mm up with roll and pitch free, 16-bit ADC with 1 LSB noise",
           "full fidelity", None, ((1.0, {}),),
           sets={**SENSED_LOOP, "plant.M_units": True, **WARM, **HALBACH,
                 "plant.coil_model": "turns", **ROTATIONS_FREE, "plant.com_z": COM_Z},
           controllers=BOTH,
           per_controller={"paper": ESTIMATOR_ADC, "observer": {
               **OBSERVER_ADC, **OBSERVER_NO_ATTITUDE, **OBSERVER_POSITION}},
           note="the current loop replaces the amplifier's 0.5 % error (its sensing gains, "
           "offsets and noise per coil instead); the paper strategy's estimator reads u and i "
           "through the ADC (no L̂ term), ObserverController every u and i (its meas_err "
           "0.1 % as well), without its attitude loops (they do not hold the current-loop plant "
           "yet)"),
    # -- superseded: the first study's cheaper versions, kept for the comparison
    Factor("halbach", "Field harmonics of a real 2D Halbach array (order "
           f"{HALBACH_ORDER_OLD})", "field harmonics on", None,
           ((0.0, {"plant.field_model": "first_harmonic"}),
            (1.0, {"plant.field_model": "halbach", "plant.halbach_order": HALBACH_ORDER_OLD})),
           note=f"order {HALBACH_ORDER_OLD} of the fitted modes (it cost 14 s per case, order "
           f"{HALBACH_ORDER} 40 s, then)", superseded_by="halbach32"),
    Factor("com", "Centre of mass above the coil plane with roll and pitch free, one "
           "amplifier error per coil (30 ms hover: the short scenario)",
           "centre of mass above the coil plane [mm]", None,
           tuple((c * 1e3, {"plant.com_z": c}) for c in (0.0, COM_Z)),
           sets={**ROTATIONS_FREE, "plant.amp_err_per_coil": True},
           scenario=SHORT, note="rotations free cost ~20 s per paper-length case in C then, so "
           "these points used the short scenario (landing command 30 ms after the hover "
           "switch, stop at 0.2 s)", superseded_by="com_full"),
)
BY_NAME = {f.name: f for f in FACTORS}
DEFAULT = tuple(f for f in FACTORS if not (f.superseded_by or f.checks))   # run without --only
# (earlier, full fidelity): the pairs the report compares
COMPARISONS = (("halbach", "halbach32"), ("com", "com_full"), ("combined", "full_fidelity"))


def _value_arg(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v) if isinstance(v, float) else str(v)


@dataclass(frozen=True)
class RunOptions:
    """How the sweeps run (not what they compute, except stop_time: dry runs only)."""
    isolation: str = "worker"     # cosim sweep --isolation
    stop_time: float | None = None
    timeout: float | None = None
    retry_failed: bool = False


def sweep_argv(f: Factor, seeds: int, outdir: Path, sets: dict, fmu_dir: Path,
               workers: int, controller: str = "paper", opts: RunOptions | None = None
               ) -> list[str]:
    c = CONTROLLERS[controller]
    opts = opts or RunOptions()
    argv = ["sweep", str(c.scenario or f.scenario), "--fmu-dir", str(fmu_dir),
            "--seeds", str(seeds), "--metrics", c.metrics, "-o", str(outdir),
            "--workers", str(workers), "--isolation", opts.isolation, "-q"]
    for p in c.seed_params:
        argv += ["--seed-param", p]
    for cond in SUCCESS:
        argv += ["--success", cond]
    if f.param is not None:
        argv += ["--vary", f"{f.param}=" + ",".join(_value_arg(v) for _, v in f.points)]
    for k, v in sets.items():
        argv += ["--set", f"{k}={_value_arg(v)}"]
    if opts.stop_time is not None:
        argv += ["--stop-time", repr(opts.stop_time)]
    if opts.timeout is not None:
        argv += ["--timeout", repr(opts.timeout)]
    if opts.retry_failed:
        argv.append("--retry-failed")
    return argv


def run_factor(f: Factor, seeds: int, outdir: Path, fmu_dir: Path, workers: int,
               retry_failed: bool = False, controller: str = "paper",
               opts: RunOptions | None = None, points: list[int] | None = None) -> int:
    """Every sweep of one factor for one controller (or those of the point indices
    `points`, for a factor of per-point sweeps); prints each sweep's wall time."""
    from cosim.cli import main

    opts = opts or RunOptions(retry_failed=retry_failed)
    sweeps = f.sweeps(outdir, controller)
    if points is not None and f.param is None:
        sweeps = [sweeps[k] for k in points if k < len(sweeps)]
    for folder, _, sets in sweeps:
        argv = sweep_argv(f, seeds, folder, sets, fmu_dir, workers, controller, opts)
        print(f"robustness: {f.name} [{controller}]: cosim {' '.join(argv)}", flush=True)
        t0 = time.perf_counter()
        rc = main(argv)
        print(f"robustness: {f.name} [{controller}] {folder.name}: {time.perf_counter() - t0:.1f} "
              "s wall", flush=True)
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
    wall_time: np.ndarray = field(default_factory=lambda: np.array([]))   # [s] per case

    @property
    def rate(self) -> float:
        return self.successes / self.n if self.n else math.nan


def _stats(a: np.ndarray, scale: float) -> str:
    a = a[np.isfinite(a)]
    if not len(a):
        return "-"
    return (f"{np.median(a) * scale:.2f} / {np.percentile(a, 95) * scale:.2f} / "
            f"{np.max(a) * scale:.2f}")


def _pct(v: float) -> str:
    return "-" if math.isnan(v) else f"{v:.0%}"


def stored(f: Factor, outdir: Path, controller: str = "paper") -> bool:
    """Whether any sweep of the factor has a table (a point not run is listed as such)."""
    return any((d / "results.csv").exists() for d, _, _ in f.sweeps(outdir, controller))


def points_of(f: Factor, outdir: Path, controller: str = "paper") -> list[Point]:
    groups: dict[float, list[dict]] = {}
    for folder, x, _ in f.sweeps(outdir, controller):
        if not (folder / "results.csv").exists():
            continue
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
                         frac("landing_by_zero_power"), errors[0] if errors else "",
                         col("wall_time_s", rs)))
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


def _cost(p: Point) -> str:
    w = p.wall_time[np.isfinite(p.wall_time)]
    return f"{np.median(w):.2f} / {w.sum():.0f}" if len(w) else "-"


def table(f: Factor, pts: list[Point]) -> str:
    """The factor's points; a point without a stored sweep as 'not run'."""
    head = (f"| {f.axis} | cases | failed | success (95 % CI) | landed | touchdown median / p95 / "
            "max [mm/s] | hover mean - z_ce median / p95 / max [µm] | hover max abs(z - z_ce): "
            "median / p95 / max [µm] | hover / landing switch by zero power | case wall time "
            "median / sum [s] |")
    lines = [head, "|" + "---|" * 10]
    for p in pts:
        lo, hi = wilson(p.successes, p.n)
        lines.append(
            f"| {p.x:g} | {p.n} | {p.failed} | {p.successes}/{p.n} = {p.rate:.0%} "
            f"({lo:.0%}-{hi:.0%}) | {p.landed} | {_stats(p.touchdown, 1e3)} | "
            f"{_stats(p.hover_mean, 1e6)} | {_stats(p.ripple, 1e6)} | "
            f"{_pct(p.hover_zero_power)} / {_pct(p.landing_zero_power)} | {_cost(p)} |")
    have = {p.x for p in pts}
    lines += [f"| {x:g} | not run |" + " |" * 8 for x, _ in f.points if x not in have]
    errs = sorted({(p.x, p.first_error) for p in pts if p.first_error})
    for x, e in errs:
        lines.append(f"\n- {f.axis} = {x:g}: failed cases, first message: `{e[:300]}`")
    return "\n".join(lines)


def figure(f: Factor, pts: list[Point], path: Path, title: str | None = None) -> None:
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
    nonzero = np.abs(xs[xs != 0])
    scale = "symlog" if len(xs) > 2 and np.ptp(nonzero) > 30 * np.min(nonzero) else "linear"
    for a in (a1, a2, a3):
        a.set_xlabel(f.axis)
        if scale == "symlog":
            a.set_xscale("symlog", linthresh=float(np.min(nonzero)))
        a.grid(alpha=0.3)
    fig.suptitle(title or f.title, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _line(f: Factor, pts: list[Point]) -> str:
    counts = ", ".join(f"{p.x:g}: {p.successes}/{p.n}" for p in pts)
    if any(p.x < 0 for p in pts) and any(p.x > 0 for p in pts):
        lo, hi = tolerated(pts, -1), tolerated(pts, +1)
        return (f"- {f.axis}: ≥ 95 % success from -{lo:g} to +{hi:g} (a real machine sees "
                f"about ±{f.realistic:g}); per point {counts}")
    return f"- {f.axis}: {counts}"


def headline(done: list[tuple[Factor, list[Point]]], seeds: int,
             observer: list[tuple[Factor, list[Point]]] = ()) -> str:
    """One line per factor: the tolerated range of the two-sided ones, every point's success
    count for the others; then ObserverController's lines."""
    short = any(p.n < seeds for _, pts in (*done, *observer) for p in pts)
    lines = [f"Seeds per point: {seeds}" + (" (a point whose count shows fewer stopped there)"
                                             if short else "")
             + f"; success = {' and '.join(SUCCESS)}."]
    lines += [_line(f, pts) for f, pts in done]
    if observer:
        lines.append(f"{OBSERVER.label} (the same plant options and seeds):")
        lines += [_line(f, pts) for f, pts in observer]
    return "\n".join(lines)


def _summary(p: Point) -> str:
    return (f"{p.successes}/{p.n}; touchdown p95 {_stats(p.touchdown, 1e3).split(' / ')[1]} "
            f"mm/s; hover max abs(z - z_ce) p95 {_stats(p.ripple, 1e6).split(' / ')[1]} µm"
            if p.n else "-")


def comparison(done: dict[tuple[str, str], list[Point]]) -> str:
    """Earlier (order 16, short scenario, first-harmonic combined) against full fidelity: the
    point with the option on (the factor's largest x) of each."""
    def on(name, controller):
        x = max(x for x, _ in BY_NAME[name].points)
        p = [p for p in done.get((name, controller), ()) if p.x == x]
        return _summary(p[0]) if p else "not run"

    rows = ["| earlier | its figures | full fidelity | its figures (paper strategy) | "
            "ObserverController there |", "|---|---|---|---|---|"]
    for old, new in COMPARISONS:
        if (old, "paper") in done:
            rows.append(f"| `{old}` | {on(old, 'paper')} | `{new}` | {on(new, 'paper')} | "
                        f"{on(new, 'observer')} |")
    return "\n".join(rows) if len(rows) > 2 else ""


def observer_summary(factors, outdir: Path) -> str:
    """ObserverController's figures of the study, one row per stored point (for
    docs/observer.md; the full tables are in the robustness report)."""
    rows = ["| factor | point | success | touchdown median / p95 / max [mm/s] | hover max "
            "abs(z - z_ce) median / p95 / max [µm] | case wall time median / sum [s] |",
            "|---|---|---|---|---|---|"]
    for f in factors:
        if "observer" not in f.controllers or not stored(f, outdir, "observer"):
            continue
        for p in points_of(f, outdir, "observer"):
            rows.append(f"| {f.title} | {f.axis} = {p.x:g} | {p.successes}/{p.n} | "
                        f"{_stats(p.touchdown, 1e3)} | {_stats(p.ripple, 1e6)} | {_cost(p)} |")
    return "\n".join(rows) if len(rows) > 2 else "Not run yet."


def report(factors, outdir: Path, report_path: Path, seeds: int) -> tuple[str, str]:
    """(headline, the whole measured part of the report) from the stored sweeps; figures
    into the report's img/ folder. Superseded factors go to a section of their own."""
    img = report_path.parent / "img"
    current, earlier, done = [], [], {}
    heads: dict[str, list] = {"paper": [], "observer": []}
    for f in factors:
        for c in f.controllers:
            if not stored(f, outdir, c):
                continue
            pts = points_of(f, outdir, c)
            done[(f.name, c)] = pts
            if not (f.superseded_by or f.checks):
                heads[c].append((f, pts))
            label = "" if c == "paper" else f"{CONTROLLERS[c].label}: "
            stem = f.name if c == "paper" else f"{c}_{f.name}"
            fig_path = img / f"robustness_{stem}.png"
            figure(f, pts, fig_path, label + f.title)
            note = f"{f.note[0].upper()}{f.note[1:]}.\n\n" if f.note else ""
            if f.checks:
                note = f"A check, not a factor of the study: {f.checks}.\n\n" + note
            (earlier if f.superseded_by else current).append(
                f"### {label}{f.title}\n\n{note}![{stem}](img/{fig_path.name})\n\n"
                f"{table(f, pts)}\n")
    head = headline(heads["paper"], seeds, heads["observer"])
    parts = [head, ""]
    comp = comparison(done)
    if comp:
        parts += ["### Earlier figures against full fidelity", "", comp, ""]
    parts += current
    if earlier:
        parts += ["### Superseded by the full-fidelity runs (kept for the comparison)", ""]
        parts += [e.replace("### ", "#### ", 1) for e in earlier]
    return head, "\n".join(parts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation.robustness", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=100, help="seeds per point (default 100)")
    ap.add_argument("--only", nargs="+", choices=sorted(BY_NAME),
                    help="these factors only, in this order (default: every factor that is "
                         "not superseded and not a check)")
    ap.add_argument("--controllers", nargs="+", choices=sorted(CONTROLLERS),
                    default=sorted(CONTROLLERS),
                    help="run these controllers' sweeps of each factor that has them")
    ap.add_argument("--points", nargs="+", type=int, default=None,
                    help="only these point indices (p0, p1, ...) of factors made of per-point "
                         "sweeps")
    ap.add_argument("--report-only", action="store_true",
                    help="run nothing, write the report from the stored results.csv tables "
                         "(`cosim sweep --report-only` rewrites a sweep's own tables)")
    ap.add_argument("--retry-failed", action="store_true",
                    help="run the failed cases of the stored sweeps again")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--isolation", choices=("worker", "process"), default="worker",
                    help="cosim sweep --isolation (default worker: long-lived workers)")
    ap.add_argument("--stop-time", type=float, default=None,
                    help="cut every run at this time (dry runs; the report is then not the "
                         "study's: use another -o and --report)")
    ap.add_argument("--timeout", type=float, default=None, help="cosim sweep --timeout [s]")
    ap.add_argument("--fmu-dir", type=Path, default=ROOT / "fmus" / "study",
                    help="the FMUs the sweeps load (default fmus/study: a copy of fmus/native "
                         "made for the study, so that rebuilding fmus/native cannot change a "
                         "sweep halfway)")
    ap.add_argument("-o", "--outdir", type=Path, default=ROOT / "sweeps" / "realism")
    ap.add_argument("--report", type=Path, default=ROOT / "docs" / "robustness.md",
                    help="the Markdown report: its measured part between the markers is "
                         "rewritten")
    ap.add_argument("--observer-doc", type=Path, default=None,
                    help="also write ObserverController's rows between the "
                         "robustness-observer markers of this file (docs/observer.md)")
    ap.add_argument("--readme", type=Path, default=None,
                    help="also write the headline between the robustness-headline markers "
                         "of this file (README.md)")
    a = ap.parse_args(argv)
    factors = [BY_NAME[n] for n in a.only] if a.only else list(DEFAULT)
    opts = RunOptions(a.isolation, a.stop_time, a.timeout, a.retry_failed)
    t0 = time.perf_counter()
    for f in factors if not a.report_only else ():
        for c in (c for c in f.controllers if c in a.controllers):
            rc = run_factor(f, a.seeds, a.outdir, a.fmu_dir, a.workers, controller=c,
                            opts=opts, points=a.points)
            if rc:
                print(f"robustness: factor {f.name} [{c}]: cosim sweep exited with {rc}",
                      file=sys.stderr)
                return rc
    if not a.report_only:
        print(f"robustness: study wall time {time.perf_counter() - t0:.0f} s", flush=True)
    head, text = report(FACTORS, a.outdir, a.report, a.seeds)
    write_between_markers(a.report, text)
    if a.observer_doc is not None:
        write_between_markers(a.observer_doc, observer_summary(FACTORS, a.outdir),
                              OBSERVER_BEGIN, OBSERVER_END)
    if a.readme is not None:
        write_between_markers(a.readme, head, README_BEGIN, README_END)
    print(head)
    return 0


BEGIN, END = "<!-- robustness:begin -->", "<!-- robustness:end -->"
README_BEGIN, README_END = "<!-- robustness-headline:begin -->", "<!-- robustness-headline:end -->"
OBSERVER_BEGIN, OBSERVER_END = ("<!-- robustness-observer:begin -->",
                                "<!-- robustness-observer:end -->")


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
