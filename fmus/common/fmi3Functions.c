/* FMI 3.0 co-simulation: a thin adapter from the FMI 3 API to instance.c. */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "instance.h"

#define INST ((Instance *)instance)
#define CHECK(fn, states)                                                                                             \
    if (!instance) return fmi3Error;                                                                                   \
    if (instance_not_allowed(INST, fn, states)) return fmi3Error

/* Report a function this FMU does not provide. */
#define NOT_PROVIDED(fn)                                                                                               \
    if (!instance) return fmi3Error;                                                                                   \
    instance_log(INST, StatusError, fn " is not provided by this co-simulation FMU");                                 \
    return fmi3Error

static void log_fmi3(const Instance *inst, Status status, const char *category, const char *message) {
    fmi3LogMessageCallback logger = (fmi3LogMessageCallback)inst->logger_callback;
    if (logger) logger(inst->env, (fmi3Status)status, category, message);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories;
    (void)categories;
    CHECK("fmi3SetDebugLogging", ANY_STATE);
    INST->logging_on = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", MODEL_IDENTIFIER " supports co-simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath;
    (void)visible;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    if (eventModeUsed) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", MODEL_IDENTIFIER " has no event mode");
        return NULL;
    }
    return instance_new(instanceName, instantiationToken, log_fmi3, instanceEnvironment, (void *)logMessage, loggingOn);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    return fmi3InstantiateModelExchange(instanceName, instantiationToken, resourcePath, visible, loggingOn,
                                        instanceEnvironment, logMessage);
}

void fmi3FreeInstance(fmi3Instance instance) { instance_free(INST); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    CHECK("fmi3EnterInitializationMode", StateInstantiated);
    return (fmi3Status)instance_enter_initialization(INST, startTime);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    CHECK("fmi3ExitInitializationMode", StateInitializationMode);
    return (fmi3Status)instance_exit_initialization(INST);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { NOT_PROVIDED("fmi3EnterEventMode"); }

fmi3Status fmi3Terminate(fmi3Instance instance) {
    CHECK("fmi3Terminate", StateStepMode);
    INST->state = StateTerminated;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    CHECK("fmi3Reset", ANY_STATE);
    instance_reset(INST);
    return fmi3OK;
}

/* Value reference 0 is the independent variable 'time'; every other variable is a scalar Float64. */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    size_t i;
    if (!instance) return fmi3Error;
    if (nValues != nValueReferences) {
        instance_log(INST, StatusError, "fmi3GetFloat64: nValues = %zu, expected %zu (all variables are scalars)",
                     nValues, nValueReferences);
        return fmi3Error;
    }
    for (i = 0; i < nValueReferences; i++) {
        fmi3Status s = valueReferences[i] == 0
                           ? (values[i] = INST->data.time, fmi3OK)
                           : (fmi3Status)instance_get_reals(INST, "fmi3GetFloat64", &valueReferences[i], 1, &values[i]);
        if (s != fmi3OK) return s;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
    size_t i;
    if (!instance) return fmi3Error;
    if (nValues != nValueReferences) {
        instance_log(INST, StatusError, "fmi3SetFloat64: nValues = %zu, expected %zu (all variables are scalars)",
                     nValues, nValueReferences);
        return fmi3Error;
    }
    for (i = 0; i < nValueReferences; i++) {
        if (valueReferences[i] == 0) {
            instance_log(INST, StatusError, "fmi3SetFloat64: 'time' cannot be set");
            return fmi3Error;
        }
    }
    return (fmi3Status)instance_set_reals(INST, "fmi3SetFloat64", valueReferences, nValueReferences, values);
}

fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int64 values[], size_t nValues) {
    size_t i;
    if (!instance) return fmi3Error;
    if (nValues != nValueReferences) {
        instance_log(INST, StatusError, "fmi3GetInt64: nValues = %zu, expected %zu (all variables are scalars)",
                     nValues, nValueReferences);
        return fmi3Error;
    }
    for (i = 0; i < nValueReferences; i++)
        if (instance_get_integer(INST, "fmi3GetInt64", valueReferences[i], &values[i]) != StatusOK) return fmi3Error;
    return fmi3OK;
}

fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Int64 values[], size_t nValues) {
    size_t i;
    if (!instance) return fmi3Error;
    if (nValues != nValueReferences) {
        instance_log(INST, StatusError, "fmi3SetInt64: nValues = %zu, expected %zu (all variables are scalars)",
                     nValues, nValueReferences);
        return fmi3Error;
    }
    for (i = 0; i < nValueReferences; i++)
        if (instance_set_integer(INST, "fmi3SetInt64", valueReferences[i], values[i]) != StatusOK) return fmi3Error;
    return fmi3OK;
}

