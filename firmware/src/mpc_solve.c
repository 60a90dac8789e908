/*
 * One loop's QP solve and its safe output (hold, then fall back; docs/mpc.md,
 * "Outputs are safe"), shared by the outer (outer.c) and the inner (inner.c)
 * loop: below both, above the constraints (constraints.c), the QP solver and
 * the helpers (mpc_util.c).
 */
#include "constraints.h"
#include "mpc_internal.h"

/*
 * The QP once more with a Levenberg term, after it was reported not convex:
 * H's diagonal times 1 + 256 eps, which makes a condensed Hessian convex
 * again when its factor failed only by rounding (it is positive definite in
 * exact arithmetic, 2 (Gamma' Q Gamma + R) with R > 0). Relative to each
 * entry, so it acts in every variable's own scale; a negative entry stays
 * negative (still not convex). H is given back as it was built.
 * O(n) besides the solve; n reals of stack.
 */
static auvmpc_err_t auvmpc_mpc_solve_levenberg(auvmpc_controller_t *ctl, const int16_t *warm, int n_warm,
                                               auvmpc_real_t *sol)
{
    auvmpc_qp_problem_t *prob = &ctl->qp_prob;
    const auvmpc_real_t mu = AUVMPC_MPC_LEVENBERG_EPS * AUVMPC_EPS;
    const int n = prob->n;
    auvmpc_real_t diag[AUVMPC_QP_NV_MAX];
    auvmpc_err_t err;
    int i;
    for (i = 0; i < n; ++i) {
        auvmpc_real_t *h = prob->H + i * n + i;
        diag[i] = *h;
        *h += mu * *h;
    }
    err = auvmpc_qp_solve(prob, &ctl->settings.qp, warm, n_warm, &ctl->qp_work, sol, &ctl->qp_info);
    for (i = 0; i < n; ++i) {
        prob->H[i * n + i] = diag[i];
    }
    return err;
}

/*
 * Solve the loop's QP in the shared problem and workspace and turn its first
 * increment into the loop's new input. An inner QP of the Tustin model
 * reported not convex is solved once more with the Levenberg term
 * (auvmpc_mpc_solve_levenberg). Anything but an optimal solution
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
    if (err == AUVMPC_OK && ctl->qp_info.status == AUVMPC_QP_NOT_CONVEX && ls == &ctl->settings.inner &&
        ctl->settings.inner_disc == AUVMPC_DISC_TUSTIN) {
        /* only then: a solve that factored is left bit for bit as it was; and
         * only for the inner loop's stable (Tustin) model: Euler's grows at
         * speed, and a rescued QP plans for a vehicle that does not exist */
        err = auvmpc_mpc_solve_levenberg(ctl, n_now > 0 ? warm_now : NULL, n_now, sol);
    }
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
