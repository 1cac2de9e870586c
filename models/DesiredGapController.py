"""Naive takeoff/landing controller FMU (Fig 3): the z_ce current while `levitate`.
Its variables are declared in models/interface.py."""

import controller_ports as ports
from fmu_glue import Model as Fmi2Slave
from fmu_glue import fail

from maglev.controller import DesiredGapLogic


class DesiredGapController(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.logic = None

    def initialize(self):
        try:
            self.logic = DesiredGapLogic(self.z_ce, self.m, self.g, ports.commutation(self),
                                         i_max=self.i_max)
        except ValueError as e:
            fail("DesiredGapController", str(e))
        self.z_cf, self.t_run = self.z_ce, 0.0

    def do_step(self, current_time, step_size):
        ports.step(self, current_time)
        return True
