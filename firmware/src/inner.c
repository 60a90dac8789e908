/*
 * The inner (dynamic) loop (docs/mpc.md): its linear time-varying
 * prediction of nu_r condensed into the QP, step by step in named phases,
 * and its run in a controller step.
 */
#include "condense.h"
#include "constraints.h"
#include "inner_model.h"
#include "mpc_internal.h"

/* auvmpc_mpc_current_at (the NED current cur, NULL: none) at the reference
 * row of step i, from its sines when given; and g there (the restoring term on). */
static void auvmpc_mpc_current_at_ref(const auvmpc_real_t *cur, const auvmpc_input_t *in,
                                      const auvmpc_real_t *ref_trig, int np_outer, int i, auvmpc_real_t *nu_c)
{
    if (cur != NULL && ref_trig != NULL) {
        auvmpc_model_current_body_sc(ref_trig + 4 * auvmpc_mpc_ref_index(np_outer, i), cur, nu_c);
    } else if (cur != NULL) {
        auvmpc_model_current_body(auvmpc_mpc_ref_row(in, np_outer, i), cur, nu_c);
    } else {
        auvmpc_mpc_zero(nu_c, N);
    }
}

static void auvmpc_mpc_g_at_ref(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                const auvmpc_real_t *ref_trig, int np_outer, int i, auvmpc_real_t g[N])
{
    if (ref_trig != NULL) {
        /* auvmpc_model_g: [0 0 0 w_gml sin(theta) 0] */
        g[0] = 0;
        g[1] = 0;
        g[2] = 0;
        g[3] = ctl->vehicle.w_gml * ref_trig[4 * auvmpc_mpc_ref_index(np_outer, i)];
        g[4] = 0;
    } else {
        auvmpc_model_g(&ctl->vehicle, auvmpc_mpc_ref_row(in, np_outer, i), g);
    }
}

/* The state of one inner build, shared by its phases: the condensing, the
 * model of the current step (a, bm, lu), the free response phi, the
 * target of the next output, the current seen in the body frame. */
typedef struct {
    auvmpc_condense_t cd;
    auvmpc_real_t a[N * N];
    auvmpc_real_t bm[N * N];
    auvmpc_mpc_tustin_lu_t lu;
    auvmpc_real_t g[N];
    auvmpc_real_t phi[N];
    auvmpc_real_t nu_c[N];
    auvmpc_real_t target[N];
    auvmpc_real_t q_last[N];
    auvmpc_real_t dev_ned[3];
    auvmpc_real_t decay; /* rho^j */
} auvmpc_inner_pass_t;

/* Phase 1, the start: an empty QP, Gamma_0 = 0, M = [I 0], nu_r(k) less the
 * current at the measured attitude (the free response's start and the
 * paper's target), the model at it (step 0, and every step in paper mode),
 * g at the measured attitude, the forecast's deviation from the mean. */
static void auvmpc_inner_begin(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                               const auvmpc_real_t nu_cmd[N], const auvmpc_real_t *cur,
                               const auvmpc_real_t current_mean[3], bool forecast, auvmpc_real_t *gamma,
                               auvmpc_real_t *mtail, auvmpc_qp_problem_t *prob, auvmpc_inner_pass_t *st)
{
    const auvmpc_loop_settings_t *ls = &ctl->settings.inner;
    auvmpc_real_t nu_r0[N];
    int d;
    auvmpc_condense_begin(&st->cd, prob, ls->nc, auvmpc_mpc_has_slack(ls), ls->r, ls->du_max);
    auvmpc_mpc_zero(gamma, N * N * ls->nc);
    auvmpc_mpc_zero(mtail, 2 * N * N);
    for (d = 0; d < N; ++d) {
        mtail[d * 2 * N + d] = 1;
    }
    auvmpc_mpc_current_at(cur, in->eta, st->nu_c);
    for (d = 0; d < 3; ++d) {
        st->dev_ned[d] = forecast ? cur[d] - current_mean[d] : 0;
    }
    for (d = 0; d < N; ++d) {
        nu_r0[d] = in->nu[d] - st->nu_c[d];
        st->target[d] = nu_cmd[d] - st->nu_c[d]; /* paper: nu_d - nu_c held over the horizon */
        st->q_last[d] = ls->q[d] + ls->q_terminal[d];
    }
    auvmpc_mpc_copy(st->phi, nu_r0, N);
    auvmpc_mpc_inner_model(ctl, nu_r0, st->a, st->bm, &st->lu, true); /* step 0, and every step in paper mode */
    if (ctl->settings.use_restoring) {
        auvmpc_model_g(&ctl->vehicle, in->eta, st->g);
    } else {
        auvmpc_mpc_zero(st->g, N);
    }
    st->decay = 1;
}

