/*
 * The double closed-loop MPC (mpc.h; derivation in docs/mpc.md): settings,
 * the two loops' prediction models, condensing through condense.h, one shared
 * QP problem and workspace, safe outputs.
 */
#include "auvmpc/mpc.h"
#include "model_couplings.h"

#include "condense.h"
#include "realmath.h"

#define N AUVMPC_NDOF

#if AUVMPC_NDOF != 5
#error "auvmpc: auvmpc_mpc_left_mul_a is written out for 5 DOF"
#endif
#define AUVMPC_MPC_MAGIC 0x4155564du /* "AUVM" */

/* Largest sample period accepted (s): beyond it the explicit Euler models
 * of both loops are meaningless for this vehicle. */
#define AUVMPC_MPC_TS_MAX AUVMPC_R(10.0)
#define AUVMPC_MPC_CURRENT_EST_MAX AUVMPC_R(10.0) /* m/s: the largest current_estimate_max */

/* Soft steps used by the default settings (the firmware build's maximum). */
#define AUVMPC_MPC_DEFAULT_SOFT_STEPS 8
/* Default hold_max: 4 samples (2 s at the paper's Ts) of a held input. */
#define AUVMPC_MPC_DEFAULT_HOLD 4

/* ------------------------------------------------------------------ helpers */

static auvmpc_real_t auvmpc_mpc_clamp(auvmpc_real_t x, auvmpc_real_t lo, auvmpc_real_t hi)
{
    if (x < lo) {
        return lo;
    }
    if (x > hi) {
        return hi;
    }
    return x;
}

static bool auvmpc_mpc_all_finite(const auvmpc_real_t *x, int n)
{
    /* v - v is 0 for a finite v and NaN for NaN or +-Inf: one test at the
     * end instead of a classification per entry (IEEE arithmetic). */
    auvmpc_real_t acc0 = 0;
    auvmpc_real_t acc1 = 0;
    const auvmpc_real_t *end = x + n;
    for (; x + 5 <= end; x += 5) {
        acc0 += x[0] - x[0];
        acc1 += x[1] - x[1];
        acc0 += x[2] - x[2];
        acc1 += x[3] - x[3];
        acc0 += x[4] - x[4];
    }
    for (; x < end; ++x) {
        acc0 += x[0] - x[0];
    }
    return acc0 + acc1 == 0;
}

static void auvmpc_mpc_copy(auvmpc_real_t *dst, const auvmpc_real_t *src, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        dst[i] = src[i];
    }
}

static void auvmpc_mpc_zero(auvmpc_real_t *dst, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        dst[i] = 0;
    }
}

/* Range of the loop's input at the first step: [u_min, u_max] intersected
 * with u_prev +- du_max; when they do not meet (u_prev already outside the
 * amplitude bounds, e.g. after new settings) the nearest end of the
 * increment range, i.e. back toward the bounds at the fastest allowed rate. */
static void auvmpc_mpc_first_step_range(const auvmpc_loop_settings_t *ls, const auvmpc_real_t u_prev[N],
                                        auvmpc_real_t lo[N], auvmpc_real_t hi[N])
{
    int d;
    for (d = 0; d < N; ++d) {
        const auvmpc_real_t a = u_prev[d] - ls->du_max[d];
        const auvmpc_real_t b = u_prev[d] + ls->du_max[d];
        lo[d] = auvmpc_mpc_clamp(ls->u_min[d], a, b);
        hi[d] = auvmpc_mpc_clamp(ls->u_max[d], a, b);
    }
}

/* Does the loop carry soft rows (some step and some finite output bound)? */
static bool auvmpc_mpc_has_slack(const auvmpc_loop_settings_t *ls)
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

/* Number of soft rows the condensing writes (before the amplitude rows):
 * the present sides of every DOF at every soft step. */
static int auvmpc_mpc_soft_rows(const auvmpc_loop_settings_t *ls)
{
    int per = 0;
    int d;
    if (!auvmpc_mpc_has_slack(ls)) {
        return 0;
    }
    for (d = 0; d < N; ++d) {
        per += (auvmpc_condense_absent(ls->y_min[d]) ? 0 : 1) + (auvmpc_condense_absent(ls->y_max[d]) ? 0 : 1);
    }
    return per * ls->n_soft_steps;
}

/* Soft steps spread over 1..np: the first step (where a disturbance shows up
 * first), the last, and the others evenly in between. */
static void auvmpc_mpc_soft_steps(int np, int n_soft, int steps[AUVMPC_SOFT_STEPS_MAX])
{
    int k;
    for (k = 0; k < AUVMPC_SOFT_STEPS_MAX; ++k) {
        steps[k] = 0;
    }
    if (n_soft == 1) {
        steps[0] = 1;
        return;
    }
    for (k = 0; k < n_soft && k < AUVMPC_SOFT_STEPS_MAX; ++k) {
        /* 1 + round(k (np - 1) / (n_soft - 1)), integer arithmetic */
        steps[k] = 1 + (2 * k * (np - 1) + (n_soft - 1)) / (2 * (n_soft - 1));
    }
}

/* Index of the reference row of prediction step i (1-based), clamped to the
 * rows given. */
static int auvmpc_mpc_ref_index(int np_outer, int i)
{
    int row = i - 1;
    if (row > np_outer - 1) {
        row = np_outer - 1;
    }
    if (row < 0) {
        row = 0;
    }
    return row;
}

/* Reference row of prediction step i (1-based), clamped to the rows given. */
static const auvmpc_real_t *auvmpc_mpc_ref_row(const auvmpc_input_t *in, int np_outer, int i)
{
    return in->eta_ref + auvmpc_mpc_ref_index(np_outer, i) * N;
}

/* The sines of the reference rows (scratch.ref_trig), computed for the rows
 * whose angles are not those of the last call: both loops of a step share
 * them, and a step_inner on another input still gets its own. */
static const auvmpc_real_t *auvmpc_mpc_ref_trig(auvmpc_controller_t *ctl, const auvmpc_input_t *in)
{
    const int np = ctl->settings.outer.np;
    const auvmpc_real_t *last = NULL; /* the row before, when computed or checked */
    int row;
    for (row = 0; row < np; ++row) {
        const auvmpc_real_t *e = in->eta_ref + row * N;
        auvmpc_real_t *at = ctl->scratch.ref_trig_at + 2 * row;
        auvmpc_real_t *sc = ctl->scratch.ref_trig + 4 * row;
        /* The same angles, bit for bit; zeros are recomputed (+0 and -0
         * compare equal but their sines differ). */
        if (!(at[0] == e[3] && at[1] == e[4] && e[3] != 0 && e[4] != 0)) {
            /* A reference often keeps its pitch from row to row (a helix,
             * straight legs): the same angle, the same sines. */
            if (last != NULL && at[-2] == e[3] && e[3] != 0) {
                sc[0] = last[0];
                sc[1] = last[1];
            } else {
                sc[0] = AUVMPC_SIN(e[3]);
                sc[1] = AUVMPC_COS(e[3]);
            }
            sc[2] = AUVMPC_SIN(e[4]);
            sc[3] = AUVMPC_COS(e[4]);
            at[0] = e[3];
            at[1] = e[4];
        }
        last = sc;
    }
    return ctl->scratch.ref_trig;
}

/* sin and cos of x: a Taylor polynomial for the small angles of one
 * prediction step (|x| <= 1/16: the first omitted terms, x^9/9! and
 * x^10/10!, are below 1e-17), the library's functions otherwise. */
static void auvmpc_mpc_sincos_step(auvmpc_real_t x, auvmpc_real_t *s, auvmpc_real_t *c)
{
    if (AUVMPC_FABSR(x) <= AUVMPC_R(0.0625)) {
        const auvmpc_real_t x2 = x * x;
        *s = x * (1 - x2 / 6 * (1 - x2 / 20 * (1 - x2 / 42 * (1 - x2 / 72))));
        *c = 1 - x2 / 2 * (1 - x2 / 12 * (1 - x2 / 30 * (1 - x2 / 56)));
    } else {
        *s = AUVMPC_SIN(x);
        *c = AUVMPC_COS(x);
    }
}

/* RTI mode (docs/mpc.md, "Prediction modes"): the sines [sin theta, cos
 * theta, sin psi, cos psi] of the attitude predicted for steps k+1 .. k+np
 * (rows 0 .. np-1, as the reference rows), from the measured attitude by
 * the kinematics of J2 (roll zero): theta(k+i+1) = theta(k+i) + Ts q_i,
 * psi(k+i+1) = psi(k+i) + Ts r_i / cos theta(k+i), with (q_i, r_i) the
 * previous step's plan shifted by one step (its row min(i + 1, nc - 1), the
 * last row held after the control horizon); without a plan (first step,
 * after a reset or new settings) the attitude is held, as in paper mode.
 * The angles are advanced by rotating their sines (angle addition), which
 * costs one pair of small-angle polynomials per step instead of four calls
 * of sin/cos. */
