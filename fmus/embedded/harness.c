/* The module controller on a bare-metal slave: the FMU's own model.c, generated regressor and
 * shared code, without the FMI layer and without a heap (everything below is static).
 *
 * A board's bus driver, or vdcsim's emulator that plays the bus, writes the inputs into vdc_module
 * at the offsets vdc_variable gives and calls, per slave tick, vdc_step then vdc_evaluate; after a
 * new B or D it calls vdc_evaluate again (step 4 runs there). The calls mirror the FMU wrapper's
 * (fmus/common/instance.c), so the outputs equal the FMU's on the same inputs. */
#include "access.h"
#include "model.h"

ModelData vdc_module;
char vdc_message[160]; /* why vdc_initialize or vdc_step failed */

/* Every variable at its start value: then the parameters are written. */
void vdc_reset(void) { access_start_values(&vdc_module); }

/* Check the parameters and start the controller at t = 0: 0, or 1 with vdc_message. */
int vdc_initialize(void) {
    if (model_check(&vdc_module, vdc_message, sizeof(vdc_message))) return 1;
    model_initialize(&vdc_module);
    return 0;
}

/* The outputs from the inputs as they are now. */
void vdc_evaluate(void) { model_evaluate(&vdc_module); }

/* The internal state from t (the last tick's time) to t + h: 0, or 1 with vdc_message. */
int vdc_step(double t, double h) {
    if (model_step(&vdc_module, h, vdc_message, sizeof(vdc_message))) return 1;
    vdc_module.time = t + h;
    return 0;
}

/* Where the variable of value reference vr lives in vdc_module: its byte offset and *kind (0 a
 * vdc_real, 1 a double in s, 2 an int64_t), or -1 for no such variable. */
long vdc_variable(unsigned int vr, int *kind) {
    const VariableInfo *v;
    if (vr < 1 || vr > sizeof(VARIABLES) / sizeof(VARIABLES[0])) return -1;
    v = &VARIABLES[vr - 1];
    *kind = v->type == TypeInteger ? 2 : v->seconds;
    return (long)v->offset;
}

/* sizeof(vdc_real): which build this is (4 single, 8 double). */
unsigned int vdc_real_size(void) { return sizeof(vdc_real); }
