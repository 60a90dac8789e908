/* cmocka tests of the thrust allocation (alloc.h), double and float. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <cmocka.h>

#include "auvmpc/alloc.h"

#define NT AUVMPC_ALLOC_NTHR
#define ND AUVMPC_NDOF

/* Relative tolerance of this precision: a few hundred roundings. */
static double tol(void)
{
    return 400.0 * (double)AUVMPC_EPS;
}

/* Deterministic pseudo-random numbers in [-1, 1] (no libc rand: same
 * sequence everywhere). */
static uint32_t lcg_state = 12345u;
static double uniform_pm1(void)
{
    lcg_state = lcg_state * 1664525u + 1013904223u;
    return (double)(lcg_state >> 8) / (double)(1u << 23) - 1.0;
}

static const double tau_limits[ND] = {200.0, 200.0, 200.0, 50.0, 50.0};

static void init_default(auvmpc_alloc_t *a)
{
    assert_int_equal(auvmpc_alloc_init(a, NULL, NULL), AUVMPC_OK);
}

static void test_matrix_is_consistent_with_geometry(void **state)
{
    auvmpc_alloc_t a;
    auvmpc_thruster_t g[NT];
    int i, j, k;
    (void)state;
    init_default(&a);
    auvmpc_alloc_geometry_default(g);
    for (k = 0; k < NT; ++k) {
        double r0 = (double)g[k].pos[0], r1 = (double)g[k].pos[1], r2 = (double)g[k].pos[2];
        double d0 = (double)g[k].dir[0], d1 = (double)g[k].dir[1], d2 = (double)g[k].dir[2];
        assert_true(fabs(d0 * d0 + d1 * d1 + d2 * d2 - 1.0) < tol());
        assert_true(fabs((double)a.b[0 * NT + k] - d0) < tol());
        assert_true(fabs((double)a.b[2 * NT + k] - d2) < tol());
        assert_true(fabs((double)a.b[3 * NT + k] - (r2 * d0 - r0 * d2)) < tol());
        assert_true(fabs((double)a.b[4 * NT + k] - (r0 * d1 - r1 * d0)) < tol());
        (void)d1;
    }
    /* horizontal thrusters at +-45 degrees, verticals straight down */
    for (k = 0; k < 4; ++k) {
        assert_true(fabs(fabs((double)g[k].dir[0]) - sqrt(0.5)) < tol());
        assert_true(fabs(fabs((double)g[k].dir[1]) - sqrt(0.5)) < tol());
        assert_true(fabs((double)g[k + 4].dir[2] - 1.0) < tol());
    }
    /* B B+ = I */
    for (i = 0; i < ND; ++i) {
        for (j = 0; j < ND; ++j) {
            double s = 0.0;
            for (k = 0; k < NT; ++k) {
                s += (double)a.b[i * NT + k] * (double)a.b_pinv[k * ND + j];
            }
            assert_true(fabs(s - (i == j ? 1.0 : 0.0)) < tol());
        }
    }
}

/* The minimum-norm solution has no component in the null space of B. For
 * the default layout the null space is known by hand: the horizontal front
 * pair against the aft pair, and each vertical pair port against starboard. */
static void test_pseudo_inverse_is_minimum_norm(void **state)
{
    static const double null_space[3][NT] = {
        {1.0, 1.0, -1.0, -1.0, 0.0, 0.0, 0.0, 0.0},
        {0.0, 0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0},
        {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, -1.0},
    };
    auvmpc_alloc_t a;
    int v, i, k;
    (void)state;
    init_default(&a);
    for (v = 0; v < 3; ++v) {
        for (i = 0; i < ND; ++i) {
            double bn = 0.0, pn = 0.0;
            for (k = 0; k < NT; ++k) {
                bn += (double)a.b[i * NT + k] * null_space[v][k];      /* B n = 0: it is a null vector */
                pn += (double)a.b_pinv[k * ND + i] * null_space[v][k]; /* n' B+ = 0: B+ is orthogonal to it */
            }
            assert_true(fabs(bn) < tol());
            assert_true(fabs(pn) < tol());
        }
    }
}

