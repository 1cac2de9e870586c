"""The plant as a Model Exchange system (the C mirror: models/native/src/plant_me.c).

The co-simulation plant (plant.py) integrates itself; here a host's ODE solver does, and
this module gives it what the plant's own RK4 evaluates, nothing else:

continuous states x (N_STATES = 36): q (6), qd (6) (generalised velocities, dq/dt), the
    coil temperatures T (12), the coil currents i (12; states with amplifier =
    "current_loop", else held at 0: the ideal amplifier imposes i). Held DOFs, T while the
    thermal model is off and the currents of the ideal amplifier have zero derivatives.
derivatives: Mover.derivative (the accelerations of the RK4 stages) with the currents the
    field sees, s(t) i; dT/dt = thermal_rate with P = R(T) i^2 (thermal.py); with the current
    loop di/dt = electrics.current_rate: Lm^-1 (u - s e - R(T) i), e = Gamma(q)^T twist, the
    coils' R-L equation that the CS plant's CurrentLoop.coil_step integrates over a loop
    period by the trapezoidal rule (with e held at the period's start).
discrete states, changed at time events t = k period only:
    ideal amplifier: its error eps (i = i_cmd (1 + eps)), redrawn from the plant's error
        stream every period = `sample` seconds (the k-th draw as the CS plant's k-th doStep
        of that length; no time events when amp_err = 0);
    current loop: the PI's voltage u, held over a period of 1/loop_rate, its integrator and
        the sensor noise: CurrentLoop.control at every event from the current sensed there
        (the CS plant's calls, in its order: the k-th event is its k-th loop period);
    and `resting` (the mover on the stator, z held), the last touchdown's speed v_impact.
event indicators (N_INDICATORS = 2): the gap z - z_floor while flying (a touchdown is its
    crossing to <= 0), m g - F_z while resting (a lift-off is its crossing to < 0); the
    indicator of the other mode is held at 1.
events: at a touchdown the CS plant's impact law (dynamics.Mover._substep): v_impact = |v_z|,
    z = z_floor, v_z = -e v_z if that exceeds REST_SPEED, else resting; a root with v_z > 0
    (a bounce lower than the solver resolves, whose root it finds again at once) rests, as
    the CS plant's grazing touchdown does; a resting mover lifts off when F_z > m g, as the
    CS plant checks at each substep's start.

What the CS plant has and this does not (refused by `support_error`, which says why):
L_coil / M_* > 0 with the ideal amplifier (its currents are imposed: the inductance only adds
the sample average L (i - i_prev) / h to u, which has no sample here), the mass-properties
and friction models (Mover.derivative has no right-hand side for them: their contact is a
complementarity problem over the feet, and friction sticks and slips, modes that live in the
mover's substep passes and would need an event indicator per foot and per slip direction).
"""

from __future__ import annotations

import math

import numpy as np

from . import thermal
from .dynamics import REST_SPEED
from .electrics import current_rate
from .plant import Plant

N_STATES = 36
N_INDICATORS = 2
UNARMED = 1.0      # the indicator of the mode the mover is not in
# a host at an event within this fraction of the period before the draw's time is at it (its
# time is a sum of steps, the draw's k period)
SAMPLE_SLACK = 1e-6


def support_error(plant: Plant) -> str | None:
    """Why this plant cannot run as Model Exchange, or None."""
    mv = plant.mover
    if plant.loop is None and (plant.L != 0.0 or plant.coupled):
        return ("L_coil, M_adjacent, M_outer and M_units must be 0 with amplifier = 'ideal' "
                "in Model Exchange (the ideal amplifier imposes the currents: their inductive "
                "voltage is the co-simulation plant's sample average); amplifier = "
                "'current_loop' has the coil currents as states")
    if mv.mass or mv.friction:
        return ("the mass-properties (com, foot) and friction (mu_static) options are "
                "co-simulation only (their contact over the feet and stick-slip friction are "
                "modes of the mover's substep, with no plain right-hand side)")
    return None


