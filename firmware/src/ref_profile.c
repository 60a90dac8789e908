/* The jerk-limited S-curve speed profile of the planned paths
 * (ref_internal.h; docs/scenarios.md). */
#include "ref_internal.h"

/* An S-curve speed change of size dv >= 0 under (A, J): its duration, and the
 * jerk phase tj and peak acceleration ap. */
auvmpc_real_t auvmpc_ref_trans(const auvmpc_ref_limits_t *l, auvmpc_real_t dv, auvmpc_real_t *tj, auvmpc_real_t *ap)
{
    const auvmpc_real_t a = l->accel;
    const auvmpc_real_t j = l->jerk;
    if (!(dv > REF_ZERO)) {
        *tj = REF_ZERO;
        *ap = REF_ZERO;
        return REF_ZERO;
    }
    if (dv >= a * a / j) {
        *tj = a / j;
        *ap = a;
        return dv / a + a / j;
    }
    *ap = REF_SQRT(dv * j);
    *tj = *ap / j;
    return AUVMPC_R(2.0) * *tj;
}

/* Distance of the S-curve from v0 to v1: the mean speed times the duration (the profile is symmetric). */
auvmpc_real_t auvmpc_ref_dist(const auvmpc_ref_limits_t *l, auvmpc_real_t v0, auvmpc_real_t v1)
{
    auvmpc_real_t tj, ap;
    const auvmpc_real_t T = auvmpc_ref_trans(l, REF_FABS(v1 - v0), &tj, &ap);
    return AUVMPC_R(0.5) * (v0 + v1) * T;
}

/* Highest speed in [v0, vmax] reachable from v0 within distance len. */
auvmpc_real_t auvmpc_ref_reach(const auvmpc_ref_limits_t *l, auvmpc_real_t v0, auvmpc_real_t len, auvmpc_real_t vmax)
{
    auvmpc_real_t lo = v0;
    auvmpc_real_t hi = vmax;
    int i;
    if (vmax <= v0 || auvmpc_ref_dist(l, v0, vmax) <= len) {
        return vmax > v0 ? vmax : v0;
    }
    for (i = 0; i < REF_BISECT; ++i) {
        const auvmpc_real_t mid = AUVMPC_R(0.5) * (lo + hi);
        if (auvmpc_ref_dist(l, v0, mid) <= len) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}

/* Position s, speed and acceleration at time x into an S-curve from v0 by a signed dv
 * (x beyond its end: its end); returns its duration. */
auvmpc_real_t auvmpc_ref_scurve(const auvmpc_ref_limits_t *l, auvmpc_real_t v0, auvmpc_real_t dv, auvmpc_real_t x,
                       auvmpc_real_t *s, auvmpc_real_t *v, auvmpc_real_t *a)
{
    const auvmpc_real_t sg = dv < REF_ZERO ? -REF_ONE : REF_ONE;
    const auvmpc_real_t j = l->jerk;
    auvmpc_real_t tj, ap, ta, T;
    T = auvmpc_ref_trans(l, REF_FABS(dv), &tj, &ap);
    ta = T - AUVMPC_R(2.0) * tj;
    if (ta < REF_ZERO) {
        ta = REF_ZERO;
    }
    if (x <= REF_ZERO || !(T > REF_ZERO)) {
        *s = REF_ZERO;
        *v = v0;
        *a = REF_ZERO;
        return T;
    }
    if (x > T) {
        x = T;
    }
    if (x <= tj) {
        *a = sg * j * x;
        *v = v0 + sg * AUVMPC_R(0.5) * j * x * x;
        *s = v0 * x + sg * j * x * x * x / AUVMPC_R(6.0);
        return T;
    }
    {
        const auvmpc_real_t v1 = v0 + sg * AUVMPC_R(0.5) * j * tj * tj;
        const auvmpc_real_t s1 = v0 * tj + sg * j * tj * tj * tj / AUVMPC_R(6.0);
        const auvmpc_real_t x2 = x - tj < ta ? x - tj : ta;
        const auvmpc_real_t v2 = v1 + sg * ap * x2;
        const auvmpc_real_t s2 = s1 + v1 * x2 + sg * AUVMPC_R(0.5) * ap * x2 * x2;
        auvmpc_real_t x3;
        if (x <= tj + ta) {
            *a = sg * ap;
            *v = v2;
            *s = s2;
            return T;
        }
        x3 = x - tj - ta;
        *a = sg * (ap - j * x3);
        *v = v2 + sg * (ap * x3 - AUVMPC_R(0.5) * j * x3 * x3);
        *s = s2 + v2 * x3 + sg * (AUVMPC_R(0.5) * ap * x3 * x3 - j * x3 * x3 * x3 / AUVMPC_R(6.0));
    }
    return T;
}
