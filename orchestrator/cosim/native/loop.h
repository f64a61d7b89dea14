/* The plant's side of the compiled loop (loop.c), shared with the networked periods (network.c). */
#ifndef VDCSIM_LOOP_H
#define VDCSIM_LOOP_H

#define PY_SSIZE_T_CLEAN
#include <Python.h> /* first: it sets the feature macros */

#include "tick.h"

typedef struct {
    const Tick *tick;
    int n, m;                   /* modules, ODE2 coordinates */
    PyObject *it, *end_time;    /* the solver's time integration settings, "endTime" */
    PyObject *solve, *solve_args;         /* solver.SolveSteps, (mbs, simulationSettings) */
    PyObject *coordinates, *rates;        /* systemData.GetODE2Coordinates, GetODE2Coordinates_t */
    PyObject *set_parameter, *force_item, *force_name; /* mbs.SetObjectParameter and its first two arguments */
    PyObject *load;             /* a list of n, the torques' third argument */
    const long *angle, *rate, *link;      /* each module's encoder angle and rate, and link angle: coordinate indices */
    const double *angle_resolution, *link_resolution; /* 0: exact */
    const double *limit, *d;    /* torque limits (inf: none), the joints' disturbance torques */
    double *sensors;            /* n × ns, as the tick reads them */
    double *applied;            /* n: the torques the actuators got last */
    double *t_plant;            /* the plant's time, advanced here */
    double *x, *v;              /* m each: scratch */
    int fmi;                    /* 0: Exudyn; 2 or 3: a plant FMU of that FMI version, through: */
    void *comp, *step, *set, *get;        /* its instance and FMI functions */
    const unsigned *vr_x, *vr_v, *vr_tau; /* m angles (q, then θ where compliant), m rates, n torques */
    int n_sliders;              /* its hysteresis sliders' outputs, and the joint of each */
    const unsigned *vr_sliders;
    const long *slider_at;
    const int *codes;           /* the activity codes of its doStep, set, get */
} Loop;

#define PLANT_FAILED(c, what) (4 * (c)->n + (what))

/* The block as a supervisor reads it (orchestrator/cosim/handover.py): its periods finished so far. */
typedef struct {
    int64_t seq, first;
    int finished, width;
    int messages;               /* whether the block's periods leave their messages in a block of their own */
} Pending;

/* Whole periods [first, first + count) of an ideal network: what CoSimulation.run does for one
 * with InstantCycle where no derived record is due. */
typedef struct {
    const Loop *loop;
    const Cycle *cycle;
    double *cycle_in;           /* the Cycle's inputs (seq, t0, the trajectory): its Reals and Integers */
    void *cycle_in_i;
    int first, count, ticks;    /* periods, and the ticks of one */
    double T, h;
    const double *inputs;       /* count × cycle->n_cycle: each period's Real inputs */
    const void *inputs_i;       /* count × cycle->n_cycle_i: its Integers (int, FMI 2, or int64_t) */
    const double *desired;      /* count × 2n: q_d, q̇_d at each period's start */
    double *rows;               /* count × (7 + nd) n: each period's PeriodRow (recording.py) */
    double *stats;              /* 4 × n: Monitor.stats, updated */
    const double *lo, *hi;      /* 3n: Monitor's bounds on (q, q̇, e) */
    int recorded, cycled;       /* out: the rows written, the cycles completed */
    Pending *pending;           /* ... and the periods finished, where a supervisor sees them */
    const double *due;          /* count × 2: whether /plant, /tf are due at each period's start */
    double *snapshots;          /* count × (2 + 6n): those, then q, q̇, θ, θ̇ (θ = q when rigid), the
                                   torques held there and the sliders (recording.snapshot_width) */
} Periods;

int vdcsim_advance(const Loop *c, double t);
int vdcsim_read_sensors(const Loop *c);
int vdcsim_set_torque(const Loop *c);
int vdcsim_plant_tick(const Loop *c, double t);
int vdcsim_snapshot(const Periods *pp, int i);
int vdcsim_record(const Periods *pp, int i);

#endif
