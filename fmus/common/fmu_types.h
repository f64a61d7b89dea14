/* Types shared by the generated config.h, the model code and the FMI 2/3 wrappers. */
#ifndef VDC_FMU_TYPES_H
#define VDC_FMU_TYPES_H

#include <stddef.h>
#include <stdint.h>

typedef enum { CausalityParameter, CausalityInput, CausalityOutput } Causality;
typedef enum { VariabilityFixed, VariabilityContinuous } Variability;
/* Real: FMI 2 Real / FMI 3 Float64, a double; Integer: FMI 2 Integer / FMI 3 Int64, an int64_t */
typedef enum { TypeReal, TypeInteger } VarType;

/* One scalar variable: where it lives in ModelData and what may be done with it. */
typedef struct {
    unsigned int vr;
    const char *name;
    size_t offset; /* byte offset of its double or int64_t inside ModelData */
    Causality causality;
    Variability variability;
    VarType type;
    double start;
} VariableInfo;

/* The status codes of FMI 2 and FMI 3 have the same values. */
typedef enum { StatusOK = 0, StatusWarning = 1, StatusDiscard = 2, StatusError = 3, StatusFatal = 4 } Status;

#endif