/* Phase 2, the free response one step on: phi <- A phi + B (tau(k-1) - g).
 * On the fast kernels (A of Euler's pattern, B's numerator diagonal) over
 * the 13 + 5 structural nonzeros, each sum in the dense loop's order (the
 * terms left out are exact zeros). */
static void auvmpc_inner_free_step(const auvmpc_controller_t *ctl, bool euler, auvmpc_inner_pass_t *st)
{
    const auvmpc_real_t *a = st->a;
    const auvmpc_real_t *bm = st->bm;
    const auvmpc_real_t *tp = ctl->tau_prev;
    const auvmpc_real_t *g = st->g;
    auvmpc_real_t *phi = st->phi;
#ifndef AUVMPC_INNER_FAST_ONLY
    if (ctl->cache.inner_generic) {
        auvmpc_real_t tmp[N];
        auvmpc_real_t held[N];
        int d;
        for (d = 0; d < N; ++d) {
            held[d] = tp[d] - g[d];
        }
        for (d = 0; d < N; ++d) {
            const auvmpc_real_t *bd = bm + d * N;
            const auvmpc_real_t *ad = a + d * N;
            const auvmpc_real_t forcing =
                bd[0] * held[0] + bd[1] * held[1] + bd[2] * held[2] + bd[3] * held[3] + bd[4] * held[4];
            tmp[d] = forcing + ad[0] * phi[0] + ad[1] * phi[1] + ad[2] * phi[2] + ad[3] * phi[3] + ad[4] * phi[4];
        }
        auvmpc_mpc_copy(phi, tmp, N); /* generic: A and B themselves, no P^-1 after */
        return;
    }
#endif
    {
        /* phi in registers, the new one written over it, P^-1 applied in place */
        const auvmpc_real_t p0 = phi[0], p1 = phi[1], p2 = phi[2], p3 = phi[3], p4 = phi[4];
        phi[0] = bm[0] * (tp[0] - g[0]) + a[0] * p0 + a[3] * p3 + a[4] * p4;
        phi[1] = bm[6] * (tp[1] - g[1]) + a[6] * p1 + a[9] * p4;
        phi[2] = bm[12] * (tp[2] - g[2]) + a[12] * p2 + a[13] * p3;
        phi[3] = bm[18] * (tp[3] - g[3]) + a[15] * p0 + a[17] * p2 + a[18] * p3;
        phi[4] = bm[24] * (tp[4] - g[4]) + a[20] * p0 + a[21] * p1 + a[24] * p4;
    }
    if (!euler) {
        auvmpc_mpc_tustin_solve(&st->lu, phi, 1, 1);
    }
}

/* Phase 3, up to output nc: Gamma <- A Gamma + B [diag(s) .. 0] on its first
 * `blocks` blocks. */
