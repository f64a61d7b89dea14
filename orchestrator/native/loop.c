/* The slave ticks of a period after its first, in one call: per tick the plant is advanced by
 * Exudyn's own solver, its encoders read off the coordinates, every module controller ticked
 * (vdcsim_tick) and the torques handed to the plant. Exudyn is driven through its Python methods,
 * called with the Python C API exactly as plant_exudyn/plant.py calls them (the same values, in the
 * same order), so that a run is the same run, bit for bit, as the Python loop's; what goes is the
 * interpreter's work between those calls.
 *
 * Returns -1, -2 with a Python exception set (Exudyn raised), or vdcsim_tick's failed call. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>

#include "tick.h"

typedef struct {
    const Tick *tick;
    int n, m;                   /* modules, ODE2 coordinates */
    PyObject *it;               /* the solver's time integration settings (startTime, endTime) */
    PyObject *solve, *solve_args;         /* solver.SolveSteps, (mbs, simulationSettings) */
    PyObject *coordinates, *rates;        /* systemData.GetODE2Coordinates, GetODE2Coordinates_t */
    PyObject *set_parameter, *force_item, *force_name; /* mbs.SetObjectParameter and its first two arguments */
    const long *angle, *rate, *link;      /* each module's encoder angle and rate, and link angle: coordinate indices */
    const double *angle_resolution, *link_resolution; /* 0: exact */
    const double *limit, *d;    /* torque limits (inf: none), the joints' disturbance torques */
    double *sensors;            /* n × ns, as the tick reads them */
    double *applied;            /* n: the torques the actuators got last */
    double *t_plant;            /* the plant's time, advanced here */
    double *x, *v;              /* m each: scratch */
} Loop;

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

static int set_attribute(PyObject *o, const char *name, double value) {
    PyObject *v = PyFloat_FromDouble(value);
    int r = v ? PyObject_SetAttrString(o, name, v) : -1;
    Py_XDECREF(v);
    return r;
}

static int advance(const Loop *c, double t) { /* Plant.advance */
    PyObject *r;
    if (!(t > *c->t_plant)) return 0;
    if (set_attribute(c->it, "startTime", *c->t_plant) < 0 || set_attribute(c->it, "endTime", t) < 0) return -1;
    r = PyObject_Call(c->solve, c->solve_args, NULL);
    if (!r) return -1;
    Py_DECREF(r);
    *c->t_plant = t;
    return 0;
}

static int read_sensors(const Loop *c) { /* Plant.read */
    int k, ns = c->tick->ns;
    if (read_vector(c->coordinates, c->x, c->m) < 0 || read_vector(c->rates, c->v, c->m) < 0) return -1;
    for (k = 0; k < c->n; k++) {
        c->sensors[ns * k] = quantised(c->x[c->angle[k]], c->angle_resolution[k]);
        c->sensors[ns * k + 1] = c->v[c->rate[k]];
        c->sensors[ns * k + 2] = quantised(c->x[c->link[k]], c->link_resolution[k]);
    }
    return 0;
}

static int set_torque(const Loop *c) { /* Plant.set_torque: τ clipped to the limits, less the disturbance */
    PyObject *load = PyList_New(c->n), *r;
    int k;
    if (!load) return -1;
    for (k = 0; k < c->n; k++) {
        double tau = c->tick->tau[k], lim = c->limit[k];
        PyObject *item;
        c->applied[k] = tau < -lim ? -lim : (tau > lim ? lim : tau);
        if (!(item = PyFloat_FromDouble(c->applied[k] - c->d[k]))) {
            Py_DECREF(load);
            return -1;
        }
        PyList_SET_ITEM(load, k, item);
    }
    r = PyObject_CallFunctionObjArgs(c->set_parameter, c->force_item, c->force_name, load, NULL);
    Py_DECREF(load);
    if (!r) return -1;
    Py_DECREF(r);
    return 0;
}

int vdcsim_ticks(const Loop *c, const double *times, int count) {
    int i;
    for (i = 0; i < count; i++) {
        int failed;
        if (advance(c, times[i]) < 0 || read_sensors(c) < 0) return -2;
        if ((failed = vdcsim_tick(c->tick, times[i])) >= 0) return failed;
        if (set_torque(c) < 0) return -2;
    }
    return -1;
}
