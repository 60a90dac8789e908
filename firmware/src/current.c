/*
 * The water current (docs/mpc.md, "Current forecast", "Current
 * estimate"): the running mean of the told currents, the estimate of an
 * untold one, and the inner model's one-step prediction it is made from.
 */
#include "inner_model.h"
#include "realmath.h"
#include "mpc_internal.h"


/* The running mean of the told currents with this sample's in: what
 * ctl->current_mean and ctl->n_current become when the step is committed.
 * The first sample of a window sets the mean to that current exactly. */
void auvmpc_mpc_current_mean_next(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                         auvmpc_real_t mean[3], int *n)
{
    int d;
    auvmpc_mpc_copy(mean, ctl->current_mean, 3);
    *n = ctl->n_current;
    if (!in->current_known) {
        return;
    }
    if (*n < ctl->settings.current_mean_window) {
        *n += 1;
    }
    for (d = 0; d < 3; ++d) {
        mean[d] = *n == 1 ? in->current_ned[d] : mean[d] + (in->current_ned[d] - mean[d]) / (auvmpc_real_t)*n;
    }
}

/* Body -> NED for a linear velocity: J1(eta) v, the transpose of
 * auvmpc_model_current_body. */
static void auvmpc_mpc_body_to_ned(const auvmpc_real_t eta[N], const auvmpc_real_t v[3], auvmpc_real_t ned[3])
{
    const auvmpc_real_t st = AUVMPC_SIN(eta[3]);
    const auvmpc_real_t ct = AUVMPC_COS(eta[3]);
    const auvmpc_real_t sp = AUVMPC_SIN(eta[4]);
    const auvmpc_real_t cp = AUVMPC_COS(eta[4]);
    const auvmpc_real_t level = ct * v[0] + st * v[2];
    ned[0] = cp * level - sp * v[1];
    ned[1] = sp * level + cp * v[1];
    ned[2] = -st * v[0] + ct * v[2];
}

/* The current this step's inner loop uses, in est (NED), and whether it is
 * an estimate (true) rather than the told current or none. Told: the told
 * current (which the estimate then carries on from). Not told, gain > 0:
 * the last estimate moved by gain times the current that explains the
 * measured surge, sway and heave's departure from last step's one-step
 * prediction, e = nu - nu_r,pred - J1' c_est ~ (I - A_0) J1' (c - c_est),
 * axis by axis (A_0's linear block is diagonal with Euler, nearly so with
 * Tustin), each component bounded by current_estimate_max. */
bool auvmpc_mpc_current_estimate_next(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                             auvmpc_real_t est[3])
{
    const auvmpc_real_t gain = ctl->settings.current_estimate_gain;
    const auvmpc_real_t cap = ctl->settings.current_estimate_max;
    auvmpc_real_t nuc[N];
    auvmpc_real_t delta[3];
    auvmpc_real_t step[3];
    int d;
    if (in->current_known) {
        auvmpc_mpc_copy(est, in->current_ned, 3);
        return false;
    }
    if (!(gain > 0)) {
        auvmpc_mpc_zero(est, 3); /* what the inner loop then assumes */
        return false;
    }
    auvmpc_mpc_copy(est, ctl->current_est, 3);
    if (!ctl->est_have) {
        return true;
    }
    auvmpc_model_current_body(in->eta, est, nuc);
    for (d = 0; d < 3; ++d) {
        const auvmpc_real_t den = ctl->est.den[d];
        delta[d] = den > AUVMPC_EPS ? (in->nu[d] - ctl->est.phi[d] - nuc[d]) / den : 0;
    }
    auvmpc_mpc_body_to_ned(in->eta, delta, step);
    for (d = 0; d < 3; ++d) {
        est[d] = auvmpc_mpc_clamp(est[d] + gain * step[d], -cap, cap);
    }
    return true;
}


/* For the next step's current estimate: the inner model's one-step
 * prediction of surge, sway and heave under the tau just chosen, nu_r(k+1) =
 * A_0 nu_r(k) + B_0 (tau(k) - g(eta(k))), and 1 - A_0,ii, with A_0, B_0 the
 * model at the measured nu_r(k) (the build's first step; recomputed here so
 * that the inner build's frame, on the step's deepest paths, carries none of
 * it). */
void auvmpc_mpc_one_step(const auvmpc_controller_t *ctl, const auvmpc_input_t *in, const auvmpc_real_t *cur,
                                const auvmpc_real_t tau[N], auvmpc_mpc_pred_t *pred)
{
    auvmpc_real_t nu_c[N];
    auvmpc_real_t nu_r0[N];
    auvmpc_real_t g[N];
    auvmpc_real_t a[N * N];
    auvmpc_real_t bm[N * N];
    auvmpc_real_t x[N];
    auvmpc_real_t cols[N * 3];
    auvmpc_mpc_tustin_lu_t lu;
    const bool euler = !auvmpc_mpc_inner_factored(ctl); /* no P^-1 to apply after A and B */
    int d;
    int k;
    auvmpc_mpc_current_at(cur, in->eta, nu_c);
    for (d = 0; d < N; ++d) {
        nu_r0[d] = in->nu[d] - nu_c[d];
    }
    if (ctl->settings.use_restoring) {
        auvmpc_model_g(&ctl->vehicle, in->eta, g);
    } else {
        auvmpc_mpc_zero(g, N);
    }
    auvmpc_mpc_inner_model(ctl, nu_r0, a, bm, &lu, true);
    for (d = 0; d < N; ++d) {
        auvmpc_real_t acc = 0;
        for (k = 0; k < N; ++k) {
            acc += a[d * N + k] * nu_r0[k] + bm[d * N + k] * (tau[k] - g[k]);
        }
        x[d] = acc;
        for (k = 0; k < 3; ++k) {
            cols[d * 3 + k] = a[d * N + k]; /* A's (or its numerator's) first three columns */
        }
    }
    if (!euler) {
        auvmpc_mpc_tustin_solve(&lu, x, 1, 1);
        auvmpc_mpc_tustin_solve(&lu, cols, 3, 3);
    }
    for (d = 0; d < 3; ++d) {
        pred->phi[d] = x[d];
        pred->den[d] = 1 - cols[d * 3 + d];
    }
}

