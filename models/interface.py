"""The five FMUs' interfaces, declared once: names, causalities, start values, units and
descriptions, in value-reference order.

Both flavours are built from this: the pythonfmu scripts register their variables from it
(models/fmu_glue.py), the native build writes variables.h and modelDescription.xml from it
(models/build_native.py). Start values come from maglev.params, where each default lives.
"""

from __future__ import annotations

from dataclasses import dataclass

from maglev.electrics import AMPLIFIERS
from maglev.limits import I_MAX
from maglev.noise import DISTRIBUTIONS
from maglev.params import COIL_MODELS, FIELD_MODELS, PAPER, PAPER_SCENARIO
from maglev.plant import LoopOptions, ThermalOptions
from maglev.power import ERROR_MODELS, OFFSETS, SENSING

COILS = tuple(f"{u}{j}" for u in "ABCD" for j in (1, 2, 3))   # the port contract's order
LIFT_COILS = COILS[0:3] + COILS[6:9]                           # units A and C
AUTHOR = "maglev-cosim"
TYPES = {float: "Real", int: "Integer", bool: "Boolean", str: "String"}
# The choice parameters' FMI enumeration types: type name -> item names, from the one list of
# src/maglev where each option is defined. Item k (from 1, as Modelica numbers them) has the
# value k; the native model reads that integer, the pythonfmu one maps it back to the name.
CHOICES = {
    "Amplifier": AMPLIFIERS, "Distribution": DISTRIBUTIONS, "FieldModel": FIELD_MODELS,
    "CoilModel": COIL_MODELS, "ErrorModel": ERROR_MODELS,
}


@dataclass(frozen=True)
class Variable:
    name: str
    causality: str                      # parameter | input | output
    start: float | int | bool | str     # its Python type gives the FMI type
    unit: str | None                    # Reals only
    description: str
    group: str | None = None            # consecutive Reals read/written as one array
    min: float | None = None            # physical range of a Real parameter (RANGES)
    max: float | None = None
    # an output: the inputs it depends on directly at a communication point (feedthrough,
    # FMI's ModelStructure dependencies). Our co-simulation outputs change only in doStep:
    # none, the default
    depends_on: tuple[str, ...] = ()
    # a choice parameter: its enumeration type (a key of CHOICES); start is the item's name
    choice: str | None = None

    @property
    def type(self) -> str:
        return "Enumeration" if self.choice else TYPES[type(self.start)]

    @property
    def items(self) -> tuple[str, ...]:
        """A choice's item names; item k (from 1) has the value k."""
        return CHOICES[self.choice] if self.choice else ()

    @property
    def start_value(self):
        """The start as FMI carries it (a choice: its item's value)."""
        return self.items.index(self.start) + 1 if self.choice else self.start

    @property
    def variability(self) -> str:
        if self.causality == "parameter":
            return "fixed"
        return "continuous" if self.type == "Real" else "discrete"


@dataclass(frozen=True)
class Interface:
    name: str
    description: str
    stop_time: float                    # DefaultExperiment (from 0, the paper's sample)
    variables: tuple[Variable, ...]

    @property
    def step_size(self) -> float:
        return PAPER_SCENARIO.dt

    def feedthrough(self, output: Variable) -> list[Variable]:
        """The inputs an output depends on directly (its depends_on), in declaration order:
        the dependencies of FMI's ModelStructure Outputs."""
        inputs = {v.name: v for v in self.variables if v.causality == "input"}
        bad = [n for n in output.depends_on if n not in inputs]
        if bad:
            raise ValueError(f"{self.name}: output {output.name} depends on {', '.join(bad)}, "
                             "not inputs of the model")
        return [v for v in self.variables if v.name in output.depends_on]

    def initial_dependencies(self, output: Variable) -> list[Variable]:
        """What an output's initial value is computed from at the end of initialisation:
        the parameters (initial exact, the only other knowns there) and its direct inputs,
        in declaration order: the dependencies of FMI's InitialUnknowns."""
        direct = self.feedthrough(output)
        return [v for v in self.variables if v.causality == "parameter" or v in direct]

    def groups(self) -> dict[str, list[Variable]]:
        out: dict[str, list[Variable]] = {}
        for v in self.variables:
            if v.group:
                out.setdefault(v.group, []).append(v)
        return out


