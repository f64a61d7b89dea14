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
#define vdc_sin(x) vdc_sincosf((x), 0)
#define vdc_cos(x) vdc_sincosf((x), 1)

/* sin x (quadrant 0) or cos x (1) in float with the same bits wherever float is IEEE 754 and no
 * multiply-add is fused: the C libraries' sinf and cosf differ in a last bit now and then, which a
 * small difference of rates (the transmission error's map in the joint rate) turns into 1e-5 of a
 * replay. x − k π/2 by three parts of π/2 (Cody–Waite: k P1 and k P2 exact for |k| < 2^12, so for
 * |x| < 6400), then the Taylor series on [−π/4, π/4], whose first term left out is below float's
 * half ulp there. */
static inline float vdc_sincosf(float x, int quadrant)
{
    const float P1 = 0x1.92p+0f, P2 = 0x1.fb6p-12f, P3 = -0x1.777a5cp-25f, TWO_OVER_PI = 0x1.45f306p-1f;
    int k;
    float r, r2, s, c;
    if (!(fabsf(x) < 6400.0f)) return quadrant ? cosf(x) : sinf(x); /* beyond the reduction, NaN, ∞ */
    k = (int)(x * TWO_OVER_PI + (x >= 0 ? 0.5f : -0.5f));
    r = ((x - (float)k * P1) - (float)k * P2) - (float)k * P3;
    r2 = r * r;
    s = r + r * r2 * (-1.0f / 6 + r2 * (1.0f / 120 + r2 * (-1.0f / 5040 + r2 * (1.0f / 362880))));
    c = 1.0f + r2 * (-0.5f + r2 * (1.0f / 24 + r2 * (-1.0f / 720 + r2 * (1.0f / 40320 + r2 * (-1.0f / 3628800)))));
    switch ((k + quadrant) & 3) {
    case 0: return s;
    case 1: return c;
    case 2: return -s;
    default: return -c;
    }
}
#else
#define vdc_fabs fabs
#define vdc_sqrt sqrt
#define vdc_tanh tanh
#define vdc_expm1 expm1
#define vdc_sin sin
#define vdc_cos cos
#endif

#endif
