/**
 * @file mpc.h
 * @brief The double closed-loop MPC of the paper (section 3): an outer
 *        kinematic MPC (position error -> velocity command) and an inner
 *        dynamic MPC (velocity error -> forces and moments), both in increment
 *        form, both condensed to a dense QP solved by qp.h.
 *
 * Outer loop: x_eta = [eta(k); nu(k-1)], input delta-nu(k),
 *   eta(k+1) = eta(k) + Ts J(eta) nu(k).
 * Inner loop: x_nu = [nu_r(k); tau(k-1)], input delta-tau(k),
 *   nu_r(k+1) = (I - Ts M^-1 (C(nu)+D(nu))) nu_r(k) + Ts M^-1 tau(k).
 * Condensed: Y = Sx x + Su dU, QP min 1/2 dU'H dU + f'dU, H = 2(Su'Q Su + R),
 * f = 2 Su'Q(Sx x - Yd) (docs/mpc.md derives it, with the paper's sign typo
 * in H corrected).
 *
 * Constraints: increment bounds are QP simple bounds (hard); amplitude bounds
 * on the loop's input (nu for the outer loop, tau for the inner) over the Nc
 * steps are general rows (hard); bounds on the predicted output (nu_r for the
 * inner loop, optional for the outer) are soft: one slack variable per loop
 * with an exact L1 penalty, so every QP is feasible.
 *
 * Memory: an auvmpc_controller_t holds everything (settings, the cache of
 * matrices that change only with settings, the per-step scratch, one QP
 * problem and workspace shared by both loops). Its size is
 * sizeof(auvmpc_controller_t), a compile-time constant; see
 * docs/memory.md for the bytes at the paper's sizes.
 */
#ifndef AUVMPC_MPC_H
#define AUVMPC_MPC_H

#include "auvmpc/config.h"
#include "auvmpc/model.h"
#include "auvmpc/qp.h"
#include "auvmpc/mpc_storage.h"

/** Largest auvmpc_settings_t.current_mean_window, samples. */
#define AUVMPC_MPC_CURRENT_WINDOW_MAX 100000

/** Largest auvmpc_settings_t.hold_max, samples. */
#define AUVMPC_MPC_HOLD_MAX 1000

/** How the prediction model varies over the horizon. */
typedef enum {
    AUVMPC_PRED_PAPER = 0, /**< freeze J (outer) and C, D (inner) at the measurement, as the paper does */
    AUVMPC_PRED_LTV = 1,   /**< J along the reference attitude, C, D along the velocity command */
    /** Outer loop only: J along the attitude the vehicle would fly under the
     *  previous step's plan shifted by one step, starting at the measured
     *  attitude (real-time-iteration style; docs/mpc.md, "Prediction modes").
     *  The inner loop (LTV) then takes the current's body frame and g along
     *  the same attitudes. */
    AUVMPC_PRED_RTI = 2
} auvmpc_pred_mode_t;

/** How the inner loop's continuous model M nu_r_dot = tau - (C + D) nu_r - g
 *  is discretised over one sample (docs/mpc.md, "Discretisation"). */
typedef enum {
    /** Explicit Euler, the paper's eq. (32) with Ts in place:
     *  A = I - Ts M^-1 (C+D), B = Ts M^-1. Unstable for this vehicle once the
     *  linearisation surge speed exceeds about 0.9 m/s (docs/mpc.md). */
    AUVMPC_DISC_EULER = 0,
    /** Trapezoidal (Tustin): A = (I + Ts/2 K)^-1 (I - Ts/2 K),
     *  B = (I + Ts/2 K)^-1 Ts M^-1, K = M^-1 (C+D). Stable at every speed. */
    AUVMPC_DISC_TUSTIN = 1
} auvmpc_disc_t;

