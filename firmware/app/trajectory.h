/**
 * @file trajectory.h
 * @brief The firmware's missions as reference paths: thin wrappers around
 *        the core module auvmpc/reference.h (one implementation of every
 *        reference, the same the host's SIL and HIL reference fly).
 *
 * The spiral is the core's auvmpc_ref_spiral_* directly. A mission (uploaded
 * waypoints) becomes an auvmpc_ref_path_t from the vehicle's pose at
 * MISSION_START; guided mode's "go to a point" is the same path with one
 * point (auvmpc_traj_goto).
 */
#ifndef AUVMPC_APP_TRAJECTORY_H
#define AUVMPC_APP_TRAJECTORY_H

#include "auvmpc/config.h"
#include "auvmpc/reference.h"

/** Largest number of mission items the firmware keeps. */
#define AUVMPC_TRAJ_WAYPOINTS_MAX (AUVMPC_REF_POINTS_MAX - 1)

/** Pitch limit of mission references, rad (the core's). */
#define AUVMPC_TRAJ_PITCH_MAX AUVMPC_REF_PITCH_MAX

/** One waypoint (MISSION_ITEM_INT in MAV_FRAME_LOCAL_NED). */
typedef struct {
    auvmpc_real_t x, y, z;       /**< NED position, m */
    auvmpc_real_t accept_radius; /**< m; <= 0: use the MIS_ACC_RAD parameter */
    auvmpc_real_t yaw;           /**< param4, rad; NaN: none (a path ends at its last item's: the final heading) */
} auvmpc_traj_waypoint_t;

/**
 * Plan the path of a mission: from the pose start through wp[0..n-1], ending
 * level with the last item's yaw (or the last leg's heading when it has none).
 * @param path   out (the caller's static memory).
 * @param lim    limits (MIS_* parameters).
 * @param start  the vehicle's pose [x y z theta psi].
 * @param wp     n waypoints (not NULL when n > 0).
 * @param n      0..AUVMPC_TRAJ_WAYPOINTS_MAX.
 * @return as auvmpc_ref_path_init.
 * Cost: auvmpc_ref_path_init's, once. No memory.
 */
auvmpc_err_t auvmpc_traj_mission_start(auvmpc_ref_path_t *path, const auvmpc_ref_limits_t *lim,
                                       const auvmpc_real_t start[AUVMPC_NDOF], const auvmpc_traj_waypoint_t *wp,
                                       int n);

/**
 * A path from the pose start to one point (guided mode): auvmpc_ref_path_to_point.
 * @param path out.  @param lim limits.  @param start pose.  @param target [north east down].
 * @param yaw  heading to hold there (NaN: the heading of the way there).
 * @return as auvmpc_ref_path_init.
 */
auvmpc_err_t auvmpc_traj_goto(auvmpc_ref_path_t *path, const auvmpc_ref_limits_t *lim,
                              const auvmpc_real_t start[AUVMPC_NDOF], const auvmpc_real_t target[3], auvmpc_real_t yaw);

/** A straight path to one point that turns while it translates (guided
 * mode, AUTO's sharp corners): the position along the line with a
 * trapezoidal speed profile (speed, accel) from a start speed v0 to an end
 * speed v1 (both 0 but where AUTO joins two lines at a corner), the yaw
 * slewed at yaw_rate to the final heading at the same time, level. A target
 * behind the vehicle is reached backing or swaying while the heading comes
 * round, not after a turn in place. */
typedef struct {
    auvmpc_real_t p0[3];   /**< start position, m */
    auvmpc_real_t dir[3];  /**< unit direction to the target */
    auvmpc_real_t dist;    /**< length, m */
    auvmpc_real_t yaw0;    /**< start yaw, rad */
    auvmpc_real_t dyaw;    /**< signed turn to the final heading, rad (within pi) */
    auvmpc_real_t vpk;     /**< peak speed, m/s */
    auvmpc_real_t accel;   /**< m/s^2 */
    auvmpc_real_t ta;      /**< acceleration time, s */
    auvmpc_real_t t_end;   /**< time at the target, s */
    auvmpc_real_t yaw_rate; /**< rad/s */
    auvmpc_real_t v0, v1;  /**< speed along the line at the start, at the target, m/s */
    auvmpc_real_t td;      /**< deceleration time (vpk to v1), s */
} auvmpc_traj_direct_t;

/**
 * Plan a direct path from the pose start to target.
 * @param yaw final heading, rad (NaN: the bearing to the target; the start
 *            yaw for a target within 0.5 m).
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_NONFINITE; AUVMPC_ERR_SETTING (a limit <= 0).
 * Cost: O(1), no memory.
 */
auvmpc_err_t auvmpc_traj_direct_plan(auvmpc_traj_direct_t *d, const auvmpc_ref_limits_t *lim,
                                     const auvmpc_real_t start[AUVMPC_NDOF], const auvmpc_real_t target[3],
                                     auvmpc_real_t yaw);

/**
 * Plan a direct line from p0 (heading yaw0) to target that starts at speed v0
 * and ends at speed v1 (m/s, >= 0): v1 is lowered to what accel reaches over
 * the line, v0 to what it can brake to v1 over it; the peak speed is
 * lim->speed (or v0 / v1 when higher).
 * @param yaw final heading, rad (NaN: as auvmpc_traj_direct_plan).
 * @return as auvmpc_traj_direct_plan. Cost: O(1), no memory.
 */
auvmpc_err_t auvmpc_traj_line_plan(auvmpc_traj_direct_t *d, const auvmpc_ref_limits_t *lim, const auvmpc_real_t p0[3],
                                   auvmpc_real_t yaw0, const auvmpc_real_t target[3], auvmpc_real_t yaw,
                                   auvmpc_real_t v0, auvmpc_real_t v1);

/**
 * The speed at which the line a->c may turn into the line c->b without a
 * stop: the turn's step in velocity (2 v sin(angle/2)) taken up at lim->accel
 * within radius (m) of c, at most lim->speed, and no more than stops on c->b.
 * 0 for a line shorter than 1 mm. Cost: O(1), no memory.
 */
auvmpc_real_t auvmpc_traj_corner_speed(const auvmpc_ref_limits_t *lim, const auvmpc_real_t a[3],
                                       const auvmpc_real_t c[3], const auvmpc_real_t b[3], auvmpc_real_t radius);

/** The direct path's pose at time t (s from the start; clamped to [0, end]). O(1). */
void auvmpc_traj_direct_sample(const auvmpc_traj_direct_t *d, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF]);

/** Two lines joined: d's pose at t up to its end, then next's at t - d's end
 * (next NULL: d alone). O(1). */
void auvmpc_traj_chain_sample(const auvmpc_traj_direct_t *d, const auvmpc_traj_direct_t *next, auvmpc_real_t t,
                              auvmpc_real_t eta[AUVMPC_NDOF]);

#endif /* AUVMPC_APP_TRAJECTORY_H */
