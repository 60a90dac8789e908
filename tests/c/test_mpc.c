/* cmocka tests of the double closed-loop MPC (mpc.h): settings checks,
 * bad input leaves the state untouched, held output when a QP fails, outputs
 * within bounds over a closed loop on the nonlinear model, soft bounds keep
 * the QP feasible, determinism. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "auvmpc/mpc.h"

#define N AUVMPC_NDOF
#define RMAX(a, b) ((a) > (b) ? (a) : (b))
#define RMIN(a, b) ((a) < (b) ? (a) : (b))
#ifdef AUVMPC_SINGLE_PRECISION
#define TOL 1e-3
#else
#define TOL 1e-7
#endif

/* Controllers are large (the host build's QP is ~100 KiB): keep them static. */
static auvmpc_controller_t ctl_a;
static auvmpc_controller_t ctl_b;
static auvmpc_controller_t ctl_copy;
static auvmpc_qp_problem_t prob;
static auvmpc_real_t ref[AUVMPC_NP_MAX * N];

/* The paper's spiral, sampled at t = t0 + Ts, ..., t0 + np Ts. */
static void spiral_ref(double t0, double ts, int np, auvmpc_real_t *out)
{
    int i;
    for (i = 0; i < np; ++i) {
        const double t = t0 + ts * (i + 1);
        const double xd = 0.3 * cos(0.03 * t);
        const double yd = -0.3 * sin(0.03 * t);
        out[i * N + 0] = (auvmpc_real_t)(10 * sin(0.03 * t));
        out[i * N + 1] = (auvmpc_real_t)(10 * cos(0.03 * t));
        out[i * N + 2] = (auvmpc_real_t)(-0.05 * t);
        out[i * N + 3] = (auvmpc_real_t)atan2(0.05, hypot(xd, yd));
        out[i * N + 4] = (auvmpc_real_t)atan2(yd, xd);
    }
}

static void init_default(auvmpc_controller_t *ctl, auvmpc_settings_t *s_out)
{
    auvmpc_vehicle_t v;
    auvmpc_settings_t s;
    auvmpc_vehicle_default(&v);
    auvmpc_settings_default(&s);
    assert_int_equal(auvmpc_controller_init(ctl, &v, &s), AUVMPC_OK);
    if (s_out != NULL) {
        *s_out = s;
    }
}

static void make_input(auvmpc_input_t *in, const auvmpc_real_t eta[N], const auvmpc_real_t nu[N])
{
    memset(in, 0, sizeof *in);
    memcpy(in->eta, eta, sizeof in->eta);
    memcpy(in->nu, nu, sizeof in->nu);
    in->current_known = false;
    in->eta_ref = ref;
}

/* One sample of the nonlinear 5-DOF model (model.h), explicit Euler in 20 substeps. */
static void plant_step(const auvmpc_vehicle_t *v, double ts, const auvmpc_real_t tau[N], auvmpc_real_t eta[N],
                       auvmpc_real_t nu[N])
{
    auvmpc_real_t m[N * N], c[N * N], d[N * N], j[N * N], g[N];
    int s, r, k;
    auvmpc_model_m(v, m);
    for (s = 0; s < 20; ++s) {
        auvmpc_real_t acc[N], deta[N];
        const auvmpc_real_t h = (auvmpc_real_t)(ts / 20);
        auvmpc_model_c(v, nu, c);
        auvmpc_model_d(v, nu, d);
        auvmpc_model_g(v, eta, g);
        auvmpc_model_j(eta, j);
        for (r = 0; r < N; ++r) {
            auvmpc_real_t f = tau[r] - g[r];
            deta[r] = 0;
            for (k = 0; k < N; ++k) {
                f -= (c[r * N + k] + d[r * N + k]) * nu[k];
                deta[r] += j[r * N + k] * nu[k];
            }
            acc[r] = f / m[r * N + r];
        }
        for (r = 0; r < N; ++r) {
            eta[r] += h * deta[r];
            nu[r] += h * acc[r];
        }
    }
}

static void test_default_settings(void **state)
{
    auvmpc_settings_t s;
    (void)state;
    auvmpc_settings_default(&s);
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_OK);
    assert_true(s.ts == AUVMPC_R(0.5));
    assert_int_equal(s.outer.np, 40);
    assert_int_equal(s.outer.nc, 4);
    assert_int_equal(s.inner.np, 40);
    assert_int_equal(s.inner.nc, 4);
    assert_int_equal(s.outer.mode, AUVMPC_PRED_RTI);
    assert_int_equal(s.inner.mode, AUVMPC_PRED_LTV);
    assert_int_equal(s.inner_disc, AUVMPC_DISC_TUSTIN);
    assert_true(s.outer_feedforward);
    assert_int_equal(s.hold_max, 4);
    assert_true(s.outer.u_max[0] == AUVMPC_R(2.0));
    assert_true(s.inner.du_max[3] == AUVMPC_R(10.0));
    assert_true(s.inner.n_soft_steps > 0);
}

