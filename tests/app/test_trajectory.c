/*
 * The references the firmware flies (auvmpc/reference.h through trajectory.h):
 * the spiral's horizon sampler against sampling each row (the same poses to
 * rounding, for the paper's spiral and the edge cases); mission paths over
 * seeded random waypoint sets within their speed, acceleration, jerk, yaw-
 * and pitch-rate limits, continuous; the leash holding the reference; the
 * horizon's rows against evaluating the path at each row's time.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

#include "auvmpc/model.h"
#include "trajectory.h"

#ifdef AUVMPC_SINGLE_PRECISION
#define POS_TOL 5e-6 /* relative to max(R, 1): accumulated rotations, float phase */
#define ANG_TOL 2e-5
#else
#define POS_TOL 1e-12
#define ANG_TOL 1e-12
#endif

#define ROWS 40

static void compare(const auvmpc_ref_spiral_t *s, double t, double dt)
{
    auvmpc_real_t fast[ROWS * AUVMPC_NDOF];
    auvmpc_real_t one[AUVMPC_NDOF];
    const double scale = fabs((double)s->radius) > 1.0 ? fabs((double)s->radius) : 1.0;
    int k;
    int d;
    auvmpc_ref_spiral_horizon(s, (auvmpc_real_t)t, (auvmpc_real_t)dt, ROWS, 0, NULL, fast);
    for (k = 0; k < ROWS; ++k) {
        const auvmpc_real_t tk = (auvmpc_real_t)t + (auvmpc_real_t)dt * (auvmpc_real_t)(k + 1);
        auvmpc_ref_spiral_sample(s, tk, one);
        for (d = 0; d < 3; ++d) {
            if (fabs((double)(fast[k * AUVMPC_NDOF + d] - one[d])) > POS_TOL * scale * (k + 2)) {
                fail_msg("row %d axis %d: horizon %.9g, sample %.9g", k, d, (double)fast[k * AUVMPC_NDOF + d],
                         (double)one[d]);
            }
        }
        assert_true(fabs((double)(fast[k * AUVMPC_NDOF + 3] - one[3])) <= ANG_TOL);
        /* psi_d: the same heading up to whole turns (the horizon is continuous). */
        if (fabs((double)auvmpc_wrap_pi(fast[k * AUVMPC_NDOF + 4] - one[4])) > ANG_TOL * (k + 2)) {
            fail_msg("row %d psi: horizon %.9g, sample %.9g", k, (double)fast[k * AUVMPC_NDOF + 4], (double)one[4]);
        }
        if (k > 0) {
            const double jump = (double)(fast[k * AUVMPC_NDOF + 4] - fast[(k - 1) * AUVMPC_NDOF + 4]);
            assert_true(fabs(jump) <= fabs((double)s->omega * dt) + 1e-6);
        }
    }
}

static void test_paper_spiral(void **state)
{
    const auvmpc_ref_spiral_t s = {AUVMPC_R(10.0), AUVMPC_R(0.03), AUVMPC_R(-0.05), 0, 0, 0};
    (void)state;
    compare(&s, 0.0, 0.5);
    compare(&s, 37.5, 0.5);
    compare(&s, 190.0, 0.5); /* psi_d crosses -pi: the horizon does not jump */
}

static void test_other_spirals(void **state)
{
    const auvmpc_ref_spiral_t fast_ccw = {AUVMPC_R(4.0), AUVMPC_R(-0.2), AUVMPC_R(0.1), AUVMPC_R(3.0),
                                           AUVMPC_R(-2.0), AUVMPC_R(1.0)};
    const auvmpc_ref_spiral_t neg_radius = {AUVMPC_R(-6.0), AUVMPC_R(0.05), 0, 0, 0, AUVMPC_R(2.0)};
    const auvmpc_ref_spiral_t dive = {0, AUVMPC_R(0.03), AUVMPC_R(0.2), AUVMPC_R(1.0), AUVMPC_R(1.0), 0};
    (void)state;
    compare(&fast_ccw, 12.0, 0.5);
    compare(&neg_radius, 5.0, 0.25);
    compare(&dive, 3.0, 0.5); /* no horizontal motion: psi_d 0 on every row */
}

