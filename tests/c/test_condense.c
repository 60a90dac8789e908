/* cmocka tests of the condensing as outer.c and inner.c drive it, against an independent
 * twin: the QP built by auvmpc_outer_build_qp / auvmpc_inner_build_qp (the
 * library's recursion, its fused and sparse kernels, the tail through one
 * fixed basis) equals, to a stated tolerance, the QP that the plain
 * reference of tests/c/ref_kernels.h forms in double from the math of
 * docs/mpc.md and docs/model.md: every row block Gamma_i of Su formed by the
 * straightforward recursion and H = 2 sum Gamma_i' Q Gamma_i + 2 R summed
 * whole, with its own J, C, D, g, M^-1 and current transform (the reference
 * calls nothing of firmware/src; only which prediction steps carry soft rows
 * is read from the controller's cache, a placement rule test_mpc.c covers).
 * Over random states, references, commands and plans, both prediction
 * modes, both discretisations, with and without the current and restoring
 * term, soft rows on both loops, several horizons (nc = np: no tail;
 * nc = 1).
 *
 * Also: the QP the real step builds (auvmpc_controller_step_outer /
 * _step_inner, with the cached sines of the reference, ref_trig) is bit for
 * bit the QP of the test hooks (which pass ref_trig = NULL), as outer.c / inner.c
 * claims; and the sparse and J-block kernels of condense.c / condense_tail.c give bit for bit
 * the sums of a sequential twin (ref_seq_add_output) in their claimed order,
 * the tail's unit kernels those of the general ones (docs/kernels.md). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "auvmpc/mpc.h"

#include "../../firmware/src/condense.h"
#include "../../firmware/src/constraints.h"
#include "ref_kernels.h"

#define N AUVMPC_NDOF

/* ------------------------------------------------------------------------
 * The twin of the two builders, in double (ref_kernels.h).
 */

static bool ref_has_slack(const auvmpc_loop_settings_t *ls)
{
    int d;
    if (ls->n_soft_steps <= 0) {
        return false;
    }
    for (d = 0; d < N; ++d) {
        if (!ref_absent((double)ls->y_min[d]) || !ref_absent((double)ls->y_max[d])) {
            return true;
        }
    }
    return false;
}

/* Reference row of prediction step i (1-based), clamped to the rows given. */
static const auvmpc_real_t *ref_ref_row(const auvmpc_input_t *in, int np_outer, int i)
{
    int row = i - 1;
    if (row > np_outer - 1) {
        row = np_outer - 1;
    }
    if (row < 0) {
        row = 0;
    }
    return in->eta_ref + row * N;
}

static void ref_solve5(double p[N * N], double *rhs, int ncol);

/* The reference's body velocity over prediction step i >= 1:
 * J_i^-1 (eta_d(k+i+1) - eta_d(k+i)) / Ts (yaw difference wrapped), J_i
 * inverted by elimination. */
static void ref_ref_velocity(const auvmpc_input_t *in, const double j[N * N], int i, double ts, double v[N])
{
    double p[N * N];
    int d;
    memcpy(p, j, sizeof p);
    for (d = 0; d < N; ++d) {
        v[d] = ((double)in->eta_ref[i * N + d] - (double)in->eta_ref[(i - 1) * N + d]) / ts;
    }
    v[4] = ref_wrap_pi((double)in->eta_ref[i * N + 4] - (double)in->eta_ref[(i - 1) * N + 4]) / ts;
    ref_solve5(p, v, 1);
}

/*
 * Outer prediction, step i = 0..np-1 (docs/mpc.md):
 *   eta(k+i+1) = eta(k+i) + Ts J_i (nu(k-1) + w_i + sum_{j <= min(i, nc-1)} dnu_j)
 * J_i = J(eta(k)) (paper) or J(eta_d(k+i)) (ltv, eta_d(k) := eta(k)), with
 * dnu_j = s .* z_j. Row block of Su: Gamma_{i+1} = Gamma_i + Ts J_i [diag(s) ... diag(s) 0 ...].
 * w_i = 0 without the feedforward (and in paper mode); with it, the
 * reference's body velocity over step i less that over step 1 (w_0 = 0).
 */