/* This FMU has Float64 and Int64 variables only. */
#define NO_VARIABLES_OF_TYPE(fn, T, CONST)                                                                             \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,         \
                  CONST T values[], size_t nValues) {                                                                 \
        (void)valueReferences;                                                                                         \
        (void)values;                                                                                                  \
        (void)nValues;                                                                                                 \
        if (!instance) return fmi3Error;                                                                               \
        if (nValueReferences == 0) return fmi3OK;                                                                      \
        instance_log(INST, StatusError, #fn ": this FMU has no variables of this type");                               \
        return fmi3Error;                                                                                              \
    }
#define GET_AND_SET(Name, T)                                                                                           \
    NO_VARIABLES_OF_TYPE(fmi3Get##Name, T, )                                                                           \
    NO_VARIABLES_OF_TYPE(fmi3Set##Name, T, const)
GET_AND_SET(Float32, fmi3Float32)
GET_AND_SET(Int8, fmi3Int8)
GET_AND_SET(UInt8, fmi3UInt8)
GET_AND_SET(Int16, fmi3Int16)
GET_AND_SET(UInt16, fmi3UInt16)
GET_AND_SET(Int32, fmi3Int32)
GET_AND_SET(UInt32, fmi3UInt32)
GET_AND_SET(UInt64, fmi3UInt64)
GET_AND_SET(Boolean, fmi3Boolean)
GET_AND_SET(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    if (nValueReferences == 0) return instance ? fmi3OK : fmi3Error;
    NOT_PROVIDED("fmi3GetBinary");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    if (nValueReferences == 0) return instance ? fmi3OK : fmi3Error;
    NOT_PROVIDED("fmi3SetBinary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[]) {
    (void)valueReferences;
    (void)nValueReferences;
    (void)values;
    NOT_PROVIDED("fmi3GetClock");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[]) {
    (void)valueReferences;
    (void)nValueReferences;
    (void)values;
    NOT_PROVIDED("fmi3SetClock");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference;
    (void)nDependencies;
    NOT_PROVIDED("fmi3GetNumberOfVariableDependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    NOT_PROVIDED("fmi3GetVariableDependencies");
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK("fmi3GetFMUState", ANY_STATE);
    return (fmi3Status)instance_get_state(INST, FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    CHECK("fmi3SetFMUState", ANY_STATE);
    return (fmi3Status)instance_set_state(INST, FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    if (!instance) return fmi3Error;
    instance_free_state(FMUState);
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    (void)FMUState;
    if (!instance) return fmi3Error;
    *size = instance_state_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size) {
    CHECK("fmi3SerializeFMUState", ANY_STATE);
    return (fmi3Status)instance_serialize(INST, "fmi3SerializeFMUState", FMUState, (unsigned char *)serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size, fmi3FMUState *FMUState) {
    CHECK("fmi3DeserializeFMUState", ANY_STATE);
    return (fmi3Status)instance_deserialize(INST, "fmi3DeserializeFMUState", (const unsigned char *)serializedState, size, FMUState);
}

/* No partial derivatives: both kinds share one signature. */
#define NO_DERIVATIVES(fn)                                                                                            \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,                       \
                  const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,          \
                  fmi3Float64 sensitivity[], size_t nSensitivity) {                                                  \
        (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed, (void)sensitivity;     \
        (void)nSensitivity;                                                                                           \
        NOT_PROVIDED(#fn);                                                                                            \
    }
NO_DERIVATIVES(fmi3GetDirectionalDerivative)
NO_DERIVATIVES(fmi3GetAdjointDerivative)

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { NOT_PROVIDED("fmi3EnterConfigurationMode"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { NOT_PROVIDED("fmi3ExitConfigurationMode"); }

/* Clocks: none. */
#define NO_CLOCKS(fn, ...)                                                                                             \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,         \
                  __VA_ARGS__) {                                                                                       \
        (void)valueReferences;                                                                                         \
        (void)nValueReferences;                                                                                        \
        NOT_PROVIDED(#fn);                                                                                             \
    }
NO_CLOCKS(fmi3GetIntervalDecimal, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
NO_CLOCKS(fmi3GetIntervalFraction, fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
NO_CLOCKS(fmi3GetShiftDecimal, fmi3Float64 shifts[])
NO_CLOCKS(fmi3GetShiftFraction, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
NO_CLOCKS(fmi3SetIntervalDecimal, const fmi3Float64 intervals[])
NO_CLOCKS(fmi3SetIntervalFraction, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
NO_CLOCKS(fmi3SetShiftDecimal, const fmi3Float64 shifts[])
NO_CLOCKS(fmi3SetShiftFraction, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { NOT_PROVIDED("fmi3EvaluateDiscreteStates"); }

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    (void)discreteStatesNeedUpdate;
    (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined;
    (void)nextEventTime;
    NOT_PROVIDED("fmi3UpdateDiscreteStates");
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { NOT_PROVIDED("fmi3EnterContinuousTimeMode"); }

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    NOT_PROVIDED("fmi3CompletedIntegratorStep");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    (void)time;
    NOT_PROVIDED("fmi3SetTime");
}

#define NO_STATES(fn, T)                                                                                               \
    fmi3Status fn(fmi3Instance instance, T values[], size_t n) {                                                       \
        (void)values;                                                                                                  \
        (void)n;                                                                                                       \
        NOT_PROVIDED(#fn);                                                                                             \
    }
NO_STATES(fmi3SetContinuousStates, const fmi3Float64)
NO_STATES(fmi3GetContinuousStateDerivatives, fmi3Float64)
NO_STATES(fmi3GetEventIndicators, fmi3Float64)
NO_STATES(fmi3GetContinuousStates, fmi3Float64)
NO_STATES(fmi3GetNominalsOfContinuousStates, fmi3Float64)

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    if (!instance) return fmi3Error;
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    if (!instance) return fmi3Error;
    *nContinuousStates = 0;
    return fmi3OK;
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    CHECK("fmi3EnterStepMode", StateStepMode);
    return fmi3OK; /* exitInitializationMode already enters step mode (no event mode) */
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    (void)valueReferences;
    (void)nValueReferences;
    (void)orders;
    (void)values;
    (void)nValues;
    NOT_PROVIDED("fmi3GetOutputDerivatives");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    fmi3Status s;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!instance) return fmi3Error;
    s = (fmi3Status)instance_do_step(INST, "fmi3DoStep", currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = INST->data.time;
    return s;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference;
    (void)activationTime;
    NOT_PROVIDED("fmi3ActivateModelPartition");
}
