"""Like Gain but with renamed ports (u_in instead of u, y_out instead of y)."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Renamed(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k = 1.0
        self.u_in = 0.0
        self.y_out = 0.0
        self.register_variable(
            Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("u_in", causality=Fmi2Causality.input))
        self.register_variable(Real("y_out", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.y_out = self.k * self.u_in
        return True
