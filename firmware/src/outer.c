/*
 * The outer (kinematic) loop (docs/mpc.md): its prediction
 * eta(k+i+1) = eta(k+i) + Ts J_i nu condensed into the QP, step by step in
 * named phases, and its run in a controller step.
 */
#include "condense.h"
#include "constraints.h"
#include "mpc_internal.h"

/* Columns of J's structural nonzeros per row: J1 (rows 0-2, columns 0-2,
 * (2,1) is zero) and J2 = diag(1, 1/cos(theta)). */
static const int8_t auvmpc_mpc_j_first[N] = {0, 0, 0, 3, 4};
static const int8_t auvmpc_mpc_j_last[N] = {2, 2, 2, 3, 4};

/* Phase 1, the start: an empty QP (condense_begin), Gamma_0 = 0, the tail
 * basis M = [I 0], the free response phi = eta(k), the last step's weight. */
static void auvmpc_outer_begin(const auvmpc_loop_settings_t *ls, const auvmpc_input_t *in,
                               auvmpc_qp_problem_t *prob, auvmpc_condense_t *cd, auvmpc_real_t *gamma,
                               auvmpc_real_t mtail[2 * N * N], auvmpc_real_t phi[N], auvmpc_real_t q_last[N])
{
    int d;
    auvmpc_condense_begin(cd, prob, ls->nc, auvmpc_mpc_has_slack(ls), ls->r, ls->du_max);
    auvmpc_mpc_zero(gamma, N * N * ls->nc);
    auvmpc_mpc_zero(mtail, 2 * N * N);
    for (d = 0; d < N; ++d) {
        mtail[d * 2 * N + d] = 1;
    }
    auvmpc_mpc_copy(phi, in->eta, N);
    for (d = 0; d < N; ++d) {
        q_last[d] = ls->q[d] + ls->q_terminal[d];
    }
}

/* Phase 2, J_i: J(eta(k)) at i = 0 and in paper mode; else along the
 * linearisation's attitude of step i, from its sines (ref_trig: the
 * reference rows or the RTI rollout; every caller passes them outside paper
 * mode): only J's attitude entries change. */
static void auvmpc_outer_jacobian(const auvmpc_loop_settings_t *ls, const auvmpc_input_t *in,
                                  const auvmpc_real_t *ref_trig, int i, auvmpc_real_t j[N * N])
{
    if (ls->mode != AUVMPC_PRED_PAPER && i > 0) {
        /* j holds J(eta(k)) from i = 0: the attitude's entries only */
        auvmpc_model_j_sc_update(ref_trig + 4 * auvmpc_mpc_ref_index(ls->np, i), j);
    } else if (i == 0) {
        auvmpc_model_j(in->eta, j);
    }
}

/* Phase 2b, the reference-velocity feedforward (settings.outer_feedforward,
 * docs/mpc.md), at step 1: nup_ff = nu(k-1) - v_1, v_1 = J_1^-1 (eta_d(k+2)
 * - eta_d(k+1)) / Ts the reference's body velocity over step 1 (yaw
 * difference wrapped; J1 is a rotation, J1^-1 = J1'). From step 1 on the
 * free response advances by Ts J_i nup_ff, and the reference's own steps are
 * left out of it and of the outputs' reference (they telescope): together
 * Ts J_i (nu(k-1) + w_i) against eta_d(k+i+1), w_i = J_i^-1 (eta_d(k+i+1) -
 * eta_d(k+i)) / Ts - v_1. */
static void auvmpc_outer_feedforward(const auvmpc_input_t *in, auvmpc_real_t ts, const auvmpc_real_t j[N * N],
                                     const auvmpc_real_t nu_prev[N], auvmpc_real_t nup_ff[N])
{
    const auvmpc_real_t *r0 = in->eta_ref;
    const auvmpc_real_t *r1 = in->eta_ref + N;
    const auvmpc_real_t inv_ts = 1 / ts;
    int c;
    for (c = 0; c < 3; ++c) {
        nup_ff[c] = nu_prev[c] - (j[c] * (r1[0] - r0[0]) + j[N + c] * (r1[1] - r0[1]) +
                                  j[2 * N + c] * (r1[2] - r0[2])) * inv_ts;
    }
    /* cppcheck's cross-file check takes j for 25 floats read as doubles
     * (offset 144 of 100 bytes) and for uninitialised (auvmpc_outer_jacobian
     * fills it at every step i >= 1 of this path): a false positive. */
    /* cppcheck-suppress ctuArrayIndex */
    nup_ff[3] = nu_prev[3] - (r1[3] - r0[3]) / j[3 * N + 3] * inv_ts;
    nup_ff[4] = nu_prev[4] - auvmpc_wrap_pi(r1[4] - r0[4]) / j[4 * N + 4] * inv_ts;
}

/* Phase 3, up to output nc: phi += Ts J nu(k-1) and Gamma += Ts J [diag(s)
 * .. diag(s) 0 ..] on its first `blocks` blocks, over J's structural
 * nonzeros only (J1 3 x 3 without its (2,1) zero, J2 diagonal), row by row:
 * the skipped entries added nothing. */
