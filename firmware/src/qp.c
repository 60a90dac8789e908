/*
 * Dense dual active-set QP solver of the Goldfarb-Idnani family (qp.h).
 *
 * Internally every constraint is written as n_c' x >= b0_c:
 *   lower bound i:   n = e_i,   b0 = lb_i
 *   upper bound i:   n = -e_i,  b0 = -ub_i
 *   general row j:   n = -A_j,  b0 = -b_j
 * and its slack is s_c(x) = n_c' x - b0_c (violated when negative).
 *
 * With H = L L' and J = L^-T, the solver keeps J rotated so that
 * J' N_A = [R; 0] for the active normals N_A (q columns), R upper triangular,
 * packed by columns. J = [J1 J2], J1 the first q columns. The derivation, the
 * iteration bound and the tolerances are in docs/qp.md.
 */
#include "auvmpc/qp.h"

#include "linalg.h"

/* Offset of column j of the packed upper triangular R. */
#define R_COL(j) (((j) * ((j) + 1)) / 2)

/* Default tolerances, in units of the machine epsilon of the build. */
#define QP_PRIMAL_TOL_EPS AUVMPC_R(256.0)
#define QP_DUAL_TOL_EPS AUVMPC_R(256.0)
#define QP_PIVOT_TOL_EPS AUVMPC_R(1024.0)
/* Cholesky pivots below this fraction of max |H_ii| mean "not convex". */
#define QP_CHOL_TOL_EPS AUVMPC_R(16.0)

#define QP_ITER_AUTO_CAP 1000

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

/* Outcome of one attempt to add a constraint. */
typedef enum {
    ADD_DONE = 0,
    ADD_INFEASIBLE = 1,
    ADD_ITER_LIMIT = 2
} add_result_t;

const char *auvmpc_qp_status_str(auvmpc_qp_status_t status)
{
    switch (status) {
    case AUVMPC_QP_OPTIMAL:
        return "optimal";
    case AUVMPC_QP_ITER_LIMIT:
        return "iteration_limit";
    case AUVMPC_QP_INFEASIBLE:
        return "infeasible";
    case AUVMPC_QP_NOT_CONVEX:
        return "not_convex";
    case AUVMPC_QP_NOT_SOLVED:
        return "not_solved";
    default:
        return "unknown";
    }
}

auvmpc_qp_settings_t auvmpc_qp_settings_default(void)
{
    auvmpc_qp_settings_t s;
    s.max_iter = 0;
    s.primal_tol = QP_PRIMAL_TOL_EPS * AUVMPC_EPS;
    s.dual_tol = QP_DUAL_TOL_EPS * AUVMPC_EPS;
    s.pivot_tol = QP_PIVOT_TOL_EPS * AUVMPC_EPS;
    return s;
}

/* ------------------------------------------------------------------------ */
/* Input checks                                                              */

/* v - v is 0 for a finite v and NaN for NaN or +-Inf, so one comparison at
 * the end replaces a branch per entry (IEEE arithmetic; no -ffast-math). */
static bool all_finite(const auvmpc_real_t *v, int count)
{
    auvmpc_real_t s0 = AUVMPC_R(0.0), s1 = AUVMPC_R(0.0);
    int i = 0;
    for (; i + 2 <= count; i += 2) {
        s0 += v[i] - v[i];
        s1 += v[i + 1] - v[i + 1];
    }
    for (; i < count; ++i) {
        s0 += v[i] - v[i];
    }
    return (s0 + s1) == AUVMPC_R(0.0);
}

static bool tol_ok(auvmpc_real_t t)
{
    return AUVMPC_IS_FINITE(t) && t > AUVMPC_R(0.0) && t < AUVMPC_R(1.0);
}