static void test_settings_errors(void **state)
{
    auvmpc_settings_t s0;
    auvmpc_settings_t s;
    (void)state;
    auvmpc_settings_default(&s0);
    assert_int_equal(auvmpc_settings_check(NULL), AUVMPC_ERR_NULL);
    s = s0; s.outer.np = 0;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_DIMENSION);
    s = s0; s.inner.np = AUVMPC_NP_MAX + 1;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_DIMENSION);
    s = s0; s.outer.nc = AUVMPC_NC_MAX + 1;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_DIMENSION);
    s = s0; s.outer.np = 3; s.outer.nc = 4;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_DIMENSION);
    s = s0; s.inner.n_soft_steps = AUVMPC_SOFT_STEPS_MAX + 1;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_DIMENSION);
    s = s0; s.outer.q[2] = 0;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.inner.r[1] = -1;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.inner.r[1] = (auvmpc_real_t)NAN;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_NONFINITE);
    s = s0; s.outer.du_max[0] = 0;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.inner.u_min[0] = 300;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.inner.y_min[4] = (auvmpc_real_t)NAN;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_NONFINITE);
    s = s0; s.inner.soft_l1 = 0;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.inner.soft_l2 = 0;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.ts = 0;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.ts = (auvmpc_real_t)INFINITY;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_NONFINITE);
    s = s0; s.outer.mode = (auvmpc_pred_mode_t)7;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.inner_disc = (auvmpc_disc_t)5;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.inner.mode = AUVMPC_PRED_RTI; /* the outer loop's mode only */
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.outer.mode = AUVMPC_PRED_RTI;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_OK);
    s = s0; s.hold_max = -1;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.hold_max = AUVMPC_MPC_HOLD_MAX + 1;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.hold_max = AUVMPC_MPC_HOLD_MAX;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_OK);
    s = s0; s.qp.max_iter = -1;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.current_persistence = (auvmpc_real_t)1.5;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.current_persistence = (auvmpc_real_t)NAN;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_NONFINITE);
    s = s0; s.current_mean_window = 0;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.current_mean_window = AUVMPC_MPC_CURRENT_WINDOW_MAX + 1;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_ERR_SETTING);
    s = s0; s.current_persistence = 0; s.current_mean_window = AUVMPC_MPC_CURRENT_WINDOW_MAX;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_OK);
    /* Absent bounds (+-AUVMPC_QP_INF) are accepted. */
    s = s0; s.outer.u_max[1] = AUVMPC_QP_INF; s.outer.u_min[1] = -AUVMPC_QP_INF;
    assert_int_equal(auvmpc_settings_check(&s), AUVMPC_OK);
}

static void test_init_and_set_settings_errors(void **state)
{
    auvmpc_vehicle_t v;
    auvmpc_settings_t s;
    auvmpc_settings_t bad;
    auvmpc_input_t in;
    auvmpc_output_t out;
    const auvmpc_real_t zero[N] = {0, 0, 0, 0, 0};
    (void)state;
    auvmpc_vehicle_default(&v);
    auvmpc_settings_default(&s);
    bad = s;
    bad.inner.nc = 0;
    assert_int_equal(auvmpc_controller_init(&ctl_a, &v, &bad), AUVMPC_ERR_DIMENSION);
    spiral_ref(0, 0.5, s.outer.np, ref);
    make_input(&in, zero, zero);
    assert_int_equal(auvmpc_controller_step(&ctl_a, &in, &out), AUVMPC_ERR_STATE);
    assert_int_equal(auvmpc_controller_init(NULL, &v, &s), AUVMPC_ERR_NULL);
    assert_int_equal(auvmpc_controller_init(&ctl_a, &v, &s), AUVMPC_OK);
    memcpy(&ctl_copy, &ctl_a, sizeof ctl_a);
    assert_int_equal(auvmpc_controller_set_settings(&ctl_a, &bad), AUVMPC_ERR_DIMENSION);
    assert_memory_equal(&ctl_copy, &ctl_a, sizeof ctl_a);
    bad = s;
    bad.outer.mode = AUVMPC_PRED_PAPER;
    assert_int_equal(auvmpc_controller_set_settings(&ctl_a, &bad), AUVMPC_OK);
    assert_int_equal(ctl_a.settings.outer.mode, AUVMPC_PRED_PAPER);
}

