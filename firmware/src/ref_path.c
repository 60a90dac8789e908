/* Planning a jerk-limited path through waypoints (reference.h): legs and
 * their attitude, corner arcs (or stop and turn), node speeds feasible along
 * each straight part, peak speeds and the timeline. */
#include "ref_internal.h"

static int ref_finite(auvmpc_real_t x)
{
    return x == x && x - x == REF_ZERO;
}

/* Duration of a smooth (cosine) turn by dth, dps within the rate limits. */
static auvmpc_real_t ref_turn_time(const auvmpc_ref_limits_t *l, auvmpc_real_t dth, auvmpc_real_t dps)
{
    const auvmpc_real_t k = AUVMPC_R(0.5) * REF_PI / REF_MARGIN;
    const auvmpc_real_t t1 = REF_FABS(dps) * k / l->yaw_rate;
    const auvmpc_real_t t2 = REF_FABS(dth) * k / l->pitch_rate;
    return t1 > t2 ? t1 : t2;
}

/* Leg attitude from a unit direction: pitch clamped, heading held (prev) on a vertical leg. */
static void ref_leg_attitude(const auvmpc_real_t u[3], auvmpc_real_t prev_psi, auvmpc_real_t *th, auvmpc_real_t *ps)
{
    const auvmpc_real_t h = REF_SQRT(u[0] * u[0] + u[1] * u[1]);
    *th = ref_clamp(REF_ATAN2(-u[2], h), AUVMPC_REF_PITCH_MAX);
    *ps = h > AUVMPC_R(1e-3) ? prev_psi + auvmpc_wrap_pi(REF_ATAN2(u[1], u[0]) - prev_psi) : prev_psi;
}

/* Smallest horizontal part of the arc's tangent cos(a) u + sin(a) w, a in [0, A]. */
static auvmpc_real_t ref_arc_hmin(const auvmpc_real_t u[3], const auvmpc_real_t w[3], auvmpc_real_t A)
{
    /* |T_h|^2 = m + r cos(2a - al) */
    const auvmpc_real_t uu = u[0] * u[0] + u[1] * u[1];
    const auvmpc_real_t ww = w[0] * w[0] + w[1] * w[1];
    const auvmpc_real_t uw = u[0] * w[0] + u[1] * w[1];
    const auvmpc_real_t m = AUVMPC_R(0.5) * (uu + ww);
    const auvmpc_real_t c = AUVMPC_R(0.5) * (uu - ww);
    const auvmpc_real_t r = REF_SQRT(c * c + uw * uw);
    const auvmpc_real_t al = REF_ATAN2(uw, c);
    auvmpc_real_t lo = ref_min(uu, REF_COS(A) * REF_COS(A) * uu + AUVMPC_R(2.0) * REF_COS(A) * REF_SIN(A) * uw +
                                       REF_SIN(A) * REF_SIN(A) * ww);
    /* interior minimum where 2a - al = pi (mod 2 pi) */
    int k;
    for (k = -1; k <= 2; ++k) {
        const auvmpc_real_t a = AUVMPC_R(0.5) * (al + REF_PI + AUVMPC_R(2.0) * REF_PI * (auvmpc_real_t)k);
        if (a > REF_ZERO && a < A) {
            lo = ref_min(lo, m - r);
        }
    }
    return REF_SQRT(ref_max(lo, REF_ZERO));
}