static auvmpc_err_t check_input(const auvmpc_qp_problem_t *prob, const auvmpc_qp_settings_t *set,
                                const int16_t *warm, int n_warm)
{
    int n = prob->n;
    int m = prob->m;
    int i;
    if (n < 1 || n > AUVMPC_QP_NV_MAX || m < 0 || m > AUVMPC_QP_NC_MAX || n_warm < 0 ||
        n_warm > AUVMPC_QP_ACTIVE_MAX) {
        return AUVMPC_ERR_DIMENSION;
    }
    if (n_warm > 0 && warm == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (set->max_iter < 0 || !tol_ok(set->primal_tol) || !tol_ok(set->dual_tol) ||
        !tol_ok(set->pivot_tol)) {
        return AUVMPC_ERR_SETTING;
    }
    /* H is checked as it is copied into the workspace (auvmpc_qp_solve). */
    if (!all_finite(prob->f, n) || !all_finite(prob->b, m)) {
        return AUVMPC_ERR_NONFINITE;
    }
    for (i = 0; i < n; ++i) {
        /* Infinite bounds mean "absent"; NaN is an error. */
        if (prob->lb[i] != prob->lb[i] || prob->ub[i] != prob->ub[i]) {
            return AUVMPC_ERR_NONFINITE;
        }
    }
    return AUVMPC_OK;
}

/* The Euclidean norms of the general rows. They are non-finite exactly when
 * a row holds NaN or Inf, so they check A (AUVMPC_ERR_NONFINITE). */
static auvmpc_err_t row_norms(const auvmpc_qp_problem_t *prob, auvmpc_real_t *row_norm)
{
    const int n = prob->n;
    const int m = prob->m;
    int i;
    for (i = 0; i + 1 < m; i += 2) {
        auvmpc_la_norm2(prob->A + i * n, prob->A + (i + 1) * n, n, &row_norm[i], &row_norm[i + 1]);
        if (!AUVMPC_IS_FINITE(row_norm[i]) || !AUVMPC_IS_FINITE(row_norm[i + 1])) {
            return AUVMPC_ERR_NONFINITE;
        }
    }
    if (i < m) {
        row_norm[i] = auvmpc_la_norm(prob->A + i * n, n);
        if (!AUVMPC_IS_FINITE(row_norm[i])) {
            return AUVMPC_ERR_NONFINITE;
        }
    }
    return AUVMPC_OK;
}

/* ------------------------------------------------------------------------ */
/* Constraints                                                               */

static bool lb_present(const qp_ctx_t *c, int i)
{
    return c->prob->lb[i] > -AUVMPC_QP_INF;
}

static bool ub_present(const qp_ctx_t *c, int i)
{
    return c->prob->ub[i] < AUVMPC_QP_INF;
}

/* Whether constraint index k takes part in the problem at all. */
static bool constraint_present(const qp_ctx_t *c, int k)
{
    if (k < c->n) {
        return lb_present(c, k);
    }
    if (k < 2 * c->n) {
        return ub_present(c, k - c->n);
    }
    return c->w->row_norm[k - 2 * c->n] > AUVMPC_R(0.0);
}

static auvmpc_real_t constraint_b0(const qp_ctx_t *c, int k)
{
    if (k < c->n) {
        return c->prob->lb[k];
    }
    if (k < 2 * c->n) {
        return -c->prob->ub[k - c->n];
    }
    return -c->prob->b[k - 2 * c->n];
}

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
    return constraint_dot(c, k, c->w->x) - constraint_b0(c, k);
}

/* d = J' n_k. A bound's normal is a unit vector, so d is a row of J: O(n).
 * A general row costs O(n^2). */
static void constraint_jt(const qp_ctx_t *c, int k, auvmpc_real_t *d)
{
    const int n = c->n;
    const auvmpc_real_t *J = c->w->J;
    int i, col;
    if (k < 2 * n) {
        int var = (k < n) ? k : k - n;
        auvmpc_real_t sign = (k < n) ? AUVMPC_R(1.0) : AUVMPC_R(-1.0);
        for (col = 0; col < n; ++col) {
            d[col] = sign * J[var * n + col];
        }
        return;
    }
    {
        const auvmpc_real_t *a = c->prob->A + (k - 2 * n) * n;
        for (col = 0; col < n; ++col) {
            d[col] = AUVMPC_R(0.0);
        }
        for (i = 0; i < n; ++i) {
            const auvmpc_real_t *j_row = J + i * n;
            auvmpc_real_t ai = -a[i];
            if (ai == AUVMPC_R(0.0)) {
                continue;
            }
            for (col = 0; col < n; ++col) {
                d[col] += ai * j_row[col];
            }
        }
    }
}

/* ------------------------------------------------------------------------ */
/* Factor updates                                                            */

/* Solve R r = v (q x q, back substitution). */
static void solve_r(const qp_ctx_t *c, const auvmpc_real_t *v, auvmpc_real_t *r)
{
    const auvmpc_real_t *R = c->w->R;
    int i, j;
    for (i = c->q - 1; i >= 0; --i) {
        auvmpc_real_t acc = v[i];
        for (j = i + 1; j < c->q; ++j) {
            acc -= R[R_COL(j) + i] * r[j];
        }
        r[i] = acc / R[R_COL(i) + i];
    }
}