static void test_bad_input_leaves_state(void **state)
{
    auvmpc_settings_t s;
    auvmpc_input_t in;
    auvmpc_output_t out;
    auvmpc_output_t out_before;
    auvmpc_real_t eta[N] = {0, 5, 0, 0, 0};
    auvmpc_real_t nu[N] = {0, 0, 0, 0, 0};
    int k;
    (void)state;
    init_default(&ctl_a, &s);
    spiral_ref(0, s.ts, s.outer.np, ref);
    make_input(&in, eta, nu);
    assert_int_equal(auvmpc_controller_step(&ctl_a, &in, &out), AUVMPC_OK);
    memcpy(&ctl_copy, &ctl_a, sizeof ctl_a);
    memset(&out, 0x5a, sizeof out);
    memcpy(&out_before, &out, sizeof out);
    for (k = 0; k < 5; ++k) {
        auvmpc_input_t b = in;
        if (k == 0) {
            b.eta[3] = (auvmpc_real_t)NAN;
        } else if (k == 1) {
            b.nu[0] = (auvmpc_real_t)INFINITY;
        } else if (k == 2) {
            b.current_known = true;
            b.current_ned[1] = (auvmpc_real_t)NAN;
        } else if (k == 3) {
            ref[(s.outer.np - 1) * N + 4] = (auvmpc_real_t)NAN; /* last reference row */
        } else {
            b.eta_ref = NULL;
        }
        assert_int_not_equal(auvmpc_controller_step(&ctl_a, &b, &out), AUVMPC_OK);
        assert_int_not_equal(auvmpc_controller_step_outer(&ctl_a, &b, &out), AUVMPC_OK);
        assert_int_not_equal(auvmpc_outer_build_qp(&ctl_a, &b, &prob), AUVMPC_OK);
        assert_memory_equal(&ctl_copy, &ctl_a, sizeof ctl_a);
        assert_memory_equal(&out_before, &out, sizeof out);
        spiral_ref(0, s.ts, s.outer.np, ref);
    }
    assert_int_equal(auvmpc_controller_step(&ctl_a, &in, NULL), AUVMPC_ERR_NULL);
    assert_int_equal(auvmpc_controller_step(NULL, &in, &out), AUVMPC_ERR_NULL);
    assert_memory_equal(&ctl_copy, &ctl_a, sizeof ctl_a);
    {
        const auvmpc_real_t bad_tau[N] = {0, 0, (auvmpc_real_t)NAN, 0, 0};
        assert_int_equal(auvmpc_controller_reset(&ctl_a, NULL, bad_tau), AUVMPC_ERR_NONFINITE);
        assert_memory_equal(&ctl_copy, &ctl_a, sizeof ctl_a);
    }
}

static void check_loop_held(const auvmpc_loop_info_t *info, const auvmpc_real_t *u, const auvmpc_real_t *u_prev)
{
    int d;
    /* Anything short of optimal holds the previous input. */
    assert_true(info->held == (info->status != AUVMPC_QP_OPTIMAL));
    for (d = 0; d < N; ++d) {
        assert_true(isfinite(u[d]));
        if (info->held) {
            assert_true(u[d] == u_prev[d]);
        }
    }
}

static void test_held_output_when_qp_fails(void **state)
{
    auvmpc_vehicle_t v;
    auvmpc_settings_t s;
    auvmpc_input_t in;
    auvmpc_output_t out;
    const auvmpc_real_t nu_prev[N] = {AUVMPC_R(0.1), 0, AUVMPC_R(-0.05), 0, AUVMPC_R(0.01)};
    const auvmpc_real_t tau_prev[N] = {20, -10, 5, 1, -2};
    auvmpc_real_t eta[N] = {0, 5, 0, 0, 0};
    /* Measured velocity far from the command: the inner QP needs several bounds. */
    auvmpc_real_t nu[N] = {-1, AUVMPC_R(0.5), AUVMPC_R(-0.5), AUVMPC_R(0.04), AUVMPC_R(-0.04)};
    int d;
    (void)state;
    auvmpc_vehicle_default(&v);
    auvmpc_settings_default(&s);
    s.qp.max_iter = 1; /* the first step from 5 m off the path needs more */
    assert_int_equal(auvmpc_controller_init(&ctl_a, &v, &s), AUVMPC_OK);
    assert_int_equal(auvmpc_controller_reset(&ctl_a, nu_prev, tau_prev), AUVMPC_OK);
    spiral_ref(0, s.ts, s.outer.np, ref);
    make_input(&in, eta, nu);
    assert_int_equal(auvmpc_controller_step(&ctl_a, &in, &out), AUVMPC_OK);
    assert_int_equal(out.outer.status, AUVMPC_QP_ITER_LIMIT);
    assert_true(out.outer.held);
    assert_int_equal(out.inner.status, AUVMPC_QP_ITER_LIMIT);
    assert_true(out.inner.held);
    check_loop_held(&out.outer, out.nu_cmd, nu_prev);
    check_loop_held(&out.inner, out.tau, tau_prev);
    for (d = 0; d < N; ++d) {
        assert_true(ctl_a.tau_prev[d] == tau_prev[d]);
        assert_true(ctl_a.nu_prev[d] == nu_prev[d]);
    }
    /* With the normal iteration cap the same step is solved. */
    s.qp.max_iter = 0;
    assert_int_equal(auvmpc_controller_set_settings(&ctl_a, &s), AUVMPC_OK);
    assert_int_equal(auvmpc_controller_step(&ctl_a, &in, &out), AUVMPC_OK);
    assert_int_equal(out.outer.status, AUVMPC_QP_OPTIMAL);
    assert_int_equal(out.inner.status, AUVMPC_QP_OPTIMAL);
    check_loop_held(&out.outer, out.nu_cmd, nu_prev);
    check_loop_held(&out.inner, out.tau, tau_prev);
}

