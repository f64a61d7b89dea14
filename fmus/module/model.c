/* A slave node (paper §2.3): step 4 when a new Communication B arrives, step 8 and the adaptation
 * of (18), (19), (32), (33) in its local loop. The regressor is CasADi's (fmus/generated). */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "spatial.h"
#include "vdc_math.h"
#include "vdc_regressor.h"

#define SAME_TIME(a, b, T) (fabs((a) - (b)) <= 1e-6 * (T))

static void regressor(const vdc_real dVr[6], const vdc_real Vr[6], const vdc_real omega[3], const vdc_real g[3], vdc_real Y[78]) {
    const vdc_real *arg[4];
    vdc_real *res[1];
    arg[0] = dVr, arg[1] = Vr, arg[2] = omega, arg[3] = g;
    res[0] = Y; /* column-major 6x13 */
    vdc_regressor(arg, res, NULL, NULL, 0);
}

/* θ̂ ← clip(θ̂ + Δt ρ κ, lo, hi), κ of the P function (spec §5.4) */
static vdc_real p_update(vdc_real theta_hat, vdc_real s, vdc_real rho, vdc_real lo, vdc_real hi, vdc_real dt) {
    vdc_real kappa = ((theta_hat <= lo && s <= 0) || (theta_hat >= hi && s >= 0)) ? 0 : s;
    vdc_real x = theta_hat + dt * rho * kappa;
    return x < lo ? lo : (x > hi ? hi : x);
}

static int positive_definite(const vdc_real K[36]) {
    vdc_real L[36];
    int i, j, p;
    for (i = 0; i < 6; i++)
        for (j = 0; j < 6; j++)
            if (vdc_fabs(K[6 * i + j] - K[6 * j + i]) > 1e-12 * (1.0 + vdc_fabs(K[6 * i + j]))) return 0;
    memcpy(L, K, sizeof(L));
    for (j = 0; j < 6; j++) { /* Cholesky */
        vdc_real d = L[6 * j + j];
        for (p = 0; p < j; p++) d -= L[6 * j + p] * L[6 * j + p];
        if (!(d > 0)) return 0;
        L[6 * j + j] = vdc_sqrt(d);
        for (i = j + 1; i < 6; i++) {
            vdc_real v = L[6 * i + j];
            for (p = 0; p < j; p++) v -= L[6 * i + p] * L[6 * j + p];
            L[6 * i + j] = v / L[6 * j + j];
        }
    }
    return 1;
}

#define REQUIRE(cond, ...)                                                                                             \
    if (!(cond)) {                                                                                                     \
        snprintf(msg, len, __VA_ARGS__);                                                                               \
        return 1;                                                                                                      \
    }

static int check_bounds(const char *name, const vdc_real *lo, const vdc_real *hi, const vdc_real *x0, int n, char *msg,
                        size_t len) {
    int i;
    for (i = 0; i < n; i++) {
        char label[64];
        if (n > 1) snprintf(label, sizeof(label), "%s[%d]", name, i + 1);
        else snprintf(label, sizeof(label), "%s", name);
        REQUIRE(lo[i] <= hi[i], "%s: lower bound %g is above upper bound %g", label, lo[i], hi[i]);
        REQUIRE(lo[i] <= x0[i] && x0[i] <= hi[i], "%s: initial estimate %g is outside [%g, %g]", label, x0[i], lo[i],
                hi[i]);
    }
    return 0;
}