static void auvmpc_outer_head_step(const auvmpc_loop_settings_t *ls, auvmpc_real_t ts, const auvmpc_real_t j[N * N],
                                   const auvmpc_real_t nu_prev[N], int blocks, auvmpc_real_t phi[N],
                                   auvmpc_real_t *gamma)
{
    const int nz = N * ls->nc;
    int r;
    for (r = 0; r < N; ++r) {
        auvmpc_real_t acc = 0;
        int c;
        for (c = auvmpc_mpc_j_first[r]; c <= auvmpc_mpc_j_last[r]; ++c) {
            const auvmpc_real_t tj = ts * j[r * N + c];
            const auvmpc_real_t tjs = tj * ls->du_max[c];
            int b;
            if (r == 2 && c == 1) {
                continue;
            }
            acc += tj * nu_prev[c];
            for (b = 0; b < blocks; ++b) {
                gamma[r * nz + b * N + c] += tjs;
            }
        }
        phi[r] += acc;
    }
}

/* Phase 3, from output nc on (the input held): phi += Ts J nu(k-1) and
 * Psi += Ts J diag(s) in the right half of M = [I Psi], written out, the
 * same sums as the head's. */
static void auvmpc_outer_tail_step(auvmpc_real_t ts, const auvmpc_real_t j[N * N], const auvmpc_real_t nup[N],
                                   const auvmpc_real_t du[N], auvmpc_real_t phi[N], auvmpc_real_t mtail[2 * N * N])
{
#define AUVMPC_OUTER_J1_ROW(r, with1)                         \
    do {                                                      \
        const auvmpc_real_t t0 = ts * j[(r) * N];             \
        const auvmpc_real_t t2 = ts * j[(r) * N + 2];         \
        auvmpc_real_t *ps = mtail + (r) * 2 * N + N;          \
        auvmpc_real_t acc = t0 * nup[0];                      \
        ps[0] += t0 * du[0];                                  \
        if (with1) {                                          \
            const auvmpc_real_t t1 = ts * j[(r) * N + 1];     \
            acc += t1 * nup[1];                               \
            ps[1] += t1 * du[1];                              \
        }                                                     \
        acc += t2 * nup[2];                                   \
        ps[2] += t2 * du[2];                                  \
        phi[r] += acc;                                        \
    } while (0)
    AUVMPC_OUTER_J1_ROW(0, 1);
    AUVMPC_OUTER_J1_ROW(1, 1);
    AUVMPC_OUTER_J1_ROW(2, 0); /* J1's (2,1) is zero */
#undef AUVMPC_OUTER_J1_ROW
    {
        const auvmpc_real_t t3 = ts * j[3 * N + 3];
        const auvmpc_real_t t4 = ts * j[4 * N + 4];
        phi[3] += t3 * nup[3];
        mtail[3 * 2 * N + N + 3] += t3 * du[3];
        phi[4] += t4 * nup[4];
        mtail[4 * 2 * N + N + 4] += t4 * du[4];
    }
}

/* Phase 4, the reference of output i with its yaw unwrapped against the
 * previous one (*psi_prev, from the measured yaw), so that yaw errors are
 * wrapped. */
static void auvmpc_outer_yref(const auvmpc_input_t *in, int i, auvmpc_real_t *psi_prev, auvmpc_real_t yref[N])
{
    const auvmpc_real_t *row = in->eta_ref + i * N;
    yref[0] = row[0];
    yref[1] = row[1];
    yref[2] = row[2];
    yref[3] = row[3];
    yref[4] = *psi_prev + auvmpc_wrap_pi(row[4] - *psi_prev);
    *psi_prev = yref[4];
}

/*
 * Outer prediction, step i = 0..np-1 (docs/mpc.md):
 *   eta(k+i+1) = eta(k+i) + Ts J_i (nu(k-1) + sum_{j <= min(i, nc-1)} dnu_j)
 * J_i = J(eta(k)) (paper) or J(eta_d(k+i)) (ltv, eta_d(k) := eta(k)).
 * Row block of Su: Gamma_{i+1} = Gamma_i + Ts J_i [diag(s) ... diag(s) 0 ...].
 * From output nc on the input is held: Gamma_i = Gamma_nc + Psi_i E with
 * Psi_{i+1} = Psi_i + Ts J_i diag(s), handed to the condensing's tail as
 * M_i = [I Psi_i]. With the feedforward the input of step i >= 1 is
 * nu(k-1) + w_i + the moves (phase 2b). Phases: begin; per step J_i, the
 * feedforward at step 1, the step of Gamma (head)
 * or Psi (tail), the reference, the output and soft rows into the QP; the
 * tail's sums, the amplitude rows, finish.
 */