/* Degradation: a QP that keeps failing holds the loop's input for hold_max
 * samples, then ramps it to zero at the increment bound (info.fallback), and
 * a solved QP ends the fallback. */
static void test_failed_qp_holds_then_ramps_to_zero(void **state)
{
    auvmpc_vehicle_t v;
    auvmpc_settings_t s;
    auvmpc_input_t in;
    auvmpc_output_t out;
    const auvmpc_real_t nu_prev[N] = {AUVMPC_R(0.1), 0, AUVMPC_R(-0.05), 0, AUVMPC_R(0.01)};
    const auvmpc_real_t tau_prev[N] = {180, -130, 75, 23, -41};
    auvmpc_real_t eta[N] = {0, 5, 0, 0, 0};
    auvmpc_real_t nu[N] = {-1, AUVMPC_R(0.5), AUVMPC_R(-0.5), AUVMPC_R(0.04), AUVMPC_R(-0.04)};
    auvmpc_real_t tau_last[N];
    auvmpc_real_t nu_last[N];
    const int hold = 3;
    int k, d, zero_at = -1;
    (void)state;
    auvmpc_vehicle_default(&v);
    auvmpc_settings_default(&s);
    assert_int_equal(s.hold_max, 4); /* the documented default */
    s.qp.max_iter = 1; /* every QP of this state needs more: both loops fail at every step */
    s.hold_max = hold;
    assert_int_equal(auvmpc_controller_init(&ctl_a, &v, &s), AUVMPC_OK);
    assert_int_equal(auvmpc_controller_reset(&ctl_a, nu_prev, tau_prev), AUVMPC_OK);
    spiral_ref(0, s.ts, s.outer.np, ref);
    make_input(&in, eta, nu);
    memcpy(tau_last, tau_prev, sizeof tau_last);
    memcpy(nu_last, nu_prev, sizeof nu_last);
    for (k = 1; k <= hold + 12; ++k) {
        bool all_zero = true;
        assert_int_equal(auvmpc_controller_step(&ctl_a, &in, &out), AUVMPC_OK);
        assert_int_equal(out.inner.status, AUVMPC_QP_ITER_LIMIT);
        assert_int_equal(out.outer.status, AUVMPC_QP_ITER_LIMIT);
        assert_int_equal(out.inner.n_failed, k);
        assert_int_equal(out.outer.n_failed, k);
        assert_true(out.inner.held == (k <= hold));
        assert_true(out.inner.fallback == (k > hold));
        assert_true(out.outer.fallback == (k > hold));
        for (d = 0; d < N; ++d) {
            if (k <= hold) {
                /* held bit for bit */
                assert_true(out.tau[d] == tau_prev[d]);
                assert_true(out.nu_cmd[d] == nu_prev[d]);
            } else {
                /* towards zero by the increment bound, never past it, never away */
                const auvmpc_real_t want = tau_last[d] > 0 ? RMAX(tau_last[d] - s.inner.du_max[d], 0)
                                                           : RMIN(tau_last[d] + s.inner.du_max[d], 0);
                const auvmpc_real_t want_nu = nu_last[d] > 0 ? RMAX(nu_last[d] - s.outer.du_max[d], 0)
                                                             : RMIN(nu_last[d] + s.outer.du_max[d], 0);
                assert_true(fabs((double)(out.tau[d] - want)) <= TOL * 200);
                assert_true(fabs((double)(out.nu_cmd[d] - want_nu)) <= TOL);
            }
            assert_true(isfinite(out.tau[d]));
            all_zero = all_zero && out.tau[d] == 0 && out.nu_cmd[d] == 0;
        }
        memcpy(tau_last, out.tau, sizeof tau_last);
        memcpy(nu_last, out.nu_cmd, sizeof nu_last);
        if (all_zero && zero_at < 0) {
            zero_at = k;
        }
    }
    /* 180 N at 50 N per sample and 41 N m at 10 N m: zero 5 samples after the hold */
    assert_int_equal(zero_at, hold + 5);
    /* A solved QP ends the fallback: the loops start again from the ramped inputs. */
    s.qp.max_iter = 0;
    assert_int_equal(auvmpc_controller_set_settings(&ctl_a, &s), AUVMPC_OK);
    assert_int_equal(auvmpc_controller_step(&ctl_a, &in, &out), AUVMPC_OK);
    assert_int_equal(out.inner.status, AUVMPC_QP_OPTIMAL);
    assert_false(out.inner.fallback || out.inner.held || out.outer.fallback || out.outer.held);
    assert_int_equal(out.inner.n_failed, 0);
    assert_int_equal(out.outer.n_failed, 0);
    for (d = 0; d < N; ++d) {
        assert_true(fabs((double)out.tau[d]) <= (double)s.inner.du_max[d] * (1 + TOL));
    }
    /* hold_max = 0: the first failure falls back */
    s.qp.max_iter = 1;
    s.hold_max = 0;
    assert_int_equal(auvmpc_controller_set_settings(&ctl_a, &s), AUVMPC_OK);
    assert_int_equal(auvmpc_controller_reset(&ctl_a, nu_prev, tau_prev), AUVMPC_OK);
    assert_int_equal(auvmpc_controller_step(&ctl_a, &in, &out), AUVMPC_OK);
    assert_true(out.inner.fallback && !out.inner.held);
    assert_true(fabs((double)(out.tau[0] - (tau_prev[0] - s.inner.du_max[0]))) <= TOL * 200);
}