int model_check(const ModelData *m, char *msg, size_t len) {
    int i;
    REQUIRE(positive_definite(m->K_A), "K_A must be symmetric positive definite");
    REQUIRE(positive_definite(m->K_C), "K_C must be symmetric positive definite");
    REQUIRE(m->k > 0, "k = %g must be > 0", m->k);
    REQUIRE(m->lambda_ > 0, "lambda = %g must be > 0", m->lambda_);
    REQUIRE(m->T > 0, "T = %g must be > 0", m->T);
    REQUIRE(m->h_adapt > 0, "adaptation_step = %g must be > 0", m->h_adapt);
    for (i = 0; i < 13; i++) {
        REQUIRE(m->rho_A[i] > 0, "rho_A[%d] = %g must be > 0", i + 1, m->rho_A[i]);
        REQUIRE(m->rho_C[i] > 0, "rho_C[%d] = %g must be > 0", i + 1, m->rho_C[i]);
    }
    REQUIRE(m->rho_m > 0, "rho_m = %g must be > 0", m->rho_m);
    REQUIRE(m->rho_d > 0, "rho_d = %g must be > 0", m->rho_d);
    REQUIRE(m->F_c >= 0, "F_c = %g must be >= 0", m->F_c);
    REQUIRE(m->b >= 0, "b = %g must be >= 0", m->b);
    REQUIRE(m->eps > 0, "eps = %g must be > 0", m->eps);
    REQUIRE(m->compliance_mode >= 0 && m->compliance_mode <= 2,
            "compliance.mode = %lld must be 0 (none), 1 (deflection) or 2 (dual)", (long long)m->compliance_mode);
    if (m->compliance_mode != 0) {
        REQUIRE(m->K1 > 0 && m->K2 > 0 && m->K3 > 0, "drive.K1, K2, K3 = %g, %g, %g must be > 0", m->K1, m->K2, m->K3);
        REQUIRE(0 < m->T1 && m->T1 < m->T2, "drive.T1 = %g and T2 = %g must satisfy 0 < T1 < T2", m->T1, m->T2);
        REQUIRE(m->omega_f > 0, "compliance.omega_f = %g must be > 0", m->omega_f);
        REQUIRE(m->omega_c > 0, "compliance.omega_c = %g must be > 0", m->omega_c);
        REQUIRE(m->omega_d > 0, "compliance.omega_d = %g must be > 0", m->omega_d);
        REQUIRE(m->omega_g > 0, "compliance.omega_g = %g must be > 0", m->omega_g);
    }
    REQUIRE(m->alpha >= 0, "compliance.alpha = %g must be >= 0", m->alpha);
    REQUIRE(m->J_link >= 0, "compliance.J = %g must be >= 0", m->J_link);
    REQUIRE(m->alpha == 0 || m->compliance_mode == 2,
            "compliance.alpha = %g needs compliance.mode = 2 (dual): the damping reads the link encoder", m->alpha);
    for (i = 0; i < (int)(sizeof(m->te_a) / sizeof(m->te_a[0])); i++)
        REQUIRE(m->te_a[i] == 0 || m->compliance_mode != 0, "compliance.te_a[%d] = %g needs compliance.mode = 1 or 2: "
                "the transmission-error map corrects the drive's estimates", i + 1, m->te_a[i]);
    if (check_bounds("theta_A", m->theta_A_lo, m->theta_A_hi, m->theta_A0, 13, msg, len) ||
        check_bounds("theta_C", m->theta_C_lo, m->theta_C_hi, m->theta_C0, 13, msg, len) ||
        check_bounds("I_m", &m->I_m_lo, &m->I_m_hi, &m->I_m0, 1, msg, len) ||
        check_bounds("d", &m->d_lo, &m->d_hi, &m->d0, 1, msg, len))
        return 1;
    return 0;
}

void model_initialize(ModelData *m) {
    ModelState *s = &m->state;
    memcpy(m->theta_hat_A, m->theta_A0, sizeof(m->theta_hat_A));
    memcpy(m->theta_hat_C, m->theta_C0, sizeof(m->theta_hat_C));
    m->I_m_hat = m->I_m0;
    m->d_hat = m->d0;
    memset(s, 0, sizeof(*s));
    s->samples[0].period = s->samples[1].period = -1;
    memset(m->A_Fs_r, 0, sizeof(m->A_Fs_r));
    memset(m->C_Fs_r, 0, sizeof(m->C_Fs_r));
    memset(m->s_A, 0, sizeof(m->s_A));
    memset(m->s_C, 0, sizeof(m->s_C));
    memset(m->dV_A, 0, sizeof(m->dV_A));
    memset(m->dV_C, 0, sizeof(m->dV_C));
    m->tau_s_hat = m->tau_s0;
}

