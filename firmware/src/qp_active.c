/*
 * The QP solver's dual active-set iterations (qp_internal.h; docs/qp.md),
 * Goldfarb-Idnani: from the unconstrained minimiser or the warm start's
 * dual-feasible iterate (qp.c) add the most violated constraint, by partial steps
 * that drop the blocking ones, until none is violated.
 */
#define AUVMPC_LA_DOT_SHARED
#include "qp_internal.h"

#ifdef __OPTIMIZE_SIZE__
/* The size build's one copy of the dot products of the solver's files
 * (linalg.h), here with the loops that call them most. */
#define AUVMPC_LA_DOT_DEF
#include "linalg_dot.h"
#endif

/* Outcome of one attempt to add a constraint. */
typedef enum {
    ADD_DONE = 0,
    ADD_INFEASIBLE = 1,
    ADD_ITER_LIMIT = 2
} add_result_t;

/* ------------------------------------------------------------------------ */
/* Constraints                                                               */

/* n_k' v: O(1) for a bound, O(n) for a row. */
static auvmpc_real_t constraint_dot(const qp_ctx_t *c, int k, const auvmpc_real_t *v)
{
    if (k < c->n) {
        return v[k];
    }
    if (k < 2 * c->n) {
        return -v[k - c->n];
    }
    return -auvmpc_la_dot(c->prob->A + (k - 2 * c->n) * c->n, v, c->n);
}

static auvmpc_real_t slack(const qp_ctx_t *c, int k)
{
    return constraint_dot(c, k, c->w->x) - auvmpc_qp_constraint_b0(c, k);
}

/* ------------------------------------------------------------------------ */
/* Iterations                                                                */

/* Step directions for the constraint with d = J' n_p: primal z = J2 d2 and
 * dual r = R^-1 d1. Returns |d2|^2 = z' n_p. */
static auvmpc_real_t step_directions(qp_ctx_t *c)
{
    auvmpc_qp_workspace_t *w = c->w;
    const int n = c->n;
    const int q = c->q;
    int i;
    for (i = 0; i + 1 < n; i += 2) {
        auvmpc_la_dot2(w->J + i * n + q, w->J + (i + 1) * n + q, w->d + q, n - q, &w->z[i],
                       &w->z[i + 1]);
    }
    if (i < n) {
        w->z[i] = auvmpc_la_dot(w->J + i * n + q, w->d + q, n - q);
    }
    auvmpc_qp_solve_r(c, w->d, w->r);
    return auvmpc_la_dot(w->d + q, w->d + q, n - q);
}

/* Most violated constraint, by slack / |n|, among those not active; -1 when
 * every slack is above -primal_tol * (|n| (1 + |x|_inf) + |b0|). Bounds are
 * O(1) each, rows O(n): O(n + m n) in all. */
static int most_violated(const qp_ctx_t *c)
{
    const auvmpc_qp_workspace_t *w = c->w;
    const auvmpc_qp_problem_t *p = c->prob;
    const int n = c->n;
    const auvmpc_real_t *x = w->x;
    const auvmpc_real_t tol = c->primal_tol;
    auvmpc_real_t xmax = AUVMPC_R(0.0);
    auvmpc_real_t worst = AUVMPC_R(0.0);
    auvmpc_real_t tol_unit;
    int best = -1;
    int k;
    for (k = 0; k < n; ++k) {
        auvmpc_real_t v = AUVMPC_FABS(x[k]);
        if (v > xmax) {
            xmax = v;
        }
    }
    tol_unit = tol * (AUVMPC_R(1.0) + xmax);
    for (k = 0; k < n; ++k) {
        /* lower bound: slack x - lb; upper bound: ub - x */
        if (lb_present(c, k) && !w->is_active[k]) {
            auvmpc_real_t viol = p->lb[k] - x[k];
            if (viol > tol_unit + tol * AUVMPC_FABS(p->lb[k]) && viol > worst) {
                worst = viol;
                best = k;
            }
        }
        if (ub_present(c, k) && !w->is_active[n + k]) {
            auvmpc_real_t viol = x[k] - p->ub[k];
            if (viol > tol_unit + tol * AUVMPC_FABS(p->ub[k]) && viol > worst) {
                worst = viol;
                best = n + k;
            }
        }
    }
    /* Rows two at a time, sharing the loads of x (the same sums as one by
     * one); an active or zero row's product is formed and not used. */
    for (k = 0; k < c->m; k += 2) {
        auvmpc_real_t ax[2];
        int e;
        int rows = (k + 1 < c->m) ? 2 : 1;
        if (rows == 2) {
            auvmpc_la_dot2(p->A + k * n, p->A + (k + 1) * n, x, n, &ax[0], &ax[1]);
        } else {
            ax[0] = auvmpc_la_dot(p->A + k * n, x, n);
        }
        for (e = 0; e < rows; ++e) {
            int row = k + e;
            auvmpc_real_t nrm = w->row_norm[row];
            auvmpc_real_t viol;
            if (w->is_active[2 * n + row] || !(nrm > AUVMPC_R(0.0))) {
                continue;
            }
            viol = ax[e] - p->b[row];
            if (viol > nrm * tol_unit + tol * AUVMPC_FABS(p->b[row]) && viol > worst * nrm) {
                worst = viol / nrm;
                best = 2 * n + row;
            }
        }
    }
    return best;
}

