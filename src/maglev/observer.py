"""Sensorless takeoff and landing by a search-coil flux observer (issue 14; docs/observer.md).

What the controller measures: the 12 coil terminal voltages u and delivered currents i of the
plant (what a drive measures), its own commands, and the in-plane position (x_hat, y_hat)
from the planar position sensors (held constant in the shipped scenarios). Never z or v_z.

Search coils. With the paper's lift pattern at x_hat = k tau / 2 the B and D units carry no
current (I_qz ~ sin 2a = 0), so their terminals show pure motional back-EMF,
e_j = Gamma_j . twist. Their lift row is Gamma_zj = K_f0 e^{-kz} cos(k y + phi_j) (the same
sign for B and D), so with the weights w_j = cos(k y_hat + phi_j)
    s = sum_{B,D} w_j (u_j - R_hat i_j) = 3 K_f0 e^{-kz} v_z          (sum_j w_j^2 = 3)
while the y, roll, pitch and yaw rates cancel in the sum. The flux linkage
    Lambda = int s dt = (3 K_f0 / k) (1 - e^{-kz})
gives the height and the speed without R i^2 and without a derivative:
    D = 3 K_hat - k Lambda  (= 3 K_f0 e^{-kz}),  z_hat = -ln(D / 3 K_hat) / k,  v_hat = s / D.

Identification. At rest (z = 0, no EMF) the lift current is held at ramp_start m g for
T_hold: over its second half (steady current: no L di/dt) R_hat = sum u i / sum i^2 and the
amplifier gain sum i i_cmd / sum i_cmd^2 over the lift coils. Then a slow ramp; lift-off when
z_hat >= z_lift. Past lift-off the mean force grows linearly, so z ~ (t - t0)^3 and
v ~ (t - t0)^2: t0 = t - 3 z_hat / v_hat (independent of K_hat), and m g = K_f0 F(t0)
gain / K_nom gives a first K_hat. Then, over the first T_id of the rise in flight,
m (g T + Delta v) = int (3 K_f0 - k Lambda) i_d dt gives K_f0 from measured quantities (the
speeds at the window's ends rescaled with the new K_hat, three passes). In hover the force
balance m g = (3 K_f0 - k Lambda) i_d (i_d the measured d-current) gives
K_f0 = (m g / i_d + k Lambda) / 3 from measured quantities only; K_hat follows it through a
first-order filter of time constant T_K.

Control. Exact linearisation: F = m (g + a_ref - k_p e - k_d e_v - k_i int e), e = z_hat - z_ref,
gains of (s + w)^3 (w = 2 pi f_bw), currents from Eqs 1-4 for (F, z_hat, K_hat). References:
a quintic rise to z_ce over T_rise; hover at z_ce; a quintic descent to z_approach arriving
at -v_approach; then a constant approach speed until the mover stops (contact: the speed
low-passed over T_v above -v_approach / 2 for t_contact), and the force ramps to zero over
T_off.

Each update(t, u, i, levitate, h) samples the inputs at t and returns the mode that holds
over the next sample; currents() gives the 12 coil currents for it. Written with plain
floats in a fixed order: models/native/src/observer.c mirrors it expression by expression.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .commutation import coil_currents
from .controller import DESCENDING, HOVERING, LANDED, RISING
from .limits import I_MAX, check_limit, limit_command
from .noise import STREAMS, ErrorStream
from .params import PAPER, PAPER_SCENARIO
from .plant import ThermalOptions
from .power import ADC_BITS_MAX
from .thermal import T_REF

PHASES = (-4 * math.pi / 3, 0.0, 4 * math.pi / 3)
AC = (0, 1, 2, 6, 7, 8)        # lift coils (units A and C)
BD = (3, 4, 5, 9, 10, 11)      # search coils (units B and D)
WINDOW_ITERATIONS = 3          # fixed-point passes of the in-flight K_hat (each ~1e-3 x)
WINDOW_EDGE = 1e-3             # [s] the flux differences giving the window's end speeds
MASS_ITERATIONS = 5            # fixed-point passes of the mass window (each ~1e-2 x)
MASS_EDGE = 5e-3               # [s] the flux differences giving the mass window's speeds
MASS_START_EDGE = 2e-3         # [s] ... at its start (short: the rise's jerk is there)
RELEASE_START = 0.95           # the release ramp starts at most at this fraction of m g
# the controller's random streams (noise.STREAMS): its own measurement error, its ADC's
# input noise, its channels' constant offsets (drawn once)
STREAM_MEAS = STREAMS["observer_meas"]
STREAM_ADC_U, STREAM_ADC_I = STREAMS["observer_adc_u"], STREAMS["observer_adc_i"]
STREAM_OFFSET = STREAMS["observer_offset"]
# torque per ampere at z = 0 of the attitude patterns (the wrench matrix of the paper's
# geometry, maglev.wrench; the same at every (x, y) for the first harmonic): roll (c on A,
# -c on C), pitch (w on B, -w on D), yaw (q on A, -q on C), q_j = sin(k x_hat + phi_j)
G_ROLL = -0.9950304            # [N m / A] roll pattern
G_PITCH = 1.1194092            # [N m / A] pitch pattern
G_YAW = 0.9950304              # [N m / A] yaw pattern

# phases of the controller (output `phase`); C: OBS_<name> in constants.h
PHASE = {"IDLE": 0, "RAMP": 1, "RISE": 2, "HOVER": 3, "DESCENT": 4, "APPROACH": 5, "RELEASE": 6}
IDLE, RAMP, RISE, HOVER, DESCENT, APPROACH, RELEASE = PHASE.values()
PHASE_NAMES = {IDLE: "idle", RAMP: "lift-off ramp", RISE: "rise", HOVER: "hover",
               DESCENT: "descent", APPROACH: "approach", RELEASE: "release"}


class ObserverSettings(NamedTuple):
    """The controller's parameters (FMI parameters of ObserverController)."""

    z_ce: float = PAPER_SCENARIO.z_ce       # desired gap [m]
    m: float = PAPER.m                      # assumed mass [kg]
    g: float = PAPER.g                      # [m/s^2]
    tau: float = PAPER.tau                  # pole pitch [m]
    K_f0: float = PAPER.K_f0                # nominal force constant at zero gap [N/A]
    K2: float = PAPER.K2
    K3: float = PAPER.K3
    x_hat: float = 0.0                      # in-plane position from the planar sensors [m]
    y_hat: float = 0.0
    R_nom: float = PAPER.R                  # nominal coil resistance [ohm]
    identify: bool = True                   # lift-off ramp before the first takeoff
    T_rise: float = 0.06                    # [s]
    T_descent: float = 0.06                 # [s]
    z_approach: float = 10e-6               # [m]
    v_approach: float = 2e-4                # [m/s]
    f_bw: float = 20.0                      # closed-loop bandwidth [Hz]
    T_id: float = 0.02                      # in-flight K_hat window at the rise's start [s]
    T_K: float = 0.05                       # K_hat filter time constant in hover [s]
    T_settle: float = 0.02                  # hover time before K_hat adapts [s]
    T_hold: float = 0.02                    # hold at ramp_start m g (R identified) [s]
    ramp_start: float = 0.95                # ramp from ramp_start m g ...
    ramp_rate: float = 0.5                  # ... rising by ramp_rate m g per second
    ramp_end: float = 1.1                   # no lift-off below ramp_end m g: give up
    z_lift: float = 1e-6                    # lift-off detection height [m]
    t_contact: float = 1e-3                 # stillness that means contact [s]
    T_v: float = 1e-3                       # low-pass of the speed that contact looks at [s]
    T_off: float = 0.01                     # force ramp-down after contact [s]
    meas_err: float = PAPER_SCENARIO.power_err  # relative error of each u, i reading
    adc_bits: int = 0                       # ADC of every reading (0: none)
    adc_fs_u: float = 25.0                  # [V] its full scale on u
    adc_fs_i: float = 5.0                   # [A] its full scale on i
    adc_fs_search: float = 2.5              # [V] its full scale on the search coils' u
    adc_noise: float = 0.0                  # [LSB rms] white gaussian input noise
    seed: int = 0
    i_max: float = I_MAX                    # [A] limit of every coil's current (limits.py)
    attitude: bool = False                  # observe and control roll, pitch and yaw
    f_att: float = 15.0                     # attitude loop bandwidth [Hz]
    Ixx: float = PAPER.Ixx                  # assumed moments of inertia [kg m^2]
    Iyy: float = PAPER.Iyy
    Izz: float = PAPER.Izz
    t_still: float = 0.0                    # [s] stillness before leaving idle (0: none)
    identify_mass: bool = False             # K_f0 and the mass from two windows in flight
    T_mass: float = 0.03                    # [s] the second window, in the settled hover
    T_correct: float = 0.02                 # [s] the quintic to z_ce after that solve
    offset_u: float = 0.0                   # [V] half-width of each u channel's offset
    offset_i: float = 0.0                   # [A] half-width of each i channel's offset
    T_cal: float = 0.0                      # [s] offsets calibrated at rest (0: none)
    L_nom: float = 0.0                      # [H] assumed coil self-inductance (0: none)
    M_adjacent_nom: float = 0.0             # [H] assumed mutual inductances within a unit
    M_outer_nom: float = 0.0
    T_rate: float = 0.0                     # [s] low-pass of the attitude rates (0: none)
    coil_thermal: bool = False              # each coil's R from a thermal model (attitude)
    alpha_R: float = ThermalOptions.alpha_R  # [1/K] the model's copper coefficient
    C_th: float = ThermalOptions.C_th       # [J/K] its heat capacity per coil
    R_th: float = ThermalOptions.R_th       # [K/W] its thermal resistance to the mover's body
    T_mover: float = ThermalOptions.T_mover  # [K] the mover body's temperature it assumes
    f_att_i: float = 0.0                    # [Hz] attitude integrators' pole (0: PD only)
    search_Ri: bool = True                  # the height's sum subtracts R_hat i on B and D
    search_weights: bool = False            # its weights w_j + t of least reading noise


