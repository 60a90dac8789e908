/* Dense linear algebra kernels of the QP solver (see linalg.h). */
#include "linalg.h"

/* Rows r0 and r1 (when not NULL) of the columns j and j+1 = k of L at once
 * (2 x 2 register blocks), for a j with j % 4 != 3: then the sums of column
 * j (length j) and of column k (length j + 1) have the same blocks of four,
 * k's remainder ends with entry j, so each sum keeps auvmpc_la_dot's
 * partial sums and their order: bit for bit the column-by-column result.
 * Every load of r0, r1, row j and row k serves two products. */
static void chol_rows_pair(auvmpc_real_t *r0, auvmpc_real_t *r1, const auvmpc_real_t *cj, const auvmpc_real_t *ck,
                           int j, auvmpc_real_t pj, auvmpc_real_t pk)
{
    auvmpc_real_t s0 = AUVMPC_R(0.0), s1 = AUVMPC_R(0.0), s2 = AUVMPC_R(0.0), s3 = AUVMPC_R(0.0);
    auvmpc_real_t t0 = AUVMPC_R(0.0), t1 = AUVMPC_R(0.0), t2 = AUVMPC_R(0.0), t3 = AUVMPC_R(0.0);
    auvmpc_real_t u0 = AUVMPC_R(0.0), u1 = AUVMPC_R(0.0), u2 = AUVMPC_R(0.0), u3 = AUVMPC_R(0.0);
    auvmpc_real_t v0 = AUVMPC_R(0.0), v1 = AUVMPC_R(0.0), v2 = AUVMPC_R(0.0), v3 = AUVMPC_R(0.0);
    auvmpc_real_t *const row0 = r0;
    auvmpc_real_t *const row1 = r1;
    const auvmpc_real_t *q1 = r1 != NULL ? r1 : r0; /* one row: its sums are computed twice, kept once */
    const auvmpc_real_t *end4 = cj + (j / 4) * 4;
    const auvmpc_real_t *end = cj + j;
    const auvmpc_real_t *q0 = r0;
    const auvmpc_real_t *b = cj;
    const auvmpc_real_t *c = ck;
    auvmpc_real_t x0, x1;
    for (; b < end4; q0 += 4, q1 += 4, b += 4, c += 4) {
        auvmpc_real_t a, e, bj, bk;
        a = q0[0]; e = q1[0]; bj = b[0]; bk = c[0];
        s0 += a * bj; t0 += a * bk; u0 += e * bj; v0 += e * bk;
        a = q0[1]; e = q1[1]; bj = b[1]; bk = c[1];
        s1 += a * bj; t1 += a * bk; u1 += e * bj; v1 += e * bk;
        a = q0[2]; e = q1[2]; bj = b[2]; bk = c[2];
        s2 += a * bj; t2 += a * bk; u2 += e * bj; v2 += e * bk;
        a = q0[3]; e = q1[3]; bj = b[3]; bk = c[3];
        s3 += a * bj; t3 += a * bk; u3 += e * bj; v3 += e * bk;
    }
    for (; b < end; ++q0, ++q1, ++b, ++c) {
        s0 += *q0 * *b;
        t0 += *q0 * *c;
        u0 += *q1 * *b;
        v0 += *q1 * *c;
    }
    x0 = (row0[j] - ((s0 + s1) + (s2 + s3))) / pj;
    row0[j] = x0;
    t0 += x0 * ck[j];
    row0[j + 1] = (row0[j + 1] - ((t0 + t1) + (t2 + t3))) / pk;
    if (row1 != NULL) {
        x1 = (row1[j] - ((u0 + u1) + (u2 + u3))) / pj;
        row1[j] = x1;
        v0 += x1 * ck[j];
        row1[j + 1] = (row1[j + 1] - ((v0 + v1) + (v2 + v3))) / pk;
    }
}

/* The pivot of column j from row j (row_j[j] - its dot with itself): its
 * square root, or 0 when not above rel_tol times the column's own diagonal
 * entry (what elimination left of A_jj; not positive definite). */
static auvmpc_real_t chol_pivot(auvmpc_real_t *row_j, int j, auvmpc_real_t rel_tol)
{
    const auvmpc_real_t thresh = rel_tol * row_j[j];
    const auvmpc_real_t pivot = row_j[j] - auvmpc_la_dot(row_j, row_j, j);
    if (!(pivot > thresh) || !(pivot > AUVMPC_R(0.0))) {
        return AUVMPC_R(0.0);
    }
    row_j[j] = AUVMPC_SQRT(pivot);
    return row_j[j];
}

int auvmpc_la_cholesky(auvmpc_real_t *a, int n, int lda, auvmpc_real_t rel_tol)
{
    int i, j, last;
    /* A last row with zeros left of the diagonal (a QP's slack) has zeros
     * there in L too (every term of its sums is zero): the columns j < n-1
     * need not visit it. */
    last = n;
    if (n > 1) {
        const auvmpc_real_t *row_l = a + (n - 1) * lda;
        for (i = 0; i < n - 1 && row_l[i] == AUVMPC_R(0.0); ++i) {
        }
        if (i == n - 1) {
            last = n - 1;
        }
    }
    for (j = 0; j < n;) {
        auvmpc_real_t *row_j = a + j * lda;
        const auvmpc_real_t pivot = chol_pivot(row_j, j, rel_tol);
        if (pivot == AUVMPC_R(0.0)) {
            return -1;
        }
        if (j % 4 != 3 && j + 2 < last) {
            /* Columns j and k = j + 1 together: row k's entry of column j,
             * k's pivot, then the rows below two by two (chol_rows_pair). */
            auvmpc_real_t *row_k = row_j + lda;
            auvmpc_real_t pivot_k;
            row_k[j] = (row_k[j] - auvmpc_la_dot(row_k, row_j, j)) / pivot;
            pivot_k = chol_pivot(row_k, j + 1, rel_tol);
            if (pivot_k == AUVMPC_R(0.0)) {
                return -1;
            }
            for (i = j + 2; i + 1 < last; i += 2) {
                chol_rows_pair(a + i * lda, a + (i + 1) * lda, row_j, row_k, j, pivot, pivot_k);
            }
            if (i < last) {
                chol_rows_pair(a + i * lda, NULL, row_j, row_k, j, pivot, pivot_k);
            }
            j += 2;
            continue;
        }
        /* One column: two rows per pass share the loads of row j (same sums). */
        for (i = j + 1; i + 1 < last; i += 2) {
            auvmpc_real_t *row_i = a + i * lda;
            auvmpc_real_t *row_i1 = row_i + lda;
            auvmpc_real_t s_i, s_i1;
            auvmpc_la_dot2(row_i, row_i1, row_j, j, &s_i, &s_i1);
            row_i[j] = (row_i[j] - s_i) / pivot;
            row_i1[j] = (row_i1[j] - s_i1) / pivot;
        }
        if (i < last) {
            auvmpc_real_t *row_i = a + i * lda;
            row_i[j] = (row_i[j] - auvmpc_la_dot(row_i, row_j, j)) / pivot;
        }
        j += 1;
    }
    return 0;
}