static void test_inside_envelope_is_reproduced(void **state)
{
    auvmpc_alloc_t a;
    int trial, i, k;
    (void)state;
    init_default(&a);
    for (trial = 0; trial < 500; ++trial) {
        auvmpc_real_t tau[ND], f[NT], back[ND];
        auvmpc_alloc_info_t info;
        /* the paper's tau limits, each component at up to 40 % of its limit:
         * the default thrusters cover that box without saturating */
        for (i = 0; i < ND; ++i) {
            tau[i] = (auvmpc_real_t)(0.4 * tau_limits[i] * uniform_pm1());
        }
        assert_int_equal(auvmpc_alloc_thrusts(&a, tau, f, &info), AUVMPC_OK);
        assert_false(info.saturated);
        assert_true((double)info.scale == 1.0);
        for (k = 0; k < NT; ++k) {
            assert_true((double)f[k] <= (double)a.curve.thrust_fwd_max);
            assert_true((double)f[k] >= -(double)a.curve.thrust_rev_max);
        }
        assert_int_equal(auvmpc_alloc_tau(&a, f, back), AUVMPC_OK);
        for (i = 0; i < ND; ++i) {
            assert_true(fabs((double)back[i] - (double)tau[i]) < tol() * tau_limits[i]);
            assert_true(fabs((double)info.tau_lost[i]) < tol() * tau_limits[i]);
        }
    }
}

static void test_minimum_norm_has_no_roll_moment(void **state)
{
    auvmpc_alloc_t a;
    auvmpc_real_t tau[ND] = {AUVMPC_R(30.0), AUVMPC_R(-20.0), AUVMPC_R(40.0), AUVMPC_R(8.0), AUVMPC_R(-6.0)};
    auvmpc_real_t f[NT];
    double roll = 0.0;
    int k;
    (void)state;
    init_default(&a);
    assert_int_equal(auvmpc_alloc_thrusts(&a, tau, f, NULL), AUVMPC_OK);
    for (k = 0; k < NT; ++k) {
        const auvmpc_thruster_t *t = &a.thr[k];
        roll += ((double)t->pos[1] * (double)t->dir[2] - (double)t->pos[2] * (double)t->dir[1]) * (double)f[k];
    }
    assert_true(fabs(roll) < tol() * 50.0);
}

static void test_outside_envelope_keeps_direction(void **state)
{
    auvmpc_alloc_t a;
    int trial, i, k;
    (void)state;
    init_default(&a);
    for (trial = 0; trial < 500; ++trial) {
        auvmpc_real_t tau[ND], f[NT], back[ND];
        auvmpc_alloc_info_t info;
        double lambda, at_limit = 0.0, norm_tau = 0.0, norm_back = 0.0, dot = 0.0;
        for (i = 0; i < ND; ++i) {
            tau[i] = (auvmpc_real_t)(4.0 * tau_limits[i] * uniform_pm1());
        }
        tau[trial % ND] = (auvmpc_real_t)(8.0 * tau_limits[trial % ND]); /* surely outside */
        assert_int_equal(auvmpc_alloc_thrusts(&a, tau, f, &info), AUVMPC_OK);
        assert_true(info.saturated);
        lambda = (double)info.scale;
        assert_true(lambda > 0.0 && lambda < 1.0);
        for (k = 0; k < NT; ++k) {
            double fk = (double)f[k];
            assert_true(fk <= (double)a.curve.thrust_fwd_max);
            assert_true(fk >= -(double)a.curve.thrust_rev_max);
            if (fabs(fk - (double)a.curve.thrust_fwd_max) < tol() * 120.0 ||
                fabs(fk + (double)a.curve.thrust_rev_max) < tol() * 120.0) {
                at_limit += 1.0;
            }
        }
        assert_true(at_limit >= 1.0); /* the largest scale puts a thruster on its limit */
        assert_int_equal(auvmpc_alloc_tau(&a, f, back), AUVMPC_OK);
        for (i = 0; i < ND; ++i) {
            double t = (double)tau[i], b = (double)back[i];
            assert_true(fabs(b - lambda * t) < tol() * 8.0 * tau_limits[i]);
            assert_true(fabs((double)info.tau_lost[i] - (t - b)) < tol() * 8.0 * tau_limits[i]);
            norm_tau += t * t;
            norm_back += b * b;
            dot += t * b;
        }
        /* same direction: cosine 1 */
        assert_true(fabs(dot / sqrt(norm_tau * norm_back) - 1.0) < tol());
    }
}

