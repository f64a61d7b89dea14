/* The master node (paper §2.3): step 2 after Communication A, step 6 after Communication C.
 * Stateless: every output is a function of the inputs and the geometry. */
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "spatial.h"

static int check_rotation(const double R[9], const char *name, int k, char *msg, size_t len) {
    double RtR[9], Rt[9];
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) Rt[3 * i + j] = R[3 * j + i];
    vdc_mat3_mul(Rt, R, RtR);
    for (i = 0; i < 9; i++) {
        double expected = (i % 4 == 0) ? 1.0 : 0.0;
        if (RtR[i] - expected > 1e-9 || expected - RtR[i] > 1e-9) {
            if (k) snprintf(msg, len, "module[%d].%s.R is not a rotation matrix (RᵀR ≠ I)", k, name);
            else snprintf(msg, len, "%s is not a rotation matrix (RᵀR ≠ I)", name);
            return 1;
        }
    }
    return 0;
}

int model_check(const ModelData *m, char *msg, size_t len) {
    int k;
    if (!(m->lambda_ > 0)) {
        snprintf(msg, len, "lambda = %g must be > 0", m->lambda_);
        return 1;
    }
    if (check_rotation(m->base_R, "base", 0, msg, len)) return 1;
    for (k = 0; k < N_MODULES; k++) {
        if (check_rotation(m->BC_R[k], "B_U_C", k + 1, msg, len) || check_rotation(m->AT_R[k], "A_U_T", k + 1, msg, len) ||
            check_rotation(m->TB_R[k], "T_U_Bnext", k + 1, msg, len))
            return 1;
    }
    return 0;
}

void model_initialize(ModelData *m) { (void)m; }

void model_evaluate(ModelData *m) {
    double B_V[6] = {0}, B_Vr[6] = {0}, dB_Vr[6] = {0}; /* B_1V = 0: fixed base */
    double R_IB[9], R_IC[9], R_tmp[9], R_q[9], T_F[6] = {0};
    int k, i;
    memcpy(R_IB, m->base_R, sizeof(R_IB));
    for (k = 0; k < N_MODULES; k++) {
        double C_V[6], C_Vr[6], dC_Vr[6], A_V[6], A_Vr[6], dA_Vr[6], w[6], T_V[6], T_Vr[6], dT_Vr[6];
        double qdot_r = m->qd_dot[k] + m->lambda_ * (m->qd[k] - m->q[k]) - m->give[k]; /* (1), less the drive damping's give */
        double qddot_r = m->qd_ddot[k] + m->lambda_ * (m->qd_dot[k] - m->qdot[k]); /* spec §5.1 */
        vdc_velocity_to_child(m->BC_R[k], m->BC_p[k], B_V, C_V);   /* (2) */
        vdc_velocity_to_child(m->BC_R[k], m->BC_p[k], B_Vr, C_Vr); /* (5) */
        vdc_velocity_to_child(m->BC_R[k], m->BC_p[k], dB_Vr, dC_Vr);
        vdc_mat3_mul(R_IB, m->BC_R[k], R_IC);
        vdc_mat3T_vec(R_IC, m->g, m->B_C_g[k]); /* C_kR_I g */
        vdc_joint_velocity(m->q[k], C_V, A_V); /* (8) */
        A_V[5] += m->qdot[k];
        vdc_joint_velocity(m->q[k], C_Vr, A_Vr); /* (9) */
        A_Vr[5] += qdot_r;
        vdc_joint_velocity(m->q[k], dC_Vr, dA_Vr); /* spec §5.1: measured q̇ turns the frames */
        vdc_joint_velocity_rate(m->q[k], m->qdot[k], C_Vr, w);
        for (i = 0; i < 6; i++) dA_Vr[i] += w[i];
        dA_Vr[5] += qddot_r;
        vdc_velocity_to_child(m->AT_R[k], m->AT_p[k], A_V, T_V);   /* (3) */
        vdc_velocity_to_child(m->AT_R[k], m->AT_p[k], A_Vr, T_Vr); /* (6) */
        vdc_velocity_to_child(m->AT_R[k], m->AT_p[k], dA_Vr, dT_Vr);
        vdc_velocity_to_child(m->TB_R[k], m->TB_p[k], T_V, B_V);   /* (4) */
        vdc_velocity_to_child(m->TB_R[k], m->TB_p[k], T_Vr, B_Vr); /* (7) */
        vdc_velocity_to_child(m->TB_R[k], m->TB_p[k], dT_Vr, dB_Vr);
        vdc_rz(m->q[k], R_q);
        vdc_mat3_mul(R_IC, R_q, R_tmp);
        vdc_mat3_mul(R_tmp, m->AT_R[k], R_IB);
        vdc_mat3_mul(R_IB, m->TB_R[k], R_tmp);
        memcpy(R_IB, R_tmp, sizeof(R_IB));
        /* Communication B */
        m->B_seq[k] = m->seq;
        m->B_t0[k] = m->t0;
        m->B_qdot_r[k] = qdot_r;
        memcpy(m->B_C_V[k], C_V, sizeof(C_V));
        memcpy(m->B_C_Vr[k], C_Vr, sizeof(C_Vr));
        memcpy(m->B_dC_Vr[k], dC_Vr, sizeof(dC_Vr));
        m->B_qd[k] = m->qd[k];
        m->B_qd_dot[k] = m->qd_dot[k];
        m->B_qd_ddot[k] = m->qd_ddot[k];
    }
    for (k = N_MODULES - 1; k >= 0; k--) { /* step 6, from the tip: T_nF_r = 0 */
        double A_F[6], C_F[6], B_F[6], x[6];
        vdc_force_to_parent(m->AT_R[k], m->AT_p[k], T_F, x);
        for (i = 0; i < 6; i++) A_F[i] = m->A_Fs_r[k][i] + x[i]; /* (20) */
        vdc_joint_force(m->q[k], A_F, x);
        for (i = 0; i < 6; i++) C_F[i] = m->C_Fs_r[k][i] + x[i];
        vdc_force_to_parent(m->BC_R[k], m->BC_p[k], C_F, B_F); /* (21) */
        m->D_tau_a[k] = A_F[5];                                 /* (26) */
        if (k > 0) vdc_force_to_parent(m->TB_R[k - 1], m->TB_p[k - 1], B_F, T_F); /* (22) */
    }
}

int model_step(ModelData *m, double h, char *msg, size_t len) {
    (void)m;
    (void)h;
    (void)msg;
    (void)len;
    return 0;
}
