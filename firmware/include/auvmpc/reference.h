/**
 * @file reference.h
 * @brief Reference trajectories, one implementation for the firmware and the
 *        host (SIL, HIL, PIL and uploaded missions fly the same code).
 *
 * A reference row is a pose eta_d = [x y z theta psi] (NED, z down, radians).
 * Attitude follows the path tangent: psi_d = atan2(east rate, north rate),
 * theta_d = atan2(-down rate, horizontal speed) (nose up when rising), on
 * paths limited to +-AUVMPC_REF_PITCH_MAX.
 *
 * Two kinds:
 *
 * - **the paper's spiral** (eq. 63), a pure function of time, with two ways
 *   of filling the MPC's horizon: auvmpc_ref_spiral_horizon (the firmware's:
 *   one sample, then (sin, cos) rotated row to row; cheap on the Cortex-M4F)
 *   and auvmpc_ref_spiral_horizon_sampled (every row sampled, yaw wrapped to
 *   (-pi, pi] and unwrapped along the horizon as numpy does: the host SIL's,
 *   which the paper's tables of docs/results.md were made with).
 * - **a path** (auvmpc_ref_path_t): from the vehicle's pose through up to
 *   AUVMPC_REF_POINTS_MAX - 1 points, with a jerk- and acceleration-limited
 *   speed profile. Corners are circular arcs (blend distance), flown at a
 *   speed that keeps the yaw rate, pitch rate and centripetal acceleration
 *   within their limits; where an arc cannot (a near-vertical or reversing
 *   corner, or the start and the end) the path stops and turns in place with
 *   a smooth (cosine) attitude profile within the rate limits. A leash slows
 *   the reference's clock to a stop while the vehicle is more than a set
 *   distance from it. One waypoint is a path from the pose to a point (station
 *   keeping there, guided mode's "go to").
 *
 * All memory is the caller's (static in the firmware); every loop is bounded
 * by AUVMPC_REF_POINTS_MAX, the horizon length or a fixed iteration count.
 * docs/scenarios.md describes the profile in words.
 */
#ifndef AUVMPC_REFERENCE_H
#define AUVMPC_REFERENCE_H

#include "auvmpc/config.h"

/** Largest number of path nodes: the start pose plus 64 points. */
#define AUVMPC_REF_POINTS_MAX 65

/** Pitch limit of path references, rad (about 29 degrees). */
#define AUVMPC_REF_PITCH_MAX AUVMPC_R(0.5)

/* ------------------------------------------------------------------ spiral */

/** The paper's spiral: x = cx + R sin(w t), y = cy + R cos(w t), z = z0 + vz t. */
typedef struct {
    auvmpc_real_t radius; /**< R, m */
    auvmpc_real_t omega;  /**< w, rad/s */
    auvmpc_real_t vz;     /**< vertical rate, m/s (down positive) */
    auvmpc_real_t cx, cy; /**< centre, m */
    auvmpc_real_t z0;     /**< depth at t = 0, m */
} auvmpc_ref_spiral_t;

/**
 * Sample the spiral at t (the firmware's sampler). With no horizontal motion
 * (R w = 0) psi_d is 0; psi_d is atan2's, in (-pi, pi].
 * @param s    not NULL, finite values.
 * @param t    time since start, s.
 * @param eta  out: pose.
 */
void auvmpc_ref_spiral_sample(const auvmpc_ref_spiral_t *s, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF]);

/**
 * The firmware's reference for one control step: the pose at t (into now)
 * and the horizon at t + dt, ..., t + n dt (into eta): the first row is
 * sampled, the phase of the others advanced by rotating (sin, cos) by w dt,
 * theta_d is constant and psi_d decreases by w dt per row. Yaw is made
 * continuous: now[4] within pi of psi_now, each row within pi of the one
 * before. Differences from sampling each row: a few ulps of R per row.
 * @param s        not NULL, finite values.
 * @param t        time since start, s.
 * @param dt       row spacing, s (0: every row the same pose, e.g. paused).
 * @param n        rows, >= 0.
 * @param psi_now  the vehicle's yaw, rad.
 * @param now      out: the pose at t (may be NULL).
 * @param eta      out: n rows of AUVMPC_NDOF.
 * Cost: one sample plus about 15 multiply-adds per row. No memory.
 */
void auvmpc_ref_spiral_horizon(const auvmpc_ref_spiral_t *s, auvmpc_real_t t, auvmpc_real_t dt, int n,
                               auvmpc_real_t psi_now, auvmpc_real_t *now, auvmpc_real_t *eta);

/**
 * Sample the spiral at t the host SIL's way: psi_d wrapped to (-pi, pi] as
 * (psi + pi) mod 2 pi - pi (numpy's mod), attitude held at 0 where the
 * horizontal speed is below 1e-9 m/s.
 * @param s    not NULL.
 * @param t    time, s.
 * @param eta  out: pose.
 * @param eta_dot  out (may be NULL): [x y z] rates and theta, psi rates.
 * @param acc  out (may be NULL): [x y z] accelerations.
 */