static void test_curve_inverse_round_trip(void **state)
{
    auvmpc_thruster_curve_t c;
    int i;
    (void)state;
    auvmpc_thruster_curve_default(&c);
    assert_int_equal(auvmpc_thruster_curve_check(&c), AUVMPC_OK);
    for (i = -200; i <= 200; ++i) {
        /* thrust -> command -> thrust over both maxima */
        double t_in = i >= 0 ? (double)c.thrust_fwd_max * i / 200.0 : (double)c.thrust_rev_max * i / 200.0;
        auvmpc_real_t cmd, t_out;
        assert_int_equal(auvmpc_thruster_cmd(&c, (auvmpc_real_t)t_in, &cmd), AUVMPC_OK);
        if (i != 0) {
            assert_true(fabs((double)cmd) > (double)c.deadband);
            assert_true(fabs((double)cmd) <= (double)c.cmd_max);
            assert_true(((double)cmd > 0.0) == (i > 0));
        } else {
            assert_true((double)cmd == 0.0);
        }
        assert_int_equal(auvmpc_thruster_thrust(&c, cmd, &t_out), AUVMPC_OK);
        assert_true(fabs((double)t_out - t_in) < tol() * 120.0);
    }
    for (i = -8191; i <= 8191; i += 37) {
        /* command -> thrust -> command outside the deadband */
        auvmpc_real_t t, back;
        if (i >= -c.deadband && i <= c.deadband) {
            assert_int_equal(auvmpc_thruster_thrust(&c, (auvmpc_real_t)i, &t), AUVMPC_OK);
            assert_true((double)t == 0.0);
            continue;
        }
        assert_int_equal(auvmpc_thruster_thrust(&c, (auvmpc_real_t)i, &t), AUVMPC_OK);
        assert_int_equal(auvmpc_thruster_cmd(&c, t, &back), AUVMPC_OK);
        /* near the deadband the curve is flat (dT/dc -> 0), so the inverse
         * amplifies rounding: allow sqrt(eps) relative there */
        assert_true(fabs((double)back - (double)i) < 8191.0 * sqrt((double)AUVMPC_EPS));
        assert_int_equal(auvmpc_thruster_quantize(back), i);
    }
    /* monotonic curve */
    {
        auvmpc_real_t prev, t;
        assert_int_equal(auvmpc_thruster_thrust(&c, (auvmpc_real_t)-8191, &prev), AUVMPC_OK);
        assert_true(fabs((double)prev + (double)c.thrust_rev_max) < tol() * 100.0);
        for (i = -8190; i <= 8191; ++i) {
            assert_int_equal(auvmpc_thruster_thrust(&c, (auvmpc_real_t)i, &t), AUVMPC_OK);
            assert_true((double)t >= (double)prev);
            prev = t;
        }
        assert_true(fabs((double)prev - (double)c.thrust_fwd_max) < tol() * 120.0);
    }
}

static void test_quantize(void **state)
{
    (void)state;
    assert_int_equal(auvmpc_thruster_quantize(AUVMPC_R(0.0)), 0);
    assert_int_equal(auvmpc_thruster_quantize(AUVMPC_R(0.49)), 0);
    assert_int_equal(auvmpc_thruster_quantize(AUVMPC_R(0.5)), 1);
    assert_int_equal(auvmpc_thruster_quantize(AUVMPC_R(-0.5)), -1);
    assert_int_equal(auvmpc_thruster_quantize(AUVMPC_R(-2.4)), -2);
    assert_int_equal(auvmpc_thruster_quantize(AUVMPC_R(1234.6)), 1235);
    assert_int_equal(auvmpc_thruster_quantize(AUVMPC_R(9000.0)), 8191);
    assert_int_equal(auvmpc_thruster_quantize(AUVMPC_R(-9000.0)), -8192);
    assert_int_equal(auvmpc_thruster_quantize(AUVMPC_R(1e30)), 8191);
    assert_int_equal(auvmpc_thruster_quantize((auvmpc_real_t)NAN), 0);
    assert_int_equal(auvmpc_thruster_quantize((auvmpc_real_t)INFINITY), 8191);
}