static void ref_build_outer(const auvmpc_controller_t *ctl, const auvmpc_input_t *in, ref_qp_t *q)
{
    static double gamma[N * N * AUVMPC_NC_MAX];
    const auvmpc_loop_settings_t *ls = &ctl->settings.outer;
    const bool ff = ctl->settings.outer_feedforward && ls->mode != AUVMPC_PRED_PAPER && ls->np > 1;
    double v1[N];
    double w[N];
    const double ts = (double)ctl->settings.ts;
    const int nz = N * ls->nc;
    double phi[N];
    double yref[N];
    auvmpc_real_t q_last[N];
    double j[N * N];
    double psi_prev = (double)in->eta[4];
    int soft_k = 0;
    int i;
    int d;

    ref_qp_begin(q, ls->nc, ref_has_slack(ls), ls->r, ls->du_max);
    memset(gamma, 0, sizeof gamma);
    for (d = 0; d < N; ++d) {
        phi[d] = (double)in->eta[d];
        q_last[d] = ls->q[d] + ls->q_terminal[d];
    }
    for (i = 0; i < ls->np; ++i) {
        const int blocks = i < ls->nc ? i + 1 : ls->nc;
        const auvmpc_real_t *at = (ls->mode == AUVMPC_PRED_LTV && i > 0) ? ref_ref_row(in, ls->np, i) : in->eta;
        int r;
        int c;
        int b;
        ref_j((double)at[3], (double)at[4], j);
        memset(w, 0, sizeof w);
        if (ff && i >= 1) {
            ref_ref_velocity(in, j, i, ts, w);
            if (i == 1) {
                memcpy(v1, w, sizeof v1);
            }
            for (d = 0; d < N; ++d) {
                w[d] -= v1[d];
            }
        }
        for (r = 0; r < N; ++r) {
            for (c = 0; c < N; ++c) {
                const double tj = ts * j[r * N + c];
                phi[r] += tj * ((double)ctl->nu_prev[c] + w[c]);
                for (b = 0; b < blocks; ++b) {
                    gamma[r * nz + b * N + c] += tj * (double)ls->du_max[c];
                }
            }
        }
        /* The reference with its yaw unwrapped against the previous one,
         * from the measured yaw, so that yaw errors are wrapped. */
        for (d = 0; d < N; ++d) {
            yref[d] = (double)in->eta_ref[i * N + d];
        }
        yref[4] = psi_prev + ref_wrap_pi(yref[4] - psi_prev);
        psi_prev = yref[4];
        ref_qp_add_output(q, gamma, phi, yref, i == ls->np - 1 ? q_last : ls->q);
        if (soft_k < ls->n_soft_steps && ctl->cache.soft_steps_outer[soft_k] == i + 1) {
            ref_qp_soft_rows(q, gamma, phi, ls->y_min, ls->y_max);
            soft_k += 1;
        }
    }
    ref_qp_amplitude_rows(q, ls->nc, ctl->nu_prev, ls->u_min, ls->u_max, ls->du_max);
    ref_qp_finish(q, ls->soft_l1, ls->soft_l2);
}

/* Solve P X = R in place (P 5 x 5, destroyed; R 5 x ncol, row-major),
 * Gaussian elimination with partial pivoting. P = I + Ts/2 M^-1 (C + D) is
 * nonsingular: M^-1/2 P M^1/2 has the positive definite symmetric part
 * I + Ts/2 M^-1/2 D M^-1/2. */
static void ref_solve5(double p[N * N], double *rhs, int ncol)
{
    int col;
    int r;
    int k;
    for (col = 0; col < N; ++col) {
        int piv = col;
        for (r = col + 1; r < N; ++r) {
            if (fabs(p[r * N + col]) > fabs(p[piv * N + col])) {
                piv = r;
            }
        }
        for (k = 0; k < N && piv != col; ++k) {
            const double t = p[col * N + k];
            p[col * N + k] = p[piv * N + k];
            p[piv * N + k] = t;
        }
        for (k = 0; k < ncol && piv != col; ++k) {
            const double t = rhs[col * ncol + k];
            rhs[col * ncol + k] = rhs[piv * ncol + k];
            rhs[piv * ncol + k] = t;
        }
        for (r = 0; r < N; ++r) {
            double factor;
            if (r == col) {
                continue;
            }
            factor = p[r * N + col] / p[col * N + col];
            for (k = 0; k < N; ++k) {
                p[r * N + k] -= factor * p[col * N + k];
            }
            for (k = 0; k < ncol; ++k) {
                rhs[r * ncol + k] -= factor * rhs[col * ncol + k];
            }
        }
    }
    for (r = 0; r < N; ++r) {
        for (k = 0; k < ncol; ++k) {
            rhs[r * ncol + k] /= p[r * N + r];
        }
    }
}

/* The inner model over one sample, linearised at the velocity v:
 * nu_r(k+1) = A nu_r(k) + B (tau(k) - g), K = M^-1 (C(v) + D(v)).
 * Euler: A = I - Ts K, B = Ts M^-1; Tustin: A = (I + Ts/2 K)^-1 (I - Ts/2 K),
 * B = (I + Ts/2 K)^-1 Ts M^-1. */
