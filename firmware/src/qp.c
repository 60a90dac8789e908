/*
 * Dense dual active-set QP solver of the Goldfarb-Idnani family (qp.h): the
 * API, the input checks, the fast paths, the warm start and the solve's
 * phases (qp_internal.h lists the solver's files).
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
#define AUVMPC_LA_DOT_SHARED
#include "qp_internal.h"

/* Default tolerances, in units of the machine epsilon of the build. */
#define QP_PRIMAL_TOL_EPS AUVMPC_R(256.0)
#define QP_DUAL_TOL_EPS AUVMPC_R(256.0)
#define QP_PIVOT_TOL_EPS AUVMPC_R(1024.0)

#define QP_ITER_AUTO_CAP 1000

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
/* Fast paths: the optimum without the factor J = L^-T (docs/qp.md, 10)     */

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
/* fast_path_blocks' partition: par[i] the root (smallest index) of
 * variable i's block, perm the variables in block order (each block in
 * index order); returns the size of the biggest block. */
static int block_partition(const auvmpc_qp_problem_t *p, int n, uint8_t *par, int16_t *perm)
{
    int i, j, g, pos, biggest;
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
    }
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
    return biggest;
}

static bool fast_path_blocks(qp_ctx_t *c)
{
    auvmpc_qp_workspace_t *w = c->w;
    const auvmpc_qp_problem_t *p = c->prob;
    const int n = c->n;
    uint8_t *par = w->is_active;
    int16_t *perm = w->active;
    auvmpc_real_t *y = w->d;
    auvmpc_real_t *xb = w->z;
    int pos, off;
    if (n > 255) {
        return false;
    }
    if (block_partition(p, n, par, perm) >= n - 1) {
        return false;
    }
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
            return false; /* the whole H's test decides (each pivot against its own H_jj, as here) */
        }
        /* L_b y = -f_b, L_b' x_b = y (by columns of L_b) */
        for (a = 0; a < nb; ++a) {
            const auvmpc_real_t l = lb[a * nb + a];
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

/* ------------------------------------------------------------------------ */
/* The warm start                                                            */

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
        auvmpc_qp_constraint_jt(c, k, w->d);
        d_norm2 = auvmpc_la_dot(w->d, w->d, n);
        d2_norm2 = auvmpc_la_dot(w->d + c->q, w->d + c->q, n - c->q);
        if (!(d2_norm2 > c->pivot_tol * c->pivot_tol * d_norm2)) {
            continue;
        }
        auvmpc_qp_add_to_active(c, k);
        added++;
    }
    auvmpc_qp_equality_solution(c);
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
        auvmpc_qp_drop_from_active(c, pos);
        c->iter++;
        auvmpc_qp_equality_solution(c);
    }
    for (i = 0; i < c->q; ++i) {
        if (w->u[i] < AUVMPC_R(0.0)) {
            w->u[i] = AUVMPC_R(0.0);
        }
    }
    return added;
}

/* ------------------------------------------------------------------------ */
/* The solve                                                                 */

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

static void info_reset(auvmpc_qp_info_t *info)
{
    info->status = AUVMPC_QP_NOT_SOLVED;
    info->iterations = 0;
    info->warm_added = 0;
    info->objective = AUVMPC_R(0.0);
    info->n_active = 0;
}

/* The solve's context from the checked problem and settings (max_iter 0:
 * 4 (n + m), capped). */
static void qp_ctx_init(qp_ctx_t *c, const auvmpc_qp_problem_t *prob, const auvmpc_qp_settings_t *set,
                        auvmpc_qp_workspace_t *work)
{
    c->prob = prob;
    c->w = work;
    c->n = prob->n;
    c->m = prob->m;
    c->ncon = 2 * prob->n + prob->m;
    c->q = 0;
    c->iter = 0;
    c->max_iter = set->max_iter;
    if (c->max_iter == 0) {
        c->max_iter = 4 * (c->n + c->m);
        if (c->max_iter > QP_ITER_AUTO_CAP) {
            c->max_iter = QP_ITER_AUTO_CAP;
        }
    }
    c->primal_tol = set->primal_tol;
    c->dual_tol = set->dual_tol;
    c->pivot_tol = set->pivot_tol;
}

