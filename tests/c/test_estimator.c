/* cmocka tests of the state estimator (auvmpc/estimator.h): the filter against an
 * independent numpy reference (tests/python/test_estimator.py's RefEstimator, written on the
 * host plant's model) on recorded inputs, est_fixture.h; and its refusals and counters.
 * Tolerance: 1e-6 in double (the two differ in their finite-difference Jacobians only), in
 * float 2e-3 m / 1e-3 m/s (float rounding over 150 updates of a 13-state filter). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "auvmpc/estimator.h"

#include "est_fixture.h"

#define N AUVMPC_NDOF
#ifdef AUVMPC_SINGLE_PRECISION
#define TOL_POS 2e-3
#define TOL_VEL 1e-3
#define TOL_CUR 5e-3
#else
#define TOL_POS 1e-6
#define TOL_VEL 1e-6
#define TOL_CUR 1e-5
#endif

static auvmpc_est_t est;

static void start(void)
{
    auvmpc_vehicle_t v;
    auvmpc_est_config_t c;
    auvmpc_vehicle_default(&v);
    auvmpc_est_config_default(&c);
    assert_int_equal(auvmpc_est_init(&est, &v, &c), AUVMPC_OK);
}

static void test_against_the_numpy_reference(void **state)
{
    int i, k = 0, d;
    double worst[3] = {0, 0, 0};
    (void)state;
    start();
    for (i = 0; i < EST_FIX_NS; ++i) {
        auvmpc_real_t eta[N], nu[N], e_eta[N], e_nu[N], cur[3];
        while (k < EST_FIX_NT && est_fix_tau_t[k] <= est_fix_sol_t[i]) {
            auvmpc_real_t tau[N];
            for (d = 0; d < N; ++d) {
                tau[d] = (auvmpc_real_t)est_fix_tau[k][d];
            }
            assert_int_equal(auvmpc_est_input(&est, (int64_t)est_fix_tau_t[k], tau), AUVMPC_OK);
            k++;
        }
        for (d = 0; d < N; ++d) {
            eta[d] = (auvmpc_real_t)est_fix_sol[i][d];
            nu[d] = (auvmpc_real_t)est_fix_sol[i][N + d];
        }
        assert_int_equal(auvmpc_est_measure(&est, (int64_t)est_fix_sol_t[i], eta, nu),
                         i == 0 ? AUVMPC_EST_STARTED : AUVMPC_EST_FUSED);
        assert_int_equal(auvmpc_est_estimate(&est, (int64_t)est_fix_sol_t[i] + 100000, e_eta, e_nu, cur), AUVMPC_OK);
        for (d = 0; d < N; ++d) {
            worst[0] = fmax(worst[0], fabs((double)e_eta[d] - est_fix_ref[i][d]));
            worst[1] = fmax(worst[1], fabs((double)e_nu[d] - est_fix_ref[i][N + d]));
        }
        for (d = 0; d < 3; ++d) {
            worst[2] = fmax(worst[2], fabs((double)cur[d] - est_fix_ref[i][2 * N + d]));
        }
    }
    if (worst[0] > TOL_POS || worst[1] > TOL_VEL || worst[2] > TOL_CUR) {
        fail_msg("largest differences: eta %.3g, nu %.3g, current %.3g", worst[0], worst[1], worst[2]);
    }
    assert_int_equal((int)est.cnt.fused, EST_FIX_NS - 1);
}

static void test_refusals_are_counted_and_never_fed(void **state)
{
    auvmpc_real_t z[N] = {0, 0, 0, 0, 0}, jump[N] = {5, 0, 0, 0, 0}, e_eta[N], e_nu[N];
    auvmpc_real_t nan_eta[N] = {0, 0, 0, 0, 0};
    int64_t t;
    (void)state;
    start();
    for (t = 0; t < 20000000; t += 100000) {
        (void)auvmpc_est_measure(&est, t, z, z);
    }
    nan_eta[0] = (auvmpc_real_t)NAN;
    assert_int_equal(auvmpc_est_measure(&est, t, jump, z), AUVMPC_EST_REJ_GATE);
    assert_int_equal(auvmpc_est_measure(&est, t + 100000, nan_eta, z), AUVMPC_EST_REJ_NONFINITE);
    assert_int_equal(auvmpc_est_measure(&est, t + 200000, z, z), AUVMPC_EST_FUSED);
    assert_int_equal(auvmpc_est_measure(&est, t + 100000, z, z), AUVMPC_EST_REJ_OLD);
    assert_int_equal((int)est.cnt.rej_gate, 1);
    assert_int_equal((int)est.cnt.rej_nonfinite, 1);
    assert_int_equal((int)est.cnt.rej_old, 1);
    assert_int_equal(auvmpc_est_estimate(&est, t + 200000, e_eta, e_nu, NULL), AUVMPC_OK);
    assert_true(fabs((double)e_eta[0]) < 0.01);
    assert_int_equal(auvmpc_est_estimate(&est, t + 200000000, e_eta, e_nu, NULL), AUVMPC_ERR_DIMENSION);
}

static void test_bad_use(void **state)
{
    auvmpc_est_config_t c;
    auvmpc_vehicle_t v;
    auvmpc_real_t z[N] = {0, 0, 0, 0, 0};
    (void)state;
    auvmpc_vehicle_default(&v);
    auvmpc_est_config_default(&c);
    c.gate = (auvmpc_real_t)NAN;
    assert_int_equal(auvmpc_est_config_check(&c), AUVMPC_ERR_SETTING);
    assert_int_equal(auvmpc_est_init(&est, &v, &c), AUVMPC_ERR_SETTING);
    assert_int_equal(auvmpc_est_reset(&est), AUVMPC_ERR_STATE); /* not usable after a failed init */
    assert_int_equal(auvmpc_est_init(NULL, &v, &c), AUVMPC_ERR_NULL);
    start();
    assert_int_equal(auvmpc_est_estimate(&est, 0, z, z, NULL), AUVMPC_ERR_STATE); /* no solution yet */
    assert_int_equal(auvmpc_est_age_us(&est, 0), -1);
    assert_int_equal(auvmpc_est_input(&est, 1000, z), AUVMPC_OK);
    assert_int_equal(auvmpc_est_measure(&est, 2000, z, z), AUVMPC_EST_STARTED);
    assert_int_equal(auvmpc_est_input(&est, 500, z), AUVMPC_OK); /* the clock went back: a new run */
    assert_int_equal(auvmpc_est_estimate(&est, 600, z, z, NULL), AUVMPC_ERR_STATE);
}

