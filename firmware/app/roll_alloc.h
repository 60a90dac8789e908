/**
 * @file roll_alloc.h
 * @brief The allocation's roll row (docs/vehicles.md, "Roll: the 6-DOF
 *        plant"): a sixth demand K (roll moment) from a small roll
 *        stabiliser, allocated in the null space of the MPC's five rows.
 *
 * The controllers are 5-DOF (surge, sway, heave, pitch, yaw). On a vehicle
 * that can roll (a preset with six_dof), the thrusters that produce
 * roll (the vertical ones of the BlueROV2 Heavy) hold it near zero:
 *
 *     K = clamp(-kp phi - kd p, -k_max, k_max)
 *
 * on the measured roll phi and roll rate p, latched at each control step
 * (auvmpc_roll_alloc_demand) like the MPC's tau. K is the roll moment of
 * all the thrusters together (the horizontal ones' moment from their depth
 * below the centre of gravity included), so at phi = p = 0 the thrusters
 * put no roll moment on the vehicle.
 *
 * Allocation (auvmpc_roll_alloc_commands): f5 = the core allocation of tau
 * (auvmpc_alloc_thrusts: B_g+ (tau - B fixed), scaled into the thrusters'
 * limits), then
 *
 *     f = f5 + mu v (K - k_g . f5 - k . fixed),   v = P k_g / (k_g' P k_g)
 *
 * with k the thrusters' roll moment per newton ((r x d)_x = y d_z - z d_y),
 * k_g = diag(gain) k, P = I - B_g+ B_g the projector on the null space of
 * the five rows over the remaining thrusters. B_g v = 0, so the roll row
 * does not change what the five rows get. Inside the thrusters' limits f is
 * the minimum-norm solution of the six rows, B6_g f = [tau; K] (f5 is in
 * the row space of B_g and v in that of B6_g). Priorities:
 *
 * - rank: a set with no roll in the null space of its five rows (k_g' P k_g
 *   below AUVMPC_ROLL_AUTHORITY_MIN of |k_g|^2) allocates tau alone; one
 *   with some gets the roll that null space gives (the limit of a weighted
 *   least squares whose roll weight goes to zero): the five MPC rows first;
 * - limits: f = a + lambda b with a = v (K - k . fixed) the roll alone and
 *   b = f5 - v (k_g . f5) the five rows' thrusts with their roll taken out;
 *   lambda the largest in [0, 1] inside the limits (the five rows scaled
 *   down, their direction kept, as the core does), and when a alone is
 *   outside them the roll scaled in with lambda = 0. The roll demand is
 *   small and bounded (k_max), and a heeled vehicle whose vertical thrusters
 *   the MPC saturates (a stuck vertical thruster) rolls over without it.
 *
 * Defaults (the BlueROV2 Heavy: roll inertia with added inertia 0.45 kg m^2,
 * W GM_T 1.31 N m): kp AUVMPC_ROLL_KP_DEFAULT, kd AUVMPC_ROLL_KD_DEFAULT,
 * k_max AUVMPC_ROLL_KMAX_DEFAULT.
 *
 * Memory: one auvmpc_roll_alloc_t (about 20 scalars). Static memory only, no I/O.
 */
#ifndef AUVMPC_ROLL_ALLOC_H
#define AUVMPC_ROLL_ALLOC_H

#include <stdbool.h>

#include "auvmpc/alloc.h"

/** Default roll stiffness of the stabiliser, N m / rad. */
#define AUVMPC_ROLL_KP_DEFAULT 12.0
/** Default roll damping of the stabiliser, N m s / rad. */
#define AUVMPC_ROLL_KD_DEFAULT 3.0
/** Default largest roll moment demanded, N m. */
#define AUVMPC_ROLL_KMAX_DEFAULT 15.0
/** Smallest k_g' P k_g / |k_g|^2 with which a set has roll authority. */
#define AUVMPC_ROLL_AUTHORITY_MIN 1e-3