static void test_paused_rows_are_one_pose(void **state)
{
    const auvmpc_ref_spiral_t s = {AUVMPC_R(10.0), AUVMPC_R(0.03), AUVMPC_R(-0.05), 0, 0, 0};
    auvmpc_real_t rows[ROWS * AUVMPC_NDOF];
    int k;
    int d;
    (void)state;
    auvmpc_ref_spiral_horizon(&s, AUVMPC_R(42.0), 0, ROWS, 0, NULL, rows);
    for (k = 1; k < ROWS; ++k) {
        for (d = 0; d < AUVMPC_NDOF; ++d) {
            assert_true(rows[k * AUVMPC_NDOF + d] == rows[d]);
        }
    }
    auvmpc_ref_spiral_horizon(&s, AUVMPC_R(42.0), AUVMPC_R(0.5), 0, 0, NULL, rows); /* n = 0 writes nothing */
    assert_true(rows[0] == rows[AUVMPC_NDOF]);
}

/* ---------------------------------------------------------------- paths */

static unsigned long rng_state;

static double rnd(void) /* uniform [0, 1), a fixed LCG: the same sets on every host */
{
    rng_state = rng_state * 6364136223846793005UL + 1442695040888963407UL;
    return (double)((rng_state >> 11) & 0xFFFFFFFFFUL) / 68719476736.0;
}

static const auvmpc_ref_limits_t LIM = {AUVMPC_R(0.5), AUVMPC_R(0.1), AUVMPC_R(0.1), AUVMPC_R(0.04),
                                        AUVMPC_R(0.04), AUVMPC_R(5.0), AUVMPC_R(5.0)};

#ifdef AUVMPC_SINGLE_PRECISION
#define LIM_TOL 2e-3 /* relative, float rounding of the finite differences */
#else
#define LIM_TOL 1e-6
#endif

static auvmpc_ref_path_t path; /* static: about 11 KiB in double */