static void test_bounds_over_closed_loop(void **state)
{
    auvmpc_vehicle_t v;
    auvmpc_settings_t s;
    auvmpc_input_t in;
    auvmpc_output_t out;
    auvmpc_real_t eta[N] = {0, 5, 0, 0, 0};
    auvmpc_real_t nu[N] = {0, 0, 0, 0, 0};
    auvmpc_real_t nu_prev[N] = {0, 0, 0, 0, 0};
    auvmpc_real_t tau_prev[N] = {0, 0, 0, 0, 0};
    double err = 0;
    int k, d;
    (void)state;
    auvmpc_vehicle_default(&v);
    init_default(&ctl_a, &s);
    for (k = 0; k < 120; ++k) {
        spiral_ref(k * (double)s.ts, (double)s.ts, s.outer.np, ref);
        make_input(&in, eta, nu);
        in.current_known = true;
        in.current_ned[0] = AUVMPC_R(0.15);
        in.current_ned[1] = AUVMPC_R(0.15);
        assert_int_equal(auvmpc_controller_step(&ctl_a, &in, &out), AUVMPC_OK);
        assert_false(out.outer.held);
        assert_false(out.inner.held);
        for (d = 0; d < N; ++d) {
            const double tol_u = TOL * 10 * (1 + (double)s.inner.u_max[d]);
            assert_true(isfinite(out.tau[d]) && isfinite(out.nu_cmd[d]));
            assert_true((double)out.tau[d] <= (double)s.inner.u_max[d] + tol_u);
            assert_true((double)out.tau[d] >= (double)s.inner.u_min[d] - tol_u);
            assert_true(fabs((double)(out.tau[d] - tau_prev[d])) <= (double)s.inner.du_max[d] + tol_u);
            assert_true((double)out.nu_cmd[d] <= (double)s.outer.u_max[d] + TOL);
            assert_true((double)out.nu_cmd[d] >= (double)s.outer.u_min[d] - TOL);
            assert_true(fabs((double)(out.nu_cmd[d] - nu_prev[d])) <= (double)s.outer.du_max[d] + TOL);
        }
        memcpy(nu_prev, out.nu_cmd, sizeof nu_prev);
        memcpy(tau_prev, out.tau, sizeof tau_prev);
        /* Plant: water-relative dynamics in a 0.15 m/s NED current, tracked from 5 m off. */
        {
            auvmpc_real_t nuc[N];
            auvmpc_real_t nur[N];
            auvmpc_real_t eta_w[N];
            const auvmpc_real_t vc[3] = {AUVMPC_R(0.15), AUVMPC_R(0.15), 0};
            auvmpc_model_current_body(eta, vc, nuc);
            for (d = 0; d < N; ++d) {
                nur[d] = nu[d] - nuc[d];
                eta_w[d] = eta[d];
            }
            plant_step(&v, (double)s.ts, out.tau, eta_w, nur);
            /* eta moves with the ground velocity: the water-relative part plus the current. */
            for (d = 0; d < 3; ++d) {
                eta[d] = eta_w[d] + s.ts * vc[d];
            }
            eta[3] = eta_w[3];
            eta[4] = eta_w[4];
            auvmpc_model_current_body(eta, vc, nuc);
            for (d = 0; d < N; ++d) {
                nu[d] = nur[d] + nuc[d];
            }
        }
    }
    spiral_ref(120 * (double)s.ts - (double)s.ts, (double)s.ts, 1, ref);
    for (d = 0; d < 3; ++d) {
        err += ((double)eta[d] - (double)ref[d]) * ((double)eta[d] - (double)ref[d]);
    }
    /* From 5 m off, the spiral is tracked within a few cm after 60 s. */
    assert_true(sqrt(err) < 0.1);
}

