/*
 * Settings of the controller (mpc.h): the paper's defaults and the project's
 * weights, and the checks against the documented ranges and the
 * compile-time maxima.
 */
#include "constraints.h"
#include "realmath.h"
#include "mpc_internal.h"

/* --------------------------------------------------------------- settings */

static void auvmpc_mpc_loop_common(auvmpc_loop_settings_t *ls)
{
    int d;
    ls->np = 40;
    ls->nc = 4;
    ls->mode = AUVMPC_PRED_LTV;
    for (d = 0; d < N; ++d) {
        ls->q_terminal[d] = 0;
        ls->y_min[d] = -AUVMPC_QP_INF;
        ls->y_max[d] = AUVMPC_QP_INF;
    }
    ls->n_soft_steps = 0;
    ls->soft_l1 = AUVMPC_R(1e3);
    ls->soft_l2 = AUVMPC_R(1.0);
}

void auvmpc_settings_default(auvmpc_settings_t *s)
{
    /* Section 5 of the paper. */
    static const auvmpc_real_t nu_max[N] = {AUVMPC_R(2.0), AUVMPC_R(1.0), AUVMPC_R(1.0), AUVMPC_R(0.05),
                                            AUVMPC_R(0.05)};
    static const auvmpc_real_t dnu_max[N] = {AUVMPC_R(0.2), AUVMPC_R(0.15), AUVMPC_R(0.15), AUVMPC_R(0.05),
                                             AUVMPC_R(0.05)};
    static const auvmpc_real_t tau_max[N] = {AUVMPC_R(200.0), AUVMPC_R(200.0), AUVMPC_R(200.0),
                                             AUVMPC_R(50.0), AUVMPC_R(50.0)};
    static const auvmpc_real_t dtau_max[N] = {AUVMPC_R(50.0), AUVMPC_R(50.0), AUVMPC_R(50.0), AUVMPC_R(10.0),
                                              AUVMPC_R(10.0)};
    static const auvmpc_real_t nur_max[N] = {AUVMPC_R(2.0), AUVMPC_R(1.5), AUVMPC_R(1.5),
                                             AUVMPC_R(0.17453292519943295), AUVMPC_R(0.17453292519943295)};
    /* The project's weights (docs/mpc.md, "Weights"). */
    static const auvmpc_real_t q_outer[N] = {AUVMPC_R(10.0), AUVMPC_R(10.0), AUVMPC_R(10.0), AUVMPC_R(10.0),
                                             AUVMPC_R(10.0)};
    static const auvmpc_real_t r_outer[N] = {AUVMPC_R(1.0), AUVMPC_R(1.0), AUVMPC_R(1.0), AUVMPC_R(1.0),
                                             AUVMPC_R(1.0)};
    static const auvmpc_real_t q_inner[N] = {AUVMPC_R(100.0), AUVMPC_R(100.0), AUVMPC_R(100.0),
                                             AUVMPC_R(1000.0), AUVMPC_R(1000.0)};
    static const auvmpc_real_t r_inner[N] = {AUVMPC_R(1e-4), AUVMPC_R(1e-4), AUVMPC_R(1e-4), AUVMPC_R(1e-3),
                                             AUVMPC_R(1e-3)};
    int d;
    if (s == NULL) {
        return;
    }
    s->ts = AUVMPC_R(0.5);
    auvmpc_mpc_loop_common(&s->outer);
    auvmpc_mpc_loop_common(&s->inner);
    s->outer.mode = AUVMPC_PRED_RTI; /* right far from the reference too (docs/mpc.md) */
    for (d = 0; d < N; ++d) {
        s->outer.q[d] = q_outer[d];
        s->outer.r[d] = r_outer[d];
        s->outer.u_min[d] = -nu_max[d];
        s->outer.u_max[d] = nu_max[d];
        s->outer.du_max[d] = dnu_max[d];
        s->inner.q[d] = q_inner[d];
        s->inner.r[d] = r_inner[d];
        s->inner.u_min[d] = -tau_max[d];
        s->inner.u_max[d] = tau_max[d];
        s->inner.du_max[d] = dtau_max[d];
        s->inner.y_min[d] = -nur_max[d];
        s->inner.y_max[d] = nur_max[d];
    }
    s->inner.n_soft_steps = AUVMPC_SOFT_STEPS_MAX < AUVMPC_MPC_DEFAULT_SOFT_STEPS ? AUVMPC_SOFT_STEPS_MAX
                                                                                  : AUVMPC_MPC_DEFAULT_SOFT_STEPS;
    s->use_restoring = true;
    s->inner_disc = AUVMPC_DISC_TUSTIN; /* stable at every speed (docs/mpc.md) */
    s->outer_feedforward = true;
    s->current_persistence = 1;
    s->current_mean_window = 1;
    s->current_estimate_gain = 0;
    s->current_estimate_max = 1;
    s->warm_start = true;
    s->hold_max = AUVMPC_MPC_DEFAULT_HOLD;
    s->qp = auvmpc_qp_settings_default();
}

