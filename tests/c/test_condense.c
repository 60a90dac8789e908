/* cmocka tests of the condensing (condense.h) as mpc.c drives it: the QP
 * built by auvmpc_outer_build_qp / auvmpc_inner_build_qp, whose tail (the
 * outputs after the last increment) goes through one fixed basis, equals the
 * QP of the straightforward recursion that forms every row block Gamma_i of
 * Su and adds Gamma_i' Q Gamma_i per output (the library's condensing before
 * the tail; kept here as the reference, not in the library): H, f, bounds,
 * rows and right-hand sides agree to rounding over random states, references,
 * commands and plans, both prediction modes, both discretisations, with and
 * without the current and restoring term, soft rows on both loops, several
 * horizons (nc = np: no tail; nc = 1). */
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
#include "../../firmware/src/realmath.h"

#define N AUVMPC_NDOF

/* ------------------------------------------------------------------------
 * Reference: the straightforward condensing (every Gamma_i formed, every
 * output added with auvmpc_condense_add_output), as mpc.c had it.
 */

static void ref_copy(auvmpc_real_t *dst, const auvmpc_real_t *src, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        dst[i] = src[i];
    }
}

static void ref_zero(auvmpc_real_t *dst, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        dst[i] = 0;
    }
}

static bool ref_has_slack(const auvmpc_loop_settings_t *ls)
{
    int d;
    if (ls->n_soft_steps <= 0) {
        return false;
    }
    for (d = 0; d < N; ++d) {
        if (!auvmpc_condense_absent(ls->y_min[d]) || !auvmpc_condense_absent(ls->y_max[d])) {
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

/*
 * Outer prediction, step i = 0..np-1 (docs/mpc.md):
 *   eta(k+i+1) = eta(k+i) + Ts J_i (nu(k-1) + sum_{j <= min(i, nc-1)} dnu_j)
 * J_i = J(eta(k)) (paper) or J(eta_d(k+i)) (ltv, eta_d(k) := eta(k)).
 * Row block of Su: Gamma_{i+1} = Gamma_i + Ts J_i [diag(s) ... diag(s) 0 ...].
 */
static void ref_build_outer(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                   auvmpc_qp_problem_t *prob, auvmpc_real_t *cost_const)
{
    const auvmpc_loop_settings_t *ls = &ctl->settings.outer;
    const auvmpc_real_t ts = ctl->settings.ts;
    const int nz = N * ls->nc;
    auvmpc_real_t gamma[N * N * AUVMPC_NC_MAX];
    auvmpc_real_t phi[N];
    auvmpc_real_t yref[N];
    auvmpc_real_t q_last[N];
    auvmpc_real_t j[N * N];
    auvmpc_condense_t cd;
    auvmpc_real_t psi_prev = in->eta[4];
    int soft_k = 0;
    int i;
    int d;

    auvmpc_condense_begin(&cd, prob, ls->nc, ref_has_slack(ls), ls->r, ls->du_max);
    ref_zero(gamma, N * nz);
    ref_copy(phi, in->eta, N);
    for (d = 0; d < N; ++d) {
        q_last[d] = ls->q[d] + ls->q_terminal[d];
    }
    for (i = 0; i < ls->np; ++i) {
        const int blocks = i < ls->nc ? i + 1 : ls->nc;
        int r;
        if (ls->mode == AUVMPC_PRED_LTV && i > 0) {
            auvmpc_model_j(ref_ref_row(in, ls->np, i), j);
        } else if (i == 0) {
            auvmpc_model_j(in->eta, j);
        }
        for (r = 0; r < N; ++r) {
            auvmpc_real_t acc = 0;
            int c;
            for (c = 0; c < N; ++c) {
                const auvmpc_real_t tj = ts * j[r * N + c];
                int b;
                if (tj == 0) {
                    continue; /* J is block diagonal, J2 diagonal */
                }
                acc += tj * ctl->nu_prev[c];
                for (b = 0; b < blocks; ++b) {
                    gamma[r * nz + b * N + c] += tj * ls->du_max[c];
                }
            }
            phi[r] += acc;
        }
        /* Reference with its yaw unwrapped against the previous one, starting
         * from the measured yaw, so that yaw errors are wrapped. */
        {
            const auvmpc_real_t *row = in->eta_ref + i * N;
            ref_copy(yref, row, N);
            yref[4] = psi_prev + auvmpc_wrap_pi(row[4] - psi_prev);
            psi_prev = yref[4];
        }
        auvmpc_condense_add_output(&cd, gamma, phi, yref, i == ls->np - 1 ? q_last : ls->q);
        if (soft_k < ls->n_soft_steps && ctl->cache.soft_steps_outer[soft_k] == i + 1) {
            auvmpc_condense_add_soft_rows(&cd, gamma, phi, ls->y_min, ls->y_max);
            soft_k += 1;
        }
    }
    auvmpc_condense_add_amplitude_rows(&cd, ctl->nu_prev, ls->u_min, ls->u_max, ls->du_max);
    auvmpc_condense_finish(&cd, ls->soft_l1, ls->soft_l2);
    *cost_const = cd.cost_const;
}

/* Solve P X = R in place for the 5 x 5 matrix P (destroyed) and the 5 x ncol
 * matrix R (row-major, leading dimension ncol), Gaussian elimination with
 * partial pivoting. P = I + Ts/2 M^-1 (C + D) is always nonsingular: M^-1/2 P
 * M^1/2 has the positive definite symmetric part I + Ts/2 M^-1/2 D M^-1/2. */
static void ref_solve5(auvmpc_real_t p[N * N], auvmpc_real_t *rhs, int ncol)
{
    int col;
    int r;
    int k;
    for (col = 0; col < N; ++col) {
        int piv = col;
        for (r = col + 1; r < N; ++r) {
            if (AUVMPC_FABSR(p[r * N + col]) > AUVMPC_FABSR(p[piv * N + col])) {
                piv = r;
            }
        }
        if (piv != col) {
            for (k = 0; k < N; ++k) {
                const auvmpc_real_t t = p[col * N + k];
                p[col * N + k] = p[piv * N + k];
                p[piv * N + k] = t;
            }
            for (k = 0; k < ncol; ++k) {
                const auvmpc_real_t t = rhs[col * ncol + k];
                rhs[col * ncol + k] = rhs[piv * ncol + k];
                rhs[piv * ncol + k] = t;
            }
        }
        for (r = 0; r < N; ++r) {
            auvmpc_real_t factor;
            if (r == col || p[r * N + col] == 0) {
                continue;
            }
            factor = p[r * N + col] / p[col * N + col];
            for (k = col; k < N; ++k) {
                p[r * N + k] -= factor * p[col * N + k];
            }
            for (k = 0; k < ncol; ++k) {
                rhs[r * ncol + k] -= factor * rhs[col * ncol + k];
            }
        }
    }
    for (r = 0; r < N; ++r) {
        const auvmpc_real_t inv = 1 / p[r * N + r];
        for (k = 0; k < ncol; ++k) {
            rhs[r * ncol + k] *= inv;
        }
    }
}

/* The inner model over one sample, linearised at the velocity v:
 * nu_r(k+1) = A nu_r(k) + B (tau(k) - g). Euler: A = I - Ts K, B = Ts M^-1;
 * Tustin: A = (I + Ts/2 K)^-1 (I - Ts/2 K), B = (I + Ts/2 K)^-1 Ts M^-1,
 * K = M^-1 (C(v) + D(v)). */
static void ref_inner_model(const auvmpc_controller_t *ctl, const auvmpc_real_t v[N], auvmpc_real_t a[N * N],
                                   auvmpc_real_t bm[N * N])
{
    auvmpc_real_t c[N * N];
    auvmpc_real_t dmp[N * N];
    const auvmpc_real_t ts = ctl->settings.ts;
    const bool tustin = ctl->settings.inner_disc == AUVMPC_DISC_TUSTIN;
    const auvmpc_real_t h = tustin ? ts / 2 : ts;
    int r;
    int k;
    auvmpc_model_c(&ctl->vehicle, v, c);
    auvmpc_model_d(&ctl->vehicle, v, dmp);
    for (r = 0; r < N; ++r) {
        const auvmpc_real_t hm = h * ctl->cache.minv[r];
        for (k = 0; k < N; ++k) {
            const auvmpc_real_t eye = r == k ? AUVMPC_R(1.0) : AUVMPC_R(0.0);
            const auvmpc_real_t hk = hm * (c[r * N + k] + dmp[r * N + k]);
            a[r * N + k] = eye - hk;
            bm[r * N + k] = eye * ts * ctl->cache.minv[r];
            c[r * N + k] = eye + hk; /* reused: I + Ts/2 K */
        }
    }
    if (tustin) {
        auvmpc_real_t rhs[N * 2 * N];
        for (r = 0; r < N; ++r) {
            for (k = 0; k < N; ++k) {
                rhs[r * 2 * N + k] = a[r * N + k];
                rhs[r * 2 * N + N + k] = bm[r * N + k];
            }
        }
        ref_solve5(c, rhs, 2 * N);
        for (r = 0; r < N; ++r) {
            for (k = 0; k < N; ++k) {
                a[r * N + k] = rhs[r * 2 * N + k];
                bm[r * N + k] = rhs[r * 2 * N + N + k];
            }
        }
    }
}

static void ref_current_at(const auvmpc_input_t *in, const auvmpc_real_t *eta, auvmpc_real_t *nu_c)
{
    if (in->current_known) {
        auvmpc_model_current_body(eta, in->current_ned, nu_c);
    } else {
        ref_zero(nu_c, N);
    }
}

/*
 * Inner prediction, step i = 0..np-1 (docs/mpc.md):
 *   nu_r(k+i+1) = A_i nu_r(k+i) + B_i (tau(k-1) + sum_{j <= min(i,nc-1)} dtau_j - g_i)
 * A_i at the measured nu_r (paper, and ltv at i = 0) or at the planned
 * velocity nu_d(k+i) - nu_c (ltv). Gamma_{i+1} = A_i Gamma_i + B_i [diag(s) .. 0]
 * (A_i, B_i from ref_inner_model).
 */
static void ref_build_inner(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                   const auvmpc_real_t nu_cmd[N], const auvmpc_real_t *nu_plan,
                                   auvmpc_qp_problem_t *prob, auvmpc_real_t *cost_const)
{
    const auvmpc_loop_settings_t *ls = &ctl->settings.inner;
    const int np_outer = ctl->settings.outer.np;
    const int nc_outer = ctl->settings.outer.nc;
    const bool ltv = ls->mode == AUVMPC_PRED_LTV;
    const int nz = N * ls->nc;
    auvmpc_real_t gamma[N * N * AUVMPC_NC_MAX];
    auvmpc_real_t next[N * N * AUVMPC_NC_MAX];
    auvmpc_real_t phi[N];
    auvmpc_real_t tmp[N];
    auvmpc_real_t nu_c[N];
    auvmpc_real_t nu_r0[N];
    auvmpc_real_t target[N];
    auvmpc_real_t q_last[N];
    auvmpc_real_t a[N * N];
    auvmpc_real_t bm[N * N];
    auvmpc_real_t g[N];
    auvmpc_real_t forcing[N];
    auvmpc_condense_t cd;
    int soft_k = 0;
    int i;
    int d;

    auvmpc_condense_begin(&cd, prob, ls->nc, ref_has_slack(ls), ls->r, ls->du_max);
    ref_zero(gamma, N * nz);
    ref_current_at(in, in->eta, nu_c);
    for (d = 0; d < N; ++d) {
        nu_r0[d] = in->nu[d] - nu_c[d];
        target[d] = nu_cmd[d] - nu_c[d]; /* paper: nu_d - nu_c held over the horizon */
        q_last[d] = ls->q[d] + ls->q_terminal[d];
    }
    ref_copy(phi, nu_r0, N);
    ref_inner_model(ctl, nu_r0, a, bm); /* step 0, and every step in paper mode */
    if (ctl->settings.use_restoring) {
        auvmpc_model_g(&ctl->vehicle, in->eta, g);
    } else {
        ref_zero(g, N);
    }
    for (i = 0; i < ls->np; ++i) {
        const int blocks = i < ls->nc ? i + 1 : ls->nc;
        int col;
        if (ltv && i > 0) {
            /* Linearise at the velocity planned for k+i, which is also the
             * target of output i (set at the end of the previous pass). */
            ref_inner_model(ctl, target, a, bm);
            if (ctl->settings.use_restoring) {
                auvmpc_model_g(&ctl->vehicle, ref_ref_row(in, np_outer, i), g);
            }
        }
        for (d = 0; d < N; ++d) {
            auvmpc_real_t acc = 0;
            int k;
            for (k = 0; k < N; ++k) {
                acc += bm[d * N + k] * (ctl->tau_prev[k] - g[k]);
            }
            forcing[d] = acc;
        }
        /* phi <- A phi + forcing; Gamma <- A Gamma + B [diag(s) .. 0], row by
         * row over the nonzeros of A (Euler: 13 of 25, see model.c). */
        for (d = 0; d < N; ++d) {
            auvmpc_real_t acc = forcing[d];
            int k;
            for (k = 0; k < N; ++k) {
                acc += a[d * N + k] * phi[k];
            }
            tmp[d] = acc;
        }
        ref_copy(phi, tmp, N);
        {
            const int ncol = N * blocks;
            int k;
            for (col = 0; col < N * ncol; ++col) {
                next[col] = 0;
            }
            for (d = 0; d < N; ++d) {
                auvmpc_real_t *dst = next + d * ncol;
                for (k = 0; k < N; ++k) {
                    const auvmpc_real_t adk = a[d * N + k];
                    const auvmpc_real_t *src = gamma + k * nz;
                    if (adk == 0) {
                        continue;
                    }
                    for (col = 0; col < ncol; ++col) {
                        dst[col] += adk * src[col];
                    }
                }
                for (k = 0; k < N; ++k) {
                    const auvmpc_real_t bs = bm[d * N + k] * ls->du_max[k];
                    if (bs == 0) {
                        continue; /* B is diagonal with Euler */
                    }
                    for (col = 0; col < blocks; ++col) {
                        dst[col * N + k] += bs;
                    }
                }
            }
            for (d = 0; d < N; ++d) {
                ref_copy(gamma + d * nz, next + d * ncol, ncol);
            }
        }
        if (ltv) {
            /* Target of output i+1: the outer plan for k+i (held beyond the
             * outer control horizon), relative to the current seen at the
             * reference attitude of k+i+1. */
            const int row = i < nc_outer ? i : nc_outer - 1;
            const auvmpc_real_t *plan = nu_plan != NULL ? nu_plan + row * N : nu_cmd;
            ref_current_at(in, ref_ref_row(in, np_outer, i + 1), nu_c);
            for (d = 0; d < N; ++d) {
                target[d] = plan[d] - nu_c[d];
            }
        }
        auvmpc_condense_add_output(&cd, gamma, phi, target, i == ls->np - 1 ? q_last : ls->q);
        if (soft_k < ls->n_soft_steps && ctl->cache.soft_steps_inner[soft_k] == i + 1) {
            auvmpc_condense_add_soft_rows(&cd, gamma, phi, ls->y_min, ls->y_max);
            soft_k += 1;
        }
    }
    auvmpc_condense_add_amplitude_rows(&cd, ctl->tau_prev, ls->u_min, ls->u_max, ls->du_max);
    auvmpc_condense_finish(&cd, ls->soft_l1, ls->soft_l2);
    *cost_const = cd.cost_const;
}


/* ------------------------------------------------------------------ tests */

#ifdef AUVMPC_SINGLE_PRECISION
#define REL_TOL 2e-5
#else
#define REL_TOL 1e-11
#endif

/* Controllers and problems are large on the host build: static. */
static auvmpc_controller_t ctl;
static auvmpc_qp_problem_t prob_new;
static auvmpc_qp_problem_t prob_ref;
static auvmpc_real_t eta_ref[AUVMPC_NP_MAX * N];
static auvmpc_real_t nu_plan[AUVMPC_NC_MAX * N];

static unsigned long rng_state = 12345u;

/* Uniform in [lo, hi): a small LCG, so that the test is the same everywhere. */
static double uniform(double lo, double hi)
{
    rng_state = (rng_state * 1103515245u + 12345u) & 0x7fffffffu;
    return lo + (hi - lo) * (double)rng_state / 2147483648.0;
}

static double max_abs(const auvmpc_real_t *v, int count)
{
    double m = 0;
    int i;
    for (i = 0; i < count; ++i) {
        const double a = fabs((double)v[i]);
        if (a > m) {
            m = a;
        }
    }
    return m;
}

/* |a - b| <= REL_TOL * scale entrywise (scale: the larger of the two arrays'
 * largest magnitudes, at least 1); prints the first offender. */
static void assert_close(const char *what, const auvmpc_real_t *a, const auvmpc_real_t *b, int count)
{
    double scale = max_abs(a, count);
    const double sb = max_abs(b, count);
    int i;
    if (sb > scale) {
        scale = sb;
    }
    if (scale < 1) {
        scale = 1;
    }
    for (i = 0; i < count; ++i) {
        const double diff = fabs((double)a[i] - (double)b[i]);
        if (!(diff <= REL_TOL * scale)) {
            print_error("%s[%d]: new %.17g, reference %.17g (scale %.3g)\n", what, i, (double)a[i], (double)b[i],
                        scale);
            fail();
        }
    }
}

static void assert_same_qp(void)
{
    const int n = prob_ref.n;
    assert_int_equal(prob_new.n, prob_ref.n);
    assert_int_equal(prob_new.m, prob_ref.m);
    assert_close("H", prob_new.H, prob_ref.H, n * n);
    assert_close("f", prob_new.f, prob_ref.f, n);
    assert_close("lb", prob_new.lb, prob_ref.lb, n);
    assert_close("ub", prob_new.ub, prob_ref.ub, n);
    assert_close("A", prob_new.A, prob_ref.A, prob_ref.m * n);
    assert_close("b", prob_new.b, prob_ref.b, prob_ref.m);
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
        assert_int_equal(auvmpc_controller_init(&ctl, &v, &s), AUVMPC_OK);
        for (trial = 0; trial < 6; ++trial) {
            auvmpc_input_t in;
            auvmpc_real_t nu_cmd[N];
            auvmpc_real_t cost_const;
            const bool with_plan = trial % 3 != 2;
            random_case(&in, s.outer.np, s.outer.nc);
            assert_int_equal(auvmpc_outer_build_qp(&ctl, &in, &prob_new), AUVMPC_OK);
            ref_build_outer(&ctl, &in, &prob_ref, &cost_const);
            assert_same_qp();
            for (d = 0; d < N; ++d) {
                nu_cmd[d] = nu_plan[d];
            }
            assert_int_equal(auvmpc_inner_build_qp(&ctl, &in, nu_cmd, with_plan ? nu_plan : NULL, &prob_new),
                             AUVMPC_OK);
            ref_build_inner(&ctl, &in, nu_cmd, with_plan ? nu_plan : NULL, &prob_ref, &cost_const);
            assert_same_qp();
        }
    }
}

static void test_tail_condensing_equals_reference_ltv(void **state)
{
    (void)state;
    run_cases(AUVMPC_PRED_LTV);
}

static void test_tail_condensing_equals_reference_paper(void **state)
{
    (void)state;
    run_cases(AUVMPC_PRED_PAPER);
}

/* The reported cost (QP objective + constant) of a closed-loop step equals
 * the reference's: the constant part of the tail is summed too. */
static void test_cost_constant_matches(void **state)
{
    auvmpc_vehicle_t v;
    auvmpc_settings_t s;
    auvmpc_input_t in;
    auvmpc_output_t out;
    auvmpc_real_t cc_outer;
    auvmpc_real_t cc_inner;
    auvmpc_real_t sol_obj;
    (void)state;
    auvmpc_vehicle_default(&v);
    auvmpc_settings_default(&s);
    assert_int_equal(auvmpc_controller_init(&ctl, &v, &s), AUVMPC_OK);
    random_case(&in, s.outer.np, s.outer.nc);
    ref_build_outer(&ctl, &in, &prob_ref, &cc_outer);
    assert_int_equal(auvmpc_qp_solve(&prob_ref, &s.qp, NULL, 0, &ctl.qp_work, ctl.scratch.sol, &ctl.qp_info),
                     AUVMPC_OK);
    assert_int_equal(ctl.qp_info.status, AUVMPC_QP_OPTIMAL);
    sol_obj = ctl.qp_info.objective;
    ref_build_inner(&ctl, &in, in.eta, NULL, &prob_ref, &cc_inner); /* only to exercise it once more */
    (void)cc_inner;
    assert_int_equal(auvmpc_controller_step_outer(&ctl, &in, &out), AUVMPC_OK);
    assert_int_equal(out.outer.status, AUVMPC_QP_OPTIMAL);
    assert_true(fabs((double)out.outer.cost - (double)(sol_obj + cc_outer)) <=
                REL_TOL * 10 * (1 + fabs((double)out.outer.cost)));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tail_condensing_equals_reference_ltv),
        cmocka_unit_test(test_tail_condensing_equals_reference_paper),
        cmocka_unit_test(test_cost_constant_matches),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
