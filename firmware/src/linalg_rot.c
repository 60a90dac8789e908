/* Dense linear algebra kernels of the QP solver's main path (see linalg.h):
 * the row norms, the inverse factor and the rotations. Apart from linalg.c
 * so that the Cortex-M4F image builds them at -Os: the steady step's fast
 * path (docs/qp.md, section 10) needs only the factor (linalg.c, -O2). */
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
    if (acc != acc) {
        return acc; /* a NaN entry: the rescaling below would skip it and answer 0 */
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

void auvmpc_la_norm2(const auvmpc_real_t *a0, const auvmpc_real_t *a1, int n, auvmpc_real_t *r0,
                     auvmpc_real_t *r1)
{
    /* auvmpc_la_dot(a, a, n) of both rows with every entry loaded once. */
    auvmpc_real_t s0 = AUVMPC_R(0.0), s1 = AUVMPC_R(0.0), s2 = AUVMPC_R(0.0), s3 = AUVMPC_R(0.0);
    auvmpc_real_t t0 = AUVMPC_R(0.0), t1 = AUVMPC_R(0.0), t2 = AUVMPC_R(0.0), t3 = AUVMPC_R(0.0);
    const auvmpc_real_t *p0 = a0;
    const auvmpc_real_t *p1 = a1;
    const auvmpc_real_t *end4 = a0 + (n / 4) * 4;
    const auvmpc_real_t *end = a0 + (n > 0 ? n : 0);
    auvmpc_real_t acc0, acc1;
    for (; p0 < end4; p0 += 4, p1 += 4) {
        auvmpc_real_t u0 = p0[0], u1 = p0[1], u2 = p0[2], u3 = p0[3];
        auvmpc_real_t v0 = p1[0], v1 = p1[1], v2 = p1[2], v3 = p1[3];
        s0 += u0 * u0;
        s1 += u1 * u1;
        s2 += u2 * u2;
        s3 += u3 * u3;
        t0 += v0 * v0;
        t1 += v1 * v1;
        t2 += v2 * v2;
        t3 += v3 * v3;
    }
    for (; p0 < end; ++p0, ++p1) {
        auvmpc_real_t u = *p0, v = *p1;
        s0 += u * u;
        t0 += v * v;
    }
    acc0 = (s0 + s1) + (s2 + s3);
    acc1 = (t0 + t1) + (t2 + t3);
    /* Outside the plain range auvmpc_la_norm recomputes the same sum and
     * rescales: the rare case calls it. */
    *r0 = (acc0 > AUVMPC_R(1e-30) && acc0 < AUVMPC_R(1e30)) ? AUVMPC_SQRT(acc0) : auvmpc_la_norm(a0, n);
    *r1 = (acc1 > AUVMPC_R(1e-30) && acc1 < AUVMPC_R(1e30)) ? AUVMPC_SQRT(acc1) : auvmpc_la_norm(a1, n);
}

/* Two consecutive steps of the forward substitution of L^-T, rows i and i+1
 * of L (l0, l1) against x (column j of L^-1, entries j..i-1 known):
 *   acc_i   = l0[j] x[j] + dot(l0 + j+1, x + j+1, len),       len = i-j-1,
 *   acc_i+1 = l1[j] x[j] + dot(l1 + j+1, x + j+1, len + 1),
 * with x[i] = -acc_i l0[i] known before acc_i+1 needs it. The common blocks
 * of four share the loads of x; each sum keeps auvmpc_la_dot's partial sums
 * and their order, so both are bit for bit those of two separate calls.
 * Stores x[i] and x[i+1]. */
static void lower_row_pair(const auvmpc_real_t *l0, const auvmpc_real_t *l1, auvmpc_real_t *x,
                           int j, int len)
{
    auvmpc_real_t s0 = AUVMPC_R(0.0), s1 = AUVMPC_R(0.0), s2 = AUVMPC_R(0.0), s3 = AUVMPC_R(0.0);
    auvmpc_real_t t0 = AUVMPC_R(0.0), t1 = AUVMPC_R(0.0), t2 = AUVMPC_R(0.0), t3 = AUVMPC_R(0.0);
    const auvmpc_real_t *a0 = l0 + j + 1;
    const auvmpc_real_t *a1 = l1 + j + 1;
    const auvmpc_real_t *b = x + j + 1;
    const auvmpc_real_t *end4 = b + (len / 4) * 4;
    const auvmpc_real_t *end0 = b + len;
    auvmpc_real_t acc0;
    auvmpc_real_t acc1;
    for (; b < end4; a0 += 4, a1 += 4, b += 4) {
        auvmpc_real_t b0 = b[0], b1 = b[1], b2 = b[2], b3 = b[3];
        s0 += a0[0] * b0;
        s1 += a0[1] * b1;
        s2 += a0[2] * b2;
        s3 += a0[3] * b3;
        t0 += a1[0] * b0;
        t1 += a1[1] * b1;
        t2 += a1[2] * b2;
        t3 += a1[3] * b3;
    }
    /* Row i: the remainder (< 4 entries) goes into the first partial sum. */
    {
        const auvmpc_real_t *p = a0;
        const auvmpc_real_t *q = b;
        for (; q < end0; ++p, ++q) {
            s0 += *p * *q;
        }
    }
    acc0 = l0[j] * x[j] + ((s0 + s1) + (s2 + s3));
    x[j + 1 + len] = -acc0 * l0[j + 1 + len];
    /* Row i+1: len + 1 - 4 * blocks entries are left, 1..4: a last full
     * block when there are four, else the remainder into t0. */
    if (end0 + 1 - b == 4) {
        t0 += a1[0] * b[0];
        t1 += a1[1] * b[1];
        t2 += a1[2] * b[2];
        t3 += a1[3] * b[3];
    } else {
        const auvmpc_real_t *end1 = end0 + 1;
        for (; b < end1; ++a1, ++b) {
            t0 += *a1 * *b;
        }
    }
    acc1 = l1[j] * x[j] + ((t0 + t1) + (t2 + t3));
    x[j + 2 + len] = -acc1 * l1[j + 2 + len];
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
        for (i = j + 1; i + 1 < n; i += 2) {
            lower_row_pair(a + i * lda, a + (i + 1) * lda, x, j, i - j - 1);
        }
        if (i < n) {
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

void auvmpc_la_rotate_sweep(auvmpc_real_t *a, int nrow, int lda, int lo, int top,
                            const auvmpc_real_t *c, const auvmpc_real_t *s)
{
    /* Each entry sees the same operations, in the same order, as from
     * auvmpc_la_rotate_columns(a, nrow, lda, j - 1, c[j], s[j]) for j = top
     * down to lo + 1; column j's running value stays in a register between
     * rotations j + 1 and j, and two rows share the loads of c[j], s[j]. */
    int i;
    for (i = 0; i + 1 < nrow; i += 2) {
        auvmpc_real_t *p0 = a + i * lda;
        auvmpc_real_t *p1 = p0 + lda;
        auvmpc_real_t v0 = p0[top];
        auvmpc_real_t v1 = p1[top];
        int j;
        for (j = top; j > lo; --j) {
            auvmpc_real_t cj = c[j];
            auvmpc_real_t sj = s[j];
            auvmpc_real_t a0 = p0[j - 1];
            auvmpc_real_t a1 = p1[j - 1];
            p0[j] = cj * v0 - sj * a0;
            v0 = cj * a0 + sj * v0;
            p1[j] = cj * v1 - sj * a1;
            v1 = cj * a1 + sj * v1;
        }
        p0[lo] = v0;
        p1[lo] = v1;
    }
    if (i < nrow) {
        auvmpc_real_t *p0 = a + i * lda;
        auvmpc_real_t v0 = p0[top];
        int j;
        for (j = top; j > lo; --j) {
            auvmpc_real_t a0 = p0[j - 1];
            p0[j] = c[j] * v0 - s[j] * a0;
            v0 = c[j] * a0 + s[j] * v0;
        }
        p0[lo] = v0;
    }
}
