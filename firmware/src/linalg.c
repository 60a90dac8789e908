/* Dense linear algebra kernels of the QP solver (see linalg.h). */
#include "linalg.h"

auvmpc_real_t auvmpc_la_norm(const auvmpc_real_t *a, int n)
{
    auvmpc_real_t scale = AUVMPC_R(0.0);
    auvmpc_real_t acc = auvmpc_la_dot(a, a, n);
    int i;
    /* The plain sum of squares is exact enough unless it overflowed or lost
     * everything to underflow; only then rescale by the largest entry. */
    if (acc > AUVMPC_R(1e-30) && acc < AUVMPC_R(1e30)) {
        return AUVMPC_SQRT(acc);
    }
    for (i = 0; i < n; ++i) {
        auvmpc_real_t v = AUVMPC_FABS(a[i]);
        if (v > scale) {
            scale = v;
        }
    }
    if (scale == AUVMPC_R(0.0)) {
        return AUVMPC_R(0.0);
    }
    acc = AUVMPC_R(0.0);
    for (i = 0; i < n; ++i) {
        auvmpc_real_t v = a[i] / scale;
        acc += v * v;
    }
    return scale * AUVMPC_SQRT(acc);
}

int auvmpc_la_cholesky(auvmpc_real_t *a, int n, int lda, auvmpc_real_t rel_tol)
{
    auvmpc_real_t dmax = AUVMPC_R(0.0);
    auvmpc_real_t thresh;
    int i, j;
    for (i = 0; i < n; ++i) {
        auvmpc_real_t v = AUVMPC_FABS(a[i * lda + i]);
        if (v > dmax) {
            dmax = v;
        }
    }
    thresh = rel_tol * dmax;
    for (j = 0; j < n; ++j) {
        auvmpc_real_t *row_j = a + j * lda;
        auvmpc_real_t pivot = row_j[j] - auvmpc_la_dot(row_j, row_j, j);
        if (!(pivot > thresh) || !(pivot > AUVMPC_R(0.0))) {
            return -1;
        }
        pivot = AUVMPC_SQRT(pivot);
        row_j[j] = pivot;
        for (i = j + 1; i < n; ++i) {
            auvmpc_real_t *row_i = a + i * lda;
            row_i[j] = (row_i[j] - auvmpc_la_dot(row_i, row_j, j)) / pivot;
        }
        for (i = j + 1; i < n; ++i) {
            row_j[i] = AUVMPC_R(0.0);
        }
    }
    return 0;
}

void auvmpc_la_lower_inverse_transpose(auvmpc_real_t *a, int n, int lda)
{
    int i, j;
    /* Column j of X = L^-1 solves L x = e_j by forward substitution. It is
     * stored transposed, in row j of the upper triangle, which is where L^-T
     * keeps it; the strict lower triangle (L) is read but never written until
     * the end, and the diagonal becomes 1 / L_ii = X_ii first. */
    for (i = 0; i < n; ++i) {
        a[i * lda + i] = AUVMPC_R(1.0) / a[i * lda + i];
    }
    for (j = 0; j < n; ++j) {
        auvmpc_real_t *x = a + j * lda; /* x[k] = X_kj for k > j, X_jj on the diagonal */
        for (i = j + 1; i < n; ++i) {
            const auvmpc_real_t *l_row = a + i * lda;
            auvmpc_real_t acc = l_row[j] * x[j] + auvmpc_la_dot(l_row + j + 1, x + j + 1, i - j - 1);
            x[i] = -acc * l_row[i];
        }
    }
    for (i = 0; i < n; ++i) {
        for (j = 0; j < i; ++j) {
            a[i * lda + j] = AUVMPC_R(0.0);
        }
    }
}

void auvmpc_la_givens(auvmpc_real_t a, auvmpc_real_t b, auvmpc_real_t *c, auvmpc_real_t *s,
                      auvmpc_real_t *rho)
{
    auvmpc_real_t abs_a = AUVMPC_FABS(a);
    auvmpc_real_t abs_b = AUVMPC_FABS(b);
    if (b == AUVMPC_R(0.0)) {
        *c = (a < AUVMPC_R(0.0)) ? AUVMPC_R(-1.0) : AUVMPC_R(1.0);
        *s = AUVMPC_R(0.0);
        *rho = abs_a;
    } else if (abs_a >= abs_b) {
        auvmpc_real_t t = b / a;
        auvmpc_real_t h = AUVMPC_SQRT(AUVMPC_R(1.0) + t * t);
        auvmpc_real_t sign = (a < AUVMPC_R(0.0)) ? AUVMPC_R(-1.0) : AUVMPC_R(1.0);
        *c = sign / h;
        *s = *c * t;
        *rho = abs_a * h;
    } else {
        auvmpc_real_t t = a / b;
        auvmpc_real_t h = AUVMPC_SQRT(AUVMPC_R(1.0) + t * t);
        auvmpc_real_t sign = (b < AUVMPC_R(0.0)) ? AUVMPC_R(-1.0) : AUVMPC_R(1.0);
        *s = sign / h;
        *c = *s * t;
        *rho = abs_b * h;
    }
}

void auvmpc_la_rotate_columns(auvmpc_real_t *a, int nrow, int lda, int j, auvmpc_real_t c,
                              auvmpc_real_t s)
{
    auvmpc_real_t *p = a + j;
    const auvmpc_real_t *end = p + (ptrdiff_t)nrow * lda;
    for (; p < end; p += lda) {
        auvmpc_real_t v0 = p[0];
        auvmpc_real_t v1 = p[1];
        p[0] = c * v0 + s * v1;
        p[1] = c * v1 - s * v0;
    }
}