static void ref_inner_model(const auvmpc_controller_t *ctl, const double v[N], double a[N * N], double bm[N * N])
{
    double c[N * N];
    double dmp[N * N];
    double minv[N];
    double p[N * N];
    const double ts = (double)ctl->settings.ts;
    const bool tustin = ctl->settings.inner_disc == AUVMPC_DISC_TUSTIN;
    const double h = tustin ? ts / 2 : ts;
    int r;
    int k;
    ref_c(&ctl->vehicle, v, c);
    ref_d(&ctl->vehicle, v, dmp);
    ref_minv(&ctl->vehicle, minv);
    for (r = 0; r < N; ++r) {
        for (k = 0; k < N; ++k) {
            const double eye = r == k ? 1 : 0;
            const double hk = h * minv[r] * (c[r * N + k] + dmp[r * N + k]);
            a[r * N + k] = eye - hk;
            bm[r * N + k] = eye * ts * minv[r];
            p[r * N + k] = eye + hk;
        }
    }
    if (tustin) {
        double rhs[N * 2 * N];
        for (r = 0; r < N; ++r) {
            for (k = 0; k < N; ++k) {
                rhs[r * 2 * N + k] = a[r * N + k];
                rhs[r * 2 * N + N + k] = bm[r * N + k];
            }
        }
        ref_solve5(p, rhs, 2 * N);
        for (r = 0; r < N; ++r) {
            for (k = 0; k < N; ++k) {
                a[r * N + k] = rhs[r * 2 * N + k];
                bm[r * N + k] = rhs[r * 2 * N + N + k];
            }
        }
    }
}

/* The told current in the body frame at the attitude of eta, zero when not told. */
static void ref_current_at(const auvmpc_input_t *in, const auvmpc_real_t *eta, double nu_c[N])
{
    double v_c[3];
    int d;
    if (!in->current_known) {
        for (d = 0; d < N; ++d) {
            nu_c[d] = 0;
        }
        return;
    }
    for (d = 0; d < 3; ++d) {
        v_c[d] = (double)in->current_ned[d];
    }
    ref_current_body((double)eta[3], (double)eta[4], v_c, nu_c);
}

/*
 * Inner prediction, step i = 0..np-1 (docs/mpc.md):
 *   nu_r(k+i+1) = A_i nu_r(k+i) + B_i (tau(k-1) + sum_{j <= min(i,nc-1)} dtau_j - g_i)
 * A_i at the measured nu_r (paper, and ltv at i = 0) or at the planned
 * velocity nu_d(k+i) - nu_c (ltv). Gamma_{i+1} = A_i Gamma_i + B_i [diag(s) .. 0].
 */
static void ref_build_inner(const auvmpc_controller_t *ctl, const auvmpc_input_t *in, const auvmpc_real_t nu_cmd[N],
                            const auvmpc_real_t *nu_plan, ref_qp_t *q)
{
    static double gamma[N * N * AUVMPC_NC_MAX];
    static double next[N * N * AUVMPC_NC_MAX];
    const auvmpc_loop_settings_t *ls = &ctl->settings.inner;
    const int np_outer = ctl->settings.outer.np;
    const int nc_outer = ctl->settings.outer.nc;
    const bool ltv = ls->mode == AUVMPC_PRED_LTV;
    const int nz = N * ls->nc;
    double phi[N];
    double tmp[N];
    double nu_c[N];
    double target[N];
    auvmpc_real_t q_last[N];
    double a[N * N];
    double bm[N * N];
    double g[N];
    int soft_k = 0;
    int i;
    int d;

    ref_qp_begin(q, ls->nc, ref_has_slack(ls), ls->r, ls->du_max);
    memset(gamma, 0, sizeof gamma);
    ref_current_at(in, in->eta, nu_c);
    for (d = 0; d < N; ++d) {
        phi[d] = (double)in->nu[d] - nu_c[d];
        target[d] = (double)nu_cmd[d] - nu_c[d]; /* paper: nu_d - nu_c held over the horizon */
        q_last[d] = ls->q[d] + ls->q_terminal[d];
    }
    ref_inner_model(ctl, phi, a, bm); /* step 0, and every step in paper mode */
    if (ctl->settings.use_restoring) {
        ref_g(&ctl->vehicle, (double)in->eta[3], g);
    } else {
        memset(g, 0, sizeof g);
    }
    for (i = 0; i < ls->np; ++i) {
        const int blocks = i < ls->nc ? i + 1 : ls->nc;
        int k;
        int col;
        if (ltv && i > 0) {
            /* Linearised at the velocity planned for k+i, the target of output i. */
            ref_inner_model(ctl, target, a, bm);
            if (ctl->settings.use_restoring) {
                ref_g(&ctl->vehicle, (double)ref_ref_row(in, np_outer, i)[3], g);
            }
        }
        /* phi <- A phi + B (tau(k-1) - g) */
        for (d = 0; d < N; ++d) {
            double acc = 0;
            for (k = 0; k < N; ++k) {
                acc += a[d * N + k] * phi[k] + bm[d * N + k] * ((double)ctl->tau_prev[k] - g[k]);
            }
            tmp[d] = acc;
        }
        memcpy(phi, tmp, sizeof phi);
        /* Gamma <- A Gamma + B [diag(s) .. diag(s) 0 ..] */
        for (d = 0; d < N; ++d) {
            for (col = 0; col < nz; ++col) {
                double acc = 0;
                for (k = 0; k < N; ++k) {
                    acc += a[d * N + k] * gamma[k * nz + col];
                }
                if (col / N < blocks) {
                    acc += bm[d * N + col % N] * (double)ls->du_max[col % N];
                }
                next[d * nz + col] = acc;
            }
        }
        memcpy(gamma, next, sizeof(double) * (size_t)(N * nz));
        if (ltv) {
            /* Target of output i+1: the outer plan for k+i (held beyond the
             * outer control horizon), relative to the current seen at the
             * reference attitude of k+i+1. */
            const int row = i < nc_outer ? i : nc_outer - 1;
            const auvmpc_real_t *plan = nu_plan != NULL ? nu_plan + row * N : nu_cmd;
            ref_current_at(in, ref_ref_row(in, np_outer, i + 1), nu_c);
            for (d = 0; d < N; ++d) {
                target[d] = (double)plan[d] - nu_c[d];
            }
        }
        ref_qp_add_output(q, gamma, phi, target, i == ls->np - 1 ? q_last : ls->q);
        if (soft_k < ls->n_soft_steps && ctl->cache.soft_steps_inner[soft_k] == i + 1) {
            ref_qp_soft_rows(q, gamma, phi, ls->y_min, ls->y_max);
            soft_k += 1;
        }
    }
    ref_qp_amplitude_rows(q, ls->nc, ctl->tau_prev, ls->u_min, ls->u_max, ls->du_max);
    ref_qp_finish(q, ls->soft_l1, ls->soft_l2);
}


