"""Per-case metrics of a takeoff / hover / landing run against the targets of issue 14
(docs/observer.md), for `cosim run` and `cosim sweep`; they read plant.z, plant.v_impact and
controller.mode, so they measure the paper's controller as well as ObserverController.

The takeoff command is the scenario's first `controller.levitate = true` event; the hover
is judged from 1.5 t_run after it (t_run of Eq 15 for the run's z_ce) to the landing
command. Metrics in SI units:
- landed (1/0), touchdown_speed [m/s] (the largest touchdown after the landing command:
  an early touch counts), touchdown_last [m/s], takeoff_time [s] (command to |z - z_ce|
  <= 5 um for good), takeoff_ratio (takeoff_time / t_run), hover_dev [m] (worst |z - z_ce|),
  hover_low, hover_high, hover_mean [m]; for ObserverController also the identified K_hat,
  R_hat at the end.
"""

from __future__ import annotations

import math

from maglev.observer import ObserverSettings, flight_metrics
from maglev.params import PAPER
from maglev.strategy import run_time

CONTROLLER = "controller"
TAKEOFF_TOL = 5e-6       # the takeoff band [m]
SETTLE = 1.5             # hover judged from SETTLE t_run after the command


def _given(result) -> dict:
    ck = result.checked
    given = {v.name: value for v, value in getattr(ck, "start_values", {}).get(CONTROLLER, ())}
    if not given:
        doc = ck.scenario.doc
        given = (doc.get("fmus", {}).get(CONTROLLER) or {}).get("parameters") or {}
    return given


def _command_time(result) -> float:
    for e in result.checked.scenario.events:
        if e.variable == f"{CONTROLLER}.levitate" and bool(e.value):
            return float(e.time)
    return 0.0


def observer(result) -> dict:
    given = _given(result)
    z_ce = float(given.get("z_ce", ObserverSettings().z_ce))
    t_run = run_time(z_ce, float(given.get("tau", PAPER.tau)), float(given.get("g", PAPER.g)))
    t_cmd = _command_time(result)
    m = flight_metrics(result.time, result["plant.z"], result["controller.mode"],
                       result["plant.v_impact"], z_ce, t_cmd, SETTLE * t_run, TAKEOFF_TOL)
    out = m._asdict()
    out["landed"] = float(m.landed)
    out["takeoff_ratio"] = m.takeoff_time / t_run
    for name in ("K_hat", "R_hat"):
        col = f"{CONTROLLER}.{name}"
        out[name] = float(result[col][-1]) if col in result else math.nan
    return out


def observer_run(result) -> dict:
    """What a run prints and keeps in summary.json, in engineering units."""
    m = observer(result)
    return {"landed": bool(m["landed"]),
            "touchdown speed (largest after the landing command) [mm/s]":
                m["touchdown_speed"] * 1e3,
            "last touchdown [mm/s]": m["touchdown_last"] * 1e3,
            "takeoff to +-5 um [s]": m["takeoff_time"],
            "takeoff / t_run": m["takeoff_ratio"],
            "hover worst |z - z_ce| after 1.5 t_run [um]": m["hover_dev"] * 1e6,
            "hover low / high [um]": [m["hover_low"] * 1e6, m["hover_high"] * 1e6],
            "hover mean - z_ce [um]": m["hover_mean"] * 1e6,
            "K_hat [N/A]": m["K_hat"], "R_hat [Ohm]": m["R_hat"]}
