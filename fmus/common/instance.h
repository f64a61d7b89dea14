/* The FMI-version-independent part of an FMU instance: the call sequence, variable access,
 * error reporting and FMU state snapshots. fmi2Functions.c and fmi3Functions.c adapt it. */
#ifndef VDC_INSTANCE_H
#define VDC_INSTANCE_H

#include "model.h"

typedef enum {
    StateInstantiated = 1 << 0,
    StateInitializationMode = 1 << 1,
    StateStepMode = 1 << 2,
    StateTerminated = 1 << 3,
    StateError = 1 << 4
} InstanceState;

#define ANY_STATE (StateInstantiated | StateInitializationMode | StateStepMode | StateTerminated | StateError)

struct Instance;
typedef void (*InstanceLogger)(const struct Instance *inst, Status status, const char *category, const char *message);

typedef struct Instance {
    ModelData data;
    InstanceState state;
    int dirty; /* inputs changed since the outputs were computed */
    int logging_on;
    char *name;
    InstanceLogger log;
    void *env; /* the importer's environment pointer */
    void *logger_callback; /* the importer's logger, called by the adapter in log */
} Instance;

Instance *instance_new(const char *name, const char *token, InstanceLogger log, void *env, void *logger_callback,
                       int logging_on);
void instance_free(Instance *inst);
void instance_reset(Instance *inst);

/* Log an error (always) or information (when logging is on); printf-style. */
void instance_log(const Instance *inst, Status status, const char *fmt, ...);

/* 0 when the call fn is allowed in the current state; else logs why and returns non-zero. */
int instance_not_allowed(Instance *inst, const char *fn, int allowed_states);

Status instance_get_reals(Instance *inst, const char *fn, const unsigned int vr[], size_t n, double values[]);
Status instance_set_reals(Instance *inst, const char *fn, const unsigned int vr[], size_t n, const double values[]);
/* One Integer (FMI 2) / Int64 (FMI 3) variable: the adapters convert their arrays element by element. */
Status instance_get_integer(Instance *inst, const char *fn, unsigned int vr, int64_t *value);
Status instance_set_integer(Instance *inst, const char *fn, unsigned int vr, int64_t value);
Status instance_enter_initialization(Instance *inst, double start_time);
Status instance_exit_initialization(Instance *inst);
Status instance_do_step(Instance *inst, const char *fn, double t, double h);

/* FMU state: a snapshot of ModelData (plain data, so copying is exact). get replaces *state. */
Status instance_get_state(Instance *inst, void **state);
Status instance_set_state(Instance *inst, const void *state);
void instance_free_state(void **state);
size_t instance_state_size(void);
Status instance_serialize(Instance *inst, const char *fn, const void *state, unsigned char *buf, size_t size);
Status instance_deserialize(Instance *inst, const char *fn, const unsigned char *buf, size_t size, void **state);

#endif