/** Settings of one loop. All vectors are per degree of freedom. */
typedef struct {
    int np;                                 /**< prediction horizon, 1..AUVMPC_NP_MAX */
    int nc;                                 /**< control horizon, 1..min(np, AUVMPC_NC_MAX) */
    auvmpc_pred_mode_t mode;                /**< prediction mode */
    auvmpc_real_t q[AUVMPC_NDOF];           /**< output error weights (> 0) */
    auvmpc_real_t q_terminal[AUVMPC_NDOF];  /**< extra weight on the last predicted output (>= 0) */
    auvmpc_real_t r[AUVMPC_NDOF];           /**< input increment weights (> 0) */
    auvmpc_real_t u_min[AUVMPC_NDOF];       /**< input amplitude bounds (hard) */
    auvmpc_real_t u_max[AUVMPC_NDOF];
    auvmpc_real_t du_max[AUVMPC_NDOF];      /**< increment bounds |du| <= du_max (hard, > 0) */
    auvmpc_real_t y_min[AUVMPC_NDOF];       /**< predicted output bounds (soft) */
    auvmpc_real_t y_max[AUVMPC_NDOF];
    int n_soft_steps;                       /**< prediction steps carrying the soft bounds, 0..AUVMPC_SOFT_STEPS_MAX (0: none) */
    auvmpc_real_t soft_l1;                  /**< linear (exact) penalty on the slack (> 0 when n_soft_steps > 0) */
    auvmpc_real_t soft_l2;                  /**< quadratic penalty on the slack (> 0) */
} auvmpc_loop_settings_t;

/** Settings of the whole controller. */
typedef struct {
    auvmpc_real_t ts;              /**< sample period, s (> 0) */
    auvmpc_loop_settings_t outer;  /**< kinematic loop: output eta, input nu */
    auvmpc_loop_settings_t inner;  /**< dynamic loop: output nu_r, input tau */
    bool use_restoring;            /**< inner prediction includes g(eta) as a known term */
    auvmpc_disc_t inner_disc;      /**< discretisation of the inner model */
    /** Outer loop, LTV and RTI modes (ignored in paper mode): reference-velocity
     *  feedforward. The outer input is nu(k+i) = nu(k-1) + sum of the moves +
     *  w_i, with w_i the change of the reference's body velocity from
     *  prediction step 1 to step i (w_0 = w_1 = 0), so a held move follows the
     *  reference's velocity profile instead of a constant velocity. Changes
     *  only the free response (H is the same). docs/mpc.md, "Reference-velocity
     *  feedforward". */
    bool outer_feedforward;
    /** Forecast of a told current over the inner horizon (LTV mode): the
     *  current of prediction step j is mean + rho^j (current - mean), with
     *  rho this persistence in [0, 1] and mean the running mean of the told
     *  currents (current_mean_window). 1: the told current is held over the
     *  horizon (the paper's assumption). docs/mpc.md, "Current forecast". */
    auvmpc_real_t current_persistence;
    /** Samples in the running mean the forecast decays to,
     *  1..AUVMPC_MPC_CURRENT_WINDOW_MAX (1: the latest current, i.e. hold). */
    int current_mean_window;
    /** Estimate the current when it is not told (offset-free): each step the
     *  estimate moves by this fraction, in [0, 1], of the current that
     *  explains the measured velocity's departure from the inner model's
     *  one-step prediction (docs/mpc.md, "Current estimate"). 0: off, the
     *  untold current is taken as zero. */
    auvmpc_real_t current_estimate_gain;
    /** Bound on each NED component of the estimate, m/s, in (0, 10]. */
    auvmpc_real_t current_estimate_max;
    bool warm_start;               /**< start each QP from the previous active set */
    /** Degradation (docs/mpc.md, "Outputs are safe"): a loop whose QP fails
     *  holds its previous input for at most this many consecutive samples,
     *  0..AUVMPC_MPC_HOLD_MAX; from the next consecutive failure on it falls
     *  back: its input ramps to zero at its increment bound (outer: the
     *  velocity command, which the inner loop then tracks to a stop; inner:
     *  tau, i.e. thrust off), until a QP is solved again. */
    int hold_max;
    auvmpc_qp_settings_t qp;       /**< QP solver settings (both loops) */
} auvmpc_settings_t;

/** Paper numbers (Ts = 0.5 s, Np = 40, Nc = 4, the section 5 limits), the
 *  project's documented weights, LTV prediction. @param s out, not NULL. */
void auvmpc_settings_default(auvmpc_settings_t *s);

/**
 * Check settings against their documented ranges and the compile-time maxima.
 * @return AUVMPC_OK, AUVMPC_ERR_NULL, AUVMPC_ERR_NONFINITE, AUVMPC_ERR_DIMENSION
 *         (a horizon above its maximum) or AUVMPC_ERR_SETTING.
 */
auvmpc_err_t auvmpc_settings_check(const auvmpc_settings_t *s);

/** Per-step inputs of the controller. */
typedef struct {
    auvmpc_real_t eta[AUVMPC_NDOF];     /**< measured pose */
    auvmpc_real_t nu[AUVMPC_NDOF];      /**< measured body velocity (over ground) */
    bool current_known;                 /**< whether current_ned is valid */
    auvmpc_real_t current_ned[3];       /**< water current in NED, m/s */
    const auvmpc_real_t *eta_ref;       /**< reference eta_d(k+1) .. eta_d(k+np_outer), np_outer rows of 5; yaw is unwrapped against the measurement */
} auvmpc_input_t;

