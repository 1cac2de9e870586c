"""The takeoff/landing controller's ports and commutation parameters, shared by both
controller FMUs (the port contract: P_z, levitate in; i_*, mode, z_cf, t_run, F_z_cmd out)."""

from fmu_glue import COILS

from maglev.controller import Commutation
from maglev.params import PAPER, PAPER_SCENARIO


def declare(model):
    model.parameter("z_ce", PAPER_SCENARIO.z_ce, "m", "desired air gap")
    model.parameter("m", PAPER.m, "kg", "mover mass the controller assumes")
    model.parameter("g", PAPER.g, "m/s2", "gravitational acceleration")
    model.parameter("tau", PAPER.tau, "m", "pole pitch tau_n")
    model.parameter("K_f0", PAPER.K_f0, "N/A", "force constant at zero gap (Eq 4)")
    model.parameter("K2", PAPER.K2, "1", "torque coefficient K2 / K_t (Eq 4)")
    model.parameter("K3", PAPER.K3, "1", "torque coefficient K3 / K_t (Eq 4)")
    model.parameter("x_hat", 0.0, "m", "in-plane position x the commutation uses")
    model.parameter("y_hat", 0.0, "m", "in-plane position y the commutation uses")
    model.input("P_z", 0.0, "W", "measured mechanical output power of the lift coils")
    model.input("levitate", False, None, "true: go up and hover; false: go down")
    currents = model.output_group([f"i_{c}" for c in COILS], "A",
                                  [f"commanded current of coil {c}" for c in COILS])
    model.output("mode", 0, None, "0 landed, 1 rising, 2 hovering, 3 descending")
    model.output("z_cf", 0.0, "m", "false air-gap point (Eq 14)")
    model.output("t_run", 0.0, "s", "rise and descent time (Eq 15)")
    model.output("F_z_cmd", 0.0, "N", "lift force the current distribution is computed for")
    return currents


def commutation(model) -> Commutation:
    return Commutation(model.tau, model.K_f0, model.K2, model.K3, model.x_hat, model.y_hat)


def step(model, current_time):
    logic = model.logic
    model.mode = logic.update(current_time, model.P_z, model.levitate)
    model._currents[:] = logic.currents().tolist()
    model.F_z_cmd = logic.force_command()
