/* One slave-loop tick for every module controller in one call: step each FMU to t, set its
 * sensors, read its torque. The FMI functions come as pointers from the FMUs already loaded, so
 * the per-tick cost is these C calls alone. Returns -1, or 3k + {0: doStep, 1: set, 2: get} of the
 * first call of module k that returned an error (fmiDiscard or worse). */
#include <stdbool.h>
#include <stddef.h>

typedef int (*step2_t)(void *, double, double, int);
typedef int (*step3_t)(void *, double, double, bool, bool *, bool *, bool *, double *);
typedef int (*set2_t)(void *, const unsigned *, size_t, const double *);
typedef int (*set3_t)(void *, const unsigned *, size_t, const double *, size_t);
typedef int (*get2_t)(void *, const unsigned *, size_t, double *);
typedef int (*get3_t)(void *, const unsigned *, size_t, double *, size_t);

int vdcsim_tick(int fmi, int n, void *const *comp, void *const *step, void *const *set, void *const *get,
                double *times, double t, const unsigned *vr_sensors, const double *sensors,
                const unsigned *vr_tau, double *tau) {
    int k;
    for (k = 0; k < n; k++) {
        double h = t - times[k];
        if (h > 1e-13) {
            int s;
            if (fmi == 3) {
                bool event, terminate, early;
                double last;
                s = ((step3_t)step[k])(comp[k], times[k], h, true, &event, &terminate, &early, &last);
            } else {
                s = ((step2_t)step[k])(comp[k], times[k], h, 1);
            }
            if (s > 1) return 3 * k;
            times[k] = t;
        }
        if ((fmi == 3 ? ((set3_t)set[k])(comp[k], vr_sensors + 2 * k, 2, sensors + 2 * k, 2)
                      : ((set2_t)set[k])(comp[k], vr_sensors + 2 * k, 2, sensors + 2 * k)) > 1)
            return 3 * k + 1;
        if ((fmi == 3 ? ((get3_t)get[k])(comp[k], vr_tau + k, 1, tau + k, 1)
                      : ((get2_t)get[k])(comp[k], vr_tau + k, 1, tau + k)) > 1)
            return 3 * k + 2;
    }
    return -1;
}