# Physical ranges of Real parameters (issue 23), inclusive, by name in every FMU that has the
# parameter. A value the physics accepts but the range does not is refused at initialisation
# with the range in the message (range_error; C: models/native/ranges.c, from the table the
# build writes into variables.h); both flavours write them as min/max in modelDescription.xml.
TEMPERATURE = (200.0, 500.0)   # [K] where the linear R(T) of copper and K_f(T) of NdFeB are used
RANGES = {
    "m": (1e-3, 1e3),            # [kg] a mover of 1 g to 1 t (the paper's: 4.31 kg)
    "g": (0.1, 100.0),           # [m/s2]
    "Ixx": (1e-6, 1e3), "Iyy": (1e-6, 1e3), "Izz": (1e-6, 1e3),   # [kg m2]
    "R": (1e-3, 1e3), "R_hat": (1e-3, 1e3), "R_nom": (1e-3, 1e3),  # [Ohm]
    "T_coil0": TEMPERATURE, "T_mover": TEMPERATURE, "T_magnet0": TEMPERATURE,
    "T_magnet_ref": TEMPERATURE,
    # conductors' resistance rises with temperature; <= 0.01 / K keeps R(T) > 0 down to
    # 193 K, below every temperature of the range (copper: 3.93e-3)
    "alpha_R": (0.0, 0.01),
    # every magnet's remanence falls with temperature (NdFeB -1.2e-3, ferrite -2e-3 / K);
    # >= -3e-3 / K keeps K_f > 0 across the 300 K of the range
    "beta_Kf": (-3e-3, 0.0),
    # positions within a stator of at most 2 m x 2 m (the field model is the infinite
    # array's, periodic in x and y)
    "x0": (-1.0, 1.0), "y0": (-1.0, 1.0), "x_hat": (-1.0, 1.0), "y_hat": (-1.0, 1.0),
    # the plant's longest internal step: 10 ns (1000 per paper sample) to 1 s (one RK4 step
    # for any communication step up to 1 s)
    "h_max": (1e-8, 1.0),
    # Coulomb coefficients of dry contacts stay below ~1.5 (rubber); mu_kinetic <= mu_static
    # is checked by the model (maglev.dynamics.Body)
    "mu_static": (0.0, 10.0), "mu_kinetic": (0.0, 10.0),
}


def _param(name, start, unit, description):
    lo, hi = RANGES.get(name, (None, None)) if isinstance(start, float) else (None, None)
    return Variable(name, "parameter", start, unit, description, min=lo, max=hi)


def range_error(iface: Interface, values) -> str | None:
    """The first parameter outside its range, as 'parameter m = 1e+300 is outside its range
    [0.001, 1000.0] kg', or None; values: name -> value."""
    for v in iface.variables:
        if v.min is None:
            continue
        x = float(values[v.name])
        if not v.min <= x <= v.max:
            return (f"parameter {v.name} = {x!r} is outside its range [{v.min!r}, {v.max!r}]"
                    + range_unit(v))
    return None


def choice_error(iface: Interface, values) -> str | None:
    """The first choice parameter whose value is not one of its items, as 'parameter
    amplifier = 3 must be one of 1 (ideal), 2 (current_loop)', or None; values: name -> int."""
    for v in iface.variables:
        if v.choice and values[v.name] not in range(1, len(v.items) + 1):
            return (f"parameter {v.name} = {values[v.name]} must be one of "
                    + ", ".join(f"{k} ({n})" for k, n in enumerate(v.items, 1)))
    return None


def _choice(name, choice, start, description):
    if start not in CHOICES[choice]:
        raise ValueError(f"{name}: start {start!r} is not an item of {choice}")
    return Variable(name, "parameter", start, None, description, choice=choice)


def range_unit(v: Variable) -> str:
    """' kg' after a range, nothing for dimensionless values."""
    return "" if v.unit in (None, "1") else f" {v.unit}"


def _group(group, causality, names, unit, descriptions):
    units = unit if isinstance(unit, tuple) else (unit,) * len(names)
    return [Variable(n, causality, 0.0, u, d, group)
            for n, u, d in zip(names, units, descriptions, strict=True)]


def _coil_group(group, causality, prefix, coils, what):
    return _group(group, causality, [f"{prefix}{c}" for c in coils],
                  "V" if prefix.startswith("u_") else "A", [f"{what} {c}" for c in coils])


