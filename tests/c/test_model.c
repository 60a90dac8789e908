/* cmocka tests of the vehicle model (model.h) against hand-computed values
 * and structural properties (J1 orthogonal, C skew-symmetric). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "auvmpc/model.h"

#define N AUVMPC_NDOF
#ifdef AUVMPC_SINGLE_PRECISION
#define TOL 2e-4
#else
#define TOL 1e-10
#endif

static void assert_close(double got, double want, double tol)
{
    if (fabs(got - want) > tol * (1.0 + fabs(want))) {
        fail_msg("got %.12g, want %.12g (tol %.3g)", got, want, tol);
    }
}

static void test_j1_orthogonal_and_j2(void **state)
{
    static const double angles[][2] = {{0.0, 0.0}, {0.3, -2.0}, {-1.2, 3.0}, {0.165, 1.0}, {1.4, -0.7}};
    size_t t;
    (void)state;
    for (t = 0; t < sizeof angles / sizeof angles[0]; ++t) {
        auvmpc_real_t eta[N] = {1, 2, 3, (auvmpc_real_t)angles[t][0], (auvmpc_real_t)angles[t][1]};
        auvmpc_real_t j[N * N];
        int a, b, k;
        auvmpc_model_j(eta, j);
        for (a = 0; a < 3; ++a) {
            for (b = 0; b < 3; ++b) {
                double s = 0;
                for (k = 0; k < 3; ++k) {
                    s += (double)j[a * N + k] * (double)j[b * N + k];
                }
                assert_close(s, a == b ? 1.0 : 0.0, TOL);
            }
        }
        /* J is block diagonal: no coupling between linear and angular parts. */
        for (a = 0; a < 3; ++a) {
            for (b = 3; b < N; ++b) {
                assert_close((double)j[a * N + b], 0.0, TOL);
                assert_close((double)j[b * N + a], 0.0, TOL);
            }
        }
        assert_close((double)j[3 * N + 3], 1.0, TOL);
        assert_close((double)j[4 * N + 4], 1.0 / cos(angles[t][0]), TOL);
        assert_close((double)j[3 * N + 4], 0.0, TOL);
        /* Surge along the heading: x_dot = cos(psi) cos(theta), z_dot = -sin(theta). */
        assert_close((double)j[0 * N + 0], cos(angles[t][1]) * cos(angles[t][0]), TOL);
        assert_close((double)j[2 * N + 0], -sin(angles[t][0]), TOL);
    }
}

static void test_j_finite_at_vertical_pitch(void **state)
{
    auvmpc_real_t eta[N] = {0, 0, 0, AUVMPC_R(1.5707963267948966), 0};
    auvmpc_real_t j[N * N];
    int i;
    (void)state;
    auvmpc_model_j(eta, j);
    for (i = 0; i < N * N; ++i) {
        assert_true(isfinite(j[i]));
    }
}

static void test_m_values(void **state)
{
    auvmpc_vehicle_t v;
    auvmpc_real_t m[N * N];
    static const double want[N] = {215, 265, 265, 80, 80};
    int a, b;
    (void)state;
    auvmpc_vehicle_default(&v);
    auvmpc_model_m(&v, m);
    for (a = 0; a < N; ++a) {
        for (b = 0; b < N; ++b) {
            assert_close((double)m[a * N + b], a == b ? want[a] : 0.0, TOL);
        }
    }
}

static void test_c_values_and_skew(void **state)
{
    auvmpc_vehicle_t v;
    auvmpc_real_t c[N * N];
    auvmpc_real_t nu[N] = {AUVMPC_R(1.0), AUVMPC_R(0.5), AUVMPC_R(-0.3), AUVMPC_R(0.1), AUVMPC_R(0.2)};
    /* By hand from eqs. (6), (7): (m - Z_wdot) w, -(m - Y_vdot) v, (m - X_udot) u. */
    const double c03 = (185.0 + 80.0) * -0.3;
    const double c04 = -(185.0 + 80.0) * 0.5;
    const double c14 = (185.0 + 30.0) * 1.0;
    const double c23 = -(185.0 + 30.0) * 1.0;
    double quad = 0;
    int a, b;
    (void)state;
    auvmpc_vehicle_default(&v);
    auvmpc_model_c(&v, nu, c);
    assert_close((double)c[0 * N + 3], c03, TOL);
    assert_close((double)c[0 * N + 4], c04, TOL);
    assert_close((double)c[1 * N + 4], c14, TOL);
    assert_close((double)c[2 * N + 3], c23, TOL);
    assert_close((double)c[0 * N + 0], 0.0, TOL);
    assert_close((double)c[1 * N + 3], 0.0, TOL);
    for (a = 0; a < N; ++a) {
        for (b = 0; b < N; ++b) {
            assert_close((double)c[a * N + b] + (double)c[b * N + a], 0.0, TOL);
            quad += (double)nu[a] * (double)c[a * N + b] * (double)nu[b];
        }
    }
    /* Skew symmetry: C does no work. */
    assert_close(quad, 0.0, TOL * 100);
}