/* Sample the path every h s; check the limits (finite differences and the analytic rates). */
static void check_limits(auvmpc_ref_path_t *p, const auvmpc_ref_limits_t *l)
{
    const double h = 0.05;
    const int steps = (int)((double)p->t_end / h) + 40;
    double prev[AUVMPC_NDOF] = {0};
    double v_prev = 0.0;
    int k, d;
    for (k = 0; k <= steps; ++k) {
        auvmpc_real_t eta[AUVMPC_NDOF], dot[AUVMPC_NDOF], acc[3];
        double v, a2 = 0.0, vd2 = 0.0;
        (void)auvmpc_ref_path_eval(p, (auvmpc_real_t)(h * k), eta, dot, acc);
        for (d = 0; d < 3; ++d) {
            a2 += (double)acc[d] * (double)acc[d];
            vd2 += (double)dot[d] * (double)dot[d];
        }
        if (sqrt(vd2) > (double)l->speed * (1.0 + LIM_TOL)) {
            fail_msg("t %.2f: speed %.6f above %.3f", h * k, sqrt(vd2), (double)l->speed);
        }
        if (sqrt(a2) > (double)l->accel * (1.0 + LIM_TOL) + 1e-6) {
            fail_msg("t %.2f: acceleration %.6f above %.3f", h * k, sqrt(a2), (double)l->accel);
        }
        if (fabs((double)dot[4]) > (double)l->yaw_rate * (1.0 + LIM_TOL)) {
            fail_msg("t %.2f: yaw rate %.6f above %.3f", h * k, (double)dot[4], (double)l->yaw_rate);
        }
        if (fabs((double)dot[3]) > (double)l->pitch_rate * (1.0 + LIM_TOL)) {
            fail_msg("t %.2f: pitch rate %.6f above %.3f", h * k, (double)dot[3], (double)l->pitch_rate);
        }
        if (fabs((double)eta[3]) > (double)AUVMPC_REF_PITCH_MAX * (1.0 + LIM_TOL)) {
            fail_msg("t %.2f: pitch %.6f", h * k, (double)eta[3]);
        }
        if (k > 0) {
            double dist = 0.0;
            for (d = 0; d < 3; ++d) {
                dist += ((double)eta[d] - prev[d]) * ((double)eta[d] - prev[d]);
            }
            v = sqrt(dist) / h;
            /* continuity: no step beyond the speed limit (a jump would show here) */
            if (v > (double)l->speed * (1.0 + LIM_TOL) + 1e-4) {
                fail_msg("t %.2f: moved %.6f m in %.2f s", h * k, sqrt(dist), h);
            }
            if (fabs((double)eta[4] - prev[4]) > (double)l->yaw_rate * h * (1.0 + LIM_TOL) + 1e-5 ||
                fabs((double)eta[3] - prev[3]) > (double)l->pitch_rate * h * (1.0 + LIM_TOL) + 1e-5) {
                fail_msg("t %.2f: attitude step %.6f / %.6f", h * k, (double)eta[3] - prev[3],
                         (double)eta[4] - prev[4]);
            }
            /* along-path acceleration from the speeds (finite differences) */
            if (k > 1 && fabs(sqrt(vd2) - v_prev) / h > (double)l->accel * (1.0 + LIM_TOL) + 1e-4) {
                fail_msg("t %.2f: speed changed by %.6f in %.2f s", h * k, sqrt(vd2) - v_prev, h);
            }
        }
        v_prev = sqrt(vd2);
        for (d = 0; d < AUVMPC_NDOF; ++d) {
            prev[d] = (double)eta[d];
        }
    }
}

static void test_random_missions_within_limits(void **state)
{
    static auvmpc_traj_waypoint_t wp[AUVMPC_TRAJ_WAYPOINTS_MAX];
    int set;
    (void)state;
    rng_state = 12345u;
    for (set = 0; set < 40; ++set) {
        auvmpc_real_t start[AUVMPC_NDOF];
        auvmpc_ref_limits_t l = LIM;
        const int n = 1 + (int)(rnd() * 8.0);
        int i;
        l.speed = (auvmpc_real_t)(0.2 + 1.0 * rnd());
        l.accel = (auvmpc_real_t)(0.05 + 0.2 * rnd());
        l.jerk = (auvmpc_real_t)(0.05 + 0.2 * rnd());
        l.blend = (auvmpc_real_t)(8.0 * rnd());
        start[0] = (auvmpc_real_t)(40.0 * rnd() - 20.0);
        start[1] = (auvmpc_real_t)(40.0 * rnd() - 20.0);
        start[2] = (auvmpc_real_t)(10.0 * rnd());
        start[3] = (auvmpc_real_t)(0.4 * rnd() - 0.2);
        start[4] = (auvmpc_real_t)(6.2 * rnd() - 3.1);
        for (i = 0; i < n; ++i) {
            wp[i].x = (auvmpc_real_t)(60.0 * rnd() - 30.0);
            wp[i].y = (auvmpc_real_t)(60.0 * rnd() - 30.0);
            wp[i].z = (auvmpc_real_t)(20.0 * rnd());    /* steep legs too: pitch is clamped */
            wp[i].yaw = i == n - 1 && rnd() < 0.5 ? (auvmpc_real_t)(6.0 * rnd() - 3.0) : (auvmpc_real_t)NAN;
            wp[i].accept_radius = 0;
        }
        assert_int_equal(auvmpc_traj_mission_start(&path, &l, start, wp, n), AUVMPC_OK);
        check_limits(&path, &l);
        {
            /* it ends at the last point, level, at rest */
            auvmpc_real_t eta[AUVMPC_NDOF], dot[AUVMPC_NDOF];
            (void)auvmpc_ref_path_eval(&path, path.t_end + AUVMPC_R(1.0), eta, dot, NULL);
            assert_true(fabs((double)(eta[0] - wp[n - 1].x)) < 1e-3 && fabs((double)(eta[2] - wp[n - 1].z)) < 1e-3);
            assert_true(fabs((double)eta[3]) < 1e-6 && fabs((double)dot[0]) < 1e-9);
        }
    }
}

