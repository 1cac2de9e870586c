"""The whole loop in one process, no FMI: controller -> plant -> estimator per sample.

The same objects and the same order (Gauss-Seidel: controller, plant, estimator) as the
co-simulation of scenarios/paper_takeoff_hover_landing.json, so the FMUs run by the master
must give the same numbers. Used as the reference in tests and as the speed floor.
"""

from __future__ import annotations

import numpy as np

from .dynamics import Body
from .geometry import AC_COILS
from .plant import Plant
from .power import PowerMeter

_AC = np.array(AC_COILS)


def simulate(controller, plant: Plant, meter: PowerMeter, t_stop: float, dt: float,
             t_land: float, decimation: int = 1) -> dict[str, np.ndarray]:
    """Run from t = 0 to t_stop with `levitate` true for t < t_land.

    Returns arrays sampled every `decimation` steps: t, z, vz, P_z, mode, v_impact.
    """
    n = int(round(t_stop / dt))
    k_land = int(round(t_land / dt))
    rows = n // decimation + 1
    out = {name: np.zeros(rows) for name in ("t", "z", "vz", "P_z", "mode", "v_impact")}
    P_z = 0.0
    mv = plant.mover

    def record(r, k):
        out["t"][r] = k * dt
        out["z"][r] = mv.q[2]
        out["vz"][r] = mv.qd[2]
        out["P_z"][r] = P_z
        out["mode"][r] = controller.mode
        out["v_impact"][r] = mv.v_impact

    record(0, 0)
    for k in range(n):
        controller.update(k * dt, P_z, k < k_land)
        plant.step(controller.currents(), dt)
        P_z = meter.measure(plant.u[_AC], plant.i[_AC])[0]
        if (k + 1) % decimation == 0:
            record((k + 1) // decimation, k + 1)
    return out


def paper_setup(params, scenario, plant_seed: int = 1, meter_seed: int = 2,
                errors: bool = True, n_sub: int = 1):
    """(controller, plant, meter) with the paper's settings (section 4); the seeds are those
    of the plant's amplifier error and of the estimator's power error."""
    from .controller import Commutation, FalseGapLogic

    com = Commutation(params.tau, params.K_f0, params.K2, params.K3, 0.0, 0.0)
    ctl = FalseGapLogic(scenario.z_ce, scenario.P_zmin, scenario.dT_frac, params.m, params.g,
                        com, t_c=scenario.t_c, power_err=scenario.power_err)
    plant = Plant(params, Body.from_params(params), np.zeros(6), n_sub=n_sub,
                  amp_err=scenario.amp_err if errors else 0.0, seed=plant_seed)
    meter = PowerMeter(params.R, "paper" if errors else "none", scenario.power_err,
                       seed=meter_seed)
    return ctl, plant, meter