static void test_d_and_g_values(void **state)
{
    auvmpc_vehicle_t v;
    auvmpc_real_t d[N * N];
    auvmpc_real_t g[N];
    auvmpc_real_t nu[N] = {AUVMPC_R(1.0), AUVMPC_R(-0.5), AUVMPC_R(0.3), AUVMPC_R(-0.1), AUVMPC_R(0.2)};
    auvmpc_real_t eta[N] = {0, 0, 0, AUVMPC_R(0.3), AUVMPC_R(2.0)};
    static const double want[N] = {70 + 100 * 1.0, 100 + 200 * 0.5, 100 + 200 * 0.3, 50 + 100 * 0.1,
                                   50 + 100 * 0.2};
    int a, b;
    (void)state;
    auvmpc_vehicle_default(&v);
    auvmpc_model_d(&v, nu, d);
    for (a = 0; a < N; ++a) {
        for (b = 0; b < N; ++b) {
            assert_close((double)d[a * N + b], a == b ? want[a] : 0.0, TOL);
        }
    }
    auvmpc_model_g(&v, eta, g);
    /* W GM_L = 185 * 9.81 * 0.02 */
    assert_close((double)g[3], 185.0 * 9.81 * 0.02 * sin(0.3), TOL);
    assert_close((double)g[0], 0.0, TOL);
    assert_close((double)g[4], 0.0, TOL);
}

static void test_current_body(void **state)
{
    auvmpc_real_t eta[N] = {0, 0, 0, 0, AUVMPC_R(1.5707963267948966)};
    auvmpc_real_t vc[3] = {1, 0, 0};
    auvmpc_real_t nuc[N];
    (void)state;
    /* Heading east, a current to the north comes from the vehicle's left: v = -1. */
    auvmpc_model_current_body(eta, vc, nuc);
    assert_close((double)nuc[0], 0.0, TOL);
    assert_close((double)nuc[1], -1.0, TOL);
    assert_close((double)nuc[2], 0.0, TOL);
    assert_close((double)nuc[3], 0.0, TOL);
    assert_close((double)nuc[4], 0.0, TOL);
}

static void test_wrap_pi(void **state)
{
    const double pi = 3.141592653589793;
    (void)state;
    assert_close((double)auvmpc_wrap_pi(AUVMPC_R(0.0)), 0.0, TOL);
    assert_close((double)auvmpc_wrap_pi((auvmpc_real_t)(1.5 * pi)), -0.5 * pi, TOL);
    assert_close((double)auvmpc_wrap_pi((auvmpc_real_t)(-1.5 * pi)), 0.5 * pi, TOL);
    assert_close((double)auvmpc_wrap_pi(AUVMPC_R(7.0)), 7.0 - 2 * pi, TOL);
    assert_close((double)auvmpc_wrap_pi((auvmpc_real_t)(-pi)), pi, TOL);
    assert_true(auvmpc_wrap_pi(AUVMPC_R(100.0)) <= (auvmpc_real_t)pi);
    assert_true(auvmpc_wrap_pi(AUVMPC_R(-100.0)) > (auvmpc_real_t)-pi);
}

static void test_vehicle_check(void **state)
{
    auvmpc_vehicle_t v;
    auvmpc_vehicle_t bad;
    (void)state;
    auvmpc_vehicle_default(&v);
    assert_int_equal(auvmpc_vehicle_check(&v), AUVMPC_OK);
    assert_int_equal(auvmpc_vehicle_check(NULL), AUVMPC_ERR_NULL);
    bad = v;
    bad.m = -1;
    assert_int_equal(auvmpc_vehicle_check(&bad), AUVMPC_ERR_SETTING);
    bad = v;
    bad.x_udot = 5;
    assert_int_equal(auvmpc_vehicle_check(&bad), AUVMPC_ERR_SETTING);
    bad = v;
    bad.d_quad[2] = -1;
    assert_int_equal(auvmpc_vehicle_check(&bad), AUVMPC_ERR_SETTING);
    bad = v;
    bad.iy = (auvmpc_real_t)NAN;
    assert_int_equal(auvmpc_vehicle_check(&bad), AUVMPC_ERR_NONFINITE);
    bad = v;
    bad.w_gml = (auvmpc_real_t)INFINITY;
    assert_int_equal(auvmpc_vehicle_check(&bad), AUVMPC_ERR_NONFINITE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_j1_orthogonal_and_j2),
        cmocka_unit_test(test_j_finite_at_vertical_pitch),
        cmocka_unit_test(test_m_values),
        cmocka_unit_test(test_c_values_and_skew),
        cmocka_unit_test(test_d_and_g_values),
        cmocka_unit_test(test_current_body),
        cmocka_unit_test(test_wrap_pi),
        cmocka_unit_test(test_vehicle_check),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
