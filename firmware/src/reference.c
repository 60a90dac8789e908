/* Reference trajectories: the spiral and jerk-limited paths (see reference.h). */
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

/* ------------------------------------------------------------------ spiral */

void auvmpc_ref_spiral_sample(const auvmpc_ref_spiral_t *s, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF])
{
    const auvmpc_real_t ph = s->omega * t;
    const auvmpc_real_t dx = s->radius * s->omega * REF_COS(ph);
    const auvmpc_real_t dy = -s->radius * s->omega * REF_SIN(ph);
    const auvmpc_real_t h = REF_SQRT(dx * dx + dy * dy);
    eta[0] = s->cx + s->radius * REF_SIN(ph);
    eta[1] = s->cy + s->radius * REF_COS(ph);
    eta[2] = s->z0 + s->vz * t;
    eta[3] = (h > REF_ZERO || s->vz != REF_ZERO) ? REF_ATAN2(-s->vz, h) : REF_ZERO;
    eta[4] = h > REF_ZERO ? REF_ATAN2(dy, dx) : REF_ZERO;
}

void auvmpc_ref_spiral_horizon(const auvmpc_ref_spiral_t *s, auvmpc_real_t t, auvmpc_real_t dt, int n,
                               auvmpc_real_t psi_now, auvmpc_real_t *now, auvmpc_real_t *eta)
{
    const auvmpc_real_t t1 = t + dt;
    const auvmpc_real_t step = s->omega * dt;
    const auvmpc_real_t cd = REF_COS(step);
    const auvmpc_real_t sd = REF_SIN(step);
    const auvmpc_real_t ph = s->omega * t1;
    auvmpc_real_t sn = REF_SIN(ph);
    auvmpc_real_t cs = REF_COS(ph);
    auvmpc_real_t here[AUVMPC_NDOF];
    auvmpc_real_t prev_psi;
    int k;
    auvmpc_ref_spiral_sample(s, t, here);
    prev_psi = psi_now + auvmpc_wrap_pi(here[4] - psi_now);
    here[4] = prev_psi;
    if (now != NULL) {
        for (k = 0; k < AUVMPC_NDOF; ++k) {
            now[k] = here[k];
        }
    }
    if (n < 1) {
        return;
    }
    auvmpc_ref_spiral_sample(s, t1, eta);
    for (k = 1; k < n; ++k) {
        const auvmpc_real_t *prev = eta + (k - 1) * AUVMPC_NDOF;
        auvmpc_real_t *row = eta + k * AUVMPC_NDOF;
        const auvmpc_real_t sn_next = sn * cd + cs * sd;
        const auvmpc_real_t cs_next = cs * cd - sn * sd;
        sn = sn_next;
        cs = cs_next;
        row[0] = s->cx + s->radius * sn;
        row[1] = s->cy + s->radius * cs;
        row[2] = s->z0 + s->vz * (t + dt * (auvmpc_real_t)(k + 1));
        row[3] = prev[3];
        row[4] = s->radius * s->omega == REF_ZERO ? REF_ZERO : prev[4] - step;
    }
    /* Continuous yaw (after the rows: each row's raw yaw steps from the raw one before). */
    for (k = 0; k < n; ++k) {
        auvmpc_real_t *row = eta + k * AUVMPC_NDOF;
        row[4] = prev_psi + auvmpc_wrap_pi(row[4] - prev_psi);
        prev_psi = row[4];
    }
}

/* numpy's mod(x, p) for p > 0: fmod, moved into [0, p). */
static auvmpc_real_t ref_np_mod(auvmpc_real_t x, auvmpc_real_t p)
{
    auvmpc_real_t m = REF_FMOD(x, p);
    if (m != REF_ZERO) {
        if (m < REF_ZERO) {
            m += p;
        }
    } else {
        m = REF_ZERO;
    }
    return m;
}

