/* Types shared by the generated config.h, the model code and the FMI 2/3 wrappers. */
#ifndef VDC_FMU_TYPES_H
#define VDC_FMU_TYPES_H

#include <stddef.h>
#include <stdint.h>

#include "precision.h" /* generated: VDC_REAL of this build */

typedef enum { CausalityParameter, CausalityInput, CausalityOutput } Causality;
typedef enum { VariabilityFixed, VariabilityContinuous } Variability;
/* The module controller's arithmetic: double, or float for a part with a single-precision FPU only
 * (a single-precision build's precision.h defines VDC_REAL float and VDC_SINGLE). Times and periods
 * (unit s) stay double, as a tick counter would be exact: in float, 1 ms is not exact, and the
 * period number at t = 1 s would come out as 999. */
#ifndef VDC_REAL
#define VDC_REAL double
#endif
typedef VDC_REAL vdc_real;

/* Real: FMI 2 Real / FMI 3 Float64, held as a vdc_real (a double where seconds); Integer: FMI 2
 * Integer / FMI 3 Int64, an int64_t */
typedef enum { TypeReal, TypeInteger } VarType;

/* One scalar variable: where it lives in ModelData and what may be done with it. */
typedef struct {
    unsigned int vr;
    const char *name;
    size_t offset; /* byte offset of its vdc_real, double or int64_t inside ModelData */
    Causality causality;
    Variability variability;
    VarType type;
    int seconds; /* a Real in s: held as a double whatever vdc_real is */
    double start;
} VariableInfo;

/* The status codes of FMI 2 and FMI 3 have the same values. */
typedef enum { StatusOK = 0, StatusWarning = 1, StatusDiscard = 2, StatusError = 3, StatusFatal = 4 } Status;

#endif