void auvmpc_ref_spiral_sample_sampled(const auvmpc_ref_spiral_t *s, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF],
                                      auvmpc_real_t *eta_dot, auvmpc_real_t *acc);

/**
 * The horizon the host SIL's way: rows t + k dt (k = 1..n) sampled with
 * auvmpc_ref_spiral_sample_sampled, yaw unwrapped along the rows as
 * numpy.unwrap does and shifted by whole turns to within pi of psi_now.
 * @param s   not NULL.  @param t time, s.  @param dt row spacing, s.
 * @param n   rows, 1..AUVMPC_NP_MAX (others: nothing is written).
 * @param psi_now  the vehicle's yaw, rad.
 * @param eta out: n rows of AUVMPC_NDOF.
 */
void auvmpc_ref_spiral_horizon_sampled(const auvmpc_ref_spiral_t *s, auvmpc_real_t t, auvmpc_real_t dt, int n,
                                       auvmpc_real_t psi_now, auvmpc_real_t *eta);

/* -------------------------------------------------------------------- path */

/** Limits of a path's reference (all > 0 except leash and blend). */
typedef struct {
    auvmpc_real_t speed;      /**< cruise speed, m/s */
    auvmpc_real_t accel;      /**< along-path and centripetal acceleration limit, m/s^2 */
    auvmpc_real_t jerk;       /**< along-path jerk limit, m/s^3 */
    auvmpc_real_t yaw_rate;   /**< yaw-rate limit of psi_d, rad/s */
    auvmpc_real_t pitch_rate; /**< pitch-rate limit of theta_d, rad/s */
    auvmpc_real_t blend;      /**< corner blend distance (arc starts that far before the corner), m, >= 0 */
    auvmpc_real_t leash;      /**< the reference waits while the vehicle is farther than this, m (<= 0: off) */
} auvmpc_ref_limits_t;

/** One node of a path (internal; documented for the curious). */
typedef struct {
    auvmpc_real_t p[3];      /**< node position */
    auvmpc_real_t u[3];      /**< unit direction of the leg to the next node */
    auvmpc_real_t nrm[3];    /**< corner arc: unit normal towards its centre */
    auvmpc_real_t len;       /**< length of the leg to the next node, m */
    auvmpc_real_t d;         /**< corner blend distance, m (0: no arc) */
    auvmpc_real_t radius;    /**< corner arc radius, m */
    auvmpc_real_t angle;     /**< corner arc angle, rad */
    auvmpc_real_t v;         /**< speed through the node (0: stop and turn) */
    auvmpc_real_t v_peak;    /**< peak speed of the straight part of the leg */
    auvmpc_real_t t_node;    /**< path time the node's arc or turn starts, s */
    auvmpc_real_t t_line;    /**< path time the leg's straight part starts, s (a stop-and-turn lasts t_line - t_node) */
    auvmpc_real_t t_dec;     /**< the straight part's ramp down starts this long after t_line, s */
    auvmpc_real_t s_dec;     /**< ... this far along the straight part, m */
    auvmpc_real_t th_leg, ps_leg; /**< attitude along the leg to the next node (psi continuous along the path) */
} auvmpc_ref_node_t;

/** A path and its state (the reference's clock and the leash). */
typedef struct {
    auvmpc_ref_limits_t lim;
    auvmpc_ref_node_t node[AUVMPC_REF_POINTS_MAX];
    int n;                   /**< nodes, >= 1 once planned (node 0: the start pose); 0: not planned */
    int staged;              /**< nodes added since auvmpc_ref_path_begin (0 once planned) */
    auvmpc_real_t th0, ps0;  /**< the start attitude (clamped pitch) */
    auvmpc_real_t t_end;     /**< path time at which the last turn is done, s */
    auvmpc_real_t tau;       /**< the reference's clock (path time), s */
    auvmpc_real_t rate;      /**< d tau / dt, in [0, 1] (the leash's time scale) */
    auvmpc_real_t lag;       /**< distance of the vehicle from the reference at the last update, m */
    int held;                /**< 1 while the leash holds the reference */
    int cursor;              /**< node of the last evaluation (search hint) */
} auvmpc_ref_path_t;

/**
 * Plan a path: from the pose start = [x y z theta psi] through points (n of
 * them, [north east down] each) to a final attitude. Consecutive points
 * closer than 1 mm are merged. The speed profile: zero at the start and at
 * the end (and at stop-and-turn corners), S-curve transitions (jerk-limited
 * acceleration ramps) elsewhere, at most lim->speed, through each arc at its
 * corner speed.
 * @param path   out.
 * @param lim    limits (copied).
 * @param start  the vehicle's pose when the path starts.
 * @param points n points, row-major [n][3] (NULL when n == 0).
 * @param n      0..AUVMPC_REF_POINTS_MAX - 1 (0: turn in place to the final attitude).
 * @param final_theta  pitch to end with, rad (|.| <= AUVMPC_REF_PITCH_MAX).
 * @param final_psi    yaw to end with, rad; NaN: keep the last leg's heading.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL, AUVMPC_ERR_DIMENSION (n),
 *         AUVMPC_ERR_NONFINITE, AUVMPC_ERR_SETTING (a limit out of range).
 * Cost: O(n) with fixed-count bisections (about 100 square roots per node), once.
 */