static void test_soft_bounds_keep_qp_feasible(void **state)
{
    auvmpc_vehicle_t v;
    auvmpc_settings_t s;
    auvmpc_input_t in;
    auvmpc_output_t out;
    /* A disturbance pushed surge to 0.5 m/s against a (tightened) bound of
     * 0.05 m/s that no admissible force can restore by the next sample. */
    auvmpc_real_t eta[N] = {0, 10, 0, 0, 0};
    auvmpc_real_t nu[N] = {AUVMPC_R(0.5), 0, 0, 0, 0};
    const auvmpc_real_t tau_prev[N] = {300, 0, 0, 0, 0}; /* and the last force was above its bound */
    (void)state;
    auvmpc_vehicle_default(&v);
    auvmpc_settings_default(&s);
    s.inner.y_max[0] = AUVMPC_R(0.05);
    s.inner.y_min[0] = AUVMPC_R(-0.05);
    assert_int_equal(auvmpc_controller_init(&ctl_a, &v, &s), AUVMPC_OK);
    assert_int_equal(auvmpc_controller_reset(&ctl_a, NULL, tau_prev), AUVMPC_OK);
    spiral_ref(0, s.ts, s.outer.np, ref);
    make_input(&in, eta, nu);
    assert_int_equal(auvmpc_controller_step(&ctl_a, &in, &out), AUVMPC_OK);
    assert_int_equal(out.inner.status, AUVMPC_QP_OPTIMAL);
    assert_false(out.inner.held);
    assert_true(out.inner.slack > 0);
    /* Back toward the amplitude bound at the largest increment. */
    assert_true(fabs((double)out.tau[0] - 250.0) < 1e-3);
}

/* Amplitude rows the condensing keeps (condense.h): per step i, DOF and side
 * with a present bound, relaxed to what the increments reach, and left out
 * when the increment bounds already imply it (rhs >= i + 1). */
static int amplitude_rows(const auvmpc_loop_settings_t *ls, const auvmpc_real_t *u_prev)
{
    int i, d, side, count = 0;
    for (i = 0; i < ls->nc; ++i) {
        const auvmpc_real_t reach = (auvmpc_real_t)(i + 1);
        for (d = 0; d < N; ++d) {
            for (side = 0; side < 2; ++side) {
                const auvmpc_real_t bound = side == 0 ? ls->u_max[d] : ls->u_min[d];
                const auvmpc_real_t sign = side == 0 ? (auvmpc_real_t)1 : (auvmpc_real_t)-1;
                auvmpc_real_t rhs;
                if (bound >= AUVMPC_QP_INF || bound <= -AUVMPC_QP_INF) {
                    continue;
                }
                rhs = sign * (bound - u_prev[d]) / ls->du_max[d];
                if (rhs < -reach) {
                    rhs = -reach;
                }
                count += rhs < reach ? 1 : 0;
            }
        }
    }
    return count;
}

static void test_step_outer_and_build(void **state)
{
    auvmpc_settings_t s;
    auvmpc_input_t in;
    auvmpc_output_t out;
    auvmpc_real_t eta[N] = {0, 5, 0, 0, 0};
    auvmpc_real_t nu[N] = {0, 0, 0, 0, 0};
    int a, b, d;
    (void)state;
    init_default(&ctl_a, &s);
    spiral_ref(0, s.ts, s.outer.np, ref);
    make_input(&in, eta, nu);
    assert_int_equal(auvmpc_controller_step_outer(&ctl_a, &in, &out), AUVMPC_OK);
    assert_int_equal(out.outer.status, AUVMPC_QP_OPTIMAL);
    assert_int_equal(out.inner.status, AUVMPC_QP_NOT_SOLVED);
    for (d = 0; d < N; ++d) {
        assert_true(out.tau[d] == 0);
        assert_true(ctl_a.nu_prev[d] == out.nu_cmd[d]);
    }
    /* 5 m to the west of the path start: the command heads toward it. */
    assert_true(out.nu_cmd[1] > 0);
    assert_int_equal(auvmpc_outer_build_qp(&ctl_a, &in, &prob), AUVMPC_OK);
    assert_int_equal(prob.n, N * s.outer.nc);
    /* after the step: the build sees the new nu_prev */
    assert_int_equal(prob.m, amplitude_rows(&s.outer, ctl_a.nu_prev));
    assert_true(prob.m < 2 * N * s.outer.nc); /* nu(k-1) = 0: x, y, z cannot reach their bounds */
    assert_int_equal(auvmpc_inner_build_qp(&ctl_a, &in, out.nu_cmd, NULL, &prob), AUVMPC_OK);
    assert_int_equal(prob.n, N * s.inner.nc + 1);
    assert_int_equal(prob.m, 2 * N * s.inner.n_soft_steps + amplitude_rows(&s.inner, ctl_a.tau_prev));
    for (a = 0; a < prob.n; ++a) {
        assert_true(prob.H[a * prob.n + a] > 0);
        for (b = 0; b < a; ++b) {
            assert_true(prob.H[a * prob.n + b] == prob.H[b * prob.n + a]);
        }
    }
    assert_int_equal(auvmpc_inner_build_qp(&ctl_a, &in, NULL, NULL, &prob), AUVMPC_ERR_NULL);
}

/* A straight reference at heading 0 that the vehicle is on, at the
 * reference's speed over the first two steps (0.5 m/s), decelerating from
 * step 2 on to 0.1 m/s (a stop ramp inside the horizon). */