# --- plant ---------------------------------------------------------------------------------
GEOMETRY = {  # MotorParams field -> (unit, description)
    "tau": ("m", "pole pitch tau_n of the Halbach array"),
    "K_f0": ("N/A", "coil force constant at zero gap (negative: counter-clockwise current)"),
    "m": ("kg", "mover mass"),
    "g": ("m/s2", "gravitational acceleration"),
    "R": ("Ohm", "coil resistance"),
    "h_coil": ("m", "coil thickness"),
    "L_side": ("m", "length of a coil's straight sides (a multiple of 2 tau keeps end turns "
                    "neutral)"),
    "c_bundle": ("m", "bundle width of one coil side"),
    "side_spacing": ("m", "centre distance of a coil's two sides"),
    "Y0": ("m", "units A and C sit at (0, +Y0) and (0, -Y0) in the mover frame"),
    "X0": ("m", "units B and D sit at (+X0, 0) and (-X0, 0) in the mover frame"),
    "Ixx": ("kg.m2", "mover principal moment of inertia about its x axis"),
    "Iyy": ("kg.m2", "mover principal moment of inertia about its y axis"),
    "Izz": ("kg.m2", "mover principal moment of inertia about its z axis"),
}
DOFS = ("x", "y", "z", "roll", "pitch", "yaw")
RATES = ("vx", "vy", "vz", "wx", "wy", "wz")
WRENCH = ("Fx", "Fy", "Fz", "Tx", "Ty", "Tz")


def _electrics_and_temperatures() -> list[Variable]:
    """Options of the plant (issue 13): the current-loop amplifier and the temperatures.
    Their defaults keep the paper's model; temperatures in K like every variable (SI)."""
    lp, tp = LoopOptions(), ThermalOptions()
    return [
        _choice("amplifier", "Amplifier", "ideal",
               "ideal: i = i_cmd (1 + amp_err error) every sample (the paper's); "
               "current_loop: a PI current loop per coil on the coils' R-L with supply limit "
               "and sensing errors (needs L_coil > 0; amp_err is not used)"),
        _param("M_adjacent", 0.0, "H", "mutual inductance of adjacent coils of a unit (the "
               "geometry gives -0.281 mH beside L_coil = 1.50 mH: "
               "maglev.electrics.unit_inductance_matrix)"),
        _param("M_outer", 0.0, "H", "mutual inductance of a unit's two outer coils (the "
               "geometry gives -0.0379 mH)"),
        _param("M_units", False, None, "true: the coupling between coils of different units "
               "from the geometry (maglev.electrics.unit_coupling; A3-B3 -24.3 uH), in the "
               "current loop and the coil voltages (needs L_coil > 0); false: none, the paper's"),
        _param("loop_rate", lp.loop_rate, "Hz", "current loop: PI update rate (round(step x "
               "loop_rate) periods per communication step)"),
        _param("loop_bandwidth", lp.bandwidth, "Hz", "current loop: closed-loop bandwidth f "
               "(Kp = 2 pi f L_coil, Ki = 2 pi f R: the PI zero cancels the coil pole)"),
        _param("U_max", lp.U_max, "V", "current loop: supply voltage limit +-U_max"),
        _param("gain_err", lp.gain_err, "1", "current loop: standard deviation of each coil's "
               "current-sense gain error (drawn once from the seed)"),
        _param("offset_err", lp.offset_err, "A", "current loop: standard deviation of each "
               "coil's current-sense offset (drawn once from the seed)"),
        _param("noise_rms", lp.noise_rms, "A", "current loop: rms of the current-sense noise "
               "(first-order filtered white noise)"),
        _param("noise_bandwidth", lp.noise_bandwidth, "Hz",
               "current loop: bandwidth of the current-sense noise"),
        _param("thermal", tp.enabled, None, "true: each coil's temperature follows its "
               "i^2 R(T) (lumped model: C_th, R_th to T_mover); false: it stays at T_coil0"),
        _param("alpha_R", tp.alpha_R, "1/K", "temperature coefficient of the coils' "
               "resistance (copper): R(T) = R (1 + alpha_R (T - 293.15 K))"),
        _param("T_coil0", tp.T_coil0, "K", "initial coil temperature (R is the resistance at "
               "293.15 K = 20 degC)"),
        _param("T_mover", tp.T_mover, "K", "temperature of the mover body the coils cool to"),
        _param("C_th", tp.C_th, "J/K", "heat capacity of one coil (its copper, 6.2 cm3 from R, "
               "n_turns and the mean turn)"),
        _param("R_th", tp.R_th, "K/W", "thermal resistance from a coil to the mover body "
               "(0.5 mm of epoxy over the coil's footprint)"),
        _param("beta_Kf", tp.beta_Kf, "1/K", "temperature coefficient of the force constant "
               "(NdFeB remanence): K_f = K_f0 (1 + beta_Kf (T_magnet - T_magnet_ref))"),
        _param("T_magnet0", tp.T_magnet0, "K", "magnet temperature at t = 0"),
        _param("T_magnet_ref", tp.T_magnet_ref, "K", "magnet temperature at which K_f = K_f0"),
        _param("T_magnet_drift", tp.T_magnet_drift, "K/s",
               "linear drift of the magnet temperature"),
    ]


