"""Per-case metrics of the paper's takeoff / hover / landing runs, for `cosim sweep`.

`paper(result)` is called by the generic sweep in the case's own process
(`cosim sweep ... --metrics validation.sweep_metrics:paper`, the default of the shipped paper
scenarios through their .sweep.json files). It needs plant.z, plant.v_impact and
controller.mode recorded. Metrics (SI units):
- landed: the controller cut the current after descending and the mover sits on the stator;
- touchdown_speed [m/s]: |v_z| at the last touchdown (NaN when not landed);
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


def paper(result) -> dict:
    t, z, mode = result.time, result["plant.z"], result["controller.mode"]
    v_imp = result["plant.v_impact"]
    z_ce = _z_ce(result)
    out = {"landed": False, "touchdown_speed": NAN, "fall_height": NAN, "switch_dz": NAN,
           "ripple_low": NAN, "ripple_high": NAN, "ripple": NAN, "hover_frequency": NAN}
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
        ld = metrics.landing(t, z, mode, v_imp)
        landed = int(mode[-1]) == LANDED and float(z[-1]) <= 1e-9
        out.update(landed=landed, fall_height=ld.fall_height,
                   touchdown_speed=ld.touchdown_speed if landed else NAN)
    except ValueError:
        pass
    return out
