/*
 * The controller's API (mpc.h): init, set_settings, reset, the step and its
 * two halves. The loops are in outer.c and inner.c, one loop's QP solve in
 * mpc_solve.c, the input checks and the vector helpers in mpc_util.c: this
 * file calls them and nothing calls back into it (tools/check_layers.py).
 */
#include "constraints.h"
#include "inner_model.h"
#include "realmath.h"
#include "mpc_internal.h"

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