/* ------------------------------------------------------------------ tests */

/* Tolerance of the comparison with the twin, relative to the larger of the
 * two arrays' largest magnitudes (at least 1): the library computes in its
 * precision and in another order (triangle, recursion through the tail's
 * basis, fused passes), the twin in double. Measured worst (printed by the
 * tests): 8e-15 in double, 2.6e-6 in float; the tolerance is about a
 * hundred times that. */
#ifdef AUVMPC_SINGLE_PRECISION
#define REL_TOL 2e-4
#else
#define REL_TOL 1e-12
#endif

/* Controllers and problems are large on the host build: static. */
static auvmpc_controller_t ctl;
static auvmpc_controller_t ctl_copy;
static auvmpc_qp_problem_t prob_new;
static auvmpc_qp_problem_t prob_hook;
static ref_qp_t ref;
static auvmpc_real_t eta_ref[AUVMPC_NP_MAX * N];
static auvmpc_real_t nu_plan[AUVMPC_NC_MAX * N];
static double worst_seen;

static unsigned long rng_state = 12345u;

/* Uniform in [lo, hi): a small LCG, so that the test is the same everywhere. */
static double uniform(double lo, double hi)
{
    rng_state = (rng_state * 1103515245u + 12345u) & 0x7fffffffu;
    return lo + (hi - lo) * (double)rng_state / 2147483648.0;
}

/* |a - b| <= REL_TOL * scale entrywise (scale: the larger of the two arrays'
 * largest magnitudes, at least 1); prints the first offender. */
static void assert_close(const char *what, const auvmpc_real_t *a, const double *b, int count)
{
    double scale = 1;
    int i;
    for (i = 0; i < count; ++i) {
        scale = fmax(scale, fmax(fabs((double)a[i]), fabs(b[i])));
    }
    for (i = 0; i < count; ++i) {
        const double diff = fabs((double)a[i] - b[i]);
        worst_seen = fmax(worst_seen, diff / scale);
        if (!(diff <= REL_TOL * scale)) {
            print_error("%s[%d]: library %.17g, twin %.17g (scale %.3g)\n", what, i, (double)a[i], b[i], scale);
            fail();
        }
    }
}

/* The library's QP (prob_new) against the twin's (ref). */
static void assert_same_qp(const char *loop)
{
    const int n = ref.n;
    (void)loop;
    assert_int_equal(prob_new.n, ref.n);
    assert_int_equal(prob_new.m, ref.m);
    assert_close("H", prob_new.H, ref.H, n * n);
    assert_close("f", prob_new.f, ref.f, n);
    assert_close("lb", prob_new.lb, ref.lb, n);
    assert_close("ub", prob_new.ub, ref.ub, n);
    assert_close("A", prob_new.A, ref.A, ref.m * n);
    assert_close("b", prob_new.b, ref.b, ref.m);
}

