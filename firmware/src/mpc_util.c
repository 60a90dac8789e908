/*
 * The controller's leaves (mpc_internal.h): the vector helpers every file of
 * the controller uses and the checks every entry point makes on its inputs.
 * They call nothing of the controller, so the API (controller.c) and the
 * loops (outer.c, inner.c) depend on this file and not on each other.
 */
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