static void auvmpc_mpc_rollout_trig(const auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_real_t *trig)
{
    const int np = ctl->settings.outer.np;
    const int nc = ctl->settings.outer.nc;
    const auvmpc_real_t ts = ctl->settings.ts;
    auvmpc_real_t st = AUVMPC_SIN(in->eta[3]);
    auvmpc_real_t ct = AUVMPC_COS(in->eta[3]);
    auvmpc_real_t sp = AUVMPC_SIN(in->eta[4]);
    auvmpc_real_t cp = AUVMPC_COS(in->eta[4]);
    auvmpc_real_t dth_last = AUVMPC_R(0.0), dps_last = AUVMPC_R(0.0);
    auvmpc_real_t s_th = AUVMPC_R(0.0), c_th = AUVMPC_R(1.0), s_ps = AUVMPC_R(0.0), c_ps = AUVMPC_R(1.0);
    int i;
    for (i = 0; i < np; ++i) {
        const int row = i + 1 < nc ? i + 1 : nc - 1;
        static const auvmpc_real_t still[N] = {0, 0, 0, 0, 0};
        const auvmpc_real_t *u = ctl->plan_valid ? ctl->scratch.nu_plan + row * N : still;
        auvmpc_real_t ct_safe = ct;
        auvmpc_real_t dth, dps, t;
        if (ct_safe >= 0 && ct_safe < AUVMPC_MODEL_COS_MIN) {
            ct_safe = AUVMPC_MODEL_COS_MIN;
        } else if (ct_safe < 0 && ct_safe > -AUVMPC_MODEL_COS_MIN) {
            ct_safe = -AUVMPC_MODEL_COS_MIN;
        }
        dth = ts * u[3];
        dps = ts * u[4] / ct_safe;
        /* Held rates (the tail) with a level attitude repeat their increments. */
        if (i == 0 || dth != dth_last) {
            auvmpc_mpc_sincos_step(dth, &s_th, &c_th);
            dth_last = dth;
        }
        if (i == 0 || dps != dps_last) {
            auvmpc_mpc_sincos_step(dps, &s_ps, &c_ps);
            dps_last = dps;
        }
        t = st * c_th + ct * s_th;
        ct = ct * c_th - st * s_th;
        st = t;
        t = sp * c_ps + cp * s_ps;
        cp = cp * c_ps - sp * s_ps;
        sp = t;
        trig[4 * i + 0] = st;
        trig[4 * i + 1] = ct;
        trig[4 * i + 2] = sp;
        trig[4 * i + 3] = cp;
    }
}

/* --------------------------------------------------------------- settings */

static void auvmpc_mpc_loop_common(auvmpc_loop_settings_t *ls)
{
    int d;
    ls->np = 40;
    ls->nc = 4;
    ls->mode = AUVMPC_PRED_LTV;
    for (d = 0; d < N; ++d) {
        ls->q_terminal[d] = 0;
        ls->y_min[d] = -AUVMPC_QP_INF;
        ls->y_max[d] = AUVMPC_QP_INF;
    }
    ls->n_soft_steps = 0;
    ls->soft_l1 = AUVMPC_R(1e3);
    ls->soft_l2 = AUVMPC_R(1.0);
}

void auvmpc_settings_default(auvmpc_settings_t *s)
{
    /* Section 5 of the paper. */
    static const auvmpc_real_t nu_max[N] = {AUVMPC_R(2.0), AUVMPC_R(1.0), AUVMPC_R(1.0), AUVMPC_R(0.05),
                                            AUVMPC_R(0.05)};
    static const auvmpc_real_t dnu_max[N] = {AUVMPC_R(0.2), AUVMPC_R(0.15), AUVMPC_R(0.15), AUVMPC_R(0.05),
                                             AUVMPC_R(0.05)};
    static const auvmpc_real_t tau_max[N] = {AUVMPC_R(200.0), AUVMPC_R(200.0), AUVMPC_R(200.0),
                                             AUVMPC_R(50.0), AUVMPC_R(50.0)};
    static const auvmpc_real_t dtau_max[N] = {AUVMPC_R(50.0), AUVMPC_R(50.0), AUVMPC_R(50.0), AUVMPC_R(10.0),
                                              AUVMPC_R(10.0)};
    static const auvmpc_real_t nur_max[N] = {AUVMPC_R(2.0), AUVMPC_R(1.5), AUVMPC_R(1.5),
                                             AUVMPC_R(0.17453292519943295), AUVMPC_R(0.17453292519943295)};
    /* The project's weights (docs/mpc.md, "Weights"). */
    static const auvmpc_real_t q_outer[N] = {AUVMPC_R(10.0), AUVMPC_R(10.0), AUVMPC_R(10.0), AUVMPC_R(10.0),
                                             AUVMPC_R(10.0)};
    static const auvmpc_real_t r_outer[N] = {AUVMPC_R(1.0), AUVMPC_R(1.0), AUVMPC_R(1.0), AUVMPC_R(1.0),
                                             AUVMPC_R(1.0)};
    static const auvmpc_real_t q_inner[N] = {AUVMPC_R(100.0), AUVMPC_R(100.0), AUVMPC_R(100.0),
                                             AUVMPC_R(1000.0), AUVMPC_R(1000.0)};
    static const auvmpc_real_t r_inner[N] = {AUVMPC_R(1e-4), AUVMPC_R(1e-4), AUVMPC_R(1e-4), AUVMPC_R(1e-3),
                                             AUVMPC_R(1e-3)};
    int d;
    if (s == NULL) {
        return;
    }
    s->ts = AUVMPC_R(0.5);
    auvmpc_mpc_loop_common(&s->outer);
    auvmpc_mpc_loop_common(&s->inner);
    s->outer.mode = AUVMPC_PRED_RTI; /* right far from the reference too (docs/mpc.md) */
    for (d = 0; d < N; ++d) {
        s->outer.q[d] = q_outer[d];
        s->outer.r[d] = r_outer[d];
        s->outer.u_min[d] = -nu_max[d];
        s->outer.u_max[d] = nu_max[d];
        s->outer.du_max[d] = dnu_max[d];
        s->inner.q[d] = q_inner[d];
        s->inner.r[d] = r_inner[d];
        s->inner.u_min[d] = -tau_max[d];
        s->inner.u_max[d] = tau_max[d];
        s->inner.du_max[d] = dtau_max[d];
        s->inner.y_min[d] = -nur_max[d];
        s->inner.y_max[d] = nur_max[d];
    }
    s->inner.n_soft_steps = AUVMPC_SOFT_STEPS_MAX < AUVMPC_MPC_DEFAULT_SOFT_STEPS ? AUVMPC_SOFT_STEPS_MAX
                                                                                  : AUVMPC_MPC_DEFAULT_SOFT_STEPS;
    s->use_restoring = true;
    s->inner_disc = AUVMPC_DISC_TUSTIN; /* stable at every speed (docs/mpc.md) */
    s->outer_feedforward = true;
    s->current_persistence = 1;
    s->current_mean_window = 1;
    s->current_estimate_gain = 0;
    s->current_estimate_max = 1;
    s->warm_start = true;
    s->hold_max = AUVMPC_MPC_DEFAULT_HOLD;
    s->qp = auvmpc_qp_settings_default();
}

/* In [-AUVMPC_QP_INF, AUVMPC_QP_INF] and not NaN: a bound (possibly absent). */
static bool auvmpc_mpc_bound_ok(auvmpc_real_t v)
{
    return AUVMPC_ISFINITE(v) || (v == v && auvmpc_condense_absent(v));
}