static void decel_ref(double ts, int np, auvmpc_real_t *out)
{
    double x = 0;
    int i;
    for (i = 0; i < np; ++i) {
        const double v = i < 2 ? 0.5 : RMAX(0.5 - 0.02 * (i - 1), 0.1);
        x += v * ts;
        memset(out + i * N, 0, N * sizeof *out);
        out[i * N + 0] = (auvmpc_real_t)x;
    }
}

/* Reference-velocity feedforward (settings.outer_feedforward): on the
 * decelerating reference, with nu(k-1) its speed, the held plan already
 * follows it, so the QP's linear term vanishes and the command keeps the
 * speed; without it the held last move cannot slow down and the optimum
 * moves. H is the same either way; paper mode ignores the setting. */
static void test_outer_feedforward(void **state)
{
    static auvmpc_qp_problem_t prob_b;
    auvmpc_settings_t s;
    auvmpc_input_t in;
    auvmpc_output_t out;
    const auvmpc_real_t eta[N] = {0, 0, 0, 0, 0};
    const auvmpc_real_t nu[N] = {AUVMPC_R(0.5), 0, 0, 0, 0};
    const auvmpc_real_t tau0[N] = {0, 0, 0, 0, 0};
    double f_ff = 0, f_old = 0, cmd_ff, cmd_old;
    int k, mode;
    (void)state;
    init_default(&ctl_a, &s);
    assert_true(s.outer_feedforward); /* the default */
    decel_ref(s.ts, s.outer.np, ref);
    make_input(&in, eta, nu);
    assert_int_equal(auvmpc_controller_reset(&ctl_a, nu, tau0), AUVMPC_OK);
    assert_int_equal(auvmpc_outer_build_qp(&ctl_a, &in, &prob), AUVMPC_OK);
    s.outer_feedforward = false;
    init_default(&ctl_b, NULL);
    assert_int_equal(auvmpc_controller_set_settings(&ctl_b, &s), AUVMPC_OK);
    assert_int_equal(auvmpc_controller_reset(&ctl_b, nu, tau0), AUVMPC_OK);
    assert_int_equal(auvmpc_outer_build_qp(&ctl_b, &in, &prob_b), AUVMPC_OK);
    assert_int_equal(prob.n, prob_b.n);
    assert_memory_equal(prob.H, prob_b.H, sizeof(auvmpc_real_t) * (size_t)(prob.n * prob.n));
    for (k = 0; k < prob.n; ++k) {
        f_ff = RMAX(f_ff, fabs((double)prob.f[k]));
        f_old = RMAX(f_old, fabs((double)prob_b.f[k]));
    }
    assert_true(f_ff < 1e3 * TOL);
    assert_true(f_old > 1.0);
    assert_int_equal(auvmpc_controller_step_outer(&ctl_a, &in, &out), AUVMPC_OK);
    assert_int_equal(out.outer.status, AUVMPC_QP_OPTIMAL);
    cmd_ff = (double)out.nu_cmd[0];
    assert_int_equal(auvmpc_controller_step_outer(&ctl_b, &in, &out), AUVMPC_OK);
    cmd_old = (double)out.nu_cmd[0];
    assert_true(fabs(cmd_ff - 0.5) < 1e2 * TOL);
    assert_true(fabs(cmd_old - 0.5) > 0.01);
    /* paper mode: the same QP with the feedforward on or off */
    for (mode = 0; mode < 2; ++mode) {
        auvmpc_controller_t *c = mode == 0 ? &ctl_a : &ctl_b;
        auvmpc_qp_problem_t *p = mode == 0 ? &prob : &prob_b;
        s.outer.mode = AUVMPC_PRED_PAPER;
        s.outer_feedforward = mode == 0;
        assert_int_equal(auvmpc_controller_set_settings(c, &s), AUVMPC_OK);
        assert_int_equal(auvmpc_controller_reset(c, nu, tau0), AUVMPC_OK);
        assert_int_equal(auvmpc_outer_build_qp(c, &in, p), AUVMPC_OK);
    }
    assert_memory_equal(prob.H, prob_b.H, sizeof(auvmpc_real_t) * (size_t)(prob.n * prob.n));
    assert_memory_equal(prob.f, prob_b.f, sizeof(auvmpc_real_t) * (size_t)prob.n);
}

