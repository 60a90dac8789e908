/*
 * cmocka tests of the dense QP solver (firmware/src/qp*.c): known optima,
 * degenerate and redundant constraints, infeasible sets, non-convex H, warm
 * start against cold start, iteration limit, every bad-input case,
 * determinism. Built in double and in float; tolerances follow AUVMPC_EPS.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "auvmpc/qp.h"

typedef auvmpc_real_t real;

/* Solution tolerance for well-conditioned problems of this file: 1e-9 in
 * double, about 1.2e-3 in float (1e4 machine epsilons). */
#ifdef AUVMPC_SINGLE_PRECISION
#define TOL ((real)1e4 * AUVMPC_EPS)
#else
#define TOL ((real)1e-9)
#endif

#define SENTINEL ((real)-12345.0)

static auvmpc_qp_problem_t prob;
static auvmpc_qp_problem_t prob2;
static auvmpc_qp_workspace_t work;
static auvmpc_qp_info_t info;

static double absd(double v)
{
    return v < 0.0 ? -v : v;
}

static void assert_close(real got, double want, double tol)
{
    double g = (double)got;
    if (!(absd(g - want) <= tol * (1.0 + absd(want)))) {
        fail_msg("got %.12g, want %.12g (tol %.3g)", g, want, tol);
    }
}

/* Empty problem of size n x m: H = I, f = 0, no bounds, zero rows. */
static void problem_init(auvmpc_qp_problem_t *p, int n, int m)
{
    int i;
    memset(p, 0, sizeof *p);
    p->n = n;
    p->m = m;
    for (i = 0; i < n; ++i) {
        p->H[i * n + i] = (real)1.0;
        p->lb[i] = -AUVMPC_QP_INF;
        p->ub[i] = AUVMPC_QP_INF;
    }
}

static auvmpc_err_t solve(const auvmpc_qp_problem_t *p, const int16_t *warm, int n_warm, real *x)
{
    return auvmpc_qp_solve(p, NULL, warm, n_warm, &work, x, &info);
}

static bool in_active(int16_t idx)
{
    int i;
    for (i = 0; i < info.n_active; ++i) {
        if (info.active[i] == idx) {
            return true;
        }
    }
    return false;
}

/* ----------------------------------------------------------- known optima */

static void test_unconstrained(void **state)
{
    real x[3];
    (void)state;
    problem_init(&prob, 3, 0);
    prob.H[0] = (real)4.0;
    prob.H[3] = (real)1.0; /* H[1][0] */
    prob.H[4] = (real)3.0;
    prob.H[8] = (real)2.0;
    prob.f[0] = (real)-1.0;
    prob.f[1] = (real)2.0;
    prob.f[2] = (real)-4.0;
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    assert_int_equal(info.n_active, 0);
    assert_int_equal(info.iterations, 0);
    /* [[4,1],[1,3]] x = [1,-2] -> x = [5/11, -9/11]; 2 x3 = 4 -> x3 = 2. */
    assert_close(x[0], 5.0 / 11.0, TOL);
    assert_close(x[1], -9.0 / 11.0, TOL);
    assert_close(x[2], 2.0, TOL);
    /* objective = 1/2 x'Hx + f'x = -1/2 x' H x at the unconstrained optimum */
    assert_close(info.objective, -0.5 * (5.0 / 11.0 * 1.0 + (-9.0 / 11.0) * -2.0 + 2.0 * 4.0), TOL);
}

static void test_one_row(void **state)
{
    real x[2];
    (void)state;
    problem_init(&prob, 2, 1);
    prob.f[0] = (real)-1.0;
    prob.f[1] = (real)-1.0;
    prob.A[0] = (real)1.0;
    prob.A[1] = (real)1.0;
    prob.b[0] = (real)1.0;
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    assert_close(x[0], 0.5, TOL);
    assert_close(x[1], 0.5, TOL);
    assert_int_equal(info.n_active, 1);
    assert_int_equal(info.active[0], 2 * 2 + 0);
    assert_close(info.lambda[0], 0.5, TOL);
    assert_close(info.objective, -0.75, TOL);
}