/* Φ(τ) = κ⁻¹(τ): the catalog's piecewise-linear wind-up at a transmitted torque (spec §3) */
static vdc_real deflection_law(const ModelData *m, vdc_real tau) {
    vdc_real phi1 = m->T1 / m->K1, phi2 = phi1 + (m->T2 - m->T1) / m->K2, a = vdc_fabs(tau), phi;
    phi = a <= m->T1 ? a / m->K1 : (a <= m->T2 ? phi1 + (a - m->T1) / m->K2 : phi2 + (a - m->T2) / m->K3);
    return tau > 0 ? phi : (tau < 0 ? -phi : 0);
}

/* x + ê(θ), ê(θ) = Σ a_i sin(f_i θ + p_i): a quantity the motor encoder's θ enters, read as the gear's
 * output θ + ê(θ) by the transmission-error map (x itself without a map). ê is added last, to the
 * wind-up's small differences rather than to θ, so that single precision does not round it into θ's
 * last bits. */
static vdc_real with_te(const ModelData *m, vdc_real x) {
    vdc_real e = 0;
    size_t i;
    int mapped = 0;
    for (i = 0; i < sizeof(m->te_a) / sizeof(m->te_a[0]); i++)
        if (m->te_a[i] != 0) {
            e += m->te_a[i] * vdc_sin(m->te_f[i] * m->q + m->te_p[i]);
            mapped = 1;
        }
    return mapped ? x + e : x;
}

/* θ̇ + θ̇ ê'(θ), ê'(θ) = Σ a_i f_i cos(f_i θ + p_i): the gear output's rate, the joint rate the loops
 * use (θ̇ without a map) */
static vdc_real joint_rate(const ModelData *m) {
    vdc_real slope = 0;
    size_t i;
    int mapped = 0;
    for (i = 0; i < sizeof(m->te_a) / sizeof(m->te_a[0]); i++)
        if (m->te_a[i] != 0) {
            slope += m->te_a[i] * m->te_f[i] * vdc_cos(m->te_f[i] * m->q + m->te_p[i]);
            mapped = 1;
        }
    return mapped ? m->qdot + m->qdot * slope : m->qdot;
}

/* φ̂ = Φ(τ̄_s); none: 0 */
static vdc_real deflection_estimate(const ModelData *m) {
    return m->compliance_mode == 0 ? 0 : deflection_law(m, m->tau_s_hat);
}

/* δ̂; before the first step dual's is seeded where its filter would settle on the first reading,
 * θ + ê(θ) − Φ(τ̄_s) − q_link (q̂ = q_link at the start), not at a stiffness model's error */
static vdc_real correction(const ModelData *m) {
    if (m->compliance_mode == 2 && !m->state.started) return with_te(m, m->q - deflection_estimate(m) - m->q_link);
    return m->state.delta;
}

/* φ_e = θ + ê(θ) − q_link − J q̈_kd / K1: the wind-up the encoders measure less what the desired
 * motion's acceleration needs (dual) */
static vdc_real wind_up(const ModelData *m) {
    return with_te(m, m->q - m->q_link - m->J_link * (m->state.has_B ? m->B_qd_ddot : 0) / m->K1);
}

/* the high-pass's two low-pass states; before the first step seeded at the reading, φ̄₁ = φ_e and
 * φ̄₂ = 0 (no give at the start) */
static vdc_real wind_up_low_pass(const ModelData *m, int i) {
    return m->state.started ? m->state.phi_bar[i] : (i == 0 ? wind_up(m) : 0);
}

/* α φ̃, φ̃ = φ_e − φ̄₁ − φ̄₂ = φ_e through s²/(s + ω_d)² */
static vdc_real high_passed_give(const ModelData *m) {
    return m->alpha * (wind_up(m) - wind_up_low_pass(m, 0) - wind_up_low_pass(m, 1));
}

/* the rate the joint gives way by: α φ̃ low-passed at ω_g (0 at the start; dual) */
static vdc_real drive_damping(const ModelData *m) {
    return m->compliance_mode == 2 ? m->state.give : 0;
}

