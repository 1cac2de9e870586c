"""`cosim validate --case observer_stage`: ObserverController where a real stage lands (issue 25),
beside the paper's FalseGapController under the same conditions and seeds.

Each condition of the issue's table is a set of plant and controller parameters on one of
the comparison scenarios (`scenarios/compare_paper_errors_*.json`, or `compare_realistic_*`
for the realistic plant: current loop, L, self-heating, 16-bit ADC), and the last row is all
of them at once on the realistic plant with the rotations free. The observer runs the
stage's configuration (STAGE: the attitude loops, the mass identified by its identification
flight, the reading offsets calibrated at rest); the paper strategy gets the plant's
conditions and the controller parameters it has (z_ce, x_hat, y_hat). An x_hat error or a
mass change alternates its sign with the seed (even seeds +, odd -). Seed k is the pair
cases.seeds(n)[k]; the metrics are validation.observer_metrics:observer for both.

A condition passes when the observer meets the issue's targets on every seed: landed,
touchdown p95 <= 0.5 mm/s, worst hover deviation p95 <= 1 um. Native FMUs (`--fmus
fmus/native`): about 1-2 s a run with the rotations held, 9 s with them free. With a store
(`cosim validate --report DIR`: DIR/observer_stage_runs.jsonl) every finished run is appended
to it at once, and a rerun with the same store (any --seeds) runs only the runs it lacks:
100 seeds (4400 runs) can be done in parts. The store holds results, not the code that made
them: delete it after a change to STAGE, the conditions or the FMUs.
"""

from __future__ import annotations

import copy
import json
import math
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import ExitStack
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from maglev.params import PAPER

from . import observer_cases, observer_metrics, runs
from .cases import Row, seeds

NAME = "observer_stage"
STORE = "observer_stage_runs.jsonl"      # the runs done so far, in the report's folder
TRACES = "observer_stage_runs"           # its traces key (validation.observer_cases.RUN_FILES)
TAU = PAPER.tau
TOUCHDOWN, HOVER = 0.5e-3, 1e-6          # the targets [m/s, m]
# the observer's stage configuration (docs/observer.md, "A real stage")
STAGE = {"attitude": True, "t_still": 0.025, "T_cal": 0.01, "identify_mass": True,
         "T_mass": 0.03, "ramp_start": 0.8, "ramp_rate": 4.0, "ramp_end": 1.25, "z_lift": 3e-6,
         "f_bw": 14.0, "T_K": 0.15, "search_weights": True, "z_approach": 3e-5}
# on the current-loop plant (L, M, self-heating, ADC) the attitude loops take the coils'
# inductive voltage and heating into account, and integrate (docs/observer.md)
REALISTIC = {"attitude": True, "L_nom": 1.5e-3, "M_adjacent_nom": -2.81e-4,
             "M_outer_nom": -3.79e-5, "T_rate": 2e-3, "coil_thermal": True, "f_att_i": 1.0,
             "adc_fs_search": 5.0}
FREE = {"free_roll": True, "free_pitch": True, "free_yaw": True, "amp_err_per_coil": True,
        "foot_x": 0.06, "foot_y": 0.06}
TILT = {"roll0": 3e-4, "pitch0": 3e-4, "z0": 3.7e-5}     # resting on a corner
OFFSETS = {"offset_u": 2e-3, "offset_i": 1e-3}
FALSE_GAP_PARAMS = ("z_ce", "x_hat", "y_hat")


def _x(x0: float, dx: float = 0.0) -> tuple[dict, dict, float]:
    return {"x0": x0}, {"x_hat": x0}, dx


