/**
 * @file qp.h
 * @brief Small dense QP solver for a microcontroller: Goldfarb–Idnani dual
 *        active-set method with cheap simple bounds and warm start.
 *
 * Solves
 *
 *     minimise   1/2 x' H x + f' x
 *     subject to lb <= x <= ub          (simple bounds, n of them, optional)
 *                A x <= b               (m general rows)
 *
 * with H symmetric positive definite. The derivation, the iteration bound and
 * the numerical choices are in docs/qp.md.
 *
 * Memory: the caller owns the problem, the workspace and the solution; every
 * array is sized by AUVMPC_QP_NV_MAX and AUVMPC_QP_NC_MAX at compile time.
 * No heap, no I/O. Same input, same bits out.
 *
 * Constraint indexing (used by the active set, warm start and the info struct):
 * index i in [0, n) is the bound x_i >= lb_i, index n + i is x_i <= ub_i, and
 * index 2n + j (j in [0, m)) is general row j.
 */
#ifndef AUVMPC_QP_H
#define AUVMPC_QP_H

#include "auvmpc/config.h"

/** A bound whose magnitude reaches this value (or is infinite) is absent. */
#ifdef AUVMPC_SINGLE_PRECISION
#define AUVMPC_QP_INF 1e30f
#else
#define AUVMPC_QP_INF 1e30
#endif

/** Largest number of constraints that can be active at once. */
#define AUVMPC_QP_ACTIVE_MAX AUVMPC_QP_NV_MAX

/** Total number of constraint indices (bounds and rows). */
#define AUVMPC_QP_NCON_MAX (2 * AUVMPC_QP_NV_MAX + AUVMPC_QP_NC_MAX)

/** Outcome of a solve (valid when auvmpc_qp_solve returned AUVMPC_OK). */
typedef enum {
    AUVMPC_QP_OPTIMAL = 0,     /**< KKT conditions hold within tolerance */
    AUVMPC_QP_ITER_LIMIT = 1,  /**< max_iter reached; x is the last dual-feasible iterate */
    AUVMPC_QP_INFEASIBLE = 2,  /**< the constraints admit no point (dual unbounded) */
    AUVMPC_QP_NOT_CONVEX = 3,  /**< H is not (numerically) positive definite */
    AUVMPC_QP_NOT_SOLVED = 4   /**< not run (only seen in an info struct after an error) */
} auvmpc_qp_status_t;

/**
 * Name of a QP status: "optimal", "iteration_limit", "infeasible",
 * "not_convex", "not_solved"; "unknown" for other values. Static string, O(1).
 */
const char *auvmpc_qp_status_str(auvmpc_qp_status_t status);

/** Solver settings. Obtain defaults with auvmpc_qp_settings_default(). */
typedef struct {
    int max_iter;                 /**< cap on iterations (adds + drops), >= 0; 0 (default): 4*(n+m), at most 1000 */
    auvmpc_real_t primal_tol;     /**< a constraint counts as violated when its slack is below
                                       -primal_tol * (|a| (1 + |x|_inf) + |b|); in (0, 1); default 256 AUVMPC_EPS */
    auvmpc_real_t dual_tol;       /**< warm start: a multiplier below -dual_tol * (1 + |u|_inf) is negative; in (0, 1);
                                       default 256 AUVMPC_EPS */
    auvmpc_real_t pivot_tol;      /**< a constraint whose normal keeps less than pivot_tol of its length outside
                                       the active normals' span is linearly dependent; in (0, 1); default 1024 AUVMPC_EPS */
} auvmpc_qp_settings_t;

/**
 * Default settings for this precision. O(1), no memory.
 * @return settings with max_iter = 0 (automatic) and tolerances that are
 *         multiples of AUVMPC_EPS (so they suit float and double builds).
 */
auvmpc_qp_settings_t auvmpc_qp_settings_default(void);

/**
 * The problem data, row-major, filled by the caller. Only the leading n x n
 * block of H (leading dimension n, i.e. H[i*n + j]) and the first m rows of A
 * (A[j*n + i]) are read.
 */
typedef struct {
    int n;                                              /**< variables, 1..AUVMPC_QP_NV_MAX */
    int m;                                              /**< general rows, 0..AUVMPC_QP_NC_MAX */
    auvmpc_real_t H[AUVMPC_QP_NV_MAX * AUVMPC_QP_NV_MAX]; /**< Hessian, symmetric, only the lower triangle is read */
    auvmpc_real_t f[AUVMPC_QP_NV_MAX];                  /**< linear term */
    auvmpc_real_t lb[AUVMPC_QP_NV_MAX];                 /**< lower bounds (<= -AUVMPC_QP_INF: none) */
    auvmpc_real_t ub[AUVMPC_QP_NV_MAX];                 /**< upper bounds (>= AUVMPC_QP_INF: none) */
    auvmpc_real_t A[AUVMPC_QP_NC_MAX * AUVMPC_QP_NV_MAX]; /**< general rows, row j at A + j*n */
    auvmpc_real_t b[AUVMPC_QP_NC_MAX];                  /**< right-hand sides */
} auvmpc_qp_problem_t;

