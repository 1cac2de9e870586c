"""What both controller FMUs do with their shared ports (declared in models/interface.py):
the commutation parameters, and one step of the state machine onto the outputs."""

from maglev.controller import Commutation


def commutation(model) -> Commutation:
    return Commutation(model.tau, model.K_f0, model.K2, model.K3, model.x_hat, model.y_hat)


def step(model, current_time):
    logic = model.logic
    model.mode = logic.update(current_time, model.P_z, model.levitate)
    model._currents[:] = logic.currents().tolist()
    model.F_z_cmd = logic.force_command()
    model.saturated = logic.saturated()