void auvmpc_ref_spiral_sample_sampled(const auvmpc_ref_spiral_t *s, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF],
                                      auvmpc_real_t *eta_dot, auvmpc_real_t *acc)
{
    const auvmpc_real_t R = s->radius;
    const auvmpc_real_t w = s->omega;
    const auvmpc_real_t sn = REF_SIN(w * t);
    const auvmpc_real_t cs = REF_COS(w * t);
    const auvmpc_real_t xd = R * w * cs;
    const auvmpc_real_t yd = -R * w * sn;
    const auvmpc_real_t zd = s->vz;
    const auvmpc_real_t xdd = -R * w * w * sn;
    const auvmpc_real_t ydd = -R * w * w * cs;
    const auvmpc_real_t zdd = REF_ZERO;
    const auvmpc_real_t h2 = xd * xd + yd * yd;
    const auvmpc_real_t h = REF_SQRT(h2);
    auvmpc_real_t theta = REF_ZERO;
    auvmpc_real_t psi = REF_ZERO;
    auvmpc_real_t theta_dot = REF_ZERO;
    auvmpc_real_t psi_dot = REF_ZERO;
    auvmpc_real_t wp;
    const auvmpc_real_t two_pi = AUVMPC_R(2.0) * REF_PI;
    if (h < AUVMPC_R(1e-9) && REF_FABS(zd) < AUVMPC_R(1e-9)) {
        /* at rest: the hold attitude (0, 0) */
    } else if (h < AUVMPC_R(1e-9)) {
        theta = REF_ATAN2(-zd, REF_ZERO);
    } else {
        const auvmpc_real_t h_dot = (xd * xdd + yd * ydd) / h;
        psi = REF_ATAN2(yd, xd);
        psi_dot = (xd * ydd - yd * xdd) / h2;
        theta = REF_ATAN2(-zd, h);
        theta_dot = (h * (-zdd) + zd * h_dot) / (h2 + zd * zd);
    }
    eta[0] = s->cx + R * sn;
    eta[1] = s->cy + R * cs;
    eta[2] = s->z0 + zd * t;
    eta[3] = theta;
    wp = ref_np_mod(psi + REF_PI, two_pi) - REF_PI;
    eta[4] = wp == -REF_PI ? REF_PI : wp;
    if (eta_dot != NULL) {
        eta_dot[0] = xd;
        eta_dot[1] = yd;
        eta_dot[2] = zd;
        eta_dot[3] = theta_dot;
        eta_dot[4] = psi_dot;
    }
    if (acc != NULL) {
        acc[0] = xdd;
        acc[1] = ydd;
        acc[2] = zdd;
    }
}

void auvmpc_ref_spiral_horizon_sampled(const auvmpc_ref_spiral_t *s, auvmpc_real_t t, auvmpc_real_t dt, int n,
                                       auvmpc_real_t psi_now, auvmpc_real_t *eta)
{
    const auvmpc_real_t two_pi = AUVMPC_R(2.0) * REF_PI;
    auvmpc_real_t raw_prev = REF_ZERO;
    auvmpc_real_t cum = REF_ZERO;
    auvmpc_real_t shift = REF_ZERO;
    int k;
    if (n < 1 || n > AUVMPC_NP_MAX) {
        return;
    }
    for (k = 0; k < n; ++k) {
        auvmpc_real_t *row = eta + k * AUVMPC_NDOF;
        auvmpc_real_t raw;
        auvmpc_ref_spiral_sample_sampled(s, t + (auvmpc_real_t)(k + 1) * dt, row, NULL, NULL);
        raw = row[4];
        if (k == 0) {
            shift = two_pi * REF_RINT((psi_now - raw) / two_pi);
        } else {
            /* numpy.unwrap, step by step: the correction of this difference, summed */
            const auvmpc_real_t dd = raw - raw_prev;
            auvmpc_real_t ddmod = ref_np_mod(dd - (-REF_PI), two_pi) + (-REF_PI);
            auvmpc_real_t pc;
            if (ddmod == -REF_PI && dd > REF_ZERO) {
                ddmod = REF_PI;
            }
            pc = ddmod - dd;
            if (REF_FABS(dd) < REF_PI) {
                pc = REF_ZERO;
            }
            cum = cum + pc;
            row[4] = raw + cum;
        }
        raw_prev = raw;
        row[4] = row[4] + shift;
    }
}

/* -------------------------------------------------------------------- path */

static auvmpc_real_t ref_clamp(auvmpc_real_t v, auvmpc_real_t lim)
{
    return v > lim ? lim : (v < -lim ? -lim : v);
}