/* Solve R' y = v (forward substitution). */
static void solve_rt(const qp_ctx_t *c, const auvmpc_real_t *v, auvmpc_real_t *y)
{
    const auvmpc_real_t *R = c->w->R;
    int i;
    for (i = 0; i < c->q; ++i) {
        const auvmpc_real_t *col = R + R_COL(i);
        y[i] = (v[i] - auvmpc_la_dot(col, y, i)) / col[i];
    }
}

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
    solve_r(c, w->d, w->r);
    return auvmpc_la_dot(w->d + q, w->d + q, n - q);
}

/* Append constraint k, whose d = J' n_k is in w->d, to the active set:
 * rotate d[q..n) into d[q] and J accordingly, and make d[0..q] the new last
 * column of R. The multiplier u[q] must already be set by the caller. */
static void add_to_active(qp_ctx_t *c, int k)
{
    auvmpc_qp_workspace_t *w = c->w;
    const int n = c->n;
    const int q = c->q;
    /* The step directions z and r are spent here: they hold the rotations. */
    auvmpc_real_t *cs = w->z;
    auvmpc_real_t *sn = w->r;
    int top = n - 1;
    int j;
    /* Trailing zeros of d need no rotation. Below the last nonzero every
     * d[j] is the rho > 0 (or NaN) of the rotation before, so none is skipped
     * and the rotations act on one contiguous run of columns: all of them
     * are applied to J in one sweep, which does to each entry exactly what
     * the column rotations one after the other did. */
    while (top > q && w->d[top] == AUVMPC_R(0.0)) {
        --top;
    }
    for (j = top; j > q; --j) {
        auvmpc_real_t rho;
        auvmpc_la_givens(w->d[j - 1], w->d[j], &cs[j], &sn[j], &rho);
        w->d[j - 1] = rho;
        w->d[j] = AUVMPC_R(0.0);
    }
    if (top > q) {
        auvmpc_la_rotate_sweep(w->J, n, n, q, top, cs, sn);
    }
    for (j = 0; j <= q; ++j) {
        w->R[R_COL(q) + j] = w->d[j];
    }
    w->active[q] = (int16_t)k;
    w->is_active[k] = 1;
    c->q = q + 1;
}

/* Remove the active constraint at position pos: shift the later columns of R
 * left, which leaves it upper Hessenberg from pos on, and restore the
 * triangle with Givens rotations on rows (k, k+1), applied to the columns
 * k, k+1 of J as well. u[0..q] (including a pending u[q]) shifts with it. */
static void drop_from_active(qp_ctx_t *c, int pos)
{
    auvmpc_qp_workspace_t *w = c->w;
    const int n = c->n;
    const int q = c->q;
    auvmpc_real_t *col = w->r; /* scratch column; r is not needed after a drop */
    int k, i;
    w->is_active[w->active[pos]] = 0;
    for (k = pos; k < q - 1; ++k) {
        /* New column k is old column k+1 (rows 0..k+1), rotated by every
         * rotation of this drop so far, then by the new one on rows k, k+1. */
        const auvmpc_real_t *src = w->R + R_COL(k + 1);
        auvmpc_real_t cs, sn, rho;
        for (i = 0; i <= k + 1; ++i) {
            col[i] = src[i];
        }
        auvmpc_la_givens(col[k], col[k + 1], &cs, &sn, &rho);
        col[k] = rho;
        for (i = 0; i <= k; ++i) {
            w->R[R_COL(k) + i] = col[i];
        }
        /* Rotate rows k, k+1 of the columns still to be shifted. */
        for (i = k + 2; i < q; ++i) {
            auvmpc_real_t *cj = w->R + R_COL(i);
            auvmpc_real_t v0 = cj[k];
            auvmpc_real_t v1 = cj[k + 1];
            cj[k] = cs * v0 + sn * v1;
            cj[k + 1] = cs * v1 - sn * v0;
        }
        auvmpc_la_rotate_columns(w->J, n, n, k, cs, sn);
    }
    for (k = pos; k < q; ++k) {
        w->active[k] = w->active[k + 1];
        w->u[k] = w->u[k + 1];
    }
    c->q = q - 1;
}

/* ------------------------------------------------------------------------ */
/* Iterates                                                                  */

/* The minimiser of the objective on {x : N_A' x = b0_A} and its multipliers:
 * y1 = R^-T b0_A, x = J1 y1 - J2 J2' f, u = R^-1 (y1 + J1' f). O(n^2 + q^2).
 * With q = 0 this is the unconstrained minimiser -H^-1 f. */
