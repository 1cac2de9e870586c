"""Power estimator FMU: P_z from the lift coils' terminal quantities (maglev.power).
Its variables are declared in models/interface.py."""

import numpy as np
from fmu_glue import Model as Fmi2Slave
from fmu_glue import fail

from maglev.power import PowerMeter


class PowerEstimator(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.meter = None

    def initialize(self):
        try:
            self.meter = PowerMeter(
                self.R_hat, self.choice("error_model"), self.power_err, self.sigma_u, self.sigma_i,
                self.lsb_u, self.lsb_i, self.window, self.seed, L_hat=self.L_hat,
                adc_bits_u=self.adc_bits_u, adc_bits_i=self.adc_bits_i,
                adc_fs_u=self.adc_fs_u, adc_fs_i=self.adc_fs_i, adc_noise_u=self.adc_noise_u,
                adc_noise_i=self.adc_noise_i, adc_samples=self.adc_samples,
                offset_u=self.offset_u, offset_i=self.offset_i,
                offset_u_common=self.offset_u_common)
        except ValueError as e:
            fail("PowerEstimator", str(e))

    def do_step(self, current_time, step_size):
        self.P_z, self.P_elec, self.P_R = self.meter.measure(np.array(self._u),
                                                             np.array(self._i), step_size)
        return True
