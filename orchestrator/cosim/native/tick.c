/* One slave-loop tick for every module controller in one call: step each FMU to t, set its
 * sensors, read its torque. The FMI functions come as pointers from the FMUs already loaded, so
 * the per-tick cost is these C calls alone. Returns -1, or 4k + {0: doStep, 1: set, 2: get} of the
 * first call of module k that returned an error (fmiDiscard or worse), or 4k + 3 where module k's
 * torque is not finite (a foreign controller's NaN is named here, before the plant gets it).
 *
 * Each call is announced in the run's Activity (orchestrator/process/activity.py) before it is made, as
 * codes[i] for the call numbered i as above, and cleared after: a supervisor that finds the loop
 * crashed or stuck reads there which FMU and function it was in. */
#include <math.h>

#include "tick.h"

int vdcsim_tick(const Tick *c, double t) {
    int k;
    c->activity->t = t;
    for (k = 0; k < c->n; k++) {
        double h = t - c->times[k];
        void *comp = c->comp[k];
        if (h > 1e-13) {
            int s;
            ANNOUNCE(c, 3 * k);
            if (c->fmi == 3) {
                bool event, terminate, early;
                double last;
                s = ((step3_t)c->step[k])(comp, c->times[k], h, true, &event, &terminate, &early, &last);
            } else {
                s = ((step2_t)c->step[k])(comp, c->times[k], h, 1);
            }
            DONE(c);
            if (s > 1) return 4 * k;
            c->times[k] = t;
        }
        ANNOUNCE(c, 3 * k + 1);
        if ((c->fmi == 3 ? ((set3_t)c->set[k])(comp, c->vr_sensors + c->ns * k, c->ns_k[k], c->sensors + c->ns * k,
                                               c->ns_k[k])
                         : ((set2_t)c->set[k])(comp, c->vr_sensors + c->ns * k, c->ns_k[k], c->sensors + c->ns * k)) > 1) {
            DONE(c);
            return 4 * k + 1;
        }
        ANNOUNCE(c, 3 * k + 2);
        if ((c->fmi == 3 ? ((get3_t)c->get[k])(comp, c->vr_tau + k, 1, c->tau + k, 1)
                         : ((get2_t)c->get[k])(comp, c->vr_tau + k, 1, c->tau + k)) > 1) {
            DONE(c);
            return 4 * k + 2;
        }
        if (!isfinite(c->tau[k])) {
            DONE(c);
            return 4 * k + 3;
        }
    }
    DONE(c);
    return -1;
}

/* One communication cycle A–D of an ideal network (no latency, no loss) at the period start: each
 * slave's A (and, where nd > 0, its nd diagnostics, before the exchange changes them), the master's
 * steps 2 and 6 and each slave's step 4 and τ update, as the event timeline would run them at that
 * instant. A (n×2), diag (n×nd), B (n×nB Reals, n×nBi Integers), C (n×nC), D (n) and the new torques
 * tau (n) are returned. The Integer variables (the period counters) go through fmi2Get/SetInteger
 * (int) or fmi3Get/SetInt64 (int64_t), right after the Reals of the same step.
 * Returns -1, or the number of the failing call: 0 master set A, 1 master set cycle, 2 master get B,
 * 3 master set C, 4 master get D, 5 + 6k + {0: get A, 1: get diagnostics, 2: set B, 3: get C,
 * 4: set D, 5: get τ} of module k. */
/* Element i of an Integer buffer of the cycle's FMI version. */
void *cycle_integer_at(const Cycle *c, void *buf, size_t i) {
    return (char *)buf + i * (c->fmi == 3 ? sizeof(int64_t) : sizeof(int));
}

/* Call number i of the cycle (numbered as vdcsim_cycle returns them): failed (non-zero) or not. */
int cycle_set_failed(const Cycle *c, int i, void *f, void *comp, const unsigned *vr, size_t n, const double *v) {
    int s;
    ANNOUNCE(c, i);
    s = c->fmi == 3 ? ((set_t)f)(comp, vr, n, v, n) : ((set2_t)f)(comp, vr, n, v);
    DONE(c);
    return s > 1;
}

