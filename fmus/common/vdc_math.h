/* The functions of vdc_real (fmu_types.h): <math.h>'s double ones, or their float twins in a
 * single-precision build. C99's <tgmath.h> would pick them, but newlib's, an MCU's C library, lacks
 * the complex long double functions it names. */
#ifndef VDC_MATH_H
#define VDC_MATH_H

#include <math.h>

#include "fmu_types.h"

#ifdef VDC_SINGLE
#define vdc_fabs fabsf
#define vdc_sqrt sqrtf
#define vdc_tanh tanhf
#define vdc_expm1 expm1f
#define vdc_sin sinf
#define vdc_cos cosf
#else
#define vdc_fabs fabs
#define vdc_sqrt sqrt
#define vdc_tanh tanh
#define vdc_expm1 expm1
#define vdc_sin sin
#define vdc_cos cos
#endif

#endif
