"""Test FMU: r = a fresh random.Random(seed).random() draw after every step."""

import random

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class Noise(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.seed = 0
        self.r = 0.0
        self._rng = None
        self.register_variable(
            Integer("seed", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("r", causality=Fmi2Causality.output))

    def exit_initialization_mode(self):
        self._rng = random.Random(self.seed)
        self.r = self._rng.random()

    def do_step(self, current_time, step_size):
        self.r = self._rng.random()
        return True