/* q̂ = θ + ê(θ) − φ̂ − δ̂ (δ̂ = 0 with deflection); none: the encoder's angle as it is */
static vdc_real link_angle_estimate(const ModelData *m) {
    return m->compliance_mode == 0 ? m->q : with_te(m, m->q - deflection_estimate(m) - correction(m));
}

/* exact first-order holds: τ̄_s → τ_a + d̂ at ω_f; dual: δ̂ → θ + ê(θ) − Φ(τ̄_s) − q_link at ω_c, at ω_d
 * φ̄₁ → φ_e and φ̄₂ → φ_e − φ̄₁, and the give → α φ̃ at ω_g */
static void filter_drive(ModelData *m, vdc_real d_hat, vdc_real dt) {
    if (m->compliance_mode == 0) return;
    if (m->compliance_mode == 2) {
        vdc_real g = -vdc_expm1(-m->omega_d * dt), hp = wind_up(m) - m->state.phi_bar[0];
        m->state.delta += -vdc_expm1(-m->omega_c * dt) * with_te(m, m->q - deflection_estimate(m) - m->q_link - m->state.delta);
        m->state.give += -vdc_expm1(-m->omega_g * dt) * (high_passed_give(m) - m->state.give);
        m->state.phi_bar[0] += g * hp;
        m->state.phi_bar[1] += g * (hp - m->state.phi_bar[1]);
    }
    m->tau_s_hat += -vdc_expm1(-m->omega_f * dt) * (m->D_tau_a + d_hat - m->tau_s_hat);
}

/* The sensors as Communication A samples them at the start of the current period: committed when
 * a step leaves the period start, until then (at the period start itself) the inputs as they are. */
static Sample current_sample(const ModelData *m) {
    const ModelState *s = &m->state;
    Sample now;
    now.period = (long)floor(m->time / m->T + 1e-9);
    if (s->samples[s->latest].period == now.period) return s->samples[s->latest];
    now.t = now.period * m->T;
    now.q = link_angle_estimate(m);
    now.qdot = joint_rate(m);
    now.give = drive_damping(m);
    return now;
}

static void commit_sample(ModelData *m) {
    ModelState *s = &m->state;
    Sample now = current_sample(m);
    if (s->samples[s->latest].period == now.period) return;
    s->latest = s->samples[s->latest].period < 0 ? s->latest : 1 - s->latest;
    s->samples[s->latest] = now;
}

/* The sample that A sent for the B now arriving: a late B finds the previous period's. */
static Sample sample_for_B(const ModelData *m) {
    const ModelState *s = &m->state;
    Sample now = current_sample(m);
    int i;
    if (SAME_TIME(now.t, m->B_t0, m->T)) return now;
    for (i = 0; i < 2; i++)
        if (s->samples[i].period >= 0 && SAME_TIME(s->samples[i].t, m->B_t0, m->T)) return s->samples[i];
    return now;
}

