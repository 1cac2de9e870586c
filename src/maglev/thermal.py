"""Coil and magnet temperatures: R(T) of the copper, a lumped thermal model per coil, and
the force constant's dependence on the magnet temperature.

Temperatures are absolute, in K (SI, as every other variable of the FMUs; T_REF = 293.15 K
is 20 degC).

Copper: R(T) = R20 (1 + alpha (T - T_REF)), alpha = 3.93e-3 /K (annealed copper at 20 degC).
Coil: C_th dT/dt = P - (T - T_mover)/R_th, P the coil's i^2 R(T) of the sample. Over a
sample the heating power is held (the Joule energy the electrics computed in it, divided by
h) and the step is the exact solution of the linear ODE:
    T <- T + (T_inf - T)(1 - e^{-h/tau}),  T_inf = T_mover + P R_th,  tau = R_th C_th.
Magnet: K_f(T_m) = K_f0 (1 + beta (T_m - T_mref)), beta = -1.2e-3 /K (NdFeB remanence),
T_m = T_m0 + drift t. The plant applies it as a scale s on the currents the field sees
(wrench = Gamma (s i)) and on the back-EMF (e = s Gamma^T twist), which keeps the energy
balance exact without touching the field or the mover.
"""

from __future__ import annotations

import math

import numpy as np

from .params import MotorParams

T_REF = 293.15            # [K] 20 degC, where R = R20
ALPHA_CU = 3.93e-3        # [1/K] temperature coefficient of copper's resistance at 20 degC
BETA_NDFEB = -1.2e-3      # [1/K] reversible temperature coefficient of NdFeB remanence
RHO_CU = 1.72e-8          # [ohm m] resistivity of annealed copper at 20 degC (IACS)
DENSITY_CU = 8960.0       # [kg/m^3]
CP_CU = 385.0             # [J/(kg K)] specific heat of copper
K_EPOXY = 0.2             # [W/(m K)] potting epoxy
EPOXY_GAP = 0.5e-3        # [m] epoxy layer between a coil and the mover's cooled body


def resistance(R20, alpha, T):
    """R(T) = R20 (1 + alpha (T - T_REF)) [ohm] (broadcasts)."""
    return R20 * (1.0 + alpha * (T - T_REF))


def mean_turn_length(params: MotorParams) -> float:
    """Length of the coil's mean turn [m]: two sides L and two end turns s (geometry.py)."""
    return 2.0 * (params.L_side + params.side_spacing)


def copper_volume(params: MotorParams) -> float:
    """Copper volume of one coil [m^3] from its resistance: the wire of length
    l = n x mean turn has R20 = rho l / A, so V = l A = rho l^2 / R20 (copper fill factor
    V / (c h x mean turn) = 0.54 of the winding for the paper's coil)."""
    wire = params.n_turns * mean_turn_length(params)
    return RHO_CU * wire * wire / params.R


def heat_capacity(params: MotorParams) -> float:
    """C_th [J/K] of one coil's copper (the epoxy is left out: a lower bound)."""
    return DENSITY_CU * CP_CU * copper_volume(params)


def thermal_resistance(params: MotorParams) -> float:
    """R_th [K/W] from a coil to the mover's body: conduction through an epoxy layer
    EPOXY_GAP thick over the coil's footprint, the band c wide along the mean turn."""
    area = params.c_bundle * mean_turn_length(params)
    return EPOXY_GAP / (K_EPOXY * area)


def check_thermal_options(alpha, T0, T_mover, C_th, R_th, beta, T_m0, T_mref, drift) -> None:
    alpha, T0, T_mover, C_th, R_th, beta, T_m0, T_mref, drift = map(
        float, (alpha, T0, T_mover, C_th, R_th, beta, T_m0, T_mref, drift))
    for name, v in (("C_th", C_th), ("R_th", R_th), ("T_coil0", T0), ("T_mover", T_mover)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"parameter {name} = {v!r} must be a finite number > 0")
    for name, v in (("alpha_R", alpha), ("beta_Kf", beta), ("T_magnet0", T_m0),
                    ("T_magnet_ref", T_mref), ("T_magnet_drift", drift)):
        if not math.isfinite(v):
            raise ValueError(f"parameter {name} = {v!r} is not a finite number")


def thermal_step(T, P, T_mover, C_th, R_th, h):
    """Coil temperatures [K] after h [s] with the heating powers P [W] held (broadcasts)."""
    T_inf = T_mover + P * R_th
    return T + (T_inf - T) * (-math.expm1(-h / (R_th * C_th)))


def thermal_rate(T, P, T_mover, C_th, R_th):
    """dT/dt [K/s] of the lumped coil model, C_th dT/dt = P - (T - T_mover)/R_th, whose
    exact solution with P held is thermal_step."""
    return (T_mover + P * R_th - T) / (R_th * C_th)


def kf_scale(beta, T_magnet, T_mref):
    """K_f(T_m) / K_f0 = 1 + beta (T_m - T_mref)."""
    return 1.0 + beta * (T_magnet - T_mref)


def constant_current_temperature(t, I, R20, alpha, T0, T_mover, C_th, R_th):
    """The exact T(t) [K] of dT/dt = (R20 (1 + alpha (T - T_REF)) I^2 - (T - T_mover)/R_th)
    / C_th (R following T): linear, dT/dt = A - B T, so T = A/B + (T0 - A/B) e^{-B t}."""
    I2 = I * I
    B = 1.0 / (R_th * C_th) - R20 * alpha * I2 / C_th
    A = (R20 * I2 * (1.0 - alpha * T_REF) + T_mover / R_th) / C_th
    return A / B + (T0 - A / B) * np.exp(-B * np.asarray(t, float))
