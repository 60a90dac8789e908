/* The firmware's missions as reference paths (see trajectory.h). */
#include "trajectory.h"

#include <math.h>
#include <stddef.h>

#include "appmath.h"
#include "auvmpc/model.h"

auvmpc_err_t auvmpc_traj_mission_start(auvmpc_ref_path_t *path, const auvmpc_ref_limits_t *lim,
                                       const auvmpc_real_t start[AUVMPC_NDOF], const auvmpc_traj_waypoint_t *wp,
                                       int n)
{
    auvmpc_real_t yaw;
    auvmpc_err_t err;
    int i;
    if (n < 0 || n > AUVMPC_TRAJ_WAYPOINTS_MAX) {
        return AUVMPC_ERR_DIMENSION;
    }
    if (n > 0 && wp == NULL) {
        return AUVMPC_ERR_NULL;
    }
    yaw = n > 0 ? wp[n - 1].yaw : start[4];
    err = auvmpc_ref_path_begin(path, lim, start);
    for (i = 0; i < n && err == AUVMPC_OK; ++i) {
        const auvmpc_real_t p[3] = {wp[i].x, wp[i].y, wp[i].z};
        err = auvmpc_ref_path_add(path, p);
    }
    return err == AUVMPC_OK ? auvmpc_ref_path_plan(path, AUVMPC_R(0.0), yaw) : err;
}

auvmpc_err_t auvmpc_traj_goto(auvmpc_ref_path_t *path, const auvmpc_ref_limits_t *lim,
                              const auvmpc_real_t start[AUVMPC_NDOF], const auvmpc_real_t target[3], auvmpc_real_t yaw)
{
    return auvmpc_ref_path_to_point(path, lim, start, target, yaw);
}

auvmpc_err_t auvmpc_traj_direct_plan(auvmpc_traj_direct_t *d, const auvmpc_ref_limits_t *lim,
                                     const auvmpc_real_t start[AUVMPC_NDOF], const auvmpc_real_t target[3],
                                     auvmpc_real_t yaw)
{
    if (start == NULL) {
        return AUVMPC_ERR_NULL;
    }
    return auvmpc_traj_line_plan(d, lim, start, start[4], target, yaw, AUVMPC_R(0.0), AUVMPC_R(0.0));
}

auvmpc_err_t auvmpc_traj_line_plan(auvmpc_traj_direct_t *d, const auvmpc_ref_limits_t *lim, const auvmpc_real_t p0[3],
                                   auvmpc_real_t yaw0, const auvmpc_real_t target[3], auvmpc_real_t yaw,
                                   auvmpc_real_t v0, auvmpc_real_t v1)
{
    auvmpc_real_t dd[3], psi, a, vmax, sa, sd;
    int k;
    if (d == NULL || lim == NULL || p0 == NULL || target == NULL) {
        return AUVMPC_ERR_NULL;
    }
    for (k = 0; k < 3; ++k) {
        if (!APP_ISFINITE(p0[k]) || !APP_ISFINITE(target[k])) {
            return AUVMPC_ERR_NONFINITE;
        }
        dd[k] = target[k] - p0[k];
    }
    if (!APP_ISFINITE(yaw0) || !APP_ISFINITE(v0) || !APP_ISFINITE(v1)) {
        return AUVMPC_ERR_NONFINITE;
    }
    if (!(lim->speed > AUVMPC_R(0.0)) || !(lim->accel > AUVMPC_R(0.0)) || !(lim->yaw_rate > AUVMPC_R(0.0))) {
        return AUVMPC_ERR_SETTING;
    }
    d->dist = APP_SQRT(dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2]);
    for (k = 0; k < 3; ++k) {
        d->p0[k] = p0[k];
        d->dir[k] = d->dist > AUVMPC_R(0.0) ? dd[k] / d->dist : AUVMPC_R(0.0);
    }
    psi = yaw == yaw ? yaw : (APP_SQRT(dd[0] * dd[0] + dd[1] * dd[1]) > AUVMPC_R(0.5) ? APP_ATAN2(dd[1], dd[0]) : yaw0);
    d->yaw0 = yaw0;
    d->dyaw = auvmpc_wrap_pi(psi - yaw0);
    d->accel = a = lim->accel;
    d->yaw_rate = lim->yaw_rate;
    /* the end speeds the line allows, then a trapezoid (a triangle when it is too short for the speed) */
    v0 = v0 > AUVMPC_R(0.0) ? v0 : AUVMPC_R(0.0);
    v1 = v1 > AUVMPC_R(0.0) ? v1 : AUVMPC_R(0.0);
    if (v1 * v1 > v0 * v0 + AUVMPC_R(2.0) * a * d->dist) {
        v1 = APP_SQRT(v0 * v0 + AUVMPC_R(2.0) * a * d->dist);
    }
    if (v0 * v0 > v1 * v1 + AUVMPC_R(2.0) * a * d->dist) {
        v0 = APP_SQRT(v1 * v1 + AUVMPC_R(2.0) * a * d->dist);
    }
    vmax = lim->speed > v0 ? lim->speed : v0;
    vmax = vmax > v1 ? vmax : v1;
    d->vpk = APP_SQRT(a * d->dist + AUVMPC_R(0.5) * (v0 * v0 + v1 * v1));
    d->vpk = d->vpk < vmax ? d->vpk : vmax;
    d->v0 = v0;
    d->v1 = v1;
    d->ta = (d->vpk - v0) / a;
    d->td = (d->vpk - v1) / a;
    sa = (d->vpk * d->vpk - v0 * v0) / (AUVMPC_R(2.0) * a);
    sd = (d->vpk * d->vpk - v1 * v1) / (AUVMPC_R(2.0) * a);
    d->t_end = d->ta + d->td;
    if (d->vpk > AUVMPC_R(0.0) && d->dist - sa - sd > AUVMPC_R(0.0)) {
        d->t_end += (d->dist - sa - sd) / d->vpk;
    }
    return AUVMPC_OK;
}

