/*
 * Private to the core (firmware/src): what the files of the controller share.
 *
 *   settings.c     defaults and checks of auvmpc_settings_t
 *   controller.c   init / set_settings / reset / step API (the top: it
 *                  calls the loops, nothing calls it)
 *   mpc_solve.c    one loop's QP solve and its safe output (hold, fallback),
 *                  called by outer.c and inner.c
 *   mpc_util.c     the vector helpers and the input checks (the leaves)
 *   attitude.c     the attitudes the loops linearise along: the sines of the
 *                  reference rows, the RTI rollout
 *   outer.c        the outer (kinematic) loop: its QP build and run
 *   inner_model.c  the inner model over one sample: Euler, Tustin (inner_model.h)
 *   inner.c        the inner (dynamic) loop: its QP build and run
 *   current.c      the current: running mean, estimate, one-step prediction
 *   constraints.c  soft steps and rows, amplitude rows, the first step's
 *                  range, the warm start's amplitude slots (constraints.h)
 *
 * The math is in docs/mpc.md; the public manual in auvmpc/mpc.h.
 */
#ifndef AUVMPC_MPC_INTERNAL_H
#define AUVMPC_MPC_INTERNAL_H

#include "auvmpc/mpc.h"

#define N AUVMPC_NDOF

#if AUVMPC_NDOF != 5
#error "auvmpc: the controller's kernels are written out for 5 DOF"
#endif

/** Set by auvmpc_controller_init: "AUVM". */
#define AUVMPC_MPC_MAGIC 0x4155564du

/** Largest sample period accepted (s): beyond it the explicit Euler models
 *  of both loops are meaningless for this vehicle. */
#define AUVMPC_MPC_TS_MAX AUVMPC_R(10.0)
/** m/s: the largest current_estimate_max. */
#define AUVMPC_MPC_CURRENT_EST_MAX AUVMPC_R(10.0)
/** Soft steps used by the default settings (the firmware build's maximum). */
#define AUVMPC_MPC_DEFAULT_SOFT_STEPS 8
/** Default hold_max: 4 samples (2 s at the paper's Ts) of a held input. */
#define AUVMPC_MPC_DEFAULT_HOLD 4
/* The Levenberg term of an inner QP (Tustin model) that failed its
 * convexity test, in AUVMPC_EPS of each diagonal entry of H (docs/mpc.md,
 * "The float build: badly scaled and nearly singular Hessians"). */
#define AUVMPC_MPC_LEVENBERG_EPS AUVMPC_R(256.0)

/* ------------------------------------------------------------ helpers */

/** x clamped into [lo, hi]. */
static inline auvmpc_real_t auvmpc_mpc_clamp(auvmpc_real_t x, auvmpc_real_t lo, auvmpc_real_t hi)
{
    if (x < lo) {
        return lo;
    }
    if (x > hi) {
        return hi;
    }
    return x;
}

/** Index of the reference row of prediction step i (1-based), clamped to
 *  the rows given. */
static inline int auvmpc_mpc_ref_index(int np_outer, int i)
{
    int row = i - 1;
    if (row > np_outer - 1) {
        row = np_outer - 1;
    }
    if (row < 0) {
        row = 0;
    }
    return row;
}

/** Reference row of prediction step i (1-based), clamped to the rows given. */
static inline const auvmpc_real_t *auvmpc_mpc_ref_row(const auvmpc_input_t *in, int np_outer, int i)
{
    return in->eta_ref + auvmpc_mpc_ref_index(np_outer, i) * N;
}

/** Whether the n values of x are all finite (one test at the end). mpc_util.c. */
bool auvmpc_mpc_all_finite(const auvmpc_real_t *x, int n);

/** dst[0..n) <- src[0..n). mpc_util.c. */
void auvmpc_mpc_copy(auvmpc_real_t *dst, const auvmpc_real_t *src, int n);

/** dst[0..n) <- 0. mpc_util.c. */
void auvmpc_mpc_zero(auvmpc_real_t *dst, int n);

/** nu_c at attitude eta of the NED current cur (NULL: none, zero). */
static inline void auvmpc_mpc_current_at(const auvmpc_real_t *cur, const auvmpc_real_t *eta, auvmpc_real_t *nu_c)
{
    if (cur != NULL) {
        auvmpc_model_current_body(eta, cur, nu_c);
    } else {
        auvmpc_mpc_zero(nu_c, N);
    }
}