def _finite(name, v, positive):
    ok = isinstance(v, (int, float)) and math.isfinite(v) and (v > 0 if positive else v >= 0)
    if not ok:
        raise ValueError(f"parameter {name} = {v!r} must be a finite number "
                         f"{'>' if positive else '>='} 0")


def check_settings(s: ObserverSettings) -> None:
    """Refuse bad parameters with a message naming the parameter (C: observer_init)."""
    for name in ("z_ce", "m", "g", "tau", "R_nom", "T_rise", "T_descent", "z_approach",
                 "v_approach", "f_bw", "T_id", "T_K", "T_hold", "ramp_start", "ramp_rate", "z_lift",
                 "t_contact", "T_v", "T_off"):
        _finite(name, getattr(s, name), True)
    for name in ("T_settle", "meas_err", "t_still", "offset_u", "offset_i", "T_cal", "L_nom",
                 "T_rate", "f_att_i"):
        _finite(name, getattr(s, name), False)
    for name in ("f_att", "Ixx", "Iyy", "Izz", "T_mass", "T_correct", "C_th", "R_th",
                 "T_mover"):
        _finite(name, getattr(s, name), True)

    for name in ("K_f0", "K3"):
        v = getattr(s, name)
        if not (math.isfinite(v) and v != 0):
            raise ValueError(f"parameter {name} = {v!r} must be finite and non-zero")
    for name in ("K2", "x_hat", "y_hat", "M_adjacent_nom", "M_outer_nom", "alpha_R"):
        if not math.isfinite(getattr(s, name)):
            raise ValueError(f"parameter {name} = {getattr(s, name)!r} is not a finite number")
    if not s.z_approach < s.z_ce:
        raise ValueError(f"parameter z_approach = {s.z_approach!r} must be smaller than "
                         f"z_ce = {s.z_ce!r}")
    if not s.ramp_start < 1.0 < s.ramp_end:
        raise ValueError(f"parameters ramp_start = {s.ramp_start!r} and ramp_end = "
                         f"{s.ramp_end!r} must bracket 1 (the lift-off at m g)")
    if not s.z_lift < s.z_approach:
        raise ValueError(f"parameter z_lift = {s.z_lift!r} must be smaller than "
                         f"z_approach = {s.z_approach!r}")
    if not s.T_id < s.T_rise:
        raise ValueError(f"parameter T_id = {s.T_id!r} must be smaller than "
                         f"T_rise = {s.T_rise!r} (the window lies inside the rise)")
    if not s.meas_err < 1.0:
        raise ValueError(f"parameter meas_err = {s.meas_err!r} must be smaller than 1")
    if not (s.adc_bits == int(s.adc_bits) and 0 <= s.adc_bits <= ADC_BITS_MAX):
        raise ValueError(f"parameter adc_bits = {s.adc_bits!r} must be an integer in "
                         f"[0, {ADC_BITS_MAX}]")
    for name in ("adc_fs_u", "adc_fs_i", "adc_fs_search"):
        _finite(name, getattr(s, name), True)
    _finite("adc_noise", s.adc_noise, False)
    check_limit(s.i_max)


def adc_read(x: float, noise: float, lsb: float, bits: int) -> float:
    """A bipolar two's-complement ADC: the nearest code of x + noise (ties to even),
    clipped to -2^(bits-1) .. 2^(bits-1) - 1, times lsb (= 2 FS / 2^bits)."""
    top = 2.0 ** (bits - 1)
    code = float(round((x + noise) / lsb))
    code = -top if code < -top else (top - 1.0 if code > top - 1.0 else code)
    return code * lsb


def coil_weights(x_hat: float, y_hat: float, tau: float) -> tuple[list[float], list[float]]:
    """(lift weights c, search weights w), 12 each: c_j = cos(k x_hat + phi_j) on A and C
    (so F_z = K e^{-kz} sum c_j i_j), w_j = cos(k y_hat + phi_j) on B and D (so
    sum w_j e_j = 3 K e^{-kz} v_z); zero elsewhere."""
    k = math.pi / tau
    c = [0.0] * 12
    w = [0.0] * 12
    for j in range(3):
        ca = math.cos(k * x_hat + PHASES[j])
        cb = math.cos(k * y_hat + PHASES[j])
        c[j] = ca
        c[6 + j] = ca
        w[3 + j] = cb
        w[9 + j] = cb
    return c, w


