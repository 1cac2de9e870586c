"""Per-case metrics of the paper's takeoff / hover / landing runs, for `cosim sweep`.

`paper(result)` is called by the generic sweep in the case's own process
(`cosim sweep ... --metrics validation.sweep_metrics:paper`, the default of the shipped paper
scenarios through their .sweep.json files). It needs plant.z, plant.v_impact and
controller.mode recorded (and reads plant.contact when recorded). Metrics (SI units):
- landed: the controller cut the current after descending and the mover sits on the stator;
- touchdown_speed [m/s]: |v_z| at the last touchdown (NaN when not landed): v_impact at the
  last contact onset when plant.contact is recorded (metrics.landing), else its last value;
- fall_height [m]: the height at the current cut-off, i.e. the last free fall;
- switch_dz [m]: height at the rising -> hovering switch minus z_ce;
- ripple_low / ripple_high [m]: min / max of z - z_ce while hovering; ripple = the larger
  magnitude of the two;
- hover_frequency [Hz]: fitted frequency of the hover oscillation (only meaningful when the
  hover lasts a period or more, about 0.16 s), on the hover's first
  maglev.metrics.HOVER_FIT_WINDOW = 2 s (the paper's hover: 0.8 s, the whole of it).
The columns are read in blocks (RunResult.blocks) into a maglev.metrics.Scan, a second time
for a hover longer than the fit window: memory bounded by the block, not the run's length,
and the figures of maglev.metrics' whole-array functions.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from maglev import metrics
from maglev.controller import LANDED
from models.interface import INTERFACES

NAN = math.nan
CONTROLLER = "controller"       # the instance name of the shipped scenarios


def _own_start(name: str) -> float:
    """The start value of the FalseGapController FMU built here (models.interface)."""
    return float(next(v.start for v in INTERFACES["FalseGapController"].variables
                      if v.name == name))


def _z_ce(result) -> float:
    """The desired gap the controller ran with: as the scenario or a --set gave it, else the
    controller FMU's own start value."""
    ck = result.checked
    given = {v.name: value for v, value in getattr(ck, "start_values", {}).get(CONTROLLER, ())}
    if not given:           # a result that holds only its scenario document
        doc = ck.scenario.doc
        given = (doc.get("fmus", {}).get(CONTROLLER) or {}).get("parameters") or {}
    if "z_ce" in given:
        return float(given["z_ce"])
    info = getattr(ck, "infos", {}).get(CONTROLLER)
    var = info.variables.get("z_ce") if info is not None else None
    if var is not None and var.start is not None:
        return float(var.start)
    return _own_start("z_ce")


class _Scanned(NamedTuple):
    scan: metrics.Scan
    t_run: float | None         # the last controller.t_run (None: not recorded)


def _scanned(result) -> _Scanned:
    """The run's trajectory through a metrics.Scan, a block of rows at a time."""
    names = ["plant.z", "controller.mode", "plant.v_impact",
             *(n for n in ("plant.contact", "controller.t_run") if n in result)]
    scan, t_run = metrics.Scan(), None
    for t, cols in result.blocks(names):
        scan.feed(t, cols["plant.z"], cols["controller.mode"], cols["plant.v_impact"],
                  cols.get("plant.contact"))
        if "controller.t_run" in cols and len(t):
            t_run = float(cols["controller.t_run"][-1])
    if scan.needs_hover_pass:              # a hover longer than the fit window: its mean
        for _, cols in result.blocks(["plant.z"]):
            scan.feed_hover(cols["plant.z"])
    return _Scanned(scan, t_run)


def paper(result) -> dict:
    return _paper(result, _scanned(result))[0]


