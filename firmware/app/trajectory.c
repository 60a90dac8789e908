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
    auvmpc_real_t dd[3], psi;
    int k;
    if (d == NULL || lim == NULL || start == NULL || target == NULL) {
        return AUVMPC_ERR_NULL;
    }
    for (k = 0; k < 3; ++k) {
        if (!APP_ISFINITE(start[k]) || !APP_ISFINITE(target[k])) {
            return AUVMPC_ERR_NONFINITE;
        }
        dd[k] = target[k] - start[k];
    }
    if (!APP_ISFINITE(start[4]) || !(lim->speed > AUVMPC_R(0.0)) || !(lim->accel > AUVMPC_R(0.0)) ||
        !(lim->yaw_rate > AUVMPC_R(0.0))) {
        return APP_ISFINITE(start[4]) ? AUVMPC_ERR_SETTING : AUVMPC_ERR_NONFINITE;
    }
    d->dist = APP_SQRT(dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2]);
    for (k = 0; k < 3; ++k) {
        d->p0[k] = start[k];
        d->dir[k] = d->dist > AUVMPC_R(0.0) ? dd[k] / d->dist : AUVMPC_R(0.0);
    }
    psi = yaw == yaw ? yaw
                     : (APP_SQRT(dd[0] * dd[0] + dd[1] * dd[1]) > AUVMPC_R(0.5) ? APP_ATAN2(dd[1], dd[0]) : start[4]);
    d->yaw0 = start[4];
    d->dyaw = auvmpc_wrap_pi(psi - start[4]);
    d->accel = lim->accel;
    d->yaw_rate = lim->yaw_rate;
    /* trapezoid, or a triangle when the line is too short for the speed */
    d->vpk = lim->speed;
    if (d->vpk * d->vpk > d->dist * d->accel) {
        d->vpk = APP_SQRT(d->dist * d->accel);
    }
    d->ta = d->vpk / d->accel;
    d->t_end = d->vpk > AUVMPC_R(0.0) ? d->dist / d->vpk + d->ta : AUVMPC_R(0.0);
    return AUVMPC_OK;
}

void auvmpc_traj_direct_sample(const auvmpc_traj_direct_t *d, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF])
{
    auvmpc_real_t s, turn;
    const auvmpc_real_t tt = t < AUVMPC_R(0.0) ? AUVMPC_R(0.0) : t;
    int k;
    if (tt >= d->t_end) {
        s = d->dist;
    } else if (tt < d->ta) {
        s = AUVMPC_R(0.5) * d->accel * tt * tt;
    } else if (tt <= d->t_end - d->ta) {
        s = AUVMPC_R(0.5) * d->vpk * d->ta + d->vpk * (tt - d->ta);
    } else {
        const auvmpc_real_t r = d->t_end - tt;
        s = d->dist - AUVMPC_R(0.5) * d->accel * r * r;
    }
    for (k = 0; k < 3; ++k) {
        eta[k] = d->p0[k] + d->dir[k] * s;
    }
    turn = d->yaw_rate * tt;
    eta[3] = AUVMPC_R(0.0);
    eta[4] = d->yaw0 + (d->dyaw >= AUVMPC_R(0.0) ? (turn < d->dyaw ? turn : d->dyaw)
                                                 : (-turn > d->dyaw ? -turn : d->dyaw));
}
