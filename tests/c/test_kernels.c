/* cmocka tests of the fast kernels of linalg.h and model.h against their
 * independent twins (tests/c/ref_kernels.h, docs/kernels.md):
 *
 *  - auvmpc_la_dot and auvmpc_la_dot2 ("bit for bit" the same four partial
 *    sums): equal, bit for bit, to ref_dot4; to a plain long double sum to
 *    n eps sum |a b|;
 *  - auvmpc_la_norm2 ("bit for bit those of auvmpc_la_norm"): equal to
 *    auvmpc_la_norm bit for bit, also in its rescaled range; both within
 *    a few eps of a long double norm;
 *  - auvmpc_la_cholesky (2 x 2 register blocks, "bit for bit the
 *    column-by-column factor"): equal, bit for bit, to a left-looking
 *    Cholesky written here on ref_dot4, with and without a slack's zero
 *    last row, and failing where it fails; L L' within n eps of A;
 *  - auvmpc_la_rotate_sweep ("bit for bit the same as those calls") and
 *    auvmpc_la_rotate_columns: equal, bit for bit, to a plain sequence of
 *    rotations written here;
 *  - auvmpc_model_j_sc / auvmpc_model_current_body_sc ("the same bits" as
 *    the functions of the angles): equal bit for bit; J, the current, C, D
 *    and g within a few eps of the twin's double-precision model.
 * Random data from a fixed LCG; double and float builds. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "auvmpc/model.h"

#include "../../firmware/src/linalg.h"
#include "ref_kernels.h"

#define N AUVMPC_NDOF
#define LEN_MAX 67

static unsigned long rng_state = 4242u;

static double uniform(double lo, double hi)
{
    rng_state = (rng_state * 1103515245u + 12345u) & 0x7fffffffu;
    return lo + (hi - lo) * (double)rng_state / 2147483648.0;
}

static void random_vec(auvmpc_real_t *v, int n, double mag)
{
    int i;
    for (i = 0; i < n; ++i) {
        v[i] = (auvmpc_real_t)(mag * uniform(-1, 1));
    }
}

static void test_dot_and_dot2_are_the_four_sum_twin(void **state)
{
    auvmpc_real_t a0[LEN_MAX];
    auvmpc_real_t a1[LEN_MAX];
    auvmpc_real_t b[LEN_MAX];
    int n;
    int trial;
    (void)state;
    for (n = 0; n < LEN_MAX; ++n) {
        for (trial = 0; trial < 5; ++trial) {
            auvmpc_real_t r0;
            auvmpc_real_t r1;
            long double exact = 0;
            long double mag = 0;
            int k;
            random_vec(a0, n, 10);
            random_vec(a1, n, 0.01);
            random_vec(b, n, 3);
            auvmpc_la_dot2(a0, a1, b, n, &r0, &r1);
            assert_true(auvmpc_la_dot(a0, b, n) == ref_dot4(a0, b, n));
            assert_true(r0 == ref_dot4(a0, b, n));
            assert_true(r1 == ref_dot4(a1, b, n));
            for (k = 0; k < n; ++k) {
                exact += (long double)a0[k] * (long double)b[k];
                mag += fabsl((long double)a0[k] * (long double)b[k]);
            }
            assert_true(fabsl((long double)r0 - exact) <= (long double)(n + 1) * (long double)AUVMPC_EPS * mag);
        }
    }
}

static void test_norm2_is_norm_bit_for_bit(void **state)
{
    static const double mags[] = {1.0, 1e-20, 1e20, 1e-200, 1e200, 0.0};
    auvmpc_real_t a0[LEN_MAX];
    auvmpc_real_t a1[LEN_MAX];
    size_t m;
    int n;
    (void)state;
    for (m = 0; m < sizeof mags / sizeof mags[0]; ++m) {
        /* Magnitudes beyond the float range are left to the double build. */
        if (sizeof(auvmpc_real_t) == 4 && (mags[m] > 1e30 || (mags[m] < 1e-30 && mags[m] > 0))) {
            continue;
        }
        for (n = 0; n < LEN_MAX; ++n) {
            auvmpc_real_t r0;
            auvmpc_real_t r1;
            long double s0 = 0;
            int k;
            random_vec(a0, n, mags[m]);
            random_vec(a1, n, 1.0);
            auvmpc_la_norm2(a0, a1, n, &r0, &r1);
            assert_true(r0 == auvmpc_la_norm(a0, n));
            assert_true(r1 == auvmpc_la_norm(a1, n));
            for (k = 0; k < n; ++k) {
                s0 += (long double)a0[k] * (long double)a0[k];
            }
            assert_true(fabsl((long double)r0 - sqrtl(s0)) <= 4 * (long double)n * (long double)AUVMPC_EPS * sqrtl(s0));
        }
    }
}

