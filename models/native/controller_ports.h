/* What both controller FMUs do with their shared ports (declared first, in the same order,
 * by both interfaces in models/interface.py): the commutation parameters, and one step of
 * the state machine onto the outputs. Compiled with each controller's variables.h. */
#ifndef CONTROLLER_PORTS_H
#define CONTROLLER_PORTS_H

#include "controller.h"
#include "model.h"

Commutation ports_commutation(const Values *v);
void ports_step(Values *v, Logic *lg, double t);

#endif