static auvmpc_real_t ref_min(auvmpc_real_t a, auvmpc_real_t b)
{
    return a < b ? a : b;
}

static auvmpc_real_t ref_max(auvmpc_real_t a, auvmpc_real_t b)
{
    return a > b ? a : b;
}

static int ref_finite(auvmpc_real_t x)
{
    return x == x && x - x == REF_ZERO;
}

/* An S-curve speed change of size dv >= 0 under (A, J): its duration, and the
 * jerk phase tj and peak acceleration ap. */
static auvmpc_real_t ref_trans(const auvmpc_ref_limits_t *l, auvmpc_real_t dv, auvmpc_real_t *tj, auvmpc_real_t *ap)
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
static auvmpc_real_t ref_dist(const auvmpc_ref_limits_t *l, auvmpc_real_t v0, auvmpc_real_t v1)
{
    auvmpc_real_t tj, ap;
    const auvmpc_real_t T = ref_trans(l, REF_FABS(v1 - v0), &tj, &ap);
    return AUVMPC_R(0.5) * (v0 + v1) * T;
}

/* Highest speed in [v0, vmax] reachable from v0 within distance len. */
static auvmpc_real_t ref_reach(const auvmpc_ref_limits_t *l, auvmpc_real_t v0, auvmpc_real_t len, auvmpc_real_t vmax)
{
    auvmpc_real_t lo = v0;
    auvmpc_real_t hi = vmax;
    int i;
    if (vmax <= v0 || ref_dist(l, v0, vmax) <= len) {
        return vmax > v0 ? vmax : v0;
    }
    for (i = 0; i < REF_BISECT; ++i) {
        const auvmpc_real_t mid = AUVMPC_R(0.5) * (lo + hi);
        if (ref_dist(l, v0, mid) <= len) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}

/* Position s, speed and acceleration at time x into an S-curve from v0 by a signed dv
 * (x beyond its end: its end); returns its duration. */
static auvmpc_real_t ref_scurve(const auvmpc_ref_limits_t *l, auvmpc_real_t v0, auvmpc_real_t dv, auvmpc_real_t x,
                       auvmpc_real_t *s, auvmpc_real_t *v, auvmpc_real_t *a)
{
    const auvmpc_real_t sg = dv < REF_ZERO ? -REF_ONE : REF_ONE;
    const auvmpc_real_t j = l->jerk;
    auvmpc_real_t tj, ap, ta, T;
    T = ref_trans(l, REF_FABS(dv), &tj, &ap);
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

auvmpc_err_t auvmpc_ref_path_plan(auvmpc_ref_path_t *path, auvmpc_real_t final_theta, auvmpc_real_t final_psi)
{
    const auvmpc_ref_limits_t *lim;
    auvmpc_ref_node_t *nd;
    auvmpc_real_t t;
    int i, j, k, m;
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
    lim = &path->lim;
    nd = path->node;
    m = path->staged;
    path->staged = 0;
    path->n = m;
    /* Legs and their attitude. */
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
    /* Corners: an arc when it can be flown, else stop and turn. */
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
    /* Node speeds feasible along each straight part: forward, then backward. */
    for (j = 0; j < 2; ++j) {
        for (k = 0; k + 1 < m; ++k) {
            i = j == 0 ? k : m - 2 - k;
            {
                const auvmpc_real_t l = ref_max(nd[i].len - nd[i].d - nd[i + 1].d, REF_ZERO);
                if (j == 0) {
                    nd[i + 1].v = ref_min(nd[i + 1].v, ref_reach(lim, nd[i].v, l, nd[i + 1].v));
                } else {
                    nd[i].v = ref_min(nd[i].v, ref_reach(lim, nd[i + 1].v, l, nd[i].v));
                }
            }
        }
    }
    /* Peak speeds and the timeline. */
    t = REF_ZERO;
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
            const auvmpc_real_t v0 = nd[i].v;
            const auvmpc_real_t v1 = nd[i + 1].v;
            auvmpc_real_t lo = ref_max(v0, v1);
            auvmpc_real_t hi = lim->speed;
            auvmpc_real_t vp, cruise, tj, ap;
            if (ref_dist(lim, v0, hi) + ref_dist(lim, hi, v1) <= l) {
                vp = hi;
            } else {
                for (k = 0; k < REF_BISECT; ++k) {
                    const auvmpc_real_t mid = AUVMPC_R(0.5) * (lo + hi);
                    if (ref_dist(lim, v0, mid) + ref_dist(lim, mid, v1) <= l) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                vp = lo;
            }
            nd[i].v_peak = vp;
            cruise = ref_max(l - ref_dist(lim, v0, vp) - ref_dist(lim, vp, v1), REF_ZERO);
            nd[i].t_dec = ref_trans(lim, vp - v0, &tj, &ap) + (vp > REF_ZERO ? cruise / vp : REF_ZERO);
            nd[i].s_dec = ref_dist(lim, v0, vp) + cruise;
            t += nd[i].t_dec + ref_trans(lim, vp - v1, &tj, &ap);
        }
    }
    path->t_end = t;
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

static void ref_zero(auvmpc_real_t *v, int n)
{
    int k;
    if (v != NULL) {
        for (k = 0; k < n; ++k) {
            v[k] = REF_ZERO;
        }
    }
}

/* Node i's stop-and-turn at local time x, from the attitude (th_in, ps_in). */
static void ref_eval_turn(const auvmpc_ref_node_t *nd, auvmpc_real_t th_in, auvmpc_real_t ps_in, auvmpc_real_t x,
                          auvmpc_real_t *eta, auvmpc_real_t *eta_dot)
{
    const auvmpc_real_t T = nd->t_line - nd->t_node;
    auvmpc_real_t w = REF_ONE;
    auvmpc_real_t wd = REF_ZERO;
    int k;
    if (T > REF_ZERO && x < T) {
        const auvmpc_real_t ph = REF_PI * (x > REF_ZERO ? x : REF_ZERO) / T;
        w = AUVMPC_R(0.5) * (REF_ONE - REF_COS(ph));
        wd = AUVMPC_R(0.5) * REF_PI / T * REF_SIN(ph);
    }
    for (k = 0; k < 3; ++k) {
        eta[k] = nd->p[k];
    }
    eta[3] = th_in + (nd->th_leg - th_in) * w;
    eta[4] = ps_in + (nd->ps_leg - ps_in) * w;
    if (eta_dot != NULL) {
        eta_dot[0] = REF_ZERO;
        eta_dot[1] = REF_ZERO;
        eta_dot[2] = REF_ZERO;
        eta_dot[3] = (nd->th_leg - th_in) * wd;
        eta_dot[4] = (nd->ps_leg - ps_in) * wd;
    }
}

/* Node i's arc at local time x (node i > 0, speed v > 0, d > 0). */
static void ref_eval_arc(const auvmpc_ref_node_t *prev, const auvmpc_ref_node_t *nd, auvmpc_real_t x,
                         auvmpc_real_t *eta, auvmpc_real_t *eta_dot, auvmpc_real_t *acc)
{
    const auvmpc_real_t R = nd->radius;
    const auvmpc_real_t v = nd->v;
    auvmpc_real_t al = v * x / R;
    auvmpc_real_t sa, ca, T[3], Tp[3], h2, h;
    int k;
    if (al < REF_ZERO) {
        al = REF_ZERO;
    }
    if (al > nd->angle) {
        al = nd->angle;
    }
    sa = REF_SIN(al);
    ca = REF_COS(al);
    for (k = 0; k < 3; ++k) {
        const auvmpc_real_t u = prev->u[k];
        const auvmpc_real_t w = nd->nrm[k];
        eta[k] = nd->p[k] - nd->d * u + R * sa * u + R * (REF_ONE - ca) * w;
        T[k] = ca * u + sa * w;
        Tp[k] = (-sa * u + ca * w) / R;
    }
    if (prev->u[2] == REF_ZERO && nd->nrm[2] == REF_ZERO) {
        /* a level arc: the heading turns with the arc's angle (no atan2 on the Cortex-M4F's horizon) */
        const auvmpc_real_t sg = prev->u[0] * nd->nrm[1] - prev->u[1] * nd->nrm[0] < REF_ZERO ? -REF_ONE : REF_ONE;
        eta[3] = REF_ZERO;
        eta[4] = prev->ps_leg + sg * al;
        if (eta_dot != NULL) {
            for (k = 0; k < 3; ++k) {
                eta_dot[k] = v * T[k];
            }
            eta_dot[3] = REF_ZERO;
            eta_dot[4] = sg * v / R;
        }
        if (acc != NULL) {
            for (k = 0; k < 3; ++k) {
                acc[k] = v * v * Tp[k];
            }
        }
        return;
    }
    h2 = T[0] * T[0] + T[1] * T[1];
    h = REF_SQRT(h2);
    {
        const auvmpc_real_t th = REF_ATAN2(-T[2], h);
        const auvmpc_real_t psi_leg = prev->ps_leg;
        eta[3] = ref_clamp(th, AUVMPC_REF_PITCH_MAX);
        eta[4] = psi_leg + auvmpc_wrap_pi(REF_ATAN2(T[1], T[0]) - psi_leg);
        if (eta_dot != NULL) {
            const auvmpc_real_t hp = (T[0] * Tp[0] + T[1] * Tp[1]) / h;
            for (k = 0; k < 3; ++k) {
                eta_dot[k] = v * T[k];
            }
            eta_dot[3] = REF_FABS(th) > AUVMPC_REF_PITCH_MAX ? REF_ZERO
                                                              : v * (h * (-Tp[2]) + T[2] * hp) / (h2 + T[2] * T[2]);
            eta_dot[4] = v * (T[0] * Tp[1] - T[1] * Tp[0]) / h2;
        }
    }
    if (acc != NULL) {
        for (k = 0; k < 3; ++k) {
            acc[k] = v * v * Tp[k];
        }
    }
}

int auvmpc_ref_path_eval(auvmpc_ref_path_t *path, auvmpc_real_t tau, auvmpc_real_t eta[AUVMPC_NDOF],
                         auvmpc_real_t *eta_dot, auvmpc_real_t *acc)
{
    const auvmpc_ref_limits_t *l = &path->lim;
    const auvmpc_ref_node_t *nd;
    int m = path->n;
    int i;
    if (m < 1 || m > AUVMPC_REF_POINTS_MAX) {
        ref_zero(eta, AUVMPC_NDOF);
        ref_zero(eta_dot, AUVMPC_NDOF);
        ref_zero(acc, 3);
        return 0;
    }
    if (!(tau > REF_ZERO)) {
        tau = REF_ZERO;
    }
    i = path->cursor;
    if (i < 0 || i >= m || path->node[i].t_node > tau) {
        i = 0;
    }
    while (i + 1 < m && path->node[i + 1].t_node <= tau) {
        ++i;
    }
    path->cursor = i;
    nd = &path->node[i];
    ref_zero(acc, 3);
    if (tau < nd->t_line || i + 1 >= m) {
        /* the node's phase (the end node holds for ever) */
        if (nd->v > REF_ZERO && nd->d > REF_ZERO && i > 0) {
            ref_eval_arc(&path->node[i - 1], nd, tau - nd->t_node, eta, eta_dot, acc);
        } else if (nd->v > REF_ZERO) {
            /* straight through: the point itself, along the leg */
            int k;
            for (k = 0; k < 3; ++k) {
                eta[k] = nd->p[k];
            }
            eta[3] = nd->th_leg;
            eta[4] = nd->ps_leg;
            if (eta_dot != NULL) {
                for (k = 0; k < 3; ++k) {
                    eta_dot[k] = nd->v * nd->u[k];
                }
                eta_dot[3] = REF_ZERO;
                eta_dot[4] = REF_ZERO;
            }
        } else {
            const auvmpc_real_t th_in = i == 0 ? path->th0 : path->node[i - 1].th_leg;
            const auvmpc_real_t ps_in = i == 0 ? path->ps0 : path->node[i - 1].ps_leg;
            ref_eval_turn(nd, th_in, ps_in, tau - nd->t_node, eta, eta_dot);
        }
        return i;
    }
    {
        /* the leg's straight part: accelerate, cruise, decelerate */
        const auvmpc_real_t v0 = nd->v;
        const auvmpc_real_t v1 = path->node[i + 1].v;
        const auvmpc_real_t vp = nd->v_peak;
        const auvmpc_real_t x = tau - nd->t_line;
        auvmpc_real_t s, v, a;
        int k;
        if (x < nd->t_dec) {
            /* the ramp up, then cruise */
            const auvmpc_real_t T1 = ref_scurve(l, v0, vp - v0, x, &s, &v, &a);
            if (x > T1) {
                s += vp * (x - T1);
                v = vp;
                a = REF_ZERO;
            }
        } else {
            (void)ref_scurve(l, vp, v1 - vp, x - nd->t_dec, &s, &v, &a);
            s += nd->s_dec;
        }
        for (k = 0; k < 3; ++k) {
            eta[k] = nd->p[k] + (nd->d + s) * nd->u[k];
        }
        eta[3] = nd->th_leg;
        eta[4] = nd->ps_leg;
        if (eta_dot != NULL) {
            for (k = 0; k < 3; ++k) {
                eta_dot[k] = v * nd->u[k];
            }
            eta_dot[3] = REF_ZERO;
            eta_dot[4] = REF_ZERO;
        }
        if (acc != NULL) {
            for (k = 0; k < 3; ++k) {
                acc[k] = a * nd->u[k];
            }
        }
    }
    return i;
}

/* The leash's rate one step on. */
static auvmpc_real_t ref_rate_next(const auvmpc_ref_path_t *p, auvmpc_real_t rate, int held, auvmpc_real_t dt)
{
    const auvmpc_real_t target = held ? REF_ZERO : REF_ONE;
    const auvmpc_real_t ramp = dt * p->lim.accel / p->lim.speed;
    auvmpc_real_t r = rate + ref_clamp(target - rate, ramp);
    return r < REF_ZERO ? REF_ZERO : (r > REF_ONE ? REF_ONE : r);
}

void auvmpc_ref_path_update(auvmpc_ref_path_t *path, auvmpc_real_t dt, const auvmpc_real_t *eta, int n,
                            auvmpc_real_t *now, auvmpc_real_t *rows)
{
    auvmpc_real_t here[AUVMPC_NDOF];
    auvmpc_real_t prev_psi;
    auvmpc_real_t tau = path->tau;
    auvmpc_real_t rate = path->rate;
    auvmpc_real_t tau1 = tau;
    auvmpc_real_t rate1 = rate;
    int k;
    if (path->n < 1 || path->n > AUVMPC_REF_POINTS_MAX) {
        /* not planned: nothing to fly */
        ref_zero(now, AUVMPC_NDOF);
        ref_zero(rows, n > 0 ? n * AUVMPC_NDOF : 0);
        return;
    }
    (void)auvmpc_ref_path_eval(path, tau, here, NULL, NULL);
    if (eta != NULL) {
        const auvmpc_real_t ex = eta[0] - here[0];
        const auvmpc_real_t ey = eta[1] - here[1];
        const auvmpc_real_t ez = eta[2] - here[2];
        path->lag = REF_SQRT(ex * ex + ey * ey + ez * ez);
        path->held = path->lim.leash > REF_ZERO && path->lag > path->lim.leash ? 1 : 0;
    }
    prev_psi = eta != NULL ? eta[4] + auvmpc_wrap_pi(here[4] - eta[4]) : here[4];
    if (now != NULL) {
        for (k = 0; k < 4; ++k) {
            now[k] = here[k];
        }
        now[4] = prev_psi;
    }
    if (!(dt > REF_ZERO)) {
        dt = REF_ZERO;
    }
    for (k = 0; k < n; ++k) {
        auvmpc_real_t *row = rows + k * AUVMPC_NDOF;
        rate = ref_rate_next(path, rate, path->held, dt);
        tau += rate * dt;
        if (k == 0) {
            tau1 = tau;
            rate1 = rate;
        }
        (void)auvmpc_ref_path_eval(path, tau, row, NULL, NULL);
        row[4] = prev_psi + auvmpc_wrap_pi(row[4] - prev_psi);
        prev_psi = row[4];
    }
    if (n < 1) {
        rate1 = ref_rate_next(path, rate, path->held, dt);
        tau1 = tau + rate1 * dt;
    }
    path->tau = tau1 > path->t_end ? path->t_end : tau1;
    path->rate = rate1;
}