/* Step 4: (8)–(13), (16), (17) with the sample that A sent for this B. */
static void link_step(ModelData *m) {
    const Sample sm = sample_for_B(m);
    vdc_real A_V[6], A_Vr[6], dA_Vr[6], w[6], A_g[3], R[9], Y_A[78], Y_C[78];
    vdc_real qddot_r;
    int i, j;
    vdc_joint_velocity(sm.q, m->B_C_V, A_V); /* (8) */
    A_V[5] += sm.qdot;
    vdc_joint_velocity(sm.q, m->B_C_Vr, A_Vr); /* (9) */
    A_Vr[5] += m->B_qdot_r;
    qddot_r = m->B_qd_ddot + m->lambda_ * (m->B_qd_dot - sm.qdot);
    vdc_joint_velocity(sm.q, m->B_dC_Vr, dA_Vr); /* spec §5.1 */
    vdc_joint_velocity_rate(sm.q, sm.qdot, m->B_C_Vr, w);
    for (i = 0; i < 6; i++) dA_Vr[i] += w[i];
    dA_Vr[5] += qddot_r;
    vdc_rz(sm.q, R);
    vdc_mat3T_vec(R, m->B_C_g, A_g);
    regressor(dA_Vr, A_Vr, A_V + 3, A_g, Y_A);                  /* (12) */
    regressor(m->B_dC_Vr, m->B_C_Vr, m->B_C_V + 3, m->B_C_g, Y_C); /* (13) */
    for (i = 0; i < 6; i++) {
        m->dV_A[i] = A_Vr[i] - A_V[i];
        m->dV_C[i] = m->B_C_Vr[i] - m->B_C_V[i];
    }
    for (i = 0; i < 6; i++) { /* (10), (11) */
        vdc_real fa = 0, fc = 0;
        for (j = 0; j < 13; j++) {
            fa += Y_A[6 * j + i] * m->theta_hat_A[j];
            fc += Y_C[6 * j + i] * m->theta_hat_C[j];
        }
        for (j = 0; j < 6; j++) {
            fa += m->K_A[6 * i + j] * m->dV_A[j];
            fc += m->K_C[6 * i + j] * m->dV_C[j];
        }
        m->A_Fs_r[i] = fa;
        m->C_Fs_r[i] = fc;
    }
    for (j = 0; j < 13; j++) { /* (16), (17) */
        vdc_real sa = 0, sc = 0;
        for (i = 0; i < 6; i++) {
            sa += Y_A[6 * j + i] * m->dV_A[i];
            sc += Y_C[6 * j + i] * m->dV_C[i];
        }
        m->s_A[j] = sa;
        m->s_C[j] = sc;
    }
}

/* q_kd, q̇_kd, q̈_kd at time t: extrapolated from B (spec §5.2), or holding the first sample. */
static void desired(const ModelData *m, double t, vdc_real *qd, vdc_real *qd_dot, vdc_real *qd_ddot) {
    const ModelState *s = &m->state;
    if (s->has_B) {
        vdc_real tau = (vdc_real)(t - m->B_t0);
        *qd = m->B_qd + m->B_qd_dot * tau + 0.5f * m->B_qd_ddot * tau * tau;
        *qd_dot = m->B_qd_dot + m->B_qd_ddot * tau;
        *qd_ddot = m->B_qd_ddot;
    } else {
        *qd = current_sample(m).q;
        *qd_dot = 0;
        *qd_ddot = 0;
    }
}

static void required(const ModelData *m, double t, vdc_real *qdot_r, vdc_real *qddot_r) {
    vdc_real qd, qd_dot, qd_ddot;
    desired(m, t, &qd, &qd_dot, &qd_ddot);
    *qdot_r = qd_dot + m->lambda_ * (qd - link_angle_estimate(m)) - drive_damping(m); /* (1), local, on q̂ */
    *qddot_r = qd_ddot + m->lambda_ * (qd_dot - joint_rate(m));
}

/* ½ ΔVᵀ M(θ) ΔV + ½ Σ (θ − θ̂)²/ρ (37), (38); M is linear in θ */
static vdc_real nu_link(const vdc_real th[13], const vdc_real th_hat[13], const vdc_real rho[13], const vdc_real dV[6]) {
    vdc_real M[36] = {0}, e = 0;
    int i, j;
    for (i = 0; i < 3; i++) M[6 * i + i] = th[0];
    M[4] = th[3], M[5] = -th[2]; /* −(h×), h = θ2..4 */
    M[9] = -th[3], M[11] = th[1];
    M[15] = th[2], M[16] = -th[1];
    M[19] = -th[3], M[20] = th[2]; /* (h×) */
    M[24] = th[3], M[26] = -th[1];
    M[30] = -th[2], M[31] = th[1];
    M[21] = th[10] + th[5] + th[6], M[22] = -th[7], M[23] = -th[8]; /* I_o */
    M[27] = -th[7], M[28] = th[11] + th[4] + th[6], M[29] = -th[9];
    M[33] = -th[8], M[34] = -th[9], M[35] = th[12] + th[4] + th[5];
    for (i = 0; i < 6; i++)
        for (j = 0; j < 6; j++) e += 0.5f * dV[i] * M[6 * i + j] * dV[j];
    for (i = 0; i < 13; i++) e += 0.5f * (th[i] - th_hat[i]) * (th[i] - th_hat[i]) / rho[i];
    return e;
}

