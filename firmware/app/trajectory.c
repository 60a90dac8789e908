/* The firmware's missions as reference paths (see trajectory.h). */
#include "trajectory.h"

#include <stddef.h>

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
