"""`cosim validate --case observer`: ObserverController against the issue 14 targets, with the
paper's FalseGapController under the same conditions and seeds for comparison.

Not in the default case set: it runs 4 scenarios per seed (about 1-1.5 s each with the native
FMUs, `--fmus fmus/native`; the pythonfmu ObserverController steps about 40x slower, some
50 s a run). The scenarios are the comparison set `scenarios/compare_*.json`, one per
condition and controller, with the same plant, timeline and outputs:
- paper_errors: the paper's error model (0.5 % amplifier error, 0.1 % measurement error);
- realistic: current loop, self-heating, 16-bit ADC, the plant's K_f0 and coil temperature
  off the controller's nominal values. Seed k runs the corner CORNERS[k % 4] (the first is
  the scenario as shipped), so 4 or more seeds cover the corners of
  sweeps/observer_realistic_uncertainty.

Seed k is the pair cases.seeds(n)[k] ((1, 2) as shipped, then (1000 + k, 2000 + k)): the
plant's seed and the controller's (observer) or the estimator's (paper strategy). The
metrics are validation.observer_metrics:observer for both controllers; the rows PASS when
the observer meets the issue's targets, the paper strategy's figures are for comparison.
Percentiles are numpy's linear quantiles over the seeds, as in the sweep tables.
"""

from __future__ import annotations

import copy
import json
import math
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from cosim.sweep.spec import parse_condition

from . import observer_metrics, runs
from .cases import Row, seeds

NAME = "observer"
HEAD = ("case", "quantity", "paper strategy (same seeds)", "design", "ObserverController",
        "target", "pass")
CONDITIONS = ("paper_errors", "realistic")
CONTROLLERS = ("observer", "false_gap")
SCENARIO = {(c, k): runs.SCENARIOS / f"compare_{c}_{k}.json"
            for c in CONDITIONS for k in CONTROLLERS}
FMU_FILES = {"observer": "ObserverController.fmu", "false_gap": "FalseGapController.fmu",
             "plant": "MaglevPlanarMotor.fmu", "estimator": "PowerEstimator.fmu"}
# (plant K_f0 [N/A], plant T_coil0 [K]): +-1 % of the nominal -4.69 N/A, +-5 K about 20 C
CORNERS = ((-4.7369, 298.15), (-4.6431, 288.15), (-4.6431, 298.15), (-4.7369, 288.15))
TRACE = ("plant.z", "plant.vz", "controller.mode")

# the targets [SI]
TOUCHDOWN_PAPER, HOVER_PAPER, TAKEOFF_PAPER = 0.5e-3, 0.5e-6, 1.5
TOUCHDOWN_REAL, HOVER_REAL, HOVER_REAL_STRETCH = 1e-3, 1e-6, 0.5e-6


def fmu_paths(fmu_dir: Path) -> dict[str, Path]:
    paths = {k: Path(fmu_dir) / v for k, v in FMU_FILES.items()}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        raise runs.MissingFMU(f"missing FMU(s): {', '.join(missing)} (build them with "
                              "`cosim build` or `cosim build --native`)")
    return paths


def success_conditions():
    """The realistic set's success, as its sweep defines it (landed, touchdown < 10 mm/s,
    hover within +-5 um)."""
    path = SCENARIO[("realistic", "observer")].with_suffix(".sweep.json")
    return [parse_condition(c) for c in json.loads(path.read_text())["success"]]


def scenario_doc(condition: str, controller: str, k: int, pair: tuple[int, int]) -> dict:
    """The comparison scenario for seed index k with the seed pair and (realistic) corner."""
    doc = copy.deepcopy(runs.load(SCENARIO[(condition, controller)]))
    f = doc["fmus"]
    f["plant"]["parameters"]["seed"] = pair[0]
    f["controller" if controller == "observer" else "estimator"]["parameters"]["seed"] = pair[1]
    if condition == "realistic":
        K_f0, T_coil0 = CORNERS[k % len(CORNERS)]
        f["plant"]["parameters"].update(K_f0=K_f0, T_coil0=T_coil0)
    doc["outputs"]["plots"] = []
    return doc


def one_run(job) -> dict:
    """One comparison run (a worker process): its metrics and, if asked, its trace."""
    from cosim.api import run_scenario

    condition, controller, k, pair, fmus, keep = job
    doc = scenario_doc(condition, controller, k, pair)
    swap = {"plant": fmus["plant"], "controller": fmus[controller]}
    if "estimator" in doc["fmus"]:
        swap["estimator"] = fmus["estimator"]
    res = run_scenario(doc, base_dir=runs.SCENARIOS, fmus=swap, plots=False)
    out = {"condition": condition, "controller": controller, "seed": list(pair),
           "metrics": observer_metrics.observer(res)}
    if keep:
        out["trace"] = runs.Trace(res.time.copy(), {c: res[c].copy() for c in TRACE})
    return out


