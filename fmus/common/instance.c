#include "instance.h"

#include "access.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N_VARIABLES (sizeof(VARIABLES) / sizeof(VARIABLES[0]))

Instance *instance_new(const char *name, const char *token, InstanceLogger log, void *env, void *logger_callback,
                       int logging_on) {
    Instance *inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->name = (char *)malloc(strlen(name ? name : "") + 1);
    if (!inst->name) {
        free(inst);
        return NULL;
    }
    strcpy(inst->name, name ? name : "");
    inst->log = log;
    inst->env = env;
    inst->logger_callback = logger_callback;
    inst->logging_on = logging_on;
    if (!token || strcmp(token, INSTANTIATION_TOKEN) != 0) {
        instance_log(inst, StatusError, "wrong instantiation token (GUID) '%s'; this FMU has '%s'",
                     token ? token : "(null)", INSTANTIATION_TOKEN);
        instance_free(inst);
        return NULL;
    }
    instance_reset(inst);
    return inst;
}

void instance_free(Instance *inst) {
    if (!inst) return;
    free(inst->name);
    free(inst);
}

void instance_reset(Instance *inst) {
    access_start_values(&inst->data);
    inst->state = StateInstantiated;
    inst->dirty = 1;
}

void instance_log(const Instance *inst, Status status, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    if (!inst->log || (status < StatusError && !inst->logging_on)) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    inst->log(inst, status, status >= StatusError ? "logStatusError" : "logAll", buf);
}

static const char *state_name(InstanceState s) {
    switch (s) {
    case StateInstantiated: return "Instantiated";
    case StateInitializationMode: return "InitializationMode";
    case StateStepMode: return "StepMode";
    case StateTerminated: return "Terminated";
    default: return "Error";
    }
}

int instance_not_allowed(Instance *inst, const char *fn, int allowed_states) {
    if (inst->state & allowed_states) return 0;
    instance_log(inst, StatusError, "%s must not be called in state %s", fn, state_name(inst->state));
    if (inst->state != StateError) inst->state = StateError;
    return 1;
}

static const char *TYPE_NAMES[] = {"Real (Float64)", "Integer (Int64)"};

/* The variable of vr, if it has the type the function fn reads or writes. */
static const VariableInfo *lookup(const Instance *inst, const char *fn, unsigned int vr, VarType type) {
    const VariableInfo *v = vr >= 1 && vr <= N_VARIABLES && VARIABLES[vr - 1].vr == vr ? &VARIABLES[vr - 1] : NULL;
    if (!v) {
        instance_log(inst, StatusError, "%s: unknown value reference %u", fn, vr);
    } else if (v->type != type) {
        instance_log(inst, StatusError, "%s: '%s' is of type %s, not %s", fn, v->name, TYPE_NAMES[v->type],
                     TYPE_NAMES[type]);
        v = NULL;
    }
    return v;
}

#define INTEGER(m, v) (*(int64_t *)((char *)(m) + (v)->offset))

/* Before outputs are read: the call allowed now, and the outputs computed from the inputs. */
static int get_refused(Instance *inst, const char *fn) {
    if (instance_not_allowed(inst, fn, StateInitializationMode | StateStepMode | StateTerminated | StateError))
        return 1;
    if (inst->dirty && inst->state != StateError) {
        if (inst->state == StateInitializationMode) model_initialize(&inst->data); /* outputs of the start values */
        model_evaluate(&inst->data);
        inst->dirty = 0;
    }
    return 0;
}

/* Whether v may be set now (an input, or a parameter before initialization ends). */
static int set_refused(Instance *inst, const char *fn, const VariableInfo *v) {
    if (v->causality == CausalityOutput) {
        instance_log(inst, StatusError, "%s: '%s' is an output and cannot be set", fn, v->name);
        return 1;
    }
    if (v->causality == CausalityParameter && inst->state == StateStepMode) {
        instance_log(inst, StatusError, "%s: '%s' is a fixed parameter and cannot be set after initialization", fn,
                     v->name);
        return 1;
    }
    return 0;
}

Status instance_get_reals(Instance *inst, const char *fn, const unsigned int vr[], size_t n, double values[]) {
    size_t i;
    if (get_refused(inst, fn)) return StatusError;
    for (i = 0; i < n; i++) {
        const VariableInfo *v = lookup(inst, fn, vr[i], TypeReal);
        if (!v) return StatusError;
        values[i] = access_get(&inst->data, v);
        if (!isfinite(values[i])) {
            instance_log(inst, StatusError, "%s: '%s' is not finite at t = %.17g", fn, v->name, inst->data.time);
            return StatusError;
        }
    }
    return StatusOK;
}

