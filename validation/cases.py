"""The paper's cases: what is measured, what the paper and the equations say, tolerances.

Each case returns rows (quantity, paper, equations, simulated, tolerance, pass) and the
traces its figures need. Tolerances and their reasons:
- z_cf, t_run: the paper table's 5 figures (1e-4) and 0.1 % for t_run.
- Fig 3: 0.1 % on the peak and 0.5 % on the period (10 us sampling of a 0.15 s swing).
- Fig 4: 1 % of P_zmax (the issue's bound) between the estimator and Eq 26.
- Figs 6-8: the issue's bounds (5 um switch height, +-5 um ripple, 10 % on 6.64 Hz), a soft
  landing below 10 mm/s (an order of magnitude under the naive 0.14 m/s), every seed.
- Error-free rise: 0.1 um from the high-accuracy solution of Eq 9.
"""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context

import numpy as np
from scipy.integrate import solve_ivp

from maglev import metrics
from maglev.params import PAPER, PAPER_SCENARIO
from maglev.strategy import (
    false_gap,
    max_power,
    rise_power,
    run_time,
    top_height,
    zero_power_threshold,
)

from . import runs

TAU, G, M = PAPER.tau, PAPER.g, PAPER.m
Z_CE = PAPER_SCENARIO.z_ce          # the section 4 gap, 1 mm
GAPS = (0.5e-3, 1e-3, 2e-3, 3e-3)
PAPER_ZCF = {0.5e-3: "0.2481 mm", 1e-3: "0.4926 mm", 2e-3: "0.9704 mm", 3e-3: "1.4335 mm"}
PAPER_PZMAX = {0.5e-3: "~0.44 W", 1e-3: "~0.88 W", 2e-3: "~1.76 W", 3e-3: "~2.64 W"}
LAND = runs.landing_time()   # the shipped scenario's landing command (after the hover)
SOFT = 10e-3             # [m/s] a soft touchdown


def p_zmin_for(z_ce: float) -> float:
    """The paper's 1 mW, unless condition 3 (P_zt = 0.1 % of P_zmax < P_zmin) forbids it."""
    return zero_power_threshold(max_power(z_ce, TAU, M, G), PAPER_SCENARIO.power_err,
                                PAPER_SCENARIO.P_zmin)


@dataclass
class Row:
    case: str
    quantity: str
    paper: str
    equations: str
    simulated: str
    tolerance: str
    passed: bool


def _mm(x):
    return f"{x * 1e3:.5f} mm"


def _um(x):
    return f"{x * 1e6:+.3f} um"


# --- Table: z_cf, t_run --------------------------------------------------------------------

def case_table(fmus):
    rows = []
    for z_ce in GAPS:
        tr = runs.run(runs.controller_doc(z_ce, p_zmin_for(z_ce)), fmus)
        z_cf, t_run = float(tr["controller.z_cf"][0]), float(tr["controller.t_run"][0])
        eq = false_gap(z_ce, TAU)
        rows.append(Row("table", f"z_cf for z_ce = {z_ce * 1e3:g} mm", PAPER_ZCF[z_ce],
                        _mm(eq), _mm(z_cf), "1e-4 relative",
                        abs(z_cf / eq - 1) <= 1e-4))
        if z_ce == Z_CE:
            eq_t = run_time(z_ce, TAU, G)
            rows.append(Row("table", "t_run for z_ce = 1 mm", "0.0753 s", f"{eq_t:.5f} s",
                            f"{t_run:.5f} s", "0.1 %", abs(t_run / eq_t - 1) <= 1e-3
                            and abs(t_run / 0.07531 - 1) <= 1e-3))
    return rows, {}


# --- Fig 3: the naive controller ------------------------------------------------------------