/** Per-loop report of one step. */
typedef struct {
    auvmpc_qp_status_t status;  /**< QP outcome */
    int iterations;             /**< QP iterations */
    auvmpc_real_t cost;         /**< QP objective plus the constant part of the tracking cost */
    int n_active;               /**< active constraints at the solution */
    auvmpc_real_t slack;        /**< soft-constraint slack (0: soft bounds met) */
    bool held;                  /**< the QP failed and the previous input was held (at most hold_max samples in a row) */
    bool fallback;              /**< the QP failed more than hold_max samples in a row: the input ramps to zero */
    int n_failed;               /**< consecutive failed solves up to this one (0: this one was solved) */
} auvmpc_loop_info_t;

/** Outputs of one controller step. */
typedef struct {
    auvmpc_real_t tau[AUVMPC_NDOF];     /**< forces and moments to apply, within the tau bounds */
    auvmpc_real_t nu_cmd[AUVMPC_NDOF];  /**< velocity command of the outer loop (ground frame velocity) */
    auvmpc_loop_info_t outer;
    auvmpc_loop_info_t inner;
} auvmpc_output_t;

/** The controller: settings, state, cache, scratch and QP storage. Caller-owned
 *  (its size is a compile-time constant; the storage types are in
 *  auvmpc/mpc_storage.h, their fields the core's own). */
typedef struct {
    uint32_t magic;                     /**< set by init */
    auvmpc_settings_t settings;
    auvmpc_vehicle_t vehicle;
    auvmpc_real_t nu_prev[AUVMPC_NDOF];   /**< nu(k-1): last velocity command */
    auvmpc_real_t tau_prev[AUVMPC_NDOF];  /**< tau(k-1): last force command */
    int n_failed_outer;                   /**< consecutive failed outer solves (degradation) */
    int n_failed_inner;                   /**< consecutive failed inner solves */
    bool plan_valid;                      /**< scratch.nu_plan holds the last step's outer plan (RTI mode) */
    auvmpc_real_t current_mean[3];        /**< running mean of the told currents, NED, m/s */
    int n_current;                        /**< told currents in the mean, 0..current_mean_window */
    auvmpc_real_t current_est[3];         /**< current estimate (or the last told current), NED, m/s */
    bool est_have;                        /**< est holds a one-step prediction */
    auvmpc_mpc_pred_t est;                /**< the last step's one-step prediction, for the current estimate */
    /** Warm-start active sets (the last optimal solve's), in the encoding of
     *  firmware/src/constraints.h (amplitude rows by slot; docs/mpc.md). */
    int16_t warm_outer[AUVMPC_QP_ACTIVE_MAX];
    int n_warm_outer;
    int16_t warm_inner[AUVMPC_QP_ACTIVE_MAX];
    int n_warm_inner;
    auvmpc_mpc_cache_t cache;
    auvmpc_mpc_scratch_t scratch;
    auvmpc_qp_problem_t qp_prob;
    auvmpc_qp_workspace_t qp_work;
    auvmpc_qp_info_t qp_info;
} auvmpc_controller_t;

/**
 * Initialise a controller: check and copy settings and vehicle, build the
 * cache, zero the state (nu(k-1) = 0, tau(k-1) = 0).
 * @return AUVMPC_OK or the error of auvmpc_settings_check / auvmpc_vehicle_check;
 *         on error *ctl is not usable (step returns AUVMPC_ERR_STATE).
 * Cost: O(1). Memory: none beyond *ctl.
 */
auvmpc_err_t auvmpc_controller_init(auvmpc_controller_t *ctl, const auvmpc_vehicle_t *vehicle,
                                    const auvmpc_settings_t *settings);

/**
 * Replace the settings of an initialised controller (e.g. a parameter set),
 * keeping its state. On error the old settings stay in force.
 * @return as auvmpc_settings_check, or AUVMPC_ERR_STATE.
 */
auvmpc_err_t auvmpc_controller_set_settings(auvmpc_controller_t *ctl, const auvmpc_settings_t *settings);

/**
 * Reset the state: nu(k-1) and tau(k-1) (NULL: zero), forget warm starts.
 * @return AUVMPC_OK, AUVMPC_ERR_STATE, AUVMPC_ERR_NONFINITE.
 */