static void test_commands_match_tau_within_quantization(void **state)
{
    auvmpc_alloc_t a;
    int trial, i, k;
    (void)state;
    init_default(&a);
    for (trial = 0; trial < 200; ++trial) {
        auvmpc_real_t tau[ND], f[NT];
        int16_t cmd[NT];
        auvmpc_alloc_info_t info;
        for (i = 0; i < ND; ++i) {
            tau[i] = (auvmpc_real_t)(0.5 * tau_limits[i] * uniform_pm1());
        }
        assert_int_equal(auvmpc_alloc_commands(&a, tau, cmd, f, &info), AUVMPC_OK);
        for (k = 0; k < NT; ++k) {
            auvmpc_real_t t;
            double step;
            assert_true(cmd[k] >= -a.curve.cmd_max && cmd[k] <= a.curve.cmd_max);
            /* thrust of the command is within half a count's slope of f */
            assert_int_equal(auvmpc_thruster_thrust(&a.curve, (auvmpc_real_t)cmd[k], &t), AUVMPC_OK);
            step = 2.0 * 120.0 / (double)(a.curve.cmd_max - a.curve.deadband);
            if (f[k] != AUVMPC_R(0.0) && fabs((double)f[k]) > 1e-3) {
                assert_true(fabs((double)t - (double)f[k]) <= step);
                assert_true((cmd[k] > 0) == (f[k] > AUVMPC_R(0.0)));
            }
        }
        for (i = 0; i < ND; ++i) {
            /* 8 thrusters, each off by at most one step, lever arm <= 1 m */
            assert_true(fabs((double)info.tau_commanded[i] - (double)tau[i]) <= 8.0 * 0.04);
        }
    }
}

