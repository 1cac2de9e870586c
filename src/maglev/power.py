"""Mechanical output power from coil terminal quantities (Eqs 20-25) and its error models.

P_z = sum over the A and C coils of (u_j i_j - R_hat i_j^2) = F_z v_z when R_hat = R and
the inductance is zero: the back-EMF power of the lift coils.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from .noise import STREAMS, ErrorStream
from .params import PAPER_SCENARIO

ERROR_MODELS = ("none", "paper", "sensor")


def lift_power(u: np.ndarray, i: np.ndarray, R_hat: float) -> tuple[float, float, float]:
    """(P_z, P_elec, P_R) [W] for voltages u and currents i of the A and C coils."""
    P_elec = float(u @ i)
    P_R = R_hat * float(i @ i)
    return P_elec - P_R, P_elec, P_R


def quantise(x: np.ndarray, lsb: float) -> np.ndarray:
    """ADC quantisation to multiples of lsb (0: none)."""
    return x if lsb <= 0 else np.round(x / lsb) * lsb


class PowerMeter:
    """The estimator's measurement chain: error model, then an optional moving average.

    paper:  P_z (1 + eps), eps uniform on +-power_err, drawn every sample;
    sensor: u + N(0, sigma_u), i + N(0, sigma_i) per channel, then ADC quantisation;
    none:   exact.
    """

    def __init__(self, R_hat: float, model: str = "paper",
                 power_err: float = PAPER_SCENARIO.power_err,
                 sigma_u: float = 0.0, sigma_i: float = 0.0, lsb_u: float = 0.0,
                 lsb_i: float = 0.0, window: int = 1, seed: int = 0, channels: int = 6):
        if model not in ERROR_MODELS:
            raise ValueError(f"error model {model!r} is not one of {', '.join(ERROR_MODELS)}")
        for name, v in (("R_hat", R_hat), ("power_err", power_err), ("sigma_u", sigma_u),
                        ("sigma_i", sigma_i), ("lsb_u", lsb_u), ("lsb_i", lsb_i)):
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"parameter {name} = {v!r} must be a finite number >= 0")
        if window < 1:
            raise ValueError(f"parameter window = {window!r} must be >= 1")
        self.R_hat, self.model, self.window = R_hat, model, int(window)
        self.lsb_u, self.lsb_i = lsb_u, lsb_i
        self.rel = ErrorStream(power_err if model == "paper" else 0.0, "uniform", seed,
                               stream=STREAMS["power"])
        self.noise_u = ErrorStream(sigma_u if model == "sensor" else 0.0, "gaussian", seed,
                                   width=channels, stream=STREAMS["noise_u"])
        self.noise_i = ErrorStream(sigma_i if model == "sensor" else 0.0, "gaussian", seed,
                                   width=channels, stream=STREAMS["noise_i"])
        self._hist: deque = deque(maxlen=self.window)

    def measure(self, u: np.ndarray, i: np.ndarray) -> tuple[float, float, float]:
        if self.model == "sensor":
            u = quantise(u + self.noise_u.draw(), self.lsb_u)
            i = quantise(i + self.noise_i.draw(), self.lsb_i)
        P_z, P_elec, P_R = lift_power(u, i, self.R_hat)
        if self.model == "paper":
            P_z *= 1.0 + float(self.rel.draw()[0])
        if self.window > 1:
            self._hist.append((P_z, P_elec, P_R))
            n = len(self._hist)
            P_z, P_elec, P_R = (sum(col) / n for col in zip(*self._hist, strict=True))
        return P_z, P_elec, P_R