def attitude_patterns(x_hat: float, y_hat: float, tau: float) -> list[list[float]]:
    """The roll, pitch and yaw current patterns (12 each): c on A and -c on C; w on B and -w
    on D; q on A and -q on C (q_j = sin(k x_hat + phi_j)). Each gives a pure torque about
    its axis (G_* e^{-kz} per ampere) and no force, and the same pattern weighting the
    coils' EMFs gives G_* e^{-kz} times that angular rate (docs/observer.md)."""
    c, w = coil_weights(x_hat, y_hat, tau)
    k = math.pi / tau
    roll, pitch, yaw = [0.0] * 12, [0.0] * 12, [0.0] * 12
    for j in range(3):
        q = math.sin(k * x_hat + PHASES[j])
        roll[j], roll[6 + j] = c[j], -c[j]
        pitch[3 + j], pitch[9 + j] = w[3 + j], -w[3 + j]
        yaw[j], yaw[6 + j] = q, -q
    return [roll, pitch, yaw]


def pattern_inductance(P, L: float, M1: float, M2: float) -> list[float]:
    """L P for a pattern P (12) and the mover's inductance matrix of units with
    [[L, M1, M2], [M1, L, M1], [M2, M1, L]] blocks: sum_j (L P)_j di_j/dt is the pattern's
    share of the coils' inductive voltage, sum_j P_j L_jk di_k/dt."""
    block = ((L, M1, M2), (M1, L, M1), (M2, M1, L))
    out = [0.0] * 12
    for unit in range(4):
        for r in range(3):
            v = 0.0
            for m in range(3):
                v += block[r][m] * P[3 * unit + m]
            out[3 * unit + r] = v
    return out


def d_current(i, c) -> float:
    """i_d = sum_{A,C} c_j i_j / 3 [A]: F_z = 3 K_f0 e^{-kz} i_d."""
    s = 0.0
    for j in AC:
        s += c[j] * i[j]
    return s / 3.0


def flux_height(Lambda: float, K_hat: float, k: float) -> float:
    """z = -ln((3 K_hat - k Lambda) / 3 K_hat) / k [m] for a flux linkage Lambda [V s]."""
    r = (3.0 * K_hat - k * Lambda) / (3.0 * K_hat)
    return -math.log(max(r, 1e-12)) / k


class FluxObserver:
    """Height and speed from the search coils' flux linkage (module docstring)."""

    def __init__(self, tau: float, K_hat: float, R_hat: float, w):
        self.k = math.pi / tau
        self.K_hat, self.R_hat, self.w = K_hat, R_hat, w
        self.Lambda = 0.0
        self.Lambda_prev = 0.0
        self.s = 0.0

    def update(self, u, i, h: float, t: float | None = None) -> None:
        """One sample: the weighted EMF s and the trapezoidal flux integral; t: a shift of
        every weight (w_j + t keeps the sum's gains: sum cos, sin (k y + phi_j) = 0)."""
        s = 0.0
        if t is None:
            for j in BD:
                s += self.w[j] * (u[j] - self.R_hat * i[j])
        else:
            for j in BD:
                s += (self.w[j] + t) * (u[j] - self.R_hat * i[j])
        self.Lambda_prev = self.Lambda
        self.Lambda += 0.5 * h * (s + self.s)
        self.s = s

    def reset(self) -> None:
        """At rest on the surface (z = 0): the flux linkage is zero by definition."""
        self.Lambda = 0.0

    def denominator(self) -> float:
        """D = 3 K_hat - k Lambda (= 3 K_f0 e^{-kz} when K_hat is right)."""
        return 3.0 * self.K_hat - self.k * self.Lambda

    def z_hat(self) -> float:
        return flux_height(self.Lambda, self.K_hat, self.k)

    def v_hat(self) -> float:
        return self.s / self.denominator()


class AttitudeObserver:
    """Roll, pitch and yaw and their rates from the coils' EMF through the attitude patterns:
    e_a = sum_j P_aj (u_j - R_hat i_j) = G_a e^{-kz} omega_a, and its trapezoidal integral
    psi_a = G_a e^{-kz} theta_a (the flux linkage of the pattern, zero at the start's
    attitude). The lift current cancels in each (A against C, B against D).

    With the coils' inductances (LP: the patterns' L P, pattern_inductance) the pattern's
    inductive voltage sum_j (L P)_j (i_j - i_prev_j) / h is taken off e first: the attitude
    currents' own L di/dt, which the loop's rate term would otherwise feed back at the
    sample rate (docs/observer.md). T_rate > 0: the rates from e low-passed over T_rate."""

    def __init__(self, patterns, G, LP=None, T_rate: float = 0.0):
        self.P, self.G, self.LP, self.T_rate = patterns, G, LP, T_rate
        self.psi = [0.0, 0.0, 0.0]
        self.e = [0.0, 0.0, 0.0]
        self.e_f = [0.0, 0.0, 0.0]        # e low-passed over T_rate
        self.i_prev = [0.0] * 12          # the currents read at the sample before

    def update(self, u, i, R, h: float, clipped=None) -> None:
        """R (12): each coil's resistance. clipped (12, or None): the channels whose u or i
        reading sat at its ADC's rail;
        a pattern reading one of them keeps its last EMF over the sample (the clipped part
        of a transient's L di/dt would otherwise stay in psi)."""
        for a in range(3):
            P = self.P[a]
            e = 0.0
            for j in range(12):
                e += P[j] * (u[j] - R[j] * i[j])
            if self.LP is not None:
                LP, eL = self.LP[a], 0.0
                for j in range(12):
                    eL += LP[j] * (i[j] - self.i_prev[j])
                e -= eL / h
            if clipped is not None:
                for j in range(12):
                    if clipped[j] and P[j] != 0.0:
                        e = self.e[a]
            self.psi[a] += 0.5 * h * (e + self.e[a])
            self.e[a] = e
            if self.T_rate > 0.0:
                self.e_f[a] += (h / self.T_rate) * (e - self.e_f[a])
        if self.LP is not None:
            self.i_prev = list(i)

    def angles_rates(self, z_hat: float, k: float) -> tuple[list[float], list[float]]:
        """(theta, omega) [rad, rad/s] at the estimated height."""
        f = math.exp(-k * z_hat)
        e = self.e_f if self.T_rate > 0.0 else self.e
        th = [self.psi[a] / (self.G[a] * f) for a in range(3)]
        om = [e[a] / (self.G[a] * f) for a in range(3)]
        return th, om