/* Two QPs the same bit for bit (== entrywise: +0 and -0 count as equal). */
static void assert_same_bits(const auvmpc_qp_problem_t *a, const auvmpc_qp_problem_t *b)
{
    int i;
    assert_int_equal(a->n, b->n);
    assert_int_equal(a->m, b->m);
    for (i = 0; i < a->n * a->n; ++i) {
        assert_true(a->H[i] == b->H[i]);
    }
    for (i = 0; i < a->n; ++i) {
        assert_true(a->f[i] == b->f[i]);
        assert_true(a->lb[i] == b->lb[i]);
        assert_true(a->ub[i] == b->ub[i]);
    }
    for (i = 0; i < a->m * a->n; ++i) {
        assert_true(a->A[i] == b->A[i]);
    }
    for (i = 0; i < a->m; ++i) {
        assert_true(a->b[i] == b->b[i]);
    }
}

/* Random measurement, previous inputs and a reference near the spiral (yaw
 * off by whole turns now and then). */
static void random_case(auvmpc_input_t *in, int np_outer, int nc_outer)
{
    auvmpc_real_t nu_prev[N];
    auvmpc_real_t tau_prev[N];
    const double t0 = uniform(0, 200);
    int i;
    int d;
    memset(in, 0, sizeof *in);
    for (d = 0; d < N; ++d) {
        in->eta[d] = (auvmpc_real_t)uniform(-5, 5);
        in->nu[d] = (auvmpc_real_t)uniform(-0.5, 0.5);
        nu_prev[d] = (auvmpc_real_t)uniform(-0.8, 0.8);
        tau_prev[d] = (auvmpc_real_t)uniform(-150, 150);
    }
    in->eta[3] = (auvmpc_real_t)uniform(-0.5, 0.5);
    in->eta[4] = (auvmpc_real_t)uniform(-3, 3);
    nu_prev[3] = (auvmpc_real_t)uniform(-0.04, 0.04);
    nu_prev[4] = (auvmpc_real_t)uniform(-0.04, 0.04);
    in->current_known = uniform(0, 1) < 0.6;
    for (d = 0; d < 3; ++d) {
        in->current_ned[d] = (auvmpc_real_t)uniform(-0.3, 0.3);
    }
    for (i = 0; i < np_outer; ++i) {
        const double t = t0 + 0.5 * (i + 1);
        eta_ref[i * N + 0] = (auvmpc_real_t)(10 * sin(0.03 * t) + uniform(-0.1, 0.1));
        eta_ref[i * N + 1] = (auvmpc_real_t)(10 * cos(0.03 * t) + uniform(-0.1, 0.1));
        eta_ref[i * N + 2] = (auvmpc_real_t)(-0.05 * t);
        eta_ref[i * N + 3] = (auvmpc_real_t)uniform(-0.3, 0.3);
        eta_ref[i * N + 4] = (auvmpc_real_t)(atan2(-sin(0.03 * t), cos(0.03 * t)) + (uniform(0, 1) < 0.1 ? 6.283185307179586 : 0.0));
    }
    for (i = 0; i < nc_outer * N; ++i) {
        nu_plan[i] = (auvmpc_real_t)uniform(-0.8, 0.8);
    }
    in->eta_ref = eta_ref;
    assert_int_equal(auvmpc_controller_reset(&ctl, nu_prev, tau_prev), AUVMPC_OK);
}

typedef struct {
    int np;
    int nc;
    int n_soft;
    bool outer_soft;
    auvmpc_disc_t disc;
    bool restoring;
} horizon_case_t;

static void run_cases(auvmpc_pred_mode_t mode)
{
    static const horizon_case_t cases[] = {
        {40, 4, 8, false, AUVMPC_DISC_EULER, true},   /* the paper's sizes, default settings */
        {40, 4, 8, true, AUVMPC_DISC_TUSTIN, true},   /* soft rows on the outer loop too */
        {25, 3, 10, true, AUVMPC_DISC_EULER, false},
        {12, 1, 5, true, AUVMPC_DISC_TUSTIN, true},   /* nc = 1 */
        {6, 6, 3, true, AUVMPC_DISC_EULER, true},     /* nc = np: no tail */
        {60, 10, 10, true, AUVMPC_DISC_EULER, true},  /* the host maxima */
        {9, 8, 2, false, AUVMPC_DISC_TUSTIN, true},   /* a tail of one output */
    };
    size_t c;
    for (c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        auvmpc_vehicle_t v;
        auvmpc_settings_t s;
        int trial;
        int d;
        auvmpc_vehicle_default(&v);
        auvmpc_settings_default(&s);
        s.outer.np = s.inner.np = cases[c].np;
        s.outer.nc = s.inner.nc = cases[c].nc;
        s.outer.mode = s.inner.mode = mode;
        s.inner.n_soft_steps = cases[c].n_soft;
        s.inner_disc = cases[c].disc;
        s.use_restoring = cases[c].restoring;
        for (d = 0; d < N; ++d) {
            s.outer.q_terminal[d] = (auvmpc_real_t)(d == 2 ? 0.0 : 5.0 * d);
            s.inner.q_terminal[d] = (auvmpc_real_t)(d == 1 ? 0.0 : 20.0);
        }
        if (cases[c].outer_soft) {
            s.outer.n_soft_steps = cases[c].n_soft < 4 ? cases[c].n_soft : 4;
            s.outer.y_min[0] = -8;
            s.outer.y_max[0] = 8;
            s.outer.y_max[2] = 1; /* one side only */
            s.outer.y_min[4] = -3;
        }
        s.inner.y_min[2] = -AUVMPC_QP_INF; /* a one-sided inner bound */
        s.outer_feedforward = c % 2 == 0; /* both ways in both modes (paper mode ignores it) */
        assert_int_equal(auvmpc_controller_init(&ctl, &v, &s), AUVMPC_OK);
        for (trial = 0; trial < 6; ++trial) {
            auvmpc_input_t in;
            auvmpc_real_t nu_cmd[N];
            const bool with_plan = trial % 3 != 2;
            random_case(&in, s.outer.np, s.outer.nc);
            assert_int_equal(auvmpc_outer_build_qp(&ctl, &in, &prob_new), AUVMPC_OK);
            ref_build_outer(&ctl, &in, &ref);
            assert_same_qp("outer");
            for (d = 0; d < N; ++d) {
                nu_cmd[d] = nu_plan[d];
            }
            assert_int_equal(auvmpc_inner_build_qp(&ctl, &in, nu_cmd, with_plan ? nu_plan : NULL, &prob_new),
                             AUVMPC_OK);
            ref_build_inner(&ctl, &in, nu_cmd, with_plan ? nu_plan : NULL, &ref);
            assert_same_qp("inner");
        }
    }
}