def _paper(result, run: _Scanned) -> tuple[dict, metrics.Hover | None]:
    """paper()'s metrics and the hover they come from (None: never hovered)."""
    z_ce = _z_ce(result)
    out = {"landed": False, "touchdown_speed": NAN, "fall_height": NAN, "switch_dz": NAN,
           "ripple_low": NAN, "ripple_high": NAN, "ripple": NAN, "hover_frequency": NAN}
    h = None
    try:
        # not strict: the frequency fit fails on short hovers (then NaN), the rest does not
        h = run.scan.hover(z_ce, strict=False)
        out.update(switch_dz=h.switch_height - z_ce, ripple_low=h.ripple_low,
                   ripple_high=h.ripple_high,
                   ripple=max(abs(h.ripple_low), abs(h.ripple_high)),
                   hover_frequency=h.frequency)
    except ValueError:      # never hovered
        pass
    try:
        ld = run.scan.landing()
        mode, z = run.scan.last[:2]
        landed = int(mode) == LANDED and z <= 1e-9
        out.update(landed=landed, fall_height=ld.fall_height,
                   touchdown_speed=ld.touchdown_speed if landed else NAN)
    except ValueError:
        pass
    return out, h


def _controller_value(result, name: str) -> float:
    """A controller parameter as the run used it (scenario, --set, else the FMU's start)."""
    ck = result.checked
    given = {v.name: value for v, value in getattr(ck, "start_values", {}).get(CONTROLLER, ())}
    if name in given:
        return float(given[name])
    info = getattr(ck, "infos", {}).get(CONTROLLER)
    var = info.variables.get(name) if info is not None else None
    if var is not None and var.start is not None:
        return float(var.start)
    return _own_start(name)


def paper_run(result) -> dict:
    """What a run of the paper scenario prints and keeps in summary.json ("metrics" of the
    shipped scenarios), in the units engineers read: landed, touchdown speed, the hover's
    mean and ripple, and both switches of the window rule with how each happened (zero
    power inside the window, or the window's end)."""
    run = _scanned(result)
    m, h = _paper(result, run)
    out = {"landed": bool(m["landed"]),
           "touchdown speed [mm/s]": m["touchdown_speed"] * 1e3,
           "last free fall [um]": m["fall_height"] * 1e6,
           "hover switch height - z_ce [um]": m["switch_dz"] * 1e6,
           "hover ripple low / high [um]": [m["ripple_low"] * 1e6, m["ripple_high"] * 1e6]}
    if h is not None:
        out["hover mean - z_ce [um]"] = h.mean * 1e6
    for label, (t_switch, cause) in switches(result, run).items():
        out[f"{label} switch at [s]"] = t_switch
        out[f"{label} switch by"] = cause
    return out


def realism(result) -> dict:
    """paper()'s metrics (SI) plus what the robustness study of the plant options reads:
    hover_mean [m] (mean z - z_ce while hovering) and, for each switch of the window rule,
    whether zero power made it (1) or the window's end (0); NaN when it did not happen."""
    run = _scanned(result)
    out, h = _paper(result, run)
    out["hover_mean"] = h.mean if h is not None else NAN
    causes = switches(result, run)
    for label in ("hover", "landing"):
        cause = causes.get(label, (None, None))[1]
        out[f"{label}_by_zero_power"] = NAN if cause is None else float(
            cause == metrics.ZERO_POWER)
    return out


def switches(result, run: _Scanned | None = None) -> dict[str, tuple[float, str]]:
    """{"hover" | "landing": (decision time [s], metrics.ZERO_POWER | WINDOW_END)} for the
    switches of the false air-gap controller's window rule that happened; {} for another
    controller. run: the result already scanned."""
    from maglev.strategy import plan

    scan, t_run = run if run is not None else _scanned(result)
    if t_run is not None and t_run > 0:
        # the controller's own t_run (a contract output); Delta T = dT_frac t_run
        dT = _controller_value(result, "dT_frac") * t_run
    else:
        try:
            p = plan(_z_ce(result), _controller_value(result, "dT_frac"),
                     _controller_value(result, "tau"), _controller_value(result, "m"),
                     _controller_value(result, "g"))
        except (KeyError, StopIteration, ValueError):  # not the false air-gap controller
            return {}
        t_run, dT = p.t_run, p.dT
    out = {}
    # each window opens when the mode before the switch is entered (metrics.start_time)
    for label, t0, switch in (("hover", scan.rise_start, scan.hover_start),
                              ("landing", scan.descent_start, scan.first_landing)):
        if t0 is None or switch is None:
            continue
        t_switch = switch[1]            # the decision time t[k - 1] of the first switch
        out[label] = (t_switch, metrics.switch_cause(t0, t_switch, t_run, dT))
    return out