def _field_and_coils() -> list[Variable]:
    """Options of the plant (issue 13): the stator field and the coil model (docs/physics.md,
    "Field harmonics and nested-turn coils"); the defaults are the paper's model."""
    return [
        _choice("field_model", "FieldModel", PAPER.field_model,
               "first_harmonic: the paper's field; halbach: the modes of a 2D Halbach array "
               "fitted to magpylib (maglev.halbach_modes), the fundamental as first_harmonic"),
        _param("halbach_order", PAPER.halbach_order, None,
               "halbach: the modes (m, n) with m^2 + n^2 <= halbach_order^2 (1 to 32; 32 is "
               "within 1 % of magpylib's |B| over 0.5-3 mm)"),
        _choice("coil_model", "CoilModel", PAPER.coil_model,
               "bars: each coil four rectangular bars (the paper's); turns: nested rectangular "
               "turns with end turns filling the bundle"),
    ]


def _mass_properties() -> list[Variable]:
    """Options of the plant (issue 13): the centre of mass and the footprint (docs/physics.md,
    "Mass properties and corner contact"); zeros are the paper's model."""
    com = "centre of mass in the mover frame (0: the coil-face origin; Ixx, Iyy, Izz are about it)"
    foot = ("half-size of the mover's bottom face: with rotations free or held tilted it touches "
            "the stator at its four corners (foot_x = foot_y = 0: at the origin, the paper's)")
    return [_param("com_x", 0.0, "m", f"{com}: x"), _param("com_y", 0.0, "m", f"{com}: y"),
            _param("com_z", 0.0, "m", f"{com}: z (above the coil plane: > 0)"),
            _param("foot_x", 0.0, "m", f"{foot}: along x"),
            _param("foot_y", 0.0, "m", f"{foot}: along y"),
            _param("mu_static", 0.0, "1", "Coulomb friction at the contact(s), static "
                   "coefficient: a resting mover's free x, y, yaw stick while the friction "
                   "that holds them is within mu_static N (0: frictionless, the paper's)"),
            _param("mu_kinetic", 0.0, "1", "Coulomb friction, kinetic coefficient (<= "
                   "mu_static): mu_kinetic N against the slip velocity")]


def _plant() -> Interface:
    v = [_param(n, float(getattr(PAPER, n)), u, d) for n, (u, d) in GEOMETRY.items()]
    v.append(_param("n_turns", PAPER.n_turns, None, "turns per coil"))
    v += [_param(f"{d}0", 0.0, u, f"initial {d}")
          for d, u in zip(DOFS, ("m",) * 3 + ("rad",) * 3, strict=True)]
    v += [_param(f"free_{d}", d == "z", None, f"true: {d} moves freely; false: held at its "
                 "initial value by an ideal servo") for d in DOFS]
    v += [_param("restitution", 0.0, "1", "coefficient of restitution at touchdown"),
          _param("L_coil", 0.0, "H", "coil inductance (0 in the paper)"),
          _param("amp_err", PAPER_SCENARIO.amp_err, "1",
                 "size of the amplifier's relative current error (uniform: half-width; "
                 "gaussian: standard deviation); 0 turns it off"),
          _choice("amp_err_dist", "Distribution", "uniform",
                  "distribution of the amplifier's error (see amp_err)"),
          _param("amp_err_per_coil", False, None,
                 "false: one error for all coils per sample (the paper's levitation-force "
                 "error); true: one per coil"),
          _param("seed", 0, None, "seed of the amplifier's random errors (the ideal "
                 "amplifier's error sequence; the current loop's sensing gains, offsets and "
                 "noise)"),
          _param("h_max", PAPER_SCENARIO.dt, "s", "longest internal step: the mover, the "
                 "coil temperatures and the K_f scale advance in ceil(h / h_max) equal steps "
                 "per communication step h (current loop: per loop period), the amplifier's "
                 "error and the currents held over h, so that the results do not depend on "
                 "the host's step (default: the paper's sampling)"),
          _param("n_sub", 1, None, "RK4 steps per internal step (see h_max)")]
    v += _electrics_and_temperatures()
    v += _field_and_coils()
    v += _mass_properties()
    v += _reading_offsets("the u_* and i_meas_* outputs as the drives read them (the current "
                          "loop's own sensing: offset_err)")
    v += _coil_group("i_cmd", "input", "i_", COILS, "commanded current of coil")
    v += _group("pose", "output", DOFS, ("m",) * 3 + ("rad",) * 3,
                [f"mover pose (ZYX angles): {d}" for d in DOFS])
    v += _group("rates", "output", RATES, ("m/s",) * 3 + ("rad/s",) * 3,
                [f"mover velocity and angular velocity, world axes: {r}" for r in RATES])
    v += _coil_group("u", "output", "u_", COILS, "terminal voltage of coil")
    v += _coil_group("i", "output", "i_meas_", COILS, "delivered current of coil")
    v += _group("wrench", "output", WRENCH, ("N",) * 3 + ("N.m",) * 3,
                [f"coil wrench on the mover (world axes, torque about the mover origin): {w}"
                 for w in WRENCH])
    v += [Variable("contact", "output", True, None, "the mover rests on the stator "
                   "surface at the step's end, or touched it during the step (then v_impact "
                   "changes at the same sample)"),
          Variable("v_impact", "output", 0.0, "m/s", "speed at the last touchdown")]
    v += _group("temperatures", "output", [f"T_{c}" for c in COILS], "K",
                [f"temperature of coil {c} (T_coil0 while the thermal model is off)"
                 for c in COILS])
    return Interface(
        "MaglevPlanarMotor",
        "Moving-coil maglev planar motor: 4 x 3 ironless coils over a 2D Halbach array (first "
        "harmonic), 6-DOF mover with held DOFs, stator contact, current amplifier with random "
        "relative error", 1.1, tuple(v))


