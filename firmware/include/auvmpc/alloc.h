/**
 * @file alloc.h
 * @brief Thrust allocation: generalized forces tau (surge, sway, heave, pitch,
 *        yaw) to the eight thrusters of the vehicle, the thrust-to-command
 *        curve of one thruster, and quantization to the DroneCAN RawCommand
 *        range.
 *
 * Layout (docs/thrusters.md): four horizontal thrusters at +-45 degrees in
 * the plane of the centre of gravity (surge, sway, yaw) and four vertical
 * ones (heave, pitch). Each thruster i pushes with force f_i along its unit
 * direction d_i from its position r_i (body frame, x forward, y starboard,
 * z down, origin at the centre of gravity), so
 *
 *     tau = B f,   column i of B = [d_x, d_y, d_z, (r x d)_y, (r x d)_z]_i.
 *
 * Roll is not a modelled degree of freedom; the minimum-norm allocation of
 * the default layout produces no roll moment (symmetry, see the tests).
 *
 * The allocation is f = B+ tau with the pseudo-inverse B+ = B'(BB')^-1,
 * computed once by auvmpc_alloc_init(). When some f_i leaves its limits
 * [-thrust_rev_max, thrust_fwd_max] the whole vector is scaled by the largest
 * lambda in [0, 1] that brings every thruster inside: the direction of tau is
 * kept exactly and its magnitude is what is lost, reported in the info struct.
 *
 * Thruster curve (one thruster, command c in counts, c_max = cmd_max,
 * c_db = deadband):
 *
 *     |c| <= c_db:  T = 0
 *     c > c_db:     T =  T_fwd ((c - c_db) / (c_max - c_db))^2
 *     c < -c_db:    T = -T_rev ((-c - c_db) / (c_max - c_db))^2
 *
 * a quadratic propeller law (thrust ~ rpm^2, rpm ~ command) with an ESC
 * deadband, forward and reverse maxima apart. Its inverse maps a thrust to a
 * real-valued command; quantization rounds it to the nearest integer of the
 * RawCommand range [-8192, 8191].
 *
 * Memory: an auvmpc_alloc_t holds the geometry, the curve, B and B+
 * (about 100 scalars); nothing else is kept. No heap, no I/O.
 */
#ifndef AUVMPC_ALLOC_H
#define AUVMPC_ALLOC_H

#include "auvmpc/config.h"

/** Number of thrusters of the vehicle. */
#define AUVMPC_ALLOC_NTHR 8

/** Smallest and largest value of a DroneCAN RawCommand element (int14). */
#define AUVMPC_CMD_MIN (-8192)
#define AUVMPC_CMD_MAX 8191

/** One thruster: position and unit thrust direction in the body frame. */
typedef struct {
    auvmpc_real_t pos[3]; /**< r = [x y z], m, from the centre of gravity */
    auvmpc_real_t dir[3]; /**< d, unit vector along which positive thrust pushes the vehicle */
} auvmpc_thruster_t;

/** Thrust-to-command curve of one thruster (see the file comment). */
typedef struct {
    auvmpc_real_t thrust_fwd_max; /**< N, > 0: thrust at c = +cmd_max */
    auvmpc_real_t thrust_rev_max; /**< N, > 0: magnitude of the thrust at c = -cmd_max */
    int32_t deadband;             /**< counts, 0 <= deadband < cmd_max: |c| <= deadband gives no thrust */
    int32_t cmd_max;              /**< counts, 1..AUVMPC_CMD_MAX: command of full thrust either way */
} auvmpc_thruster_curve_t;

/** Allocator: geometry, curve, and the matrices derived from them. */
typedef struct {
    auvmpc_thruster_t thr[AUVMPC_ALLOC_NTHR];            /**< geometry (copied at init) */
    auvmpc_thruster_curve_t curve;                       /**< curve shared by all thrusters */
    auvmpc_real_t b[AUVMPC_NDOF * AUVMPC_ALLOC_NTHR];      /**< B, 5 x 8 row-major: tau = B f */
    auvmpc_real_t b_pinv[AUVMPC_ALLOC_NTHR * AUVMPC_NDOF]; /**< B+, 8 x 5 row-major: f = B+ tau (of B diag(gain)) */
    auvmpc_real_t gain[AUVMPC_ALLOC_NTHR];               /**< thrust gain of each thruster: 1 healthy, 0 failed */
    auvmpc_real_t fixed[AUVMPC_ALLOC_NTHR];              /**< thrust a failed thruster still makes (stuck), N */
    bool any_fixed;                                      /**< some fixed[i] != 0 */
    uint32_t magic;                                      /**< set by auvmpc_alloc_init() */
} auvmpc_alloc_t;