/* --------------------------------------------------------- mpc_util.c */

/** The checks every entry point makes on ctl and in (NULL, state, finite).
 *  Cost: O(N np) comparisons (the reference rows' finiteness); no memory. */
auvmpc_err_t auvmpc_mpc_check_input(const auvmpc_controller_t *ctl, const auvmpc_input_t *in);

/* -------------------------------------------------------- mpc_solve.c */

/**
 * Solve the loop's QP in the shared problem and workspace and turn its first
 * increment into the loop's new input u_out (safe outputs: hold, then fall
 * back; docs/mpc.md, "Outputs are safe"). warm / n_warm: the loop's warm
 * set, in and out; n_failed: its consecutive failures; plan (nc rows, may
 * be NULL) receives the planned inputs u(k) .. u(k+nc-1).
 */
void auvmpc_mpc_solve_loop(auvmpc_controller_t *ctl, const auvmpc_loop_settings_t *ls,
                           const auvmpc_real_t u_prev[N], auvmpc_real_t cost_const, int16_t *warm, int *n_warm,
                           int *n_failed, auvmpc_real_t u_out[N], auvmpc_real_t *plan, auvmpc_loop_info_t *info);

/* --------------------------------------------------------- attitude.c */

/**
 * RTI mode: [sin theta, cos theta, sin psi, cos psi] of the attitude
 * predicted for steps k+1 .. k+np (rows 0 .. np-1) from the measured one
 * under the previous plan shifted by one step (docs/mpc.md, "Prediction
 * modes"), into trig (4 np values).
 */
void auvmpc_mpc_rollout_trig(const auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_real_t *trig);

/**
 * The sines of the attitudes a loop of this mode linearises along: the
 * rollout (outer RTI; scratch.lin_trig, computed by the outer run of this
 * step), the reference rows (LTV; scratch.ref_trig, recomputed for the rows
 * that changed) or NULL (paper: the measurement).
 */
const auvmpc_real_t *auvmpc_mpc_lin_trig(auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                         auvmpc_pred_mode_t mode);

/**
 * The same sines as auvmpc_mpc_lin_trig for a controller that must not
 * change (the test hooks auvmpc_outer_build_qp, auvmpc_inner_build_qp): the
 * rollout or the reference rows' sines computed afresh into trig (4 np
 * values, the same bits as the cached ones), so the hooks build the QP
 * through the path of the real step. Returns trig, or NULL in paper mode.
 */
const auvmpc_real_t *auvmpc_mpc_lin_trig_fresh(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                               auvmpc_pred_mode_t mode, auvmpc_real_t *trig);

/* ------------------------------------------------- outer.c, inner.c */

/** The outer loop of one sample: res->nu_cmd, res->outer, the plan in the
 *  scratch (plan_valid). */
void auvmpc_mpc_run_outer(auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_output_t *res);

/** The inner loop of one sample, tracking res->nu_cmd (and, in LTV mode, the
 *  outer loop's plan in the scratch): res->tau and res->inner; commits the
 *  current's mean, estimate and one-step prediction. */
void auvmpc_mpc_run_inner(auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_output_t *res);

/* ---------------------------------------------------------- current.c */

/** The running mean of the told currents with this sample's in: what
 *  ctl->current_mean and ctl->n_current become when the step is committed. */
void auvmpc_mpc_current_mean_next(const auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_real_t mean[3],
                                  int *n);

/** The current this step's inner loop uses, in est (NED), and whether it is
 *  an estimate (true) rather than the told current or none (docs/mpc.md,
 *  "Current estimate"). */
bool auvmpc_mpc_current_estimate_next(const auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_real_t est[3]);

/** For the next step's estimate: the inner model's one-step prediction of
 *  surge, sway and heave under the tau just chosen, and 1 - A_0,ii, into
 *  *pred; cur: the NED current the inner loop used (NULL: none). */
void auvmpc_mpc_one_step(const auvmpc_controller_t *ctl, const auvmpc_input_t *in, const auvmpc_real_t *cur,
                         const auvmpc_real_t tau[N], auvmpc_mpc_pred_t *pred);

#endif /* AUVMPC_MPC_INTERNAL_H */