/** Scratch of the solver. Contents are meaningless between calls. */
typedef struct {
    auvmpc_real_t J[AUVMPC_QP_NV_MAX * AUVMPC_QP_NV_MAX];   /**< L^-T rotated by the active set, row-major, leading dimension n */
    auvmpc_real_t R[AUVMPC_QP_NV_MAX * (AUVMPC_QP_NV_MAX + 1) / 2]; /**< upper triangular factor, packed by columns */
    auvmpc_real_t x[AUVMPC_QP_NV_MAX];      /**< primal iterate (copied to the caller's x at the end) */
    auvmpc_real_t d[AUVMPC_QP_NV_MAX];      /**< J' n_p of the constraint being added */
    auvmpc_real_t z[AUVMPC_QP_NV_MAX];      /**< primal step direction */
    auvmpc_real_t r[AUVMPC_QP_NV_MAX];      /**< dual step direction, then scratch column of R */
    auvmpc_real_t u[AUVMPC_QP_ACTIVE_MAX + 1]; /**< multipliers of the active set (+ the one being added) */
    auvmpc_real_t row_norm[AUVMPC_QP_NC_MAX + 1]; /**< Euclidean norms of the general rows */
    int16_t active[AUVMPC_QP_ACTIVE_MAX + 1];   /**< active constraint indices */
    uint8_t is_active[AUVMPC_QP_NCON_MAX];      /**< 1 when the constraint index is in the active set */
} auvmpc_qp_workspace_t;

/** Result of a solve. */
typedef struct {
    auvmpc_qp_status_t status;  /**< outcome */
    int iterations;             /**< active-set changes (adds + drops, including warm-start drops; not warm_added) */
    int warm_added;             /**< warm-start constraints taken into the initial active set */
    auvmpc_real_t objective;    /**< 1/2 x'Hx + f'x at the returned x */
    int n_active;               /**< size of the final active set */
    int16_t active[AUVMPC_QP_ACTIVE_MAX]; /**< its constraint indices (see file comment), in the order added */
    auvmpc_real_t lambda[AUVMPC_QP_ACTIVE_MAX]; /**< their multipliers, >= 0 */
} auvmpc_qp_info_t;

/**
 * Solve the QP (dual active-set method, docs/qp.md).
 *
 * @param prob      problem data; not modified. Only the lower triangle of H
 *                  and the first m rows of A are read.
 * @param settings  NULL for auvmpc_qp_settings_default().
 * @param warm      constraint indices (see the file comment) to start from as
 *                  the active set, e.g. the previous solve's info.active; may
 *                  be NULL when n_warm is 0. Out-of-range, absent, duplicate
 *                  and linearly dependent entries are skipped; the rest are
 *                  made active as equalities and those with negative
 *                  multipliers dropped. The answer is the cold start's.
 * @param n_warm    number of entries in warm, 0..AUVMPC_QP_ACTIVE_MAX.
 * @param work      scratch, caller-owned; contents on entry do not matter.
 * @param x         out: n entries. Written when the call returns AUVMPC_OK and
 *                  the status is not not_convex: the solution (optimal), the
 *                  last dual-feasible iterate (iteration_limit) or the iterate
 *                  at which infeasibility was detected (infeasible). Untouched
 *                  on error and on not_convex.
 * @param info      out (may be NULL): status, iterations, objective, active
 *                  set and multipliers; always written, status not_solved on error.
 * @return AUVMPC_OK, or AUVMPC_ERR_NULL (prob, work or x NULL; warm NULL with
 *         n_warm > 0), AUVMPC_ERR_DIMENSION (n not in 1..AUVMPC_QP_NV_MAX, m
 *         not in 0..AUVMPC_QP_NC_MAX, n_warm out of range),
 *         AUVMPC_ERR_NONFINITE (NaN/Inf in H, f, A or b; NaN in lb/ub;
 *         infinite bounds are absent bounds), AUVMPC_ERR_SETTING (max_iter < 0
 *         or a tolerance outside (0, 1)).
 *
 * Cost: when the warm set is already optimal and names only bounds on
 * trailing variables (or nothing), n^3/3 flops (the Cholesky factor, by
 * blocks when H is block diagonal up to a permutation) + 2mn (docs/qp.md,
 * section 10); otherwise setup 2n^3/3 flops (Cholesky and L^-T) + 2mn; per
 * iteration at most 2mn + 12n^2 flops (a simple bound's normal costs O(n), a
 * row's O(n^2)); at most max_iter iterations. Memory: *work and *info only,
 * under 400 bytes of stack. Deterministic: the same input gives the same bits.
 */
auvmpc_err_t auvmpc_qp_solve(const auvmpc_qp_problem_t *prob,
                             const auvmpc_qp_settings_t *settings,
                             const int16_t *warm, int n_warm,
                             auvmpc_qp_workspace_t *work,
                             auvmpc_real_t *x,
                             auvmpc_qp_info_t *info);

#endif /* AUVMPC_QP_H */
