"""Naive takeoff/landing controller FMU (Fig 3): the z_ce current while `levitate`."""

import controller_ports as ports
from fmu_glue import Model as Fmi2Slave
from fmu_glue import fail, paper_experiment

from maglev.controller import DesiredGapLogic


class DesiredGapController(Fmi2Slave):
    author = "maglev-cosim"
    description = ("Naive baseline: the current for the desired gap z_ce as soon as "
                   "`levitate` rises, cut-off when it falls (the paper's Fig 3). Its z_cf "
                   "output is z_ce (the height it assumes) and t_run is 0")
    default_experiment = paper_experiment(1.0)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._currents = ports.declare(self)
        self.logic = None

    def exit_initialization_mode(self):
        try:
            self.logic = DesiredGapLogic(self.z_ce, self.m, self.g, ports.commutation(self))
        except ValueError as e:
            fail("DesiredGapController", str(e))
        self.z_cf, self.t_run = self.z_ce, 0.0

    def do_step(self, current_time, step_size):
        ports.step(self, current_time)
        return True
