"""Mechanical output power from coil terminal quantities (Eqs 20-25) and its error models.

P_z = sum over the A and C coils of (u_j i_j - R_hat i_j^2) = F_z v_z when R_hat = R and
the inductance is zero: the back-EMF power of the lift coils. With the estimator's own
inductance L_hat > 0 (an option, 0 by default) the inductive power is taken off as well:
P_z = sum (u_j i_j - R_hat i_j^2 - L_hat i_j di_j/dt), di/dt from successive measured
currents.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from .fixedla import dot
from .noise import STREAMS, ErrorStream
from .params import PAPER_SCENARIO

ERROR_MODELS = ("none", "paper", "sensor", "adc")
ADC_BITS_MAX = 32          # codes stay exact integers in a double far beyond this
ADC_SAMPLES_MAX = 1024     # the native flavour's loop per sample stays short
# The sensing options' defaults (models/interface.py reads them): no inductance term, and an
# ADC (used by error_model "adc" only) of 16 bits on +-25 V and +-5 A (the paper's hover
# needs |u| < 10 V, |i| < 3.6 A per coil), noise-free, one sample per control period.
SENSING = {"L_hat": 0.0, "adc_bits_u": 16, "adc_bits_i": 16, "adc_fs_u": 25.0,
           "adc_fs_i": 5.0, "adc_noise_u": 0.0, "adc_noise_i": 0.0, "adc_samples": 1}


# The reading offsets' defaults (none): each u and i channel's constant offset, uniform on
# +-offset_u, +-offset_i, drawn once per channel from the seed, and offset_u_common on every
# u channel (the estimator's, and the plant's u and i_meas outputs: reading_offsets).
OFFSETS = {"offset_u": 0.0, "offset_i": 0.0, "offset_u_common": 0.0}


def reading_offsets(n: int, offset_u: float, offset_i: float, offset_u_common: float,
                    seed: int, stream: int) -> tuple[list[float], list[float]] | None:
    """Constant offsets of n u and n i readings: offset_u (2 r_j - 1) + offset_u_common on
    u_j and offset_i (2 r_{n+j} - 1) on i_j, the r one draw of 2 n uniforms of the stream
    (u channels first); None when all three are 0 (the readings stay untouched)."""
    for name, v in (("offset_u", offset_u), ("offset_i", offset_i)):
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"parameter {name} = {v!r} must be a finite number >= 0")
    if not np.isfinite(offset_u_common):
        raise ValueError(f"parameter offset_u_common = {offset_u_common!r} is not a finite "
                         "number")
    if offset_u == 0.0 and offset_i == 0.0 and offset_u_common == 0.0:
        return None
    r = ErrorStream(1.0, "uniform", seed, width=2 * n, stream=stream).draw().tolist()
    return ([offset_u * r[j] + offset_u_common for j in range(n)],
            [offset_i * r[n + j] for j in range(n)])


def lift_power(u: np.ndarray, i: np.ndarray, R_hat: float) -> tuple[float, float, float]:
    """(P_z, P_elec, P_R) [W] for voltages u and currents i of the A and C coils."""
    u, i = np.asarray(u, float).tolist(), np.asarray(i, float).tolist()
    P_elec = dot(u, i)
    P_R = R_hat * dot(i, i)
    return P_elec - P_R, P_elec, P_R


def inductive_power(i: np.ndarray, i_prev: np.ndarray, h: float) -> float:
    """sum_j i_j (i_j - i_prev_j) / h [W/H]: the inductive power per henry, di/dt as the
    difference of successive currents over the sample period h (summed in channel order,
    as the C mirror does)."""
    s = 0.0
    for t in (i * ((i - i_prev) / h)).tolist():
        s += t
    return s


def quantise(x: np.ndarray, lsb: float) -> np.ndarray:
    """ADC quantisation to multiples of lsb (0: none)."""
    return x if lsb <= 0 else np.round(x / lsb) * lsb


def adc_lsb(bits: int, full_scale: float) -> float:
    """Step of a bipolar ADC of `bits` bits on [-full_scale, full_scale): 2 FS / 2^bits."""
    return 2.0 * full_scale / 2.0**bits


def adc_convert(x: np.ndarray, lsb: float, bits: int) -> np.ndarray:
    """What a bipolar two's-complement ADC reads: the nearest code (ties to even), clipped to
    the codes -2^(bits-1) .. 2^(bits-1) - 1, times lsb; so the reading lies in
    [-FS, FS - lsb]."""
    top = 2.0 ** (bits - 1)
    return np.clip(np.rint(x / lsb), -top, top - 1.0) * lsb


class Adc:
    """One ADC per channel group: each control period it takes `samples` conversions of the
    held input x, each with white gaussian input noise of `noise_lsb` LSB rms, and returns
    their mean. The noise is drawn sample after sample, `width` channels per draw."""

    def __init__(self, bits: int, full_scale: float, noise_lsb: float, samples: int,
                 seed: int, stream: int, width: int):
        self.bits, self.samples = int(bits), int(samples)
        self.lsb = adc_lsb(self.bits, full_scale)
        self.noise = ErrorStream(noise_lsb * self.lsb, "gaussian", seed, width=width,
                                 stream=stream)

    def read(self, x: np.ndarray) -> np.ndarray:
        s = adc_convert(x + self.noise.draw(), self.lsb, self.bits)
        for _ in range(1, self.samples):
            s = s + adc_convert(x + self.noise.draw(), self.lsb, self.bits)
        return s / self.samples


def check_sensing(s: dict) -> None:
    """Refuse bad sensing options with "parameter X = v must be ..." (the C mirror checks
    in the same order)."""
    for name in ("L_hat", "adc_noise_u", "adc_noise_i"):
        v = s[name]
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"parameter {name} = {v!r} must be a finite number >= 0")
    for name in ("adc_fs_u", "adc_fs_i", "dt"):
        v = s[name]
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"parameter {name} = {v!r} must be a finite number > 0")
    for name, hi in (("adc_bits_u", ADC_BITS_MAX), ("adc_bits_i", ADC_BITS_MAX),
                     ("adc_samples", ADC_SAMPLES_MAX)):
        v = s[name]
        if not (np.isfinite(v) and v == int(v) and 1 <= v <= hi):
            raise ValueError(f"parameter {name} = {v!r} must be an integer in [1, {hi}]")


class PowerMeter:
    """The estimator's measurement chain: error model, optional inductive term, then an
    optional moving average.

    offset_u, offset_i, offset_u_common: constant reading offsets added to u and i first
            (reading_offsets; 0: none);
    paper:  P_z (1 + eps), eps uniform on +-power_err, drawn every sample;
    sensor: u + N(0, sigma_u), i + N(0, sigma_i) per channel, then ADC quantisation;
    adc:    u and i as read by an ADC each (bits, full scale, noise in LSB rms, adc_samples
            conversions of the held value averaged per sample; see Adc);
    none:   exact.
    L_hat > 0 subtracts L_hat sum i di/dt (measured currents, di/dt over the sample period
    h given to measure, `dt` when none is; 0 at the first sample).
    """

    def __init__(self, R_hat: float, model: str = "paper",
                 power_err: float = PAPER_SCENARIO.power_err,
                 sigma_u: float = 0.0, sigma_i: float = 0.0, lsb_u: float = 0.0,
                 lsb_i: float = 0.0, window: int = 1, seed: int = 0, channels: int = 6, *,
                 L_hat: float = SENSING["L_hat"], adc_bits_u: int = SENSING["adc_bits_u"],
                 adc_bits_i: int = SENSING["adc_bits_i"], adc_fs_u: float = SENSING["adc_fs_u"],
                 adc_fs_i: float = SENSING["adc_fs_i"],
                 adc_noise_u: float = SENSING["adc_noise_u"],
                 adc_noise_i: float = SENSING["adc_noise_i"],
                 adc_samples: int = SENSING["adc_samples"], dt: float = PAPER_SCENARIO.dt,
                 offset_u: float = OFFSETS["offset_u"], offset_i: float = OFFSETS["offset_i"],
                 offset_u_common: float = OFFSETS["offset_u_common"]):
        if model not in ERROR_MODELS:
            raise ValueError(f"error model {model!r} is not one of {', '.join(ERROR_MODELS)}")
        for name, v in (("R_hat", R_hat), ("power_err", power_err), ("sigma_u", sigma_u),
                        ("sigma_i", sigma_i), ("lsb_u", lsb_u), ("lsb_i", lsb_i)):
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"parameter {name} = {v!r} must be a finite number >= 0")
        if window < 1:
            raise ValueError(f"parameter window = {window!r} must be >= 1")
        check_sensing({"L_hat": L_hat, "adc_bits_u": adc_bits_u,
                              "adc_bits_i": adc_bits_i, "adc_fs_u": adc_fs_u,
                              "adc_fs_i": adc_fs_i, "adc_noise_u": adc_noise_u,
                              "adc_noise_i": adc_noise_i, "adc_samples": adc_samples,
                              "dt": dt})
        self.offsets = reading_offsets(channels, offset_u, offset_i, offset_u_common, seed,
                                       STREAMS["power_offset"])
        self.R_hat, self.model, self.window = R_hat, model, int(window)
        self.lsb_u, self.lsb_i = lsb_u, lsb_i
        self.L_hat, self.dt = float(L_hat), float(dt)
        self.rel = ErrorStream(power_err if model == "paper" else 0.0, "uniform", seed,
                               stream=STREAMS["power"])
        self.noise_u = ErrorStream(sigma_u if model == "sensor" else 0.0, "gaussian", seed,
                                   width=channels, stream=STREAMS["noise_u"])
        self.noise_i = ErrorStream(sigma_i if model == "sensor" else 0.0, "gaussian", seed,
                                   width=channels, stream=STREAMS["noise_i"])
        if model == "adc":
            self.adc_u = Adc(adc_bits_u, adc_fs_u, adc_noise_u, adc_samples, seed,
                             STREAMS["adc_u"], channels)
            self.adc_i = Adc(adc_bits_i, adc_fs_i, adc_noise_i, adc_samples, seed,
                             STREAMS["adc_i"], channels)
        self._i_prev: np.ndarray | None = None
        self._hist: deque = deque(maxlen=self.window)

    def measure(self, u: np.ndarray, i: np.ndarray,
                h: float | None = None) -> tuple[float, float, float]:
        if self.offsets is not None:
            u = np.asarray(u, dtype=float) + self.offsets[0]
            i = np.asarray(i, dtype=float) + self.offsets[1]
        if self.model == "sensor":
            u = quantise(u + self.noise_u.draw(), self.lsb_u)
            i = quantise(i + self.noise_i.draw(), self.lsb_i)
        elif self.model == "adc":
            u = self.adc_u.read(u)
            i = self.adc_i.read(i)
        P_z, P_elec, P_R = lift_power(u, i, self.R_hat)
        if self.L_hat:
            if self._i_prev is not None:   # the first sample has no di/dt: 0
                P_z = P_z - self.L_hat * inductive_power(i, self._i_prev,
                                                         self.dt if h is None else h)
            self._i_prev = np.array(i, dtype=float)
        if self.model == "paper":
            P_z *= 1.0 + float(self.rel.draw()[0])
        if self.window > 1:
            self._hist.append((P_z, P_elec, P_R))
            n = len(self._hist)
            P_z, P_elec, P_R = (sum(col) / n for col in zip(*self._hist, strict=True))
        return P_z, P_elec, P_R