static void equality_solution(qp_ctx_t *c)
{
    auvmpc_qp_workspace_t *w = c->w;
    const int n = c->n;
    const int q = c->q;
    const auvmpc_real_t *f = c->prob->f;
    auvmpc_real_t *jtf = w->z;  /* J' f */
    auvmpc_real_t *y = w->d;    /* [y1; -J2' f] */
    int i, k;
    for (k = 0; k < n; ++k) {
        jtf[k] = AUVMPC_R(0.0);
    }
    /* Four rows of J per pass, added in row order as one row at a time
     * would: each jtf[k] loaded and stored once per pass (same sums). */
    for (i = 0; i + 4 <= n; i += 4) {
        const auvmpc_real_t *j0 = w->J + i * n;
        const auvmpc_real_t *j1 = j0 + n;
        const auvmpc_real_t *j2 = j1 + n;
        const auvmpc_real_t *j3 = j2 + n;
        auvmpc_real_t f0 = f[i], f1 = f[i + 1], f2 = f[i + 2], f3 = f[i + 3];
        for (k = 0; k < n; ++k) {
            jtf[k] = (((jtf[k] + f0 * j0[k]) + f1 * j1[k]) + f2 * j2[k]) + f3 * j3[k];
        }
    }
    for (; i < n; ++i) {
        const auvmpc_real_t *j_row = w->J + i * n;
        auvmpc_real_t fi = f[i];
        for (k = 0; k < n; ++k) {
            jtf[k] += fi * j_row[k];
        }
    }
    for (k = 0; k < q; ++k) {
        w->r[k] = constraint_b0(c, w->active[k]);
    }
    solve_rt(c, w->r, y);
    for (k = q; k < n; ++k) {
        y[k] = -jtf[k];
    }
    for (i = 0; i + 1 < n; i += 2) {
        auvmpc_la_dot2(w->J + i * n, w->J + (i + 1) * n, y, n, &w->x[i], &w->x[i + 1]);
    }
    if (i < n) {
        w->x[i] = auvmpc_la_dot(w->J + i * n, y, n);
    }
    for (k = 0; k < q; ++k) {
        w->r[k] = y[k] + jtf[k];
    }
    solve_r(c, w->r, w->u);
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
        constraint_jt(c, p, w->d);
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
            add_to_active(c, p);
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
        drop_from_active(c, block);
    }
}

/* Warm start: make the listed constraints active as equalities (skipping
 * absent, duplicate and dependent ones), solve the equality problem, drop the
 * most negative multiplier until none is negative. Leaves a dual-feasible
 * iterate from which the main loop continues. Returns the count added. */
static int warm_start(qp_ctx_t *c, const int16_t *warm, int n_warm)
{
    auvmpc_qp_workspace_t *w = c->w;
    const int n = c->n;
    int added = 0;
    int i;
    for (i = 0; i < n_warm && c->q < n; ++i) {
        int k = warm[i];
        auvmpc_real_t d_norm2, d2_norm2;
        if (k < 0 || k >= c->ncon || w->is_active[k] || !constraint_present(c, k)) {
            continue;
        }
        constraint_jt(c, k, w->d);
        d_norm2 = auvmpc_la_dot(w->d, w->d, n);
        d2_norm2 = auvmpc_la_dot(w->d + c->q, w->d + c->q, n - c->q);
        if (!(d2_norm2 > c->pivot_tol * c->pivot_tol * d_norm2)) {
            continue;
        }
        add_to_active(c, k);
        added++;
    }
    equality_solution(c);
    while (c->q > 0) {
        auvmpc_real_t umax = AUVMPC_R(0.0);
        auvmpc_real_t umin = AUVMPC_R(0.0);
        int pos = -1;
        int j;
        for (j = 0; j < c->q; ++j) {
            auvmpc_real_t a = AUVMPC_FABS(w->u[j]);
            if (a > umax) {
                umax = a;
            }
        }
        for (j = 0; j < c->q; ++j) {
            if (w->u[j] < umin) {
                umin = w->u[j];
                pos = j;
            }
        }
        if (pos < 0 || umin >= -c->dual_tol * (AUVMPC_R(1.0) + umax)) {
            break;
        }
        drop_from_active(c, pos);
        c->iter++;
        equality_solution(c);
    }
    for (i = 0; i < c->q; ++i) {
        if (w->u[i] < AUVMPC_R(0.0)) {
            w->u[i] = AUVMPC_R(0.0);
        }
    }
    return added;
}

