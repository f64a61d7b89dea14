/* The slave-loop tick of every module controller (tick.c), shared by the Python-driven loop and
 * the period-block loop (loop.c), and the A–D cycle of an ideal network. */
#ifndef VDCSIM_TICK_H
#define VDCSIM_TICK_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef struct {
    int requested, call;
    double t;
} Activity;

#define ANNOUNCE(c, i) ((c)->activity->call = (c)->codes[i])
#define DONE(c) ((c)->activity->call = 0)
/* vdcsim_periods: the number of a failed call of the cycle, from here up (a tick's below it) */
#define VDCSIM_CYCLE_FAILED (1 << 24)

typedef int (*step2_t)(void *, double, double, int);
typedef int (*step3_t)(void *, double, double, bool, bool *, bool *, bool *, double *);
typedef int (*set2_t)(void *, const unsigned *, size_t, const double *);
typedef int (*set3_t)(void *, const unsigned *, size_t, const double *, size_t);
typedef int (*get2_t)(void *, const unsigned *, size_t, double *);
typedef int (*get3_t)(void *, const unsigned *, size_t, double *, size_t);

/* What a tick needs, set up once: the call per tick passes this and the time alone. */
typedef struct {
    int fmi, n, ns;             /* ns: sensors per module in the rows below (q, q̇, q_link) */
    void *const *comp, *const *step, *const *set, *const *get;
    double *times;              /* the modules' times, advanced here */
    const unsigned *vr_sensors; /* module k's from ns k, the first ns_k[k] of them set */
    const int *ns_k;
    const double *sensors;
    const unsigned *vr_tau;
    double *tau;
    Activity *activity;
    const int *codes;
} Tick;

int vdcsim_tick(const Tick *c, double t);

typedef int (*set_t)(void *, const unsigned *, size_t, const double *, size_t);
typedef int (*get_t)(void *, const unsigned *, size_t, double *, size_t);
typedef int (*seti2_t)(void *, const unsigned *, size_t, const int *);
typedef int (*geti2_t)(void *, const unsigned *, size_t, int *);
typedef int (*seti3_t)(void *, const unsigned *, size_t, const int64_t *, size_t);
typedef int (*geti3_t)(void *, const unsigned *, size_t, int64_t *, size_t);

/* What a cycle (tick.c: vdcsim_cycle, documented there) needs, set up once: the call per period
 * passes this alone. */
typedef struct {
    int fmi, n, nA, nB, nC, nd, n_cycle, nBi, n_cycle_i;
    void *m_comp, *m_set, *m_get, *m_seti, *m_geti;
    void *const *comp, *const *set, *const *get, *const *seti;
    const unsigned *m_vr_A, *m_vr_cycle, *m_vr_B, *m_vr_C, *m_vr_D, *m_vr_cycle_i, *m_vr_Bi;
    const unsigned *vr_A, *vr_diag, *vr_B, *vr_C, *vr_D, *vr_tau, *vr_Bi;
    double *A, *diag;
    const double *cycle;
    double *B, *C, *D, *tau;
    void *cycle_i, *Bi; /* int (FMI 2) or int64_t (FMI 3) */
    Activity *activity;
    const int *codes;
} Cycle;

int vdcsim_cycle(const Cycle *c);

/* The cycle's FMI calls one by one (network.c makes them message by message): each is announced as
 * call i (vdcsim_cycle's numbering) and returns whether it failed; integer_at: element i of an
 * Integer buffer of the cycle's FMI version. */
void *cycle_integer_at(const Cycle *c, void *buf, size_t i);
int cycle_set_failed(const Cycle *c, int i, void *f, void *comp, const unsigned *vr, size_t n, const double *v);
int cycle_get_failed(const Cycle *c, int i, void *f, void *comp, const unsigned *vr, size_t n, double *v);
int cycle_seti_failed(const Cycle *c, int i, void *f, void *comp, const unsigned *vr, size_t n, const void *v);
int cycle_geti_failed(const Cycle *c, int i, void *f, void *comp, const unsigned *vr, size_t n, void *v);

#endif