/* In [-AUVMPC_QP_INF, AUVMPC_QP_INF] and not NaN: a bound (possibly absent). */
static bool auvmpc_mpc_bound_ok(auvmpc_real_t v)
{
    return AUVMPC_ISFINITE(v) || (v == v && auvmpc_condense_absent(v));
}

static auvmpc_err_t auvmpc_mpc_loop_check(const auvmpc_loop_settings_t *ls, bool outer)
{
    int d;
    /* Non-finite values first: they are data errors whatever the rest says. */
    for (d = 0; d < N; ++d) {
        if (!AUVMPC_ISFINITE(ls->q[d]) || !AUVMPC_ISFINITE(ls->q_terminal[d]) || !AUVMPC_ISFINITE(ls->r[d]) ||
            !AUVMPC_ISFINITE(ls->du_max[d]) || !auvmpc_mpc_bound_ok(ls->u_min[d]) ||
            !auvmpc_mpc_bound_ok(ls->u_max[d]) || !auvmpc_mpc_bound_ok(ls->y_min[d]) ||
            !auvmpc_mpc_bound_ok(ls->y_max[d])) {
            return AUVMPC_ERR_NONFINITE;
        }
    }
    if (!AUVMPC_ISFINITE(ls->soft_l1) || !AUVMPC_ISFINITE(ls->soft_l2)) {
        return AUVMPC_ERR_NONFINITE;
    }
    if (ls->np < 1 || ls->np > AUVMPC_NP_MAX || ls->nc < 1 || ls->nc > AUVMPC_NC_MAX || ls->nc > ls->np) {
        return AUVMPC_ERR_DIMENSION;
    }
    if (ls->n_soft_steps < 0 || ls->n_soft_steps > AUVMPC_SOFT_STEPS_MAX) {
        return AUVMPC_ERR_DIMENSION;
    }
    if (ls->n_soft_steps > ls->np) {
        return AUVMPC_ERR_SETTING;
    }
    if (ls->mode != AUVMPC_PRED_PAPER && ls->mode != AUVMPC_PRED_LTV && !(outer && ls->mode == AUVMPC_PRED_RTI)) {
        return AUVMPC_ERR_SETTING;
    }
    for (d = 0; d < N; ++d) {
        if (!(ls->q[d] > 0) || ls->q_terminal[d] < 0 || !(ls->r[d] > 0)) {
            return AUVMPC_ERR_SETTING;
        }
        if (!(ls->du_max[d] > 0) || auvmpc_condense_absent(ls->du_max[d])) {
            return AUVMPC_ERR_SETTING;
        }
        if (ls->u_min[d] > ls->u_max[d] || ls->y_min[d] > ls->y_max[d]) {
            return AUVMPC_ERR_SETTING;
        }
    }
    if (!(ls->soft_l2 > 0) || ls->soft_l1 < 0 || (ls->n_soft_steps > 0 && !(ls->soft_l1 > 0))) {
        return AUVMPC_ERR_SETTING;
    }
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_settings_check(const auvmpc_settings_t *s)
{
    auvmpc_err_t err;
    if (s == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (!AUVMPC_ISFINITE(s->ts) || !AUVMPC_ISFINITE(s->qp.primal_tol) || !AUVMPC_ISFINITE(s->qp.dual_tol) ||
        !AUVMPC_ISFINITE(s->qp.pivot_tol) || !AUVMPC_ISFINITE(s->current_persistence) ||
        !AUVMPC_ISFINITE(s->current_estimate_gain) || !AUVMPC_ISFINITE(s->current_estimate_max)) {
        return AUVMPC_ERR_NONFINITE;
    }
    err = auvmpc_mpc_loop_check(&s->outer, true);
    if (err != AUVMPC_OK) {
        return err;
    }
    err = auvmpc_mpc_loop_check(&s->inner, false);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (!(s->ts > 0) || s->ts > AUVMPC_MPC_TS_MAX) {
        return AUVMPC_ERR_SETTING;
    }
    if (s->inner_disc != AUVMPC_DISC_EULER && s->inner_disc != AUVMPC_DISC_TUSTIN) {
        return AUVMPC_ERR_SETTING;
    }
    if (s->current_persistence < 0 || s->current_persistence > 1 || s->current_mean_window < 1 ||
        s->current_mean_window > AUVMPC_MPC_CURRENT_WINDOW_MAX) {
        return AUVMPC_ERR_SETTING;
    }
    if (s->current_estimate_gain < 0 || s->current_estimate_gain > 1 || !(s->current_estimate_max > 0) ||
        s->current_estimate_max > AUVMPC_MPC_CURRENT_EST_MAX) {
        return AUVMPC_ERR_SETTING;
    }
    if (s->hold_max < 0 || s->hold_max > AUVMPC_MPC_HOLD_MAX) {
        return AUVMPC_ERR_SETTING;
    }
    if (s->qp.max_iter < 0 || s->qp.primal_tol < 0 || s->qp.dual_tol < 0 || s->qp.pivot_tol < 0) {
        return AUVMPC_ERR_SETTING;
    }
    return AUVMPC_OK;
}