def case_fig3(fmus):
    tr = runs.run(runs.naive_doc(z_ce=Z_CE, stop=1.0), fmus, controller="naive")
    osc = metrics.free_oscillation(tr.t, tr["plant.z"], min_height=Z_CE)
    top = top_height(Z_CE, TAU)
    period = 2 * run_time(top, TAU, G)
    rows = [
        Row("fig3", "naive: peak height", "above 2 mm", _mm(top), _mm(osc.peak_height),
            "0.1 %", abs(osc.peak_height / top - 1) <= 1e-3),
        Row("fig3", "naive: oscillations (peaks) in 1 s", "6 or more",
            f"{math.floor((1.0 - period / 2) / period) + 1} (period {period:.4f} s)",
            f"{osc.peaks}", ">= 6", osc.peaks >= 6),
        Row("fig3", "naive: period", "-", f"{period:.5f} s", f"{osc.period:.5f} s",
            "0.5 %", abs(osc.period / period - 1) <= 5e-3),
    ]
    return rows, {"fig3": tr}


# --- Fig 4: P_z against height during the rise ------------------------------------------------

def case_fig4(fmus):
    rows, traces = [], {}
    for z_ce in GAPS:
        t_run = run_time(z_ce, TAU, G)
        doc = runs.paper_doc(z_ce=z_ce, P_zmin=p_zmin_for(z_ce), errors=False,
                             stop=round(t_run + 2e-3, 5))
        tr = runs.run(doc, fmus)
        rising = tr["controller.mode"] == 1
        z, P = tr["plant.z"][rising], tr["estimator.P_z"][rising]
        ref = rise_power(z, z_ce, TAU, M, G)
        eq27 = max_power(z_ce, TAU, M, G)
        curve_max = float(rise_power(np.linspace(0, z_ce, 20001), z_ce, TAU, M, G).max())
        dev = float(np.abs(P - ref).max())
        rows.append(Row("fig4", f"P_z vs Eq 26, z_ce = {z_ce * 1e3:g} mm: largest deviation",
                        "curves", "0", f"{dev / eq27 * 100:.4f} % of P_zmax",
                        "1 % of P_zmax", dev <= 0.01 * eq27))
        rows.append(Row("fig4", f"P_zmax, z_ce = {z_ce * 1e3:g} mm", PAPER_PZMAX[z_ce],
                        f"{eq27:.4f} W (Eq 27); curve peak {curve_max:.4f} W",
                        f"{float(P.max()):.4f} W", "1 % of the curve peak",
                        abs(float(P.max()) / curve_max - 1) <= 0.01))
        traces[f"fig4_{z_ce}"] = tr
    return rows, traces


# --- Error-free rise against Eq 9 -------------------------------------------------------------

def reference_rise(t, z_ce: float):
    z_cf = false_gap(z_ce, TAU)
    k = math.pi / TAU
    sol = solve_ivp(lambda _, y: [y[1], G * (math.exp(k * (z_cf - y[0])) - 1)], [0, t[-1]],
                    [0.0, 0.0], t_eval=t, rtol=1e-12, atol=1e-18, method="DOP853")
    return sol.y[0]


def case_error_free(fmus):
    tr = runs.run(runs.paper_doc(errors=False, stop=1.0, land=LAND), fmus)
    mode = tr["controller.mode"]
    k_hover = metrics.switch_index(mode, 1, 2)
    # z[k] for k < k_hover came from the z_cf current alone (see maglev.metrics)
    t = tr.t[:k_hover]
    err = tr["plant.z"][:k_hover] - reference_rise(t, Z_CE)
    worst = float(np.abs(err).max())
    land = metrics.landing(tr.t, tr["plant.z"], mode, tr["plant.v_impact"])
    rows = [Row("error-free", "rise: largest abs(z_sim - z_Eq9)", "-", "0",
                f"{worst * 1e9:.3f} nm", "0.1 um", worst <= 1e-7),
            Row("error-free", "touchdown speed", "-", "0", f"{land.touchdown_speed * 1e3:.3f} mm/s",
                f"< {SOFT * 1e3:g} mm/s", land.touchdown_speed < SOFT)]
    return rows, {"error_free": tr, "rise_error": (t, err)}


# --- Figs 6-8: the noisy paper run, over seeds --------------------------------------------