def _reading_offsets(readings: str) -> list[Variable]:
    """Constant offsets of the readings, each channel's drawn once from the seed
    (maglev.power.reading_offsets); zeros: none."""
    return [_param("offset_u", OFFSETS["offset_u"], "V", f"{readings}: each u channel's "
                   "constant offset, uniform on +-offset_u, drawn once per channel from the "
                   "seed (0: none)"),
            _param("offset_i", OFFSETS["offset_i"], "A", f"{readings}: each i channel's "
                   "constant offset, uniform on +-offset_i, drawn once per channel from the "
                   "seed (0: none)"),
            _param("offset_u_common", OFFSETS["offset_u_common"], "V", f"{readings}: one "
                   "constant offset on every u channel, added to the drawn ones (0: none)")]


# --- estimator -----------------------------------------------------------------------------
def _estimator() -> Interface:
    v = [_param("R_hat", PAPER.R, "Ohm", "coil resistance the estimator assumes"),
         _choice("error_model", "ErrorModel", "paper",
                "none; paper: relative zero-mean uniform error on P_z every sample; sensor: "
                "gaussian noise on each u and i channel, then ADC quantisation; adc: u and i "
                "as read by an ADC (adc_* parameters)"),
         _param("power_err", PAPER_SCENARIO.power_err, "1",
                "paper model: half-width of the relative error of P_z"),
         _param("sigma_u", 0.0, "V", "sensor model: noise standard deviation on u"),
         _param("sigma_i", 0.0, "A", "sensor model: noise standard deviation on i"),
         _param("lsb_u", 0.0, "V", "sensor model: ADC step of u (0: none)"),
         _param("lsb_i", 0.0, "A", "sensor model: ADC step of i (0: none)"),
         _param("window", 1, None, "moving-average length in samples (1: none)"),
         _param("seed", 0, None, "seed of the measurement error sequence"),
         _param("L_hat", SENSING["L_hat"], "H", "coil inductance the estimator assumes: "
                "subtracts L_hat sum i di/dt, di/dt from successive measured currents (0: no "
                "such term, the paper's estimator)"),
         _param("adc_bits_u", SENSING["adc_bits_u"], None, "adc model: resolution of the u "
                "ADC in bits (bipolar, two's complement)"),
         _param("adc_bits_i", SENSING["adc_bits_i"], None, "adc model: resolution of the i "
                "ADC in bits (bipolar, two's complement)"),
         _param("adc_fs_u", SENSING["adc_fs_u"], "V", "adc model: full scale FS of the u ADC "
                "(LSB = 2 FS / 2^bits, readings clipped to [-FS, FS - LSB])"),
         _param("adc_fs_i", SENSING["adc_fs_i"], "A", "adc model: full scale FS of the i ADC "
                "(LSB = 2 FS / 2^bits, readings clipped to [-FS, FS - LSB])"),
         _param("adc_noise_u", SENSING["adc_noise_u"], "1", "adc model: white gaussian input "
                "noise of the u ADC in LSB rms"),
         _param("adc_noise_i", SENSING["adc_noise_i"], "1", "adc model: white gaussian input "
                "noise of the i ADC in LSB rms"),
         _param("adc_samples", SENSING["adc_samples"], None, "adc model: conversions per "
                "sample, averaged (oversampling N = f_adc dt of the held u and i)")]
    v += _reading_offsets("the u and i inputs as read (before the error model)")
    v += _coil_group("u", "input", "u_", LIFT_COILS, "terminal voltage of coil")
    v += _coil_group("i", "input", "i_", LIFT_COILS, "current of coil")
    v += [Variable("P_z", "output", 0.0, "W",
                   "estimated mechanical output power of the lift coils"),
          Variable("P_elec", "output", 0.0, "W", "electrical input power of the lift coils, "
                   "sum u i"),
          Variable("P_R", "output", 0.0, "W", "resistive loss of the lift coils, R_hat sum i^2")]
    return Interface(
        "PowerEstimator",
        "Mechanical output power of the lift coils (units A and C), P_z = sum(u i - R_hat i^2) "
        "(Eqs 20-25), with measurement error models", 1.1, tuple(v))


