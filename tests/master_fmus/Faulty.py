"""Test FMU: y = number of steps; logs a warning at step warn_at and fails at step fail_at
(doStep returns False), logging an error message first."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status


class Faulty(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fail_at = -1
        self.warn_at = -1
        self.raise_at = -1
        self.y = 0.0
        self._k = 0
        P, F = Fmi2Causality.parameter, Fmi2Variability.fixed
        self.register_variable(Integer("fail_at", causality=P, variability=F))
        self.register_variable(Integer("warn_at", causality=P, variability=F))
        self.register_variable(Integer("raise_at", causality=P, variability=F))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self._k += 1
        if self._k == self.warn_at:
            self.log(f"careful at t={current_time}", Fmi2Status.warning)
        if self._k == self.fail_at:
            self.log(f"boom: cannot step from t={current_time}", Fmi2Status.error)
            return False
        if self._k == self.raise_at:
            raise RuntimeError("exploded inside do_step")
        self.y = float(self._k)
        return True
