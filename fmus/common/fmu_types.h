/* Types shared by the generated config.h, the model code and the FMI 2/3 wrappers. */
#ifndef VDC_FMU_TYPES_H
#define VDC_FMU_TYPES_H

#include <stddef.h>

typedef enum { CausalityParameter, CausalityInput, CausalityOutput } Causality;
typedef enum { VariabilityFixed, VariabilityContinuous } Variability;

/* One scalar Real/Float64 variable: where it lives in ModelData and what may be done with it. */
typedef struct {
    unsigned int vr;
    const char *name;
    size_t offset; /* byte offset of the double inside ModelData */
    Causality causality;
    Variability variability;
    double start;
} VariableInfo;

/* The status codes of FMI 2 and FMI 3 have the same values. */
typedef enum { StatusOK = 0, StatusWarning = 1, StatusDiscard = 2, StatusError = 3, StatusFatal = 4 } Status;

#endif
