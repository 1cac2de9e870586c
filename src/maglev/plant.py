"""The electromechanical plant: current amplifier, coils and mover, over one sample.

Ideal amplifier (the paper's model, the default): i = i_cmd (1 + eps), eps zero-mean random,
drawn every sample (one value for all coils: the paper's "levitation force output error";
or one per coil). The currents are held over the sample; the coil terminal voltages at the
end of the sample are
    u = R i + L (i - i_prev) / h + e,   e = Gamma(q)^T twist (back-EMF),
the inductive term being the average L di/dt of a change slewed over one sample (L = 0 in
the paper, and by default; with the mutual inductances M_adjacent, M_outer of a unit the
term is Lm (i - i_prev) / h with Lm the mover's inductance matrix, which with M_units also
holds the coupling between units, electrics.unit_coupling).

Current loop (amplifier = "current_loop", electrics.CurrentLoop): the sample is cut into
n = round(h loop_rate) loop periods dt; in each, the PI sets u from the current sensed at
its start, the coils' R-L follow by the trapezoidal rule with e taken at the period's start,
and the mover is stepped over dt with the period's mean current i_m held. The outputs are
the current at the end of the sample and the voltage of the last period, which satisfy
u = R i_m + Lm di/dt + e of that period exactly.

Options (thermal.py): R(T) per coil with a lumped thermal model, heated by the Joule energy
of each sample; K_f(T_magnet) applied as a scale s on the currents the field sees and on
the back-EMF. Every option off (the defaults) runs the paper's arithmetic unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import domain, thermal
from .dynamics import Body, Mover
from .electrics import (
    AMPLIFIERS,
    CurrentLoop,
    check_mover_inductance,
    inductance_matrix,
    unit_coupling,
)
from .fixedla import dot, mat_vec, vec_mat
from .limits import U_MAX
from .noise import STREAMS, ErrorStream
from .params import MotorParams


@dataclass(frozen=True)
class LoopOptions:
    """The current-loop amplifier's parameters (electrics.CurrentLoop)."""

    loop_rate: float = 100e3        # [Hz] PI update rate
    bandwidth: float = 2e3          # [Hz] closed-loop bandwidth
    U_max: float = U_MAX            # [V] supply voltage limit (limits.py: i_max from it)
    gain_err: float = 0.0           # standard deviation of the sensor's relative gain error
    offset_err: float = 0.0         # [A] standard deviation of the sensor's offset
    noise_rms: float = 0.0          # [A] rms of the sensor noise
    noise_bandwidth: float = 20e3   # [Hz] bandwidth of the sensor noise


@dataclass(frozen=True)
class ThermalOptions:
    """Coil and magnet temperatures (thermal.py); the defaults leave R and K_f as given."""

    enabled: bool = False                   # the coils' thermal model runs
    alpha_R: float = thermal.ALPHA_CU       # [1/K]
    T_coil0: float = thermal.T_REF          # [K] initial coil temperature
    T_mover: float = thermal.T_REF          # [K] the mover body the coils cool to
    # estimates (thermal.py), rounded so that every tool writes and reads the same start value
    C_th: float = round(thermal.heat_capacity(MotorParams()), 2)        # [J/K] 21.43
    R_th: float = round(thermal.thermal_resistance(MotorParams()), 3)   # [K/W] 1.6
    beta_Kf: float = thermal.BETA_NDFEB     # [1/K]
    T_magnet0: float = thermal.T_REF        # [K] magnet temperature at t = 0
    T_magnet_ref: float = thermal.T_REF     # [K] where K_f = K_f0
    T_magnet_drift: float = 0.0             # [K/s]


# a communication step within this fraction above k h_max still takes k internal steps (a
# host's step computed as a difference of times may exceed h_max by a few ulps)
H_MAX_SLACK = 1e-9


# more internal steps (or loop periods) than this in one communication step are refused
MAX_INTERNAL_STEPS = 1e9


def internal_steps(h: float, h_max: float) -> int:
    """How many equal internal steps of at most h_max integrate a step h (at least one)."""
    return max(1, math.ceil(h / h_max * (1.0 - H_MAX_SLACK)))