static auvmpc_err_t ref_check_limits(const auvmpc_ref_limits_t *l)
{
    if (!ref_finite(l->speed) || !ref_finite(l->accel) || !ref_finite(l->jerk) || !ref_finite(l->yaw_rate) ||
        !ref_finite(l->pitch_rate) || !ref_finite(l->blend) || !ref_finite(l->leash)) {
        return AUVMPC_ERR_NONFINITE;
    }
    if (!(l->speed > REF_ZERO) || !(l->accel > REF_ZERO) || !(l->jerk > REF_ZERO) || !(l->yaw_rate > REF_ZERO) ||
        !(l->pitch_rate > REF_ZERO) || l->blend < REF_ZERO) {
        return AUVMPC_ERR_SETTING;
    }
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_ref_path_begin(auvmpc_ref_path_t *path, const auvmpc_ref_limits_t *lim,
                                   const auvmpc_real_t start[AUVMPC_NDOF])
{
    auvmpc_err_t err;
    int k;
    if (path == NULL || lim == NULL || start == NULL) {
        return AUVMPC_ERR_NULL;
    }
    path->n = 0; /* not planned */
    err = ref_check_limits(lim);
    if (err != AUVMPC_OK) {
        return err;
    }
    for (k = 0; k < AUVMPC_NDOF; ++k) {
        if (!ref_finite(start[k])) {
            return AUVMPC_ERR_NONFINITE;
        }
    }
    path->lim = *lim;
    for (k = 0; k < 3; ++k) {
        path->node[0].p[k] = start[k];
    }
    path->th0 = ref_clamp(start[3], AUVMPC_REF_PITCH_MAX);
    path->ps0 = start[4];
    path->staged = 1;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_ref_path_add(auvmpc_ref_path_t *path, const auvmpc_real_t point[3])
{
    auvmpc_ref_node_t *last;
    auvmpc_real_t dx, dy, dz;
    int k;
    if (path == NULL || point == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (path->n != 0 || path->staged < 1 || path->staged > AUVMPC_REF_POINTS_MAX) {
        return AUVMPC_ERR_STATE;
    }
    for (k = 0; k < 3; ++k) {
        if (!ref_finite(point[k])) {
            return AUVMPC_ERR_NONFINITE;
        }
    }
    last = &path->node[path->staged - 1];
    dx = point[0] - last->p[0];
    dy = point[1] - last->p[1];
    dz = point[2] - last->p[2];
    if (!(dx * dx + dy * dy + dz * dz > AUVMPC_R(1e-6))) {
        return AUVMPC_OK; /* within 1 mm of the one before: merged */
    }
    if (path->staged >= AUVMPC_REF_POINTS_MAX) {
        return AUVMPC_ERR_DIMENSION;
    }
    for (k = 0; k < 3; ++k) {
        path->node[path->staged].p[k] = point[k];
    }
    path->staged++;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_ref_path_init(auvmpc_ref_path_t *path, const auvmpc_ref_limits_t *lim,
                                  const auvmpc_real_t start[AUVMPC_NDOF], const auvmpc_real_t *points, int n,
                                  auvmpc_real_t final_theta, auvmpc_real_t final_psi)
{
    auvmpc_err_t err;
    int i;
    if (path == NULL || lim == NULL || start == NULL || (n > 0 && points == NULL)) {
        return AUVMPC_ERR_NULL;
    }
    if (n < 0 || n > AUVMPC_REF_POINTS_MAX - 1) {
        return AUVMPC_ERR_DIMENSION;
    }
    err = auvmpc_ref_path_begin(path, lim, start);
    for (i = 0; i < n && err == AUVMPC_OK; ++i) {
        err = auvmpc_ref_path_add(path, points + 3 * i);
    }
    return err == AUVMPC_OK ? auvmpc_ref_path_plan(path, final_theta, final_psi) : err;
}

/* Plan phase 1, the legs: each node's unit direction to the next, its
 * length and the leg's attitude (the last node: the final attitude); the
 * corner and speed fields zero. */
static void ref_plan_legs(auvmpc_ref_path_t *path, int m, auvmpc_real_t final_theta, auvmpc_real_t final_psi)
{
    auvmpc_ref_node_t *nd = path->node;
    int i, k;
    for (i = 0; i < m; ++i) {
        const auvmpc_real_t prev_psi = i == 0 ? path->ps0 : nd[i - 1].ps_leg;
        nd[i].d = REF_ZERO;
        nd[i].radius = REF_ZERO;
        nd[i].angle = REF_ZERO;
        nd[i].v = REF_ZERO;
        nd[i].v_peak = REF_ZERO;
        nd[i].t_dec = REF_ZERO;
        nd[i].s_dec = REF_ZERO;
        for (k = 0; k < 3; ++k) {
            nd[i].nrm[k] = REF_ZERO;
            nd[i].u[k] = REF_ZERO;
        }
        if (i + 1 < m) {
            auvmpc_real_t dd[3];
            for (k = 0; k < 3; ++k) {
                dd[k] = nd[i + 1].p[k] - nd[i].p[k];
            }
            nd[i].len = REF_SQRT(dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2]);
            for (k = 0; k < 3; ++k) {
                nd[i].u[k] = dd[k] / nd[i].len;
            }
            ref_leg_attitude(nd[i].u, prev_psi, &nd[i].th_leg, &nd[i].ps_leg);
        } else {
            /* the end: the final attitude */
            nd[i].len = REF_ZERO;
            nd[i].th_leg = final_theta;
            nd[i].ps_leg = final_psi != final_psi ? prev_psi : prev_psi + auvmpc_wrap_pi(final_psi - prev_psi);
        }
    }
}

/* Plan phase 2, the corners: an arc when it can be flown (its speed within
 * the rate and acceleration limits), else stop and turn (speed 0). */
static void ref_plan_corners(auvmpc_ref_node_t *nd, int m, const auvmpc_ref_limits_t *lim)
{
    int i, k;
    for (i = 1; i + 1 < m; ++i) {
        const auvmpc_real_t *u0 = nd[i - 1].u;
        const auvmpc_real_t *u1 = nd[i].u;
        const auvmpc_real_t c = ref_clamp(u0[0] * u1[0] + u0[1] * u1[1] + u0[2] * u1[2], REF_ONE);
        auvmpc_real_t w[3];
        auvmpc_real_t wn, phi, d;
        for (k = 0; k < 3; ++k) {
            w[k] = u1[k] - c * u0[k];
        }
        wn = REF_SQRT(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
        phi = REF_ATAN2(wn, c);
        d = ref_min(lim->blend, ref_min(AUVMPC_R(0.5) * nd[i - 1].len, AUVMPC_R(0.5) * nd[i].len));
        if (phi < AUVMPC_R(1e-4) && REF_FABS(nd[i].ps_leg - nd[i - 1].ps_leg) < AUVMPC_R(1e-3) &&
            REF_FABS(nd[i].th_leg - nd[i - 1].th_leg) < AUVMPC_R(1e-3)) {
            nd[i].v = lim->speed; /* straight on: no corner */
            continue;
        }
        if (!(d > AUVMPC_R(1e-3)) || phi > AUVMPC_R(3.0) || !(wn > AUVMPC_R(1e-6))) {
            continue; /* stop and turn */
        }
        for (k = 0; k < 3; ++k) {
            w[k] /= wn;
        }
        {
            const auvmpc_real_t R = d / (REF_SIN(AUVMPC_R(0.5) * phi) / REF_COS(AUVMPC_R(0.5) * phi));
            const auvmpc_real_t hmin = ref_arc_hmin(u0, w, phi);
            auvmpc_real_t v;
            if (hmin < REF_HMIN) {
                continue;
            }
            v = ref_min(lim->speed, REF_MARGIN * lim->yaw_rate * R * hmin);
            v = ref_min(v, REF_MARGIN * lim->pitch_rate * R);
            v = ref_min(v, REF_MARGIN * REF_SQRT(lim->accel * R));
            nd[i].d = d;
            nd[i].radius = R;
            nd[i].angle = phi;
            nd[i].v = v;
            for (k = 0; k < 3; ++k) {
                nd[i].nrm[k] = w[k];
            }
        }
    }
}

/* Plan phase 3, the node speeds feasible along each straight part:
 * forward, then backward. */
static void ref_plan_speeds(auvmpc_ref_node_t *nd, int m, const auvmpc_ref_limits_t *lim)
{
    int i, j, k;
    for (j = 0; j < 2; ++j) {
        for (k = 0; k + 1 < m; ++k) {
            i = j == 0 ? k : m - 2 - k;
            {
                const auvmpc_real_t l = ref_max(nd[i].len - nd[i].d - nd[i + 1].d, REF_ZERO);
                if (j == 0) {
                    nd[i + 1].v = ref_min(nd[i + 1].v, auvmpc_ref_reach(lim, nd[i].v, l, nd[i + 1].v));
                } else {
                    nd[i].v = ref_min(nd[i].v, auvmpc_ref_reach(lim, nd[i + 1].v, l, nd[i].v));
                }
            }
        }
    }
}

/* Plan phase 4, the straight part of leg i (length l, from speed v0 to v1):
 * its peak speed (bisection when the full speed is not reached), the time
 * and distance to its deceleration; returns its duration. */
static auvmpc_real_t ref_plan_leg_profile(auvmpc_ref_node_t *nd, const auvmpc_ref_limits_t *lim, auvmpc_real_t l,
                                          auvmpc_real_t v0, auvmpc_real_t v1)
{
    auvmpc_real_t lo = ref_max(v0, v1);
    auvmpc_real_t hi = lim->speed;
    auvmpc_real_t vp, cruise, tj, ap;
    int k;
    if (auvmpc_ref_dist(lim, v0, hi) + auvmpc_ref_dist(lim, hi, v1) <= l) {
        vp = hi;
    } else {
        for (k = 0; k < REF_BISECT; ++k) {
            const auvmpc_real_t mid = AUVMPC_R(0.5) * (lo + hi);
            if (auvmpc_ref_dist(lim, v0, mid) + auvmpc_ref_dist(lim, mid, v1) <= l) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        vp = lo;
    }
    nd->v_peak = vp;
    cruise = ref_max(l - auvmpc_ref_dist(lim, v0, vp) - auvmpc_ref_dist(lim, vp, v1), REF_ZERO);
    nd->t_dec = auvmpc_ref_trans(lim, vp - v0, &tj, &ap) + (vp > REF_ZERO ? cruise / vp : REF_ZERO);
    nd->s_dec = auvmpc_ref_dist(lim, v0, vp) + cruise;
    return nd->t_dec + auvmpc_ref_trans(lim, vp - v1, &tj, &ap);
}

/* Plan phase 4, the timeline: each node's time (arc, or turn on the spot),
 * then its leg's straight part; returns the end time. */
static auvmpc_real_t ref_plan_timeline(auvmpc_ref_path_t *path, int m)
{
    const auvmpc_ref_limits_t *lim = &path->lim;
    auvmpc_ref_node_t *nd = path->node;
    auvmpc_real_t t = REF_ZERO;
    int i;
    for (i = 0; i < m; ++i) {
        nd[i].t_node = t;
        if (nd[i].v > REF_ZERO && nd[i].d > REF_ZERO) {
            t += nd[i].radius * nd[i].angle / nd[i].v;
        } else if (!(nd[i].v > REF_ZERO)) {
            const auvmpc_real_t th_in = i == 0 ? path->th0 : nd[i - 1].th_leg;
            const auvmpc_real_t ps_in = i == 0 ? path->ps0 : nd[i - 1].ps_leg;
            t += ref_turn_time(lim, nd[i].th_leg - th_in, nd[i].ps_leg - ps_in);
        }
        nd[i].t_line = t;
        if (i + 1 < m) {
            const auvmpc_real_t l = ref_max(nd[i].len - nd[i].d - nd[i + 1].d, REF_ZERO);
            t += ref_plan_leg_profile(&nd[i], lim, l, nd[i].v, nd[i + 1].v);
        }
    }
    return t;
}

auvmpc_err_t auvmpc_ref_path_plan(auvmpc_ref_path_t *path, auvmpc_real_t final_theta, auvmpc_real_t final_psi)
{
    int m;
    if (path == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (path->n != 0 || path->staged < 1 || path->staged > AUVMPC_REF_POINTS_MAX) {
        return AUVMPC_ERR_STATE;
    }
    if (!ref_finite(final_theta) || !(final_psi != final_psi || ref_finite(final_psi))) {
        return AUVMPC_ERR_NONFINITE;
    }
    if (REF_FABS(final_theta) > AUVMPC_REF_PITCH_MAX) {
        return AUVMPC_ERR_SETTING;
    }
    m = path->staged;
    path->staged = 0;
    path->n = m;
    ref_plan_legs(path, m, final_theta, final_psi);
    ref_plan_corners(path->node, m, &path->lim);
    ref_plan_speeds(path->node, m, &path->lim);
    path->t_end = ref_plan_timeline(path, m);
    path->tau = REF_ZERO;
    path->rate = REF_ONE;
    path->lag = REF_ZERO;
    path->held = 0;
    path->cursor = 0;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_ref_path_to_point(auvmpc_ref_path_t *path, const auvmpc_ref_limits_t *lim,
                                      const auvmpc_real_t start[AUVMPC_NDOF], const auvmpc_real_t target[3],
                                      auvmpc_real_t final_psi)
{
    return auvmpc_ref_path_init(path, lim, start, target, 1, REF_ZERO, final_psi);
}
