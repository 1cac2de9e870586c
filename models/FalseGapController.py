"""Takeoff/landing controller FMU: the paper's false air-gap strategy (section 3)."""

import controller_ports as ports
from fmu_glue import Model as Fmi2Slave
from fmu_glue import fail, paper_experiment

from maglev.controller import FalseGapLogic
from maglev.params import PAPER_SCENARIO


class FalseGapController(Fmi2Slave):
    author = "maglev-cosim"
    description = ("Sensorless takeoff and landing by the false air-gap point (Lu & Ruan "
                   "2017): z_cf current for t_run, switched by the zero-power window rule")
    default_experiment = paper_experiment(1.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._currents = ports.declare(self)
        s = PAPER_SCENARIO
        self.parameter("P_zmin", s.P_zmin, "W", "zero-power threshold of the window rule")
        self.parameter("dT_frac", s.dT_frac, "1", "window half-width Delta T / t_run")
        self.parameter("t_c", s.t_c, "s", "measurement computing time (condition 2)")
        self.parameter("P_err_rel", s.power_err, "1",
                       "relative accuracy of the power measurement (condition 3: "
                       "P_zt = P_err_rel P_zmax)")
        self.output("dT", 0.0, "s", "window half-width Delta T")
        self.output("P_zmax", 0.0, "W", "largest output power while rising (Eq 27)")
        self.logic = None

    def exit_initialization_mode(self):
        try:
            self.logic = FalseGapLogic(self.z_ce, self.P_zmin, self.dT_frac, self.m, self.g,
                                       ports.commutation(self), t_c=self.t_c,
                                       P_err_rel=self.P_err_rel)
        except ValueError as e:
            fail("FalseGapController", str(e))
        if self.logic.violations:
            fail("FalseGapController", "; ".join(str(v) for v in self.logic.violations))
        p = self.logic.plan
        self.z_cf, self.t_run, self.dT, self.P_zmax = p.z_cf, p.t_run, p.dT, p.P_zmax

    def do_step(self, current_time, step_size):
        ports.step(self, current_time)
        return True