/* Largest dual step before an active multiplier reaches zero: min u_j / r_j
 * over r_j > 0. Returns the position, or -1 when no multiplier limits it. */
static int dual_step_limit(const qp_ctx_t *c, auvmpc_real_t *t1)
{
    const auvmpc_qp_workspace_t *w = c->w;
    int best = -1;
    int j;
    *t1 = AUVMPC_R(0.0);
    for (j = 0; j < c->q; ++j) {
        if (w->r[j] > AUVMPC_R(0.0)) {
            auvmpc_real_t t = w->u[j] / w->r[j];
            if (best < 0 || t < *t1) {
                *t1 = t;
                best = j;
            }
        }
    }
    return best;
}

/* Multipliers after a step t along (-r, 1); rounding must not make one negative. */
static void update_multipliers(qp_ctx_t *c, auvmpc_real_t t)
{
    auvmpc_qp_workspace_t *w = c->w;
    int j;
    for (j = 0; j < c->q; ++j) {
        auvmpc_real_t v = w->u[j] - t * w->r[j];
        w->u[j] = (v > AUVMPC_R(0.0)) ? v : AUVMPC_R(0.0);
    }
    w->u[c->q] += t;
}

/* Steps 2 of Goldfarb-Idnani for the violated constraint p: partial steps
 * (each dropping a blocking constraint) until a full step makes p active. */
static add_result_t add_constraint(qp_ctx_t *c, int p)
{
    auvmpc_qp_workspace_t *w = c->w;
    const int n = c->n;
    w->u[c->q] = AUVMPC_R(0.0);
    for (;;) {
        auvmpc_real_t d_norm2, zn, t1, t2 = AUVMPC_R(0.0), t;
        bool primal_step;
        int block;
        if (c->iter >= c->max_iter) {
            return ADD_ITER_LIMIT;
        }
        c->iter++;
        auvmpc_qp_constraint_jt(c, p, w->d);
        d_norm2 = auvmpc_la_dot(w->d, w->d, n);
        zn = step_directions(c);
        /* |d2| <= pivot_tol |d|: n_p is (numerically) a combination of the
         * active normals, no primal step moves along it. */
        primal_step = c->q < n && zn > c->pivot_tol * c->pivot_tol * d_norm2;
        block = dual_step_limit(c, &t1);
        if (primal_step) {
            t2 = -slack(c, p) / zn;
            if (t2 < AUVMPC_R(0.0)) {
                t2 = AUVMPC_R(0.0);
            }
        }
        if (!primal_step && block < 0) {
            return ADD_INFEASIBLE;
        }
        if (primal_step && (block < 0 || t2 <= t1)) {
            int i;
            t = t2;
            for (i = 0; i < n; ++i) {
                w->x[i] += t * w->z[i];
            }
            update_multipliers(c, t);
            auvmpc_qp_add_to_active(c, p);
            return ADD_DONE;
        }
        t = t1;
        if (primal_step) {
            int i;
            for (i = 0; i < n; ++i) {
                w->x[i] += t * w->z[i];
            }
        }
        update_multipliers(c, t);
        w->u[block] = AUVMPC_R(0.0);
        auvmpc_qp_drop_from_active(c, block);
    }
}