static void test_leash_holds_the_reference(void **state)
{
    const auvmpc_real_t start[AUVMPC_NDOF] = {0, 0, 0, 0, 0};
    const auvmpc_real_t target[3] = {AUVMPC_R(100.0), 0, 0};
    auvmpc_real_t rows[ROWS * AUVMPC_NDOF], now[AUVMPC_NDOF], eta[AUVMPC_NDOF] = {0, 0, 0, 0, 0};
    auvmpc_real_t tau_held;
    int k;
    (void)state;
    assert_int_equal(auvmpc_traj_goto(&path, &LIM, start, target, (auvmpc_real_t)NAN), AUVMPC_OK);
    /* The vehicle follows for 60 s, then stays where it is: the reference goes on until it is 5 m ahead,
     * then its clock ramps down and stops. */
    for (k = 0; k < 120; ++k) {
        auvmpc_ref_path_update(&path, AUVMPC_R(0.5), eta, ROWS, now, rows);
        memcpy(eta, now, sizeof eta);
    }
    assert_true(path.held == 0 && path.rate == AUVMPC_R(1.0));
    for (k = 0; k < 200; ++k) {
        auvmpc_ref_path_update(&path, AUVMPC_R(0.5), eta, ROWS, now, rows);
    }
    assert_true(path.held == 1 && path.rate == AUVMPC_R(0.0));
    tau_held = path.tau;
    assert_true(path.lag > LIM.leash && path.lag < LIM.leash + AUVMPC_R(2.0));
    auvmpc_ref_path_update(&path, AUVMPC_R(0.5), eta, ROWS, now, rows);
    assert_true(path.tau == tau_held);
    for (k = 0; k < ROWS; ++k) { /* the horizon waits too */
        assert_true(rows[k * AUVMPC_NDOF] == now[0]);
    }
    /* the vehicle catches up: the clock runs again */
    memcpy(eta, now, sizeof eta);
    for (k = 0; k < 20; ++k) {
        auvmpc_ref_path_update(&path, AUVMPC_R(0.5), eta, ROWS, now, rows);
    }
    assert_true(path.held == 0 && path.rate == AUVMPC_R(1.0) && path.tau > tau_held);
}

/* The rows of auvmpc_ref_path_update are the path evaluated at each row's
 * time and unwrapped row by row, bit for bit, also where it copies the rows
 * of a settled end instead (station keeping, the end of a mission, a
 * final yaw): checked over whole missions and past their end, with the
 * clock at full rate (each row dt on). */
static auvmpc_ref_path_t twin; /* static: as path */

static void check_rows_are_evaluations(auvmpc_real_t dt, int calls)
{
    auvmpc_real_t rows[ROWS * AUVMPC_NDOF], now[AUVMPC_NDOF], want[AUVMPC_NDOF], here[AUVMPC_NDOF];
    int c;
    for (c = 0; c < calls; ++c) {
        auvmpc_real_t t = path.tau;
        auvmpc_real_t prev;
        int k;
        int d;
        assert_true(path.rate == AUVMPC_R(1.0) && path.held == 0);
        memcpy(&twin, &path, sizeof twin);
        (void)auvmpc_ref_path_eval(&twin, t, here, NULL, NULL);
        prev = here[4];
        auvmpc_ref_path_update(&path, dt, NULL, ROWS, now, rows);
        for (k = 0; k < ROWS; ++k) {
            t += dt;
            (void)auvmpc_ref_path_eval(&twin, t, want, NULL, NULL);
            want[4] = prev + auvmpc_wrap_pi(want[4] - prev);
            prev = want[4];
            for (d = 0; d < AUVMPC_NDOF; ++d) {
                if (!(rows[k * AUVMPC_NDOF + d] == want[d])) {
                    fail_msg("call %d row %d axis %d: %.9g, evaluated %.9g", c, k, d,
                             (double)rows[k * AUVMPC_NDOF + d], (double)want[d]);
                }
            }
        }
    }
}