static void auvmpc_mpc_build_outer(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                   const auvmpc_real_t *ref_trig, auvmpc_qp_problem_t *prob,
                                   auvmpc_real_t *cost_const)
{
    const auvmpc_loop_settings_t *ls = &ctl->settings.outer;
    const auvmpc_real_t ts = ctl->settings.ts;
    auvmpc_real_t gamma[N * N * AUVMPC_NC_MAX];
    auvmpc_real_t mtail[2 * N * N];
    auvmpc_real_t phi[N];
    auvmpc_real_t yref[N];
    auvmpc_real_t yref0[N];
    auvmpc_real_t q_last[N];
    auvmpc_real_t j[N * N];
    auvmpc_real_t nup_ff[N];
    auvmpc_condense_t cd;
    auvmpc_real_t psi_prev = in->eta[4];
    const bool ff = ctl->settings.outer_feedforward && ls->mode != AUVMPC_PRED_PAPER && ls->np > 1;
    int soft_k = 0;
    int i;

    auvmpc_outer_begin(ls, in, prob, &cd, gamma, mtail, phi, q_last);
    for (i = 0; i < ls->np; ++i) {
        const bool tail = i >= ls->nc;
        const bool soft = soft_k < ls->n_soft_steps && ctl->cache.soft_steps_outer[soft_k] == i + 1;
        const auvmpc_real_t *q = i == ls->np - 1 ? q_last : ls->q;
        const auvmpc_real_t *nup = ff && i > 0 ? nup_ff : ctl->nu_prev;
        auvmpc_outer_jacobian(ls, in, ref_trig, i, j);
        if (ff && i == 1) {
            auvmpc_outer_feedforward(in, ts, j, ctl->nu_prev, nup_ff);
        }
        if (tail) {
            auvmpc_outer_tail_step(ts, j, nup, ls->du_max, phi, mtail);
        } else {
            auvmpc_outer_head_step(ls, ts, j, nup, i + 1, phi, gamma);
        }
        /* With the feedforward every output's error is against the
         * reference's first row (yref0): its steps telescope (phase 2b); the
         * soft rows still need each step's row. */
        if (!ff || i == 0 || ls->n_soft_steps > 0) {
            auvmpc_outer_yref(in, i, &psi_prev, yref);
            if (i == 0) {
                auvmpc_mpc_copy(yref0, yref, N);
            }
        }
        if (tail) {
            auvmpc_condense_tail_add_output_unit(&cd, mtail, phi, ff ? yref0 : yref, q);
        } else {
            auvmpc_condense_add_output_jblocks(&cd, gamma, phi, ff ? yref0 : yref, q);
        }
        if (soft) {
            /* The soft bounds are on the pose itself: the reference's steps back in. */
            auvmpc_real_t pose[N];
            int d;
            for (d = 0; d < N; ++d) {
                pose[d] = ff ? phi[d] + (yref[d] - yref0[d]) : phi[d];
            }
            if (tail) {
                auvmpc_condense_tail_add_soft_rows(&cd, gamma, mtail, pose, ls->y_min, ls->y_max);
            } else {
                auvmpc_condense_add_soft_rows(&cd, gamma, pose, ls->y_min, ls->y_max);
            }
            soft_k += 1;
        }
    }
    if (ls->np > ls->nc) {
        auvmpc_condense_tail_finish_unit(&cd, gamma);
    }
    auvmpc_condense_add_amplitude_rows(&cd, ctl->nu_prev, ls->u_min, ls->u_max, ls->du_max);
    auvmpc_condense_finish(&cd, ls->soft_l1, ls->soft_l2);
    *cost_const = cd.cost_const;
}

auvmpc_err_t auvmpc_outer_build_qp(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                   auvmpc_qp_problem_t *prob)
{
    auvmpc_real_t cost_const;
    auvmpc_err_t err = auvmpc_mpc_check_input(ctl, in);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (prob == NULL) {
        return AUVMPC_ERR_NULL;
    }
    {
        /* the attitudes of the real step (auvmpc_mpc_run_outer), computed afresh */
        auvmpc_real_t trig[4 * AUVMPC_NP_MAX];
        const auvmpc_real_t *rt = auvmpc_mpc_lin_trig_fresh(ctl, in, ctl->settings.outer.mode, trig);
        auvmpc_mpc_build_outer(ctl, in, rt, prob, &cost_const);
    }
    return AUVMPC_OK;
}

void auvmpc_mpc_run_outer(auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_output_t *res)
{
    auvmpc_real_t cost_const;
    const auvmpc_real_t *rt;
    if (ctl->settings.outer.mode == AUVMPC_PRED_RTI) {
        auvmpc_mpc_rollout_trig(ctl, in, ctl->scratch.lin_trig);
    }
    rt = auvmpc_mpc_lin_trig(ctl, in, ctl->settings.outer.mode);
    auvmpc_mpc_build_outer(ctl, in, rt, &ctl->qp_prob, &cost_const);
    auvmpc_mpc_solve_loop(ctl, &ctl->settings.outer, ctl->nu_prev, cost_const, ctl->warm_outer,
                          &ctl->n_warm_outer, &ctl->n_failed_outer, res->nu_cmd, ctl->scratch.nu_plan, &res->outer);
    ctl->plan_valid = true;
}