/* A bound that excludes every x (lb = +inf or ub = -inf), or a zero row with
 * b < 0, makes the problem infeasible before any iteration. */
static bool trivially_infeasible(const qp_ctx_t *c)
{
    int i;
    for (i = 0; i < c->n; ++i) {
        if (c->prob->lb[i] >= AUVMPC_QP_INF || c->prob->ub[i] <= -AUVMPC_QP_INF) {
            return true;
        }
    }
    for (i = 0; i < c->m; ++i) {
        if (c->w->row_norm[i] == AUVMPC_R(0.0) &&
            c->prob->b[i] < -c->primal_tol * (AUVMPC_R(1.0) + AUVMPC_FABS(c->prob->b[i]))) {
            return true;
        }
    }
    return false;
}

/* The main loop after the warm start: add the most violated constraint
 * until none is (Goldfarb-Idnani step 1 and 2). */
auvmpc_qp_status_t auvmpc_qp_main_loop(qp_ctx_t *c)
{
    if (trivially_infeasible(c)) {
        return AUVMPC_QP_INFEASIBLE;
    }
    for (;;) {
        add_result_t res;
        int p = most_violated(c);
        if (p < 0) {
            return AUVMPC_QP_OPTIMAL;
        }
        res = add_constraint(c, p);
        if (res == ADD_INFEASIBLE) {
            return AUVMPC_QP_INFEASIBLE;
        }
        if (res == ADD_ITER_LIMIT) {
            return AUVMPC_QP_ITER_LIMIT;
        }
    }
}

/* Whether an active constraint has drifted off its equality by more than
 * most_violated's tolerance. The primal steps x += t z accumulate rounding
 * relative to the iterates they pass, and the first is the unconstrained
 * minimiser, which may be orders of magnitude larger than the optimum
 * (H = 1e-3, f = 115 in float: x0 = -1.15e5, optimum -0.164, error two ulps
 * of x0 = 0.016): the active rows then no longer hold. O(q n). */
static bool active_drifted(const qp_ctx_t *c)
{
    const auvmpc_qp_workspace_t *w = c->w;
    const auvmpc_real_t tol = c->primal_tol;
    auvmpc_real_t xmax = AUVMPC_R(0.0);
    auvmpc_real_t tol_unit;
    int k;
    for (k = 0; k < c->n; ++k) {
        const auvmpc_real_t v = AUVMPC_FABS(w->x[k]);
        if (v > xmax) {
            xmax = v;
        }
    }
    tol_unit = tol * (AUVMPC_R(1.0) + xmax);
    for (k = 0; k < c->q; ++k) {
        const int idx = w->active[k];
        const auvmpc_real_t nrm = (idx < 2 * c->n) ? AUVMPC_R(1.0) : w->row_norm[idx - 2 * c->n];
        const auvmpc_real_t s = slack(c, idx);
        if (!(AUVMPC_FABS(s) <= nrm * tol_unit + tol * AUVMPC_FABS(auvmpc_qp_constraint_b0(c, idx)))) {
            return true;
        }
    }
    return false;
}

auvmpc_qp_status_t auvmpc_qp_refine_optimum(qp_ctx_t *c, auvmpc_qp_status_t status)
{
    int pass, k;
    for (pass = 0; pass < 2 && status == AUVMPC_QP_OPTIMAL && c->q > 0 && active_drifted(c); ++pass) {
        auvmpc_qp_equality_solution(c);
        for (k = 0; k < c->q; ++k) {
            if (!(c->w->u[k] >= AUVMPC_R(0.0))) {
                c->w->u[k] = AUVMPC_R(0.0);
            }
        }
        status = auvmpc_qp_main_loop(c);
    }
    return status;
}