static void auvmpc_inner_head_step(const auvmpc_controller_t *ctl, bool euler, int blocks,
                                   const auvmpc_inner_pass_t *st, auvmpc_real_t *gamma)
{
    const auvmpc_loop_settings_t *ls = &ctl->settings.inner;
    const int nz = N * ls->nc;
#ifndef AUVMPC_INNER_FAST_ONLY
    const bool diag = !ctl->cache.inner_generic; /* B's numerator Ts M^-1 is diagonal (the fast kernels' mask) */
#else
    const bool diag = true;
#endif
    int d;
    auvmpc_mpc_left_mul_a(ctl, st->a, gamma, nz, N * blocks);
    for (d = 0; d < N; ++d) {
        int k;
        for (k = diag ? d : 0; k < (diag ? d + 1 : N); ++k) {
            const auvmpc_real_t bs = st->bm[d * N + k] * ls->du_max[k];
            int col;
            if (bs == 0) {
                continue; /* a zero of B adds nothing */
            }
            for (col = 0; col < blocks; ++col) {
                gamma[d * nz + col * N + k] += bs;
            }
        }
    }
    if (!euler) {
        auvmpc_mpc_tustin_solve(&st->lu, gamma, nz, N * blocks);
    }
}

/* Phase 3, from output nc on (the input held): [Phi Psi] <- A [Phi Psi] +
 * [0 B diag(s)], Tustin's in one fused pass. */
static void auvmpc_inner_tail_step(const auvmpc_controller_t *ctl, bool euler, const auvmpc_inner_pass_t *st,
                                   auvmpc_real_t *mtail)
{
    const auvmpc_loop_settings_t *ls = &ctl->settings.inner;
    const auvmpc_real_t *bm = st->bm;
    const auvmpc_real_t *du = ls->du_max;
    if (!euler) {
        auvmpc_real_t bs[N];
        int d;
        for (d = 0; d < N; ++d) {
            bs[d] = bm[d * N + d] * du[d];
        }
        auvmpc_mpc_tustin_tail_step(st->a, &st->lu, bs, mtail);
        return;
    }
#ifndef AUVMPC_INNER_FAST_ONLY
    if (ctl->cache.inner_generic) {
        /* the generic path: a dense A and B */
        int d, k;
        auvmpc_mpc_left_mul_a_dense(st->a, mtail, 2 * N, 2 * N);
        for (d = 0; d < N; ++d) {
            for (k = 0; k < N; ++k) {
                mtail[d * 2 * N + N + k] += bm[d * N + k] * du[k];
            }
        }
        return;
    }
#endif
    auvmpc_mpc_left_mul_a_euler(st->a, mtail, 2 * N, 2 * N);
    /* B's numerator Ts M^-1 (B itself with Euler) is diagonal: Psi's diagonal only */
    mtail[0 * 2 * N + N + 0] += bm[0 * N + 0] * du[0];
    mtail[1 * 2 * N + N + 1] += bm[1 * N + 1] * du[1];
    mtail[2 * 2 * N + N + 2] += bm[2 * N + 2] * du[2];
    mtail[3 * 2 * N + N + 3] += bm[3 * N + 3] * du[3];
    mtail[4 * 2 * N + N + 4] += bm[4 * N + 4] * du[4];
}

/* Phase 4 (LTV), the target of output i+1: the outer plan for k+i (held
 * beyond the outer control horizon), relative to the current seen at the
 * reference attitude of k+i+1; with the forecast, that current is mean +
 * rho^(i+1) dev, i.e. nu_c less w dev with w = 1 - rho^(i+1), and since the
 * ground velocity is continuous nu_r jumps by the forecast's change. */
static void auvmpc_inner_next_target(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                     const auvmpc_real_t nu_cmd[N], const auvmpc_real_t *nu_plan,
                                     const auvmpc_real_t *cur, bool forecast, const auvmpc_real_t *ref_trig, int i,
                                     auvmpc_inner_pass_t *st)
{
    const int np_outer = ctl->settings.outer.np;
    const int nc_outer = ctl->settings.outer.nc;
    const int row = i < nc_outer ? i : nc_outer - 1;
    const auvmpc_real_t *plan = nu_plan != NULL ? nu_plan + row * N : nu_cmd;
    int d;
    auvmpc_mpc_current_at_ref(cur, in, ref_trig, np_outer, i + 1, st->nu_c);
    if (forecast) {
        const auvmpc_real_t w_prev = 1 - st->decay;
        auvmpc_real_t dev[N];
        auvmpc_real_t w;
        st->decay *= ctl->settings.current_persistence;
        w = 1 - st->decay;
        auvmpc_mpc_current_at_ref(st->dev_ned, in, ref_trig, np_outer, i + 1, dev);
        for (d = 0; d < N; ++d) {
            st->nu_c[d] -= w * dev[d];
            st->phi[d] += (w - w_prev) * dev[d];
        }
    }
    for (d = 0; d < N; ++d) {
        st->target[d] = plan[d] - st->nu_c[d];
    }
}