/* The warm start's verdict without the set-up of the main path: when the
 * warm set names only simple bounds, on distinct trailing variables
 * nf..n-1 (or nothing), the equality solution is that of the leading
 * nf x nf block, whose Cholesky factor is the leading block of L (in w->J
 * after auvmpc_la_cholesky): x_f = -H_ff^-1 (f_f + H_fb x_b) by two
 * triangular solves, the bounds' multipliers from the gradient. If they are
 * dual feasible and no other constraint is violated (the main path's tests
 * and tolerances; a row's norm is computed only when its slack is
 * negative), that x is the optimum and the main path would stop after its
 * warm start with no iteration: returns true with x, the active set and the
 * multipliers in w, c->q set. Otherwise (or on a non-finite row product:
 * the main path then reports the row) returns false and has touched only
 * w->x, w->d, w->u: the main path starts from the factor unchanged.
 * O(n^2 + m n), no L^-T. docs/qp.md, section 10. */
/* Whether w->x satisfies every constraint but the bounds of the variables
 * nf..n-1 (the fast paths' fixed ones), with most_violated's tests and
 * tolerances; a row's norm is computed only when its slack is negative. A
 * non-finite x or row product answers false (the main path then reports a
 * non-finite row). O(n + m n). */
static bool primal_feasible(const qp_ctx_t *c, int nf)
{
    const auvmpc_qp_workspace_t *w = c->w;
    const auvmpc_qp_problem_t *p = c->prob;
    const int n = c->n;
    const auvmpc_real_t tol = c->primal_tol;
    const auvmpc_real_t *x = w->x;
    auvmpc_real_t xmax = AUVMPC_R(0.0);
    auvmpc_real_t tol_unit;
    int k;
    /* Primal feasibility, with most_violated's tolerances. */
    for (k = 0; k < n; ++k) {
        const auvmpc_real_t v = AUVMPC_FABS(x[k]);
        if (!AUVMPC_IS_FINITE(x[k])) {
            return false;
        }
        if (v > xmax) {
            xmax = v;
        }
    }
    tol_unit = tol * (AUVMPC_R(1.0) + xmax);
    for (k = 0; k < nf; ++k) {
        if (lb_present(c, k) && p->lb[k] - x[k] > tol_unit + tol * AUVMPC_FABS(p->lb[k])) {
            return false;
        }
        if (ub_present(c, k) && x[k] - p->ub[k] > tol_unit + tol * AUVMPC_FABS(p->ub[k])) {
            return false;
        }
    }
    for (k = 0; k < c->m; k += 2) {
        auvmpc_real_t ax[2];
        int e;
        const int rows = (k + 1 < c->m) ? 2 : 1;
        if (rows == 2) {
            auvmpc_la_dot2(p->A + k * n, p->A + (k + 1) * n, x, n, &ax[0], &ax[1]);
        } else {
            ax[0] = auvmpc_la_dot(p->A + k * n, x, n);
        }
        for (e = 0; e < rows; ++e) {
            const int row = k + e;
            const auvmpc_real_t viol = ax[e] - p->b[row];
            auvmpc_real_t nrm;
            if (!AUVMPC_IS_FINITE(ax[e])) {
                return false;
            }
            if (!(viol > AUVMPC_R(0.0))) {
                continue;
            }
            nrm = auvmpc_la_norm(p->A + row * n, n);
            if (!(nrm > AUVMPC_R(0.0)) || viol > nrm * tol_unit + tol * AUVMPC_FABS(p->b[row])) {
                return false;
            }
        }
    }
    return true;
}