auvmpc_err_t auvmpc_ref_path_init(auvmpc_ref_path_t *path, const auvmpc_ref_limits_t *lim,
                                  const auvmpc_real_t start[AUVMPC_NDOF], const auvmpc_real_t *points, int n,
                                  auvmpc_real_t final_theta, auvmpc_real_t final_psi);

/**
 * auvmpc_ref_path_init in three steps, for points that are not in one array
 * (a mission's items): begin at the start pose, add each point, plan. Until
 * planned the path is not flown (n == 0: update and eval give zeros).
 * @param path out.  @param lim limits (copied).  @param start the start pose.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL, AUVMPC_ERR_NONFINITE, AUVMPC_ERR_SETTING.
 */
auvmpc_err_t auvmpc_ref_path_begin(auvmpc_ref_path_t *path, const auvmpc_ref_limits_t *lim,
                                   const auvmpc_real_t start[AUVMPC_NDOF]);

/**
 * Add a point [north east down] to a path begun with auvmpc_ref_path_begin
 * (merged with the one before when within 1 mm).
 * @return AUVMPC_OK; AUVMPC_ERR_NULL, AUVMPC_ERR_NONFINITE,
 *         AUVMPC_ERR_DIMENSION (more than AUVMPC_REF_POINTS_MAX - 1 points),
 *         AUVMPC_ERR_STATE (not begun, or planned already).
 */
auvmpc_err_t auvmpc_ref_path_add(auvmpc_ref_path_t *path, const auvmpc_real_t point[3]);

/**
 * Plan the path begun and added to: legs, corners, speed profile, timeline
 * (see auvmpc_ref_path_init for the profile and the final attitude).
 * @return AUVMPC_OK; AUVMPC_ERR_NULL, AUVMPC_ERR_NONFINITE, AUVMPC_ERR_SETTING
 *         (|final_theta| above the pitch limit), AUVMPC_ERR_STATE (not begun).
 */
auvmpc_err_t auvmpc_ref_path_plan(auvmpc_ref_path_t *path, auvmpc_real_t final_theta, auvmpc_real_t final_psi);

/**
 * A path from the pose start to one point (guided mode's "go to", station
 * keeping): auvmpc_ref_path_init with one point.
 * @param path out.  @param lim limits.  @param start pose.  @param target [north east down].
 * @param final_psi yaw to hold there (NaN: the heading of the way there).
 * @return as auvmpc_ref_path_init.
 */
auvmpc_err_t auvmpc_ref_path_to_point(auvmpc_ref_path_t *path, const auvmpc_ref_limits_t *lim,
                                      const auvmpc_real_t start[AUVMPC_NDOF], const auvmpc_real_t target[3],
                                      auvmpc_real_t final_psi);

/**
 * The reference of one control step: the leash looks at the vehicle's
 * position eta[0..2] against the reference now; the pose now goes into now
 * (yaw within pi of eta[4]), the horizon's n rows (now + k dt) into rows (yaw
 * continuous), and the reference's clock advances by one row. The leash: while
 * the distance exceeds lim.leash the clock's rate ramps down to 0 (in
 * speed/accel seconds), else back up to 1; the horizon assumes the rate goes
 * on as decided now.
 * @param path  initialised.
 * @param dt    control period, s (0: nothing moves, e.g. paused).
 * @param eta   the vehicle's pose (NULL: no leash this step).
 * @param n     rows, >= 0.
 * @param now   out: pose now (may be NULL).
 * @param rows  out: n rows of AUVMPC_NDOF.
 * Cost: n + 1 evaluations (a few trigonometric calls on arcs, none on lines).
 * A path that is not planned (n == 0) gives zeros and does not move.
 */
void auvmpc_ref_path_update(auvmpc_ref_path_t *path, auvmpc_real_t dt, const auvmpc_real_t *eta, int n,
                            auvmpc_real_t *now, auvmpc_real_t *rows);

/**
 * Evaluate the path at path time tau (clamped to [0, t_end]; after t_end the
 * last point with the final attitude). No state changes but the search hint.
 * @param path initialised.  @param tau path time, s.
 * @param eta     out: pose (psi continuous along the path, not wrapped).
 * @param eta_dot out (may be NULL): d/dtau of the pose.
 * @param acc     out (may be NULL): d^2/dtau^2 of the position (3).
 * @return index of the node whose arc/turn or leg the time falls in.
 */
int auvmpc_ref_path_eval(auvmpc_ref_path_t *path, auvmpc_real_t tau, auvmpc_real_t eta[AUVMPC_NDOF],
                         auvmpc_real_t *eta_dot, auvmpc_real_t *acc);

#endif /* AUVMPC_REFERENCE_H */