class Quintic:
    """z(s) on [0, T] from (z0, v0, 0) to (z1, v1, 0): z0 + v0 s + c3 s^3 + c4 s^4 + c5 s^5."""

    def __init__(self, z0: float, v0: float, z1: float, v1: float, T: float):
        D = z1 - z0 - v0 * T
        Dv = (v1 - v0) * T
        self.z0, self.v0, self.T = z0, v0, T
        self.c3 = (10.0 * D - 4.0 * Dv) / (T * T * T)
        self.c4 = (-15.0 * D + 7.0 * Dv) / (T * T * T * T)
        self.c5 = (6.0 * D - 3.0 * Dv) / (T * T * T * T * T)

    def at(self, s: float) -> tuple[float, float, float]:
        """(z, v, a) at time s from the start (clamped to [0, T])."""
        s = min(max(s, 0.0), self.T)
        z = self.z0 + s * (self.v0 + s * s * (self.c3 + s * (self.c4 + s * self.c5)))
        v = self.v0 + s * s * (3.0 * self.c3 + s * (4.0 * self.c4 + s * 5.0 * self.c5))
        a = s * (6.0 * self.c3 + s * (12.0 * self.c4 + s * 20.0 * self.c5))
        return z, v, a

    def jerk(self, s: float) -> float:
        """d3z/ds3 at s (clamped to [0, T])."""
        s = min(max(s, 0.0), self.T)
        return 6.0 * self.c3 + s * (24.0 * self.c4 + s * 60.0 * self.c5)