/* Rotation (c, s) of columns j, j+1 of an nrow x lda matrix, written plainly. */
static void twin_rotate(auvmpc_real_t *a, int nrow, int lda, int j, auvmpc_real_t c, auvmpc_real_t s)
{
    int i;
    for (i = 0; i < nrow; ++i) {
        const auvmpc_real_t x = a[i * lda + j];
        const auvmpc_real_t y = a[i * lda + j + 1];
        a[i * lda + j] = c * x + s * y;
        a[i * lda + j + 1] = c * y - s * x;
    }
}

static void test_rotations_are_the_plain_sequence(void **state)
{
    enum { ROWS = 9, LDA = 12 };
    auvmpc_real_t a[ROWS * LDA];
    auvmpc_real_t b[ROWS * LDA];
    auvmpc_real_t c[LDA];
    auvmpc_real_t s[LDA];
    int nrow;
    int lo;
    int top;
    (void)state;
    for (nrow = 1; nrow <= ROWS; ++nrow) {
        for (lo = 0; lo < LDA; ++lo) {
            for (top = lo; top < LDA; ++top) {
                int j;
                int k;
                random_vec(a, ROWS * LDA, 5);
                memcpy(b, a, sizeof a);
                for (j = 0; j < LDA; ++j) {
                    const double th = uniform(-3.2, 3.2);
                    c[j] = (auvmpc_real_t)cos(th);
                    s[j] = (auvmpc_real_t)sin(th);
                }
                auvmpc_la_rotate_sweep(a, nrow, LDA, lo, top, c, s);
                for (j = top; j > lo; --j) {
                    twin_rotate(b, nrow, LDA, j - 1, c[j], s[j]);
                }
                for (k = 0; k < ROWS * LDA; ++k) {
                    assert_true(a[k] == b[k]);
                }
                if (top > lo) {
                    auvmpc_la_rotate_columns(a, nrow, LDA, lo, c[lo + 1], s[lo + 1]);
                    twin_rotate(b, nrow, LDA, lo, c[lo + 1], s[lo + 1]);
                    for (k = 0; k < ROWS * LDA; ++k) {
                        assert_true(a[k] == b[k]);
                    }
                }
            }
        }
    }
}

/* |lib - twin| <= tol (1 + |twin|) entrywise. */
static void assert_near(const auvmpc_real_t *lib, const double *twin, int count, double tol)
{
    int i;
    for (i = 0; i < count; ++i) {
        if (!(fabs((double)lib[i] - twin[i]) <= tol * (1 + fabs(twin[i])))) {
            print_error("entry %d: library %.17g, twin %.17g\n", i, (double)lib[i], twin[i]);
            fail();
        }
    }
}

#define CHOL_MAX 26

/* Left-looking Cholesky, one column at a time, every sum ref_dot4's. */
static int twin_cholesky(auvmpc_real_t *a, int n, int lda, auvmpc_real_t rel_tol)
{
    int i, j;
    for (j = 0; j < n; ++j) {
        auvmpc_real_t *rj = a + j * lda;
        const auvmpc_real_t pivot = rj[j] - ref_dot4(rj, rj, j);
        if (!(pivot > rel_tol * rj[j]) || !(pivot > 0)) { /* relative to its own diagonal */
            return -1;
        }
        rj[j] = (auvmpc_real_t)sqrt((double)pivot);
        for (i = j + 1; i < n; ++i) {
            auvmpc_real_t *ri = a + i * lda;
            ri[j] = (ri[j] - ref_dot4(ri, rj, j)) / rj[j];
        }
    }
    return 0;
}

static void test_cholesky_is_the_column_twin(void **state)
{
    static auvmpc_real_t b[CHOL_MAX * CHOL_MAX];
    static auvmpc_real_t a[CHOL_MAX * (CHOL_MAX + 2)];
    static auvmpc_real_t l1[CHOL_MAX * (CHOL_MAX + 2)];
    static auvmpc_real_t l2[CHOL_MAX * (CHOL_MAX + 2)];
    const auvmpc_real_t tol = AUVMPC_R(1024.0) * AUVMPC_EPS;
    int trial;
    int failed = 0;
    (void)state;
    for (trial = 0; trial < 400; ++trial) {
        const int n = 1 + trial % CHOL_MAX;
        const int lda = n + (trial / CHOL_MAX) % 3;
        int i, j, k;
        random_vec(b, n * n, 1);
        for (i = 0; i < n; ++i) {
            for (j = 0; j < n; ++j) {
                long double acc = i == j ? 0.5L : 0.0L;
                for (k = 0; k < n; ++k) {
                    acc += (long double)b[i * n + k] * (long double)b[j * n + k];
                }
                a[i * lda + j] = (auvmpc_real_t)acc;
            }
        }
        if (trial % 3 == 0 && n > 1) { /* a slack: zeros left of the last diagonal entry */
            for (j = 0; j < n - 1; ++j) {
                a[(n - 1) * lda + j] = 0;
                a[j * lda + n - 1] = 0;
            }
        }
        if (trial % 7 == 0 && n > 2) { /* not positive definite */
            a[2 * lda + 2] = -1;
        }
        memcpy(l1, a, sizeof(auvmpc_real_t) * (size_t)(n * lda));
        memcpy(l2, a, sizeof(auvmpc_real_t) * (size_t)(n * lda));
        {
            const int r_twin = twin_cholesky(l1, n, lda, tol);
            const int r_lib = auvmpc_la_cholesky(l2, n, lda, tol);
            assert_int_equal(r_lib, r_twin);
            if (r_lib != 0) {
                failed += 1;
                continue;
            }
        }
        for (i = 0; i < n; ++i) {
            assert_memory_equal(l1 + i * lda, l2 + i * lda, sizeof(auvmpc_real_t) * (size_t)(i + 1));
            for (j = 0; j <= i; ++j) {
                long double acc = 0;
                long double mag = 0;
                for (k = 0; k <= j; ++k) {
                    acc += (long double)l2[i * lda + k] * (long double)l2[j * lda + k];
                    mag += fabsl((long double)l2[i * lda + k] * (long double)l2[j * lda + k]);
                }
                assert_true(fabsl(acc - (long double)a[i * lda + j]) <= (long double)(4 * n) * (long double)AUVMPC_EPS * (mag + 1));
            }
        }
    }
    assert_true(failed > 0); /* the not-positive-definite cases were seen */
}