static bool fast_path(qp_ctx_t *c, const int16_t *warm, int n_warm)
{
    auvmpc_qp_workspace_t *w = c->w;
    const auvmpc_qp_problem_t *p = c->prob;
    const int n = c->n;
    const int nf = n - n_warm;
    const auvmpc_real_t *L = w->J;
    auvmpc_real_t *x = w->x;
    auvmpc_real_t *y = w->d;
    auvmpc_real_t umax = AUVMPC_R(0.0);
    int i, k;
    if (nf < 1) {
        return false;
    }
    for (i = 0; i < n; ++i) {
        if (p->lb[i] >= AUVMPC_QP_INF || p->ub[i] <= -AUVMPC_QP_INF) {
            return false; /* trivially infeasible: the main path says so */
        }
    }
    /* The warm set: bounds on distinct variables nf..n-1, present. */
    for (i = 0; i < n_warm; ++i) {
        const int kw = warm[i];
        const int var = kw < n ? kw : kw - n;
        int j;
        if (kw < 0 || kw >= 2 * n || var < nf) {
            return false;
        }
        for (j = 0; j < i; ++j) {
            const int kj = warm[j];
            if ((kj < n ? kj : kj - n) == var) {
                return false;
            }
        }
        if (kw < n ? !lb_present(c, var) : !ub_present(c, var)) {
            return false;
        }
        x[var] = kw < n ? p->lb[var] : p->ub[var];
    }
    /* L_ff y = -(f_f + H_fb x_b), then L_ff' x_f = y (by columns of L). */
    for (i = 0; i < nf; ++i) {
        auvmpc_real_t r = p->f[i];
        for (k = nf; k < n; ++k) {
            r += p->H[k * n + i] * x[k];
        }
        y[i] = (-r - auvmpc_la_dot(L + i * n, y, i)) / L[i * n + i];
    }
    for (i = 0; i < nf; ++i) {
        x[i] = y[i];
    }
    for (k = nf - 1; k >= 0; --k) {
        const auvmpc_real_t *lk = L + k * n;
        const auvmpc_real_t *end = lk + k;
        const auvmpc_real_t xk = x[k] / lk[k];
        auvmpc_real_t *xi = x;
        x[k] = xk;
        for (; lk + 2 <= end; lk += 2, xi += 2) {
            xi[0] -= lk[0] * xk;
            xi[1] -= lk[1] * xk;
        }
        if (lk < end) {
            *xi -= *lk * xk;
        }
    }
    /* Multipliers of the bounds: the gradient H x + f at their variables. */
    for (i = 0; i < n_warm; ++i) {
        const int kw = warm[i];
        const int var = kw < n ? kw : kw - n;
        const auvmpc_real_t *h = p->H + var * n;
        auvmpc_real_t g = p->f[var] + auvmpc_la_dot(h, x, var + 1);
        for (k = var + 1; k < n; ++k) {
            g += p->H[k * n + var] * x[k];
        }
        w->u[i] = kw < n ? g : -g;
        if (AUVMPC_FABS(w->u[i]) > umax) {
            umax = AUVMPC_FABS(w->u[i]);
        }
    }
    for (i = 0; i < n_warm; ++i) {
        if (!(w->u[i] >= -c->dual_tol * (AUVMPC_R(1.0) + umax))) {
            return false;
        }
        if (w->u[i] < AUVMPC_R(0.0)) {
            w->u[i] = AUVMPC_R(0.0);
        }
    }
    if (!primal_feasible(c, nf)) {
        return false;
    }
    for (i = 0; i < n_warm; ++i) {
        w->active[i] = warm[i];
    }
    c->q = n_warm;
    return true;
}

/* Root of variable i in the union-find forest par (path halving). */
static int block_root(uint8_t *par, int i)
{
    while (par[i] != i) {
        par[i] = par[par[i]];
        i = par[i];
    }
    return i;
}

/* fast_path for an empty warm set when H is block diagonal up to a
 * permutation of the variables (the outer loop: the DOF groups of J, {x, y,
 * z}, pitch and yaw, do not interact): x = -H^-1 f block by block, each
 * block factored on its own (n_b^3 / 6 flops instead of n^3 / 6), then
 * fast_path's primal test. The blocks are the connected components of the
 * lower triangle's nonzeros; with one block (or one and single variables)
 * it returns false at once. Returns false too when a block's factor is not
 * clearly positive definite or the test fails; w->J, w->d, w->z,
 * w->active and w->is_active are then overwritten and the caller factors H
 * as usual. */