# --- controllers ---------------------------------------------------------------------------
def _limit() -> Variable:
    """Every controller's current limit (maglev.limits)."""
    return _param("i_max", I_MAX, "A", "limit of every coil's commanded current: a larger "
                  "command is scaled down as a whole, the force command with it "
                  "(maglev.limits; default the amplifier's U_max / R = 48 V / 2.65 Ohm)")


def _saturated() -> Variable:
    return Variable("saturated", "output", False, None, "the command hit the current limit "
                    "i_max (scaled down)")


def _controller_ports() -> list[Variable]:
    """The takeoff/landing controller's contract and commutation parameters (both)."""
    v = [_param("z_ce", PAPER_SCENARIO.z_ce, "m", "desired air gap"),
         _param("m", PAPER.m, "kg", "mover mass the controller assumes"),
         _param("g", PAPER.g, "m/s2", "gravitational acceleration"),
         _param("tau", PAPER.tau, "m", "pole pitch tau_n"),
         _param("K_f0", PAPER.K_f0, "N/A", "force constant at zero gap (Eq 4)"),
         _param("K2", PAPER.K2, "1", "torque coefficient K2 / K_t (Eq 4)"),
         _param("K3", PAPER.K3, "1", "torque coefficient K3 / K_t (Eq 4)"),
         _param("x_hat", 0.0, "m", "in-plane position x the commutation uses"),
         _param("y_hat", 0.0, "m", "in-plane position y the commutation uses"),
         _limit(),
         Variable("P_z", "input", 0.0, "W", "measured mechanical output power of the lift coils"),
         Variable("levitate", "input", False, None, "true: go up and hover; false: go down")]
    v += _coil_group("currents", "output", "i_", COILS, "commanded current of coil")
    v += [Variable("mode", "output", 0, None, "0 landed, 1 rising, 2 hovering, 3 descending"),
          Variable("z_cf", "output", 0.0, "m", "false air-gap point (Eq 14)"),
          Variable("t_run", "output", 0.0, "s", "rise and descent time (Eq 15)"),
          Variable("F_z_cmd", "output", 0.0, "N",
                   "lift force the current distribution is computed for"),
          _saturated()]
    return v


def _false_gap() -> Interface:
    s = PAPER_SCENARIO
    v = _controller_ports()
    v += [_param("P_zmin", s.P_zmin, "W", "zero-power threshold of the window rule"),
          _param("dT_frac", s.dT_frac, "1", "window half-width Delta T / t_run"),
          _param("t_c", s.t_c, "s", "measurement computing time (condition 2)"),
          _param("power_err", s.power_err, "1", "relative accuracy of the power measurement "
                 "(condition 3: P_zt = power_err P_zmax)"),
          Variable("dT", "output", 0.0, "s", "window half-width Delta T"),
          Variable("P_zmax", "output", 0.0, "W", "largest output power while rising (Eq 27)")]
    return Interface(
        "FalseGapController",
        "Sensorless takeoff and landing by the false air-gap point (Lu & Ruan 2017): z_cf "
        "current for t_run, switched by the zero-power window rule", 1.1, tuple(v))


def _desired_gap() -> Interface:
    return Interface(
        "DesiredGapController",
        "Naive baseline: the current for the desired gap z_ce as soon as `levitate` rises, "
        "cut-off when it falls (the paper's Fig 3). Its z_cf output is z_ce (the height it "
        "assumes) and t_run is 0", 1.0, tuple(_controller_ports()))


