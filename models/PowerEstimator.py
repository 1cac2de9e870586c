"""Power estimator FMU: P_z from the lift coils' terminal quantities (maglev.power)."""

import numpy as np
from fmu_glue import LIFT_COILS, fail, paper_experiment
from fmu_glue import Model as Fmi2Slave

from maglev.params import PAPER, PAPER_SCENARIO
from maglev.power import PowerMeter


class PowerEstimator(Fmi2Slave):
    author = "maglev-cosim"
    description = ("Mechanical output power of the lift coils (units A and C), "
                   "P_z = sum(u i - R_hat i^2) (Eqs 20-25), with measurement error models")
    default_experiment = paper_experiment(1.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("R_hat", PAPER.R, "Ohm", "coil resistance the estimator assumes")
        self.parameter("error_model", "paper", None,
                       "none; paper: relative zero-mean uniform error on P_z every sample; "
                       "sensor: gaussian noise on each u and i channel, then ADC quantisation")
        self.parameter("rel_err", PAPER_SCENARIO.power_err, "1",
                       "paper model: half-width of the relative error of P_z")
        self.parameter("sigma_u", 0.0, "V", "sensor model: noise standard deviation on u")
        self.parameter("sigma_i", 0.0, "A", "sensor model: noise standard deviation on i")
        self.parameter("lsb_u", 0.0, "V", "sensor model: ADC step of u (0: none)")
        self.parameter("lsb_i", 0.0, "A", "sensor model: ADC step of i (0: none)")
        self.parameter("window", 1, None, "moving-average length in samples (1: none)")
        self.parameter("seed", 0, None, "seed of the measurement error sequence")
        self._u = self.input_group([f"u_{c}" for c in LIFT_COILS], "V",
                                   [f"terminal voltage of coil {c}" for c in LIFT_COILS])
        self._i = self.input_group([f"i_{c}" for c in LIFT_COILS], "A",
                                   [f"current of coil {c}" for c in LIFT_COILS])
        self.output("P_z", 0.0, "W", "estimated mechanical output power of the lift coils")
        self.output("P_elec", 0.0, "W", "electrical input power of the lift coils, sum u i")
        self.output("P_R", 0.0, "W", "resistive loss of the lift coils, R_hat sum i^2")
        self.meter = None

    def exit_initialization_mode(self):
        try:
            self.meter = PowerMeter(self.R_hat, self.error_model, self.rel_err, self.sigma_u,
                                    self.sigma_i, self.lsb_u, self.lsb_i, self.window,
                                    self.seed)
        except ValueError as e:
            fail("PowerEstimator", str(e))

    def do_step(self, current_time, step_size):
        self.P_z, self.P_elec, self.P_R = self.meter.measure(np.array(self._u),
                                                             np.array(self._i))
        return True
