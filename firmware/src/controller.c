/*
 * The controller's API (mpc.h): init, set_settings, reset, the step and its
 * two halves; the input checks; one loop's QP solve and its safe output
 * (hold, then fall back; docs/mpc.md, "Outputs are safe").
 */
#include "constraints.h"
#include "inner_model.h"
#include "realmath.h"
#include "mpc_internal.h"

/* ------------------------------------------------------------------ helpers */

bool auvmpc_mpc_all_finite(const auvmpc_real_t *x, int n)
{
    /* v - v is 0 for a finite v and NaN for NaN or +-Inf: one test at the
     * end instead of a classification per entry (IEEE arithmetic). */
    auvmpc_real_t acc0 = 0;
    auvmpc_real_t acc1 = 0;
    const auvmpc_real_t *end = x + n;
    for (; x + 5 <= end; x += 5) {
        acc0 += x[0] - x[0];
        acc1 += x[1] - x[1];
        acc0 += x[2] - x[2];
        acc1 += x[3] - x[3];
        acc0 += x[4] - x[4];
    }
    for (; x < end; ++x) {
        acc0 += x[0] - x[0];
    }
    return acc0 + acc1 == 0;
}

void auvmpc_mpc_copy(auvmpc_real_t *dst, const auvmpc_real_t *src, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        dst[i] = src[i];
    }
}

void auvmpc_mpc_zero(auvmpc_real_t *dst, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        dst[i] = 0;
    }
}

/* ------------------------------------------------------------- lifecycle */

static void auvmpc_mpc_build_cache(auvmpc_controller_t *ctl)
{
    auvmpc_real_t m[N * N];
    int d;
    auvmpc_model_m(&ctl->vehicle, m);
    for (d = 0; d < N; ++d) {
        ctl->cache.minv[d] = 1 / m[d * N + d];
    }
    auvmpc_mpc_inner_model_cache(ctl);
    auvmpc_mpc_soft_steps(ctl->settings.outer.np, ctl->settings.outer.n_soft_steps, ctl->cache.soft_steps_outer);
    auvmpc_mpc_soft_steps(ctl->settings.inner.np, ctl->settings.inner.n_soft_steps, ctl->cache.soft_steps_inner);
}

/* What a run accumulates (failure counts, the plan, the current's mean and
 * estimate, the warm starts) back to nothing: init and reset share it. */
static void auvmpc_mpc_clear_run_state(auvmpc_controller_t *ctl)
{
    ctl->n_failed_outer = 0;
    ctl->n_failed_inner = 0;
    ctl->plan_valid = false;
    auvmpc_mpc_zero(ctl->current_mean, 3);
    ctl->n_current = 0;
    auvmpc_mpc_zero(ctl->current_est, 3);
    ctl->est_have = false;
    ctl->n_warm_outer = 0;
    ctl->n_warm_inner = 0;
}