# name -> (base, plant sets, controller sets, signed x_hat error [m], signed mass change)
CONDITIONS = {
    "the paper's errors (control)": ("paper", {}, {}, 0.0, 0.0),
    "z_ce 0.5 mm": ("paper", {}, {"z_ce": 0.5e-3}, 0.0, 0.0),
    "z_ce 2 mm": ("paper", {}, {"z_ce": 2e-3}, 0.0, 0.0),
    "z_ce 3 mm": ("paper", {}, {"z_ce": 3e-3}, 0.0, 0.0),
    "y0 2 mm": ("paper", {"y0": 2e-3}, {"y_hat": 2e-3}, 0.0, 0.0),
    "y0 5 mm": ("paper", {"y0": 5e-3}, {"y_hat": 5e-3}, 0.0, 0.0),
    "x0 0.25 tau (x_hat exact)": ("paper", {"x0": 0.25 * TAU}, {"x_hat": 0.25 * TAU}, 0.0, 0.0),
    "x0 0.37 tau (x_hat exact)": ("paper", {"x0": 0.37 * TAU}, {"x_hat": 0.37 * TAU}, 0.0, 0.0),
    "x_hat 0.2 mm wrong": ("paper", {}, {}, 0.2e-3, 0.0),
    "x_hat 0.5 mm wrong, x0 0": ("paper", {}, {}, 0.5e-3, 0.0),
    "x_hat 0.5 mm wrong, x0 0.25 tau": ("paper", {"x0": 0.25 * TAU}, {"x_hat": 0.25 * TAU},
                                        0.5e-3, 0.0),
    "x_hat 0.5 mm wrong, x0 0.37 tau": ("paper", {"x0": 0.37 * TAU}, {"x_hat": 0.37 * TAU},
                                        0.5e-3, 0.0),
    "mass +-2 %": ("paper", {}, {}, 0.0, 0.02),
    "mass +-5 %": ("paper", {}, {}, 0.0, 0.05),
    "mass +-10 % (payload)": ("paper", {}, {}, 0.0, 0.10),
    "initial tilt, rotations free": ("paper", {**FREE, **TILT}, {}, 0.0, 0.0),
    "voltage offsets 10 uV per channel": ("paper", {}, {"offset_u": 10e-6}, 0.0, 0.0),
    "voltage offsets 100 uV per channel": ("paper", {}, {"offset_u": 100e-6}, 0.0, 0.0),
    "voltage offsets 1000 uV per channel": ("paper", {}, {"offset_u": 1e-3}, 0.0, 0.0),
    "offsets +-2 mV per u, +-1 mA per i channel": ("paper", {}, OFFSETS, 0.0, 0.0),
    # on the plant's readings (what every drive reads): the controller's calibration sees it
    "a common voltage offset on all channels (2 mV)": ("paper", {"offset_u_common": 2e-3}, {},
                                                       0.0, 0.0),
    "realistic, tilt, roll, pitch and yaw free": ("realistic", {**FREE, **TILT}, REALISTIC,
                                                  0.0, 0.0),
    "all at once: realistic, tilt, roll, pitch and yaw free, x0 0.25 tau with x_hat 0.5 mm "
    "wrong, mass +-10 %, offsets": ("realistic",
                                   {**FREE, **TILT, "x0": 0.25 * TAU},
                                   {**REALISTIC, **OFFSETS, "x_hat": 0.25 * TAU}, 0.5e-3,
                                   0.10),
}


def scenario_doc(condition: str, controller: str, k: int, pair: tuple[int, int]) -> dict:
    """The comparison scenario of the condition for seed index k (its seed pair, and on the
    realistic plant the corner k mod 4 of K_f0 and coil temperature)."""
    base, plant, ctl, dx, dm = CONDITIONS[condition]
    doc = copy.deepcopy(runs.load(observer_cases.SCENARIO[
        ("paper_errors" if base == "paper" else "realistic", controller)]))
    f = doc["fmus"]
    sign = 1.0 if k % 2 == 0 else -1.0
    pp = f["plant"].setdefault("parameters", {})
    pp.update(plant, seed=pair[0])
    if base == "realistic":
        K_f0, T_coil0 = observer_cases.CORNERS[k % len(observer_cases.CORNERS)]
        pp.update(K_f0=K_f0, T_coil0=T_coil0)
    if dm:
        pp["m"] = PAPER.m * (1.0 + sign * dm)
    cp = f["controller"].setdefault("parameters", {})
    sets = {**STAGE, **ctl} if controller == "observer" else {
        n: v for n, v in ctl.items() if n in FALSE_GAP_PARAMS}
    cp.update(sets)
    if dx:
        cp["x_hat"] = cp.get("x_hat", 0.0) + sign * dx
    if controller == "observer":
        cp["seed"] = pair[1]
    else:
        f["estimator"].setdefault("parameters", {})["seed"] = pair[1]
    doc["outputs"]["plots"] = []
    return doc