class Plant:
    def __init__(self, params: MotorParams, body: Body, q0, n_sub: int = 1,
                 inductance: float = 0.0, amp_err: float = 0.0, amp_dist: str = "uniform",
                 amp_per_coil: bool = False, seed: int = 0, amplifier: str = "ideal",
                 M_adjacent: float = 0.0, M_outer: float = 0.0,
                 loop: LoopOptions = LoopOptions(), temps: ThermalOptions = ThermalOptions(),
                 M_units: bool = False, h_max: float = math.inf):
        if not (np.isfinite(inductance) and inductance >= 0):
            raise ValueError(f"parameter L_coil = {inductance!r} must be a finite number >= 0")
        if amplifier not in AMPLIFIERS:
            raise ValueError(f"parameter amplifier = {amplifier!r} must be one of "
                             f"{', '.join(AMPLIFIERS)}")
        t = temps
        thermal.check_thermal_options(t.alpha_R, t.T_coil0, t.T_mover, t.C_th, t.R_th,
                                      t.beta_Kf, t.T_magnet0, t.T_magnet_ref, t.T_magnet_drift)
        if not h_max > 0:
            raise ValueError(f"parameter h_max = {h_max!r} must be a number > 0 (the longest "
                             "internal step)")
        self.params = params
        self.h_max = float(h_max)
        self.mover = Mover(params, body, q0, n_sub=n_sub)
        self.L = float(inductance)
        self.amp = ErrorStream(amp_err, amp_dist, seed, width=12 if amp_per_coil else 1,
                               stream=STREAMS["amplifier"])
        self.temps = t
        self.T = np.full(12, float(t.T_coil0))
        # R(T) applies when the coils heat or start away from 20 degC; else R as given
        self.R_of_T = t.enabled or t.T_coil0 != thermal.T_REF
        self.R = thermal.resistance(params.R, t.alpha_R, self.T) if self.R_of_T else params.R
        self.scaled = t.beta_Kf != 0 and (t.T_magnet0 != t.T_magnet_ref
                                          or t.T_magnet_drift != 0)
        self.time = 0.0
        self._touchdowns0 = 0        # the mover's touchdown count at the step's start
        self.s = self._kf_scale()
        if M_units and not self.L > 0:
            raise ValueError("parameter M_units = true needs L_coil > 0 (the coupling between "
                             "units is part of the coils' inductance)")
        coupling = unit_coupling(params) if M_units else None
        self.coupled = M_adjacent != 0 or M_outer != 0 or bool(M_units)
        self.loop = None
        if amplifier == "current_loop":
            self.loop = CurrentLoop(self.L, params.R, M_adjacent, M_outer, loop.loop_rate,
                                    loop.bandwidth, loop.U_max, loop.gain_err, loop.offset_err,
                                    loop.noise_rms, loop.noise_bandwidth, seed, coupling)
        elif self.coupled:
            self.Lm = inductance_matrix(self.L, M_adjacent, M_outer, coupling)
            if coupling is not None:
                check_mover_inductance(self.Lm.tolist())
        self.energy = np.zeros(4)     # current loop: supply, resistive, mechanical [J]; dt sum
        self.i = np.zeros(12)
        self.u = np.zeros(12)
        self.wrench = np.zeros(6)
        self._update_outputs(np.zeros(12), 1.0)
        self._footprint = body.corners()
        self._coils = domain.coil_outline(params)
        self._below = domain.below_tolerance(params)
        self._z_max = domain.z_max(params)
        if not self.mover.rotating:     # the attitude is held: the drops are constants
            roll, pitch = float(self.mover.q[3]), float(self.mover.q[4])
            self._drops = (domain.drop(roll, pitch, self._footprint),
                           domain.drop(roll, pitch, self._coils))

    def _kf_scale(self) -> float:
        if not self.scaled:
            return 1.0
        t = self.temps
        return thermal.kf_scale(t.beta_Kf, t.T_magnet0 + t.T_magnet_drift * self.time,
                                t.T_magnet_ref)

    @property
    def T_magnet(self) -> float:
        t = self.temps
        return t.T_magnet0 + t.T_magnet_drift * self.time

    @property
    def contact(self) -> bool:
        """The `contact` output: the mover rests on the stator at the step's end or touched
        it during the step, so that a touchdown between two samples shows at the sample
        whose v_impact records it (a bounce, or a lift-off within the step)."""
        return self.mover.contact or self.mover.touchdowns != self._touchdowns0

    def step(self, i_cmd, h: float) -> None:
        """One sample of length h: the amplifier's error drawn once and the currents held
        over it; the mover, the coil temperatures and the magnet's K_f scale advanced in
        internal steps of at most h_max, so that n steps of h equal one of n h."""
        self._touchdowns0 = self.mover.touchdowns
        if self.loop is not None:
            self._step_loop(np.asarray(i_cmd, float), h)
            return
        i_prev = self.i
        self.i = np.asarray(i_cmd, float) * (1.0 + self.amp.draw())
        n = internal_steps(h, self.h_max)
        hs = h / n
        for k in range(n):
            self.mover.step(self.s * self.i if self.scaled else self.i, hs)
            if k == n - 1:      # the outputs before the last heating, as n samples of hs
                self._update_outputs(i_prev, h)
            if self.temps.enabled:
                self._heat(self.R * self.i * self.i, hs)
            self._advance(hs)

    def step_error(self, h: float) -> str | None:
        """Why a communication step h is refused (more than MAX_INTERNAL_STEPS internal steps
        or loop periods), or None."""
        if h / self.h_max > MAX_INTERNAL_STEPS:
            return (f"communication step {h!r} s would take more than 1e9 internal steps of "
                    f"h_max = {self.h_max!r} s")
        if self.loop is not None and h * self.loop.loop_rate > MAX_INTERNAL_STEPS:
            return (f"communication step {h!r} s would take more than 1e9 current-loop "
                    f"periods (loop_rate = {self.loop.loop_rate!r} Hz)")
        return None

    def _advance(self, h):
        self.time += h
        if self.scaled:
            self.s = self._kf_scale()

    def _step_mover(self, currents, h):
        """The mover over h in internal steps of at most h_max."""
        n = internal_steps(h, self.h_max)
        for _ in range(n):
            self.mover.step(currents, h / n)

    def domain_error(self) -> str | None:
        """Why the state has left the model's valid domain (domain.py), or None."""
        mv = self.mover
        if not mv.rotating:             # the paper's case: a few float comparisons
            q, qd = mv.q, mv.qd
            z = float(q[2])
            if (math.isfinite(float(q[0] + q[1] + qd[0] + qd[1] + qd[2]) + z)
                    and z - self._drops[0] >= -self._below
                    and z - self._drops[1] >= -self._below and z <= self._z_max):
                return None
        return domain.state_error(self.params, mv.q, mv.twist(), self._footprint, self._coils)

    def _heat(self, P, h):
        t = self.temps
        self.T = thermal.thermal_step(self.T, P, t.T_mover, t.C_th, t.R_th, h)
        self.R = thermal.resistance(self.params.R, t.alpha_R, self.T)

    def _emf(self):
        mv = self.mover
        gamma = mv.model.matrix(mv.q)
        emf = vec_mat(mv.twist(), gamma)
        return gamma, (self.s * emf if self.scaled else emf)

    def _step_loop(self, i_cmd, h):
        """The sample in loop periods dt; each period as one sample of dt (heating, K_f
        scale), so that a sample of n periods equals n samples of one period."""
        loop = self.loop
        n = loop.substeps(h)
        dt = h / n
        R_nominal = np.full(12, self.params.R)
        for k in range(n):
            R = self.R if self.R_of_T else R_nominal
            _, emf = self._emf()
            u = loop.control(i_cmd, dt)
            i_m = loop.coil_step(u, emf, dt, R)
            joule = R * i_m * i_m * dt          # the period's Joule energy per coil
            ul, il = u.tolist(), i_m.tolist()
            self.energy += [dt * dot(ul, il), dt * dot(R.tolist(), (i_m * i_m).tolist()),
                            dt * dot(emf.tolist(), il), dt]
            self._step_mover(self.s * i_m if self.scaled else i_m, dt)
            if k == n - 1:
                self.i = loop.i.copy()
                self.u = loop.u.copy()
                gamma, _ = self._emf()
                self.wrench = mat_vec(gamma, self.s * self.i if self.scaled else self.i)
            if self.temps.enabled:
                self._heat(joule / dt, dt)
            self._advance(dt)

    def _update_outputs(self, i_prev, h):
        self.wrench, emf = self.mover.coil_outputs()
        if self.scaled:
            emf = self.s * emf
        u = self.R * self.i + emf
        if self.coupled and self.loop is None:
            u += mat_vec(self.Lm, self.i - i_prev) / h   # zeros off the unit: no change
        elif self.L:
            u += self.L * (self.i - i_prev) / h
        self.u = u
