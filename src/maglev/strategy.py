"""The false air-gap strategy: z_cf (Eq 14), t_run (Eq 15), P_z(z) (Eq 26), P_zmax (Eq 27)
and the four parameter conditions of section 3.

Motion with the current computed for z_hat = z_cf, started at rest: a_z = g (e^{k(z_cf-z)} - 1)
(Eq 9, corrected sign), k = pi/tau. It is undamped and reaches zero speed at z_ce after t_run;
the descent from rest at z_ce reaches z = 0 at rest after the same t_run.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .fixedla import libm


def _check_gap(z_ce: float, tau: float) -> None:
    if not (math.isfinite(z_ce) and z_ce > 0):
        raise ValueError(f"parameter z_ce = {z_ce!r} must be a finite number > 0")
    if not (math.isfinite(tau) and tau > 0):
        raise ValueError(f"parameter tau = {tau!r} must be a finite number > 0")


def false_gap(z_ce: float, tau: float) -> float:
    """z_cf [m], Eq (14): z_cf = (tau/pi) ln(pi z_ce / (tau (1 - e^{-pi z_ce/tau})))."""
    _check_gap(z_ce, tau)
    kz = math.pi * z_ce / tau
    return (tau / math.pi) * math.log(kz / -math.expm1(-kz))


def top_height(z_hat: float, tau: float) -> float:
    """Highest point [m] reached from rest at z = 0 with the current computed for z_hat:
    the root z > 0 of (1/k) e^{k z_hat} (1 - e^{-kz}) = z (Eq 13 read the other way).

    With s = e^{k z_hat}: k z = s + W0(-s e^{-s}) (Lambert W, principal branch).
    For z_hat = z_cf it gives z_ce back; for z_hat = z_ce, the naive peak of Fig 3.
    """
    _check_gap(z_hat, tau)
    k = math.pi / tau
    from scipy.special import lambertw  # here: scipy imports cost a run's start-up

    s = math.exp(k * z_hat)
    return float((s + lambertw(-s * math.exp(-s), 0).real) / k)


def _energy(z, z_ce: float, tau: float):
    """The bracket of Eq (12), v^2 / 2g, with z_cf from Eq (14) substituted exactly.

    Written about whichever end is nearer, so that it keeps its relative accuracy where it
    vanishes (z -> 0 and z -> z_ce). libm's expm1 (maglev.fixedla): the controller's plan
    must not depend on the CPU.
    """
    k = math.pi / tau
    A = z_ce / -math.expm1(-k * z_ce)           # = e^{k z_cf} / k
    z = np.asarray(z, float)
    near_top = A * math.exp(-k * z_ce) * -libm(math.expm1, k * (z_ce - z)) + (z_ce - z)
    near_floor = -A * libm(math.expm1, -k * z) - z
    return np.where(z > z_ce / 2, near_top, near_floor)


def run_time(z_ce: float, tau: float, g: float) -> float:
    """t_run [s], Eq (15): int_0^z_ce dz / sqrt(2 g E(z)), the time from rest at 0 to rest
    at the top z_ce (for any current: pass its top_height as z_ce).

    E vanishes linearly at both ends; z = z_ce (1 - cos th)/2 turns the integrand into the
    smooth sqrt(z (z_ce - z) / (2 g E(z))) on th in [0, pi].
    """
    _check_gap(z_ce, tau)
    if not (math.isfinite(g) and g > 0):
        raise ValueError(f"parameter g = {g!r} must be a finite number > 0")

    def integrand(th):
        z = z_ce * (1 - math.cos(th)) / 2
        zz = z * (z_ce - z)
        return math.sqrt(zz / (2 * g * float(_energy(z, z_ce, tau))))

    from scipy.integrate import quad  # here: scipy imports cost a run's start-up

    val, _ = quad(integrand, 0.0, math.pi, epsabs=0.0, epsrel=1e-12, limit=200)
    return val


def rise_speed(z, z_ce: float, tau: float, g: float):
    """v_z(z) [m/s] while rising with the z_cf current, Eq (12)."""
    return np.sqrt(2 * g * np.maximum(_energy(z, z_ce, tau), 0.0))


def rise_power(z, z_ce: float, tau: float, m: float, g: float, *, z_cf: float | None = None):
    """P_z(z) = F_z v_z [W] while rising, Eq (26): m g e^{k(z_cf - z)} v_z(z).

    z_cf: false_gap(z_ce, tau) when already derived (None: derived here).
    """
    k = math.pi / tau
    z = np.asarray(z, float)
    if z_cf is None:
        z_cf = false_gap(z_ce, tau)
    return m * g * libm(math.exp, k * (z_cf - z)) * rise_speed(z, z_ce, tau, g)


def max_power(z_ce: float, tau: float, m: float, g: float, *,
              z_cf: float | None = None) -> float:
    """P_zmax [W], Eq (27): the power at z = z_cf, where F_z = m g and the speed peaks.

    z_cf: false_gap(z_ce, tau) when already derived (None: derived here).
    """
    if z_cf is None:
        z_cf = false_gap(z_ce, tau)
    return float(rise_power(z_cf, z_ce, tau, m, g, z_cf=z_cf))


class Plan(NamedTuple):
    """What the controller computes at initialisation."""

    z_cf: float
    t_run: float
    dT: float
    P_zmax: float


def plan(z_ce: float, dT_frac: float, tau: float, m: float, g: float) -> Plan:
    """z_cf (derived once), t_run, Delta T = dT_frac t_run and P_zmax."""
    z_cf = false_gap(z_ce, tau)
    t_run = run_time(z_ce, tau, g)
    return Plan(z_cf, t_run, dT_frac * t_run, max_power(z_ce, tau, m, g, z_cf=z_cf))


def power_accuracy(power_err: float, P_zmax: float) -> float:
    """P_zt [W] of condition 3: the absolute accuracy of the measured power near its largest
    value, power_err x P_zmax (power_err the relative power-measurement error)."""
    return power_err * P_zmax


# The zero-power threshold used where condition 3 forbids the paper's 1 mW: with 0.1 % power
# error that is z_ce above 1.14 mm (the 2 and 3 mm gaps of the paper's table and Fig 4).
P_ZMIN_FALLBACK = 5e-3


def zero_power_threshold(P_zmax: float, power_err: float, P_zmin: float,
                         fallback: float = P_ZMIN_FALLBACK) -> float:
    """P_zmin when condition 3 (P_zt < P_zmin) holds with it, else the fallback [W]."""
    return P_zmin if power_accuracy(power_err, P_zmax) < P_zmin else fallback


# "Delta T << t_run" read as Delta T at most a tenth of t_run (the factor of condition 4).
MUCH_SMALLER = 0.1


class Violation(NamedTuple):
    number: int
    condition: str
    values: str

    def __str__(self):
        return f"condition {self.number} ({self.condition}) violated: {self.values}"


def check_conditions(t_run: float, dT: float, t_c: float, P_zt: float, P_zmin: float,
                     P_zmax: float) -> list[Violation]:
    """The four parameter conditions of section 3; returns the violated ones (empty: ok).

    1. Delta T << t_run (here: Delta T <= 0.1 t_run); 2. t_c < 2/5 Delta T;
    3. P_zt < P_zmin (P_zt the absolute power-measurement accuracy); 4. P_zmin < P_zmax/10.
    """
    out = []
    if not dT <= MUCH_SMALLER * t_run:
        out.append(Violation(1, "Delta T << t_run, read as Delta T <= 0.1 t_run",
                             f"Delta T = {dT:.6g} s, t_run = {t_run:.6g} s"))
    if not t_c < 0.4 * dT:
        out.append(Violation(2, "t_c < 2/5 Delta T",
                             f"t_c = {t_c:.6g} s, 2/5 Delta T = {0.4 * dT:.6g} s"))
    if not P_zt < P_zmin:
        out.append(Violation(3, "P_zt < P_zmin", f"P_zt = {P_zt:.6g} W, P_zmin = {P_zmin:.6g} W"))
    if not P_zmin < P_zmax / 10:
        out.append(Violation(4, "P_zmin < P_zmax / 10",
                             f"P_zmin = {P_zmin:.6g} W, P_zmax / 10 = {P_zmax / 10:.6g} W"))
    return out