/** The roll row: geometry, the null-space direction of a unit roll moment, gains, the latched demand. */
typedef struct {
    auvmpc_real_t k_row[AUVMPC_ALLOC_NTHR]; /**< roll moment per newton of each thruster, m */
    auvmpc_real_t v[AUVMPC_ALLOC_NTHR];     /**< thrusts of a unit roll moment in the five rows' null space, N / (N m) */
    auvmpc_real_t k_fixed;                  /**< roll moment of the stuck rotors, N m */
    auvmpc_real_t kp;                       /**< N m / rad, >= 0 */
    auvmpc_real_t kd;                       /**< N m s / rad, >= 0 */
    auvmpc_real_t k_max;                    /**< N m, >= 0 */
    auvmpc_real_t k_demand;                 /**< the latched K, N m */
    auvmpc_real_t k_commanded;              /**< the roll moment of the last commands' thrusts, N m */
    bool enabled;                           /**< the vehicle can roll (not held by the model): the row is used */
    bool authority;                         /**< the remaining set can make roll beside the five rows */
} auvmpc_roll_alloc_t;

/**
 * Disabled, default gains, no demand. O(1).
 * @param r not NULL.
 */
void auvmpc_roll_alloc_init(auvmpc_roll_alloc_t *r);

/**
 * Gains of the stabiliser. O(1).
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_NONFINITE; AUVMPC_ERR_SETTING
 *         (a gain below 0). On error *r is unchanged.
 */
auvmpc_err_t auvmpc_roll_alloc_set_gains(auvmpc_roll_alloc_t *r, auvmpc_real_t kp, auvmpc_real_t kd,
                                         auvmpc_real_t k_max);

/**
 * The roll row of the allocator's geometry and health (after auvmpc_alloc_init
 * or auvmpc_alloc_set_health): k, v, k_fixed, authority; enabled as given.
 * Cost: about 200 flops. Memory: none.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_STATE (a not initialised).
 */
auvmpc_err_t auvmpc_roll_alloc_update(auvmpc_roll_alloc_t *r, const auvmpc_alloc_t *a, bool enabled);

/**
 * Latch the stabiliser's K of the measured roll phi (rad) and roll rate p
 * (rad/s); a non-finite measurement latches 0. O(1).
 * @return the latched K (0 when r is NULL).
 */
auvmpc_real_t auvmpc_roll_alloc_demand(auvmpc_roll_alloc_t *r, auvmpc_real_t phi, auvmpc_real_t p);

/**
 * tau and the latched K to RawCommand values: the roll row of the file
 * comment, then the inverse curve and quantization as auvmpc_alloc_commands.
 * Disabled or without authority: auvmpc_alloc_commands itself (the same
 * bits). info as auvmpc_alloc_commands' (the five rows); r->k_commanded the
 * roll moment of the quantized commands.
 * @return as auvmpc_alloc_commands (AUVMPC_ERR_NULL also for r NULL).
 * Cost: auvmpc_alloc_commands' plus about 60 flops.
 */
auvmpc_err_t auvmpc_roll_alloc_commands(auvmpc_roll_alloc_t *r, const auvmpc_alloc_t *a,
                                        const auvmpc_real_t tau[AUVMPC_NDOF], int16_t cmd[AUVMPC_ALLOC_NTHR],
                                        auvmpc_real_t thrust[AUVMPC_ALLOC_NTHR], auvmpc_alloc_info_t *info);

/**
 * What the thrusters (with their health) produce along each of the five
 * components alone while the roll row holds K = 0 and the stuck rotors'
 * thrust is cancelled: with f0 the thrusts of tau = 0, K = 0 (the remaining
 * set against the stuck ones: -B_g+ B fixed and its roll correction) and
 * p_j the thrusts of a unit tau_j with K = 0 (column j of B_g+ minus v times
 * its roll), tau_max[j] = the largest s with f0 + s p_j inside the limits,
 * tau_min[j] = -(the same the other way); 0 when f0 itself is outside. The
 * MPC's input bounds after a failure on a vehicle with the row; disabled or
 * without authority: auvmpc_alloc_tau_limits. Cost: about 250 flops.
 * @return AUVMPC_OK, AUVMPC_ERR_NULL, AUVMPC_ERR_STATE.
 */
auvmpc_err_t auvmpc_roll_alloc_tau_limits(const auvmpc_roll_alloc_t *r, const auvmpc_alloc_t *a,
                                          auvmpc_real_t tau_min[AUVMPC_NDOF], auvmpc_real_t tau_max[AUVMPC_NDOF]);

#endif /* AUVMPC_ROLL_ALLOC_H */