/* The main path: H = L L' (the lower triangle of H copied into J), the warm
 * set's fast path, else J = L^-T, the warm start and the iterations. A NaN
 * or Inf in the lower triangle of H makes a pivot NaN or not above the
 * threshold, so H is checked only when the factor fails: non-finite data is
 * an error (returned), the rest is not convex (*status). */
static auvmpc_err_t qp_factored(qp_ctx_t *c, const int16_t *warm, int n_warm, auvmpc_qp_status_t *status,
                                int *added)
{
    const auvmpc_qp_problem_t *prob = c->prob;
    auvmpc_qp_workspace_t *work = c->w;
    auvmpc_err_t err;
    int i;
    for (i = 0; i < c->n; ++i) {
        const auvmpc_real_t *h = prob->H + i * c->n;
        const auvmpc_real_t *end = h + i + 1;
        auvmpc_real_t *jr = work->J + i * c->n;
        for (; h < end; ++h, ++jr) {
            *jr = *h;
        }
    }
    if (auvmpc_la_cholesky(work->J, c->n, c->n, QP_CHOL_TOL_EPS * AUVMPC_EPS) != 0) {
        for (i = 0; i < c->n; ++i) {
            if (!all_finite(prob->H + i * c->n, i + 1)) {
                return AUVMPC_ERR_NONFINITE;
            }
        }
        err = row_norms(prob, work->row_norm); /* a non-finite A is reported first */
        if (err != AUVMPC_OK) {
            return err;
        }
        *status = AUVMPC_QP_NOT_CONVEX;
        return AUVMPC_OK;
    }
    if (fast_path(c, warm, n_warm)) {
        *added = n_warm;
        return AUVMPC_OK;
    }
    err = row_norms(prob, work->row_norm);
    if (err != AUVMPC_OK) {
        return err;
    }
    c->q = 0;
    auvmpc_la_lower_inverse_transpose(work->J, c->n, c->n);
    for (i = 0; i < c->ncon; ++i) {
        work->is_active[i] = 0;
    }
    *added = warm_start(c, warm, n_warm);
    *status = auvmpc_qp_refine_optimum(c, auvmpc_qp_main_loop(c));
    return AUVMPC_OK;
}

/* The solution into x and the report into info (when not NULL). */
static void qp_report(const qp_ctx_t *c, auvmpc_qp_status_t status, int added, auvmpc_real_t *x,
                      auvmpc_qp_info_t *info)
{
    const auvmpc_qp_workspace_t *work = c->w;
    int i;
    for (i = 0; i < c->n; ++i) {
        x[i] = work->x[i];
    }
    if (info != NULL) {
        info->status = status;
        info->iterations = c->iter;
        info->warm_added = added;
        info->objective = objective(c);
        info->n_active = c->q;
        for (i = 0; i < c->q; ++i) {
            info->active[i] = work->active[i];
            info->lambda[i] = work->u[i];
        }
    }
}

auvmpc_err_t auvmpc_qp_solve(const auvmpc_qp_problem_t *prob, const auvmpc_qp_settings_t *settings,
                             const int16_t *warm, int n_warm, auvmpc_qp_workspace_t *work,
                             auvmpc_real_t *x, auvmpc_qp_info_t *info)
{
    auvmpc_qp_settings_t set;
    auvmpc_qp_status_t status = AUVMPC_QP_OPTIMAL;
    qp_ctx_t c;
    auvmpc_err_t err;
    int added = 0;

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
    qp_ctx_init(&c, prob, &set, work);
    if (!(n_warm == 0 && fast_path_blocks(&c))) {
        err = qp_factored(&c, warm, n_warm, &status, &added);
        if (err != AUVMPC_OK) {
            return err;
        }
        if (status == AUVMPC_QP_NOT_CONVEX) {
            if (info != NULL) {
                info->status = AUVMPC_QP_NOT_CONVEX;
            }
            return AUVMPC_OK;
        }
    }
    qp_report(&c, status, added, x, info);
    return AUVMPC_OK;
}
