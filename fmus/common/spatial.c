#include "spatial.h"

#include "vdc_math.h"

void vdc_cross(const vdc_real a[3], const vdc_real b[3], vdc_real c[3]) {
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

static void mat3_vec(const vdc_real A[9], const vdc_real x[3], vdc_real y[3]) {
    int i;
    for (i = 0; i < 3; i++) y[i] = A[3 * i] * x[0] + A[3 * i + 1] * x[1] + A[3 * i + 2] * x[2];
}

void vdc_mat3T_vec(const vdc_real A[9], const vdc_real x[3], vdc_real y[3]) {
    int i;
    for (i = 0; i < 3; i++) y[i] = A[i] * x[0] + A[3 + i] * x[1] + A[6 + i] * x[2];
}

void vdc_mat3_mul(const vdc_real A[9], const vdc_real B[9], vdc_real C[9]) {
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

void vdc_rz(vdc_real q, vdc_real R[9]) {
    vdc_real c = vdc_cos(q), s = vdc_sin(q);
    R[0] = c, R[1] = -s, R[2] = 0;
    R[3] = s, R[4] = c, R[5] = 0;
    R[6] = 0, R[7] = 0, R[8] = 1;
}

void vdc_force_to_parent(const vdc_real R[9], const vdc_real p[3], const vdc_real x[6], vdc_real y[6]) {
    vdc_real f[3], m[3], pxf[3];
    int i;
    mat3_vec(R, x, f);
    mat3_vec(R, x + 3, m);
    vdc_cross(p, f, pxf);
    for (i = 0; i < 3; i++) {
        y[i] = f[i];
        y[3 + i] = pxf[i] + m[i];
    }
}

void vdc_velocity_to_child(const vdc_real R[9], const vdc_real p[3], const vdc_real x[6], vdc_real y[6]) {
    vdc_real v[3], pxw[3];
    int i;
    vdc_cross(p, x + 3, pxw);
    for (i = 0; i < 3; i++) v[i] = x[i] - pxw[i]; /* velocity of {Y}'s origin: v + ω × p */
    vdc_mat3T_vec(R, v, y);
    vdc_mat3T_vec(R, x + 3, y + 3);
}

void vdc_joint_force(vdc_real q, const vdc_real x[6], vdc_real y[6]) {
    vdc_real c = vdc_cos(q), s = vdc_sin(q);
    int b;
    for (b = 0; b < 6; b += 3) {
        vdc_real x0 = x[b], x1 = x[b + 1];
        y[b] = c * x0 - s * x1;
        y[b + 1] = s * x0 + c * x1;
        y[b + 2] = x[b + 2];
    }
}

void vdc_joint_velocity(vdc_real q, const vdc_real x[6], vdc_real y[6]) { vdc_joint_force(-q, x, y); }

void vdc_joint_velocity_rate(vdc_real q, vdc_real qdot, const vdc_real x[6], vdc_real y[6]) {
    vdc_real w[6];
    int b;
    vdc_joint_velocity(q, x, w);
    for (b = 0; b < 6; b += 3) { /* −q̇ ẑ × w */
        y[b] = qdot * w[b + 1];
        y[b + 1] = -qdot * w[b];
        y[b + 2] = 0;
    }
}