# --- observer-based controller (issue 14, docs/observer.md) ---------------------------------
OBSERVER_PARAMS = {  # ObserverSettings field -> (unit, description)
    "z_ce": ("m", "desired air gap"),
    "m": ("kg", "mover mass the controller assumes"),
    "g": ("m/s2", "gravitational acceleration"),
    "tau": ("m", "pole pitch tau_n"),
    "K_f0": ("N/A", "nominal force constant at zero gap (before identification)"),
    "K2": ("1", "torque coefficient K2 / K_t (Eq 4)"),
    "K3": ("1", "torque coefficient K3 / K_t (Eq 4)"),
    "x_hat": ("m", "in-plane position x where the planar position sensor reads 0 (input "
                   "x_sensor); the shipped scenarios hold x_sensor at 0"),
    "y_hat": ("m", "in-plane position y where the planar position sensor reads 0 (input "
                   "y_sensor); the shipped scenarios hold y_sensor at 0"),
    "R_nom": ("Ohm", "nominal coil resistance (before identification)"),
    "identify": (None, "true: identify R and K_f0 by a lift-off ramp before the first takeoff, "
                 "refine K_f0 in flight and in hover; false: nominal values throughout"),
    "T_rise": ("s", "duration of the planned rise (quintic from rest to z_ce)"),
    "T_descent": ("s", "duration of the planned descent to z_approach"),
    "z_approach": ("m", "height where the constant-speed approach begins"),
    "v_approach": ("m/s", "approach speed: the planned touchdown speed"),
    "f_bw": ("1/s", "closed-loop bandwidth in Hz: gains of (s + 2 pi f_bw)^3"),
    "T_id": ("s", "in-flight window at the start of the rise that identifies K_f0"),
    "T_K": ("s", "time constant of the K_f0 refinement in hover"),
    "T_settle": ("s", "hover time before the K_f0 refinement starts"),
    "T_hold": ("s", "lift-off ramp: held at ramp_start m g this long first (R and the "
               "amplifier gain identified over its second half, at steady current)"),
    "ramp_start": ("1", "lift-off ramp: starts at ramp_start m g"),
    "ramp_rate": ("1/s", "lift-off ramp: rises by ramp_rate m g per second"),
    "ramp_end": ("1", "lift-off ramp: gives up (nominal values) above ramp_end m g"),
    "z_lift": ("m", "estimated height that means lift-off"),
    "t_contact": ("s", "stillness during the approach that means contact"),
    "T_v": ("s", "time constant of the low-pass speed estimate the contact detection reads"),
    "T_off": ("s", "force ramp-down after contact"),
    "meas_err": ("1", "half-width of the uniform relative error of each u and i reading, "
                 "every sample (the paper's measurement error; 0: exact)"),
    "adc_bits": (None, "resolution of the ADC of every u and i reading in bits (bipolar, two's "
                 "complement; 0: no ADC)"),
    "adc_fs_u": ("V", "full scale FS of the u ADC (LSB = 2 FS / 2^bits)"),
    "adc_fs_i": ("A", "full scale FS of the i ADC (LSB = 2 FS / 2^bits)"),
    "adc_fs_search": ("V", "full scale of the ADC of the search coils' (B, D) voltages: they "
                      "carry only back-EMF, so a smaller range than the drive coils'"),
    "adc_noise": ("1", "white gaussian input noise of the ADC in LSB rms"),
    "attitude": (None, "true: observe roll, pitch and yaw from the coils' EMF through the "
                 "attitude patterns and hold them with torque currents (rotations free); "
                 "false: the attitude is taken as held"),
    "f_att": ("1/s", "attitude loops' bandwidth in Hz: gains of (s + 2 pi f_att)^2"),
    "Ixx": ("kg.m2", "moment of inertia about x the attitude loop assumes"),
    "Iyy": ("kg.m2", "moment of inertia about y the attitude loop assumes"),
    "Izz": ("kg.m2", "moment of inertia about z the attitude loop assumes"),
    "t_still": ("s", "stillness (estimated speed below v_approach / 2) before leaving idle: "
                "a mover set down tilted first falls onto its face (0: no wait)"),
    "identify_mass": (None, "true: identify K_f0 and the mass (over the lift coils' share "
                      "of the force) from Newton over the rise and the hover's start, neither "
                      "assumed; then a T_correct quintic to the corrected z_ce, and both "
                      "refined in hover (needs identify); false: the mass m is taken as known"),
    "T_mass": ("s", "identify_mass: the hover window of the first solve (also the hover "
               "window's least length before it refines)"),
    "T_correct": ("s", "identify_mass: the quintic from the corrected height estimate to z_ce"),
    "offset_u": ("V", "sensing option: each u reading's constant offset, drawn once per "
                 "channel from the seed, uniform on +-offset_u (0: none)"),
    "offset_i": ("A", "sensing option: each i reading's constant offset, drawn once per "
                 "channel from the seed, uniform on +-offset_i (0: none)"),
    "T_cal": ("s", "the readings' offsets calibrated at rest with no current, averaged over "
              "T_cal after t_still before the first ramp, and subtracted (0: none)"),
    "L_nom": ("H", "attitude loops: the coil self-inductance the controller assumes; the "
              "attitude patterns' inductive voltage L P di/dt (measured currents) is taken off "
              "their EMF (0: none)"),
    "M_adjacent_nom": ("H", "attitude loops: the assumed mutual inductance of adjacent coils "
                       "of a unit"),
    "M_outer_nom": ("H", "attitude loops: the assumed mutual inductance of a unit's outer "
                    "coils"),
    "T_rate": ("s", "attitude loops: the rates from the patterns' EMF low-passed over T_rate "
               "(0: none)"),
    "coil_thermal": (None, "attitude loops: each coil's resistance from a lumped thermal model "
                     "of the coils (heated by the currents read; their common start "
                     "temperature from R_hat at lift-off) instead of the one R_hat; false: "
                     "R_hat for every coil"),
    "alpha_R": ("1/K", "coil_thermal: the copper's temperature coefficient the model assumes"),
    "C_th": ("J/K", "coil_thermal: each coil's heat capacity the model assumes"),
    "R_th": ("K/W", "coil_thermal: each coil's thermal resistance to the mover's body the "
             "model assumes"),
    "T_mover": ("K", "coil_thermal: the mover body's temperature the model assumes"),
    "f_att_i": ("1/s", "attitude loops' integrator pole in Hz: gains of (s + 2 pi f_att)^2 "
                "(s + 2 pi f_att_i), holding each angle estimate at zero against a constant "
                "torque (0: PD only)"),
    "search_Ri": (None, "true: the height's sum over the search coils subtracts R_hat i of B "
                  "and D (as before); false: leaves it out - B's and D's R i cancel in the sum "
                  "(opposite currents), and so does their current readings' noise (off x_hat "
                  "= k tau/2, where B and D carry current)"),
    "search_weights": (None, "true: the search coils' weights w_j + t, t minimising the "
                       "sum's reading noise (the ADC's and meas_err's relative error of R i "
                       "for the commanded currents; every gain and cancellation stays); "
                       "false: w_j"),
}


