/*
 * The spiral's horizon sampler (trajectory.h) against sampling each row:
 * the same poses to rounding, for the paper's spiral and the edge cases.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>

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

static void compare(const auvmpc_traj_spiral_t *s, double t, double dt)
{
    auvmpc_real_t fast[ROWS * AUVMPC_NDOF];
    auvmpc_real_t one[AUVMPC_NDOF];
    const double scale = fabs((double)s->radius) > 1.0 ? fabs((double)s->radius) : 1.0;
    int k;
    int d;
    auvmpc_traj_spiral_horizon(s, (auvmpc_real_t)t, (auvmpc_real_t)dt, ROWS, fast);
    for (k = 0; k < ROWS; ++k) {
        const auvmpc_real_t tk = (auvmpc_real_t)t + (auvmpc_real_t)dt * (auvmpc_real_t)(k + 1);
        auvmpc_traj_spiral_sample(s, tk, one);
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
    const auvmpc_traj_spiral_t s = {AUVMPC_R(10.0), AUVMPC_R(0.03), AUVMPC_R(-0.05), 0, 0, 0};
    (void)state;
    compare(&s, 0.0, 0.5);
    compare(&s, 37.5, 0.5);
    compare(&s, 190.0, 0.5); /* psi_d crosses -pi: the horizon does not jump */
}

static void test_other_spirals(void **state)
{
    const auvmpc_traj_spiral_t fast_ccw = {AUVMPC_R(4.0), AUVMPC_R(-0.2), AUVMPC_R(0.1), AUVMPC_R(3.0),
                                           AUVMPC_R(-2.0), AUVMPC_R(1.0)};
    const auvmpc_traj_spiral_t neg_radius = {AUVMPC_R(-6.0), AUVMPC_R(0.05), 0, 0, 0, AUVMPC_R(2.0)};
    const auvmpc_traj_spiral_t dive = {0, AUVMPC_R(0.03), AUVMPC_R(0.2), AUVMPC_R(1.0), AUVMPC_R(1.0), 0};
    (void)state;
    compare(&fast_ccw, 12.0, 0.5);
    compare(&neg_radius, 5.0, 0.25);
    compare(&dive, 3.0, 0.5); /* no horizontal motion: psi_d 0 on every row */
}

static void test_paused_rows_are_one_pose(void **state)
{
    const auvmpc_traj_spiral_t s = {AUVMPC_R(10.0), AUVMPC_R(0.03), AUVMPC_R(-0.05), 0, 0, 0};
    auvmpc_real_t rows[ROWS * AUVMPC_NDOF];
    int k;
    int d;
    (void)state;
    auvmpc_traj_spiral_horizon(&s, AUVMPC_R(42.0), 0, ROWS, rows);
    for (k = 1; k < ROWS; ++k) {
        for (d = 0; d < AUVMPC_NDOF; ++d) {
            assert_true(rows[k * AUVMPC_NDOF + d] == rows[d]);
        }
    }
    auvmpc_traj_spiral_horizon(&s, AUVMPC_R(42.0), AUVMPC_R(0.5), 0, rows); /* n = 0 writes nothing */
    assert_true(rows[0] == rows[AUVMPC_NDOF]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_paper_spiral),
        cmocka_unit_test(test_other_spirals),
        cmocka_unit_test(test_paused_rows_are_one_pose),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
