"""Plant FMU: the mover-plus-stator electromechanics (adapter over maglev.plant.Plant)."""

import numpy as np
from fmu_glue import COILS, fail, paper_experiment
from fmu_glue import Model as Fmi2Slave

from maglev.dynamics import Body
from maglev.params import PAPER, PAPER_SCENARIO, MotorParams
from maglev.plant import Plant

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


class MaglevPlanarMotor(Fmi2Slave):
    author = "maglev-cosim"
    description = ("Moving-coil maglev planar motor: 4 x 3 ironless coils over a 2D Halbach "
                   "array (first harmonic), 6-DOF mover with held DOFs, stator contact, "
                   "current amplifier with random relative error")
    default_experiment = paper_experiment(1.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, (unit, desc) in GEOMETRY.items():
            self.parameter(name, float(getattr(PAPER, name)), unit, desc)
        self.parameter("n_turns", PAPER.n_turns, None, "turns per coil")
        for name, unit in zip(DOFS, ("m", "m", "m", "rad", "rad", "rad"), strict=True):
            self.parameter(f"{name}0", 0.0, unit, f"initial {name}")
        for name in DOFS:
            self.parameter(f"free_{name}", name == "z", None,
                           f"true: {name} moves freely; false: held at its initial value "
                           "by an ideal servo")
        self.parameter("restitution", 0.0, "1", "coefficient of restitution at touchdown")
        self.parameter("L_coil", 0.0, "H", "coil inductance (0 in the paper)")
        self.parameter("amp_err", PAPER_SCENARIO.force_err, "1",
                       "size of the amplifier's relative current error (uniform: half-width; "
                       "gaussian: standard deviation); 0 turns it off")
        self.parameter("amp_err_dist", "uniform", None, "uniform or gaussian")
        self.parameter("amp_err_per_coil", False, None,
                       "false: one error for all coils per sample (the paper's levitation-force "
                       "error); true: one per coil")
        self.parameter("seed", 0, None, "seed of the amplifier error sequence")
        self.parameter("n_sub", 1, None, "RK4 steps per communication step")

        self._i_cmd = self.input_group([f"i_{c}" for c in COILS], "A",
                                       [f"commanded current of coil {c}" for c in COILS])
        self._pose = self.output_group(DOFS, ("m",) * 3 + ("rad",) * 3,
                                       "mover pose (ZYX angles): {name}")
        self._rates = self.output_group(RATES, ("m/s",) * 3 + ("rad/s",) * 3,
                                        "mover velocity and angular velocity, world axes: "
                                        "{name}")
        self._u = self.output_group([f"u_{c}" for c in COILS], "V",
                                    [f"terminal voltage of coil {c}" for c in COILS])
        self._i = self.output_group([f"i_meas_{c}" for c in COILS], "A",
                                    [f"delivered current of coil {c}" for c in COILS])
        self._wrench = self.output_group(("Fx", "Fy", "Fz", "Tx", "Ty", "Tz"),
                                         ("N",) * 3 + ("N.m",) * 3,
                                         "coil wrench on the mover (world axes, torque about "
                                         "the mover origin): {name}")
        self.output("contact", True, None, "the mover rests on the stator surface")
        self.output("v_impact", 0.0, "m/s", "speed at the last touchdown")
        self.plant = None

    def exit_initialization_mode(self):
        try:
            params = MotorParams(**{n: getattr(self, n) for n in GEOMETRY},
                                 n_turns=self.n_turns)
            if self.n_turns != int(self.n_turns):
                raise ValueError(f"parameter n_turns = {self.n_turns!r} must be an integer")
            body = Body.from_params(params, free=[getattr(self, f"free_{d}") for d in DOFS],
                                    restitution=self.restitution)
            q0 = np.array([getattr(self, f"{d}0") for d in DOFS], float)
            self.plant = Plant(params, body, q0, n_sub=self.n_sub, inductance=self.L_coil,
                               amp_err=self.amp_err, amp_dist=self.amp_err_dist,
                               amp_per_coil=self.amp_err_per_coil, seed=self.seed)
        except ValueError as e:
            fail("MaglevPlanarMotor", str(e))
        self._publish()

    def do_step(self, current_time, step_size):
        self.plant.step(self._i_cmd, step_size)
        self._publish()
        return True

    def _publish(self):
        p = self.plant
        mv = p.mover
        self._pose[:] = mv.q.tolist()
        self._rates[:] = mv.twist().tolist()
        self._u[:] = p.u.tolist()
        self._i[:] = p.i.tolist()
        self._wrench[:] = p.wrench.tolist()
        self.contact = mv.contact
        self.v_impact = mv.v_impact