static void test_update_rows_are_evaluations(void **state)
{
    static auvmpc_traj_waypoint_t wp[AUVMPC_TRAJ_WAYPOINTS_MAX];
    const auvmpc_real_t start[AUVMPC_NDOF] = {0, 0, AUVMPC_R(2.0), 0, AUVMPC_R(3.0)};
    const auvmpc_real_t dt = AUVMPC_R(0.5);
    auvmpc_real_t rows[ROWS * AUVMPC_NDOF], now[AUVMPC_NDOF];
    int set;
    (void)state;
    rng_state = 777u;
    for (set = 0; set < 12; ++set) {
        const int n = 1 + (int)(rnd() * 4.0);
        int i;
        for (i = 0; i < n; ++i) {
            wp[i].x = (auvmpc_real_t)(20.0 * rnd() - 10.0);
            wp[i].y = (auvmpc_real_t)(20.0 * rnd() - 10.0);
            wp[i].z = (auvmpc_real_t)(5.0 * rnd());
            /* a final yaw across +-pi half of the time: the end's stop-and-turn and the unwrap */
            wp[i].yaw = i == n - 1 && (set & 1) ? (auvmpc_real_t)(6.0 * rnd() - 3.0) : (auvmpc_real_t)NAN;
            wp[i].accept_radius = 0;
        }
        assert_int_equal(auvmpc_traj_mission_start(&path, &LIM, start, wp, n), AUVMPC_OK);
        for (i = 0; i < 40 && path.rate < AUVMPC_R(1.0); ++i) { /* the clock's ramp up */
            auvmpc_ref_path_update(&path, dt, NULL, ROWS, now, rows);
        }
        check_rows_are_evaluations(dt, (int)((double)path.t_end / (double)dt) + 2 * ROWS);
        assert_true(path.tau == path.t_end); /* it ran past the end */
    }
}

static void test_bad_paths_are_refused(void **state)
{
    const auvmpc_real_t start[AUVMPC_NDOF] = {0, 0, 0, 0, 0};
    const auvmpc_real_t target[3] = {AUVMPC_R(10.0), 0, 0};
    const auvmpc_real_t bad[3] = {(auvmpc_real_t)NAN, 0, 0};
    auvmpc_ref_limits_t l = LIM;
    (void)state;
    assert_int_equal(auvmpc_ref_path_to_point(&path, &l, start, bad, 0), AUVMPC_ERR_NONFINITE);
    l.jerk = 0;
    assert_int_equal(auvmpc_ref_path_to_point(&path, &l, start, target, 0), AUVMPC_ERR_SETTING);
    assert_int_equal(auvmpc_ref_path_init(&path, &LIM, start, target, AUVMPC_REF_POINTS_MAX, 0, 0),
                     AUVMPC_ERR_DIMENSION);
    assert_int_equal(auvmpc_ref_path_init(NULL, &LIM, start, target, 1, 0, 0), AUVMPC_ERR_NULL);
}

/* Two direct lines joined at a 90-degree corner (trajectory.h): the first ends at the corner
 * speed, the second starts at it; position continuous and speed within the accel limit
 * everywhere, the corner speed the one whose step MIS_ACCEL takes up within the radius. */
