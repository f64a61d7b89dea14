/* 6-D vectors of VDC (spec §1): linear part first. A constant frame pair {X}->{Y} is kept as
 * (R, p) = (XRY row-major, XrXY); XUY = [R 0; (p×)R R]. */
#ifndef VDC_SPATIAL_H
#define VDC_SPATIAL_H

/* y = XUY x: a force/moment from {Y} to {X} */
void vdc_force_to_parent(const double R[9], const double p[3], const double x[6], double y[6]);
/* y = XUY^T x: a velocity from {X} to {Y} */
void vdc_velocity_to_child(const double R[9], const double p[3], const double x[6], double y[6]);
/* y = C_kU_A_k x and y = C_kU_A_k^T x for a joint rotation q about the common z axis */
void vdc_joint_force(double q, const double x[6], double y[6]);
void vdc_joint_velocity(double q, const double x[6], double y[6]);
/* y = d/dt(C_kU_A_k^T) x = −q̇ diag(ẑ×, ẑ×) C_kU_A_k^T x (spec §5.1) */
void vdc_joint_velocity_rate(double q, double qdot, const double x[6], double y[6]);

void vdc_mat3_mul(const double A[9], const double B[9], double C[9]);   /* C = A B */
void vdc_mat3T_vec(const double A[9], const double x[3], double y[3]);  /* y = A^T x */
void vdc_rz(double q, double R[9]);
void vdc_cross(const double a[3], const double b[3], double c[3]);

#endif