/* The fuzzer's finding (tests/fuzz/seeds/qp/far_unconstrained_minimum):
 * min 5e-4 x^2 + 115 x, -6.1 x <= 1, 7.6 x <= 0 and eleven zero rows. The
 * unconstrained minimiser -1.15e5 is the first iterate; the step to the
 * optimum -1/6.1 cancelled two float ulps of it (x = -0.1797, the active row
 * violated by 0.096). The solver now recomputes the optimum of the final
 * active set: the active row holds to the tolerance of the build. A 3-D
 * version with two active rows and a free direction checks the null-space
 * part of the recomputation. */
static void test_far_unconstrained_minimum(void **state)
{
    real x[3];
    (void)state;
    problem_init(&prob, 1, 13);
    prob.H[0] = (real)1e-3;
    prob.f[0] = (real)115.0;
    prob.A[0] = (real)-6.1;
    prob.b[0] = (real)1.0;
    prob.A[1] = (real)7.6;
    prob.b[1] = (real)0.0;
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    assert_true(in_active(2));
    assert_close(x[0], -1.0 / (double)(real)6.1, TOL);
    assert_close(info.lambda[0], (115.0 + 1e-3 * (double)x[0]) / (double)(real)6.1, TOL);

    /* H = diag(1e-3, 1e-3, 1), f = (100, -80, 1): rows x0 >= -0.25 and
     * x1 <= 0.5 active, x2 free at -1. */
    problem_init(&prob, 3, 2);
    prob.H[0] = (real)1e-3;
    prob.H[4] = (real)1e-3;
    prob.f[0] = (real)100.0;
    prob.f[1] = (real)-80.0;
    prob.f[2] = (real)1.0;
    prob.A[0] = (real)-1.0;
    prob.b[0] = (real)0.25;
    prob.A[3 + 1] = (real)1.0;
    prob.b[1] = (real)0.5;
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    assert_int_equal(info.n_active, 2);
    assert_close(x[0], -0.25, TOL);
    assert_close(x[1], 0.5, TOL);
    assert_close(x[2], -1.0, TOL);
}

static void test_box_only(void **state)
{
    real x[3];
    (void)state;
    problem_init(&prob, 3, 0);
    prob.H[0] = (real)1.0;
    prob.H[4] = (real)2.0;
    prob.H[8] = (real)1.0;
    prob.f[0] = (real)-4.0; /* unconstrained x0 = 4 -> ub 1 */
    prob.f[1] = (real)4.0;  /* x1 = -2 -> lb -1 */
    prob.f[2] = (real)0.25; /* x2 = -0.25, inside */
    prob.lb[0] = prob.lb[1] = prob.lb[2] = (real)-1.0;
    prob.ub[0] = prob.ub[1] = prob.ub[2] = (real)1.0;
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    assert_close(x[0], 1.0, TOL);
    assert_close(x[1], -1.0, TOL);
    assert_close(x[2], -0.25, TOL);
    assert_int_equal(info.n_active, 2);
    assert_true(in_active(3 + 0)); /* x0 <= ub0 */
    assert_true(in_active(1));     /* x1 >= lb1 */
}

/* Equality by lb = ub, with a coupled H: x0 fixed, x1 free minimiser. */
static void test_fixed_variable(void **state)
{
    real x[2];
    (void)state;
    problem_init(&prob, 2, 0);
    prob.H[0] = (real)2.0;
    prob.H[2] = (real)1.0;
    prob.H[3] = (real)2.0;
    prob.f[0] = (real)1.0;
    prob.f[1] = (real)1.0;
    prob.lb[0] = prob.ub[0] = (real)3.0;
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    assert_close(x[0], 3.0, TOL);
    /* 2 x1 + x0 + 1 = 0 -> x1 = -2 */
    assert_close(x[1], -2.0, TOL);
}

/* Optimum at a vertex where more constraints meet than there are variables,
 * plus exactly repeated and scaled copies of the same row. */
static void test_degenerate_and_redundant(void **state)
{
    real x[2];
    int i;
    (void)state;
    problem_init(&prob, 2, 6);
    prob.f[0] = (real)-1.0;
    prob.f[1] = (real)-2.0;
    /* x0 <= 0, x1 <= 0, x0 + x1 <= 0, x0 + x1 <= 0 (again), 2x0 + 2x1 <= 0, x0 + 2 x1 <= 0 */
    {
        const real rows[6][2] = {{1, 0}, {0, 1}, {1, 1}, {1, 1}, {2, 2}, {1, 2}};
        for (i = 0; i < 6; ++i) {
            prob.A[2 * i] = rows[i][0];
            prob.A[2 * i + 1] = rows[i][1];
            prob.b[i] = (real)0.0;
        }
    }
    prob.ub[0] = (real)0.0; /* and a bound equal to row 0 */
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    assert_close(x[0], 0.0, TOL);
    assert_close(x[1], 0.0, TOL);
    assert_true(info.n_active <= 2);
    for (i = 0; i < info.n_active; ++i) {
        assert_true(info.lambda[i] >= (real)0.0);
    }
}