auvmpc_err_t auvmpc_controller_reset(auvmpc_controller_t *ctl, const auvmpc_real_t nu_prev[AUVMPC_NDOF],
                                     const auvmpc_real_t tau_prev[AUVMPC_NDOF]);

/**
 * Run both loops for one sample.
 *
 * Outer QP -> nu_cmd = nu(k-1) + du(k); inner QP tracking nu_r,d = nu_cmd - nu_c
 * (nu_c from the current when known, else 0) -> tau = tau(k-1) + dtau(k).
 * If a QP does not return optimal, that loop holds its previous input
 * (info.held) for at most settings.hold_max consecutive samples, then falls
 * back (info.fallback): its input ramps to zero at the increment bound until
 * a QP is solved again; the output is always finite and within bounds.
 *
 * @param ctl  initialised controller.
 * @param in   measurement and reference; eta_ref must hold settings.outer.np rows.
 * @param out  out: tau, nu_cmd, per-loop info. Untouched on error.
 * @return AUVMPC_OK, AUVMPC_ERR_NULL, AUVMPC_ERR_STATE, AUVMPC_ERR_NONFINITE
 *         (NaN/Inf in the measurement, current or reference; the state is
 *         left as it was).
 * Cost: two condensings, each O(Nc (5 Nc)^2) for the first Nc outputs plus
 * O(Np) 10 x 10 updates for the held-input tail (docs/mpc.md), and two QP
 * solves. Memory: *ctl only.
 */
auvmpc_err_t auvmpc_controller_step(auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_output_t *out);

/**
 * The water current the inner loop used at the last step (NED, m/s): the told
 * current, the estimate (not told, settings.current_estimate_gain > 0), or
 * zero (not told, no estimate, or no step since init/reset).
 * @param ctl          initialised controller.
 * @param current_ned  out: 3 values.
 * @return AUVMPC_OK, AUVMPC_ERR_NULL or AUVMPC_ERR_STATE.
 */
auvmpc_err_t auvmpc_controller_current(const auvmpc_controller_t *ctl, auvmpc_real_t current_ned[3]);

/**
 * Run the outer (kinematic) loop alone for one sample: nu_cmd and out->outer
 * are written, tau and out->inner are zero and not_solved. This is the
 * velocity planner of the "conventional MPC" baseline, which computes tau by
 * inverse dynamics outside the library. Same errors and cost as one loop of
 * auvmpc_controller_step.
 */
auvmpc_err_t auvmpc_controller_step_outer(auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                          auvmpc_output_t *out);

/**
 * The second half of auvmpc_controller_step(): run the inner loop for the
 * sample whose outer loop auvmpc_controller_step_outer() has just run, so
 * that a caller can time the two loops apart. Tracks out->nu_cmd (and, in
 * LTV mode, the outer loop's plan that step_outer left in ctl's scratch);
 * writes out->tau and out->inner and updates tau(k-1); out->nu_cmd and
 * out->outer are kept. step_outer(ctl, in, out) then step_inner(ctl, in, out)
 * gives bit for bit what auvmpc_controller_step(ctl, in, out) gives.
 * Precondition: nothing else ran on ctl in between (the plan is in ctl).
 * @param out  in: nu_cmd from step_outer; out: the whole step's output.
 * @return as auvmpc_controller_step; AUVMPC_ERR_NONFINITE also for a
 *         non-finite out->nu_cmd. The state is left as it was on error.
 * Cost: one condensing (as in auvmpc_controller_step) and one QP solve.
 * Memory: *ctl only.
 */
auvmpc_err_t auvmpc_controller_step_inner(auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                          auvmpc_output_t *out);

/**
 * Build the outer loop's QP for the current state and input into *prob
 * (the first half of a step; exposed for tests and benchmarks).
 * @return as auvmpc_controller_step.
 */
auvmpc_err_t auvmpc_outer_build_qp(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                   auvmpc_qp_problem_t *prob);

/**
 * Build the inner loop's QP for the current state, input and the velocity
 * command nu_cmd (and, in LTV mode, the planned velocities of the outer loop,
 * nc_outer rows of 5 in nu_plan; NULL: nu_cmd held) into *prob.
 * @return as auvmpc_controller_step.
 */
auvmpc_err_t auvmpc_inner_build_qp(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                   const auvmpc_real_t nu_cmd[AUVMPC_NDOF], const auvmpc_real_t *nu_plan,
                                   auvmpc_qp_problem_t *prob);

#endif /* AUVMPC_MPC_H */