static void test_condensing_equals_the_twin_ltv(void **state)
{
    (void)state;
    run_cases(AUVMPC_PRED_LTV);
    print_message("worst deviation from the twin, relative: %.3g (tolerance %.3g)\n", worst_seen, REL_TOL);
}

static void test_condensing_equals_the_twin_paper(void **state)
{
    (void)state;
    run_cases(AUVMPC_PRED_PAPER);
    print_message("worst deviation from the twin, relative: %.3g (tolerance %.3g)\n", worst_seen, REL_TOL);
}

/* The reported cost (QP objective + constant) of a closed-loop step equals
 * the twin's: the constant part of the tail is summed too. */
static void test_cost_constant_matches(void **state)
{
    auvmpc_vehicle_t v;
    auvmpc_settings_t s;
    auvmpc_input_t in;
    auvmpc_output_t out;
    double cost;
    int i;
    int k;
    (void)state;
    auvmpc_vehicle_default(&v);
    auvmpc_settings_default(&s);
    assert_int_equal(auvmpc_controller_init(&ctl, &v, &s), AUVMPC_OK);
    random_case(&in, s.outer.np, s.outer.nc);
    ref_build_outer(&ctl, &in, &ref);
    assert_int_equal(auvmpc_controller_step_outer(&ctl, &in, &out), AUVMPC_OK);
    assert_int_equal(out.outer.status, AUVMPC_QP_OPTIMAL);
    /* The twin's objective at the library's solution, plus its constant. */
    cost = ref.cost_const;
    for (i = 0; i < ref.n; ++i) {
        const double xi = (double)ctl.scratch.sol[i];
        cost += ref.f[i] * xi;
        for (k = 0; k < ref.n; ++k) {
            cost += 0.5 * xi * ref.H[i * ref.n + k] * (double)ctl.scratch.sol[k];
        }
    }
    assert_true(fabs((double)out.outer.cost - cost) <= REL_TOL * 10 * (1 + fabs(cost)));
}

/* The real step's QPs (built with the cached sines of the reference rows,
 * ref_trig) are bit for bit those of the test hooks (ref_trig = NULL): the
 * hooks test the path the step takes. Both modes, over closed-loop steps. */
static void real_step_is_the_hook(auvmpc_pred_mode_t mode, auvmpc_disc_t disc)
{
    auvmpc_vehicle_t v;
    auvmpc_settings_t s;
    auvmpc_input_t in;
    auvmpc_output_t out;
    int step;
    auvmpc_vehicle_default(&v);
    auvmpc_settings_default(&s);
    s.outer.mode = s.inner.mode = mode;
    s.inner_disc = disc;
    assert_int_equal(auvmpc_controller_init(&ctl, &v, &s), AUVMPC_OK);
    for (step = 0; step < 5; ++step) {
        random_case(&in, s.outer.np, s.outer.nc);
        memcpy(&ctl_copy, &ctl, sizeof ctl);
        assert_int_equal(auvmpc_outer_build_qp(&ctl_copy, &in, &prob_hook), AUVMPC_OK);
        assert_int_equal(auvmpc_controller_step_outer(&ctl, &in, &out), AUVMPC_OK);
        assert_same_bits(&ctl.qp_prob, &prob_hook);
        memcpy(&ctl_copy, &ctl, sizeof ctl);
        assert_int_equal(auvmpc_inner_build_qp(&ctl_copy, &in, out.nu_cmd,
                                               mode == AUVMPC_PRED_LTV ? ctl_copy.scratch.nu_plan : NULL, &prob_hook),
                         AUVMPC_OK);
        assert_int_equal(auvmpc_controller_step_inner(&ctl, &in, &out), AUVMPC_OK);
        assert_same_bits(&ctl.qp_prob, &prob_hook);
    }
}