/* A redundant row that is implied but not active. */
static void test_redundant_inactive(void **state)
{
    real x[2];
    (void)state;
    problem_init(&prob, 2, 2);
    prob.f[0] = (real)-2.0;
    prob.f[1] = (real)-2.0;
    prob.A[0] = (real)1.0; /* x0 + x1 <= 1 */
    prob.A[1] = (real)1.0;
    prob.b[0] = (real)1.0;
    prob.A[2] = (real)1.0; /* x0 + x1 <= 5 */
    prob.A[3] = (real)1.0;
    prob.b[1] = (real)5.0;
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    assert_close(x[0], 0.5, TOL);
    assert_close(x[1], 0.5, TOL);
    assert_int_equal(info.n_active, 1);
    assert_int_equal(info.active[0], 4);
}

/* A case where the dual method adds a constraint that it must drop again
 * (found by searching small integer problems): min 1/2|x - (-2,-3)|^2 s.t.
 * -x0 - x1 <= -1, -x0 + x1 <= -1, x0 - 2 x1 <= -2; optimum (4, 3) with the
 * last two rows active. */
static void test_needs_drop(void **state)
{
    real x[2];
    const real rows[3][3] = {{-1, -1, -1}, {-1, 1, -1}, {1, -2, -2}};
    int i;
    (void)state;
    problem_init(&prob, 2, 3);
    prob.f[0] = (real)2.0;
    prob.f[1] = (real)3.0;
    for (i = 0; i < 3; ++i) {
        prob.A[2 * i] = rows[i][0];
        prob.A[2 * i + 1] = rows[i][1];
        prob.b[i] = rows[i][2];
    }
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    assert_close(x[0], 4.0, TOL);
    assert_close(x[1], 3.0, TOL);
    assert_int_equal(info.n_active, 2);
    assert_true(in_active(4 + 1) && in_active(4 + 2));
    assert_true(info.iterations > info.n_active); /* at least one drop */
    /* KKT: x - c + sum lambda_j a_j = 0 */
    {
        double g0 = (double)x[0] + 2.0, g1 = (double)x[1] + 3.0;
        for (i = 0; i < info.n_active; ++i) {
            int row = info.active[i] - 4;
            g0 += (double)info.lambda[i] * (double)rows[row][0];
            g1 += (double)info.lambda[i] * (double)rows[row][1];
            assert_true(info.lambda[i] > (real)0.0);
        }
        assert_close((real)g0, 0.0, TOL);
        assert_close((real)g1, 0.0, TOL);
    }
}

/* ------------------------------------------------------------ infeasible */

static void expect_infeasible(void)
{
    real x[3];
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_INFEASIBLE);
}

static void test_infeasible_rows(void **state)
{
    (void)state;
    problem_init(&prob, 2, 2);
    prob.A[0] = (real)1.0; /* x0 <= -1 */
    prob.b[0] = (real)-1.0;
    prob.A[2] = (real)-1.0; /* -x0 <= -1 */
    prob.b[1] = (real)-1.0;
    expect_infeasible();
}

static void test_infeasible_bounds(void **state)
{
    (void)state;
    problem_init(&prob, 2, 0);
    prob.lb[1] = (real)1.0;
    prob.ub[1] = (real)0.5;
    expect_infeasible();
}

static void test_infeasible_mixed(void **state)
{
    (void)state;
    /* x0 + x1 + x2 <= -1 with x >= 0 */
    problem_init(&prob, 3, 1);
    prob.A[0] = prob.A[1] = prob.A[2] = (real)1.0;
    prob.b[0] = (real)-1.0;
    prob.lb[0] = prob.lb[1] = prob.lb[2] = (real)0.0;
    expect_infeasible();
}

static void test_infeasible_zero_row(void **state)
{
    (void)state;
    problem_init(&prob, 2, 1);
    prob.b[0] = (real)-1.0; /* 0 <= -1 */
    expect_infeasible();
    prob.b[0] = (real)1.0; /* 0 <= 1: no constraint */
    {
        real x[2];
        assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
        assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    }
}