auvmpc_err_t auvmpc_controller_init(auvmpc_controller_t *ctl, const auvmpc_vehicle_t *vehicle,
                                    const auvmpc_settings_t *settings)
{
    auvmpc_err_t err;
    if (ctl == NULL || vehicle == NULL || settings == NULL) {
        return AUVMPC_ERR_NULL;
    }
    ctl->magic = 0;
    err = auvmpc_vehicle_check(vehicle);
    if (err != AUVMPC_OK) {
        return err;
    }
    err = auvmpc_settings_check(settings);
    if (err != AUVMPC_OK) {
        return err;
    }
    ctl->settings = *settings;
    ctl->vehicle = *vehicle;
    auvmpc_mpc_zero(ctl->nu_prev, N);
    auvmpc_mpc_zero(ctl->tau_prev, N);
    auvmpc_mpc_clear_run_state(ctl);
    auvmpc_mpc_build_cache(ctl);
    {
        int k;
        for (k = 0; k < 2 * AUVMPC_NP_MAX; ++k) {
            ctl->scratch.ref_trig_at[k] = (auvmpc_real_t)NAN; /* no row computed yet */
        }
    }
    ctl->magic = AUVMPC_MPC_MAGIC;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_controller_set_settings(auvmpc_controller_t *ctl, const auvmpc_settings_t *settings)
{
    auvmpc_err_t err;
    if (ctl == NULL || settings == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (ctl->magic != AUVMPC_MPC_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    err = auvmpc_settings_check(settings);
    if (err != AUVMPC_OK) {
        return err;
    }
    ctl->settings = *settings;
    /* The QP structure may have changed: old active sets (and plans) mean nothing. */
    ctl->n_warm_outer = 0;
    ctl->n_warm_inner = 0;
    ctl->plan_valid = false;
    if (ctl->n_current > settings->current_mean_window) {
        ctl->n_current = settings->current_mean_window; /* the mean so far carries on */
    }
    auvmpc_mpc_build_cache(ctl);
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_controller_reset(auvmpc_controller_t *ctl, const auvmpc_real_t nu_prev[AUVMPC_NDOF],
                                     const auvmpc_real_t tau_prev[AUVMPC_NDOF])
{
    if (ctl == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (ctl->magic != AUVMPC_MPC_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    if ((nu_prev != NULL && !auvmpc_mpc_all_finite(nu_prev, N)) ||
        (tau_prev != NULL && !auvmpc_mpc_all_finite(tau_prev, N))) {
        return AUVMPC_ERR_NONFINITE;
    }
    if (nu_prev != NULL) {
        auvmpc_mpc_copy(ctl->nu_prev, nu_prev, N);
    } else {
        auvmpc_mpc_zero(ctl->nu_prev, N);
    }
    if (tau_prev != NULL) {
        auvmpc_mpc_copy(ctl->tau_prev, tau_prev, N);
    } else {
        auvmpc_mpc_zero(ctl->tau_prev, N);
    }
    auvmpc_mpc_clear_run_state(ctl);
    return AUVMPC_OK;
}

/* ------------------------------------------------------------ input check */

auvmpc_err_t auvmpc_mpc_check_input(const auvmpc_controller_t *ctl, const auvmpc_input_t *in)
{
    if (ctl == NULL || in == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (ctl->magic != AUVMPC_MPC_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    if (in->eta_ref == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (!auvmpc_mpc_all_finite(in->eta, N) || !auvmpc_mpc_all_finite(in->nu, N) ||
        (in->current_known && !auvmpc_mpc_all_finite(in->current_ned, 3)) ||
        !auvmpc_mpc_all_finite(in->eta_ref, N * ctl->settings.outer.np)) {
        return AUVMPC_ERR_NONFINITE;
    }
    return AUVMPC_OK;
}


/*
 * Solve the loop's QP in the shared problem and workspace and turn its first
 * increment into the loop's new input. Anything but an optimal solution
 * holds the previous input (clamped into the first step's range), since a
 * dual active-set iterate short of optimality is not primal feasible; after
 * hold_max consecutive failures (*n_failed counts them) the input instead
 * ramps to zero: zero clamped into the first step's range, i.e. at most one
 * increment bound per sample and within the amplitude bounds.
 * plan (nc rows, may be NULL) receives the planned inputs u(k) .. u(k+nc-1).
 */
void auvmpc_mpc_solve_loop(auvmpc_controller_t *ctl, const auvmpc_loop_settings_t *ls,
                           const auvmpc_real_t u_prev[N], auvmpc_real_t cost_const, int16_t *warm, int *n_warm,
                           int *n_failed, auvmpc_real_t u_out[N], auvmpc_real_t *plan, auvmpc_loop_info_t *info)
{
    auvmpc_real_t lo[N];
    auvmpc_real_t hi[N];
    auvmpc_real_t *sol = ctl->scratch.sol;
    const int n_in = ctl->settings.warm_start ? *n_warm : 0;
    const int nz = N * ls->nc;
    /* The warm set keeps an amplitude row by its slot (constraints.h). */
    int16_t slots[2 * N * AUVMPC_NC_MAX];
    int16_t warm_now[AUVMPC_QP_ACTIVE_MAX];
    const int base = 2 * ctl->qp_prob.n + auvmpc_mpc_soft_rows(ls);
    int n_amp = -1; /* the slots, found when a warm or active entry is an amplitude row */
    int n_now;
    auvmpc_err_t err;
    int d;
    int b;

    n_now = auvmpc_mpc_warm_in(ls, u_prev, base, warm, n_in, warm_now, slots, &n_amp);
    err = auvmpc_qp_solve(&ctl->qp_prob, &ctl->settings.qp, n_now > 0 ? warm_now : NULL, n_now, &ctl->qp_work, sol,
                          &ctl->qp_info);
    auvmpc_mpc_first_step_range(ls, u_prev, lo, hi);
    info->status = err == AUVMPC_OK ? ctl->qp_info.status : AUVMPC_QP_NOT_SOLVED;
    info->iterations = err == AUVMPC_OK ? ctl->qp_info.iterations : 0;
    info->n_active = err == AUVMPC_OK ? ctl->qp_info.n_active : 0;
    info->cost = 0;
    info->slack = 0;
    info->held = !(err == AUVMPC_OK && ctl->qp_info.status == AUVMPC_QP_OPTIMAL &&
                   auvmpc_mpc_all_finite(sol, ctl->qp_prob.n));
    info->fallback = false;
    if (!info->held) {
        *n_failed = 0;
    } else if (*n_failed < AUVMPC_MPC_HOLD_MAX + 1) {
        *n_failed += 1;
    }
    info->n_failed = *n_failed;
    if (info->held) {
        if (*n_failed > ctl->settings.hold_max) {
            info->held = false;
            info->fallback = true;
        }
        for (d = 0; d < N; ++d) {
            u_out[d] = auvmpc_mpc_clamp(info->fallback ? 0 : u_prev[d], lo[d], hi[d]);
        }
        if (plan != NULL) {
            for (b = 0; b < ls->nc; ++b) {
                auvmpc_mpc_copy(plan + b * N, u_out, N);
            }
        }
        *n_warm = 0;
        return;
    }
    info->cost = ctl->qp_info.objective + cost_const;
    info->slack = ctl->qp_prob.n > nz ? sol[nz] : AUVMPC_R(0.0);
    for (d = 0; d < N; ++d) {
        u_out[d] = auvmpc_mpc_clamp(u_prev[d] + ls->du_max[d] * sol[d], lo[d], hi[d]);
    }
    if (plan != NULL) {
        auvmpc_mpc_copy(plan, u_out, N);
        for (b = 1; b < ls->nc; ++b) {
            for (d = 0; d < N; ++d) {
                plan[b * N + d] = plan[(b - 1) * N + d] + ls->du_max[d] * sol[b * N + d];
            }
        }
    }
    *n_warm = ctl->qp_info.n_active;
    auvmpc_mpc_warm_out(ls, u_prev, base, ctl->qp_info.active, ctl->qp_info.n_active, warm, slots, &n_amp);
}

static void auvmpc_mpc_info_idle(auvmpc_loop_info_t *info)
{
    info->status = AUVMPC_QP_NOT_SOLVED;
    info->iterations = 0;
    info->cost = 0;
    info->n_active = 0;
    info->slack = 0;
    info->held = false;
    info->fallback = false;
    info->n_failed = 0;
}


auvmpc_err_t auvmpc_controller_step(auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_output_t *out)
{
    auvmpc_output_t res;
    auvmpc_err_t err = auvmpc_mpc_check_input(ctl, in);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (out == NULL) {
        return AUVMPC_ERR_NULL;
    }
    auvmpc_mpc_run_outer(ctl, in, &res);
    auvmpc_mpc_run_inner(ctl, in, &res);
    auvmpc_mpc_copy(ctl->nu_prev, res.nu_cmd, N);
    auvmpc_mpc_copy(ctl->tau_prev, res.tau, N);
    *out = res;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_controller_step_inner(auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_output_t *out)
{
    auvmpc_output_t res;
    auvmpc_err_t err = auvmpc_mpc_check_input(ctl, in);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (out == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (!auvmpc_mpc_all_finite(out->nu_cmd, N)) {
        return AUVMPC_ERR_NONFINITE;
    }
    res = *out;
    auvmpc_mpc_run_inner(ctl, in, &res);
    auvmpc_mpc_copy(ctl->tau_prev, res.tau, N);
    *out = res;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_controller_current(const auvmpc_controller_t *ctl, auvmpc_real_t current_ned[3])
{
    if (ctl == NULL || current_ned == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (ctl->magic != AUVMPC_MPC_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    auvmpc_mpc_copy(current_ned, ctl->current_est, 3);
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_controller_step_outer(auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                          auvmpc_output_t *out)
{
    auvmpc_output_t res;
    auvmpc_err_t err = auvmpc_mpc_check_input(ctl, in);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (out == NULL) {
        return AUVMPC_ERR_NULL;
    }
    auvmpc_mpc_run_outer(ctl, in, &res);
    auvmpc_mpc_zero(res.tau, N);
    auvmpc_mpc_info_idle(&res.inner);
    auvmpc_mpc_copy(ctl->nu_prev, res.nu_cmd, N);
    *out = res;
    return AUVMPC_OK;
}