static auvmpc_err_t auvmpc_mpc_loop_check(const auvmpc_loop_settings_t *ls, bool outer)
{
    int d;
    /* Non-finite values first: they are data errors whatever the rest says. */
    for (d = 0; d < N; ++d) {
        if (!AUVMPC_ISFINITE(ls->q[d]) || !AUVMPC_ISFINITE(ls->q_terminal[d]) || !AUVMPC_ISFINITE(ls->r[d]) ||
            !AUVMPC_ISFINITE(ls->du_max[d]) || !auvmpc_mpc_bound_ok(ls->u_min[d]) ||
            !auvmpc_mpc_bound_ok(ls->u_max[d]) || !auvmpc_mpc_bound_ok(ls->y_min[d]) ||
            !auvmpc_mpc_bound_ok(ls->y_max[d])) {
            return AUVMPC_ERR_NONFINITE;
        }
    }
    if (!AUVMPC_ISFINITE(ls->soft_l1) || !AUVMPC_ISFINITE(ls->soft_l2)) {
        return AUVMPC_ERR_NONFINITE;
    }
    if (ls->np < 1 || ls->np > AUVMPC_NP_MAX || ls->nc < 1 || ls->nc > AUVMPC_NC_MAX || ls->nc > ls->np) {
        return AUVMPC_ERR_DIMENSION;
    }
    if (ls->n_soft_steps < 0 || ls->n_soft_steps > AUVMPC_SOFT_STEPS_MAX) {
        return AUVMPC_ERR_DIMENSION;
    }
    if (ls->n_soft_steps > ls->np) {
        return AUVMPC_ERR_SETTING;
    }
    if (ls->mode != AUVMPC_PRED_PAPER && ls->mode != AUVMPC_PRED_LTV && !(outer && ls->mode == AUVMPC_PRED_RTI)) {
        return AUVMPC_ERR_SETTING;
    }
    for (d = 0; d < N; ++d) {
        if (!(ls->q[d] > 0) || ls->q_terminal[d] < 0 || !(ls->r[d] > 0)) {
            return AUVMPC_ERR_SETTING;
        }
        if (!(ls->du_max[d] > 0) || auvmpc_condense_absent(ls->du_max[d])) {
            return AUVMPC_ERR_SETTING;
        }
        if (ls->u_min[d] > ls->u_max[d] || ls->y_min[d] > ls->y_max[d]) {
            return AUVMPC_ERR_SETTING;
        }
    }
    if (!(ls->soft_l2 > 0) || ls->soft_l1 < 0 || (ls->n_soft_steps > 0 && !(ls->soft_l1 > 0))) {
        return AUVMPC_ERR_SETTING;
    }
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_settings_check(const auvmpc_settings_t *s)
{
    auvmpc_err_t err;
    if (s == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (!AUVMPC_ISFINITE(s->ts) || !AUVMPC_ISFINITE(s->qp.primal_tol) || !AUVMPC_ISFINITE(s->qp.dual_tol) ||
        !AUVMPC_ISFINITE(s->qp.pivot_tol) || !AUVMPC_ISFINITE(s->current_persistence) ||
        !AUVMPC_ISFINITE(s->current_estimate_gain) || !AUVMPC_ISFINITE(s->current_estimate_max)) {
        return AUVMPC_ERR_NONFINITE;
    }
    err = auvmpc_mpc_loop_check(&s->outer, true);
    if (err != AUVMPC_OK) {
        return err;
    }
    err = auvmpc_mpc_loop_check(&s->inner, false);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (!(s->ts > 0) || s->ts > AUVMPC_MPC_TS_MAX) {
        return AUVMPC_ERR_SETTING;
    }
    if (s->inner_disc != AUVMPC_DISC_EULER && s->inner_disc != AUVMPC_DISC_TUSTIN) {
        return AUVMPC_ERR_SETTING;
    }
    if (s->current_persistence < 0 || s->current_persistence > 1 || s->current_mean_window < 1 ||
        s->current_mean_window > AUVMPC_MPC_CURRENT_WINDOW_MAX) {
        return AUVMPC_ERR_SETTING;
    }
    if (s->current_estimate_gain < 0 || s->current_estimate_gain > 1 || !(s->current_estimate_max > 0) ||
        s->current_estimate_max > AUVMPC_MPC_CURRENT_EST_MAX) {
        return AUVMPC_ERR_SETTING;
    }
    if (s->hold_max < 0 || s->hold_max > AUVMPC_MPC_HOLD_MAX) {
        return AUVMPC_ERR_SETTING;
    }
    if (s->qp.max_iter < 0 || s->qp.primal_tol < 0 || s->qp.dual_tol < 0 || s->qp.pivot_tol < 0) {
        return AUVMPC_ERR_SETTING;
    }
    return AUVMPC_OK;
}

/* ------------------------------------------------------------- lifecycle */

static void auvmpc_mpc_build_cache(auvmpc_controller_t *ctl)
{
    auvmpc_real_t m[N * N];
    int d;
    auvmpc_model_m(&ctl->vehicle, m);
    for (d = 0; d < N; ++d) {
        ctl->cache.minv[d] = 1 / m[d * N + d];
    }
    auvmpc_mpc_soft_steps(ctl->settings.outer.np, ctl->settings.outer.n_soft_steps, ctl->cache.soft_steps_outer);
    auvmpc_mpc_soft_steps(ctl->settings.inner.np, ctl->settings.inner.n_soft_steps, ctl->cache.soft_steps_inner);
}

auvmpc_err_t auvmpc_controller_init(auvmpc_controller_t *ctl, const auvmpc_vehicle_t *vehicle,
                                    const auvmpc_settings_t *settings)
{
    auvmpc_err_t err;
    if (ctl == NULL || vehicle == NULL || settings == NULL) {
        return AUVMPC_ERR_NULL;
    }
    ctl->magic = 0;
    err = auvmpc_vehicle_check(vehicle);
    if (err != AUVMPC_OK) {
        return err;
    }
    err = auvmpc_settings_check(settings);
    if (err != AUVMPC_OK) {
        return err;
    }
    ctl->settings = *settings;
    ctl->vehicle = *vehicle;
    auvmpc_mpc_zero(ctl->nu_prev, N);
    auvmpc_mpc_zero(ctl->tau_prev, N);
    ctl->n_failed_outer = 0;
    ctl->n_failed_inner = 0;
    ctl->plan_valid = false;
    auvmpc_mpc_zero(ctl->current_mean, 3);
    ctl->n_current = 0;
    auvmpc_mpc_zero(ctl->current_est, 3);
    ctl->est_have = false;
    ctl->n_warm_outer = 0;
    ctl->n_warm_inner = 0;
    auvmpc_mpc_build_cache(ctl);
    {
        int k;
        for (k = 0; k < 2 * AUVMPC_NP_MAX; ++k) {
            ctl->scratch.ref_trig_at[k] = (auvmpc_real_t)NAN; /* no row computed yet */
        }
    }
    ctl->magic = AUVMPC_MPC_MAGIC;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_controller_set_settings(auvmpc_controller_t *ctl, const auvmpc_settings_t *settings)
{
    auvmpc_err_t err;
    if (ctl == NULL || settings == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (ctl->magic != AUVMPC_MPC_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    err = auvmpc_settings_check(settings);
    if (err != AUVMPC_OK) {
        return err;
    }
    ctl->settings = *settings;
    /* The QP structure may have changed: old active sets (and plans) mean nothing. */
    ctl->n_warm_outer = 0;
    ctl->n_warm_inner = 0;
    ctl->plan_valid = false;
    if (ctl->n_current > settings->current_mean_window) {
        ctl->n_current = settings->current_mean_window; /* the mean so far carries on */
    }
    auvmpc_mpc_build_cache(ctl);
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_controller_reset(auvmpc_controller_t *ctl, const auvmpc_real_t nu_prev[AUVMPC_NDOF],
                                     const auvmpc_real_t tau_prev[AUVMPC_NDOF])
{
    if (ctl == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (ctl->magic != AUVMPC_MPC_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    if ((nu_prev != NULL && !auvmpc_mpc_all_finite(nu_prev, N)) ||
        (tau_prev != NULL && !auvmpc_mpc_all_finite(tau_prev, N))) {
        return AUVMPC_ERR_NONFINITE;
    }
    if (nu_prev != NULL) {
        auvmpc_mpc_copy(ctl->nu_prev, nu_prev, N);
    } else {
        auvmpc_mpc_zero(ctl->nu_prev, N);
    }
    if (tau_prev != NULL) {
        auvmpc_mpc_copy(ctl->tau_prev, tau_prev, N);
    } else {
        auvmpc_mpc_zero(ctl->tau_prev, N);
    }
    ctl->n_failed_outer = 0;
    ctl->n_failed_inner = 0;
    ctl->plan_valid = false;
    auvmpc_mpc_zero(ctl->current_mean, 3);
    ctl->n_current = 0;
    auvmpc_mpc_zero(ctl->current_est, 3);
    ctl->est_have = false;
    ctl->n_warm_outer = 0;
    ctl->n_warm_inner = 0;
    return AUVMPC_OK;
}

/* ------------------------------------------------------------ input check */

static auvmpc_err_t auvmpc_mpc_check_input(const auvmpc_controller_t *ctl, const auvmpc_input_t *in)
{
    if (ctl == NULL || in == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (ctl->magic != AUVMPC_MPC_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    if (in->eta_ref == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (!auvmpc_mpc_all_finite(in->eta, N) || !auvmpc_mpc_all_finite(in->nu, N) ||
        (in->current_known && !auvmpc_mpc_all_finite(in->current_ned, 3)) ||
        !auvmpc_mpc_all_finite(in->eta_ref, N * ctl->settings.outer.np)) {
        return AUVMPC_ERR_NONFINITE;
    }
    return AUVMPC_OK;
}

/* ------------------------------------------------------------ outer loop */

/* Columns of J's structural nonzeros per row: J1 (rows 0-2, columns 0-2,
 * (2,1) is zero) and J2 = diag(1, 1/cos(theta)). */
static const int8_t auvmpc_mpc_j_first[N] = {0, 0, 0, 3, 4};
static const int8_t auvmpc_mpc_j_last[N] = {2, 2, 2, 3, 4};

/*
 * Outer prediction, step i = 0..np-1 (docs/mpc.md):
 *   eta(k+i+1) = eta(k+i) + Ts J_i (nu(k-1) + sum_{j <= min(i, nc-1)} dnu_j)
 * J_i = J(eta(k)) (paper) or J(eta_d(k+i)) (ltv, eta_d(k) := eta(k)).
 * Row block of Su: Gamma_{i+1} = Gamma_i + Ts J_i [diag(s) ... diag(s) 0 ...].
 * From output nc on the input is held: Gamma_i = Gamma_nc + Psi_i E with
 * Psi_{i+1} = Psi_i + Ts J_i diag(s), handed to the condensing's tail as
 * M_i = [I Psi_i].
 */
static void auvmpc_mpc_build_outer(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                   const auvmpc_real_t *ref_trig, auvmpc_qp_problem_t *prob,
                                   auvmpc_real_t *cost_const)
{
    const auvmpc_loop_settings_t *ls = &ctl->settings.outer;
    const auvmpc_real_t ts = ctl->settings.ts;
    const int nz = N * ls->nc;
    auvmpc_real_t gamma[N * N * AUVMPC_NC_MAX];
    auvmpc_real_t mtail[2 * N * N];
    auvmpc_real_t phi[N];
    auvmpc_real_t yref[N];
    auvmpc_real_t yref0[N];
    auvmpc_real_t q_last[N];
    auvmpc_real_t j[N * N];
    auvmpc_real_t nup_ff[N];
    auvmpc_condense_t cd;
    auvmpc_real_t psi_prev = in->eta[4];
    const bool ff = ctl->settings.outer_feedforward && ls->mode != AUVMPC_PRED_PAPER && ls->np > 1;
    int soft_k = 0;
    int i;
    int d;

    auvmpc_condense_begin(&cd, prob, ls->nc, auvmpc_mpc_has_slack(ls), ls->r, ls->du_max);
    auvmpc_mpc_zero(gamma, N * nz);
    auvmpc_mpc_zero(mtail, 2 * N * N);
    for (d = 0; d < N; ++d) {
        mtail[d * 2 * N + d] = 1;
    }
    auvmpc_mpc_copy(phi, in->eta, N);
    for (d = 0; d < N; ++d) {
        q_last[d] = ls->q[d] + ls->q_terminal[d];
    }
    for (i = 0; i < ls->np; ++i) {
        const bool tail = i >= ls->nc;
        const int blocks = tail ? ls->nc : i + 1;
        const bool soft = soft_k < ls->n_soft_steps && ctl->cache.soft_steps_outer[soft_k] == i + 1;
        const auvmpc_real_t *q = i == ls->np - 1 ? q_last : ls->q;
        const auvmpc_real_t *nup = ff && i > 0 ? nup_ff : ctl->nu_prev;
        int r;
        if (ls->mode != AUVMPC_PRED_PAPER && i > 0) {
            if (ref_trig != NULL) {
                /* j holds J(eta(k)) from i = 0: the attitude's entries only */
                auvmpc_model_j_sc_update(ref_trig + 4 * auvmpc_mpc_ref_index(ls->np, i), j);
            } else {
                auvmpc_model_j(auvmpc_mpc_ref_row(in, ls->np, i), j);
            }
        } else if (i == 0) {
            auvmpc_model_j(in->eta, j);
        }
        if (ff && i == 1) {
            /* Reference-velocity feedforward (settings.outer_feedforward,
             * docs/mpc.md): nup_ff = nu(k-1) - v_1, v_1 = J_1^-1 (eta_d(k+2)
             * - eta_d(k+1)) / Ts the reference's body velocity over step 1
             * (yaw difference wrapped; J1 is a rotation, J1^-1 = J1'). From
             * step 1 on the free response advances by Ts J_i nup_ff, and the
             * reference's own steps are left out of it and of yref below
             * (they telescope): together Ts J_i (nu(k-1) + w_i) against
             * eta_d(k+i+1), w_i = J_i^-1 (eta_d(k+i+1) - eta_d(k+i)) / Ts - v_1. */
            const auvmpc_real_t *r0 = in->eta_ref;
            const auvmpc_real_t *r1 = in->eta_ref + N;
            const auvmpc_real_t inv_ts = 1 / ts;
            int c;
            for (c = 0; c < 3; ++c) {
                nup_ff[c] = ctl->nu_prev[c] - (j[c] * (r1[0] - r0[0]) + j[N + c] * (r1[1] - r0[1]) +
                                               j[2 * N + c] * (r1[2] - r0[2])) * inv_ts;
            }
            nup_ff[3] = ctl->nu_prev[3] - (r1[3] - r0[3]) / j[3 * N + 3] * inv_ts;
            nup_ff[4] = ctl->nu_prev[4] - auvmpc_wrap_pi(r1[4] - r0[4]) / j[4 * N + 4] * inv_ts;
        }
        /* J's structural nonzeros only (J1 3 x 3 without its (2,1) zero, J2
         * diagonal), row by row: the skipped entries added nothing. */
        if (tail) {
            /* Written out for the tail (Psi += Ts J diag(s)), the same sums. */
            const auvmpc_real_t *du = ls->du_max;
#define AUVMPC_OUTER_J1_ROW(r, with1)                         \
    do {                                                      \
        const auvmpc_real_t t0 = ts * j[(r) * N];             \
        const auvmpc_real_t t2 = ts * j[(r) * N + 2];         \
        auvmpc_real_t *ps = mtail + (r) * 2 * N + N;          \
        auvmpc_real_t acc = t0 * nup[0];                      \
        ps[0] += t0 * du[0];                                  \
        if (with1) {                                          \
            const auvmpc_real_t t1 = ts * j[(r) * N + 1];     \
            acc += t1 * nup[1];                               \
            ps[1] += t1 * du[1];                              \
        }                                                     \
        acc += t2 * nup[2];                                   \
        ps[2] += t2 * du[2];                                  \
        phi[r] += acc;                                        \
    } while (0)
            AUVMPC_OUTER_J1_ROW(0, 1);
            AUVMPC_OUTER_J1_ROW(1, 1);
            AUVMPC_OUTER_J1_ROW(2, 0); /* J1's (2,1) is zero */
#undef AUVMPC_OUTER_J1_ROW
            {
                const auvmpc_real_t t3 = ts * j[3 * N + 3];
                const auvmpc_real_t t4 = ts * j[4 * N + 4];
                phi[3] += t3 * nup[3];
                mtail[3 * 2 * N + N + 3] += t3 * du[3];
                phi[4] += t4 * nup[4];
                mtail[4 * 2 * N + N + 4] += t4 * du[4];
            }
        }
        for (r = 0; r < (tail ? 0 : N); ++r) {
            auvmpc_real_t acc = 0;
            int c;
            for (c = auvmpc_mpc_j_first[r]; c <= auvmpc_mpc_j_last[r]; ++c) {
                const auvmpc_real_t tj = ts * j[r * N + c];
                const auvmpc_real_t tjs = tj * ls->du_max[c];
                int b;
                if (r == 2 && c == 1) {
                    continue;
                }
                acc += tj * nup[c];
                if (tail) {
                    mtail[r * 2 * N + N + c] += tjs;
                } else {
                    for (b = 0; b < blocks; ++b) {
                        gamma[r * nz + b * N + c] += tjs;
                    }
                }
            }
            phi[r] += acc;
        }
        /* Reference with its yaw unwrapped against the previous one, starting
         * from the measured yaw, so that yaw errors are wrapped. With the
         * feedforward the free response leaves out the reference's steps
         * (eta_d(k+i+1) - eta_d(k+i), i >= 1), which telescope: the error of
         * output i+1 is phi - eta_d(k+1), the reference row 0 for every
         * output (yref kept from i = 0). */
        if (!ff || i == 0 || ls->n_soft_steps > 0) {
            const auvmpc_real_t *row = in->eta_ref + i * N;
            yref[0] = row[0];
            yref[1] = row[1];
            yref[2] = row[2];
            yref[3] = row[3];
            yref[4] = psi_prev + auvmpc_wrap_pi(row[4] - psi_prev);
            psi_prev = yref[4];
            if (i == 0) {
                auvmpc_mpc_copy(yref0, yref, N);
            }
        }
        if (tail) {
            auvmpc_condense_tail_add_output_unit(&cd, mtail, phi, ff ? yref0 : yref, q);
        } else {
            auvmpc_condense_add_output_jblocks(&cd, gamma, phi, ff ? yref0 : yref, q);
        }
        if (soft) {
            /* The soft bounds are on the pose itself: the reference's steps back in. */
            auvmpc_real_t pose[N];
            for (d = 0; d < N; ++d) {
                pose[d] = ff ? phi[d] + (yref[d] - yref0[d]) : phi[d];
            }
            if (tail) {
                auvmpc_condense_tail_add_soft_rows(&cd, gamma, mtail, pose, ls->y_min, ls->y_max);
            } else {
                auvmpc_condense_add_soft_rows(&cd, gamma, pose, ls->y_min, ls->y_max);
            }
            soft_k += 1;
        }
    }
    if (ls->np > ls->nc) {
        auvmpc_condense_tail_finish_unit(&cd, gamma);
    }
    auvmpc_condense_add_amplitude_rows(&cd, ctl->nu_prev, ls->u_min, ls->u_max, ls->du_max);
    auvmpc_condense_finish(&cd, ls->soft_l1, ls->soft_l2);
    *cost_const = cd.cost_const;
}

/* ------------------------------------------------------------ inner loop */

/* auvmpc_mpc_inner_model for Euler, the same values entry by entry: C(v)
 * (eqs. 6, 7) and D(v) written out as auvmpc_model_c and auvmpc_model_d
 * give them, so that K = M^-1 (C + D) has its 13 structural nonzeros only
 * (the zeros of A stay zeros). */
static void auvmpc_mpc_inner_model_euler(const auvmpc_controller_t *ctl, const auvmpc_real_t v[N],
                                         auvmpc_real_t a[N * N], auvmpc_real_t bm[N * N], bool zeros,
                                         auvmpc_real_t h)
{
    const auvmpc_vehicle_t *vh = &ctl->vehicle;
    const auvmpc_real_t ts = ctl->settings.ts;
    auvmpc_real_t cp[4];
    auvmpc_real_t c03, c04, c14, c23;
    auvmpc_real_t hm[N];
    auvmpc_model_c_couplings(vh, v, cp);
    c03 = cp[0];
    c04 = cp[1];
    c14 = cp[2];
    c23 = cp[3];
    hm[0] = h * ctl->cache.minv[0];
    hm[1] = h * ctl->cache.minv[1];
    hm[2] = h * ctl->cache.minv[2];
    hm[3] = h * ctl->cache.minv[3];
    hm[4] = h * ctl->cache.minv[4];
    /* The constant entries (B's zeros and diagonal, A's zeros) only when
     * the arrays are new: along a prediction they keep them. */
    if (zeros) {
        bm[0] = ts * ctl->cache.minv[0];
        bm[1] = 0;
        bm[2] = 0;
        bm[3] = 0;
        bm[4] = 0;
        bm[5] = 0;
        bm[6] = ts * ctl->cache.minv[1];
        bm[7] = 0;
        bm[8] = 0;
        bm[9] = 0;
        bm[10] = 0;
        bm[11] = 0;
        bm[12] = ts * ctl->cache.minv[2];
        bm[13] = 0;
        bm[14] = 0;
        bm[15] = 0;
        bm[16] = 0;
        bm[17] = 0;
        bm[18] = ts * ctl->cache.minv[3];
        bm[19] = 0;
        bm[20] = 0;
        bm[21] = 0;
        bm[22] = 0;
        bm[23] = 0;
        bm[24] = ts * ctl->cache.minv[4];
        a[0 * N + 1] = 0;
        a[0 * N + 2] = 0;
        a[1 * N + 0] = 0;
        a[1 * N + 2] = 0;
        a[1 * N + 3] = 0;
        a[2 * N + 0] = 0;
        a[2 * N + 1] = 0;
        a[2 * N + 4] = 0;
        a[3 * N + 1] = 0;
        a[3 * N + 4] = 0;
        a[4 * N + 2] = 0;
        a[4 * N + 3] = 0;
    }
    a[0 * N + 3] = -(hm[0] * c03);
    a[0 * N + 4] = -(hm[0] * c04);
    a[1 * N + 4] = -(hm[1] * c14);
    a[2 * N + 3] = -(hm[2] * c23);
    a[3 * N + 0] = -(hm[3] * -c03);
    a[3 * N + 2] = -(hm[3] * -c23);
    a[4 * N + 0] = -(hm[4] * -c04);
    a[4 * N + 1] = -(hm[4] * -c14);
    /* The diagonal, DOF by DOF: 1 - Ts M^-1 D(v) */
#define AUVMPC_EULER_DIAG(r)                                                          \
    do {                                                                              \
        const auvmpc_real_t d = vh->d_lin[r] + vh->d_quad[r] * AUVMPC_FABSR(v[r]);   \
        const auvmpc_real_t hk = hm[r] * d;                                           \
        a[(r) * N + (r)] = -hk;                                                       \
        a[(r) * N + (r)] += 1;                                                        \
    } while (0)
    AUVMPC_EULER_DIAG(0);
    AUVMPC_EULER_DIAG(1);
    AUVMPC_EULER_DIAG(2);
    AUVMPC_EULER_DIAG(3);
    AUVMPC_EULER_DIAG(4);
#undef AUVMPC_EULER_DIAG
}

/* The trapezoidal model's P = I + Ts/2 K factorised along its couplings
 * (C couples surge with pitch and yaw rate, sway with yaw rate, heave with
 * pitch rate: a tree, so eliminating sway, heave, pitch rate, yaw rate, then
 * surge fills nothing in): what auvmpc_mpc_tustin_solve needs. */
typedef struct {
    auvmpc_real_t l41, l32, l03, l04;  /* multipliers */
    auvmpc_real_t p30, p40, p14, p23;  /* the couplings left in U */
    auvmpc_real_t i00, i11, i22, i33, i44; /* inverse pivots (every pivot >= 1, see below) */
} auvmpc_mpc_tustin_lu_t;

/* mat <- P^-1 mat for the 5 x ncol matrix mat (leading dimension ld): per
 * column 8 multiply-adds and 5 multiplies. */
static void auvmpc_mpc_tustin_solve(const auvmpc_mpc_tustin_lu_t *lu, auvmpc_real_t *mat, int ld, int ncol)
{
    /* The factor in locals: mat's stores cannot then force reloads. */
    const auvmpc_real_t l41 = lu->l41, l32 = lu->l32, l03 = lu->l03, l04 = lu->l04;
    const auvmpc_real_t p30 = lu->p30, p40 = lu->p40, p14 = lu->p14, p23 = lu->p23;
    const auvmpc_real_t i00 = lu->i00, i11 = lu->i11, i22 = lu->i22, i33 = lu->i33, i44 = lu->i44;
    auvmpc_real_t *m0 = mat;
    auvmpc_real_t *m1 = mat + ld;
    auvmpc_real_t *m2 = mat + 2 * ld;
    auvmpc_real_t *m3 = mat + 3 * ld;
    auvmpc_real_t *m4 = mat + 4 * ld;
    int col;
    for (col = 0; col < ncol; ++col) {
        const auvmpc_real_t w1 = m1[col];
        const auvmpc_real_t w2 = m2[col];
        const auvmpc_real_t w4 = m4[col] - l41 * w1;
        const auvmpc_real_t w3 = m3[col] - l32 * w2;
        const auvmpc_real_t y0 = (m0[col] - l03 * w3 - l04 * w4) * i00;
        const auvmpc_real_t y3 = (w3 - p30 * y0) * i33;
        const auvmpc_real_t y4 = (w4 - p40 * y0) * i44;
        m0[col] = y0;
        m1[col] = (w1 - p14 * y4) * i11;
        m2[col] = (w2 - p23 * y3) * i22;
        m3[col] = y3;
        m4[col] = y4;
    }
}

/* The inner model over one sample, linearised at the velocity v:
 * nu_r(k+1) = A nu_r(k) + B (tau(k) - g), K = M^-1 (C(v) + D(v)).
 * Euler: A = I - Ts K, B = Ts M^-1 (a, bm). Tustin: A = P^-1 (I - Ts/2 K),
 * B = P^-1 Ts M^-1 with P = I + Ts/2 K, kept factorised: a and bm get the
 * numerators I - Ts/2 K and Ts M^-1 (Euler's pattern), *lu the factor of P,
 * and the callers apply P^-1 after a and bm. P needs no pivoting: M^1/2 P
 * M^-1/2 = I + Ts/2 M^-1/2 (C + D) M^-1/2 has the symmetric part
 * I + Ts/2 M^-1/2 D M^-1/2 >= I (C is skew-symmetric, D >= 0), so every pivot
 * of the elimination, in any order, is at least 1. */
static void auvmpc_mpc_inner_model(const auvmpc_controller_t *ctl, const auvmpc_real_t v[N], auvmpc_real_t a[N * N],
                                   auvmpc_real_t bm[N * N], auvmpc_mpc_tustin_lu_t *lu, bool first)
{
    auvmpc_real_t p11, p22, p33, p44, p00;
    auvmpc_real_t p03, p04, p32, p41;
    const bool tustin = ctl->settings.inner_disc == AUVMPC_DISC_TUSTIN;
    /* Euler's pattern, I - h K, rewritten on every call in its varying
     * entries and on the first in the rest (zeros, Ts M^-1): h = Ts gives
     * Euler's A, h = Ts/2 the trapezoidal numerator I - Ts/2 K, and then
     * P = I + Ts/2 K = 2 I - a. */
    auvmpc_mpc_inner_model_euler(ctl, v, a, bm, first, tustin ? ctl->settings.ts * AUVMPC_R(0.5) : ctl->settings.ts);
    if (!tustin) {
        return;
    }
    p00 = 2 - a[0];
    p11 = 2 - a[6];
    p22 = 2 - a[12];
    p33 = 2 - a[18];
    p44 = 2 - a[24];
    p03 = -a[3];
    p04 = -a[4];
    lu->p14 = -a[9];
    lu->p23 = -a[13];
    lu->p30 = -a[15];
    p32 = -a[17];
    lu->p40 = -a[20];
    p41 = -a[21];
    lu->i11 = 1 / p11;
    lu->i22 = 1 / p22;
    lu->l41 = p41 * lu->i11;
    lu->l32 = p32 * lu->i22;
    p44 -= lu->l41 * lu->p14;
    p33 -= lu->l32 * lu->p23;
    lu->i33 = 1 / p33;
    lu->i44 = 1 / p44;
    lu->l03 = p03 * lu->i33;
    lu->l04 = p04 * lu->i44;
    p00 -= lu->l03 * lu->p30 + lu->l04 * lu->p40;
    lu->i00 = 1 / p00;
}

/* mat <- A mat for the 5 x ncol matrix mat (leading dimension ld), in place
 * column by column, for an A of auvmpc_mpc_inner_model_euler's pattern (Euler's
 * A, or the trapezoidal model's numerator I - Ts/2 K): only its 13 structural
 * nonzeros. */
static void auvmpc_mpc_left_mul_a_euler(const auvmpc_real_t a[N * N], auvmpc_real_t *mat, int ld, int ncol)
{
    const auvmpc_real_t a00 = a[0], a03 = a[3], a04 = a[4];
    const auvmpc_real_t a11 = a[6], a14 = a[9];
    const auvmpc_real_t a22 = a[12], a23 = a[13];
    const auvmpc_real_t a30 = a[15], a32 = a[17], a33 = a[18];
    const auvmpc_real_t a40 = a[20], a41 = a[21], a44 = a[24];
    auvmpc_real_t *m0 = mat;
    auvmpc_real_t *m1 = mat + ld;
    auvmpc_real_t *m2 = mat + 2 * ld;
    auvmpc_real_t *m3 = mat + 3 * ld;
    auvmpc_real_t *m4 = mat + 4 * ld;
    int col;
    for (col = 0; col < ncol; ++col) {
        const auvmpc_real_t x0 = m0[col];
        const auvmpc_real_t x1 = m1[col];
        const auvmpc_real_t x2 = m2[col];
        const auvmpc_real_t x3 = m3[col];
        const auvmpc_real_t x4 = m4[col];
        m0[col] = a00 * x0 + a03 * x3 + a04 * x4;
        m1[col] = a11 * x1 + a14 * x4;
        m2[col] = a22 * x2 + a23 * x3;
        m3[col] = a30 * x0 + a32 * x2 + a33 * x3;
        m4[col] = a40 * x0 + a41 * x1 + a44 * x4;
    }
}

/* The trapezoidal model's tail step in one pass: mat <- P^-1 (N mat + [0
 * diag(bs)]) for the 5 x 2N basis [Phi Psi] (leading dimension 2N), N the
 * numerator I - Ts/2 K (auvmpc_mpc_left_mul_a_euler's 13 nonzeros) and bs
 * the diagonal of Ts M^-1 diag(du_max): the same operations, in the same
 * order, as left_mul_a_euler, the diagonal add and auvmpc_mpc_tustin_solve
 * one after the other, each column loaded and stored once. */
static void auvmpc_mpc_tustin_tail_step(const auvmpc_real_t a[N * N], const auvmpc_mpc_tustin_lu_t *lu,
                                        const auvmpc_real_t bs[N], auvmpc_real_t *mat)
{
    const auvmpc_real_t a00 = a[0], a03 = a[3], a04 = a[4];
    const auvmpc_real_t a11 = a[6], a14 = a[9];
    const auvmpc_real_t a22 = a[12], a23 = a[13];
    const auvmpc_real_t a30 = a[15], a32 = a[17], a33 = a[18];
    const auvmpc_real_t a40 = a[20], a41 = a[21], a44 = a[24];
    const auvmpc_real_t l41 = lu->l41, l32 = lu->l32, l03 = lu->l03, l04 = lu->l04;
    const auvmpc_real_t p30 = lu->p30, p40 = lu->p40, p14 = lu->p14, p23 = lu->p23;
    const auvmpc_real_t i00 = lu->i00, i11 = lu->i11, i22 = lu->i22, i33 = lu->i33, i44 = lu->i44;
    auvmpc_real_t *m0 = mat;
    auvmpc_real_t *m1 = mat + 2 * N;
    auvmpc_real_t *m2 = mat + 4 * N;
    auvmpc_real_t *m3 = mat + 6 * N;
    auvmpc_real_t *m4 = mat + 8 * N;
    int col;
    for (col = 0; col < 2 * N; ++col) {
        const auvmpc_real_t x0 = m0[col];
        const auvmpc_real_t x1 = m1[col];
        const auvmpc_real_t x2 = m2[col];
        const auvmpc_real_t x3 = m3[col];
        const auvmpc_real_t x4 = m4[col];
        auvmpc_real_t v0 = a00 * x0 + a03 * x3 + a04 * x4;
        auvmpc_real_t v1 = a11 * x1 + a14 * x4;
        auvmpc_real_t v2 = a22 * x2 + a23 * x3;
        auvmpc_real_t v3 = a30 * x0 + a32 * x2 + a33 * x3;
        auvmpc_real_t v4 = a40 * x0 + a41 * x1 + a44 * x4;
        if (col >= N) {
            switch (col - N) {
            case 0: v0 += bs[0]; break;
            case 1: v1 += bs[1]; break;
            case 2: v2 += bs[2]; break;
            case 3: v3 += bs[3]; break;
            default: v4 += bs[4]; break;
            }
        }
        {
            const auvmpc_real_t w4 = v4 - l41 * v1;
            const auvmpc_real_t w3 = v3 - l32 * v2;
            const auvmpc_real_t y0 = (v0 - l03 * w3 - l04 * w4) * i00;
            const auvmpc_real_t y3 = (w3 - p30 * y0) * i33;
            const auvmpc_real_t y4 = (w4 - p40 * y0) * i44;
            m0[col] = y0;
            m1[col] = (v1 - p14 * y4) * i11;
            m2[col] = (v2 - p23 * y3) * i22;
            m3[col] = y3;
            m4[col] = y4;
        }
    }
}

/* auvmpc_mpc_current_at (the NED current cur, NULL: none) at the reference
 * row of step i, from its sines when given; and g there (the restoring term on). */
static void auvmpc_mpc_current_at_ref(const auvmpc_real_t *cur, const auvmpc_input_t *in,
                                      const auvmpc_real_t *ref_trig, int np_outer, int i, auvmpc_real_t *nu_c)
{
    if (cur != NULL && ref_trig != NULL) {
        auvmpc_model_current_body_sc(ref_trig + 4 * auvmpc_mpc_ref_index(np_outer, i), cur, nu_c);
    } else if (cur != NULL) {
        auvmpc_model_current_body(auvmpc_mpc_ref_row(in, np_outer, i), cur, nu_c);
    } else {
        auvmpc_mpc_zero(nu_c, N);
    }
}

static void auvmpc_mpc_g_at_ref(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                const auvmpc_real_t *ref_trig, int np_outer, int i, auvmpc_real_t g[N])
{
    if (ref_trig != NULL) {
        /* auvmpc_model_g: [0 0 0 w_gml sin(theta) 0] */
        g[0] = 0;
        g[1] = 0;
        g[2] = 0;
        g[3] = ctl->vehicle.w_gml * ref_trig[4 * auvmpc_mpc_ref_index(np_outer, i)];
        g[4] = 0;
    } else {
        auvmpc_model_g(&ctl->vehicle, auvmpc_mpc_ref_row(in, np_outer, i), g);
    }
}

/* nu_c at attitude eta of the NED current cur (NULL: none, zero). */
static void auvmpc_mpc_current_at(const auvmpc_real_t *cur, const auvmpc_real_t *eta, auvmpc_real_t *nu_c)
{
    if (cur != NULL) {
        auvmpc_model_current_body(eta, cur, nu_c);
    } else {
        auvmpc_mpc_zero(nu_c, N);
    }
}

/* The running mean of the told currents with this sample's in: what
 * ctl->current_mean and ctl->n_current become when the step is committed.
 * The first sample of a window sets the mean to that current exactly. */
static void auvmpc_mpc_current_mean_next(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                         auvmpc_real_t mean[3], int *n)
{
    int d;
    auvmpc_mpc_copy(mean, ctl->current_mean, 3);
    *n = ctl->n_current;
    if (!in->current_known) {
        return;
    }
    if (*n < ctl->settings.current_mean_window) {
        *n += 1;
    }
    for (d = 0; d < 3; ++d) {
        mean[d] = *n == 1 ? in->current_ned[d] : mean[d] + (in->current_ned[d] - mean[d]) / (auvmpc_real_t)*n;
    }
}

/* Body -> NED for a linear velocity: J1(eta) v, the transpose of
 * auvmpc_model_current_body. */
static void auvmpc_mpc_body_to_ned(const auvmpc_real_t eta[N], const auvmpc_real_t v[3], auvmpc_real_t ned[3])
{
    const auvmpc_real_t st = AUVMPC_SIN(eta[3]);
    const auvmpc_real_t ct = AUVMPC_COS(eta[3]);
    const auvmpc_real_t sp = AUVMPC_SIN(eta[4]);
    const auvmpc_real_t cp = AUVMPC_COS(eta[4]);
    const auvmpc_real_t level = ct * v[0] + st * v[2];
    ned[0] = cp * level - sp * v[1];
    ned[1] = sp * level + cp * v[1];
    ned[2] = -st * v[0] + ct * v[2];
}

/* The current this step's inner loop uses, in est (NED), and whether it is
 * an estimate (true) rather than the told current or none. Told: the told
 * current (which the estimate then carries on from). Not told, gain > 0:
 * the last estimate moved by gain times the current that explains the
 * measured surge, sway and heave's departure from last step's one-step
 * prediction, e = nu - nu_r,pred - J1' c_est ~ (I - A_0) J1' (c - c_est),
 * axis by axis (A_0's linear block is diagonal with Euler, nearly so with
 * Tustin), each component bounded by current_estimate_max. */
static bool auvmpc_mpc_current_estimate_next(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                             auvmpc_real_t est[3])
{
    const auvmpc_real_t gain = ctl->settings.current_estimate_gain;
    const auvmpc_real_t cap = ctl->settings.current_estimate_max;
    auvmpc_real_t nuc[N];
    auvmpc_real_t delta[3];
    auvmpc_real_t step[3];
    int d;
    if (in->current_known) {
        auvmpc_mpc_copy(est, in->current_ned, 3);
        return false;
    }
    if (!(gain > 0)) {
        auvmpc_mpc_zero(est, 3); /* what the inner loop then assumes */
        return false;
    }
    auvmpc_mpc_copy(est, ctl->current_est, 3);
    if (!ctl->est_have) {
        return true;
    }
    auvmpc_model_current_body(in->eta, est, nuc);
    for (d = 0; d < 3; ++d) {
        const auvmpc_real_t den = ctl->est.den[d];
        delta[d] = den > AUVMPC_EPS ? (in->nu[d] - ctl->est.phi[d] - nuc[d]) / den : 0;
    }
    auvmpc_mpc_body_to_ned(in->eta, delta, step);
    for (d = 0; d < 3; ++d) {
        est[d] = auvmpc_mpc_clamp(est[d] + gain * step[d], -cap, cap);
    }
    return true;
}

/*
 * Inner prediction, step i = 0..np-1 (docs/mpc.md):
 *   nu_r(k+i+1) = A_i nu_r(k+i) + B_i (tau(k-1) + sum_{j <= min(i,nc-1)} dtau_j - g_i)
 * A_i at the measured nu_r (paper, and ltv at i = 0) or at the planned
 * velocity nu_d(k+i) - nu_c (ltv). Gamma_{i+1} = A_i Gamma_i + B_i [diag(s) .. 0]
 * (A_i, B_i from auvmpc_mpc_inner_model). From output nc on the input is
 * held: Gamma_i = Phi_i Gamma_nc + Psi_i E, M_i = [Phi_i Psi_i] <- A_i M_i +
 * [0 B_i diag(s)] from M_nc = [I 0], handed to the condensing's tail.
 */
static void auvmpc_mpc_build_inner(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                   const auvmpc_real_t nu_cmd[N], const auvmpc_real_t *nu_plan,
                                   const auvmpc_real_t *cur, const auvmpc_real_t current_mean[3],
                                   bool allow_forecast, const auvmpc_real_t *ref_trig,
                                   auvmpc_real_t *gamma, auvmpc_real_t *mtail, auvmpc_qp_problem_t *prob,
                                   auvmpc_real_t *cost_const)
{
    const auvmpc_loop_settings_t *ls = &ctl->settings.inner;
    const int np_outer = ctl->settings.outer.np;
    const int nc_outer = ctl->settings.outer.nc;
    const bool ltv = ls->mode == AUVMPC_PRED_LTV;
    const auvmpc_real_t rho = ctl->settings.current_persistence;
    const bool forecast = allow_forecast && ltv && cur != NULL && rho < 1;
    auvmpc_real_t dev_ned[3];
    auvmpc_real_t dev[N];
    auvmpc_real_t decay = 1; /* rho^j */
    const int nz = N * ls->nc;
    const bool euler = ctl->settings.inner_disc != AUVMPC_DISC_TUSTIN;
    auvmpc_real_t phi[N];
    auvmpc_real_t tmp[N];
    auvmpc_real_t nu_c[N];
    auvmpc_real_t nu_r0[N];
    auvmpc_real_t target[N];
    auvmpc_real_t q_last[N];
    auvmpc_real_t a[N * N];
    auvmpc_real_t bm[N * N];
    auvmpc_mpc_tustin_lu_t lu;
    auvmpc_real_t g[N];
    auvmpc_real_t held[N];
    auvmpc_condense_t cd;
    int soft_k = 0;
    int i;
    int d;

    auvmpc_condense_begin(&cd, prob, ls->nc, auvmpc_mpc_has_slack(ls), ls->r, ls->du_max);
    auvmpc_mpc_zero(gamma, N * nz);
    auvmpc_mpc_zero(mtail, 2 * N * N);
    for (d = 0; d < N; ++d) {
        mtail[d * 2 * N + d] = 1;
    }
    auvmpc_mpc_current_at(cur, in->eta, nu_c);
    for (d = 0; d < 3; ++d) {
        dev_ned[d] = forecast ? cur[d] - current_mean[d] : 0;
    }
    for (d = 0; d < N; ++d) {
        nu_r0[d] = in->nu[d] - nu_c[d];
        target[d] = nu_cmd[d] - nu_c[d]; /* paper: nu_d - nu_c held over the horizon */
        q_last[d] = ls->q[d] + ls->q_terminal[d];
    }
    auvmpc_mpc_copy(phi, nu_r0, N);
    auvmpc_mpc_inner_model(ctl, nu_r0, a, bm, &lu, true); /* step 0, and every step in paper mode */
    if (ctl->settings.use_restoring) {
        auvmpc_model_g(&ctl->vehicle, in->eta, g);
    } else {
        auvmpc_mpc_zero(g, N);
    }
    for (i = 0; i < ls->np; ++i) {
        const bool tail = i >= ls->nc;
        const int blocks = tail ? ls->nc : i + 1;
        int col;
        if (ltv && i > 0) {
            /* Linearise at the velocity planned for k+i, which is also the
             * target of output i (set at the end of the previous pass). */
            auvmpc_mpc_inner_model(ctl, target, a, bm, &lu, false);
            if (ctl->settings.use_restoring) {
                auvmpc_mpc_g_at_ref(ctl, in, ref_trig, np_outer, i, g);
            }
        }
        /* phi <- A phi + B (tau(k-1) - g) */
        for (d = 0; d < N; ++d) {
            held[d] = ctl->tau_prev[d] - g[d];
        }
        for (d = 0; d < N; ++d) {
            const auvmpc_real_t *bd = bm + d * N;
            const auvmpc_real_t *ad = a + d * N;
            const auvmpc_real_t forcing =
                bd[0] * held[0] + bd[1] * held[1] + bd[2] * held[2] + bd[3] * held[3] + bd[4] * held[4];
            tmp[d] = forcing + ad[0] * phi[0] + ad[1] * phi[1] + ad[2] * phi[2] + ad[3] * phi[3] + ad[4] * phi[4];
        }
        if (!euler) {
            auvmpc_mpc_tustin_solve(&lu, tmp, 1, 1);
        }
        auvmpc_mpc_copy(phi, tmp, N);
        /* Gamma <- A Gamma + B [diag(s) .. 0] up to output nc; then
         * [Phi Psi] <- A [Phi Psi] + [0 B diag(s)] (the held input). */
        if (tail && !euler) {
            auvmpc_real_t bs[N];
            for (d = 0; d < N; ++d) {
                bs[d] = bm[d * N + d] * ls->du_max[d];
            }
            auvmpc_mpc_tustin_tail_step(a, &lu, bs, mtail);
        } else if (tail) {
            auvmpc_mpc_left_mul_a_euler(a, mtail, 2 * N, 2 * N);
            {
                /* B's numerator Ts M^-1 (B itself with Euler) is diagonal:
                 * Psi's diagonal only */
                const auvmpc_real_t *du = ls->du_max;
                mtail[0 * 2 * N + N + 0] += bm[0 * N + 0] * du[0];
                mtail[1 * 2 * N + N + 1] += bm[1 * N + 1] * du[1];
                mtail[2 * 2 * N + N + 2] += bm[2 * N + 2] * du[2];
                mtail[3 * 2 * N + N + 3] += bm[3 * N + 3] * du[3];
                mtail[4 * 2 * N + N + 4] += bm[4 * N + 4] * du[4];
            }
        } else {
            auvmpc_mpc_left_mul_a_euler(a, gamma, nz, N * blocks);
            for (d = 0; d < N; ++d) {
                int k;
                for (k = 0; k < N; ++k) {
                    const auvmpc_real_t bs = bm[d * N + k] * ls->du_max[k];
                    if (bs == 0) {
                        continue; /* B's numerator Ts M^-1 is diagonal */
                    }
                    for (col = 0; col < blocks; ++col) {
                        gamma[d * nz + col * N + k] += bs;
                    }
                }
            }
            if (!euler) {
                auvmpc_mpc_tustin_solve(&lu, gamma, nz, N * blocks);
            }
        }
        if (ltv) {
            /* Target of output i+1: the outer plan for k+i (held beyond the
             * outer control horizon), relative to the current seen at the
             * reference attitude of k+i+1. */
            const int row = i < nc_outer ? i : nc_outer - 1;
            const auvmpc_real_t *plan = nu_plan != NULL ? nu_plan + row * N : nu_cmd;
            auvmpc_mpc_current_at_ref(cur, in, ref_trig, np_outer, i + 1, nu_c);
            if (forecast) {
                /* Current of step i+1: mean + rho^(i+1) dev, i.e. nu_c less
                 * w dev with w = 1 - rho^(i+1). The ground velocity is
                 * continuous, so nu_r jumps by the forecast's change. */
                const auvmpc_real_t w_prev = 1 - decay;
                auvmpc_real_t w;
                decay *= rho;
                w = 1 - decay;
                auvmpc_mpc_current_at_ref(dev_ned, in, ref_trig, np_outer, i + 1, dev);
                for (d = 0; d < N; ++d) {
                    nu_c[d] -= w * dev[d];
                    phi[d] += (w - w_prev) * dev[d];
                }
            }
            for (d = 0; d < N; ++d) {
                target[d] = plan[d] - nu_c[d];
            }
        }
        if (tail) {
            auvmpc_condense_tail_add_output(&cd, mtail, phi, target, i == ls->np - 1 ? q_last : ls->q);
        } else {
            auvmpc_condense_add_output(&cd, gamma, phi, target, i == ls->np - 1 ? q_last : ls->q);
        }
        if (soft_k < ls->n_soft_steps && ctl->cache.soft_steps_inner[soft_k] == i + 1) {
            if (tail) {
                auvmpc_condense_tail_add_soft_rows(&cd, gamma, mtail, phi, ls->y_min, ls->y_max);
            } else {
                auvmpc_condense_add_soft_rows(&cd, gamma, phi, ls->y_min, ls->y_max);
            }
            soft_k += 1;
        }
    }
    if (ls->np > ls->nc) {
        auvmpc_condense_tail_finish(&cd, gamma);
    }
    auvmpc_condense_add_amplitude_rows(&cd, ctl->tau_prev, ls->u_min, ls->u_max, ls->du_max);
    auvmpc_condense_finish(&cd, ls->soft_l1, ls->soft_l2);
    *cost_const = cd.cost_const;
}

/* ---------------------------------------------------------------- public */

auvmpc_err_t auvmpc_outer_build_qp(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                   auvmpc_qp_problem_t *prob)
{
    auvmpc_real_t cost_const;
    auvmpc_err_t err = auvmpc_mpc_check_input(ctl, in);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (prob == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (ctl->settings.outer.mode == AUVMPC_PRED_RTI) {
        auvmpc_real_t trig[4 * AUVMPC_NP_MAX];
        auvmpc_mpc_rollout_trig(ctl, in, trig);
        auvmpc_mpc_build_outer(ctl, in, trig, prob, &cost_const);
    } else {
        auvmpc_mpc_build_outer(ctl, in, NULL, prob, &cost_const);
    }
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_inner_build_qp(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                   const auvmpc_real_t nu_cmd[AUVMPC_NDOF], const auvmpc_real_t *nu_plan,
                                   auvmpc_qp_problem_t *prob)
{
    auvmpc_real_t cost_const;
    auvmpc_err_t err = auvmpc_mpc_check_input(ctl, in);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (prob == NULL || nu_cmd == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (!auvmpc_mpc_all_finite(nu_cmd, N) ||
        (nu_plan != NULL && !auvmpc_mpc_all_finite(nu_plan, N * ctl->settings.outer.nc))) {
        return AUVMPC_ERR_NONFINITE;
    }
    {
        auvmpc_real_t mean[3];
        auvmpc_real_t est[3];
        int n_mean;
        const bool estimated = auvmpc_mpc_current_estimate_next(ctl, in, est);
        auvmpc_mpc_current_mean_next(ctl, in, mean, &n_mean);
        auvmpc_real_t gamma[N * N * AUVMPC_NC_MAX];
        auvmpc_real_t mtail[2 * N * N];
        auvmpc_real_t trig[4 * AUVMPC_NP_MAX];
        const bool rti = ctl->settings.outer.mode == AUVMPC_PRED_RTI && ctl->settings.inner.mode == AUVMPC_PRED_LTV;
        if (rti) {
            auvmpc_mpc_rollout_trig(ctl, in, trig);
        }
        auvmpc_mpc_build_inner(ctl, in, nu_cmd, nu_plan, in->current_known || estimated ? est : NULL, mean,
                               !estimated, rti ? trig : NULL, gamma, mtail, prob, &cost_const);
    }
    return AUVMPC_OK;
}

/*
 * Solve the loop's QP in the shared problem and workspace and turn its first
 * increment into the loop's new input. Anything but an optimal solution
 * holds the previous input (clamped into the first step's range), since a
 * dual active-set iterate short of optimality is not primal feasible; after
 * hold_max consecutive failures (*n_failed counts them) the input instead
 * ramps to zero: zero clamped into the first step's range, i.e. at most one
 * increment bound per sample and within the amplitude bounds.
 * plan (nc rows, may be NULL) receives the planned inputs u(k) .. u(k+nc-1).
 */
static void auvmpc_mpc_solve_loop(auvmpc_controller_t *ctl, const auvmpc_loop_settings_t *ls,
                                  const auvmpc_real_t u_prev[N], auvmpc_real_t cost_const, int16_t *warm,
                                  int *n_warm, int *n_failed, auvmpc_real_t u_out[N], auvmpc_real_t *plan,
                                  auvmpc_loop_info_t *info)
{
    auvmpc_real_t lo[N];
    auvmpc_real_t hi[N];
    auvmpc_real_t *sol = ctl->scratch.sol;
    const int n_in = ctl->settings.warm_start ? *n_warm : 0;
    const int nz = N * ls->nc;
    /* The warm set keeps an amplitude row by its slot (step, DOF, side): the
     * rows the increment bounds imply are left out, so the row indices of
     * the others move from step to step. Stored: base + slot; in the QP:
     * base + its position among the rows written. */
    int16_t slots[2 * N * AUVMPC_NC_MAX];
    int16_t warm_now[AUVMPC_QP_ACTIVE_MAX];
    const int base = 2 * ctl->qp_prob.n + auvmpc_mpc_soft_rows(ls);
    int n_amp = -1; /* the slots, found when a warm or active entry is an amplitude row */
    int n_now = 0;
    auvmpc_err_t err;
    int d;
    int b;

    for (b = 0; b < n_in && b < AUVMPC_QP_ACTIVE_MAX; ++b) {
        const int k = warm[b];
        if (k < base) {
            warm_now[n_now++] = (int16_t)k;
        } else {
            int j;
            if (n_amp < 0) {
                n_amp = auvmpc_condense_amplitude_slots(ls->nc, u_prev, ls->u_min, ls->u_max, ls->du_max, slots);
            }
            for (j = 0; j < n_amp; ++j) {
                if (slots[j] == k - base) {
                    warm_now[n_now++] = (int16_t)(base + j);
                    break;
                }
            }
        }
    }
    err = auvmpc_qp_solve(&ctl->qp_prob, &ctl->settings.qp, n_now > 0 ? warm_now : NULL, n_now, &ctl->qp_work, sol,
                          &ctl->qp_info);
    auvmpc_mpc_first_step_range(ls, u_prev, lo, hi);
    info->status = err == AUVMPC_OK ? ctl->qp_info.status : AUVMPC_QP_NOT_SOLVED;
    info->iterations = err == AUVMPC_OK ? ctl->qp_info.iterations : 0;
    info->n_active = err == AUVMPC_OK ? ctl->qp_info.n_active : 0;
    info->cost = 0;
    info->slack = 0;
    info->held = !(err == AUVMPC_OK && ctl->qp_info.status == AUVMPC_QP_OPTIMAL &&
                   auvmpc_mpc_all_finite(sol, ctl->qp_prob.n));
    info->fallback = false;
    if (!info->held) {
        *n_failed = 0;
    } else if (*n_failed < AUVMPC_MPC_HOLD_MAX + 1) {
        *n_failed += 1;
    }
    info->n_failed = *n_failed;
    if (info->held) {
        if (*n_failed > ctl->settings.hold_max) {
            info->held = false;
            info->fallback = true;
        }
        for (d = 0; d < N; ++d) {
            u_out[d] = auvmpc_mpc_clamp(info->fallback ? 0 : u_prev[d], lo[d], hi[d]);
        }
        if (plan != NULL) {
            for (b = 0; b < ls->nc; ++b) {
                auvmpc_mpc_copy(plan + b * N, u_out, N);
            }
        }
        *n_warm = 0;
        return;
    }
    info->cost = ctl->qp_info.objective + cost_const;
    info->slack = ctl->qp_prob.n > nz ? sol[nz] : AUVMPC_R(0.0);
    for (d = 0; d < N; ++d) {
        u_out[d] = auvmpc_mpc_clamp(u_prev[d] + ls->du_max[d] * sol[d], lo[d], hi[d]);
    }
    if (plan != NULL) {
        auvmpc_mpc_copy(plan, u_out, N);
        for (b = 1; b < ls->nc; ++b) {
            for (d = 0; d < N; ++d) {
                plan[b * N + d] = plan[(b - 1) * N + d] + ls->du_max[d] * sol[b * N + d];
            }
        }
    }
    *n_warm = ctl->qp_info.n_active;
    for (b = 0; b < ctl->qp_info.n_active && b < AUVMPC_QP_ACTIVE_MAX; ++b) {
        const int k = ctl->qp_info.active[b];
        if (k >= base && n_amp < 0) {
            n_amp = auvmpc_condense_amplitude_slots(ls->nc, u_prev, ls->u_min, ls->u_max, ls->du_max, slots);
        }
        warm[b] = (int16_t)(k >= base && k - base < n_amp ? base + slots[k - base] : k);
    }
}

static void auvmpc_mpc_info_idle(auvmpc_loop_info_t *info)
{
    info->status = AUVMPC_QP_NOT_SOLVED;
    info->iterations = 0;
    info->cost = 0;
    info->n_active = 0;
    info->slack = 0;
    info->held = false;
    info->fallback = false;
    info->n_failed = 0;
}

/* The attitudes the loops linearise along: the rollout (outer RTI), the
 * reference (LTV) or none (paper: the measurement). */
static const auvmpc_real_t *auvmpc_mpc_lin_trig(auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                                auvmpc_pred_mode_t mode)
{
    if (ctl->settings.outer.mode == AUVMPC_PRED_RTI && mode != AUVMPC_PRED_PAPER) {
        return ctl->scratch.lin_trig; /* computed by run_outer for this step */
    }
    return mode == AUVMPC_PRED_LTV ? auvmpc_mpc_ref_trig(ctl, in) : NULL;
}

static void auvmpc_mpc_run_outer(auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_output_t *res)
{
    auvmpc_real_t cost_const;
    const auvmpc_real_t *rt;
    if (ctl->settings.outer.mode == AUVMPC_PRED_RTI) {
        auvmpc_mpc_rollout_trig(ctl, in, ctl->scratch.lin_trig);
    }
    rt = auvmpc_mpc_lin_trig(ctl, in, ctl->settings.outer.mode);
    auvmpc_mpc_build_outer(ctl, in, rt, &ctl->qp_prob, &cost_const);
    auvmpc_mpc_solve_loop(ctl, &ctl->settings.outer, ctl->nu_prev, cost_const, ctl->warm_outer,
                          &ctl->n_warm_outer, &ctl->n_failed_outer, res->nu_cmd, ctl->scratch.nu_plan, &res->outer);
    ctl->plan_valid = true;
}

/* For the next step's current estimate: the inner model's one-step
 * prediction of surge, sway and heave under the tau just chosen, nu_r(k+1) =
 * A_0 nu_r(k) + B_0 (tau(k) - g(eta(k))), and 1 - A_0,ii, with A_0, B_0 the
 * model at the measured nu_r(k) (the build's first step; recomputed here so
 * that the inner build's frame, on the step's deepest paths, carries none of
 * it). */
static void auvmpc_mpc_one_step(const auvmpc_controller_t *ctl, const auvmpc_input_t *in, const auvmpc_real_t *cur,
                                const auvmpc_real_t tau[N], auvmpc_mpc_pred_t *pred)
{
    auvmpc_real_t nu_c[N];
    auvmpc_real_t nu_r0[N];
    auvmpc_real_t g[N];
    auvmpc_real_t a[N * N];
    auvmpc_real_t bm[N * N];
    auvmpc_real_t x[N];
    auvmpc_real_t cols[N * 3];
    auvmpc_mpc_tustin_lu_t lu;
    const bool euler = ctl->settings.inner_disc != AUVMPC_DISC_TUSTIN;
    int d;
    int k;
    auvmpc_mpc_current_at(cur, in->eta, nu_c);
    for (d = 0; d < N; ++d) {
        nu_r0[d] = in->nu[d] - nu_c[d];
    }
    if (ctl->settings.use_restoring) {
        auvmpc_model_g(&ctl->vehicle, in->eta, g);
    } else {
        auvmpc_mpc_zero(g, N);
    }
    auvmpc_mpc_inner_model(ctl, nu_r0, a, bm, &lu, true);
    for (d = 0; d < N; ++d) {
        auvmpc_real_t acc = 0;
        for (k = 0; k < N; ++k) {
            acc += a[d * N + k] * nu_r0[k] + bm[d * N + k] * (tau[k] - g[k]);
        }
        x[d] = acc;
        for (k = 0; k < 3; ++k) {
            cols[d * 3 + k] = a[d * N + k]; /* A's (or its numerator's) first three columns */
        }
    }
    if (!euler) {
        auvmpc_mpc_tustin_solve(&lu, x, 1, 1);
        auvmpc_mpc_tustin_solve(&lu, cols, 3, 3);
    }
    for (d = 0; d < 3; ++d) {
        pred->phi[d] = x[d];
        pred->den[d] = 1 - cols[d * 3 + d];
    }
}

/* The inner loop of one sample, tracking res->nu_cmd (and, in LTV mode, the
 * outer loop's plan in the scratch): res->tau and res->inner. */
static void auvmpc_mpc_run_inner(auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_output_t *res)
{
    auvmpc_real_t cost_const;
    const auvmpc_real_t *rt = auvmpc_mpc_lin_trig(ctl, in, ctl->settings.inner.mode);
    auvmpc_real_t mean[3];
    auvmpc_real_t est[3];
    int n_mean;
    const bool estimated = auvmpc_mpc_current_estimate_next(ctl, in, est);
    auvmpc_mpc_current_mean_next(ctl, in, mean, &n_mean);
    auvmpc_mpc_build_inner(ctl, in, res->nu_cmd, ctl->scratch.nu_plan, in->current_known || estimated ? est : NULL,
                           mean, !estimated, rt, ctl->scratch.inner_gamma, ctl->scratch.inner_mtail, &ctl->qp_prob,
                           &cost_const);
    auvmpc_mpc_solve_loop(ctl, &ctl->settings.inner, ctl->tau_prev, cost_const, ctl->warm_inner,
                          &ctl->n_warm_inner, &ctl->n_failed_inner, res->tau, NULL, &res->inner);
    auvmpc_mpc_copy(ctl->current_mean, mean, 3);
    ctl->n_current = n_mean;
    auvmpc_mpc_copy(ctl->current_est, est, 3);
    auvmpc_mpc_one_step(ctl, in, in->current_known || estimated ? est : NULL, res->tau, &ctl->est);
    ctl->est_have = true;
}

auvmpc_err_t auvmpc_controller_step(auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_output_t *out)
{
    auvmpc_output_t res;
    auvmpc_err_t err = auvmpc_mpc_check_input(ctl, in);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (out == NULL) {
        return AUVMPC_ERR_NULL;
    }
    auvmpc_mpc_run_outer(ctl, in, &res);
    auvmpc_mpc_run_inner(ctl, in, &res);
    auvmpc_mpc_copy(ctl->nu_prev, res.nu_cmd, N);
    auvmpc_mpc_copy(ctl->tau_prev, res.tau, N);
    *out = res;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_controller_step_inner(auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_output_t *out)
{
    auvmpc_output_t res;
    auvmpc_err_t err = auvmpc_mpc_check_input(ctl, in);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (out == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (!auvmpc_mpc_all_finite(out->nu_cmd, N)) {
        return AUVMPC_ERR_NONFINITE;
    }
    res = *out;
    auvmpc_mpc_run_inner(ctl, in, &res);
    auvmpc_mpc_copy(ctl->tau_prev, res.tau, N);
    *out = res;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_controller_current(const auvmpc_controller_t *ctl, auvmpc_real_t current_ned[3])
{
    if (ctl == NULL || current_ned == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (ctl->magic != AUVMPC_MPC_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    auvmpc_mpc_copy(current_ned, ctl->current_est, 3);
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_controller_step_outer(auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                          auvmpc_output_t *out)
{
    auvmpc_output_t res;
    auvmpc_err_t err = auvmpc_mpc_check_input(ctl, in);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (out == NULL) {
        return AUVMPC_ERR_NULL;
    }
    auvmpc_mpc_run_outer(ctl, in, &res);
    auvmpc_mpc_zero(res.tau, N);
    auvmpc_mpc_info_idle(&res.inner);
    auvmpc_mpc_copy(ctl->nu_prev, res.nu_cmd, N);
    *out = res;
    return AUVMPC_OK;
}