static bool fast_path_blocks(qp_ctx_t *c)
{
    auvmpc_qp_workspace_t *w = c->w;
    const auvmpc_qp_problem_t *p = c->prob;
    const int n = c->n;
    uint8_t *par = w->is_active;
    int16_t *perm = w->active;
    auvmpc_real_t *y = w->d;
    auvmpc_real_t *xb = w->z;
    auvmpc_real_t dmax = AUVMPC_R(0.0);
    auvmpc_real_t thresh;
    int i, j, g, pos, off, biggest;
    if (n > 255) {
        return false;
    }
    for (i = 0; i < n; ++i) {
        par[i] = (uint8_t)i;
    }
    for (i = 1; i < n; ++i) {
        const auvmpc_real_t *h = p->H + i * n;
        int ri = i; /* the root of i, kept up to date over the row */
        for (j = 0; j < i; ++j) {
            if (h[j] != AUVMPC_R(0.0)) {
                const int rj = block_root(par, j);
                if (ri != rj) {
                    const int lo = ri < rj ? ri : rj;
                    par[ri > rj ? ri : rj] = (uint8_t)lo;
                    ri = lo;
                }
            }
        }
    }
    for (i = 0; i < n; ++i) {
        par[i] = (uint8_t)block_root(par, i);
        if (AUVMPC_FABS(p->H[i * n + i]) > dmax) {
            dmax = AUVMPC_FABS(p->H[i * n + i]);
        }
    }
    /* Variables in block order (each block in index order). */
    pos = 0;
    biggest = 0;
    for (g = 0; g < n; ++g) {
        const int start = pos;
        if (par[g] != g) {
            continue;
        }
        for (i = g; i < n; ++i) {
            if (par[i] == g) {
                perm[pos++] = (int16_t)i;
            }
        }
        if (pos - start > biggest) {
            biggest = pos - start;
        }
    }
    if (biggest >= n - 1) {
        return false;
    }
    thresh = QP_CHOL_TOL_EPS * AUVMPC_EPS * dmax;
    off = 0;
    for (pos = 0; pos < n;) {
        const int g0 = par[perm[pos]];
        auvmpc_real_t *lb = w->J + off;
        int nb = 0;
        int a, k;
        while (pos + nb < n && par[perm[pos + nb]] == g0) {
            ++nb;
        }
        for (a = 0; a < nb; ++a) {
            const auvmpc_real_t *h = p->H + perm[pos + a] * n;
            for (k = 0; k <= a; ++k) {
                lb[a * nb + k] = h[perm[pos + k]];
            }
        }
        if (auvmpc_la_cholesky(lb, nb, nb, QP_CHOL_TOL_EPS * AUVMPC_EPS) != 0) {
            return false;
        }
        /* L_b y = -f_b, L_b' x_b = y (by columns of L_b) */
        for (a = 0; a < nb; ++a) {
            const auvmpc_real_t l = lb[a * nb + a];
            if (!(l * l > thresh)) {
                return false; /* the whole H's test decides */
            }
            y[a] = (-p->f[perm[pos + a]] - auvmpc_la_dot(lb + a * nb, y, a)) / l;
        }
        for (a = 0; a < nb; ++a) {
            xb[a] = y[a];
        }
        for (k = nb - 1; k >= 0; --k) {
            const auvmpc_real_t *lk = lb + k * nb;
            const auvmpc_real_t xk = xb[k] / lk[k];
            xb[k] = xk;
            for (a = 0; a < k; ++a) {
                xb[a] -= lk[a] * xk;
            }
        }
        for (a = 0; a < nb; ++a) {
            w->x[perm[pos + a]] = xb[a];
        }
        off += nb * nb;
        pos += nb;
    }
    if (!primal_feasible(c, n)) {
        return false;
    }
    c->q = 0;
    return true;
}

/* 1/2 x'Hx + f'x from the lower triangle of H. O(n^2). */
static auvmpc_real_t objective(const qp_ctx_t *c)
{
    const int n = c->n;
    const auvmpc_real_t *x = c->w->x;
    auvmpc_real_t acc = AUVMPC_R(0.0);
    int i;
    for (i = 0; i < n; ++i) {
        const auvmpc_real_t *h = c->prob->H + i * n;
        auvmpc_real_t off = auvmpc_la_dot(h, x, i);
        acc += x[i] * (off + AUVMPC_R(0.5) * h[i] * x[i] + c->prob->f[i]);
    }
    return acc;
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
static auvmpc_qp_status_t qp_main_loop(qp_ctx_t *c)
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
        if (!(AUVMPC_FABS(s) <= nrm * tol_unit + tol * AUVMPC_FABS(constraint_b0(c, idx)))) {
            return true;
        }
    }
    return false;
}

/* The optimum of the final active set recomputed from the factors
 * (equality_solution: x on the active equalities, O(n^2 + q^2)) when the
 * accumulated steps drifted, then the main loop resumed in case the
 * corrected x violates an inactive constraint; at most twice, so the solve
 * stays bounded. Multipliers that round below zero are set to zero. */
