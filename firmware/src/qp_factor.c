/*
 * The QP solver's factor of the active set (qp_internal.h; docs/qp.md): with
 * H = L L' and J = L^-T, J is kept rotated so that J' N_A = [R; 0] for the
 * active normals N_A (q columns), R upper triangular, packed by columns;
 * J = [J1 J2], J1 the first q columns. Its updates when a constraint is
 * added or dropped, and the equality-constrained solution it gives.
 */
#define AUVMPC_LA_DOT_SHARED
#include "qp_internal.h"

/* ------------------------------------------------------------------------ */
/* Constraints                                                               */

auvmpc_real_t auvmpc_qp_constraint_b0(const qp_ctx_t *c, int k)
{
    if (k < c->n) {
        return c->prob->lb[k];
    }
    if (k < 2 * c->n) {
        return -c->prob->ub[k - c->n];
    }
    return -c->prob->b[k - 2 * c->n];
}

/* d = J' n_k. A bound's normal is a unit vector, so d is a row of J: O(n).
 * A general row costs O(n^2). */
void auvmpc_qp_constraint_jt(const qp_ctx_t *c, int k, auvmpc_real_t *d)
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
void auvmpc_qp_solve_r(const qp_ctx_t *c, const auvmpc_real_t *v, auvmpc_real_t *r)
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

/* Append constraint k, whose d = J' n_k is in w->d, to the active set:
 * rotate d[q..n) into d[q] and J accordingly, and make d[0..q] the new last
 * column of R. The multiplier u[q] must already be set by the caller. */
void auvmpc_qp_add_to_active(qp_ctx_t *c, int k)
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
void auvmpc_qp_drop_from_active(qp_ctx_t *c, int pos)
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
/* The equality-constrained solution                                         */

/* The minimiser of the objective on {x : N_A' x = b0_A} and its multipliers:
 * y1 = R^-T b0_A, x = J1 y1 - J2 J2' f, u = R^-1 (y1 + J1' f). O(n^2 + q^2).
 * With q = 0 this is the unconstrained minimiser -H^-1 f. */
void auvmpc_qp_equality_solution(qp_ctx_t *c)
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
        w->r[k] = auvmpc_qp_constraint_b0(c, w->active[k]);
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
    auvmpc_qp_solve_r(c, w->r, w->u);
}