def _finite(runs_: list[dict], key: str) -> np.ndarray:
    v = np.array([r["metrics"][key] for r in runs_], dtype=float)
    return v[np.isfinite(v)]


def _p95(v: np.ndarray) -> float:
    return float(np.quantile(v, 0.95)) if len(v) else math.nan


def _spread(runs_: list[dict], key: str, scale: float, unit: str, digits: int = 3) -> str:
    """'p95 X unit (median / max Y / Z; k/N)' over the runs where the metric exists."""
    v = _finite(runs_, key) * scale
    n = len(runs_)
    if not len(v):
        return f"none of {n} runs"
    s = (f"p95 {_p95(v):.{digits}f} {unit} (median {np.median(v):.{digits}f}, "
         f"max {v.max():.{digits}f})")
    return s if len(v) == n else f"{s}, {len(v)}/{n} runs"


def _all_landed(runs_: list[dict]) -> bool:
    return all(r["metrics"]["landed"] == 1.0 for r in runs_)


def rows_of(results: list[dict]) -> list[Row]:
    by = {(c, k): [r for r in results if r["condition"] == c and r["controller"] == k]
          for c in CONDITIONS for k in CONTROLLERS}
    n = len(by[("paper_errors", "observer")])
    rows = []
    # -- the paper's error model
    obs, fg = by[("paper_errors", "observer")], by[("paper_errors", "false_gap")]
    case = f"observer: paper errors, {n} seed{'s' if n > 1 else ''}"
    td = _finite(obs, "touchdown_speed")
    rows.append(Row(case, "touchdown speed, largest after the landing command (all landed)",
                    _spread(fg, "touchdown_speed", 1e3, "mm/s"), "v_approach 0.2 mm/s",
                    _spread(obs, "touchdown_speed", 1e3, "mm/s"),
                    f"p95 <= {TOUCHDOWN_PAPER * 1e3:g} mm/s",
                    _all_landed(obs) and len(td) == n and _p95(td) <= TOUCHDOWN_PAPER))
    hv = _finite(obs, "hover_dev")
    rows.append(Row(case, "hover: worst abs(z - z_ce) from 1.5 t_run to the landing command",
                    _spread(fg, "hover_dev", 1e6, "um"), "-",
                    _spread(obs, "hover_dev", 1e6, "um"),
                    f"p95 within +-{HOVER_PAPER * 1e6:g} um",
                    len(hv) == n and _p95(hv) <= HOVER_PAPER))
    to = _finite(obs, "takeoff_ratio")
    fg_to = _finite(fg, "takeoff_ratio")
    rows.append(Row(case, "takeoff: command to abs(z - z_ce) <= 5 um for good [t_run], worst seed",
                    (f"{fg_to.max():.3f} (median {np.median(fg_to):.3f}"
                     f"{'' if len(fg_to) == n else f', {len(fg_to)}/{n} runs'})"
                     if len(fg_to) else f"never, {n} runs"), "T_rise 60 ms = 0.797 t_run",
                    (f"{to.max():.3f} (median {np.median(to):.3f})" if len(to) == n
                     else f"{len(to)}/{n} runs settle"),
                    f"<= {TAKEOFF_PAPER:g} t_run, every seed",
                    len(to) == n and float(to.max()) <= TAKEOFF_PAPER))
    # -- realistic uncertainty
    obs, fg = by[("realistic", "observer")], by[("realistic", "false_gap")]
    corners = min(n, len(CORNERS))
    case = (f"observer: realistic, {n} seed{'s' if n > 1 else ''}, {corners} "
            f"corner{'s' if corners > 1 else ''}")
    cond = success_conditions()

    def ok(runs_):
        return sum(all(c.holds(r["metrics"]) for c in cond) for r in runs_)

    rows.append(Row(case, "success: landed, touchdown < 10 mm/s, hover within +-5 um",
                    f"{ok(fg)}/{n}", "-", f"{ok(obs)}/{n}", "100 %", ok(obs) == n))
    td = _finite(obs, "touchdown_speed")
    rows.append(Row(case, "touchdown speed, largest after the landing command (all landed)",
                    _spread(fg, "touchdown_speed", 1e3, "mm/s"), "v_approach 0.2 mm/s",
                    _spread(obs, "touchdown_speed", 1e3, "mm/s"),
                    f"p95 <= {TOUCHDOWN_REAL * 1e3:g} mm/s",
                    _all_landed(obs) and len(td) == n and _p95(td) <= TOUCHDOWN_REAL))
    hv = _finite(obs, "hover_dev")
    stretch = len(hv) == n and _p95(hv) <= HOVER_REAL_STRETCH
    rows.append(Row(case, "hover: worst abs(z - z_ce) from 1.5 t_run to the landing command",
                    _spread(fg, "hover_dev", 1e6, "um", 2), "-",
                    _spread(obs, "hover_dev", 1e6, "um"),
                    f"p95 within +-{HOVER_REAL * 1e6:g} um (stretch +-"
                    f"{HOVER_REAL_STRETCH * 1e6:g} um: {'met' if stretch else 'missed'})",
                    len(hv) == n and _p95(hv) <= HOVER_REAL))
    return rows