static void test_bad_input(void **state)
{
    auvmpc_alloc_t a, uninit;
    auvmpc_thruster_t g[NT];
    auvmpc_thruster_curve_t c;
    auvmpc_real_t tau[ND] = {AUVMPC_R(10.0), AUVMPC_R(0.0), AUVMPC_R(0.0), AUVMPC_R(0.0), AUVMPC_R(0.0)};
    auvmpc_real_t f[NT], out;
    int16_t cmd[NT];
    auvmpc_alloc_info_t info;
    int k;
    (void)state;
    init_default(&a);

    /* NaN and Inf in tau: error, thrusters stopped */
    tau[3] = (auvmpc_real_t)NAN;
    for (k = 0; k < NT; ++k) {
        f[k] = AUVMPC_R(5.0);
        cmd[k] = 77;
    }
    assert_int_equal(auvmpc_alloc_thrusts(&a, tau, f, &info), AUVMPC_ERR_NONFINITE);
    assert_true((double)info.scale == 0.0);
    for (k = 0; k < NT; ++k) {
        assert_true((double)f[k] == 0.0);
    }
    assert_int_equal(auvmpc_alloc_commands(&a, tau, cmd, NULL, &info), AUVMPC_ERR_NONFINITE);
    for (k = 0; k < NT; ++k) {
        assert_int_equal(cmd[k], 0);
    }
    tau[3] = (auvmpc_real_t)INFINITY;
    assert_int_equal(auvmpc_alloc_thrusts(&a, tau, f, NULL), AUVMPC_ERR_NONFINITE);
    /* finite, but B+ tau overflows for thruster 1 (its row of B+ is all positive) */
    tau[0] = AUVMPC_REAL_MAX;
    tau[1] = AUVMPC_REAL_MAX;
    tau[3] = AUVMPC_R(0.0);
    tau[4] = AUVMPC_REAL_MAX;
    assert_int_equal(auvmpc_alloc_thrusts(&a, tau, f, NULL), AUVMPC_ERR_NONFINITE);
    for (k = 0; k < NT; ++k) {
        assert_true((double)f[k] == 0.0);
    }
    tau[0] = AUVMPC_R(10.0);
    tau[1] = AUVMPC_R(0.0);
    tau[4] = AUVMPC_R(0.0);
    assert_int_equal(auvmpc_alloc_thrusts(&a, tau, f, NULL), AUVMPC_OK);

    /* NULL and uninitialised */
    assert_int_equal(auvmpc_alloc_thrusts(NULL, tau, f, NULL), AUVMPC_ERR_NULL);
    assert_int_equal(auvmpc_alloc_thrusts(&a, NULL, f, NULL), AUVMPC_ERR_NULL);
    assert_int_equal(auvmpc_alloc_init(NULL, NULL, NULL), AUVMPC_ERR_NULL);
    uninit.magic = 0u;
    assert_int_equal(auvmpc_alloc_thrusts(&uninit, tau, f, NULL), AUVMPC_ERR_STATE);
    assert_int_equal(auvmpc_alloc_tau(&uninit, f, tau), AUVMPC_ERR_STATE);
    f[2] = (auvmpc_real_t)NAN;
    assert_int_equal(auvmpc_alloc_tau(&a, f, tau), AUVMPC_ERR_NONFINITE);
    assert_true((double)tau[0] == 0.0);

    /* geometry: not a unit direction; NaN; a layout without heave */
    auvmpc_alloc_geometry_default(g);
    g[1].dir[0] = AUVMPC_R(2.0);
    assert_int_equal(auvmpc_alloc_init(&a, g, NULL), AUVMPC_ERR_SETTING);
    assert_int_equal(auvmpc_alloc_thrusts(&a, tau, f, NULL), AUVMPC_ERR_STATE);
    auvmpc_alloc_geometry_default(g);
    g[5].pos[1] = (auvmpc_real_t)NAN;
    assert_int_equal(auvmpc_alloc_init(&a, g, NULL), AUVMPC_ERR_NONFINITE);
    auvmpc_alloc_geometry_default(g);
    for (k = 4; k < NT; ++k) { /* verticals turned horizontal: no heave, no pitch */
        g[k].dir[0] = AUVMPC_R(1.0);
        g[k].dir[2] = AUVMPC_R(0.0);
    }
    assert_int_equal(auvmpc_alloc_init(&a, g, NULL), AUVMPC_ERR_SETTING);

    /* curve ranges */
    auvmpc_thruster_curve_default(&c);
    c.deadband = c.cmd_max;
    assert_int_equal(auvmpc_thruster_curve_check(&c), AUVMPC_ERR_SETTING);
    assert_int_equal(auvmpc_alloc_init(&a, NULL, &c), AUVMPC_ERR_SETTING);
    auvmpc_thruster_curve_default(&c);
    c.cmd_max = 9000;
    assert_int_equal(auvmpc_thruster_curve_check(&c), AUVMPC_ERR_SETTING);
    auvmpc_thruster_curve_default(&c);
    c.thrust_rev_max = (auvmpc_real_t)NAN;
    assert_int_equal(auvmpc_thruster_curve_check(&c), AUVMPC_ERR_NONFINITE);
    assert_int_equal(auvmpc_thruster_thrust(&c, AUVMPC_R(100.0), &out), AUVMPC_ERR_SETTING);
    auvmpc_thruster_curve_default(&c);
    c.thrust_fwd_max = AUVMPC_R(-1.0);
    assert_int_equal(auvmpc_thruster_curve_check(&c), AUVMPC_ERR_SETTING);
    auvmpc_thruster_curve_default(&c);
    assert_int_equal(auvmpc_thruster_thrust(&c, (auvmpc_real_t)NAN, &out), AUVMPC_ERR_NONFINITE);
    assert_true((double)out == 0.0);
    assert_int_equal(auvmpc_thruster_cmd(&c, (auvmpc_real_t)NAN, &out), AUVMPC_ERR_NONFINITE);
    assert_int_equal(auvmpc_thruster_cmd(&c, AUVMPC_R(1.0), NULL), AUVMPC_ERR_NULL);
    assert_int_equal(auvmpc_thruster_cmd(NULL, AUVMPC_R(1.0), &out), AUVMPC_ERR_NULL);
    /* beyond the maxima: clamped to full command */
    assert_int_equal(auvmpc_thruster_cmd(&c, AUVMPC_R(1000.0), &out), AUVMPC_OK);
    assert_true((double)out == (double)c.cmd_max);
    assert_int_equal(auvmpc_thruster_cmd(&c, AUVMPC_R(-1000.0), &out), AUVMPC_OK);
    assert_true((double)out == -(double)c.cmd_max);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_matrix_is_consistent_with_geometry),
        cmocka_unit_test(test_pseudo_inverse_is_minimum_norm),
        cmocka_unit_test(test_inside_envelope_is_reproduced),
        cmocka_unit_test(test_minimum_norm_has_no_roll_moment),
        cmocka_unit_test(test_outside_envelope_keeps_direction),
        cmocka_unit_test(test_curve_inverse_round_trip),
        cmocka_unit_test(test_quantize),
        cmocka_unit_test(test_commands_match_tau_within_quantization),
        cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
