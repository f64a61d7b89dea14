/* The slave ticks of a period after its first (vdcsim_ticks), or whole periods of an ideal network
 * (vdcsim_periods), in one call: per tick the plant is advanced, its encoders read off the
 * coordinates, every module controller ticked (vdcsim_tick) and the torques handed to the plant; per
 * period start the A–D cycle (vdcsim_cycle), the period's log row and the monitor's statistics and
 * bounds (orchestrator/cosim/monitor.py). The plant is Exudyn's, driven through its Python methods,
 * called with the Python C API exactly as plant_exudyn/plant.py calls them (the same values, in the
 * same order), or a plant FMU, through its FMI functions as orchestrator/cosim/plant_fmu.py calls them;
 * either way a run is the same run, bit for bit, as the Python loop's; what goes is the interpreter's
 * work between those calls.
 *
 * The plant's steps return -1 (done), -2 with a Python exception set (Exudyn raised), or a plant
 * FMU's failure numbered as a tick's of module n (tick.c): 4n + {0: doStep, 1: set, 2: get, 3: its
 * angles or rates not finite}. */
#include "loop.h"

#include <math.h>

static int read_vector(PyObject *method, double *out, Py_ssize_t m) {
    PyObject *array = PyObject_CallNoArgs(method);
    Py_buffer view;
    if (!array) return -1;
    if (PyObject_GetBuffer(array, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        Py_DECREF(array);
        return -1;
    }
    if (view.len != m * (Py_ssize_t)sizeof(double) || !view.format || view.format[0] != 'd' || view.format[1]) {
        PyErr_SetString(PyExc_TypeError, "Exudyn's coordinates are not m doubles");
        PyBuffer_Release(&view);
        Py_DECREF(array);
        return -1;
    }
    memcpy(out, view.buf, view.len);
    PyBuffer_Release(&view);
    Py_DECREF(array);
    return 0;
}

static double quantised(double a, double resolution) {
    return resolution > 0 ? nearbyint(a / resolution) * resolution : a; /* numpy's round: half to even */
}

static int fmu_advance(const Loop *c, double t) { /* FMUPlant.advance */
    int s;
    double h = t - *c->t_plant;
    c->tick->activity->call = c->codes[0];
    if (c->fmi == 3) {
        bool event, terminate, early;
        double last;
        s = ((step3_t)c->step)(c->comp, *c->t_plant, h, true, &event, &terminate, &early, &last);
    } else {
        s = ((step2_t)c->step)(c->comp, *c->t_plant, h, 1);
    }
    c->tick->activity->call = 0;
    if (s > 1) return PLANT_FAILED(c, 0);
    *c->t_plant = t;
    return -1;
}

int vdcsim_advance(const Loop *c, double t) { /* Plant.advance */
    PyObject *r, *end;
    int set;
    if (!(t > *c->t_plant)) return -1;
    if (c->fmi) return fmu_advance(c, t);
    if (!(end = PyFloat_FromDouble(t))) return -2;
    set = PyObject_SetAttr(c->it, c->end_time, end);
    Py_DECREF(end);
    if (set < 0) return -2;
    r = PyObject_Call(c->solve, c->solve_args, NULL);
    if (!r) return -2;
    Py_DECREF(r);
    *c->t_plant = t;
    return -1;
}

static int fmu_get(const Loop *c, const unsigned *vr, int count, double *out) {
    int s;
    c->tick->activity->call = c->codes[2];
    s = c->fmi == 3 ? ((get3_t)c->get)(c->comp, vr, count, out, count) : ((get2_t)c->get)(c->comp, vr, count, out);
    c->tick->activity->call = 0;
    return s > 1;
}

/* The state into x and v: Exudyn's coordinates, or the plant FMU's outputs (finite, as FMUPlant checks). */
static int read_state(const Loop *c) {
    int i;
    if (!c->fmi)
        return read_vector(c->coordinates, c->x, c->m) < 0 || read_vector(c->rates, c->v, c->m) < 0 ? -2 : -1;
    if (fmu_get(c, c->vr_x, c->m, c->x) || fmu_get(c, c->vr_v, c->m, c->v)) return PLANT_FAILED(c, 2);
    for (i = 0; i < c->m; i++)
        if (!isfinite(c->x[i]) || !isfinite(c->v[i])) return PLANT_FAILED(c, 3);
    return -1;
}

int vdcsim_read_sensors(const Loop *c) { /* Plant.read */
    int k, ns = c->tick->ns, failed = read_state(c);
    if (failed != -1) return failed;
    for (k = 0; k < c->n; k++) {
        c->sensors[ns * k] = quantised(c->x[c->angle[k]], c->angle_resolution[k]);
        c->sensors[ns * k + 1] = c->v[c->rate[k]];
        c->sensors[ns * k + 2] = quantised(c->x[c->link[k]], c->link_resolution[k]);
    }
    return -1;
}

int vdcsim_set_torque(const Loop *c) { /* Plant.set_torque: τ clipped to the limits, less the disturbance */
    PyObject *r;
    int k, s;
    for (k = 0; k < c->n; k++) {
        double tau = c->tick->tau[k], lim = c->limit[k];
        c->applied[k] = tau < -lim ? -lim : (tau > lim ? lim : tau);
    }
    if (c->fmi) { /* FMUPlant.set_torque: the command, which the FMU applies as it does */
        c->tick->activity->call = c->codes[1];
        s = c->fmi == 3 ? ((set3_t)c->set)(c->comp, c->vr_tau, c->n, c->tick->tau, c->n)
                        : ((set2_t)c->set)(c->comp, c->vr_tau, c->n, c->tick->tau);
        c->tick->activity->call = 0;
        return s > 1 ? PLANT_FAILED(c, 1) : -1;
    }
    for (k = 0; k < c->n; k++) { /* into the list Exudyn reads them from (it keeps none of it) */
        PyObject *item;
        if (!(item = PyFloat_FromDouble(c->applied[k] - c->d[k]))) return -2;
        PyList_SetItem(c->load, k, item);
    }
    r = PyObject_CallFunctionObjArgs(c->set_parameter, c->force_item, c->force_name, c->load, NULL);
    if (!r) return -2;
    Py_DECREF(r);
    return -1;
}

int vdcsim_plant_tick(const Loop *c, double t) { /* Exchange.tick less the period start */
    int failed;
    if ((failed = vdcsim_advance(c, t)) != -1 || (failed = vdcsim_read_sensors(c)) != -1) return failed;
    if ((failed = vdcsim_tick(c->tick, t)) >= 0) return failed;
    return vdcsim_set_torque(c);
}

/* The start-up self-test's part: the coordinates and rates read as a tick reads them (into x, v and
 * the sensors); -1, -2 with a Python exception set, or the plant FMU's failure. */
int vdcsim_read(const Loop *c) {
    return vdcsim_read_sensors(c);
}

/* Returns -1, -2 with a Python exception set (Exudyn raised), vdcsim_tick's failed call, or the
 * plant FMU's. */
int vdcsim_ticks(const Loop *c, const double *times, int count) {
    int i, failed;
    for (i = 0; i < count; i++)
        if ((failed = vdcsim_plant_tick(c, times[i])) != -1) return failed;
    return -1;
}

static double maximum(double a, double b) { /* np.maximum: NaN wins */
    return a != a || a > b ? a : b;
}

/* The plant at the period start, as Plant.snapshot() has it where a record needs it (recording.py):
 * -1, or the plant FMU's failure reading its sliders. */
int vdcsim_snapshot(const Periods *pp, int i) {
    const Loop *c = pp->loop;
    int k, n = c->n, motor = c->m == 2 * n ? n : 0;
    double *s = pp->snapshots + (size_t)i * (2 + 6 * n), *sliders = s + 2 + 5 * n;
    s[0] = pp->due[2 * i];
    s[1] = pp->due[2 * i + 1];
    memcpy(s + 2, c->x, sizeof(double) * n);
    memcpy(s + 2 + n, c->v, sizeof(double) * n);
    memcpy(s + 2 + 2 * n, c->x + motor, sizeof(double) * n);
    memcpy(s + 2 + 3 * n, c->v + motor, sizeof(double) * n);
    memcpy(s + 2 + 4 * n, c->applied, sizeof(double) * n);
    for (k = 0; k < n; k++) sliders[k] = NAN;
    if (c->n_sliders && (s[0] || s[1])) { /* a plant FMU's slider outputs, where a record is due */
        double x[c->n_sliders];
        if (fmu_get(c, c->vr_sliders, c->n_sliders, x)) return PLANT_FAILED(c, 2);
        for (k = 0; k < c->n_sliders; k++) sliders[c->slider_at[k]] = x[k];
    }
    return -1;
}

/* The period start's record: its row, the monitor's statistics; 0 or diverged (a bound crossed). */
int vdcsim_record(const Periods *pp, int i) {
    const Loop *c = pp->loop;
    const Cycle *cc = pp->cycle;
    int k, n = c->n, nd = cc->nd, within = 1;
    const double *desired = pp->desired + 2 * n * i;
    double *row = pp->rows + (size_t)i * (7 + nd) * n;
    double *max_error = pp->stats, *sq_error = pp->stats + n, *peak = pp->stats + 2 * n, *saturated = pp->stats + 3 * n;
    for (k = 0; k < n; k++) {
        double q = c->x[c->link[k]], qdot = c->v[c->link[k]], tau = c->tick->tau[k], e = desired[k] - q;
        row[k] = desired[k];
        row[n + k] = desired[n + k];
        row[2 * n + k] = q;
        row[3 * n + k] = qdot;
        row[4 * n + k] = cc->A[cc->nA * k];
        row[5 * n + k] = cc->A[cc->nA * k + 1];
        row[6 * n + k] = tau;
        max_error[k] = maximum(max_error[k], fabs(e)); /* Monitor.period */
        sq_error[k] += e * e;
        peak[k] = maximum(peak[k], fabs(tau));
        saturated[k] += fabs(tau) > c->limit[k];
        within &= pp->lo[k] <= q && q <= pp->hi[k] && pp->lo[n + k] <= qdot && qdot <= pp->hi[n + k] && /* Monitor.check */
                  pp->lo[2 * n + k] <= e && e <= pp->hi[2 * n + k];
    }
    memcpy(row + 7 * n, cc->diag, sizeof(double) * n * nd);
    return within ? 0 : -1;
}

/* Returns -1 (every period done), -2 with a Python exception set, -3 diverged at the period start of
 * row recorded - 1, -4 stopped on request after cycled periods, vdcsim_tick's failed call or the plant
 * FMU's, or VDCSIM_CYCLE_FAILED + vdcsim_cycle's. */
int vdcsim_periods(Periods *pp) {
    const Loop *c = pp->loop;
    const Cycle *cc = pp->cycle;
    int i, j, failed, n = c->n;
    size_t integer = cc->fmi == 3 ? sizeof(int64_t) : sizeof(int);
    pp->recorded = pp->cycled = pp->pending->finished = 0;
    for (i = 0; i < pp->count; i++) {
        double t0 = (pp->first + i) * pp->T;
        /* the period start's tick; its torques go to the plant after the cycle (no step between) */
        if ((failed = vdcsim_advance(c, t0)) != -1 || (failed = vdcsim_read_sensors(c)) != -1) return failed;
        if ((failed = vdcsim_tick(c->tick, t0)) >= 0) return failed;
        memcpy(pp->cycle_in, pp->inputs + i * cc->n_cycle, sizeof(double) * cc->n_cycle);
        memcpy(pp->cycle_in_i, (const char *)pp->inputs_i + i * cc->n_cycle_i * integer, cc->n_cycle_i * integer);
        if ((failed = vdcsim_cycle(cc)) >= 0) return VDCSIM_CYCLE_FAILED + failed;
        if ((failed = vdcsim_snapshot(pp, i)) != -1) return failed;
        failed = vdcsim_record(pp, i);
        pp->recorded++;
        if (failed < 0) return -3;
        memcpy(c->tick->tau, cc->tau, sizeof(double) * n);
        if ((failed = vdcsim_set_torque(c)) != -1) return failed;
        pp->cycled++;
        for (j = 1; j < pp->ticks; j++)
            if ((failed = vdcsim_plant_tick(c, t0 + j * pp->h)) != -1) return failed;
        pp->pending->finished++;
        if (c->tick->activity->requested) return -4;
    }
    return -1;
}
