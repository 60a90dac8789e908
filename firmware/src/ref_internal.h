/*
 * Private to the core (firmware/src): what the files of the references share
 * (reference.h is the manual).
 *
 *   ref_spiral.c   the paper's spiral, exact and sampled
 *   ref_profile.c  the jerk-limited S-curve speed profile
 *   ref_path.c     planning a path through waypoints: legs, corner arcs,
 *                  node speeds, turns on the spot, the timeline
 *   ref_eval.c     evaluating the planned path at a time, and its leash
 */
#ifndef AUVMPC_REF_INTERNAL_H
#define AUVMPC_REF_INTERNAL_H

#include "auvmpc/reference.h"

#include <math.h>

#include "auvmpc/model.h"

#ifdef AUVMPC_SINGLE_PRECISION
#define REF_SIN(x) sinf(x)
#define REF_COS(x) cosf(x)
#define REF_ATAN2(y, x) atan2f(y, x)
#define REF_SQRT(x) sqrtf(x)
#define REF_FABS(x) fabsf(x)
#define REF_FMOD(x, y) fmodf(x, y)
#define REF_RINT(x) rintf(x)
#else
#define REF_SIN(x) sin(x)
#define REF_COS(x) cos(x)
#define REF_ATAN2(y, x) atan2(y, x)
#define REF_SQRT(x) sqrt(x)
#define REF_FABS(x) fabs(x)
#define REF_FMOD(x, y) fmod(x, y)
#define REF_RINT(x) rint(x)
#endif

#define REF_PI AUVMPC_R(3.14159265358979323846)
#define REF_ZERO AUVMPC_R(0.0)
#define REF_ONE AUVMPC_R(1.0)
/* Fixed bisection count of the planner (2^-40 of the speed range: exact in float and double). */
#define REF_BISECT 40
/* Corner speeds and turn durations keep this fraction of each rate limit in reserve. */
#define REF_MARGIN AUVMPC_R(0.98)
/* A corner arc needs this much horizontal tangent everywhere (else: stop and turn). */
#define REF_HMIN AUVMPC_R(0.3)

/* v clamped into [-lim, lim]. */
static inline auvmpc_real_t ref_clamp(auvmpc_real_t v, auvmpc_real_t lim)
{
    return v > lim ? lim : (v < -lim ? -lim : v);
}

static inline auvmpc_real_t ref_min(auvmpc_real_t a, auvmpc_real_t b)
{
    return a < b ? a : b;
}

static inline auvmpc_real_t ref_max(auvmpc_real_t a, auvmpc_real_t b)
{
    return a > b ? a : b;
}

/* ------------------------------------------------------- ref_profile.c */

/* An S-curve speed change of size dv >= 0 under (A, J): its duration, and
 * the jerk phase *tj and peak acceleration *ap. */
auvmpc_real_t auvmpc_ref_trans(const auvmpc_ref_limits_t *l, auvmpc_real_t dv, auvmpc_real_t *tj, auvmpc_real_t *ap);

/* Distance of the S-curve from v0 to v1. */
auvmpc_real_t auvmpc_ref_dist(const auvmpc_ref_limits_t *l, auvmpc_real_t v0, auvmpc_real_t v1);

/* Highest speed in [v0, vmax] reachable from v0 within distance len. */
auvmpc_real_t auvmpc_ref_reach(const auvmpc_ref_limits_t *l, auvmpc_real_t v0, auvmpc_real_t len, auvmpc_real_t vmax);

/* Position *s, speed *v and acceleration *a at time x into an S-curve from v0
 * by a signed dv (x beyond its end: its end); returns its duration. */
auvmpc_real_t auvmpc_ref_scurve(const auvmpc_ref_limits_t *l, auvmpc_real_t v0, auvmpc_real_t dv, auvmpc_real_t x,
                                auvmpc_real_t *s, auvmpc_real_t *v, auvmpc_real_t *a);


#endif /* AUVMPC_REF_INTERNAL_H */
