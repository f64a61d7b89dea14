/* The tiny model API every FMU implements in its model.c: pure computations on ModelData.
 * The wrapper (instance.c and fmi2Functions.c / fmi3Functions.c) owns the call sequence. */
#ifndef VDC_MODEL_H
#define VDC_MODEL_H

#include "config.h"

/* Check the parameters; on a problem write a message naming the parameter and return non-zero. */
int model_check(const ModelData *m, char *msg, size_t len);

/* Prepare internal state from the (now fixed) parameters at the start time. */
void model_initialize(ModelData *m);

/* Compute the outputs from the inputs and the internal state at m->time. */
void model_evaluate(ModelData *m);

/* Advance the internal state from m->time by h > 0; non-zero (with a message) on failure. */
int model_step(ModelData *m, double h, char *msg, size_t len);

#endif
