/* Internal state of the plant beyond its variables: the integrator's. */
#ifndef VDC_PLANT_STATE_H
#define VDC_PLANT_STATE_H

typedef struct {
    double x[N_COORD], v[N_COORD]; /* q (then θ where compliant) and their rates */
    double xs[N_MODULES];          /* the hysteresis sliders' positions (0 where a drive has none) */
    double t;                      /* the integrator's own time: it carries over between steps */
} ModelState;

#endif
