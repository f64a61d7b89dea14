/* Whole periods of a network with latency, loss or a bus (vdcsim_network_periods), in one call: what
 * CoSimulation.run does for a period with the event-driven exchange (orchestrator/cosim/exchange.py,
 * Messages), the Python event path this mirrors call for call and draw for draw:
 *
 * - the period start's tick; every module's A (and diagnostics), the period's log row and the
 *   monitor's statistics (loop.c); the A messages sent;
 * - the period's other ticks, each after the events due before it; after the last tick the events up
 *   to the period's end (one arriving at it too);
 * - the events are the messages' arrivals (or their deadline), in the order of the timeline's queue:
 *   time, then the order they were sent in (its priority A < B < C < D never decides: each step waits
 *   for all n messages of the one before, so one kind at a time is under way); their handlers are
 *   Messages._on_A … _on_D;
 * - every latency, computation time and loss is drawn from the run's one generator (the scenario's
 *   seed) through NumPy's C API for its Generator, in the order network.py draws them, so that the
 *   run is the Python path's, bit for bit (its messages, its log).
 *
 * Each period's messages go into a block (network.RECORD × 4n, NaN past the last) for the log, and
 * into the table of messages by kind and fate (NetworkModel.table). */
#include "loop.h"

#include <math.h>
#include <string.h>

#include "numpy/random/distributions.h"

enum { DELIVERED, LATE, LOST, NOT_SENT };       /* network.py's fates */
enum { KIND_A, KIND_B, KIND_C, KIND_D };        /* its kinds */
#define SAME_INSTANT 1e-12                      /* timeline.py */
#define MIN_STEP 1e-13
#define RECORD 6                                /* a message's fields in the log (network.RECORD) */

typedef struct {
    int type;                   /* 0 fixed (a), 1 uniform (low a, high - low b), 2 normal (mean a, std b; at least 0) */
    double a, b;
} Delay;

typedef struct {
    bitgen_t *rng;              /* the run's generator (NetworkModel.rng) */
    Delay latency, jitter, compute_master, compute_slave; /* jitter: a bus's per frame */
    int bus;                    /* a daisy-chained bus (the master polls A and C module by module) */
    double bit_rate, hop_delay, loss, deadline; /* deadline: the fraction of the period */
    int skip;                   /* policy skip (else hold) */
    int bits_one[4], bits_all[4]; /* bits of a frame with one module's part, with every module's (a bus's broadcast) */
    double *bus_free;           /* when the bus is free again (NetworkModel.bus_free), carried across calls */
    int64_t *table;             /* 4 × 4: messages by kind and fate, updated */
    double *messages;           /* count × RECORD × 4n: each period's messages as the log keeps them */
} Net;

typedef struct {
    double t, t_send, t_arrival;
    int seq, kind, k, fate, bits;
} Event;

/* One period's exchange as it stands (exchange.Cycle), and the timeline's queue. */
typedef struct {
    const Periods *pp;
    const Net *net;
    int i, pending, complete, noted, queued, seq;
    double deadline;
    double *block;              /* this period's messages */
    double *C_ready;            /* n: when module k's C is ready; NAN: it sends none */
    Event *queue;               /* at most 4n: every message of the period is one event */
} State;

static double draw(const Delay *d, bitgen_t *rng) { /* network.draw */
    double x;
    switch (d->type) {
    case 1:
        return random_uniform(rng, d->a, d->b);
    case 2:
        x = random_normal(rng, d->a, d->b);
        return x > 0.0 ? x : 0.0; /* max(0.0, x) */
    default:
        return d->a;
    }
}

static void note(State *s, const Event *e) { /* Recorder.message */
    int m = 4 * s->pp->loop->n;
    if (s->noted < m) {
        double *b = s->block + s->noted;
        b[0] = e->kind;
        b[m] = e->k + 1;
        b[2 * m] = e->t_send;
        b[3 * m] = e->t_arrival;
        b[4 * m] = e->fate;
        b[5 * m] = e->bits;
    }
    s->noted++;
}

static void count(State *s, int kind, int fate) {
    s->net->table[4 * kind + fate]++;
}