static void test_infeasible_infinite_bound(void **state)
{
    (void)state;
    problem_init(&prob, 2, 0);
    prob.lb[0] = (real)INFINITY;
    expect_infeasible();
}

/* ------------------------------------------------------------ not convex */

static void test_not_convex(void **state)
{
    real x[2] = {SENTINEL, SENTINEL};
    (void)state;
    problem_init(&prob, 2, 0);
    prob.H[3] = (real)-1.0; /* indefinite */
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_NOT_CONVEX);
    assert_true(x[0] == SENTINEL && x[1] == SENTINEL);
    /* singular (positive semidefinite): [[1,1],[1,1]] */
    problem_init(&prob, 2, 0);
    prob.H[1] = prob.H[2] = (real)1.0;
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_NOT_CONVEX);
    assert_true(x[0] == SENTINEL && x[1] == SENTINEL);
    /* zero H */
    problem_init(&prob, 2, 0);
    prob.H[0] = prob.H[3] = (real)0.0;
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_NOT_CONVEX);
}

/* Variables of very different scales (a condensed MPC's thrust increments
 * beside a slack of weight 1): H = D S D with S well conditioned and D's
 * entries 1e7 apart. The pivot test is relative to each column's own
 * diagonal, so this is convex in float too (a test against max |H_ii| called
 * the slack's pivot 1 zero there), and D of a singular S stays not convex. */
static void scaled_problem(int n, const double *s, const double *d, const double *xs)
{
    int i, j;
    problem_init(&prob, n, 0);
    for (i = 0; i < n; ++i) {
        for (j = 0; j < n; ++j) {
            prob.H[i * n + j] = (real)(d[i] * s[i * n + j] * d[j]);
        }
    }
    for (i = 0; i < n; ++i) {
        double acc = 0.0;
        for (j = 0; j < n; ++j) {
            acc += (double)prob.H[i * n + j] * xs[j];
        }
        prob.f[i] = (real)-acc; /* x* = xs unconstrained */
    }
}

static void test_badly_scaled_convex(void **state)
{
    static const double s3[9] = {2, 1, 0, 1, 2, 0, 0, 0, 1};
    static const double d3[3] = {2e3, 1e3, 1};
    static const double x3[3] = {1e-3, -2e-3, 0.5};
    /* two blocks of two and a single variable: the block-diagonal fast path */
    static const double s5[25] = {2, 1, 0, 0, 0, 1, 2, 0, 0, 0, 0, 0, 3, 1, 0, 0, 0, 1, 3, 0, 0, 0, 0, 0, 1};
    static const double d5[5] = {3e3, 1e3, 2e3, 5e2, 1};
    static const double x5[5] = {1e-3, -2e-3, 3e-3, 4e-3, -0.5};
    static const double sing[4] = {1, 1, 1, 1};
    static const double d2[2] = {3e3, 1};
    static const double x2[2] = {0, 0};
    real x[5];
    int i;
    (void)state;
    scaled_problem(3, s3, d3, x3);
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    for (i = 0; i < 3; ++i) {
        assert_close(x[i], x3[i], 1e3 * (double)TOL);
    }
    prob.ub[2] = (real)0.25; /* the slack's bound active: the active-set path */
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    assert_close(x[2], 0.25, (double)TOL);
    assert_close(x[0], x3[0], 1e3 * (double)TOL);
    scaled_problem(5, s5, d5, x5);
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    for (i = 0; i < 5; ++i) {
        assert_close(x[i], x5[i], 1e3 * (double)TOL);
    }
    x[0] = x[1] = SENTINEL;
    scaled_problem(2, sing, d2, x2);
    assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_NOT_CONVEX);
    assert_true(x[0] == SENTINEL && x[1] == SENTINEL);
}

/* ----------------------------------------------------- random known optima */

static uint32_t rng_state;

static double rnd(void) /* uniform in [0, 1) */
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return (double)(rng_state >> 8) / 16777216.0;
}

static double rnd_sym(void)
{
    return 2.0 * rnd() - 1.0;
}

/* A random QP with known optimum xs (see bench/qpgen.py for the construction):
 * H = M M' + n I, chosen active bounds and rows with multipliers in [0.5, 1.5].
 * Returns the number of constraints active at xs. */