static void test_real_step_builds_the_hooks_qp_bit_for_bit(void **state)
{
    (void)state;
    real_step_is_the_hook(AUVMPC_PRED_LTV, AUVMPC_DISC_EULER);
    real_step_is_the_hook(AUVMPC_PRED_LTV, AUVMPC_DISC_TUSTIN);
    real_step_is_the_hook(AUVMPC_PRED_PAPER, AUVMPC_DISC_EULER);
}

/* ------------------------------------------- the kernels of condense.c */

static auvmpc_qp_problem_t kq[3];

/* The fused pass and the tail's unit kernels against sums in another order:
 * a rounding tolerance, relative to 1 + |twin| (entries are sums of a few
 * hundred terms of magnitude below 100). */
#define KERNEL_TOL (1e4 * (double)AUVMPC_EPS)
static auvmpc_real_t kgamma[N * N * AUVMPC_NC_MAX];

/* A random row block of 5 x nz with J's pattern when jpattern (rows 0-2
 * nonzero at DOFs 0-2 of each block, row 3 at DOF 3, row 4 at DOF 4) over
 * the first `blocks` blocks, zero after; without zeros otherwise. */
static void random_gamma(int nz, int blocks, bool jpattern)
{
    int r;
    int k;
    for (r = 0; r < N; ++r) {
        for (k = 0; k < nz; ++k) {
            const int dof = k % N;
            bool nonzero = true;
            if (jpattern) {
                nonzero = k / N < blocks && (r < 3 ? dof < 3 : dof == r);
            }
            kgamma[r * nz + k] = nonzero ? (auvmpc_real_t)uniform(-2, 2) : AUVMPC_R(0.0);
        }
    }
}

static void random_output(auvmpc_real_t phi[N], auvmpc_real_t yref[N], auvmpc_real_t q[N])
{
    int d;
    for (d = 0; d < N; ++d) {
        phi[d] = (auvmpc_real_t)uniform(-3, 3);
        yref[d] = (auvmpc_real_t)uniform(-3, 3);
        q[d] = (auvmpc_real_t)uniform(0.5, 20);
    }
}

/* auvmpc_condense_add_output on a block with zeros (its sparse pass) and
 * auvmpc_condense_add_output_jblocks give bit for bit the sequential sums
 * of ref_seq_add_output (condense.h: "the same sums"); on a block without
 * zeros (the fused pass) the same to rounding. Several outputs in a row, so
 * that the sums accumulate. */
static void test_output_kernels_against_the_sequential_twin(void **state)
{
    static const auvmpc_real_t r[N] = {1, 2, 3, 4, 5};
    static const auvmpc_real_t sc[N] = {(auvmpc_real_t)0.2f, (auvmpc_real_t)0.15f, (auvmpc_real_t)0.15f,
                                        (auvmpc_real_t)0.05f, (auvmpc_real_t)0.05f};
    int nc;
    (void)state;
    for (nc = 1; nc <= AUVMPC_NC_MAX; ++nc) {
        const int nz = N * nc;
        int pattern;
        for (pattern = 0; pattern < 2; ++pattern) {
            const bool jpattern = pattern == 0;
            auvmpc_condense_t cd[3];
            auvmpc_real_t cost_twin = 0;
            int out;
            int i;
            auvmpc_condense_begin(&cd[0], &kq[0], nc, true, r, sc);
            auvmpc_condense_begin(&cd[1], &kq[1], nc, true, r, sc);
            auvmpc_condense_begin(&cd[2], &kq[2], nc, true, r, sc); /* the twin's sums, from the same start */
            for (out = 0; out < 6; ++out) {
                auvmpc_real_t phi[N];
                auvmpc_real_t yref[N];
                auvmpc_real_t q[N];
                random_gamma(nz, 1 + out % nc, jpattern);
                random_output(phi, yref, q);
                auvmpc_condense_add_output(&cd[0], kgamma, phi, yref, q);
                if (jpattern) {
                    auvmpc_condense_add_output_jblocks(&cd[1], kgamma, phi, yref, q);
                }
                ref_seq_add_output(kq[2].H, kq[2].f, &cost_twin, kq[2].n, nz, kgamma, phi, yref, q);
            }
            for (i = 0; i < kq[0].n; ++i) {
                int b;
                for (b = 0; b <= i; ++b) {
                    const double lib = (double)kq[0].H[i * kq[0].n + b];
                    const double twin = (double)kq[2].H[i * kq[0].n + b];
                    if (jpattern) {
                        assert_true(lib == twin);
                        assert_true((double)kq[1].H[i * kq[0].n + b] == twin);
                    } else {
                        assert_true(fabs(lib - twin) <= KERNEL_TOL * (1 + fabs(twin)));
                    }
                }
                if (jpattern) {
                    assert_true(kq[0].f[i] == kq[2].f[i]);
                    assert_true(kq[1].f[i] == kq[2].f[i]);
                } else {
                    assert_true(fabs((double)kq[0].f[i] - (double)kq[2].f[i]) <=
                                KERNEL_TOL * (1 + fabs((double)kq[2].f[i])));
                }
            }
            assert_true(cd[0].cost_const == cost_twin);
            if (jpattern) {
                assert_true(cd[1].cost_const == cost_twin);
            }
        }
    }
}