/*
 * Inner prediction, step i = 0..np-1 (docs/mpc.md):
 *   nu_r(k+i+1) = A_i nu_r(k+i) + B_i (tau(k-1) + sum_{j <= min(i,nc-1)} dtau_j - g_i)
 * A_i at the measured nu_r (paper, and ltv at i = 0) or at the planned
 * velocity nu_d(k+i) - nu_c (ltv). Gamma_{i+1} = A_i Gamma_i + B_i [diag(s) .. 0]
 * (A_i, B_i from auvmpc_mpc_inner_model). From output nc on the input is
 * held: Gamma_i = Phi_i Gamma_nc + Psi_i E, M_i = [Phi_i Psi_i] <- A_i M_i +
 * [0 B_i diag(s)] from M_nc = [I 0], handed to the condensing's tail.
 * Phases: begin; per step the model at the target (LTV), the free
 * response, the step of Gamma (head) or M (tail), the next target (LTV),
 * the output and soft rows into the QP; the tail's sums, the amplitude
 * rows, finish.
 */
static void auvmpc_mpc_build_inner(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                   const auvmpc_real_t nu_cmd[N], const auvmpc_real_t *nu_plan,
                                   const auvmpc_real_t *cur, const auvmpc_real_t current_mean[3],
                                   bool allow_forecast, const auvmpc_real_t *ref_trig,
                                   auvmpc_real_t *gamma, auvmpc_real_t *mtail, auvmpc_qp_problem_t *prob,
                                   auvmpc_real_t *cost_const)
{
    const auvmpc_loop_settings_t *ls = &ctl->settings.inner;
    const bool ltv = ls->mode == AUVMPC_PRED_LTV;
    const bool forecast = allow_forecast && ltv && cur != NULL && ctl->settings.current_persistence < 1;
    const bool euler = !auvmpc_mpc_inner_factored(ctl); /* no P^-1 to apply after A and B */
    auvmpc_inner_pass_t st;
    int soft_k = 0;
    int i;

    auvmpc_inner_begin(ctl, in, nu_cmd, cur, current_mean, forecast, gamma, mtail, prob, &st);
    for (i = 0; i < ls->np; ++i) {
        const bool tail = i >= ls->nc;
        const auvmpc_real_t *q = i == ls->np - 1 ? st.q_last : ls->q;
        if (ltv && i > 0) {
            /* Linearise at the velocity planned for k+i, which is also the
             * target of output i (set at the end of the previous pass). */
            auvmpc_mpc_inner_model(ctl, st.target, st.a, st.bm, &st.lu, false);
            if (ctl->settings.use_restoring) {
                auvmpc_mpc_g_at_ref(ctl, in, ref_trig, ctl->settings.outer.np, i, st.g);
            }
        }
        auvmpc_inner_free_step(ctl, euler, &st);
        if (tail) {
            auvmpc_inner_tail_step(ctl, euler, &st, mtail);
        } else {
            auvmpc_inner_head_step(ctl, euler, i + 1, &st, gamma);
        }
        if (ltv) {
            auvmpc_inner_next_target(ctl, in, nu_cmd, nu_plan, cur, forecast, ref_trig, i, &st);
        }
        if (tail) {
            auvmpc_condense_tail_add_output(&st.cd, mtail, st.phi, st.target, q);
        } else {
            auvmpc_condense_add_output(&st.cd, gamma, st.phi, st.target, q);
        }
        if (soft_k < ls->n_soft_steps && ctl->cache.soft_steps_inner[soft_k] == i + 1) {
            if (tail) {
                auvmpc_condense_tail_add_soft_rows(&st.cd, gamma, mtail, st.phi, ls->y_min, ls->y_max);
            } else {
                auvmpc_condense_add_soft_rows(&st.cd, gamma, st.phi, ls->y_min, ls->y_max);
            }
            soft_k += 1;
        }
    }
    if (ls->np > ls->nc) {
        auvmpc_condense_tail_finish(&st.cd, gamma);
    }
    auvmpc_condense_add_amplitude_rows(&st.cd, ctl->tau_prev, ls->u_min, ls->u_max, ls->du_max);
    auvmpc_condense_finish(&st.cd, ls->soft_l1, ls->soft_l2);
    *cost_const = st.cd.cost_const;
}