/** What one allocation did (valid when the call returned AUVMPC_OK). */
typedef struct {
    auvmpc_real_t scale;                        /**< lambda in [0, 1]; 1: tau was inside the envelope */
    bool saturated;                             /**< true when scale < 1 */
    auvmpc_real_t tau_achieved[AUVMPC_NDOF];    /**< B f after saturation = scale * tau */
    auvmpc_real_t tau_lost[AUVMPC_NDOF];        /**< tau - tau_achieved */
    auvmpc_real_t tau_commanded[AUVMPC_NDOF];   /**< B T(c): what the quantized commands produce
                                                     (auvmpc_alloc_commands only; else = tau_achieved) */
} auvmpc_alloc_info_t;

/**
 * The vehicle's layout, the one table of docs/thrusters.md: thrusters 0..3
 * horizontal (front starboard, front port, aft starboard, aft port), 4..7
 * vertical (same order), thrust directions of the horizontal ones at +-45
 * degrees from the x axis. O(1).
 * @param out 8 entries, not NULL.
 */
void auvmpc_alloc_geometry_default(auvmpc_thruster_t out[AUVMPC_ALLOC_NTHR]);

/**
 * The default curve: 120 N forward, 100 N reverse at |c| = 8191, deadband
 * 300 counts. O(1).
 * @param out not NULL.
 */
void auvmpc_thruster_curve_default(auvmpc_thruster_curve_t *out);

/**
 * Check a curve against the ranges documented in auvmpc_thruster_curve_t.
 * @return AUVMPC_OK, AUVMPC_ERR_NULL, AUVMPC_ERR_NONFINITE or AUVMPC_ERR_SETTING. O(1).
 */
auvmpc_err_t auvmpc_thruster_curve_check(const auvmpc_thruster_curve_t *curve);

/**
 * Build an allocator: copy geometry and curve, form B, compute B+ by a
 * Cholesky factorization of B B'.
 * @param a out, not NULL.
 * @param geometry 8 thrusters, or NULL for auvmpc_alloc_geometry_default().
 *        Directions must be finite with norm 1 (within sqrt(eps)).
 * @param curve or NULL for auvmpc_thruster_curve_default().
 * @return AUVMPC_OK; AUVMPC_ERR_NULL (a); AUVMPC_ERR_NONFINITE (NaN/Inf in
 *         the geometry or curve); AUVMPC_ERR_SETTING (a direction is not a
 *         unit vector, the curve is out of range, or the layout cannot
 *         produce all five components of tau: B B' is singular). On error
 *         *a is marked uninitialised.
 * Cost: about 600 flops, once. Memory: *a only.
 */
auvmpc_err_t auvmpc_alloc_init(auvmpc_alloc_t *a, const auvmpc_thruster_t *geometry,
                               const auvmpc_thruster_curve_t *curve);

/**
 * The thrusters' health (docs/thrusters.md, "Failed thrusters"): thruster i
 * makes gain[i] times the thrust of its command (1 healthy, 0 failed, in
 * between weak) plus fixed[i] N that no command changes (a stuck rotor; 0
 * when dead or healthy). The allocation is then f = B_g+ (tau - B fixed)
 * with B_g = B diag(gain) (a failed thruster gets no thrust), its
 * saturation on the remaining thrusters' limits. gain NULL: all 1; fixed
 * NULL: all 0 (the healthy vehicle: the same bits as after init).
 * Cost: about 700 flops (B_g B_g' and its Cholesky factor), within one
 * control step. Memory: none beyond *a.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_STATE (a not initialised);
 *         AUVMPC_ERR_NONFINITE; AUVMPC_ERR_SETTING (a gain outside [0, 1],
 *         or the remaining set cannot produce all five components of tau:
 *         B_g B_g' singular). On error *a is unchanged.
 */
auvmpc_err_t auvmpc_alloc_set_health(auvmpc_alloc_t *a, const auvmpc_real_t gain[AUVMPC_ALLOC_NTHR],
                                     const auvmpc_real_t fixed[AUVMPC_ALLOC_NTHR]);

/**
 * The largest |tau_j| the thrusters (with their health) produce along each
 * component alone, either way: tau_max[j] = max s with B_g+ (s e_j) inside
 * the limits, tau_min[j] = -(the same the other way); the MPC's input
 * bounds after a failure. Cost: 100 flops.
 * @return AUVMPC_OK, AUVMPC_ERR_NULL, AUVMPC_ERR_STATE.
 */
