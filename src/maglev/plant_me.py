"""The plant as a Model Exchange system (the C mirror: models/native/src/plant_me.c).

The co-simulation plant (plant.py) integrates itself; here a host's ODE solver does, and
this module gives it what the plant's own RK4 evaluates, nothing else:

continuous states x (N_STATES = 24): q (6), qd (6) (generalised velocities, dq/dt), the
    coil temperatures T (12). Held DOFs, and T while the thermal model is off, have zero
    derivatives.
derivatives: Mover.derivative (the accelerations of the RK4 stages) with the currents the
    field sees, s(t) i; dT/dt = thermal_rate with P = R(T) i^2 (thermal.py).
discrete states: the amplifier's error eps (i = i_cmd (1 + eps)), redrawn from the plant's
    error stream at time events every `sample` seconds (t = k sample, the k-th draw as the
    CS plant's k-th doStep of that length; no time events when amp_err = 0); `resting`
    (the mover on the stator, z held); the last touchdown's speed v_impact.
event indicators (N_INDICATORS = 2): the gap z - z_floor while flying (a touchdown is its
    crossing to <= 0), m g - F_z while resting (a lift-off is its crossing to < 0); the
    indicator of the other mode is held at 1.
events: at a touchdown the CS plant's impact law (dynamics.Mover._substep): v_impact = |v_z|,
    z = z_floor, v_z = -e v_z if that exceeds REST_SPEED, else resting; a root with v_z > 0
    (a bounce lower than the solver resolves, whose root it finds again at once) rests, as
    the CS plant's grazing touchdown does; a resting mover lifts off when F_z > m g, as the
    CS plant checks at each substep's start.

What the CS plant has and this does not (refused by `support_error`): the current loop (a
sampled PI with its own period), L_coil > 0 (imposed currents with an inductive voltage
spread over a sample), the mass-properties and friction models (their contact passes).
"""

from __future__ import annotations

import math

import numpy as np

from . import thermal
from .dynamics import REST_SPEED
from .plant import Plant

N_STATES = 24
N_INDICATORS = 2
UNARMED = 1.0      # the indicator of the mode the mover is not in
# a host at an event within this fraction of the period before the draw's time is at it (its
# time is a sum of steps, the draw's k sample)
SAMPLE_SLACK = 1e-6


def support_error(plant: Plant) -> str | None:
    """Why this plant cannot run as Model Exchange, or None."""
    mv = plant.mover
    if plant.loop is not None:
        return ("amplifier = 'current_loop' is a sampled PI: only the co-simulation plant "
                "has it (Model Exchange: amplifier = 'ideal')")
    if plant.L != 0.0 or plant.coupled:
        return ("L_coil, M_adjacent, M_outer and M_units must be 0 in Model Exchange (the "
                "ideal amplifier imposes the currents; their inductive voltage is a "
                "co-simulation plant's sample average)")
    if mv.mass or mv.friction:
        return ("the mass-properties (com, foot) and friction (mu_static) options are "
                "co-simulation only")
    return None


class PlantME:
    """One plant's Model Exchange state. `plant` is built as for the CS plant (its checks,
    its initial pose, its error stream); `sample` [s] is the amplifier error's period."""

    def __init__(self, plant: Plant, sample: float):
        why = support_error(plant)
        if why:
            raise ValueError(why)
        if not (math.isfinite(sample) and sample > 0):
            raise ValueError(f"parameter amp_sample = {sample!r} must be a finite number > 0")
        self.plant, self.sample = plant, float(sample)
        mv = plant.mover
        self.x = [*mv.q.tolist(), *mv.qd.tolist(), *plant.T.tolist()]
        self.time = 0.0
        self.i_cmd = [0.0] * 12
        self.eps = [0.0] * plant.amp.width
        self.k_sample = 0            # draws so far
        self.resting = bool(mv.contact)
        self.v_impact = 0.0
        self.touchdowns = 0
        self._held = None            # the currents Mover.hold_currents was given

    # --- the continuous part --------------------------------------------------------------
    def currents(self) -> list[float]:
        """i = i_cmd (1 + eps), the amplifier's output (the `i` outputs)."""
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
        return [thermal.resistance(pl.params.R, t.alpha_R, T) for T in self.x[12:]]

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
        return dx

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
        """The next time event (the amplifier's next draw), or None without errors."""
        return self.k_sample * self.sample if self.plant.amp.size > 0 else None

    def event_update(self) -> bool:
        """The discrete part at an event at `time`; True if x changed (the solver restarts
        from the new x)."""
        pl, mv = self.plant, self.plant.mover
        t_next = self.next_sample()
        while t_next is not None and t_next <= self.time + SAMPLE_SLACK * self.sample:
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
        plant's outputs, u = R i + s e (no inductive term: L = 0)."""
        pl, mv = self.plant, self.plant.mover
        self._hold()
        mv.q, mv.qd = np.array(self.x[:6]), np.array(self.x[6:12])
        wrench, emf = mv.coil_outputs()
        s, i, R = self._scale(), self.currents(), self._resistances()
        u = [R[j] * i[j] + (s * emf[j] if pl.scaled else emf[j]) for j in range(12)]
        return {"pose": list(self.x[:6]), "twist": mv.twist().tolist(), "u": u, "i": i,
                "wrench": wrench.tolist(), "contact": self.resting, "v_impact": self.v_impact,
                "temperatures": list(self.x[12:])}
