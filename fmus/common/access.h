/* A variable's value in ModelData through its VariableInfo, as a double whatever it is held in:
 * the FMI wrapper and the embedded harness move values the same way. */
#ifndef VDC_ACCESS_H
#define VDC_ACCESS_H

#include <string.h>

#include "config.h"

static inline double access_get(const ModelData *m, const VariableInfo *v) {
    const char *at = (const char *)m + v->offset;
    if (v->type == TypeInteger) return (double)*(const int64_t *)at;
    return v->seconds ? *(const double *)at : (double)*(const vdc_real *)at;
}

static inline void access_set(ModelData *m, const VariableInfo *v, double value) {
    char *at = (char *)m + v->offset;
    if (v->type == TypeInteger) *(int64_t *)at = (int64_t)value;
    else if (v->seconds) *(double *)at = value;
    else *(vdc_real *)at = (vdc_real)value;
}

/* Every variable at its start value, the rest of ModelData zero. */
static inline void access_start_values(ModelData *m) {
    size_t i;
    memset(m, 0, sizeof(*m));
    for (i = 0; i < sizeof(VARIABLES) / sizeof(VARIABLES[0]); i++) access_set(m, &VARIABLES[i], VARIABLES[i].start);
}

#endif