void model_evaluate(ModelData *m) {
    ModelState *s = &m->state;
    const Sample now = current_sample(m);
    vdc_real f_r;
    m->A_q = now.q;
    m->A_qdot = now.qdot;
    m->A_give = now.give;
    if (m->B_seq > s->last_seq) { /* a new Communication B */
        s->has_B = 1;
        s->last_seq = m->B_seq;
        link_step(m);
    }
    required(m, m->time, &m->qdot_r, &m->qddot_r);
    f_r = m->F_c * vdc_tanh(m->qdot_r / m->eps) + m->b * m->qdot_r; /* spec §5.3 */
    m->dqdot = m->qdot_r - joint_rate(m);
    m->tau_star = m->I_m_hat * m->qddot_r + f_r + m->k * m->dqdot + m->d_hat; /* (29) */
    m->tau = m->tau_star + m->D_tau_a;                                           /* (28) */
    m->q_hat = link_angle_estimate(m);
    m->phi_hat = deflection_estimate(m);
    m->delta_hat = correction(m);
    m->drive_damping = drive_damping(m);
    m->nu_A = nu_link(m->true_theta_A, m->theta_hat_A, m->rho_A, m->dV_A);
    m->nu_C = nu_link(m->true_theta_C, m->theta_hat_C, m->rho_C, m->dV_C);
    m->nu_joint = 0.5f * m->true_I_m * m->dqdot * m->dqdot + /* (39) */
                  0.5f * (m->true_I_m - m->I_m_hat) * (m->true_I_m - m->I_m_hat) / m->rho_m +
                  0.5f * (m->true_d - m->d_hat) * (m->true_d - m->d_hat) / m->rho_d;
    m->nu_m = m->nu_A + m->nu_C + m->nu_joint; /* (36) */
}

int model_step(ModelData *m, double h, char *msg, size_t len) {
    double substeps = ceil(h / m->h_adapt - 1e-9);
    long n, i;
    vdc_real dt; /* a sub-step, in the controller's arithmetic */
    int j;
    if (!(substeps < (double)LONG_MAX)) { /* NaN too: a count a long cannot hold is refused, not wrapped */
        snprintf(msg, len, "a step of %g s at adaptation_step = %g s needs %g sub-steps: more than a long holds",
                 h, m->h_adapt, substeps);
        return 1;
    }
    n = (long)substeps;
    commit_sample(m);
    m->state.delta = correction(m);
    m->state.phi_bar[0] = wind_up_low_pass(m, 0);
    m->state.phi_bar[1] = wind_up_low_pass(m, 1);
    m->state.started = 1;
    if (n < 1) n = 1;
    dt = (vdc_real)(h / n);
    for (i = 0; i < n; i++) { /* every update from the values at the sub-step's start */
        vdc_real qdot_r, qddot_r, s_joint, d_hat = m->d_hat;
        required(m, m->time + i * dt, &qdot_r, &qddot_r);
        s_joint = qdot_r - joint_rate(m);
        m->I_m_hat = p_update(m->I_m_hat, s_joint * qddot_r, m->rho_m, m->I_m_lo, m->I_m_hi, dt); /* (32), (34) */
        m->d_hat = p_update(m->d_hat, s_joint, m->rho_d, m->d_lo, m->d_hi, dt);                   /* (33), (35) */
        if (m->state.has_B) {
            for (j = 0; j < 13; j++) { /* (18), (19) */
                m->theta_hat_A[j] = p_update(m->theta_hat_A[j], m->s_A[j], m->rho_A[j], m->theta_A_lo[j], m->theta_A_hi[j], dt);
                m->theta_hat_C[j] = p_update(m->theta_hat_C[j], m->s_C[j], m->rho_C[j], m->theta_C_lo[j], m->theta_C_hi[j], dt);
            }
        }
        filter_drive(m, d_hat, dt);
    }
    return 0;
}