auvmpc_err_t auvmpc_alloc_tau_limits(const auvmpc_alloc_t *a, auvmpc_real_t tau_min[AUVMPC_NDOF],
                                     auvmpc_real_t tau_max[AUVMPC_NDOF]);

/**
 * Allocate tau to thrusts: f = lambda B+ tau with the largest lambda in
 * [0, 1] that keeps every f_i in [-thrust_rev_max, thrust_fwd_max].
 * @param a initialised allocator.
 * @param tau [X Y Z M N] in N and N m.
 * @param thrust out, 8 thrusts in N.
 * @param info out, may be NULL.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_STATE (a not initialised);
 *         AUVMPC_ERR_NONFINITE (NaN/Inf in tau). On any error with thrust
 *         not NULL, thrust is set to 0 (thrusters stop) and info, if given,
 *         reports scale 0.
 * Cost: 80 flops. Memory: none.
 */
auvmpc_err_t auvmpc_alloc_thrusts(const auvmpc_alloc_t *a, const auvmpc_real_t tau[AUVMPC_NDOF],
                                  auvmpc_real_t thrust[AUVMPC_ALLOC_NTHR], auvmpc_alloc_info_t *info);

/**
 * The whole chain of one control step: auvmpc_alloc_thrusts(), then each
 * thrust through the inverse curve and quantized to a RawCommand value.
 * info->tau_commanded is what the quantized commands produce through the
 * curve and B.
 * @param cmd out, 8 commands in [-cmd_max, cmd_max].
 * @param thrust out, 8 thrusts before quantization in N, may be NULL.
 * @return as auvmpc_alloc_thrusts(); on error cmd is set to 0.
 * Cost: about 250 flops (8 square roots). Memory: none.
 */
auvmpc_err_t auvmpc_alloc_commands(const auvmpc_alloc_t *a, const auvmpc_real_t tau[AUVMPC_NDOF],
                                   int16_t cmd[AUVMPC_ALLOC_NTHR], auvmpc_real_t thrust[AUVMPC_ALLOC_NTHR],
                                   auvmpc_alloc_info_t *info);

/**
 * Forces and moments of a set of thrusts: tau = B f (the plant's side).
 * @return AUVMPC_OK, AUVMPC_ERR_NULL, AUVMPC_ERR_STATE, AUVMPC_ERR_NONFINITE
 *         (tau is then set to 0). Cost: 80 flops. Memory: none.
 */
auvmpc_err_t auvmpc_alloc_tau(const auvmpc_alloc_t *a, const auvmpc_real_t thrust[AUVMPC_ALLOC_NTHR],
                              auvmpc_real_t tau[AUVMPC_NDOF]);

/**
 * Thrust of a command (the curve), for real-valued commands so that the
 * inverse can be checked without quantization; |c| > cmd_max is clamped.
 * @param curve valid curve (auvmpc_thruster_curve_check).
 * @param thrust out, N.
 * @return AUVMPC_OK, AUVMPC_ERR_NULL, AUVMPC_ERR_SETTING (bad curve),
 *         AUVMPC_ERR_NONFINITE (cmd; *thrust = 0). O(1).
 */
auvmpc_err_t auvmpc_thruster_thrust(const auvmpc_thruster_curve_t *curve, auvmpc_real_t cmd,
                                    auvmpc_real_t *thrust);

/**
 * Inverse of the curve: the real-valued command of a thrust. Thrust 0 gives
 * 0; a thrust beyond a maximum gives +-cmd_max; any other thrust gives a
 * command outside the deadband, so that thrust(inverse(T)) = T.
 * @return AUVMPC_OK, AUVMPC_ERR_NULL, AUVMPC_ERR_SETTING (bad curve),
 *         AUVMPC_ERR_NONFINITE (thrust; *cmd = 0). O(1), one square root.
 */
auvmpc_err_t auvmpc_thruster_cmd(const auvmpc_thruster_curve_t *curve, auvmpc_real_t thrust,
                                 auvmpc_real_t *cmd);

/**
 * Quantize a real-valued command to a RawCommand element: round to nearest
 * (halves away from zero), clamp to [AUVMPC_CMD_MIN, AUVMPC_CMD_MAX]; NaN
 * gives 0. O(1), never fails.
 */
int16_t auvmpc_thruster_quantize(auvmpc_real_t cmd);

#endif /* AUVMPC_ALLOC_H */