class ObserverLogic:
    """The observer-based takeoff/landing controller (module docstring)."""

    def __init__(self, s: ObserverSettings):
        check_settings(s)
        self.s = s
        self.k = math.pi / s.tau
        w = 2.0 * math.pi * s.f_bw
        self.kp, self.kd, self.ki = 3.0 * w * w, 3.0 * w, w * w * w
        self.x_pos, self.y_pos = s.x_hat, s.y_hat     # the commutation's (x, y)
        self.c, self.w = coil_weights(s.x_hat, s.y_hat, s.tau)
        self.meas = ErrorStream(s.meas_err, "uniform", s.seed, width=24, stream=STREAM_MEAS)
        self.bits = int(s.adc_bits)
        self.lsb_u = 2.0 * s.adc_fs_u / 2.0 ** self.bits if self.bits else 0.0
        self.lsb_i = 2.0 * s.adc_fs_i / 2.0 ** self.bits if self.bits else 0.0
        lsb_s = 2.0 * s.adc_fs_search / 2.0 ** self.bits if self.bits else 0.0
        self.lsb = [lsb_s if j in BD else self.lsb_u for j in range(12)]
        self.noise_u = [s.adc_noise * self.lsb[j] for j in range(12)]
        self.adc_u = ErrorStream(1.0 if self.bits and s.adc_noise > 0 else 0.0, "gaussian",
                                 s.seed, width=12, stream=STREAM_ADC_U)   # in LSB / noise
        self.adc_i = ErrorStream(s.adc_noise * self.lsb_i if self.bits else 0.0, "gaussian",
                                 s.seed, width=12, stream=STREAM_ADC_I)
        # each reading's constant offset (uniform on +-offset_u, +-offset_i, one per channel)
        o = [0.0] * 24
        if s.offset_u > 0.0 or s.offset_i > 0.0:
            o = ErrorStream(1.0, "uniform", s.seed, width=24, stream=STREAM_OFFSET).draw().tolist()
        self.off_u = [s.offset_u * o[j] for j in range(12)]
        self.off_i = [s.offset_i * o[12 + j] for j in range(12)]
        self.P = attitude_patterns(s.x_hat, s.y_hat, s.tau)
        self.inductive = s.L_nom > 0.0
        self.LP = [pattern_inductance(self.P[a], s.L_nom, s.M_adjacent_nom, s.M_outer_nom)
                   for a in range(3)] if self.inductive else None
        wa = 2.0 * math.pi * s.f_att
        self.kp_a, self.kd_a = wa * wa, 2.0 * wa
        self.ki_a = 0.0
        if s.f_att_i > 0.0:     # poles (s + w_a)^2 (s + w_i)
            wi = 2.0 * math.pi * s.f_att_i
            self.kp_a, self.kd_a = wa * wa + 2.0 * wa * wi, 2.0 * wa + wi
            self.ki_a = wa * wa * wi
        self.J = [s.Ixx, s.Iyy, s.Izz]
        self.reset()

    def reset(self):
        s = self.s
        self.obs = FluxObserver(s.tau, s.K_f0, s.R_nom, self.w)
        self.att = AttitudeObserver(self.P, [G_ROLL, G_PITCH, G_YAW], self.LP, s.T_rate)
        self.theta = [0.0, 0.0, 0.0]      # estimated roll, pitch, yaw [rad]
        self.omega = [0.0, 0.0, 0.0]      # and their rates [rad/s]
        self.att_xi = [0.0, 0.0, 0.0]     # and their integrals (f_att_i) [rad s]
        self.phase, self.hop, self.identified = IDLE, False, not s.identify
        self.mode = LANDED
        self.t0 = 0.0                     # start of the phase [s]
        self.traj: Quintic | None = None
        self.z_a = 0.0                    # approach start height [m]
        self.xi = 0.0                     # integral of the height error [m s]
        self.n_still = 0
        self.armed = False
        self.F = 0.0
        self.saturated = False            # the last command hit the current limit
        self.F_rel = 0.0
        self.z_ref = self.v_ref = 0.0
        self.z = self.v = self.v_f = 0.0
        self.v_still = 0.0                # the speed low-passed over T_v while idle
        self.cal = [0.0] * 24             # the offsets calibrated at rest (u, i)
        self.cal_sum = [0.0] * 24
        self.n_cal = self.n_cal_sum = 0
        self.calibrated = s.T_cal <= 0.0
        self.gain = 1.0                   # identified amplifier gain
        self.sums = [0.0, 0.0, 0.0, 0.0]  # sum u i, sum i^2, sum i i_cmd, sum i_cmd^2
        self.win = [0.0, 0.0, 0.0, 0.0, 0.0]  # in-flight window: Lambda at 0, d, N-d; A, B
        self.win_on = self.win_done = False
        self.win_n = self.win_d = self.win_N = 0
        self.win_s = 0.0
        self.t_q = -1.0                   # when z_hat first reached z_lift / 8 in the ramp
        self.m_hat = s.m                  # the mass the force command assumes [kg]
        self.T_cur = s.T_rise             # duration of the current rise [s]
        # the mass window: Lambda at 0, d, n_b - d, n_b, n_e - d, n_e; A1, B1, A2, B2
        self.mw = [0.0] * 10
        self.mw_on = self.mw_done = False
        self.mw_n = self.mw_d = self.mw_da = 0
        self.mw_nb = self.mw_ne = -1
        self.mw_j = 0.0                   # the planned jerk at the start's speed
        self.w3_on = False                # the hover window: A, B, T, start speed
        self.w3 = [0.0, 0.0, 0.0, 0.0]
        self._i = [0.0] * 12
        # the coils' thermal model (coil_thermal): T_j = T_mover + T_dx E + D_j, D_j the
        # heating's response, E = e^{-t/(R_th C_th)}, T_dx = T(0) - T_mover from R_hat
        self.D = [0.0] * 12
        self.E = 1.0
        self.T_dx = 0.0
        self.th_sums = [0.0, 0.0]         # the hold's sum D i^2, sum E i^2 (A, C)
        self.R_coil = [s.R_nom] * 12      # each coil's R the attitude observer uses
        self.th_known = False             # T_dx identified (at lift-off, with R_hat)

    # --- helpers ------------------------------------------------------------------------
    def _currents_for(self, F: float, z_hat: float, K: float) -> list[float]:
        s = self.s
        return coil_currents(F, z_hat, self.x_pos, self.y_pos, s.tau, K, s.K2, s.K3).tolist()

    def _ramp_force(self, t: float) -> float:
        s = self.s
        return s.m * s.g * (s.ramp_start + s.ramp_rate * max(t - self.t0 - s.T_hold, 0.0))

    def _start_rise(self, t: float, z0: float, v0: float, T: float | None = None):
        self.phase, self.t0 = RISE, t
        self.T_cur = self.s.T_rise if T is None else T
        self.traj = Quintic(z0, v0, self.s.z_ce, 0.0, self.T_cur)
        self.xi = 0.0

    def _start_approach(self, t: float, z0: float, armed: bool):
        self.phase, self.t0, self.z_a, self.n_still = APPROACH, t, z0, 0
        self.armed = armed

    def _identify(self, t: float, h: float):
        """At lift-off: R_hat, the amplifier gain, t0 = 2 t_q - t and K_hat (t_q: when
        z_hat first reached z_lift / 8; the flux height, not the noisier speed)."""
        s, ob = self.s, self.obs
        Sui, Sii, Sic, Scc = self.sums
        if Sii > 0.0:
            ob.R_hat = Sui / Sii
            if s.coil_thermal:
                # the hold's i^2-weighted mean temperature from R_hat, less the model's
                # heating then, over the decay then: the coils' common start temperature
                T_mean = T_REF + (ob.R_hat / s.R_nom - 1.0) / s.alpha_R
                self.T_dx = (T_mean - s.T_mover - self.th_sums[0] / Sii) / (self.th_sums[1]
                                                                             / Sii)
                self.th_known = True
        if Scc > 0.0:
            self.gain = Sic / Scc
        # z ~ (t - t0)^3 past lift-off: half the time to z_lift to reach z_lift / 8
        t_lift = 2.0 * self.t_q - t if self.t_q >= 0.0 else t
        t_lift = max(t_lift, self.t0)
        F0 = self._ramp_force(t_lift - 0.5 * h)   # the mean force command around t_lift
        ob.K_hat = s.K_f0 * s.m * s.g / (self.gain * F0)
        self.identified = True

    def _flight_window(self, t: float, i, h: float):
        """In flight, m (g T + v(t_b) - v(t_a)) = int_{t_a}^{t_b} (3 K_f0 - k Lambda) i_d dt:
        K_hat = (m (g T + v_b - v_a) + k int Lambda i_d dt) / (3 int i_d dt). The speeds are
        flux-height differences over d steps at each end of the N-step window (their
        midpoints t_a, t_b bound the integrals), so no single noisy sample enters; they
        scale with K_hat, hence three fixed-point passes. The current measured at a sample
        flowed over the step ending there, Lambda at its middle."""
        s, ob = self.s, self.obs
        if not self.win_on:
            self.win_on = True
            self.win_n = 0
            self.win_d = 2 * max(1, int(round(WINDOW_EDGE / (2.0 * h))))
            self.win_N = max(3 * self.win_d, int(round(s.T_id / h)))
            self.win = [ob.Lambda, 0.0, 0.0, 0.0, 0.0]
            self.win_s = t - self.t0          # into the rise
            return
        self.win_n += 1
        n, d, N = self.win_n, self.win_d, self.win_N
        if n == d:
            self.win[1] = ob.Lambda
        if n == N - d:
            self.win[2] = ob.Lambda
        if 2 * n > d and 2 * n <= 2 * N - d:
            i_d = d_current(i, self.c)
            self.win[3] += h * i_d
            self.win[4] += h * i_d * 0.5 * (ob.Lambda + ob.Lambda_prev)
        if n == N and self.win[3] != 0.0:
            L0, Ld, LNd, A, B = self.win
            T = (N - d) * h
            # a mean speed over d h is the midpoint's + (d h)^2 / 24 jerk (the planned one)
            dj = (d * h) * (d * h) / 24.0 * (self.traj.jerk(self.win_s + (N - 0.5 * d) * h)
                                             - self.traj.jerk(self.win_s + 0.5 * d * h))
            K = ob.K_hat
            for _ in range(WINDOW_ITERATIONS):
                z0, z1 = flux_height(L0, K, self.k), flux_height(Ld, K, self.k)
                z2, z3 = flux_height(LNd, K, self.k), flux_height(ob.Lambda, K, self.k)
                dv = (z3 - z2) / (d * h) - (z1 - z0) / (d * h) - dj
                K = (s.m * (s.g * T + dv) + self.k * B) / (3.0 * A)
            ob.K_hat = K
            self.z, self.v = ob.z_hat(), ob.v_hat()
            self.win_done = True

    def _mass_window(self, t: float, i, h: float):
        """K_f0 and the mass from Newton over two windows in flight, neither assuming m:
        M (g T + v_end - v_start) = 3 K A - k B, A = int i_d dt, B = int Lambda i_d dt, for
        the rise (from z_lift to d samples into the hover) and for the hover's first T_mass.
        Two equations in K (the search coils' K_f0, which scales the flux height) and M (the
        mass over the lift coils' share of that K: a lift pattern off in x by dx lifts
        cos(k dx) of what the search coils' K says, and M absorbs it). The end speeds are
        flux-height differences over d samples (they scale with K: fixed-point passes), at
        rest or nearly so at each end. Then a quintic of T_correct takes the mover from the
        corrected height estimate to z_ce (the integrator restarts: the new M is right)."""
        s, ob = self.s, self.obs
        if not self.mw_on:
            self.mw_on = True
            self.mw_n = 0
            self.mw_d = 2 * max(1, int(round(MASS_EDGE / (2.0 * h))))
            self.mw_da = 2 * max(1, int(round(MASS_START_EDGE / (2.0 * h))))
            self.mw = [ob.Lambda] + [0.0] * 9
            self.mw_j = self.traj.jerk(t - self.t0 + 0.5 * self.mw_da * h)   # at the start
            return
        self.mw_n += 1
        n, d, nb, ne = self.mw_n, self.mw_d, self.mw_nb, self.mw_ne
        if n == self.mw_da:
            self.mw[1] = ob.Lambda
        if nb >= 0 and n == nb - d:
            self.mw[2] = ob.Lambda
        if nb >= 0 and n == nb:
            self.mw[3] = ob.Lambda
        if nb >= 0 and n == ne - d:
            self.mw[4] = ob.Lambda
        if nb >= 0 and n == ne:
            self.mw[5] = ob.Lambda
        i_d = d_current(i, self.c)
        Lm = 0.5 * (ob.Lambda + ob.Lambda_prev)
        if 2 * n > self.mw_da and (nb < 0 or 2 * n <= 2 * nb - d):
            self.mw[6] += h * i_d
            self.mw[7] += h * i_d * Lm
        elif nb >= 0 and 2 * n > 2 * nb - d and 2 * n <= 2 * ne - d:
            self.mw[8] += h * i_d
            self.mw[9] += h * i_d * Lm
        if nb >= 0 and n == ne:
            L0, L1, L2, L3, L4, L5, A1, B1, A2, B2 = self.mw
            T2, dh = (ne - nb) * h, d * h
            K, M = ob.K_hat, self.m_hat
            for _ in range(MASS_ITERATIONS):
                vb = (flux_height(L3, K, self.k) - flux_height(L2, K, self.k)) / dh
                ve = (flux_height(L5, K, self.k) - flux_height(L4, K, self.k)) / dh
                X1 = self._rise_excess(K, h)
                X2 = s.g * T2 + ve - vb
                det = X2 * A1 - X1 * A2
                if det == 0.0 or X2 == 0.0:
                    break
                K = self.k * (X2 * B1 - X1 * B2) / (3.0 * det)
                M = (3.0 * K * A2 - self.k * B2) / X2
            ob.K_hat, self.m_hat = K, M
            self.mw_done = True
            self.z, self.v = ob.z_hat(), ob.v_hat()
            self._start_rise(t, self.z, self.v, s.T_correct)
            self.w3_on = False

    def _calibrate(self, u, i, h: float):
        """At rest with no current, every reading is its offset: their means over T_cal,
        after t_still (a mover set down tilted falls first, its EMF would count)."""
        self.n_cal += 1
        if self.n_cal * h <= self.s.t_still:
            return
        for j in range(12):
            self.cal_sum[j] += u[j]
            self.cal_sum[12 + j] += i[j]
        self.n_cal_sum += 1
        if self.n_cal_sum * h >= self.s.T_cal:
            self.cal = [self.cal_sum[j] / self.n_cal_sum for j in range(24)]
            self.calibrated = True

    def _coil_temperatures(self, i, h: float):
        """One sample of the coils' thermal model (thermal.py's, with the Joule heat of the
        currents read): D_j <- D_j + (R_j i_j^2 R_th - D_j)(1 - e^{-h/tau}), E decays; then
        each coil's R for the next sample (R_hat until its temperature is known)."""
        s = self.s
        a = -math.expm1(-h / (s.R_th * s.C_th))
        for j in range(12):
            self.D[j] += (self.R_coil[j] * (i[j] * i[j]) * s.R_th - self.D[j]) * a
        self.E -= self.E * a
        for j in range(12):
            if self.th_known:
                T = s.T_mover + self.T_dx * self.E + self.D[j]
                self.R_coil[j] = s.R_nom * (1.0 + s.alpha_R * (T - T_REF))
            else:
                self.R_coil[j] = self.obs.R_hat

    def _search_shift(self) -> float:
        """t of the search weights w_j + t with the least reading noise: each reading's
        variance sigma_j^2 = sigma_0^2 + (meas_err^2 / 3) (1 + [search_Ri]) R_hat^2 i_j^2
        (the ADC's quantisation and noise; the relative error of u = R i and of i, for the
        commanded i), minimised over t: t = -sum w_j sigma_j^2 / sum sigma_j^2."""
        s = self.s
        rel = s.meas_err * s.meas_err / 3.0 * (2.0 if s.search_Ri else 1.0)
        R = self.obs.R_hat
        lu, li = self.lsb[3], self.lsb_i
        v0 = lu * lu * (1.0 / 12.0 + s.adc_noise * s.adc_noise)
        if s.search_Ri:
            v0 += R * R * li * li * (1.0 / 12.0 + s.adc_noise * s.adc_noise)
        num = den = 0.0
        for j in BD:
            v = v0 + rel * R * R * (self._i[j] * self._i[j])
            num += self.w[j] * v
            den += v
        return -num / den if den > 0.0 else 0.0

    def _rise_excess(self, K: float, h: float) -> float:
        """g T1 + v_b - v_a of the rise's window for the force constant K; the start's
        mean speed is its midpoint's + (d h)^2 / 24 jerk (the planned one)."""
        L0, L1, L2, L3 = self.mw[0:4]
        d, da = self.mw_d, self.mw_da
        va = (flux_height(L1, K, self.k) - flux_height(L0, K, self.k)) / (da * h)
        vb = (flux_height(L3, K, self.k) - flux_height(L2, K, self.k)) / (d * h)
        T1 = (2 * self.mw_nb - d - da) * (0.5 * h)     # between the blocks' midpoints
        return self.s.g * T1 + vb - va + (da * h) * (da * h) / 24.0 * self.mw_j

    def _hover_mass(self, i, h: float):
        """In hover after the solve: the rise's window against a hover window growing from
        T_settle on (its speeds the low-passed v_hat at its ends: ~0, over a long T), K_hat
        and m_hat following the solution through the T_K filter (magnet drift too)."""
        s, ob = self.s, self.obs
        if not self.w3_on:
            self.w3_on = True
            self.w3 = [0.0, 0.0, 0.0, self.v_f]
            return
        i_d = d_current(i, self.c)
        A3 = self.w3[0] + h * i_d
        B3 = self.w3[1] + h * i_d * 0.5 * (ob.Lambda + ob.Lambda_prev)
        T3 = self.w3[2] + h
        self.w3 = [A3, B3, T3, self.w3[3]]
        if T3 < s.T_mass:
            return
        X1 = self._rise_excess(ob.K_hat, h)
        X3 = s.g * T3 + self.v_f - self.w3[3]
        det = X3 * self.mw[6] - X1 * A3
        if det == 0.0:
            return
        K = self.k * (X3 * self.mw[7] - X1 * B3) / (3.0 * det)
        M = (3.0 * K * A3 - self.k * B3) / X3
        ob.K_hat += (h / s.T_K) * (K - ob.K_hat)
        self.m_hat += (h / s.T_K) * (M - self.m_hat)

    def set_position(self, x: float, y: float) -> None:
        """The planar sensors' (x, y) for this sample on: the coil weights, the attitude
        patterns and the commutation follow it (x_hat, y_hat are the start values)."""
        if x == self.x_pos and y == self.y_pos:
            return
        if not (math.isfinite(x) and math.isfinite(y)):
            return                    # keep the last good position
        self.x_pos, self.y_pos = x, y
        c, w = coil_weights(x, y, self.s.tau)
        self.c[:] = c
        self.w[:] = w                 # the flux observer's weights (the same list)
        P = attitude_patterns(x, y, self.s.tau)
        for a in range(3):
            self.P[a][:] = P[a]       # the attitude observer's patterns (the same lists)
            if self.inductive:
                s = self.s
                self.LP[a][:] = pattern_inductance(P[a], s.L_nom, s.M_adjacent_nom,
                                                   s.M_outer_nom)

    # --- one sample -----------------------------------------------------------------------
    def update(self, t: float, u, i, levitate: bool, h: float) -> int:
        s, ob = self.s, self.obs
        if s.offset_u > 0.0 or s.offset_i > 0.0:
            u = [u[j] + self.off_u[j] for j in range(12)]
            i = [i[j] + self.off_i[j] for j in range(12)]
        if s.meas_err > 0.0:
            e = self.meas.draw().tolist()
            u = [u[j] * (1.0 + e[j]) for j in range(12)]
            i = [i[j] * (1.0 + e[12 + j]) for j in range(12)]
        clipped = None
        if self.bits:
            nu, ni = self.adc_u.draw().tolist(), self.adc_i.draw().tolist()
            u = [adc_read(u[j], self.noise_u[j] * nu[j], self.lsb[j], self.bits)
                 for j in range(12)]
            i = [adc_read(i[j], ni[j], self.lsb_i, self.bits) for j in range(12)]
            if self.inductive:
                top = 2.0 ** (self.bits - 1)
                clipped = [u[j] == -top * self.lsb[j] or u[j] == (top - 1.0) * self.lsb[j]
                           or i[j] == -top * self.lsb_i or i[j] == (top - 1.0) * self.lsb_i
                           for j in range(12)]
        if s.T_cal > 0.0:
            if not self.calibrated and self.phase == IDLE:
                self._calibrate(u, i, h)
            u = [u[j] - self.cal[j] for j in range(12)]
            i = [i[j] - self.cal[12 + j] for j in range(12)]
        t_w = self._search_shift() if s.search_weights else None
        if s.search_Ri:
            ob.update(u, i, h, t_w)
        else:   # B's and D's R i cancel in the sum (opposite currents): their reading noise too
            ob.update(u, [0.0 if j in BD else i[j] for j in range(12)], h, t_w)
        if s.attitude:
            if s.coil_thermal:
                self._coil_temperatures(i, h)
                R_att = self.R_coil
            else:
                R_att = [ob.R_hat] * 12
            self.att.update(u, i, R_att, h, clipped)
        i_prev = self._i
        ph = self.phase
        if ph == RAMP and 0.5 * s.T_hold <= t - self.t0 < s.T_hold:   # steady current
            Sui, Sii, Sic, Scc = self.sums
            for j in AC:
                Sui += u[j] * i[j]
                Sii += i[j] * i[j]
                Sic += i[j] * i_prev[j]
                Scc += i_prev[j] * i_prev[j]
            self.sums = [Sui, Sii, Sic, Scc]
            if s.coil_thermal:
                SD, SE = self.th_sums
                for j in AC:
                    SD += self.D[j] * (i[j] * i[j])
                    SE += self.E * (i[j] * i[j])
                self.th_sums = [SD, SE]
        self.z, self.v = ob.z_hat(), ob.v_hat()
        if (ph == RISE and s.identify and not s.identify_mass and not self.win_done
                and self.z >= s.z_lift):
            self._flight_window(t, i, h)
        if s.identify_mass and not self.mw_done and (
                self.mw_on and ph in (RISE, HOVER) or ph == RISE and self.z >= s.z_lift):
            self._mass_window(t, i, h)
        self.v_f += (h / s.T_v) * (self.v - self.v_f)
        if s.attitude:
            self.theta, self.omega = self.att.angles_rates(max(self.z, 0.0), self.k)

        if ph == IDLE:
            # still: the speed within half the approach speed for t_still (a mover set down
            # tilted first falls onto its face)
            self.v_still += (h / s.T_v) * (self.v - self.v_still)
            self.n_still = self.n_still + 1 if abs(self.v_still) < 0.5 * s.v_approach else 0
            ob.reset()
            self.att.psi[0] = self.att.psi[1] = 0.0   # resting on its face: no roll, pitch
            self.att_xi = [0.0, 0.0, 0.0]
            self.z = self.v = self.v_f = 0.0
            self.win_on = self.win_done = False
            self.w3_on = False
            if not self.mw_done:      # K_f0 and the mass are identified once
                self.mw_on = False
                self.mw_nb = self.mw_ne = -1
            if self.n_still * h < s.t_still or not self.calibrated:
                pass
            elif not self.identified:
                self.phase, self.t0, self.t_q = RAMP, t, -1.0
                self.sums = [0.0, 0.0, 0.0, 0.0]
            elif levitate:
                self._start_rise(t, 0.0, 0.0)
        elif ph == RAMP:
            if s.attitude:
                # still on its face until lift-off: no roll, pitch (nor their torques), and
                # no flux of the R_hat i error before R_hat is identified at lift-off
                self.att.psi[0] = self.att.psi[1] = 0.0
                self.theta[0] = self.theta[1] = self.omega[0] = self.omega[1] = 0.0
            if self.t_q < 0.0 and 8.0 * self.z >= s.z_lift:
                self.t_q = t
            if self.z >= s.z_lift:
                self._identify(t, h)
                self.z, self.v = ob.z_hat(), ob.v_hat()
                if levitate:
                    self._start_rise(t, self.z, self.v)
                elif s.identify_mass:       # an identification flight to z_ce and back
                    self.hop = True
                    self._start_rise(t, self.z, self.v)
                else:
                    self.hop = True
                    self.xi = 0.0
                    self._start_approach(t, self.z, False)
            elif self._ramp_force(t) > s.ramp_end * s.m * s.g:
                self.identified = True      # no lift-off: keep the nominal values
                self.phase = IDLE
        elif ph == RISE:
            if t - self.t0 >= self.T_cur:
                self.phase, self.t0 = HOVER, t
                if self.mw_on and self.mw_nb < 0:     # the rise's window ends in the hover
                    d = self.mw_d
                    self.mw_nb = self.mw_n + max(d, int(round(s.T_settle / h)))
                    self.mw_ne = self.mw_nb + max(2 * d, int(round(s.T_mass / h)))
                    if self.mw_nb - d == self.mw_n:   # the end's speed block starts here
                        self.mw[2] = ob.Lambda
        elif ph == HOVER:
            if levitate:
                self.hop = False            # the identification flight becomes the flight
            if not levitate and (not self.hop or self.w3_on):   # (identified: back down)
                self.phase, self.t0 = DESCENT, t
                self.traj = Quintic(s.z_ce, 0.0, s.z_approach, -s.v_approach, s.T_descent)
            elif s.identify and t - self.t0 >= s.T_settle and s.identify_mass:
                if self.mw_done:
                    self._hover_mass(i, h)
            elif s.identify and t - self.t0 >= s.T_settle:
                i_d = d_current(i, self.c)
                if i_d != 0.0:
                    K_inst = (self.m_hat * s.g / i_d + self.k * ob.Lambda) / 3.0
                    ob.K_hat += (h / s.T_K) * (K_inst - ob.K_hat)
        elif ph == DESCENT:
            if t - self.t0 >= s.T_descent:
                self._start_approach(t, s.z_approach, True)
        elif ph == APPROACH:
            if self.v_f > -0.5 * s.v_approach:
                self.n_still += 1
            else:
                self.n_still, self.armed = 0, True
            if self.armed and self.n_still * h >= s.t_contact:
                # released from below the weight: the amplifier's error cannot lift it again
                self.phase, self.t0 = RELEASE, t
                self.F_rel = min(self.F, RELEASE_START * self.m_hat * s.g)
                ob.reset()
                self.z = self.v = self.v_f = 0.0
        elif ph == RELEASE:
            if t - self.t0 >= s.T_off:
                self.phase, self.hop = IDLE, False

        self._command(t, h)
        self.mode = self._mode()
        return self.mode

    def _command(self, t: float, h: float):
        """The phase's command within the current limit (limits.py); the height error's
        integrator is held while the command saturates (no wind-up)."""
        xi = self._demand(t, h)
        xa = None
        if self.s.attitude and self.phase != IDLE:
            xa = self._attitude_currents(h)
        self._i, self.F, self.saturated = limit_command(self._i, self.F, self.s.i_max)
        if xi is not None and not self.saturated:
            self.xi = xi
        if xa is not None and not self.saturated:
            self.att_xi = xa

    def _demand(self, t: float, h: float) -> float | None:
        """self.F and self._i the phase asks for; the integrator's next value (None: the
        phase has no feedback)."""
        s, ph = self.s, self.phase
        if ph == IDLE:
            self.F = 0.0
            self._i = [0.0] * 12
            return None
        if ph == RAMP:
            self.F = self._ramp_force(t)
            self._i = self._currents_for(self.F, 0.0, s.K_f0)
            return None
        if ph == RELEASE:
            self.F = self.F_rel * max(0.0, 1.0 - (t - self.t0) / s.T_off)
            self._i = self._currents_for(self.F, 0.0, self.obs.K_hat)
            return None
        if ph == HOVER:
            z_ref, v_ref, a_ref = s.z_ce, 0.0, 0.0
        elif ph == APPROACH:
            z_ref, v_ref, a_ref = self.z_a - s.v_approach * (t - self.t0), -s.v_approach, 0.0
        else:   # RISE, DESCENT
            z_ref, v_ref, a_ref = self.traj.at(t - self.t0)
        self.z_ref, self.v_ref = z_ref, v_ref
        e = self.z - z_ref
        xi = self.xi + h * e
        a = a_ref - self.kp * e - self.kd * (self.v - v_ref) - self.ki * xi
        self.F = self.m_hat * (s.g + a)
        self._i = self._currents_for(self.F, max(self.z, 0.0), self.obs.K_hat)
        return xi

    def _attitude_currents(self, h: float) -> list[float]:
        """Add the torques -J (k_p theta + k_d omega [+ k_i int theta]) of the attitude loops
        (poles of (s + w_a)^2 [(s + w_i)]) through the patterns, at the estimated height;
        returns the integrals' next values."""
        f = math.exp(-self.k * max(self.z, 0.0))
        G = (G_ROLL, G_PITCH, G_YAW)
        i = list(self._i)
        xa = [0.0, 0.0, 0.0]
        for a in range(3):
            T = -self.J[a] * (self.kp_a * self.theta[a] + self.kd_a * self.omega[a])
            if self.ki_a > 0.0:
                xa[a] = self.att_xi[a] + h * self.theta[a]
                T -= self.J[a] * self.ki_a * xa[a]
            I_a = T / (G[a] * f)
            P = self.P[a]
            for j in range(12):
                i[j] += I_a * P[j]
        self._i = i
        return xa

    def _mode(self) -> int:
        ph = self.phase
        if ph in (IDLE, RAMP) or self.hop:
            return LANDED
        if ph == RISE:
            return RISING
        if ph == HOVER:
            return HOVERING
        return DESCENDING

    def currents(self) -> list[float]:
        return self._i

    def force_command(self) -> float:
        return self.F