static auvmpc_qp_status_t refine_optimum(qp_ctx_t *c, auvmpc_qp_status_t status)
{
    int pass, k;
    for (pass = 0; pass < 2 && status == AUVMPC_QP_OPTIMAL && c->q > 0 && active_drifted(c); ++pass) {
        equality_solution(c);
        for (k = 0; k < c->q; ++k) {
            if (!(c->w->u[k] >= AUVMPC_R(0.0))) {
                c->w->u[k] = AUVMPC_R(0.0);
            }
        }
        status = qp_main_loop(c);
    }
    return status;
}

static void info_reset(auvmpc_qp_info_t *info)
{
    info->status = AUVMPC_QP_NOT_SOLVED;
    info->iterations = 0;
    info->warm_added = 0;
    info->objective = AUVMPC_R(0.0);
    info->n_active = 0;
}

auvmpc_err_t auvmpc_qp_solve(const auvmpc_qp_problem_t *prob, const auvmpc_qp_settings_t *settings,
                             const int16_t *warm, int n_warm, auvmpc_qp_workspace_t *work,
                             auvmpc_real_t *x, auvmpc_qp_info_t *info)
{
    auvmpc_qp_settings_t set;
    auvmpc_qp_status_t status;
    qp_ctx_t c;
    auvmpc_err_t err;
    int i, added;

    if (info != NULL) {
        info_reset(info);
    }
    if (prob == NULL || work == NULL || x == NULL) {
        return AUVMPC_ERR_NULL;
    }
    set = (settings != NULL) ? *settings : auvmpc_qp_settings_default();
    err = check_input(prob, &set, warm, n_warm);
    if (err != AUVMPC_OK) {
        return err;
    }

    c.prob = prob;
    c.w = work;
    c.n = prob->n;
    c.m = prob->m;
    c.ncon = 2 * prob->n + prob->m;
    c.q = 0;
    c.iter = 0;
    c.max_iter = set.max_iter;
    if (c.max_iter == 0) {
        c.max_iter = 4 * (c.n + c.m);
        if (c.max_iter > QP_ITER_AUTO_CAP) {
            c.max_iter = QP_ITER_AUTO_CAP;
        }
    }
    c.primal_tol = set.primal_tol;
    c.dual_tol = set.dual_tol;
    c.pivot_tol = set.pivot_tol;

    status = AUVMPC_QP_OPTIMAL;
    if (n_warm == 0 && fast_path_blocks(&c)) {
        added = 0;
    } else {
        /* J = L^-T from H = L L' (lower triangle of H copied into J). */
        for (i = 0; i < c.n; ++i) {
            const auvmpc_real_t *h = prob->H + i * c.n;
            const auvmpc_real_t *end = h + i + 1;
            auvmpc_real_t *jr = work->J + i * c.n;
            for (; h < end; ++h, ++jr) {
                *jr = *h;
            }
        }
        /* A NaN or Inf in the lower triangle of H makes a pivot NaN or not
         * above the threshold, so H is checked only when the factor fails:
         * non-finite data is an error, the rest is not convex. */
        if (auvmpc_la_cholesky(work->J, c.n, c.n, QP_CHOL_TOL_EPS * AUVMPC_EPS) != 0) {
            for (i = 0; i < c.n; ++i) {
                if (!all_finite(prob->H + i * c.n, i + 1)) {
                    return AUVMPC_ERR_NONFINITE;
                }
            }
            err = row_norms(prob, work->row_norm); /* a non-finite A is reported first */
            if (err != AUVMPC_OK) {
                return err;
            }
            if (info != NULL) {
                info->status = AUVMPC_QP_NOT_CONVEX;
            }
            return AUVMPC_OK;
        }
        if (fast_path(&c, warm, n_warm)) {
            added = n_warm;
        } else {
            err = row_norms(prob, work->row_norm);
            if (err != AUVMPC_OK) {
                return err;
            }
            c.q = 0;
            auvmpc_la_lower_inverse_transpose(work->J, c.n, c.n);
            for (i = 0; i < c.ncon; ++i) {
                work->is_active[i] = 0;
            }
            added = warm_start(&c, warm, n_warm);
            status = refine_optimum(&c, qp_main_loop(&c));
        }
    }
    for (i = 0; i < c.n; ++i) {
        x[i] = work->x[i];
    }
    if (info != NULL) {
        info->status = status;
        info->iterations = c.iter;
        info->warm_added = added;
        info->objective = objective(&c);
        info->n_active = c.q;
        for (i = 0; i < c.q; ++i) {
            info->active[i] = work->active[i];
            info->lambda[i] = work->u[i];
        }
    }
    return AUVMPC_OK;
}
