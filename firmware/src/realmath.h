/*
 * Internal: <math.h> functions in the precision of auvmpc_real_t, so that a
 * float build calls sinf/cosf (no double promotion, no double-precision
 * library code on the Cortex-M4F) and a double build calls sin/cos.
 * (Named apart from linalg.h's AUVMPC_FABS so both can be included.)
 */
#ifndef AUVMPC_REALMATH_H
#define AUVMPC_REALMATH_H

#include <math.h>

#include "auvmpc/config.h"

#ifdef AUVMPC_SINGLE_PRECISION
#define AUVMPC_SIN(x) sinf(x)
#define AUVMPC_COS(x) cosf(x)
#define AUVMPC_FLOOR(x) floorf(x)
#define AUVMPC_FABSR(x) fabsf(x)
#else
#define AUVMPC_SIN(x) sin(x)
#define AUVMPC_COS(x) cos(x)
#define AUVMPC_FLOOR(x) floor(x)
#define AUVMPC_FABSR(x) fabs(x)
#endif

/** True when x is neither NaN nor +-Inf. */
#define AUVMPC_ISFINITE(x) (isfinite(x) != 0)

#endif /* AUVMPC_REALMATH_H */