auvmpc_real_t auvmpc_traj_corner_speed(const auvmpc_ref_limits_t *lim, const auvmpc_real_t a[3],
                                       const auvmpc_real_t c[3], const auvmpc_real_t b[3], auvmpc_real_t radius)
{
    auvmpc_real_t u[3], w[3], lu = AUVMPC_R(0.0), lw = AUVMPC_R(0.0), cs = AUVMPC_R(0.0), s2, v;
    int k;
    for (k = 0; k < 3; ++k) {
        u[k] = c[k] - a[k];
        w[k] = b[k] - c[k];
        lu += u[k] * u[k];
        lw += w[k] * w[k];
    }
    lu = APP_SQRT(lu);
    lw = APP_SQRT(lw);
    if (!(lu > AUVMPC_R(1e-3)) || !(lw > AUVMPC_R(1e-3)) || !(lim->accel > AUVMPC_R(0.0))) {
        return AUVMPC_R(0.0);
    }
    for (k = 0; k < 3; ++k) {
        cs += u[k] * w[k] / (lu * lw);
    }
    s2 = APP_SQRT(AUVMPC_R(0.5) * (AUVMPC_R(1.0) - (cs < AUVMPC_R(1.0) ? cs : AUVMPC_R(1.0)))); /* sin(angle/2) */
    v = lim->speed;
    if (s2 > AUVMPC_R(1e-6) && AUVMPC_R(2.0) * s2 * v > APP_SQRT(AUVMPC_R(2.0) * lim->accel * radius)) {
        v = APP_SQRT(AUVMPC_R(2.0) * lim->accel * radius) / (AUVMPC_R(2.0) * s2);
    }
    if (v * v > AUVMPC_R(2.0) * lim->accel * lw) {
        v = APP_SQRT(AUVMPC_R(2.0) * lim->accel * lw); /* the next line can still end at rest */
    }
    return v > AUVMPC_R(0.0) ? v : AUVMPC_R(0.0);
}

void auvmpc_traj_direct_sample(const auvmpc_traj_direct_t *d, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF])
{
    auvmpc_real_t s, turn;
    const auvmpc_real_t tt = t < AUVMPC_R(0.0) ? AUVMPC_R(0.0) : t;
    int k;
    if (tt >= d->t_end) {
        s = d->dist;
    } else if (tt < d->ta) {
        s = d->v0 * tt + AUVMPC_R(0.5) * d->accel * tt * tt;
    } else if (tt <= d->t_end - d->td) {
        s = (d->vpk * d->vpk - d->v0 * d->v0) / (AUVMPC_R(2.0) * d->accel) + d->vpk * (tt - d->ta);
    } else {
        const auvmpc_real_t r = d->t_end - tt;
        s = d->dist - d->v1 * r - AUVMPC_R(0.5) * d->accel * r * r;
    }
    for (k = 0; k < 3; ++k) {
        eta[k] = d->p0[k] + d->dir[k] * s;
    }
    turn = d->yaw_rate * tt;
    eta[3] = AUVMPC_R(0.0);
    eta[4] = d->yaw0 + (d->dyaw >= AUVMPC_R(0.0) ? (turn < d->dyaw ? turn : d->dyaw)
                                                 : (-turn > d->dyaw ? -turn : d->dyaw));
}

void auvmpc_traj_chain_sample(const auvmpc_traj_direct_t *d, const auvmpc_traj_direct_t *next, auvmpc_real_t t,
                              auvmpc_real_t eta[AUVMPC_NDOF])
{
    if (next == NULL || t <= d->t_end) {
        auvmpc_traj_direct_sample(d, t, eta);
    } else {
        auvmpc_traj_direct_sample(next, t - d->t_end, eta);
    }
}
