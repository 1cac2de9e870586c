"""Plant FMU: the mover-plus-stator electromechanics (adapter over maglev.plant.Plant).
Its variables are declared in models/interface.py."""

import numpy as np
from fmu_glue import Model as Fmi2Slave
from fmu_glue import fail
from interface import DOFS, GEOMETRY

from maglev.domain import current_error
from maglev.dynamics import Body
from maglev.noise import STREAMS
from maglev.params import MotorParams
from maglev.plant import LoopOptions, Plant, ThermalOptions
from maglev.power import reading_offsets


class MaglevPlanarMotor(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.plant = None

    def initialize(self):
        try:
            params = MotorParams(**{n: getattr(self, n) for n in GEOMETRY},
                                 n_turns=self.n_turns, field_model=self.choice("field_model"),
                                 halbach_order=self.halbach_order,
                                 coil_model=self.choice("coil_model"))
            body = Body.from_params(params, free=[getattr(self, f"free_{d}") for d in DOFS],
                                    restitution=self.restitution,
                                    com=(self.com_x, self.com_y, self.com_z),
                                    foot=(self.foot_x, self.foot_y),
                                    mu_static=self.mu_static, mu_kinetic=self.mu_kinetic)
            q0 = np.array([getattr(self, f"{d}0") for d in DOFS], float)
            loop = LoopOptions(self.loop_rate, self.loop_bandwidth, self.U_max, self.gain_err,
                               self.offset_err, self.noise_rms, self.noise_bandwidth)
            temps = ThermalOptions(self.thermal, self.alpha_R, self.T_coil0, self.T_mover,
                                   self.C_th, self.R_th, self.beta_Kf, self.T_magnet0,
                                   self.T_magnet_ref, self.T_magnet_drift)
            self.plant = Plant(params, body, q0, n_sub=self.n_sub, inductance=self.L_coil,
                               amp_err=self.amp_err, amp_dist=self.choice("amp_err_dist"),
                               amp_per_coil=self.amp_err_per_coil, seed=self.seed,
                               amplifier=self.choice("amplifier"), M_adjacent=self.M_adjacent,
                               M_outer=self.M_outer, loop=loop, temps=temps,
                               M_units=self.M_units, h_max=self.h_max)
            self.offsets = reading_offsets(12, self.offset_u, self.offset_i,
                                           self.offset_u_common, self.seed,
                                           STREAMS["plant_offset"])
        except ValueError as e:
            fail("MaglevPlanarMotor", str(e))
        why = self.plant.domain_error()
        if why:
            fail("MaglevPlanarMotor", f"initial pose: {why}")
        self._publish()

    def do_step(self, current_time, step_size):
        why, t = current_error(self._i_cmd) or self.plant.step_error(step_size), current_time
        if why is None:
            self.plant.step(self._i_cmd, step_size)
            why, t = self.plant.domain_error(), current_time + step_size
            self._publish()
        if why:     # fmi2Error with the message (maglev.domain: where the model holds)
            fail("MaglevPlanarMotor", f"at t = {t:.9g} s: {why}")
        return True

    def _publish(self):
        p = self.plant
        mv = p.mover
        self._pose[:] = mv.q.tolist()
        self._rates[:] = mv.twist().tolist()
        if self.offsets is None:
            self._u[:] = p.u.tolist()
            self._i[:] = p.i.tolist()
        else:       # the drives' readings (maglev.power.reading_offsets)
            self._u[:] = (p.u + self.offsets[0]).tolist()
            self._i[:] = (p.i + self.offsets[1]).tolist()
        self._wrench[:] = p.wrench.tolist()
        self.contact = p.contact
        self.v_impact = mv.v_impact
        self._temperatures[:] = p.T.tolist()
