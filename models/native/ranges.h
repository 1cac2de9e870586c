/* The physical ranges of a model's Real parameters, checked after the model's own checks at
 * initialisation, and the values of its choice parameters (compiled with each model's
 * variables.h). */
#ifndef RANGES_H
#define RANGES_H

#include "model.h"

/* 0, or 1 with "<Model>: parameter m = 1e+300 is outside its range [0.001, 1000.0] kg" */
int check_ranges(const Values *v, char *msg);

/* The choice parameters (FMI Enumerations, variables.h CHOICES), checked first at
 * initialisation: 0, or 1 with "<Model>: parameter amplifier = 3 must be one of 1 (ideal),
 * 2 (current_loop)" (interface.choice_error's message) */
int check_choices(const Values *v, char *msg);

#endif