def one_run(job) -> dict:
    """One run (a worker process): its metrics; a failed run counts as not landed."""
    from cosim.api import run_scenario

    condition, controller, k, pair, fmus = job
    doc = scenario_doc(condition, controller, k, pair)
    swap = {"plant": fmus["plant"], "controller": fmus[controller]}
    if "estimator" in doc["fmus"]:
        swap["estimator"] = fmus["estimator"]
    out = {"condition": condition, "controller": controller, "seed": list(pair)}
    try:
        res = run_scenario(doc, base_dir=runs.SCENARIOS, fmus=swap, plots=False)
        out["metrics"] = observer_metrics.observer(res)
    except Exception as e:    # a run the plant stops (e.g. tilted beyond its footprint)
        out["metrics"] = {"landed": 0.0, "touchdown_speed": math.nan, "hover_dev": math.nan}
        out["failure"] = str(e).splitlines()[-1][:300]
    return out


def _summary(rs: list[dict]) -> tuple[str, bool]:
    n = len(rs)
    landed = sum(r["metrics"]["landed"] == 1.0 for r in rs)
    td = np.array([r["metrics"]["touchdown_speed"] for r in rs], dtype=float)
    hv = np.array([r["metrics"]["hover_dev"] for r in rs], dtype=float)
    ok = landed == n and bool(np.all(np.isfinite(td))) and bool(np.all(np.isfinite(hv)))
    td_p95 = float(np.quantile(td, 0.95)) if ok else math.nan
    hv_p95 = float(np.quantile(hv, 0.95)) if ok else math.nan

    def fig(v, scale, unit):
        v = v[np.isfinite(v)] * scale
        return (f"median {np.median(v):.3g} / p95 {np.quantile(v, 0.95):.3g} {unit}"
                if len(v) else "none")
    text = (f"landed {landed}/{n}; touchdown {fig(td, 1e3, 'mm/s')}; hover "
            f"{fig(hv, 1e6, 'um')}")
    return text, ok and td_p95 <= TOUCHDOWN and hv_p95 <= HOVER


def rows_of(results: list[dict]) -> list[Row]:
    rows = []
    for c in CONDITIONS:
        obs = [r for r in results if r["condition"] == c and r["controller"] == "observer"]
        fg = [r for r in results if r["condition"] == c and r["controller"] == "false_gap"]
        if not obs:
            continue
        o_text, o_ok = _summary(obs)
        f_text, _ = _summary(fg) if fg else ("-", False)
        rows.append(Row(f"observer: stage, {len(obs)} seed{'s' if len(obs) > 1 else ''}, {c}",
                        "landed, touchdown speed, worst hover abs(z - z_ce)", f_text,
                        "v_approach 0.2 mm/s", o_text,
                        f"all landed, p95 <= {TOUCHDOWN * 1e3:g} mm/s, p95 <= {HOVER * 1e6:g} um",
                        o_ok))
    return rows


def _key(condition: str, controller: str, k: int, pair) -> str:
    return json.dumps([condition, controller, k, list(pair)])


def load_store(store: Path | None) -> dict[str, dict]:
    """The runs a store holds, by key (a line cut short by an interruption is skipped)."""
    done = {}
    if store is not None and store.is_file():
        for line in store.read_text().splitlines():
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                continue
            done[_key(r["condition"], r["controller"], r["k"], r["seed"])] = r
    return done


def case_stage(fmus, n_seeds: int, workers: int = 2, conditions=None,
               store: Path | None = None):
    """Rows and traces (every run's metrics, in traces[TRACES]) of the case set; with a
    store, the runs it holds are reused and each new one is appended as it finishes."""
    names = list(conditions or CONDITIONS)
    jobs = [(c, ctl, k, pair, fmus) for k, pair in enumerate(seeds(n_seeds))
            for c in names for ctl in observer_cases.CONTROLLERS]
    done = load_store(store)
    todo = [j for j in jobs if _key(*j[:4]) not in done]
    if todo:
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool, \
                ExitStack() as stack:
            out = stack.enter_context(store.open("a")) if store is not None else None
            futures = {pool.submit(one_run, j): j for j in todo}
            for f in as_completed(futures):
                r = {**f.result(), "k": futures[f][2]}
                done[_key(*futures[f][:4])] = r
                if out is not None:
                    out.write(json.dumps(r) + "\n")
                    out.flush()
    results = [{n: v for n, v in done[_key(*j[:4])].items() if n != "k"} for j in jobs]
    return rows_of(results), {TRACES: results}
