"""The paper's parameters and the default mover geometry, in one validated object.

Values: Lu & Ruan 2017, the list after Eq (6) and section 4 (docs/paper.md, "Parameters").
The geometry is this project's choice (the paper's Fig 2 is missing): the cross layout of
docs/physics.md, "Coils and wrench", which makes Eqs (1)-(4) produce exactly
(0, 0, F_z, 0, 0, 0). B0 is derived so that the coil force constant at zero gap equals
the paper's K_f = -4.69 N/A.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

FIELD_MODELS = ("first_harmonic", "halbach")
COIL_MODELS = ("bars", "turns")
HALBACH_ORDER_MAX = 32     # = halbach_modes.ORDER (tests/test_physics_harmonics.py checks it)


@dataclass(frozen=True)
class MotorParams:
    # stator and strategy (paper)
    tau: float = 17.68e-3          # pole pitch tau_n [m]
    K_f0: float = -4.69            # force constant at zero gap [N/A] (negative: CCW current)
    K2: float = -3.28              # torque coefficient K2 / K_t (only K2/K3 matters)
    K3: float = 11.07              # torque coefficient K3 / K_t
    m: float = 4.31                # mover mass [kg]
    g: float = 9.8                 # gravity [m/s^2]
    R: float = 2.65                # coil resistance [ohm]
    n_turns: int = 175             # turns per coil
    h_coil: float = 7.4e-3         # coil thickness [m]
    # geometry (this project's default; lengths in multiples of tau keep end turns neutral)
    L_side: float = 4 * 17.68e-3   # straight-side length L [m], a multiple of 2 tau
    c_bundle: float = 17.68e-3 / 2  # bundle width of one side [m]
    side_spacing: float = 17.68e-3  # centre distance of a coil's two sides [m] (= tau)
    Y0: float = 4 * 17.68e-3       # A at (0, +Y0), C at (0, -Y0) [m]
    X0: float = 4.5 * 17.68e-3     # B at (+X0, 0), D at (-X0, 0) [m]; = -(4 tau/3) K3/K2
    # rigid body (not in the paper: a 4.31 kg plate about 200 x 200 x 20 mm)
    Ixx: float = 0.0145            # [kg m^2]
    Iyy: float = 0.0145
    Izz: float = 0.0287
    # plant options (docs/physics.md, "Field harmonics and nested-turn coils"); the defaults
    # are the paper's model
    field_model: str = "first_harmonic"  # or "halbach": the fitted modes of halbach_modes.py
    halbach_order: int = 32        # halbach: the modes with m^2 + n^2 <= order^2
    coil_model: str = "bars"       # or "turns": nested rectangular turns with end turns

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                raise ValueError(f"parameter {f.name} = {v!r} is not a finite number")
        positive = ("tau", "m", "g", "R", "n_turns", "h_coil", "L_side", "c_bundle",
                    "side_spacing", "Ixx", "Iyy", "Izz")
        for name in positive:
            v = getattr(self, name)
            if not v > 0:
                raise ValueError(f"parameter {name} = {v!r} must be > 0")
        for name in ("Y0", "X0"):      # the sign says on which side a unit sits
            if getattr(self, name) == 0:
                raise ValueError(f"parameter {name} = 0 must be non-zero")
        if self.K_f0 == 0:
            raise ValueError("parameter K_f0 = 0 must be non-zero")
        if self.K3 == 0:
            raise ValueError("parameter K3 = 0 must be non-zero")
        if self.c_bundle >= self.side_spacing:
            raise ValueError(f"parameter c_bundle = {self.c_bundle!r} must be smaller than "
                             f"side_spacing = {self.side_spacing!r} (the sides would overlap)")
        if self.field_model not in FIELD_MODELS:
            raise ValueError(f"parameter field_model = {self.field_model!r} must be one of "
                             + ", ".join(FIELD_MODELS))
        if self.coil_model not in COIL_MODELS:
            raise ValueError(f"parameter coil_model = {self.coil_model!r} must be one of "
                             + ", ".join(COIL_MODELS))
        if not 1 <= self.halbach_order <= HALBACH_ORDER_MAX:
            raise ValueError(f"parameter halbach_order = {self.halbach_order!r} must be an "
                             f"integer in [1, {HALBACH_ORDER_MAX}] (the fitted table's order)")

    @property
    def k(self) -> float:
        """Spatial wave number pi/tau [1/m]."""
        return math.pi / self.tau

    @property
    def bundle_factor(self) -> float:
        """sin(kc/2)/(kc/2) * (1 - e^{-kh})/(kh): the cross-section average of the field."""
        x = self.k * self.c_bundle / 2
        kh = self.k * self.h_coil
        return math.sin(x) / x * (-math.expm1(-kh)) / kh

    @property
    def B0(self) -> float:
        """First-harmonic field amplitude at z = 0 [T] that gives K(0) = K_f0.

        |K(0)| = 2 n L B0 sin(k s/2) [sinc(kc/2)] (1 - e^{-kh})/(kh), s the side spacing
        (sin(k s/2) = 1 for s = tau).
        """
        lever = math.sin(self.k * self.side_spacing / 2)
        return abs(self.K_f0) / (2 * self.n_turns * self.L_side * lever * self.bundle_factor)

    def K_f(self, z: float) -> float:
        """Force constant at gap z [N/A]: K_f0 e^{-k z} (Eq 4 with the corrected exponent)."""
        return self.K_f0 * math.exp(-self.k * z)

    def with_(self, **changes) -> MotorParams:
        """A copy with some values changed (validated again)."""
        return replace(self, **changes)


PAPER = MotorParams()


@dataclass(frozen=True)
class PaperScenario:
    """Section 4 of the paper: strategy settings and error sizes."""

    z_ce: float = 1e-3          # desired gap [m]
    hover_time: float = 0.8     # [s]
    dT_frac: float = 0.005      # Delta T = dT_frac * t_run
    P_zmin: float = 0.001       # zero-power threshold [W]
    amp_err: float = 0.005      # relative current-amplifier error (the levitation-force error)
    power_err: float = 0.001    # relative power-measurement error
    dt: float = 10e-6           # sampling period [s]
    t_c: float = 10e-6          # measurement computing time [s] (one sample)

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not math.isfinite(v):
                raise ValueError(f"parameter {f.name} = {v!r} is not a finite number")
        for name in ("z_ce", "dT_frac", "P_zmin", "dt"):
            if not getattr(self, name) > 0:
                raise ValueError(f"parameter {name} = {getattr(self, name)!r} must be > 0")
        for name in ("hover_time", "amp_err", "power_err", "t_c"):
            if getattr(self, name) < 0:
                raise ValueError(f"parameter {name} = {getattr(self, name)!r} must be >= 0")


PAPER_SCENARIO = PaperScenario()