static void push(State *s, int kind, int k, double t_send, double t_arrival, int fate, int bits) { /* Messages._send */
    Event *e = s->queue + s->queued++;
    e->t = s->deadline < t_arrival ? s->deadline : t_arrival;
    e->t_send = t_send;
    e->t_arrival = t_arrival;
    e->seq = s->seq++;
    e->kind = kind;
    e->k = k;
    e->fate = fate;
    e->bits = bits;
}

static void message(State *s, int kind, int k, double start, double arrival, int bits) { /* NetworkModel._message */
    const Net *net = s->net;
    int fate = net->loss > 0 && random_standard_uniform(net->rng) < net->loss ? LOST
               : arrival > s->deadline + SAME_INSTANT ? LATE : DELIVERED;
    count(s, kind, fate);
    push(s, kind, k, start, arrival, fate, bits);
}

static void uplink(State *s, int kind, const double *ready) { /* NetworkModel.uplink; ready NAN: not sent */
    const Net *net = s->net;
    int k, bits = net->bits_one[kind];
    for (k = 0; k < s->pp->loop->n; k++) {
        double start, arrival;
        if (isnan(ready[k])) {
            count(s, kind, NOT_SENT);
            push(s, kind, k, s->deadline, s->deadline, NOT_SENT, 0);
            continue;
        }
        if (net->bus) {
            start = *net->bus_free > ready[k] ? *net->bus_free : ready[k];
            arrival = start + bits / net->bit_rate + (k + 1) * net->hop_delay + draw(&net->jitter, net->rng);
            *net->bus_free = arrival;
        } else {
            start = ready[k];
            arrival = ready[k] + draw(&net->latency, net->rng);
        }
        message(s, kind, k, start, arrival, bits);
    }
}

static void downlink(State *s, int kind, double ready) { /* NetworkModel.downlink: one broadcast frame */
    const Net *net = s->net;
    int k, n = s->pp->loop->n;
    double arrivals[n], start = ready;
    if (net->bus) {
        double end;
        start = *net->bus_free > ready ? *net->bus_free : ready;
        end = start + net->bits_all[kind] / net->bit_rate + draw(&net->jitter, net->rng);
        *net->bus_free = end;
        for (k = 0; k < n; k++) arrivals[k] = end + (k + 1) * net->hop_delay;
    } else {
        for (k = 0; k < n; k++) arrivals[k] = ready + draw(&net->latency, net->rng);
    }
    for (k = 0; k < n; k++) message(s, kind, k, start, arrivals[k], net->bus ? net->bits_all[kind] : net->bits_one[kind]);
}

/* Under skip, a cycle with a lost or late message does not go on: the rest of its kinds are not sent. */
static int skipped(State *s, int from_kind, double t) {
    int kind, k;
    if (!s->net->skip || s->complete) return 0;
    for (kind = from_kind; kind <= KIND_D; kind++)
        for (k = 0; k < s->pp->loop->n; k++) {
            Event e = {t, t, t, 0, kind, k, NOT_SENT, 0};
            count(s, kind, NOT_SENT);
            note(s, &e);
        }
    return 1;
}

static int step_module(const Tick *c, int k, double t) { /* ControllerNetwork.advance: -1 or 4k (doStep failed) */
    double h = t - c->times[k];
    int st;
    if (!(h > MIN_STEP)) return -1;
    ANNOUNCE(c, 3 * k);
    if (c->fmi == 3) {
        bool event, terminate, early;
        double last;
        st = ((step3_t)c->step[k])(c->comp[k], c->times[k], h, true, &event, &terminate, &early, &last);
    } else {
        st = ((step2_t)c->step[k])(c->comp[k], c->times[k], h, 1);
    }
    DONE(c);
    if (st > 1) return 4 * k;
    c->times[k] = t;
    return -1;
}

#define CYCLE_CALL(call, i) \
    do { if (call) return VDCSIM_CYCLE_FAILED + (i); } while (0)