static int random_known_qp(auvmpc_qp_problem_t *p, int n, int m, double *xs)
{
    static double h[AUVMPC_QP_NV_MAX * AUVMPC_QP_NV_MAX];
    static double mm[AUVMPC_QP_NV_MAX * AUVMPC_QP_NV_MAX];
    double g[AUVMPC_QP_NV_MAX];
    int i, j, k, n_act = 0;
    problem_init(p, n, m);
    for (i = 0; i < n * n; ++i) {
        mm[i] = rnd_sym();
    }
    for (i = 0; i < n; ++i) {
        for (j = 0; j < n; ++j) {
            double acc = (i == j) ? (double)n : 0.0;
            for (k = 0; k < n; ++k) {
                acc += mm[i * n + k] * mm[j * n + k];
            }
            h[i * n + j] = acc;
        }
    }
    for (i = 0; i < n; ++i) {
        xs[i] = 2.0 * rnd_sym();
        g[i] = 0.0;
    }
    for (j = 0; j < m; ++j) {
        double ax = 0.0;
        for (i = 0; i < n; ++i) {
            p->A[j * n + i] = (real)rnd_sym();
            ax += (double)p->A[j * n + i] * xs[i];
        }
        if (n_act < n / 2 && rnd() < 0.3) {
            double lam = 0.5 + rnd();
            p->b[j] = (real)ax;
            for (i = 0; i < n; ++i) {
                g[i] += lam * (double)p->A[j * n + i];
            }
            n_act++;
        } else {
            p->b[j] = (real)(ax + 0.2 + rnd());
        }
    }
    for (i = 0; i < n; ++i) {
        double u = rnd();
        if (n_act < n && u < 0.2) {
            p->ub[i] = (real)xs[i];
            p->lb[i] = (real)(xs[i] - 1.0);
            g[i] += 0.5 + rnd();
            n_act++;
        } else if (n_act < n && u < 0.4) {
            p->lb[i] = (real)xs[i];
            g[i] -= 0.5 + rnd();
            n_act++;
        } else if (u < 0.7) {
            p->lb[i] = (real)(xs[i] - 0.5 - rnd());
            p->ub[i] = (real)(xs[i] + 0.5 + rnd());
        }
    }
    /* The stored data are rounded to real: make xs exactly optimal for the
     * rounded H and the rounded constraint data by deriving f from them. */
    for (i = 0; i < n; ++i) {
        double acc = 0.0;
        for (j = 0; j < n; ++j) {
            p->H[i * n + j] = (real)h[i * n + j];
            acc += (double)p->H[i * n + j] * xs[j];
        }
        p->f[i] = (real)(-acc - g[i]);
    }
    return n_act;
}

static void assert_solution(const real *x, const double *xs, int n, double tol)
{
    int i;
    for (i = 0; i < n; ++i) {
        assert_close(x[i], xs[i], tol);
    }
}

static void test_random_known_optimum(void **state)
{
    real x[AUVMPC_QP_NV_MAX];
    double xs[AUVMPC_QP_NV_MAX];
    int trial;
    (void)state;
    rng_state = 12345u;
    for (trial = 0; trial < 200; ++trial) {
        int n = 2 + (int)(rnd() * 20.0);
        int m = (int)(rnd() * 40.0);
        random_known_qp(&prob, n, m, xs);
        assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
        assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
        /* x* is optimal for the rounded data only up to the rounding of
         * b and the bounds, hence the looser float tolerance. */
        assert_solution(x, xs, n, 10.0 * (double)TOL);
    }
}

/* ------------------------------------------------------------ warm start */

