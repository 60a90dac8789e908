/*
 * Internal: condensing of one MPC loop into a dense QP, one prediction step
 * at a time (docs/mpc.md, "Condensing by recursion").
 *
 * The caller propagates the current row block Gamma_i of Su (5 x 5 Nc,
 * leading dimension 5 Nc, columns already multiplied by the input scaling)
 * and the free response phi_i = (Sx x)_i over the horizon; after each step it
 * hands them to auvmpc_condense_add_output (and, at the soft steps, to
 * auvmpc_condense_add_soft_rows). Su itself is never stored.
 *
 * QP variables: z = [dU ./ scale; s]: Nc blocks of 5 scaled increments, then
 * one slack s >= 0 when the loop has soft rows. The increment bounds become
 * -1 <= z <= 1.
 */
#ifndef AUVMPC_CONDENSE_H
#define AUVMPC_CONDENSE_H

#include "auvmpc/config.h"
#include "auvmpc/qp.h"

/** State of one condensing pass. */
typedef struct {
    auvmpc_qp_problem_t *prob; /* QP being built */
    int nc;                    /* control horizon */
    int nz;                    /* 5 nc: number of scaled increments */
    bool has_slack;            /* variable nz is the slack */
    auvmpc_real_t cost_const;  /* sum over the horizon of e'Qe for dU = 0 */
} auvmpc_condense_t;

/**
 * Start a QP: n = 5 nc (+1 with a slack), m = 0, H = 2 diag(r .* scale^2)
 * repeated over the Nc blocks, f = 0, increment bounds -1 <= z <= 1, slack
 * bound 0 <= s. Precondition: 1 <= nc <= AUVMPC_NC_MAX. O(n^2).
 */
void auvmpc_condense_begin(auvmpc_condense_t *cd, auvmpc_qp_problem_t *prob, int nc, bool has_slack,
                           const auvmpc_real_t r[AUVMPC_NDOF], const auvmpc_real_t scale[AUVMPC_NDOF]);

/**
 * Add one predicted output y_i = phi + Gamma z with weight diag(q) and
 * reference yref: H += 2 Gamma' Q Gamma (lower triangle), f += 2 Gamma' Q (phi
 * - yref), cost_const += (phi - yref)' Q (phi - yref). Zero entries of Gamma
 * are skipped: at most 5 (5 Nc)(5 Nc + 1)/2 multiply-adds.
 */
void auvmpc_condense_add_output(auvmpc_condense_t *cd, const auvmpc_real_t *gamma,
                                const auvmpc_real_t phi[AUVMPC_NDOF], const auvmpc_real_t yref[AUVMPC_NDOF],
                                const auvmpc_real_t q[AUVMPC_NDOF]);

/**
 * Add the hard amplitude rows u_min <= u_prev + sum_{j<=i} scale .* z_j <= u_max
 * for i = 0..Nc-1 (two rows per DOF and step; a side whose bound has
 * magnitude >= AUVMPC_QP_INF is left out). Each right-hand side is relaxed to
 * what the increment bounds can reach from u_prev, so the rows never make the
 * QP infeasible when u_prev is already outside [u_min, u_max]. Rows are
 * divided by scale (unit coefficients). O(Nc^2) per DOF.
 */
void auvmpc_condense_add_amplitude_rows(auvmpc_condense_t *cd, const auvmpc_real_t u_prev[AUVMPC_NDOF],
                                        const auvmpc_real_t u_min[AUVMPC_NDOF],
                                        const auvmpc_real_t u_max[AUVMPC_NDOF],
                                        const auvmpc_real_t scale[AUVMPC_NDOF]);

/**
 * Add the soft rows y_min - s w <= phi + Gamma z <= y_max + s w of one
 * prediction step, divided by w (w = (y_max - y_min) / 2 when both bounds are
 * finite, else 1) so that the one slack of the loop is dimensionless. Sides
 * with an absent bound (magnitude >= AUVMPC_QP_INF) are left out. Only when
 * has_slack. O(10 * 5 Nc).
 */
void auvmpc_condense_add_soft_rows(auvmpc_condense_t *cd, const auvmpc_real_t *gamma,
                                   const auvmpc_real_t phi[AUVMPC_NDOF], const auvmpc_real_t y_min[AUVMPC_NDOF],
                                   const auvmpc_real_t y_max[AUVMPC_NDOF]);

/**
 * Finish the QP: slack cost soft_l1 s + 1/2 soft_l2 s^2 (when has_slack) and
 * the upper triangle of H mirrored from the lower one. O(n^2).
 */
void auvmpc_condense_finish(auvmpc_condense_t *cd, auvmpc_real_t soft_l1, auvmpc_real_t soft_l2);

/** True when a bound of magnitude v counts as absent (|v| >= AUVMPC_QP_INF). */
bool auvmpc_condense_absent(auvmpc_real_t v);

#endif /* AUVMPC_CONDENSE_H */