static void test_deterministic(void **state)
{
    auvmpc_settings_t s;
    auvmpc_input_t in;
    auvmpc_output_t out_a;
    auvmpc_output_t out_b;
    auvmpc_real_t eta[N] = {AUVMPC_R(0.3), 5, AUVMPC_R(-0.2), AUVMPC_R(0.05), AUVMPC_R(0.1)};
    auvmpc_real_t nu[N] = {AUVMPC_R(0.1), 0, 0, 0, 0};
    int k;
    (void)state;
    init_default(&ctl_a, &s);
    init_default(&ctl_b, &s);
    for (k = 0; k < 10; ++k) {
        spiral_ref(k * (double)s.ts, (double)s.ts, s.outer.np, ref);
        make_input(&in, eta, nu);
        memset(&out_a, 0, sizeof out_a);
        memset(&out_b, 0, sizeof out_b);
        assert_int_equal(auvmpc_controller_step(&ctl_a, &in, &out_a), AUVMPC_OK);
        assert_int_equal(auvmpc_controller_step(&ctl_b, &in, &out_b), AUVMPC_OK);
        assert_memory_equal(out_a.tau, out_b.tau, sizeof out_a.tau);
        assert_memory_equal(out_a.nu_cmd, out_b.nu_cmd, sizeof out_a.nu_cmd);
        assert_int_equal(out_a.outer.iterations, out_b.outer.iterations);
        assert_int_equal(out_a.inner.iterations, out_b.inner.iterations);
        eta[1] += AUVMPC_R(0.01);
        nu[0] = out_a.nu_cmd[0];
    }
}

/* step_outer then step_inner is controller_step, bit for bit, over a closed
 * loop (warm starts and the LTV plan carried between the halves), in the
 * default (LTV) and the paper mode. */
static void test_split_step_equals_step(void **state)
{
    auvmpc_settings_t s;
    auvmpc_input_t in;
    auvmpc_output_t out_a;
    auvmpc_output_t out_b;
    int mode, k, d;
    (void)state;
    for (mode = 0; mode < 2; ++mode) {
        auvmpc_real_t eta[N] = {AUVMPC_R(0.3), 5, AUVMPC_R(-0.2), AUVMPC_R(0.05), AUVMPC_R(0.1)};
        auvmpc_real_t nu[N] = {AUVMPC_R(0.1), 0, 0, 0, 0};
        init_default(&ctl_a, &s);
        s.outer.mode = mode == 0 ? AUVMPC_PRED_LTV : AUVMPC_PRED_PAPER;
        s.inner.mode = s.outer.mode;
        assert_int_equal(auvmpc_controller_set_settings(&ctl_a, &s), AUVMPC_OK);
        assert_int_equal(auvmpc_controller_init(&ctl_b, &ctl_a.vehicle, &s), AUVMPC_OK);
        for (k = 0; k < 8; ++k) {
            spiral_ref(k * (double)s.ts, (double)s.ts, s.outer.np, ref);
            make_input(&in, eta, nu);
            memset(&out_a, 0, sizeof out_a);
            memset(&out_b, 0, sizeof out_b);
            assert_int_equal(auvmpc_controller_step(&ctl_a, &in, &out_a), AUVMPC_OK);
            assert_int_equal(auvmpc_controller_step_outer(&ctl_b, &in, &out_b), AUVMPC_OK);
            assert_int_equal(auvmpc_controller_step_inner(&ctl_b, &in, &out_b), AUVMPC_OK);
            assert_memory_equal(out_a.tau, out_b.tau, sizeof out_a.tau);
            assert_memory_equal(out_a.nu_cmd, out_b.nu_cmd, sizeof out_a.nu_cmd);
            assert_int_equal(out_a.outer.iterations, out_b.outer.iterations);
            assert_int_equal(out_a.inner.iterations, out_b.inner.iterations);
            assert_int_equal(out_a.inner.status, out_b.inner.status);
            assert_true(out_a.inner.cost == out_b.inner.cost);
            assert_memory_equal(ctl_a.tau_prev, ctl_b.tau_prev, sizeof ctl_a.tau_prev);
            assert_memory_equal(ctl_a.nu_prev, ctl_b.nu_prev, sizeof ctl_a.nu_prev);
            for (d = 0; d < N; ++d) {
                nu[d] = out_a.nu_cmd[d];
            }
            eta[1] += AUVMPC_R(0.01);
        }
    }
    /* A non-finite velocity command is refused and leaves tau(k-1) alone. */
    memcpy(out_a.tau, ctl_b.tau_prev, sizeof out_a.tau);
    out_b.nu_cmd[2] = (auvmpc_real_t)NAN;
    assert_int_equal(auvmpc_controller_step_inner(&ctl_b, &in, &out_b), AUVMPC_ERR_NONFINITE);
    assert_memory_equal(out_a.tau, ctl_b.tau_prev, sizeof out_a.tau);
    assert_int_equal(auvmpc_controller_step_inner(&ctl_b, &in, NULL), AUVMPC_ERR_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_settings),
        cmocka_unit_test(test_settings_errors),
        cmocka_unit_test(test_init_and_set_settings_errors),
        cmocka_unit_test(test_bad_input_leaves_state),
        cmocka_unit_test(test_held_output_when_qp_fails),
        cmocka_unit_test(test_failed_qp_holds_then_ramps_to_zero),
        cmocka_unit_test(test_bounds_over_closed_loop),
        cmocka_unit_test(test_soft_bounds_keep_qp_feasible),
        cmocka_unit_test(test_step_outer_and_build),
        cmocka_unit_test(test_outer_feedforward),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_split_step_equals_step),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
