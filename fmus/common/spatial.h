/* 6-D vectors of VDC (spec §1): linear part first. A constant frame pair {X}->{Y} is kept as
 * (R, p) = (XRY row-major, XrXY); XUY = [R 0; (p×)R R]. */
#ifndef VDC_SPATIAL_H
#define VDC_SPATIAL_H

#include "fmu_types.h"

/* y = XUY x: a force/moment from {Y} to {X} */
void vdc_force_to_parent(const vdc_real R[9], const vdc_real p[3], const vdc_real x[6], vdc_real y[6]);
/* y = XUY^T x: a velocity from {X} to {Y} */
void vdc_velocity_to_child(const vdc_real R[9], const vdc_real p[3], const vdc_real x[6], vdc_real y[6]);
/* y = C_kU_A_k x and y = C_kU_A_k^T x for a joint rotation q about the common z axis */
void vdc_joint_force(vdc_real q, const vdc_real x[6], vdc_real y[6]);
void vdc_joint_velocity(vdc_real q, const vdc_real x[6], vdc_real y[6]);
/* y = d/dt(C_kU_A_k^T) x = −q̇ diag(ẑ×, ẑ×) C_kU_A_k^T x (spec §5.1) */
void vdc_joint_velocity_rate(vdc_real q, vdc_real qdot, const vdc_real x[6], vdc_real y[6]);

void vdc_mat3_mul(const vdc_real A[9], const vdc_real B[9], vdc_real C[9]);   /* C = A B */
void vdc_mat3T_vec(const vdc_real A[9], const vdc_real x[3], vdc_real y[3]);  /* y = A^T x */
void vdc_rz(vdc_real q, vdc_real R[9]);
void vdc_cross(const vdc_real a[3], const vdc_real b[3], vdc_real c[3]);

#endif
