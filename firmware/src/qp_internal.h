/*
 * Private to the QP solver (qp.c, qp_active.c, qp_factor.c; docs/qp.md):
 * the state of one solve and what its files share.
 *
 *   qp.c         the API, the input checks, the fast paths that skip the
 *                factor J = L^-T (a warm set of simple bounds, a
 *                block-diagonal H), the warm start, the solve's phases
 *   qp_active.c  the dual active-set iterations (Goldfarb-Idnani: the most
 *                violated constraint, the partial and full steps)
 *   qp_factor.c  the factor J, R of the active set: its updates (add, drop),
 *                the equality-constrained solution
 *
 * Every constraint is n_c' x >= b0_c: lower bound i: n = e_i, b0 = lb_i;
 * upper bound i: n = -e_i, b0 = -ub_i; general row j: n = -A_j, b0 = -b_j.
 */
#ifndef AUVMPC_QP_INTERNAL_H
#define AUVMPC_QP_INTERNAL_H

#include "auvmpc/qp.h"

#include "linalg.h"

/* Offset of column j of the packed upper triangular R. */
#define R_COL(j) (((j) * ((j) + 1)) / 2)

/* Cholesky pivots not above this many AUVMPC_EPS of their own H_jj mean
 * "not convex" (auvmpc_la_cholesky: the test is invariant to scaling). */
#define QP_CHOL_TOL_EPS AUVMPC_R(16.0)

/* The whole state of one solve, on the stack of auvmpc_qp_solve. */
typedef struct {
    const auvmpc_qp_problem_t *prob;
    auvmpc_qp_workspace_t *w;
    int n;
    int m;
    int ncon;      /* 2n + m */
    int q;         /* active constraints */
    int iter;
    int max_iter;
    auvmpc_real_t primal_tol;
    auvmpc_real_t dual_tol;
    auvmpc_real_t pivot_tol;
} qp_ctx_t;

/* Whether lower bound i is present (lb_i > -inf). */
static inline bool lb_present(const qp_ctx_t *c, int i)
{
    return c->prob->lb[i] > -AUVMPC_QP_INF;
}

/* Whether upper bound i is present (ub_i < inf). */
static inline bool ub_present(const qp_ctx_t *c, int i)
{
    return c->prob->ub[i] < AUVMPC_QP_INF;
}

/* ---------------------------------------------------------- qp_factor.c */

/* b0 of constraint k. O(1). */
auvmpc_real_t auvmpc_qp_constraint_b0(const qp_ctx_t *c, int k);

/* d = J' n_k: a row of J for a bound (O(n)), O(n^2) for a general row. */
void auvmpc_qp_constraint_jt(const qp_ctx_t *c, int k, auvmpc_real_t *d);

/* Solve R r = v (q x q, back substitution). */
void auvmpc_qp_solve_r(const qp_ctx_t *c, const auvmpc_real_t *v, auvmpc_real_t *r);

/* Append constraint k, whose d = J' n_k is in w->d, to the active set
 * (rotations of J, a new column of R); u[q] must already be set. */
void auvmpc_qp_add_to_active(qp_ctx_t *c, int k);

/* Remove the active constraint at position pos (rotations restore R's
 * triangle; u shifts with the active set). */
void auvmpc_qp_drop_from_active(qp_ctx_t *c, int pos);

/* The minimiser of the objective on {x : N_A' x = b0_A} and its multipliers
 * into w->x, w->u. O(n^2 + q^2). */
void auvmpc_qp_equality_solution(qp_ctx_t *c);

/* ---------------------------------------------------------- qp_active.c */

/* The iterations after the warm start: add the most violated constraint
 * until none is. */
auvmpc_qp_status_t auvmpc_qp_main_loop(qp_ctx_t *c);

/* After the main loop: when the accumulated primal steps left an active
 * constraint off its equality beyond the primal tolerance (the first iterate
 * far larger than the optimum), recompute the optimum of the final active
 * set from the factors (auvmpc_qp_equality_solution; multipliers rounding
 * below zero set to zero) and resume the main loop, at most twice. Returns
 * the status of the last loop; status unchanged when nothing drifted.
 * O(q n) to check, O(n^2 + q^2) per recomputation. */
auvmpc_qp_status_t auvmpc_qp_refine_optimum(qp_ctx_t *c, auvmpc_qp_status_t status);

#endif /* AUVMPC_QP_INTERNAL_H */