def case_observer(fmus: dict[str, Path], n_seeds: int, workers: int = 2):
    """Rows and traces (the first seed's runs, and every run's metrics) of the case set."""
    jobs = [(c, ctl, k, pair, fmus, k == 0) for k, pair in enumerate(seeds(n_seeds))
            for c in CONDITIONS for ctl in CONTROLLERS]
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        results = list(pool.map(one_run, jobs))
    traces = {f"observer_{r['condition']}_{r['controller']}": r.pop("trace")
              for r in results if "trace" in r}
    traces["observer_runs"] = results
    return rows_of(results), traces


def figures(traces: dict, outdir: Path, save, plt) -> None:
    """observer_compare.png: the first seed of each condition, both controllers: the hover
    deviation and the speed around the touchdown."""
    keys = [(c, k) for c in CONDITIONS for k in CONTROLLERS]
    if not all(f"observer_{c}_{k}" in traces for c, k in keys):
        return
    label = {"observer": "ObserverController", "false_gap": "paper strategy"}
    title = {"paper_errors": "paper's errors", "realistic": "realistic uncertainty"}
    fig, axs = plt.subplots(2, 2, figsize=(11, 6.4))
    for row, c in zip(axs, CONDITIONS, strict=True):
        for k in CONTROLLERS:
            tr = traces[f"observer_{c}_{k}"]
            z = tr["plant.z"]
            hov = tr["controller.mode"] == 2
            row[0].plot(tr.t[hov], (z[hov] - 1e-3) * 1e6, lw=0.8, label=label[k])
            land = np.flatnonzero(tr["controller.mode"] == 3)
            if len(land):      # from the landing command to 5 ms after the current is off
                t0 = tr.t[land[0]]
                sel = (tr.t >= t0) & (tr.t <= tr.t[land[-1]] + 5e-3)
                row[1].plot((tr.t[sel] - t0) * 1e3, tr["plant.vz"][sel] * 1e3, lw=0.8,
                            label=label[k])
        row[0].set(xlabel="t [s]", ylabel="z - z_ce [um]",
                   title=f"hover ({title[c]}, seeds as shipped; axis clipped at +-6 um)")
        row[0].set_ylim(-6, 6)
        row[1].set(xlabel="time since the landing command [ms]", ylabel="v_z [mm/s]",
                   title=f"landing ({title[c]})")
        for ax in row:
            ax.legend(fontsize=8)
    save(fig, "observer_compare.png")


def markdown(rows: list[Row], files: list[str], outdir: Path, n_seeds: int, fmu_dir) -> str:
    """The case set's own page (outdir/observer.md)."""
    from .tables import markdown_table

    ok = all(r.passed for r in rows)
    md = ["# ObserverController against the issue 14 targets", "",
          f"Generated by `cosim validate --case observer --fmus {fmu_dir} --report {outdir} "
          f"--seeds {n_seeds}` (not part of the default `cosim validate`: 4 runs per seed). "
          "Each seed runs the comparison scenarios `scenarios/compare_*.json`: "
          "ObserverController and the paper's FalseGapController on the same plant, seeds "
          "and timeline, under the paper's error model and under realistic uncertainty "
          "(seed k at the corner k mod 4 of plant K_f0 +-1 %, coils +-5 K; docs/observer.md). "
          "PASS = the observer meets the issue's target; the paper strategy's figures are "
          "for comparison. "
          f"Result: **{'all pass' if ok else 'FAILURES'}** ({sum(r.passed for r in rows)}"
          f"/{len(rows)}).", "", markdown_table(rows, HEAD), ""]
    md += [f"![{f}]({f})" for f in files]
    return "\n".join(md) + "\n"


PAGE, RUNS = "observer.md", "observer_runs.json"
# every run's metrics of each case set, one file each: traces key -> file in the report
RUN_FILES = {"observer_runs": RUNS, "observer_stage_runs": "observer_stage_runs.json"}
FIGURES = ("observer_compare.png",)
LINK = ("Beyond the paper: ObserverController against the targets of issue 14, with the "
        "paper strategy's figures beside it (`cosim validate --case observer`, not in the "
        f"default run): [{PAGE}]({PAGE}).")


def owns(row: Row) -> bool:
    """A row of this case set (its own page and table head)."""
    return row.case.startswith(f"{NAME}:")


def runs_json(traces: dict, key: str = "observer_runs") -> list[dict]:
    """Every run's metrics (NaN as null) of traces[key], for its RUN_FILES file."""
    def clean(v):
        return None if isinstance(v, float) and math.isnan(v) else v
    return [{**{k: v for k, v in r.items() if k != "metrics"},
             "metrics": {k: clean(v) for k, v in r["metrics"].items()}}
            for r in traces.get(key, [])]