def noisy_metrics(args) -> dict:
    """One noisy paper run (a worker process): its metrics."""
    fmus, seed = args
    doc = runs.paper_doc(plant_seed=seed[0], estimator_seed=seed[1], stop=1.0, land=LAND)
    tr = runs.run(doc, fmus)
    h = metrics.hover(tr.t, tr["plant.z"], tr["controller.mode"], Z_CE)
    ld = metrics.landing(tr.t, tr["plant.z"], tr["controller.mode"], tr["plant.v_impact"])
    return {"seed": seed, "switch_dz": h.switch_height - Z_CE, "ripple_low": h.ripple_low,
            "ripple_high": h.ripple_high, "frequency": h.frequency,
            "fall_height": ld.fall_height, "touchdown_speed": ld.touchdown_speed,
            "trace": tr if seed == (1, 2) else None}


def seeds(n: int) -> list[tuple[int, int]]:
    """The shipped scenario's seeds (1, 2) first, then n - 1 more."""
    return [(1, 2)] + [(1000 + i, 2000 + i) for i in range(1, n)]


def case_noisy(fmus, n_seeds: int, workers: int = 2):
    jobs = [(fmus, s) for s in seeds(n_seeds)]
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        results = list(pool.map(noisy_metrics, jobs))
    f0 = math.sqrt(G * math.pi / TAU) / (2 * math.pi)
    naive = runs.run(runs.naive_doc(z_ce=Z_CE, stop=0.05, z0=Z_CE, levitate=False), fmus,
                     controller="naive")
    v_naive = float(naive["plant.v_impact"][-1])

    def spread(key, fmt):
        v = np.array([r[key] for r in results])
        return v, f"{fmt(v.min())} / {fmt(np.median(v))} / {fmt(v.max())}"

    rows = []
    v, s = spread("switch_dz", _um)
    rows.append(Row("figs6-8", "height at the hover switch - z_ce (min/median/max)", "~0",
                    "0", s, "within 5 um", bool(np.all(np.abs(v) <= 5e-6))))
    lo, _ = spread("ripple_low", _um)
    hi, _ = spread("ripple_high", _um)
    rows.append(Row("figs6-8", "hover ripple (worst low / worst high)", "about +-1 um", "-",
                    f"{_um(lo.min())} / {_um(hi.max())}", "within +-5 um",
                    bool(lo.min() >= -5e-6 and hi.max() <= 5e-6)))
    v, s = spread("frequency", lambda x: f"{x:.3f} Hz")
    rows.append(Row("figs6-8", "hover oscillation frequency (min/median/max)", "about 6 Hz",
                    f"{f0:.3f} Hz", s, "10 %", bool(np.all(np.abs(v / f0 - 1) <= 0.1))))
    v, s = spread("fall_height", lambda x: f"{x * 1e6:.3f} um")
    rows.append(Row("figs6-8", "last free fall at landing (min/median/max)", "~1.12 um",
                    "depends on the errors", s, "below 5 um", bool(np.all(v <= 5e-6))))
    v, s = spread("touchdown_speed", lambda x: f"{x * 1e3:.3f} mm/s")
    rows.append(Row("figs6-8", "touchdown speed (min/median/max)", "-",
                    f"{math.sqrt(2 * G * 1.12e-6) * 1e3:.2f} mm/s for a 1.12 um fall", s,
                    f"< {SOFT * 1e3:g} mm/s", bool(np.all(v < SOFT))))
    rows.append(Row("figs6-8", "naive cut-off landing from 1 mm: touchdown speed",
                    "about 0.14 m/s", f"{math.sqrt(2 * G * Z_CE):.4f} m/s",
                    f"{v_naive:.4f} m/s", "0.1 %",
                    abs(v_naive / math.sqrt(2 * G * Z_CE) - 1) <= 1e-3))
    shipped = next(r["trace"] for r in results if r["trace"] is not None)
    for r in results:
        r.pop("trace")
    return rows, {"paper": shipped, "seeds": results, "naive_landing": naive}


CASES = {"table": case_table, "fig3": case_fig3, "fig4": case_fig4,
         "error-free": case_error_free, "noisy": case_noisy}