def simulate(logic: ObserverLogic, plant, t_stop: float, dt: float, t_up: float,
             t_down: float, decimation: int = 1) -> dict:
    """The whole loop in one process (controller, then plant, per sample; the order of
    scenarios/observer_takeoff_hover_landing.json), `levitate` true for t_up <= t < t_down.

    Returns arrays sampled every `decimation` steps: t, z, vz, v_impact, contact, mode,
    phase, z_hat, v_hat, K_hat, R_hat.
    """
    import numpy as np

    n = int(round(t_stop / dt))
    k_up, k_down = int(round(t_up / dt)), int(round(t_down / dt))
    names = ("t", "z", "vz", "v_impact", "contact", "mode", "phase", "z_hat", "v_hat",
             "K_hat", "R_hat")
    rows = n // decimation + 1
    out = {name: np.zeros(rows) for name in names}
    mv = plant.mover

    def record(r, k):
        vals = (k * dt, mv.q[2], mv.qd[2], mv.v_impact, mv.contact, logic.mode, logic.phase,
                logic.z, logic.v, logic.obs.K_hat, logic.obs.R_hat)
        for name, v in zip(names, vals, strict=True):
            out[name][r] = v

    record(0, 0)
    for k in range(n):
        logic.update(k * dt, plant.u.tolist(), plant.i.tolist(), k_up <= k < k_down, dt)
        plant.step(logic.currents(), dt)
        if (k + 1) % decimation == 0:
            record((k + 1) // decimation, k + 1)
    return out


class FlightMetrics(NamedTuple):
    """The issue's targets, measured on one takeoff / hover / landing record."""

    takeoff_time: float     # command -> |z - z_ce| <= tol for good (before the landing) [s]
    hover_dev: float        # max |z - z_ce| from t_cmd + settle to the landing command [m]
    hover_low: float        # min(z - z_ce) there [m]
    hover_high: float       # max(z - z_ce) there [m]
    hover_mean: float       # mean(z - z_ce) there [m]
    touchdown_speed: float  # the largest touchdown speed after the landing command [m/s]
    #                         (an early touch counts; NaN: no touchdown after it)
    touchdown_last: float   # the speed of the last touchdown [m/s]
    landed: bool            # mode landed at the end, mover on the surface


def flight_metrics(t, z, mode, v_impact, z_ce: float, t_cmd: float, settle: float,
                   tol: float = 5e-6) -> FlightMetrics:
    """Measures of one run (arrays sampled every step; mode as in maglev.metrics).

    t_cmd: the takeoff command; the landing command is the first hovering -> descending
    switch after it. settle: the hover is judged from t_cmd + settle (the issue: 1.5 t_run).
    NaN where a phase did not happen.
    """
    import numpy as np

    from .metrics import switch_index

    t, z, mode, v_impact = map(np.asarray, (t, z, mode, v_impact))
    nan = math.nan
    k_up = int(np.searchsorted(t, t_cmd))
    k_dn = switch_index(mode, HOVERING, DESCENDING, k_up)
    if k_dn is None:
        return FlightMetrics(nan, nan, nan, nan, nan, nan, float(v_impact[-1]), False)
    dev = z - z_ce
    bad = np.flatnonzero(np.abs(dev[k_up:k_dn]) > tol)
    t_ok = t[k_up + bad[-1] + 1] if len(bad) else t[k_up]
    if len(bad) and k_up + bad[-1] + 1 >= k_dn:
        t_ok = nan
    sel = slice(int(np.searchsorted(t, t_cmd + settle)), k_dn)
    h = dev[sel]
    if len(h) == 0:
        h = np.array([nan])
    landed = int(mode[-1]) == LANDED and float(z[-1]) <= 1e-9
    # touchdowns after the landing command: where v_impact changes (it holds the last one)
    new = np.flatnonzero(v_impact[k_dn:] != v_impact[k_dn - 1:-1])
    td = float(v_impact[k_dn + new].max()) if len(new) else nan
    return FlightMetrics(float(t_ok - t_cmd), float(np.abs(h).max()), float(h.min()),
                         float(h.max()), float(h.mean()), td, float(v_impact[-1]),
                         bool(landed))
