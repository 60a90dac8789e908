/**
 * @file trajectory.h
 * @brief Reference trajectories sampled on board: the paper's spiral and a
 *        waypoint path flown at a cruise speed (time-parameterized).
 *
 * A sample is a pose eta_d = [x y z theta psi] (NED, z down) at a time t
 * (seconds since the trajectory started). Attitude follows the path tangent:
 * psi_d = atan2(east rate, north rate), theta_d = atan2(-down rate,
 * horizontal speed) (nose up when rising), limited to
 * +-AUVMPC_TRAJ_PITCH_MAX on steep mission legs so that J(eta) stays regular.
 * Angles come out in (-pi, pi]; the caller unwraps consecutive samples.
 */
#ifndef AUVMPC_APP_TRAJECTORY_H
#define AUVMPC_APP_TRAJECTORY_H

#include "auvmpc/config.h"

/** Largest number of mission items the firmware keeps. */
#define AUVMPC_TRAJ_WAYPOINTS_MAX 64

/** Pitch limit of mission references, rad (about 29 degrees). */
#define AUVMPC_TRAJ_PITCH_MAX AUVMPC_R(0.5)

/** The paper's spiral: x = cx + R sin(w t), y = cy + R cos(w t), z = z0 + vz t. */
typedef struct {
    auvmpc_real_t radius;  /**< R, m */
    auvmpc_real_t omega;   /**< w, rad/s */
    auvmpc_real_t vz;      /**< vertical rate, m/s (down positive) */
    auvmpc_real_t cx, cy;  /**< centre, m */
    auvmpc_real_t z0;      /**< depth at t = 0, m */
} auvmpc_traj_spiral_t;

/**
 * Sample the spiral at t. With no horizontal motion (R w = 0) psi_d is 0.
 * @param s    not NULL, finite values.
 * @param t    time since start, s.
 * @param eta  out: pose.
 * Cost: a handful of trigonometric calls. No memory.
 */
void auvmpc_traj_spiral_sample(const auvmpc_traj_spiral_t *s, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF]);

/** What auvmpc_traj_spiral_sample_memo remembers between samples. */
typedef struct {
    auvmpc_real_t h;      /**< horizontal speed of the last sample (0: none yet) */
    auvmpc_real_t pitch;  /**< its pitch */
} auvmpc_traj_spiral_memo_t;

/**
 * auvmpc_traj_spiral_sample, bit for bit, for a run of samples: the pitch
 * atan2(-vz, h) is taken from memo when the horizontal speed h is exactly
 * that of the last sample (on the spiral it takes only a few values), then
 * memo is updated. Start a run with memo->h = 0.
 * @param memo  not NULL.
 */
void auvmpc_traj_spiral_sample_memo(const auvmpc_traj_spiral_t *s, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF],
                                    auvmpc_traj_spiral_memo_t *memo);

/** One waypoint (MISSION_ITEM_INT in MAV_FRAME_LOCAL_NED). */
typedef struct {
    auvmpc_real_t x, y, z;       /**< NED position, m */
    auvmpc_real_t accept_radius; /**< m; <= 0: use the MIS_ACC_RAD parameter */
} auvmpc_traj_waypoint_t;

/** A waypoint path: straight legs from start through wp[0..n-1] at speed. */
typedef struct {
    auvmpc_real_t start[3];  /**< position where the path starts (the vehicle at MISSION_START) */
    auvmpc_real_t start_psi; /**< heading kept while a leg has no horizontal extent */
    const auvmpc_traj_waypoint_t *wp; /**< n waypoints, not NULL when n > 0 */
    int n;                   /**< 0..AUVMPC_TRAJ_WAYPOINTS_MAX */
    auvmpc_real_t speed;     /**< cruise speed, m/s (> 0) */
} auvmpc_traj_path_t;

/**
 * Sample the path at t: the point reached after travelling speed * t along
 * the legs; after the last waypoint the reference stays there.
 * @param p    path, speed > 0.
 * @param t    time since start, s (negative: the start point).
 * @param eta  out: pose.
 * @return index of the waypoint being approached, n once the path is done.
 * Cost: O(n) square roots. No memory.
 */
int auvmpc_traj_path_sample(const auvmpc_traj_path_t *p, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF]);

#endif /* AUVMPC_APP_TRAJECTORY_H */
