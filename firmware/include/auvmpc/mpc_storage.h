/**
 * @file mpc_storage.h
 * @brief The storage types inside auvmpc_controller_t (mpc.h): public only
 *        so that a caller can allocate the controller statically (its size
 *        is a compile-time constant) and the cffi binding can lay it out.
 *        Not an API: their fields are written and read by the core alone
 *        (firmware/src/mpc_internal.h), and change with it.
 */
#ifndef AUVMPC_MPC_STORAGE_H
#define AUVMPC_MPC_STORAGE_H

#include "auvmpc/config.h"
#include "auvmpc/qp.h"

/** The inner model's one-step prediction of surge, sway and heave, kept for
 *  the current estimate (docs/mpc.md, "Current estimate"). */
typedef struct {
    auvmpc_real_t phi[3];               /**< nu_r(k+1) predicted under the tau chosen at k */
    auvmpc_real_t den[3];               /**< 1 - A_0,ii: velocity change per unit current error */
} auvmpc_mpc_pred_t;

/** Cache: what changes only with settings or the vehicle. */
typedef struct {
    auvmpc_real_t minv[AUVMPC_NDOF];    /**< diagonal of M^-1 */
    auvmpc_real_t minv_full[AUVMPC_NDOF * AUVMPC_NDOF]; /**< M^-1 in full (the generic inner-model path) */
    int32_t inner_generic;              /**< 1: the vehicle's model does not fit the fast kernels' masks */
    int soft_steps_outer[AUVMPC_SOFT_STEPS_MAX]; /**< prediction steps (1-based) with soft bounds */
    int soft_steps_inner[AUVMPC_SOFT_STEPS_MAX];
} auvmpc_mpc_cache_t;

/** Per-step scratch. (The outer condensing's current row block of Su,
 *  5 x 5 Nc, updated in place, its tail basis M = [Phi Psi], 5 x 10, and the
 *  free responses live on the stack of the build functions; the inner loop's
 *  row block and basis live here, because the inner build is the deepest
 *  frame of the step; docs/mpc.md, "Condensing".) */
typedef struct {
    auvmpc_real_t inner_gamma[AUVMPC_NDOF * AUVMPC_NDOF * AUVMPC_NC_MAX]; /**< inner row block of Su */
    auvmpc_real_t inner_mtail[2 * AUVMPC_NDOF * AUVMPC_NDOF];             /**< inner tail basis [Phi Psi] */
    auvmpc_real_t nu_plan[AUVMPC_NDOF * AUVMPC_NC_MAX];             /**< outer loop's planned velocities u(k)..u(k+Nc-1) */
    auvmpc_real_t sol[AUVMPC_QP_NV_MAX];                            /**< QP solution */
    /** [sin theta, cos theta, sin psi, cos psi] of each reference row, computed once per step for
     *  both loops (J along the reference, the current and g at the reference attitude) */
    auvmpc_real_t ref_trig[4 * AUVMPC_NP_MAX];
    /** the (theta, psi) each ref_trig row belongs to (NaN after init): a row whose angles changed is recomputed */
    auvmpc_real_t ref_trig_at[2 * AUVMPC_NP_MAX];
    /** RTI mode: [sin theta, cos theta, sin psi, cos psi] of the attitude predicted for each step
     *  k+1 .. k+Np (the previous plan shifted by one step from the measured attitude), for both loops */
    auvmpc_real_t lin_trig[4 * AUVMPC_NP_MAX];
} auvmpc_mpc_scratch_t;

#endif /* AUVMPC_MPC_STORAGE_H */
