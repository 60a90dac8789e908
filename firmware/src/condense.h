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
 * From output Nc on, the input is held: the driver then hands over the
 * 5 x 10 map M_i of a fixed basis instead (auvmpc_condense_tail_*), which
 * costs O(1) per output instead of O((5 Nc)^2).
 *
 * QP variables: z = [dU ./ scale; s]: Nc blocks of 5 scaled increments, then
 * one slack s >= 0 when the loop has soft rows. The increment bounds become
 * -1 <= z <= 1.
 */
#ifndef AUVMPC_CONDENSE_H
#define AUVMPC_CONDENSE_H

#include "auvmpc/config.h"
#include "auvmpc/qp.h"

#include "realmath.h"

/** Entries of the packed lower triangle of a 2N x 2N matrix. */
#define AUVMPC_CONDENSE_TAIL_PACKED (AUVMPC_NDOF * (2 * AUVMPC_NDOF + 1))

/** State of one condensing pass. */
typedef struct {
    auvmpc_qp_problem_t *prob; /* QP being built */
    int nc;                    /* control horizon */
    int nz;                    /* 5 nc: number of scaled increments */
    bool has_slack;            /* variable nz is the slack */
    auvmpc_real_t cost_const;  /* sum over the horizon of e'Qe for dU = 0 */
    /* Tail of the horizon (auvmpc_condense_tail_*): sum of M_i' 2Q_i M_i,
     * 2N x 2N, lower triangle packed by rows, and of M_i' 2Q_i e_i. */
    auvmpc_real_t tail_p[AUVMPC_CONDENSE_TAIL_PACKED];
    auvmpc_real_t tail_f[2 * AUVMPC_NDOF];
} auvmpc_condense_t;

/**
 * Start a QP: n = 5 nc (+1 with a slack), m = 0, H = 2 diag(r .* scale^2)
 * repeated over the Nc blocks, f = 0, increment bounds -1 <= z <= 1, slack
 * bound 0 <= s; cost_const and the tail sums zero. Precondition:
 * 1 <= nc <= AUVMPC_NC_MAX. O(n^2).
 */
void auvmpc_condense_begin(auvmpc_condense_t *cd, auvmpc_qp_problem_t *prob, int nc, bool has_slack,
                           const auvmpc_real_t r[AUVMPC_NDOF], const auvmpc_real_t scale[AUVMPC_NDOF]);

/**
 * Add one predicted output y_i = phi + Gamma z with weight diag(q) and
 * reference yref: H += 2 Gamma' Q Gamma (lower triangle), f += 2 Gamma' Q (phi
 * - yref), cost_const += (phi - yref)' Q (phi - yref). A row block without
 * zeros takes one fused pass over the lower triangle; otherwise zero entries
 * of Gamma are skipped row by row: at most 5 (5 Nc)(5 Nc + 1)/2
 * multiply-adds.
 */
void auvmpc_condense_add_output(auvmpc_condense_t *cd, const auvmpc_real_t *gamma,
                                const auvmpc_real_t phi[AUVMPC_NDOF], const auvmpc_real_t yref[AUVMPC_NDOF],
                                const auvmpc_real_t q[AUVMPC_NDOF]);

/**
 * auvmpc_condense_add_output for a row block with the kinematic J's
 * structure (the outer loop's head): rows 0-2 nonzero only at DOFs
 * {0, 1, 2} of each block, row 3 at DOF 3, row 4 at DOF 4. Only the entries
 * within a block of DOFs are updated, with the same sums as
 * auvmpc_condense_add_output's row-block-with-zeros pass.
 */
void auvmpc_condense_add_output_jblocks(auvmpc_condense_t *cd, const auvmpc_real_t *gamma,
                                        const auvmpc_real_t phi[AUVMPC_NDOF], const auvmpc_real_t yref[AUVMPC_NDOF],
                                        const auvmpc_real_t q[AUVMPC_NDOF]);

