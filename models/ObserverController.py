"""Takeoff/landing controller FMU: the search-coil flux observer of issue 14
(maglev.observer, docs/observer.md). Its variables are declared in models/interface.py."""

from fmu_glue import Model as Fmi2Slave
from fmu_glue import fail

from maglev.observer import ObserverLogic, ObserverSettings


class ObserverController(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.logic = None

    def initialize(self):
        settings = ObserverSettings(**{f: getattr(self, f) for f in ObserverSettings._fields})
        try:
            self.logic = ObserverLogic(settings)
        except ValueError as e:
            fail("ObserverController", str(e))
        self._read_position()
        self._outputs()

    def _read_position(self):
        """The planar sensors' reading (inputs x_sensor, y_sensor) from where they read 0
        (x_hat, y_hat); set_position changes nothing while the position stays."""
        self.logic.set_position(self.x_hat + self.x_sensor, self.y_hat + self.y_sensor)

    def _outputs(self):
        lg = self.logic
        self.mode, self.phase = lg.mode, lg.phase
        self._currents[:] = lg.currents()
        self.F_z_cmd = lg.force_command()
        self.z_cf = max(lg.z, 0.0)
        self.t_run = lg.s.T_rise
        self.z_hat, self.v_hat, self.z_ref = lg.z, lg.v, lg.z_ref
        self.K_hat, self.R_hat = lg.obs.K_hat, lg.obs.R_hat
        self.saturated = lg.saturated

    def do_step(self, current_time, step_size):
        self._read_position()
        self.logic.update(current_time, self._u, self._i_meas, self.levitate, step_size)
        self._outputs()
        return True