/* The handlers: -1, or the failed call (a tick's number, VDCSIM_CYCLE_FAILED + the cycle's, the plant's). */
static int on_A(State *s, const Event *e) {
    const Periods *pp = s->pp;
    const Cycle *cc = pp->cycle;
    int n = cc->n;
    size_t integer = cc->fmi == 3 ? sizeof(int64_t) : sizeof(int);
    if (e->fate != DELIVERED) s->complete = 0;
    note(s, e);
    if (e->fate == DELIVERED)
        CYCLE_CALL(cycle_set_failed(cc, 0, cc->m_set, cc->m_comp, cc->m_vr_A + cc->nA * e->k, cc->nA, cc->A + cc->nA * e->k), 0);
    if (--s->pending || skipped(s, KIND_B, e->t)) return -1;
    /* step 2: the period's number, t0 and the trajectory, then B */
    memcpy(pp->cycle_in, pp->inputs + s->i * cc->n_cycle, sizeof(double) * cc->n_cycle);
    memcpy(pp->cycle_in_i, (const char *)pp->inputs_i + s->i * cc->n_cycle_i * integer, cc->n_cycle_i * integer);
    CYCLE_CALL(cycle_set_failed(cc, 1, cc->m_set, cc->m_comp, cc->m_vr_cycle, cc->n_cycle, cc->cycle) ||
               cycle_seti_failed(cc, 1, cc->m_seti, cc->m_comp, cc->m_vr_cycle_i, cc->n_cycle_i, cc->cycle_i), 1);
    CYCLE_CALL(cycle_get_failed(cc, 2, cc->m_get, cc->m_comp, cc->m_vr_B, cc->nB * n, cc->B) ||
               cycle_geti_failed(cc, 2, cc->m_geti, cc->m_comp, cc->m_vr_Bi, cc->nBi * n, cc->Bi), 2);
    s->pending = n;
    downlink(s, KIND_B, e->t + draw(&s->net->compute_master, s->net->rng));
    return -1;
}

static int on_B(State *s, const Event *e) {
    const Cycle *cc = s->pp->cycle;
    int k = e->k, failed;
    if (e->fate != DELIVERED) s->complete = 0;
    note(s, e);
    if (e->fate == DELIVERED || !s->net->skip) {
        if ((failed = step_module(s->pp->loop->tick, k, e->t)) != -1) return failed;
        if (e->fate == DELIVERED) /* step 4 runs on the new B */
            CYCLE_CALL(cycle_set_failed(cc, 7 + 6 * k, cc->set[k], cc->comp[k], cc->vr_B, cc->nB, cc->B + cc->nB * k) ||
                       cycle_seti_failed(cc, 7 + 6 * k, cc->seti[k], cc->comp[k], cc->vr_Bi, cc->nBi,
                                         cycle_integer_at(cc, cc->Bi, cc->nBi * k)), 7 + 6 * k);
        s->C_ready[k] = e->t + draw(&s->net->compute_slave, s->net->rng);
        CYCLE_CALL(cycle_get_failed(cc, 8 + 6 * k, cc->get[k], cc->comp[k], cc->vr_C, cc->nC, cc->C + cc->nC * k),
                   8 + 6 * k);
    }
    if (--s->pending) return -1;
    s->pending = cc->n;
    uplink(s, KIND_C, s->C_ready);
    return -1;
}

static int on_C(State *s, const Event *e) {
    const Cycle *cc = s->pp->cycle;
    int k = e->k;
    if (e->fate != DELIVERED) s->complete = 0;
    note(s, e);
    if (e->fate == DELIVERED)
        CYCLE_CALL(cycle_set_failed(cc, 3, cc->m_set, cc->m_comp, cc->m_vr_C + cc->nC * k, cc->nC, cc->C + cc->nC * k), 3);
    if (--s->pending || skipped(s, KIND_D, e->t)) return -1;
    CYCLE_CALL(cycle_get_failed(cc, 4, cc->m_get, cc->m_comp, cc->m_vr_D, cc->n, cc->D), 4); /* step 6 */
    downlink(s, KIND_D, e->t + draw(&s->net->compute_master, s->net->rng));
    return -1;
}