/* The tail's unit kernels (the outer loop: Phi = I, Psi and Gamma_Nc with
 * J's blocks): auvmpc_condense_tail_finish_unit gives bit for bit what
 * auvmpc_condense_tail_finish gives on the same sums (condense.h: "the same
 * H and f"), and auvmpc_condense_tail_add_output_unit the sums of
 * auvmpc_condense_tail_add_output to rounding. */
static void test_tail_unit_kernels(void **state)
{
    static const auvmpc_real_t r[N] = {1, 1, 1, 1, 1};
    static const auvmpc_real_t sc[N] = {(auvmpc_real_t)0.2f, (auvmpc_real_t)0.15f, (auvmpc_real_t)0.15f,
                                        (auvmpc_real_t)0.05f, (auvmpc_real_t)0.05f};
    auvmpc_real_t m[2 * N * N];
    int nc;
    (void)state;
    for (nc = 1; nc <= AUVMPC_NC_MAX; ++nc) {
        const int nz = N * nc;
        auvmpc_condense_t cd[3];
        int out;
        int i;
        auvmpc_condense_begin(&cd[0], &kq[0], nc, false, r, sc);
        auvmpc_condense_begin(&cd[1], &kq[1], nc, false, r, sc);
        auvmpc_condense_begin(&cd[2], &kq[2], nc, false, r, sc);
        random_gamma(nz, nc, true); /* Gamma_Nc with J's blocks */
        for (out = 0; out < 5; ++out) {
            auvmpc_real_t phi[N];
            auvmpc_real_t yref[N];
            auvmpc_real_t q[N];
            int rr;
            int k;
            /* M = [I Psi], Psi with J's blocks. */
            for (rr = 0; rr < N; ++rr) {
                for (k = 0; k < N; ++k) {
                    m[rr * 2 * N + k] = rr == k ? AUVMPC_R(1.0) : AUVMPC_R(0.0);
                    m[rr * 2 * N + N + k] = ((rr < 3 && k < 3) || rr == k) ? (auvmpc_real_t)uniform(-1, 1)
                                                                             : AUVMPC_R(0.0);
                }
            }
            random_output(phi, yref, q);
            auvmpc_condense_tail_add_output_unit(&cd[0], m, phi, yref, q);
            auvmpc_condense_tail_add_output(&cd[2], m, phi, yref, q);
        }
        for (i = 0; i < AUVMPC_CONDENSE_TAIL_PACKED; ++i) {
            assert_true(fabs((double)cd[0].tail_p[i] - (double)cd[2].tail_p[i]) <=
                        KERNEL_TOL * (1 + fabs((double)cd[2].tail_p[i])));
        }
        for (i = 0; i < 2 * N; ++i) {
            assert_true(fabs((double)cd[0].tail_f[i] - (double)cd[2].tail_f[i]) <=
                        KERNEL_TOL * (1 + fabs((double)cd[2].tail_f[i])));
        }
        /* The same sums into both finishers. */
        memcpy(cd[1].tail_p, cd[0].tail_p, sizeof cd[0].tail_p);
        memcpy(cd[1].tail_f, cd[0].tail_f, sizeof cd[0].tail_f);
        auvmpc_condense_tail_finish_unit(&cd[0], kgamma);
        auvmpc_condense_tail_finish(&cd[1], kgamma);
        for (i = 0; i < kq[0].n; ++i) {
            int b;
            for (b = 0; b <= i; ++b) {
                assert_true(kq[0].H[i * kq[0].n + b] == kq[1].H[i * kq[0].n + b]);
            }
            assert_true(kq[0].f[i] == kq[1].f[i]);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_condensing_equals_the_twin_ltv),
        cmocka_unit_test(test_condensing_equals_the_twin_paper),
        cmocka_unit_test(test_cost_constant_matches),
        cmocka_unit_test(test_real_step_builds_the_hooks_qp_bit_for_bit),
        cmocka_unit_test(test_output_kernels_against_the_sequential_twin),
        cmocka_unit_test(test_tail_unit_kernels),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