class PlantME:
    """One plant's Model Exchange state. `plant` is built as for the CS plant (its checks,
    its initial pose, its error streams); `sample` [s] is the ideal amplifier error's
    period (the current loop's is 1/loop_rate)."""

    def __init__(self, plant: Plant, sample: float):
        why = support_error(plant)
        if why:
            raise ValueError(why)
        if not (math.isfinite(sample) and sample > 0):
            raise ValueError(f"parameter amp_sample = {sample!r} must be a finite number > 0")
        self.plant, self.sample = plant, float(sample)
        mv = plant.mover
        self.loop = plant.loop
        self.period = 1.0 / self.loop.loop_rate if self.loop is not None else self.sample
        self._Linv = self.loop.inductance_inverse() if self.loop is not None else None
        self.u = [0.0] * 12          # the PI's voltage over the period (current loop)
        self.x = [*mv.q.tolist(), *mv.qd.tolist(), *plant.T.tolist(), *([0.0] * 12)]
        self.time = 0.0
        self.i_cmd = [0.0] * 12
        self.eps = [0.0] * plant.amp.width
        self.k_sample = 0            # time events so far
        self.resting = bool(mv.contact)
        self.v_impact = 0.0
        self.touchdowns = 0
        self._held = None            # the currents Mover.hold_currents was given

    # --- the continuous part --------------------------------------------------------------
    def currents(self) -> list[float]:
        """The coil currents (the `i` outputs): the states with the current loop, else the
        ideal amplifier's i = i_cmd (1 + eps)."""
        if self.loop is not None:
            return self.x[24:]
        e = self.eps
        return [c * (1.0 + e[j if len(e) > 1 else 0]) for j, c in enumerate(self.i_cmd)]

    def _scale(self) -> float:
        """s(t), the K_f scale of the magnet's temperature (1 unless scaled)."""
        pl = self.plant
        if not pl.scaled:
            return 1.0
        t = pl.temps
        return thermal.kf_scale(t.beta_Kf, t.T_magnet0 + t.T_magnet_drift * self.time,
                                t.T_magnet_ref)

    def _hold(self) -> None:
        """The mover holds s i (held again only when it changes)."""
        pl, i = self.plant, self.currents()
        cur = [self._scale() * c for c in i] if pl.scaled else i
        if cur != self._held:
            pl.mover.hold_currents(np.array(cur))
            self._held = cur

    def _resistances(self) -> list[float]:
        pl = self.plant
        if not pl.R_of_T:
            return [pl.params.R] * 12
        t = pl.temps
        return [thermal.resistance(pl.params.R, t.alpha_R, T) for T in self.x[12:24]]

    def derivatives(self) -> list[float]:
        """dx/dt at (time, x) with the inputs and discrete states as they are."""
        pl, mv = self.plant, self.plant.mover
        self._hold()
        dx = mv.derivative(self.x[:12], mv.z_free and not self.resting)
        if self.resting:
            dx[2] = 0.0      # z held on the stator (v_z is 0 there)
        if pl.temps.enabled:
            t, i = pl.temps, self.currents()
            R = self._resistances()
            dx += [thermal.thermal_rate(self.x[12 + j], R[j] * i[j] * i[j], t.T_mover, t.C_th,
                                        t.R_th) for j in range(12)]
        else:
            dx += [0.0] * 12
        if self.loop is None:
            return dx + [0.0] * 12
        _, emf = self._coil_outputs()
        return dx + current_rate(self._Linv, self.x[24:], self.u, emf, self._resistances())

    def _coil_outputs(self) -> tuple[list[float], list[float]]:
        """(wrench, s e) at x with the held currents (Mover.coil_outputs, as the CS plant)."""
        pl, mv = self.plant, self.plant.mover
        mv.q, mv.qd = np.array(self.x[:6]), np.array(self.x[6:12])
        wrench, emf = mv.coil_outputs()
        if pl.scaled:
            emf = self._scale() * emf
        return wrench.tolist(), emf.tolist()

    def lift(self) -> float:
        """F_z [N] of the held currents at the pose x."""
        self._hold()
        return float(self.plant.mover.wrench(np.array(self.x[:6]))[2])

    def indicators(self) -> list[float]:
        """[gap while flying, m g - F_z while resting] (UNARMED otherwise)."""
        mv = self.plant.mover
        if not mv.z_free:
            return [UNARMED, UNARMED]
        if self.resting:
            return [UNARMED, mv.body.m * mv.body.g - self.lift()]
        return [self.x[2] - mv.z_floor, UNARMED]

    # --- events ---------------------------------------------------------------------------
    def next_sample(self) -> float | None:
        """The next time event (the current loop's next period, or the ideal amplifier's
        next draw), or None (no errors to draw)."""
        if self.loop is None and not self.plant.amp.size > 0:
            return None
        return self.k_sample * self.period

    def event_update(self) -> bool:
        """The discrete part at an event at `time`; True if x changed (the solver restarts
        from the new x)."""
        pl, mv = self.plant, self.plant.mover
        t_next = self.next_sample()
        while t_next is not None and t_next <= self.time + SAMPLE_SLACK * self.period:
            if self.loop is not None:      # the PI from the current sensed now
                self.loop.i = np.array(self.x[24:])
                self.u = self.loop.control(np.array(self.i_cmd), self.period).tolist()
            else:
                self.eps = pl.amp.draw().tolist()
            self.k_sample += 1
            t_next = self.next_sample()
        x0 = list(self.x)
        if mv.z_free and not self.resting and self.x[2] - mv.z_floor <= 0.0:
            vz = self.x[8]             # touchdown: the CS plant's impact law (v_z > 0: its
            # grazing case, a bounce too low for the solver to resolve: it rests)
            self.v_impact = abs(vz)
            self.touchdowns += 1
            self.x[2] = mv.z_floor
            bounce = -mv.body.restitution * vz
            if bounce > REST_SPEED:
                self.x[8] = bounce
            else:
                self.x[8] = 0.0
                self.resting = True
        if self.resting and self.lift() > mv.body.m * mv.body.g:
            self.resting = False       # lift-off (dynamics.Mover._lift_off)
        return self.x != x0

    # --- outputs --------------------------------------------------------------------------
    def outputs(self) -> dict:
        """pose, twist, u, i, wrench, contact, v_impact, temperatures at (time, x): the CS
        plant's outputs; u = R i + s e with the ideal amplifier (no inductive term: L = 0),
        the PI's voltage held now with the current loop."""
        mv = self.plant.mover
        self._hold()
        wrench, emf = self._coil_outputs()
        i, R = self.currents(), self._resistances()
        u = list(self.u) if self.loop is not None else [R[j] * i[j] + emf[j]
                                                         for j in range(12)]
        return {"pose": list(self.x[:6]), "twist": mv.twist().tolist(), "u": u, "i": list(i),
                "wrench": wrench, "contact": self.resting, "v_impact": self.v_impact,
                "temperatures": list(self.x[12:24])}