int cycle_get_failed(const Cycle *c, int i, void *f, void *comp, const unsigned *vr, size_t n, double *v) {
    int s;
    ANNOUNCE(c, i);
    s = c->fmi == 3 ? ((get_t)f)(comp, vr, n, v, n) : ((get2_t)f)(comp, vr, n, v);
    DONE(c);
    return s > 1;
}

int cycle_seti_failed(const Cycle *c, int i, void *f, void *comp, const unsigned *vr, size_t n, const void *v) {
    int s;
    if (n == 0) return 0;
    ANNOUNCE(c, i);
    s = c->fmi == 3 ? ((seti3_t)f)(comp, vr, n, (const int64_t *)v, n) : ((seti2_t)f)(comp, vr, n, (const int *)v);
    DONE(c);
    return s > 1;
}

int cycle_geti_failed(const Cycle *c, int i, void *f, void *comp, const unsigned *vr, size_t n, void *v) {
    int s;
    if (n == 0) return 0;
    ANNOUNCE(c, i);
    s = c->fmi == 3 ? ((geti3_t)f)(comp, vr, n, (int64_t *)v, n) : ((geti2_t)f)(comp, vr, n, (int *)v);
    DONE(c);
    return s > 1;
}

int vdcsim_cycle(const Cycle *c) {
    int k, n = c->n, nB = c->nB, nC = c->nC, nd = c->nd;
    for (k = 0; k < n; k++) {
        if (cycle_get_failed(c, 5 + 6 * k, c->get[k], c->comp[k], c->vr_A, c->nA, c->A + c->nA * k)) return 5 + 6 * k;
        if (nd > 0 && cycle_get_failed(c, 6 + 6 * k, c->get[k], c->comp[k], c->vr_diag, nd, c->diag + nd * k))
            return 6 + 6 * k;
    }
    if (cycle_set_failed(c, 0, c->m_set, c->m_comp, c->m_vr_A, c->nA * n, c->A)) return 0;
    if (cycle_set_failed(c, 1, c->m_set, c->m_comp, c->m_vr_cycle, c->n_cycle, c->cycle) ||
        cycle_seti_failed(c, 1, c->m_seti, c->m_comp, c->m_vr_cycle_i, c->n_cycle_i, c->cycle_i))
        return 1;
    if (cycle_get_failed(c, 2, c->m_get, c->m_comp, c->m_vr_B, nB * n, c->B) ||
        cycle_geti_failed(c, 2, c->m_geti, c->m_comp, c->m_vr_Bi, c->nBi * n, c->Bi))
        return 2;
    for (k = 0; k < n; k++) {
        if (cycle_set_failed(c, 7 + 6 * k, c->set[k], c->comp[k], c->vr_B, nB, c->B + nB * k) ||
            cycle_seti_failed(c, 7 + 6 * k, c->seti[k], c->comp[k], c->vr_Bi, c->nBi, cycle_integer_at(c, c->Bi, c->nBi * k)))
            return 7 + 6 * k;
        if (cycle_get_failed(c, 8 + 6 * k, c->get[k], c->comp[k], c->vr_C, nC, c->C + nC * k)) return 8 + 6 * k;
    }
    if (cycle_set_failed(c, 3, c->m_set, c->m_comp, c->m_vr_C, nC * n, c->C)) return 3;
    if (cycle_get_failed(c, 4, c->m_get, c->m_comp, c->m_vr_D, n, c->D)) return 4;
    for (k = 0; k < n; k++) {
        if (cycle_set_failed(c, 9 + 6 * k, c->set[k], c->comp[k], c->vr_D, 1, c->D + k)) return 9 + 6 * k;
        if (cycle_get_failed(c, 10 + 6 * k, c->get[k], c->comp[k], c->vr_tau, 1, c->tau + k)) return 10 + 6 * k;
    }
    return -1;
}