static void test_warm_equals_cold(void **state)
{
    real x_cold[AUVMPC_QP_NV_MAX], x_warm[AUVMPC_QP_NV_MAX];
    double xs[AUVMPC_QP_NV_MAX];
    int16_t warm[AUVMPC_QP_ACTIVE_MAX];
    int trial, i;
    (void)state;
    rng_state = 777u;
    for (trial = 0; trial < 100; ++trial) {
        int n = 3 + (int)(rnd() * 15.0);
        int m = 5 + (int)(rnd() * 30.0);
        int cold_iter, n_cold_active, n_w;
        random_known_qp(&prob, n, m, xs);
        assert_int_equal(solve(&prob, NULL, 0, x_cold), AUVMPC_OK);
        assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
        cold_iter = info.iterations;
        n_cold_active = info.n_active;
        for (i = 0; i < n_cold_active; ++i) {
            warm[i] = info.active[i];
        }
        /* 1. the optimal active set: no iteration left to do */
        assert_int_equal(solve(&prob, warm, n_cold_active, x_warm), AUVMPC_OK);
        assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
        assert_int_equal(info.iterations, 0);
        assert_int_equal(info.warm_added, n_cold_active);
        for (i = 0; i < n; ++i) {
            assert_close(x_warm[i], (double)x_cold[i], 10.0 * (double)TOL);
        }
        (void)cold_iter;
        /* 2. a wrong guess: every lower bound, the first rows, out-of-range and
         * duplicate indices; must still reach the same optimum. */
        n_w = 0;
        for (i = 0; i < n && n_w < AUVMPC_QP_ACTIVE_MAX; ++i) {
            warm[n_w++] = (int16_t)(2 * n + (i % m));
        }
        for (i = 0; i < n / 2 && n_w < AUVMPC_QP_ACTIVE_MAX; ++i) {
            warm[n_w++] = (int16_t)i;
        }
        if (n_w + 3 <= AUVMPC_QP_ACTIVE_MAX) {
            warm[n_w++] = -1;
            warm[n_w++] = (int16_t)(2 * n + m + 7);
            warm[n_w++] = (int16_t)(2 * n);
        }
        assert_int_equal(solve(&prob, warm, n_w, x_warm), AUVMPC_OK);
        assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
        assert_true(info.warm_added <= n);
        for (i = 0; i < n; ++i) {
            assert_close(x_warm[i], (double)x_cold[i], 10.0 * (double)TOL);
        }
    }
}

/* Warm start through a constraint that is not part of the problem (an absent
 * bound) is skipped, not an error. */
