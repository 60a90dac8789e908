/*
 * Internal to firmware/app: <math.h> in the precision of auvmpc_real_t, so a
 * float build calls the f-suffixed functions (no double promotion on the
 * Cortex-M4F) and a double build the plain ones.
 */
#ifndef AUVMPC_APP_APPMATH_H
#define AUVMPC_APP_APPMATH_H

#include <math.h>

#include "auvmpc/config.h"

#ifdef AUVMPC_SINGLE_PRECISION
#define APP_SIN(x) sinf(x)
#define APP_COS(x) cosf(x)
#define APP_ASIN(x) asinf(x)
#define APP_ATAN2(y, x) atan2f(y, x)
#define APP_SQRT(x) sqrtf(x)
#define APP_FABS(x) fabsf(x)
#else
#define APP_SIN(x) sin(x)
#define APP_COS(x) cos(x)
#define APP_ASIN(x) asin(x)
#define APP_ATAN2(y, x) atan2(y, x)
#define APP_SQRT(x) sqrt(x)
#define APP_FABS(x) fabs(x)
#endif

#define APP_ISFINITE(x) (isfinite(x) != 0)
#define APP_PI AUVMPC_R(3.14159265358979323846)

#endif /* AUVMPC_APP_APPMATH_H */