static int on_D(State *s, const Event *e) {
    const Loop *c = s->pp->loop;
    const Cycle *cc = s->pp->cycle;
    int k = e->k, failed;
    if (e->fate != DELIVERED) s->complete = 0;
    note(s, e);
    if (e->fate != DELIVERED) return -1; /* the slave holds its τ_ak */
    if ((failed = vdcsim_advance(c, e->t)) != -1 || (failed = step_module(c->tick, k, e->t)) != -1) return failed;
    CYCLE_CALL(cycle_set_failed(cc, 9 + 6 * k, cc->set[k], cc->comp[k], cc->vr_D, 1, cc->D + k), 9 + 6 * k);
    CYCLE_CALL(cycle_get_failed(cc, 10 + 6 * k, cc->get[k], cc->comp[k], cc->vr_tau, 1, c->tick->tau + k), 10 + 6 * k);
    return vdcsim_set_torque(c);
}

static int earlier(const Event *a, const Event *b) { /* the timeline's heap order */
    return a->t < b->t || (a->t == b->t && a->seq < b->seq);
}

/* The events before t (through: up to t + SAME_INSTANT), each handled in the queue's order. */
static int run_events(State *s, double t, int through) {
    while (s->queued) {
        int j, first = 0, failed;
        Event e;
        for (j = 1; j < s->queued; j++)
            if (earlier(s->queue + j, s->queue + first)) first = j;
        if (through ? !(s->queue[first].t <= t + SAME_INSTANT) : !(s->queue[first].t < t)) return -1;
        e = s->queue[first];
        s->queue[first] = s->queue[--s->queued];
        switch (e.kind) {
        case KIND_A: failed = on_A(s, &e); break;
        case KIND_B: failed = on_B(s, &e); break;
        case KIND_C: failed = on_C(s, &e); break;
        default: failed = on_D(s, &e);
        }
        if (failed != -1) return failed;
    }
    return -1;
}

/* Returns as vdcsim_periods does (loop.c); the periods cycled are those whose messages are all in
 * net->messages (a period that diverged at its start or failed on the way has none there). */
int vdcsim_network_periods(Periods *pp, const Net *net) {
    const Loop *c = pp->loop;
    const Cycle *cc = pp->cycle;
    int i, j, k, failed, n = c->n, m = 4 * n;
    double C_ready[n];
    Event queue[m];
    State s = {pp, net, 0, 0, 1, 0, 0, 0, 0, NULL, C_ready, queue};
    pp->recorded = pp->cycled = pp->pending->finished = 0;
    for (i = 0; i < pp->count; i++) {
        double t0 = (pp->first + i) * pp->T;
        s.i = i, s.deadline = t0 + net->deadline * pp->T;
        s.noted = s.queued = s.seq = 0, s.complete = 1, s.pending = n;
        s.block = net->messages + (size_t)i * RECORD * m;
        for (j = 0; j < RECORD * m; j++) s.block[j] = NAN;
        for (k = 0; k < n; k++) C_ready[k] = NAN;
        if ((failed = vdcsim_plant_tick(c, t0)) != -1) return failed; /* Exchange.tick, then Messages.start */
        for (k = 0; k < n; k++) {
            CYCLE_CALL(cycle_get_failed(cc, 5 + 6 * k, cc->get[k], cc->comp[k], cc->vr_A, cc->nA, cc->A + cc->nA * k), 5 + 6 * k);
            if (cc->nd > 0)
                CYCLE_CALL(cycle_get_failed(cc, 6 + 6 * k, cc->get[k], cc->comp[k], cc->vr_diag, cc->nd,
                                            cc->diag + cc->nd * k), 6 + 6 * k);
        }
        if ((failed = vdcsim_snapshot(pp, i)) != -1) return failed;
        failed = vdcsim_record(pp, i);
        pp->recorded++;
        if (failed < 0) return -3;
        {
            double sent[n];
            for (k = 0; k < n; k++) sent[k] = t0;
            uplink(&s, KIND_A, sent);
        }
        for (j = 1; j < pp->ticks; j++) {
            double t = t0 + j * pp->h;
            if ((failed = run_events(&s, t, 0)) != -1 || (failed = vdcsim_plant_tick(c, t)) != -1) return failed;
        }
        if ((failed = run_events(&s, t0 + pp->T, 1)) != -1) return failed;
        pp->cycled++;
        pp->pending->finished++;
        if (c->tick->activity->requested) return -4;
    }
    return -1;
}