/* Times from the link may be anywhere in the int64 range: spans that do not
 * fit an int64 saturate (a restart or a refusal), never overflow. */
static void test_times_at_the_ends_of_the_range(void **state)
{
    auvmpc_real_t z[N] = {0, 0, 0, 0, 0}, e_eta[N], e_nu[N];
    (void)state;
    start();
    assert_int_equal(auvmpc_est_measure(&est, INT64_MIN + 1, z, z), AUVMPC_EST_STARTED);
    assert_int_equal(auvmpc_est_age_us(&est, INT64_MAX), INT64_MAX);
    assert_int_equal(auvmpc_est_estimate(&est, INT64_MAX, e_eta, e_nu, NULL), AUVMPC_ERR_DIMENSION);
    assert_int_equal(auvmpc_est_measure(&est, INT64_MAX, z, z), AUVMPC_EST_STARTED); /* a gap: restart */
    assert_int_equal((int)est.cnt.gaps, 1);
    assert_int_equal(auvmpc_est_age_us(&est, INT64_MIN), INT64_MIN);
    assert_int_equal(auvmpc_est_measure(&est, INT64_MIN, z, z), AUVMPC_EST_REJ_OLD);
    assert_int_equal(auvmpc_est_estimate(&est, INT64_MIN, e_eta, e_nu, NULL), AUVMPC_OK); /* no prediction back */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_against_the_numpy_reference),
        cmocka_unit_test(test_refusals_are_counted_and_never_fed),
        cmocka_unit_test(test_bad_use),
        cmocka_unit_test(test_times_at_the_ends_of_the_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