static void test_warm_absent_bound(void **state)
{
    real x[2];
    int16_t warm[2] = {0, 3};
    (void)state;
    problem_init(&prob, 2, 0);
    prob.f[0] = (real)-1.0;
    assert_int_equal(solve(&prob, warm, 2, x), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    assert_int_equal(info.warm_added, 0);
    assert_close(x[0], 1.0, TOL);
}

/* --------------------------------------------------------- iteration limit */

static void test_iteration_limit(void **state)
{
    real x[AUVMPC_QP_NV_MAX];
    double xs[AUVMPC_QP_NV_MAX];
    auvmpc_qp_settings_t set = auvmpc_qp_settings_default();
    int needed;
    (void)state;
    rng_state = 4242u;
    do {
        random_known_qp(&prob, 12, 30, xs);
        assert_int_equal(solve(&prob, NULL, 0, x), AUVMPC_OK);
        needed = info.iterations;
    } while (needed < 3);
    set.max_iter = needed - 1;
    assert_int_equal(auvmpc_qp_solve(&prob, &set, NULL, 0, &work, x, &info), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_ITER_LIMIT);
    assert_int_equal(info.iterations, needed - 1);
    set.max_iter = needed;
    assert_int_equal(auvmpc_qp_solve(&prob, &set, NULL, 0, &work, x, &info), AUVMPC_OK);
    assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
}

/* -------------------------------------------------------------- bad input */

static void expect_error(const auvmpc_qp_problem_t *p, const auvmpc_qp_settings_t *set,
                         const int16_t *warm, int n_warm, auvmpc_err_t want)
{
    real x[AUVMPC_QP_NV_MAX];
    int i;
    for (i = 0; i < AUVMPC_QP_NV_MAX; ++i) {
        x[i] = SENTINEL;
    }
    info.status = AUVMPC_QP_OPTIMAL;
    info.iterations = 99;
    assert_int_equal(auvmpc_qp_solve(p, set, warm, n_warm, &work, x, &info), want);
    assert_int_equal(info.status, AUVMPC_QP_NOT_SOLVED);
    assert_int_equal(info.iterations, 0);
    for (i = 0; i < AUVMPC_QP_NV_MAX; ++i) {
        assert_true(x[i] == SENTINEL);
    }
}

static void test_bad_null(void **state)
{
    real x[2];
    int16_t warm[1] = {0};
    (void)state;
    problem_init(&prob, 2, 0);
    assert_int_equal(auvmpc_qp_solve(NULL, NULL, NULL, 0, &work, x, &info), AUVMPC_ERR_NULL);
    assert_int_equal(info.status, AUVMPC_QP_NOT_SOLVED);
    assert_int_equal(auvmpc_qp_solve(&prob, NULL, NULL, 0, NULL, x, &info), AUVMPC_ERR_NULL);
    assert_int_equal(auvmpc_qp_solve(&prob, NULL, NULL, 0, &work, NULL, &info), AUVMPC_ERR_NULL);
    expect_error(&prob, NULL, NULL, 1, AUVMPC_ERR_NULL);
    /* info may be NULL */
    assert_int_equal(auvmpc_qp_solve(&prob, NULL, warm, 1, &work, x, NULL), AUVMPC_OK);
}

static void test_bad_dimensions(void **state)
{
    int16_t warm[1] = {0};
    (void)state;
    problem_init(&prob, 2, 0);
    prob.n = 0;
    expect_error(&prob, NULL, NULL, 0, AUVMPC_ERR_DIMENSION);
    prob.n = -3;
    expect_error(&prob, NULL, NULL, 0, AUVMPC_ERR_DIMENSION);
    prob.n = AUVMPC_QP_NV_MAX + 1;
    expect_error(&prob, NULL, NULL, 0, AUVMPC_ERR_DIMENSION);
    prob.n = 2;
    prob.m = -1;
    expect_error(&prob, NULL, NULL, 0, AUVMPC_ERR_DIMENSION);
    prob.m = AUVMPC_QP_NC_MAX + 1;
    expect_error(&prob, NULL, NULL, 0, AUVMPC_ERR_DIMENSION);
    prob.m = 0;
    expect_error(&prob, NULL, warm, -1, AUVMPC_ERR_DIMENSION);
    expect_error(&prob, NULL, warm, AUVMPC_QP_ACTIVE_MAX + 1, AUVMPC_ERR_DIMENSION);
}

static void test_bad_nonfinite(void **state)
{
    (void)state;
    problem_init(&prob, 2, 1);
    prob.A[0] = (real)1.0;
    prob.b[0] = (real)1.0;
    prob2 = prob;
    prob2.H[2] = (real)NAN; /* H[1][0], lower triangle */
    expect_error(&prob2, NULL, NULL, 0, AUVMPC_ERR_NONFINITE);
    prob2 = prob;
    prob2.H[3] = (real)INFINITY;
    expect_error(&prob2, NULL, NULL, 0, AUVMPC_ERR_NONFINITE);
    prob2 = prob;
    prob2.f[1] = (real)NAN;
    expect_error(&prob2, NULL, NULL, 0, AUVMPC_ERR_NONFINITE);
    prob2 = prob;
    prob2.f[0] = (real)-INFINITY;
    expect_error(&prob2, NULL, NULL, 0, AUVMPC_ERR_NONFINITE);
    prob2 = prob;
    prob2.A[1] = (real)NAN;
    expect_error(&prob2, NULL, NULL, 0, AUVMPC_ERR_NONFINITE);
    prob2 = prob;
    prob2.A[0] = (real)INFINITY;
    expect_error(&prob2, NULL, NULL, 0, AUVMPC_ERR_NONFINITE);
    prob2 = prob;
    prob2.b[0] = (real)NAN;
    expect_error(&prob2, NULL, NULL, 0, AUVMPC_ERR_NONFINITE);
    prob2 = prob;
    prob2.b[0] = (real)INFINITY;
    expect_error(&prob2, NULL, NULL, 0, AUVMPC_ERR_NONFINITE);
    prob2 = prob;
    prob2.lb[0] = (real)NAN;
    expect_error(&prob2, NULL, NULL, 0, AUVMPC_ERR_NONFINITE);
    prob2 = prob;
    prob2.ub[1] = (real)NAN;
    expect_error(&prob2, NULL, NULL, 0, AUVMPC_ERR_NONFINITE);
    /* Infinite bounds are absent bounds, not errors; the unread upper
     * triangle of H and rows beyond m are not checked. */
    prob2 = prob;
    prob2.lb[0] = (real)-INFINITY;
    prob2.ub[0] = (real)INFINITY;
    prob2.H[1] = (real)NAN;
    prob2.A[2] = (real)NAN;
    {
        real x[2];
        assert_int_equal(solve(&prob2, NULL, 0, x), AUVMPC_OK);
        assert_int_equal(info.status, AUVMPC_QP_OPTIMAL);
    }
}

static void test_bad_settings(void **state)
{
    auvmpc_qp_settings_t set;
    (void)state;
    problem_init(&prob, 2, 0);
    set = auvmpc_qp_settings_default();
    set.max_iter = -1;
    expect_error(&prob, &set, NULL, 0, AUVMPC_ERR_SETTING);
    set = auvmpc_qp_settings_default();
    set.primal_tol = (real)0.0;
    expect_error(&prob, &set, NULL, 0, AUVMPC_ERR_SETTING);
    set = auvmpc_qp_settings_default();
    set.dual_tol = (real)NAN;
    expect_error(&prob, &set, NULL, 0, AUVMPC_ERR_SETTING);
    set = auvmpc_qp_settings_default();
    set.pivot_tol = (real)1.0;
    expect_error(&prob, &set, NULL, 0, AUVMPC_ERR_SETTING);
}

/* ----------------------------------------------------------- determinism */

static void test_deterministic(void **state)
{
    real x1[AUVMPC_QP_NV_MAX], x2[AUVMPC_QP_NV_MAX];
    double xs[AUVMPC_QP_NV_MAX];
    auvmpc_qp_info_t info1;
    (void)state;
    rng_state = 99u;
    random_known_qp(&prob, 20, 40, xs);
    assert_int_equal(solve(&prob, NULL, 0, x1), AUVMPC_OK);
    info1 = info;
    memset(&work, 0xA5, sizeof work); /* stale scratch must not matter */
    assert_int_equal(solve(&prob, NULL, 0, x2), AUVMPC_OK);
    assert_memory_equal(x1, x2, (size_t)prob.n * sizeof(real));
    assert_int_equal(info1.iterations, info.iterations);
    assert_int_equal(info1.n_active, info.n_active);
    assert_memory_equal(info1.active, info.active, (size_t)info.n_active * sizeof(int16_t));
    assert_memory_equal(&info1.objective, &info.objective, sizeof(real));
}

static void test_strings(void **state)
{
    (void)state;
    assert_string_equal(auvmpc_qp_status_str(AUVMPC_QP_OPTIMAL), "optimal");
    assert_string_equal(auvmpc_qp_status_str(AUVMPC_QP_ITER_LIMIT), "iteration_limit");
    assert_string_equal(auvmpc_qp_status_str(AUVMPC_QP_INFEASIBLE), "infeasible");
    assert_string_equal(auvmpc_qp_status_str(AUVMPC_QP_NOT_CONVEX), "not_convex");
    assert_string_equal(auvmpc_qp_status_str(AUVMPC_QP_NOT_SOLVED), "not_solved");
    assert_string_equal(auvmpc_qp_status_str((auvmpc_qp_status_t)42), "unknown");
    assert_string_equal(auvmpc_err_str(AUVMPC_OK), "AUVMPC_OK");
    assert_string_equal(auvmpc_err_str(AUVMPC_ERR_NONFINITE), "AUVMPC_ERR_NONFINITE");
    assert_string_equal(auvmpc_err_str(AUVMPC_ERR_DIMENSION), "AUVMPC_ERR_DIMENSION");
    assert_string_equal(auvmpc_err_str((auvmpc_err_t)-77), "AUVMPC_ERR_UNKNOWN");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_unconstrained),
        cmocka_unit_test(test_one_row),
        cmocka_unit_test(test_far_unconstrained_minimum),
        cmocka_unit_test(test_box_only),
        cmocka_unit_test(test_fixed_variable),
        cmocka_unit_test(test_degenerate_and_redundant),
        cmocka_unit_test(test_redundant_inactive),
        cmocka_unit_test(test_needs_drop),
        cmocka_unit_test(test_infeasible_rows),
        cmocka_unit_test(test_infeasible_bounds),
        cmocka_unit_test(test_infeasible_mixed),
        cmocka_unit_test(test_infeasible_zero_row),
        cmocka_unit_test(test_infeasible_infinite_bound),
        cmocka_unit_test(test_not_convex),
        cmocka_unit_test(test_badly_scaled_convex),
        cmocka_unit_test(test_random_known_optimum),
        cmocka_unit_test(test_warm_equals_cold),
        cmocka_unit_test(test_warm_absent_bound),
        cmocka_unit_test(test_iteration_limit),
        cmocka_unit_test(test_bad_null),
        cmocka_unit_test(test_bad_dimensions),
        cmocka_unit_test(test_bad_nonfinite),
        cmocka_unit_test(test_bad_settings),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_strings),
    };
    return cmocka_run_group_tests_name("qp", tests, NULL, NULL);
}