def _observer() -> Interface:
    from maglev.observer import ObserverSettings

    d = ObserverSettings()
    kept = ("identify", "adc_bits", "attitude", "identify_mass", "coil_thermal",
            "search_Ri", "search_weights")                            # bool and int parameters
    v = [_param(n, getattr(d, n) if n in kept else float(getattr(d, n)), u, desc)
         for n, (u, desc) in OBSERVER_PARAMS.items()]
    v.append(_param("seed", d.seed, None, "seed of the measurement error sequence"))
    v.append(_limit())
    v += _coil_group("u", "input", "u_", COILS, "measured terminal voltage of coil")
    v += _coil_group("i_meas", "input", "i_meas_", COILS, "measured current of coil")
    v.append(Variable("levitate", "input", False, None, "true: go up and hover; false: go "
                      "down"))
    v += [Variable(f"{a}_sensor", "input", 0.0, "m", f"planar position sensor's reading "
                   f"{a}, from {a}_hat (where it reads 0): the commutation and the coil "
                   f"weights use {a}_hat + {a}_sensor, every sample (a non-finite reading "
                   "keeps the last position)") for a in "xy"]
    v += _coil_group("currents", "output", "i_", COILS, "commanded current of coil")
    v += [Variable("mode", "output", 0, None, "0 landed (also while identifying on the "
                   "surface), 1 rising, 2 hovering, 3 descending"),
          Variable("phase", "output", 0, None, "0 idle, 1 lift-off ramp, 2 rise, 3 hover, "
                   "4 descent, 5 approach, 6 release"),
          Variable("z_cf", "output", 0.0, "m", "height the current distribution is computed "
                   "for (here the estimated height; no false air gap)"),
          Variable("t_run", "output", 0.0, "s", "duration of the planned rise (T_rise)"),
          Variable("F_z_cmd", "output", 0.0, "N", "commanded lift force"),
          Variable("z_hat", "output", 0.0, "m", "estimated height (search-coil flux)"),
          Variable("v_hat", "output", 0.0, "m/s", "estimated vertical speed (search-coil EMF)"),
          Variable("z_ref", "output", 0.0, "m", "planned height"),
          Variable("K_hat", "output", 0.0, "N/A", "identified force constant at zero gap"),
          Variable("R_hat", "output", 0.0, "Ohm", "identified coil resistance"),
          _saturated()]
    return Interface(
        "ObserverController",
        "Sensorless takeoff and landing by a search-coil flux observer (issue 14): height "
        "and speed from the back-EMF of the currentless B and D coils, R and K_f identified "
        "by a lift-off ramp and in flight, feedback-linearised PID on a planned rise, hover "
        "and slow approach with contact detection", 1.35, tuple(v))


INTERFACES: dict[str, Interface] = {i.name: i for i in (
    _plant(), _estimator(), _false_gap(), _desired_gap(), _observer())}