static void test_joined_lines(void **state)
{
    const auvmpc_ref_limits_t lim = {AUVMPC_R(0.5), AUVMPC_R(0.1), AUVMPC_R(0.1), AUVMPC_R(0.04),
                                     AUVMPC_R(0.04), AUVMPC_R(5.0), AUVMPC_R(0.0)};
    const auvmpc_real_t a[3] = {0, 0, 1}, c[3] = {6, 0, 1}, b[3] = {6, 6, 1};
    const auvmpc_real_t nan_yaw = (auvmpc_real_t)NAN;
    auvmpc_traj_direct_t l1, l2;
    auvmpc_real_t prev[AUVMPC_NDOF], eta[AUVMPC_NDOF], end[AUVMPC_NDOF];
    double t, v, vprev = 0.0;
    (void)state;
    v = (double)auvmpc_traj_corner_speed(&lim, a, c, b, AUVMPC_R(1.0));
    assert_true(fabs(v - sqrt(0.2) / (2.0 * sin(0.7853981633974483))) < 1e-5); /* 0.316 m/s */
    assert_true((double)auvmpc_traj_corner_speed(&lim, a, c, c, AUVMPC_R(1.0)) == 0.0); /* no next line */
    assert_int_equal(auvmpc_traj_line_plan(&l1, &lim, a, AUVMPC_R(0.0), c, nan_yaw, AUVMPC_R(0.0), (auvmpc_real_t)v),
                     AUVMPC_OK);
    assert_true(fabs((double)l1.v1 - v) < 1e-6);
    auvmpc_traj_direct_sample(&l1, l1.t_end, end);
    assert_int_equal(auvmpc_traj_line_plan(&l2, &lim, c, end[4], b, nan_yaw, l1.v1, AUVMPC_R(0.0)), AUVMPC_OK);
    auvmpc_traj_chain_sample(&l1, &l2, AUVMPC_R(0.0), prev);
    for (t = 0.05; t < (double)l1.t_end + (double)l2.t_end + 2.0; t += 0.05) {
        double dx, dy;
        auvmpc_traj_chain_sample(&l1, &l2, (auvmpc_real_t)t, eta);
        dx = (double)eta[0] - (double)prev[0];
        dy = (double)eta[1] - (double)prev[1];
        v = sqrt(dx * dx + dy * dy) / 0.05;
        assert_true(v <= 0.5 + 1e-3); /* the speed limit */
        if (fabs(t - (double)l1.t_end) < 0.1) {
            assert_true(v > 0.2); /* not at rest at the corner (a step across it: the chord) */
            assert_true(fabs(v - vprev) < 0.12);
        } else if (t > 0.1) {
            assert_true(fabs(v - vprev) < 0.1 * 0.05 * 1.5 + 1e-3); /* accel-limited */
        }
        memcpy(prev, eta, sizeof prev);
        vprev = v;
    }
    assert_true(fabs((double)eta[0] - 6.0) < 1e-4 && fabs((double)eta[1] - 6.0) < 1e-4);
    /* an end speed the line cannot reach is lowered to what accel gives over it */
    assert_int_equal(auvmpc_traj_line_plan(&l1, &lim, a, AUVMPC_R(0.0), c, nan_yaw, AUVMPC_R(0.0), AUVMPC_R(5.0)),
                     AUVMPC_OK);
    assert_true(fabs((double)l1.v1 - sqrt(2.0 * 0.1 * 6.0)) < 1e-4);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_paper_spiral),
        cmocka_unit_test(test_other_spirals),
        cmocka_unit_test(test_paused_rows_are_one_pose),
        cmocka_unit_test(test_random_missions_within_limits),
        cmocka_unit_test(test_leash_holds_the_reference),
        cmocka_unit_test(test_update_rows_are_evaluations),
        cmocka_unit_test(test_bad_paths_are_refused),
        cmocka_unit_test(test_joined_lines),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
