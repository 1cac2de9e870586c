"""Takeoff/landing logic as pure state machines: the paper's false air-gap strategy and the
naive desired-gap baseline of Fig 3.

Each call to `update(t, P_z, levitate)` samples the inputs at time t and returns the mode
that holds over the next sample; `currents()` gives the 12 coil currents for it. A command
is taken only in a resting mode (landed, hovering): a rise or descent, once begun, ends by
the window rule before the next command is obeyed.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .commutation import coil_currents
from .limits import I_MAX, check_limit, limit_command
from .params import PAPER_SCENARIO
from .strategy import Plan, Violation, check_conditions, plan, power_accuracy

LANDED, RISING, HOVERING, DESCENDING = 0, 1, 2, 3
MODE_NAMES = {LANDED: "landed", RISING: "rising", HOVERING: "hovering", DESCENDING: "descending"}


class Commutation(NamedTuple):
    """What the current distribution needs: Eqs (1)-(4)."""

    tau: float
    K_f0: float
    K2: float
    K3: float
    x_hat: float
    y_hat: float

    def currents(self, F_z: float, z_hat: float) -> np.ndarray:
        return coil_currents(F_z, z_hat, self.x_hat, self.y_hat, self.tau, self.K_f0,
                             self.K2, self.K3)


def _limited(currents: dict, F_z: float, i_max: float):
    """Each mode's currents limited to +-i_max (limits.py): (currents, forces, saturated)
    by mode; the landed mode has none."""
    force, sat = {LANDED: 0.0}, {LANDED: False}
    for mode, i in list(currents.items()):
        if mode != LANDED:
            lim, force[mode], sat[mode] = limit_command(i, F_z, i_max)
            currents[mode] = np.asarray(lim, float)
    return currents, force, sat


def _positive(**values):
    for name, v in values.items():
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"parameter {name} = {v!r} must be a finite number > 0")


class FalseGapLogic:
    """Section 3 of the paper.

    landed --levitate--> rising (z_cf current) --window rule--> hovering (z_ce current)
    hovering --not levitate--> descending (z_cf current) --window rule--> landed (no current)
    Window rule: t_since_start in [t_run - dT, t_run + dT] and |P_z| <= P_zmin, or
    t_since_start >= t_run + dT.
    """

    def __init__(self, z_ce: float, P_zmin: float, dT_frac: float, m: float, g: float,
                 com: Commutation, t_c: float = PAPER_SCENARIO.t_c,
                 power_err: float = PAPER_SCENARIO.power_err, i_max: float = I_MAX):
        _positive(z_ce=z_ce, P_zmin=P_zmin, dT_frac=dT_frac, m=m, g=g, tau=com.tau)
        for name, v in (("t_c", t_c), ("power_err", power_err)):
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"parameter {name} = {v!r} must be a finite number >= 0")
        if not (math.isfinite(com.K_f0) and com.K_f0 != 0):
            raise ValueError(f"parameter K_f0 = {com.K_f0!r} must be finite and non-zero")
        if not (math.isfinite(com.K3) and com.K3 != 0):
            raise ValueError(f"parameter K3 = {com.K3!r} must be finite and non-zero")
        self.z_ce, self.P_zmin, self.m, self.g = z_ce, P_zmin, m, g
        self.plan: Plan = plan(z_ce, dT_frac, com.tau, m, g)
        self.P_zt = power_accuracy(power_err, self.plan.P_zmax)
        self.violations: list[Violation] = check_conditions(
            self.plan.t_run, self.plan.dT, t_c, self.P_zt, P_zmin, self.plan.P_zmax)
        self.F_z = m * g
        self._i = {LANDED: np.zeros(12),
                   RISING: com.currents(self.F_z, self.plan.z_cf),
                   HOVERING: com.currents(self.F_z, z_ce)}
        self._i[DESCENDING] = self._i[RISING]
        check_limit(i_max)
        self._i, self._F, self._sat = _limited(self._i, self.F_z, i_max)
        self.reset()

    def reset(self):
        self.mode = LANDED
        self.t_start = 0.0

    def _switch_now(self, t: float, P_z: float) -> bool:
        s = t - self.t_start
        p = self.plan
        return s >= p.t_run + p.dT or (s >= p.t_run - p.dT and abs(P_z) <= self.P_zmin)

    def update(self, t: float, P_z: float, levitate: bool) -> int:
        mode = self.mode
        if mode == LANDED and levitate:
            self.mode, self.t_start = RISING, t
        elif mode == HOVERING and not levitate:
            self.mode, self.t_start = DESCENDING, t
        elif mode == RISING and self._switch_now(t, P_z):
            self.mode = HOVERING
        elif mode == DESCENDING and self._switch_now(t, P_z):
            self.mode = LANDED
        return self.mode

    def currents(self) -> np.ndarray:
        return self._i[self.mode]

    def force_command(self) -> float:
        return self._F[self.mode]

    def saturated(self) -> bool:
        return self._sat[self.mode]


class DesiredGapLogic:
    """The naive baseline (Fig 3): the z_ce current while `levitate`, none otherwise.

    Its modes are landed (no current) and hovering (the z_ce current: what it believes).
    """

    def __init__(self, z_ce: float, m: float, g: float, com: Commutation,
                 i_max: float = I_MAX):
        _positive(z_ce=z_ce, m=m, g=g, tau=com.tau)
        if not (math.isfinite(com.K_f0) and com.K_f0 != 0):
            raise ValueError(f"parameter K_f0 = {com.K_f0!r} must be finite and non-zero")
        check_limit(i_max)
        self.z_ce, self.F_z = z_ce, m * g
        self._i, self._F, self._sat = _limited(
            {LANDED: np.zeros(12), HOVERING: com.currents(self.F_z, z_ce)}, self.F_z, i_max)
        self.violations: list[Violation] = []
        self.reset()

    def reset(self):
        self.mode = LANDED

    def update(self, t: float, P_z: float, levitate: bool) -> int:
        self.mode = HOVERING if levitate else LANDED
        return self.mode

    def currents(self) -> np.ndarray:
        return self._i[self.mode]

    def force_command(self) -> float:
        return self._F[self.mode]

    def saturated(self) -> bool:
        return self._sat[self.mode]
