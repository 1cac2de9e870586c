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
  hover lasts a period or more, about 0.16 s).
"""

from __future__ import annotations

import math

from maglev import metrics
from maglev.controller import DESCENDING, HOVERING, LANDED, RISING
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


def paper(result) -> dict:
    return _paper(result)[0]


def _paper(result) -> tuple[dict, metrics.Hover | None]:
    """paper()'s metrics and the hover they come from (None: never hovered)."""
    t, z, mode = result.time, result["plant.z"], result["controller.mode"]
    v_imp = result["plant.v_impact"]
    z_ce = _z_ce(result)
    out = {"landed": False, "touchdown_speed": NAN, "fall_height": NAN, "switch_dz": NAN,
           "ripple_low": NAN, "ripple_high": NAN, "ripple": NAN, "hover_frequency": NAN}
    h = None
    try:
        # not strict: the frequency fit fails on short hovers (then NaN), the rest does not
        h = metrics.hover(t, z, mode, z_ce, strict=False)
        out.update(switch_dz=h.switch_height - z_ce, ripple_low=h.ripple_low,
                   ripple_high=h.ripple_high,
                   ripple=max(abs(h.ripple_low), abs(h.ripple_high)),
                   hover_frequency=h.frequency)
    except ValueError:      # never hovered
        pass
    try:
        ld = metrics.landing(t, z, mode, v_imp, _recorded(result, "plant.contact"))
        landed = int(mode[-1]) == LANDED and float(z[-1]) <= 1e-9
        out.update(landed=landed, fall_height=ld.fall_height,
                   touchdown_speed=ld.touchdown_speed if landed else NAN)
    except ValueError:
        pass
    return out, h


def _recorded(result, name: str):
    """The column if the run recorded it, else None."""
    try:
        return result[name]
    except KeyError:
        return None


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
    m, h = _paper(result)
    out = {"landed": bool(m["landed"]),
           "touchdown speed [mm/s]": m["touchdown_speed"] * 1e3,
           "last free fall [um]": m["fall_height"] * 1e6,
           "hover switch height - z_ce [um]": m["switch_dz"] * 1e6,
           "hover ripple low / high [um]": [m["ripple_low"] * 1e6, m["ripple_high"] * 1e6]}
    if h is not None:
        out["hover mean - z_ce [um]"] = h.mean * 1e6
    for label, (t_switch, cause) in switches(result).items():
        out[f"{label} switch at [s]"] = t_switch
        out[f"{label} switch by"] = cause
    return out


def realism(result) -> dict:
    """paper()'s metrics (SI) plus what the robustness study of the plant options reads:
    hover_mean [m] (mean z - z_ce while hovering) and, for each switch of the window rule,
    whether zero power made it (1) or the window's end (0); NaN when it did not happen."""
    out, h = _paper(result)
    out["hover_mean"] = h.mean if h is not None else NAN
    causes = switches(result)
    for label in ("hover", "landing"):
        cause = causes.get(label, (None, None))[1]
        out[f"{label}_by_zero_power"] = NAN if cause is None else float(
            cause == metrics.ZERO_POWER)
    return out


def switches(result) -> dict[str, tuple[float, str]]:
    """{"hover" | "landing": (decision time [s], metrics.ZERO_POWER | WINDOW_END)} for the
    switches of the false air-gap controller's window rule that happened; {} for another
    controller."""
    from maglev.strategy import plan

    t, mode = result.time, result["controller.mode"]
    if "controller.t_run" in result and float(result["controller.t_run"][-1]) > 0:
        # the controller's own t_run (a contract output); Delta T = dT_frac t_run
        t_run = float(result["controller.t_run"][-1])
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
    for label, before, after in (("hover", RISING, HOVERING),
                                 ("landing", DESCENDING, LANDED)):
        t0 = metrics.start_time(t, mode, before)
        k = metrics.switch_index(mode, before, after, 1)
        if t0 is None or k is None:
            continue
        t_switch = float(t[k - 1])
        out[label] = (t_switch, metrics.switch_cause(t0, t_switch, t_run, dT))
    return out
