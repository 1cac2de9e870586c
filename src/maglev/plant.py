"""The electromechanical plant: current amplifier, coils and mover, over one sample.

The amplifier delivers i = i_cmd (1 + eps), eps zero-mean random, drawn every sample (one
value for all coils: the paper's "levitation force output error"; or one per coil). The
currents are held over the sample; the coil terminal voltages at the end of the sample are
    u = R i + L (i - i_prev) / h + e,   e = Gamma(q)^T twist (back-EMF),
the inductive term being the average L di/dt of a change slewed over one sample (L = 0 in
the paper, and by default).
"""

from __future__ import annotations

import numpy as np

from .dynamics import Body, Mover
from .noise import STREAMS, ErrorStream
from .params import MotorParams


class Plant:
    def __init__(self, params: MotorParams, body: Body, q0, n_sub: int = 1,
                 inductance: float = 0.0, amp_err: float = 0.0, amp_dist: str = "uniform",
                 amp_per_coil: bool = False, seed: int = 0):
        if not (np.isfinite(inductance) and inductance >= 0):
            raise ValueError(f"parameter L_coil = {inductance!r} must be a finite number >= 0")
        self.params = params
        self.mover = Mover(params, body, q0, n_sub=n_sub)
        self.L = float(inductance)
        self.amp = ErrorStream(amp_err, amp_dist, seed, width=12 if amp_per_coil else 1,
                               stream=STREAMS["amplifier"])
        self.i = np.zeros(12)
        self.u = np.zeros(12)
        self.wrench = np.zeros(6)
        self._update_outputs(np.zeros(12), 1.0)

    def step(self, i_cmd, h: float) -> None:
        i_prev = self.i
        self.i = np.asarray(i_cmd, float) * (1.0 + self.amp.draw())
        self.mover.step(self.i, h)
        self._update_outputs(i_prev, h)

    def _update_outputs(self, i_prev, h):
        self.wrench, emf = self.mover.coil_outputs()
        u = self.params.R * self.i + emf
        if self.L:
            u += self.L * (self.i - i_prev) / h
        self.u = u
