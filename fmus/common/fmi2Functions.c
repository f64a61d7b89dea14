/* FMI 2.0 co-simulation: a thin adapter from the FMI 2 API to instance.c. */
#include <limits.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "instance.h"

#define INST ((Instance *)c)
#define CHECK(fn, states)                                                                                             \
    if (!c) return fmi2Error;                                                                                          \
    if (instance_not_allowed(INST, fn, states)) return fmi2Error

static void log_fmi2(const Instance *inst, Status status, const char *category, const char *message) {
    fmi2CallbackLogger logger = ((const fmi2CallbackFunctions *)inst->logger_callback)->logger;
    if (logger) logger(inst->env, inst->name, (fmi2Status)status, category, "%s", message);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    CHECK("fmi2SetDebugLogging", ANY_STATE);
    INST->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    fmi2CallbackFunctions *cb;
    Instance *inst;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (fmuType != fmi2CoSimulation) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "%s supports co-simulation only", MODEL_IDENTIFIER);
        return NULL;
    }
    cb = (fmi2CallbackFunctions *)malloc(sizeof(*cb)); /* a copy: the importer's need not outlive this call */
    if (!cb) return NULL;
    *cb = *functions;
    inst = instance_new(instanceName, fmuGUID, log_fmi2, functions->componentEnvironment, cb, loggingOn);
    if (!inst) free(cb);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    free(INST->logger_callback);
    instance_free(INST);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    CHECK("fmi2SetupExperiment", StateInstantiated);
    INST->data.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK("fmi2EnterInitializationMode", StateInstantiated);
    return (fmi2Status)instance_enter_initialization(INST, INST->data.time);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK("fmi2ExitInitializationMode", StateInitializationMode);
    return (fmi2Status)instance_exit_initialization(INST);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK("fmi2Terminate", StateStepMode);
    INST->state = StateTerminated;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK("fmi2Reset", ANY_STATE);
    instance_reset(INST);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    if (!c) return fmi2Error;
    return (fmi2Status)instance_get_reals(INST, "fmi2GetReal", vr, nvr, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    if (!c) return fmi2Error;
    return (fmi2Status)instance_set_reals(INST, "fmi2SetReal", vr, nvr, value);
}

/* fmi2Integer is 32 bits wide: a counter beyond it cannot be read through FMI 2. */
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    size_t i;
    int64_t v;
    if (!c) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (instance_get_integer(INST, "fmi2GetInteger", vr[i], &v) != StatusOK) return fmi2Error;
        if (v < INT_MIN || v > INT_MAX) {
            instance_log(INST, StatusError, "fmi2GetInteger: the value %lld of value reference %u does not fit an "
                         "fmi2Integer", (long long)v, vr[i]);
            return fmi2Error;
        }
        value[i] = (fmi2Integer)v;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    size_t i;
    if (!c) return fmi2Error;
    for (i = 0; i < nvr; i++)
        if (instance_set_integer(INST, "fmi2SetInteger", vr[i], value[i]) != StatusOK) return fmi2Error;
    return fmi2OK;
}

/* This FMU has Real and Integer variables only. */
#define NO_VARIABLES_OF_TYPE(fn, T, CONST)                                                                             \
    fmi2Status fn(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, CONST T value[]) {                      \
        (void)vr;                                                                                                      \
        (void)value;                                                                                                   \
        if (!c) return fmi2Error;                                                                                      \
        if (nvr == 0) return fmi2OK;                                                                                   \
        instance_log(INST, StatusError, #fn ": this FMU has no variables of this type");                               \
        return fmi2Error;                                                                                              \
    }
NO_VARIABLES_OF_TYPE(fmi2GetBoolean, fmi2Boolean, )
NO_VARIABLES_OF_TYPE(fmi2GetString, fmi2String, )
NO_VARIABLES_OF_TYPE(fmi2SetBoolean, fmi2Boolean, const)
NO_VARIABLES_OF_TYPE(fmi2SetString, fmi2String, const)

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK("fmi2GetFMUstate", ANY_STATE);
    return (fmi2Status)instance_get_state(INST, FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CHECK("fmi2SetFMUstate", ANY_STATE);
    return (fmi2Status)instance_set_state(INST, FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    if (!c) return fmi2Error;
    instance_free_state(FMUstate);
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate;
    if (!c) return fmi2Error;
    *size = instance_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    CHECK("fmi2SerializeFMUstate", ANY_STATE);
    return (fmi2Status)instance_serialize(INST, "fmi2SerializeFMUstate", FMUstate, (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate) {
    CHECK("fmi2DeSerializeFMUstate", ANY_STATE);
    return (fmi2Status)instance_deserialize(INST, "fmi2DeSerializeFMUstate", (const unsigned char *)serializedState, size, FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    if (!c) return fmi2Error;
    instance_log(INST, StatusError, "fmi2GetDirectionalDerivative is not provided");
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    if (!c) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    instance_log(INST, StatusError, "fmi2SetRealInputDerivatives: inputs are held constant over a step");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    if (!c) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    instance_log(INST, StatusError, "fmi2GetRealOutputDerivatives is not provided");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c) return fmi2Error;
    return (fmi2Status)instance_do_step(INST, "fmi2DoStep", currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK("fmi2CancelStep", StateStepMode);
    instance_log(INST, StatusError, "fmi2CancelStep: steps are never asynchronous");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    return c ? fmi2Discard : fmi2Error; /* steps are never asynchronous */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (!c) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) {
        *value = INST->data.time;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    return c ? fmi2Discard : fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (!c) return fmi2Error;
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    return c ? fmi2Discard : fmi2Error;
}

/* Model-exchange functions are declared by fmi2Functions.h but not exported: this is a CS-only FMU. */