/*
 * The tail of the horizon: outputs i > Nc, after the last increment. The
 * input is held there, so every row block is an affine image of one basis
 *     Gamma_i = Phi_i Gamma_Nc + Psi_i E,   E = [I I ... I] (5 x 5 Nc),
 * where Gamma_Nc is the row block of output Nc and Psi_i already carries the
 * input scaling (Phi_Nc = I, Psi_Nc = 0; e.g. Phi_{i+1} = A_i Phi_i,
 * Psi_{i+1} = A_i Psi_i + B_i diag(s)). The driver passes M_i = [Phi_i Psi_i]
 * (5 x 10, row-major, leading dimension 10) instead of Gamma_i; the tail
 * accumulates the 10 x 10 sum of M_i' 2Q_i M_i and the 10-vector of
 * M_i' 2Q_i e_i, and auvmpc_condense_tail_finish maps them through the basis
 * into H and f once. docs/mpc.md, "Condensing", derives it.
 */

/**
 * Add output y_i = phi + M [Gamma_Nc; E] z of the tail with weight diag(q)
 * and reference yref: the tail sums += M' 2Q M (lower), M' 2Q (phi - yref);
 * cost_const += (phi - yref)' Q (phi - yref). Zero entries of M are skipped:
 * at most 5 * 55 multiply-adds, independent of Nc.
 */
void auvmpc_condense_tail_add_output(auvmpc_condense_t *cd, const auvmpc_real_t m[2 * AUVMPC_NDOF * AUVMPC_NDOF],
                                     const auvmpc_real_t phi[AUVMPC_NDOF], const auvmpc_real_t yref[AUVMPC_NDOF],
                                     const auvmpc_real_t q[AUVMPC_NDOF]);

/**
 * auvmpc_condense_tail_add_output for M = [I Psi] (Phi = I: a loop whose
 * state matrix is the identity, the outer loop) with Psi block diagonal like
 * the kinematic J: blocks {0, 1, 2}, {3}, {4}. Only those blocks of Psi, the
 * right half of m, are read (the rest is taken as zero). Same sums to
 * rounding; 30 multiply-adds.
 */
void auvmpc_condense_tail_add_output_unit(auvmpc_condense_t *cd, const auvmpc_real_t m[2 * AUVMPC_NDOF * AUVMPC_NDOF],
                                          const auvmpc_real_t phi[AUVMPC_NDOF],
                                          const auvmpc_real_t yref[AUVMPC_NDOF], const auvmpc_real_t q[AUVMPC_NDOF]);

/**
 * Add the tail's sums to the QP through the basis: H += G' P G (lower
 * triangle), f += G' p with G = [Gamma_Nc; E]. Call once, after the last
 * output, when the tail had any (nothing to add otherwise: the sums are
 * zero). O(5 Nc (50 + 5 (5 Nc + 1) / 2)) multiply-adds.
 */
void auvmpc_condense_tail_finish(auvmpc_condense_t *cd, const auvmpc_real_t *gamma_nc);

/**
 * auvmpc_condense_tail_finish for the sums of auvmpc_condense_tail_add_output_unit
 * (P11 = sum 2Q diagonal; P21, P22 and gamma_nc with J's blocks {0, 1, 2},
 * {3}, {4}: the outer loop). The zero terms are left out, the others added
 * in the same order: the same H and f. Entries between blocks are not
 * touched (they would get zeros).
 */
void auvmpc_condense_tail_finish_unit(auvmpc_condense_t *cd, const auvmpc_real_t *gamma_nc);

/**
 * Finish the QP: slack cost soft_l1 s + 1/2 soft_l2 s^2 (when has_slack) and
 * the upper triangle of H mirrored from the lower one. O(n^2).
 */
void auvmpc_condense_finish(auvmpc_condense_t *cd, auvmpc_real_t soft_l1, auvmpc_real_t soft_l2);

/** True when a bound of magnitude v counts as absent (|v| >= AUVMPC_QP_INF).
 *  Inline: the soft and amplitude rows ask it per DOF and step. */
static inline bool auvmpc_condense_absent(auvmpc_real_t v)
{
    return AUVMPC_FABSR(v) >= AUVMPC_QP_INF; /* NaN: false, as v >= INF || v <= -INF */
}

#endif /* AUVMPC_CONDENSE_H */