static void test_model_against_the_twin(void **state)
{
    /* A few eps of the precision (the float build's sinf/cosf against sin/cos). */
    const double tol = 16 * (double)AUVMPC_EPS;
    auvmpc_vehicle_t v;
    int trial;
    (void)state;
    auvmpc_vehicle_default(&v);
    for (trial = 0; trial < 500; ++trial) {
        auvmpc_real_t eta[N];
        auvmpc_real_t nu[N];
        auvmpc_real_t sc[4];
        auvmpc_real_t vc[3];
        auvmpc_real_t j[N * N];
        auvmpc_real_t j_sc[N * N];
        auvmpc_real_t out[N * N];
        auvmpc_real_t cur[N];
        auvmpc_real_t cur_sc[N];
        double nu_d[N];
        double vc_d[3];
        double twin[N * N];
        int k;
        random_vec(eta, N, 3);
        random_vec(nu, N, 2);
        random_vec(vc, 3, 0.5);
        eta[3] = (auvmpc_real_t)uniform(-1.5, 1.5);
        for (k = 0; k < N; ++k) {
            nu_d[k] = (double)nu[k];
        }
        for (k = 0; k < 3; ++k) {
            vc_d[k] = (double)vc[k];
        }
        /* The functions of sines are the functions of the angles, bit for bit. */
        sc[0] = (auvmpc_real_t)(sizeof(auvmpc_real_t) == 4 ? (double)sinf((float)eta[3]) : sin((double)eta[3]));
        sc[1] = (auvmpc_real_t)(sizeof(auvmpc_real_t) == 4 ? (double)cosf((float)eta[3]) : cos((double)eta[3]));
        sc[2] = (auvmpc_real_t)(sizeof(auvmpc_real_t) == 4 ? (double)sinf((float)eta[4]) : sin((double)eta[4]));
        sc[3] = (auvmpc_real_t)(sizeof(auvmpc_real_t) == 4 ? (double)cosf((float)eta[4]) : cos((double)eta[4]));
        auvmpc_model_j(eta, j);
        auvmpc_model_j_sc(sc, j_sc);
        assert_memory_equal(j, j_sc, sizeof j);
        auvmpc_model_current_body(eta, vc, cur);
        auvmpc_model_current_body_sc(sc, vc, cur_sc);
        assert_memory_equal(cur, cur_sc, sizeof cur);
        /* The model against the twin's. */
        ref_j((double)eta[3], (double)eta[4], twin);
        assert_near(j, twin, N * N, tol);
        ref_current_body((double)eta[3], (double)eta[4], vc_d, twin);
        assert_near(cur, twin, N, tol);
        auvmpc_model_c(&v, nu, out);
        ref_c(&v, nu_d, twin);
        assert_near(out, twin, N * N, tol * 200); /* entries up to 265 * 2 */
        auvmpc_model_d(&v, nu, out);
        ref_d(&v, nu_d, twin);
        assert_near(out, twin, N * N, tol * 200);
        auvmpc_model_g(&v, eta, out);
        ref_g(&v, (double)eta[3], twin);
        assert_near(out, twin, N, tol * 40);
        assert_true(fabs((double)auvmpc_wrap_pi(eta[4] * 3) - ref_wrap_pi((double)(eta[4] * 3))) <= tol * 10);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dot_and_dot2_are_the_four_sum_twin),
        cmocka_unit_test(test_norm2_is_norm_bit_for_bit),
        cmocka_unit_test(test_rotations_are_the_plain_sequence),
        cmocka_unit_test(test_cholesky_is_the_column_twin),
        cmocka_unit_test(test_model_against_the_twin),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
