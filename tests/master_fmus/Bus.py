"""Test FMU with port groups for pattern connections: after a step, i_x = 10 * u_x + x0
for x in a, b, c (x0 = 1, 2, 3)."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class Bus(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for x in "abc":
            setattr(self, f"u_{x}", 0.0)
            setattr(self, f"i_{x}", 0.0)
            self.register_variable(Real(f"u_{x}", causality=Fmi2Causality.input))
        for x in "abc":
            self.register_variable(Real(f"i_{x}", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        for n, x in enumerate("abc", start=1):
            setattr(self, f"i_{x}", 10.0 * getattr(self, f"u_{x}") + n)
        return True