auvmpc_err_t auvmpc_inner_build_qp(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                   const auvmpc_real_t nu_cmd[AUVMPC_NDOF], const auvmpc_real_t *nu_plan,
                                   auvmpc_qp_problem_t *prob)
{
    auvmpc_real_t cost_const;
    auvmpc_err_t err = auvmpc_mpc_check_input(ctl, in);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (prob == NULL || nu_cmd == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (!auvmpc_mpc_all_finite(nu_cmd, N) ||
        (nu_plan != NULL && !auvmpc_mpc_all_finite(nu_plan, N * ctl->settings.outer.nc))) {
        return AUVMPC_ERR_NONFINITE;
    }
    {
        auvmpc_real_t mean[3];
        auvmpc_real_t est[3];
        int n_mean;
        const bool estimated = auvmpc_mpc_current_estimate_next(ctl, in, est);
        auvmpc_mpc_current_mean_next(ctl, in, mean, &n_mean);
        auvmpc_real_t gamma[N * N * AUVMPC_NC_MAX];
        auvmpc_real_t mtail[2 * N * N];
        auvmpc_real_t trig[4 * AUVMPC_NP_MAX];
        /* the attitudes of the real step (auvmpc_mpc_run_inner), computed afresh */
        const auvmpc_real_t *rt = auvmpc_mpc_lin_trig_fresh(ctl, in, ctl->settings.inner.mode, trig);
        auvmpc_mpc_build_inner(ctl, in, nu_cmd, nu_plan, in->current_known || estimated ? est : NULL, mean,
                               !estimated, rt, gamma, mtail, prob, &cost_const);
    }
    return AUVMPC_OK;
}

/* The inner loop of one sample, tracking res->nu_cmd (and, in LTV mode, the
 * outer loop's plan in the scratch): res->tau and res->inner. */
void auvmpc_mpc_run_inner(auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_output_t *res)
{
    auvmpc_real_t cost_const;
    const auvmpc_real_t *rt = auvmpc_mpc_lin_trig(ctl, in, ctl->settings.inner.mode);
    auvmpc_real_t mean[3];
    auvmpc_real_t est[3];
    int n_mean;
    const bool estimated = auvmpc_mpc_current_estimate_next(ctl, in, est);
    auvmpc_mpc_current_mean_next(ctl, in, mean, &n_mean);
    auvmpc_mpc_build_inner(ctl, in, res->nu_cmd, ctl->scratch.nu_plan, in->current_known || estimated ? est : NULL,
                           mean, !estimated, rt, ctl->scratch.inner_gamma, ctl->scratch.inner_mtail, &ctl->qp_prob,
                           &cost_const);
    auvmpc_mpc_solve_loop(ctl, &ctl->settings.inner, ctl->tau_prev, cost_const, ctl->warm_inner,
                          &ctl->n_warm_inner, &ctl->n_failed_inner, res->tau, NULL, &res->inner);
    auvmpc_mpc_copy(ctl->current_mean, mean, 3);
    ctl->n_current = n_mean;
    auvmpc_mpc_copy(ctl->current_est, est, 3);
    auvmpc_mpc_one_step(ctl, in, in->current_known || estimated ? est : NULL, res->tau, &ctl->est);
    ctl->est_have = true;
}
