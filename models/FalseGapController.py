"""Takeoff/landing controller FMU: the paper's false air-gap strategy (section 3).
Its variables are declared in models/interface.py."""

import controller_ports as ports
from fmu_glue import Model as Fmi2Slave
from fmu_glue import fail

from maglev.controller import FalseGapLogic


class FalseGapController(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.logic = None

    def initialize(self):
        try:
            self.logic = FalseGapLogic(self.z_ce, self.P_zmin, self.dT_frac, self.m, self.g,
                                       ports.commutation(self), t_c=self.t_c,
                                       power_err=self.power_err, i_max=self.i_max)
        except ValueError as e:
            fail("FalseGapController", str(e))
        if self.logic.violations:
            fail("FalseGapController", "; ".join(str(v) for v in self.logic.violations))
        p = self.logic.plan
        self.z_cf, self.t_run, self.dT, self.P_zmax = p.z_cf, p.t_run, p.dT, p.P_zmax

    def do_step(self, current_time, step_size):
        ports.step(self, current_time)
        return True
