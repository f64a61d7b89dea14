/* Internal state of a module controller beyond its variables. */
#ifndef VDC_MODULE_STATE_H
#define VDC_MODULE_STATE_H

#include <stdint.h>

#include "fmu_types.h"

/* A sample of the sensors taken at a period start (what Communication A sent). */
typedef struct {
    long period; /* -1: none */
    double t;    /* s */
    vdc_real q, qdot, give;
} Sample;

typedef struct {
    Sample samples[2]; /* this period's and the previous one's: a late B still finds its own */
    int latest;
    int64_t last_seq; /* the last B processed */
    int has_B;
    int started;  /* a step was taken: the link-angle estimate runs on its own state */
    vdc_real delta; /* δ̂ of dual, once started */
    vdc_real phi_bar[2]; /* φ̄₁, φ̄₂ of dual's drive damping, once started */
    vdc_real give;       /* the drive damping's give, α φ̃ low-passed (0 at the start) */
} ModelState;

#endif
