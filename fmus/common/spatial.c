#include "spatial.h"

#include <math.h>

void vdc_cross(const double a[3], const double b[3], double c[3]) {
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

static void mat3_vec(const double A[9], const double x[3], double y[3]) {
    int i;
    for (i = 0; i < 3; i++) y[i] = A[3 * i] * x[0] + A[3 * i + 1] * x[1] + A[3 * i + 2] * x[2];
}

void vdc_mat3T_vec(const double A[9], const double x[3], double y[3]) {
    int i;
    for (i = 0; i < 3; i++) y[i] = A[i] * x[0] + A[3 + i] * x[1] + A[6 + i] * x[2];
}

void vdc_mat3_mul(const double A[9], const double B[9], double C[9]) {
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

void vdc_rz(double q, double R[9]) {
    double c = cos(q), s = sin(q);
    R[0] = c, R[1] = -s, R[2] = 0;
    R[3] = s, R[4] = c, R[5] = 0;
    R[6] = 0, R[7] = 0, R[8] = 1;
}

void vdc_force_to_parent(const double R[9], const double p[3], const double x[6], double y[6]) {
    double f[3], m[3], pxf[3];
    int i;
    mat3_vec(R, x, f);
    mat3_vec(R, x + 3, m);
    vdc_cross(p, f, pxf);
    for (i = 0; i < 3; i++) {
        y[i] = f[i];
        y[3 + i] = pxf[i] + m[i];
    }
}

void vdc_velocity_to_child(const double R[9], const double p[3], const double x[6], double y[6]) {
    double v[3], pxw[3];
    int i;
    vdc_cross(p, x + 3, pxw);
    for (i = 0; i < 3; i++) v[i] = x[i] - pxw[i]; /* velocity of {Y}'s origin: v + ω × p */
    vdc_mat3T_vec(R, v, y);
    vdc_mat3T_vec(R, x + 3, y + 3);
}

void vdc_joint_force(double q, const double x[6], double y[6]) {
    double c = cos(q), s = sin(q);
    int b;
    for (b = 0; b < 6; b += 3) {
        double x0 = x[b], x1 = x[b + 1];
        y[b] = c * x0 - s * x1;
        y[b + 1] = s * x0 + c * x1;
        y[b + 2] = x[b + 2];
    }
}

void vdc_joint_velocity(double q, const double x[6], double y[6]) { vdc_joint_force(-q, x, y); }

void vdc_joint_velocity_rate(double q, double qdot, const double x[6], double y[6]) {
    double w[6];
    int b;
    vdc_joint_velocity(q, x, w);
    for (b = 0; b < 6; b += 3) { /* −q̇ ẑ × w */
        y[b] = qdot * w[b + 1];
        y[b + 1] = -qdot * w[b];
        y[b + 2] = 0.0;
    }
}
