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
from maglev.controller import DESCENDING, HOVERING, LANDED, RISING

NAN = math.nan


def _z_ce(result) -> float:
    doc = result.checked.scenario.doc
    params = (doc.get("fmus", {}).get("controller") or {}).get("parameters") or {}
    return float(params.get("z_ce", 1e-3))


def paper(result) -> dict:
    t, z, mode = result.time, result["plant.z"], result["controller.mode"]
    v_imp = result["plant.v_impact"]
    z_ce = _z_ce(result)
    out = {"landed": False, "touchdown_speed": NAN, "fall_height": NAN, "switch_dz": NAN,
           "ripple_low": NAN, "ripple_high": NAN, "ripple": NAN, "hover_frequency": NAN}
    # the switch height and the ripple do not need the frequency fit, which fails on short
    # hovers: computed apart (the same definitions as maglev.metrics.hover)
    k0 = metrics.switch_index(mode, RISING, HOVERING)
    if k0 is not None:
        k1 = metrics.switch_index(mode, HOVERING, DESCENDING, k0)
        zh = z[k0:len(t) if k1 is None else k1]
        lo, hi = float(zh.min() - z_ce), float(zh.max() - z_ce)
        out.update(switch_dz=float(z[k0 - 1]) - z_ce, ripple_low=lo, ripple_high=hi,
                   ripple=max(abs(lo), abs(hi)))
        try:
            out["hover_frequency"] = metrics.hover(t, z, mode, z_ce).frequency
        except ValueError:
            pass
    try:
        ld = metrics.landing(t, z, mode, v_imp)
        landed = int(mode[-1]) == LANDED and float(z[-1]) <= 1e-9
        out.update(landed=landed, fall_height=ld.fall_height,
                   touchdown_speed=ld.touchdown_speed if landed else NAN)
    except ValueError:
        pass
    return out