Status instance_set_reals(Instance *inst, const char *fn, const unsigned int vr[], size_t n, const double values[]) {
    size_t i;
    if (instance_not_allowed(inst, fn, StateInstantiated | StateInitializationMode | StateStepMode)) return StatusError;
    for (i = 0; i < n; i++) {
        const VariableInfo *v = lookup(inst, fn, vr[i], TypeReal);
        if (!v || set_refused(inst, fn, v)) return StatusError;
        if (!isfinite(values[i])) {
            instance_log(inst, StatusError, "%s: the value of '%s' is not finite", fn, v->name);
            return StatusError;
        }
        access_set(&inst->data, v, values[i]);
    }
    inst->dirty = 1;
    return StatusOK;
}

Status instance_get_integer(Instance *inst, const char *fn, unsigned int vr, int64_t *value) {
    const VariableInfo *v;
    if (get_refused(inst, fn) || !(v = lookup(inst, fn, vr, TypeInteger))) return StatusError;
    *value = INTEGER(&inst->data, v);
    return StatusOK;
}

Status instance_set_integer(Instance *inst, const char *fn, unsigned int vr, int64_t value) {
    const VariableInfo *v;
    if (instance_not_allowed(inst, fn, StateInstantiated | StateInitializationMode | StateStepMode)) return StatusError;
    if (!(v = lookup(inst, fn, vr, TypeInteger)) || set_refused(inst, fn, v)) return StatusError;
    INTEGER(&inst->data, v) = value;
    inst->dirty = 1;
    return StatusOK;
}

Status instance_enter_initialization(Instance *inst, double start_time) {
    inst->data.time = start_time;
    inst->state = StateInitializationMode;
    inst->dirty = 1;
    return StatusOK;
}

Status instance_exit_initialization(Instance *inst) {
    char msg[512] = "";
    if (model_check(&inst->data, msg, sizeof(msg))) {
        instance_log(inst, StatusError, "bad parameter: %s", msg);
        inst->state = StateError;
        return StatusError;
    }
    model_initialize(&inst->data);
    inst->state = StateStepMode;
    inst->dirty = 1;
    return StatusOK;
}

Status instance_do_step(Instance *inst, const char *fn, double t, double h) {
    char msg[512] = "";
    if (instance_not_allowed(inst, fn, StateStepMode)) return StatusError;
    if (!(h > 0) || !isfinite(h)) {
        instance_log(inst, StatusError, "%s: communicationStepSize = %g must be positive", fn, h);
        return StatusError;
    }
    if (fabs(t - inst->data.time) > 1e-9 * (1.0 + fabs(t))) {
        instance_log(inst, StatusError, "%s: currentCommunicationPoint = %.17g differs from the FMU's time %.17g", fn, t,
                     inst->data.time);
        return StatusError;
    }
    if (inst->dirty) { /* the step starts from the inputs as they are now */
        model_evaluate(&inst->data);
        inst->dirty = 0;
    }
    if (model_step(&inst->data, h, msg, sizeof(msg))) {
        instance_log(inst, StatusError, "%s at t = %.17g: %s", fn, t, msg);
        inst->state = StateError;
        return StatusError;
    }
    inst->data.time = t + h;
    inst->dirty = 1;
    return StatusOK;
}

typedef struct {
    ModelData data;
    InstanceState state;
    int dirty;
} Snapshot;

Status instance_get_state(Instance *inst, void **state) {
    Snapshot *s = (Snapshot *)(*state ? *state : malloc(sizeof(Snapshot)));
    if (!s) return StatusError;
    s->data = inst->data;
    s->state = inst->state;
    s->dirty = inst->dirty;
    *state = s;
    return StatusOK;
}

Status instance_set_state(Instance *inst, const void *state) {
    const Snapshot *s = (const Snapshot *)state;
    if (!s) return StatusError;
    inst->data = s->data;
    inst->state = s->state;
    inst->dirty = s->dirty;
    return StatusOK;
}

void instance_free_state(void **state) {
    if (state && *state) {
        free(*state);
        *state = NULL;
    }
}

size_t instance_state_size(void) { return sizeof(Snapshot); }

Status instance_serialize(Instance *inst, const char *fn, const void *state, unsigned char *buf, size_t size) {
    if (!state || size != sizeof(Snapshot)) {
        instance_log(inst, StatusError, "%s: %zu bytes, expected %zu", fn, size, sizeof(Snapshot));
        return StatusError;
    }
    memcpy(buf, state, size);
    return StatusOK;
}

Status instance_deserialize(Instance *inst, const char *fn, const unsigned char *buf, size_t size, void **state) {
    if (size != sizeof(Snapshot)) {
        instance_log(inst, StatusError, "%s: %zu bytes, expected %zu", fn, size, sizeof(Snapshot));
        return StatusError;
    }
    if (!*state) *state = malloc(size);
    if (!*state) return StatusError;
    memcpy(*state, buf, size);
    return StatusOK;
}
