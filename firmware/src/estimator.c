/*
 * State estimator (auvmpc/estimator.h, docs/estimator.md): an extended
 * Kalman filter on the vehicle model of model.h, driven by the applied tau,
 * fusing time-stamped navigation solutions and predicting to the control
 * instant.
 */
#include <math.h>
#include <string.h>

#include "auvmpc/estimator.h"

#include "linalg.h"
#include "realmath.h"

#define N AUVMPC_NDOF
#define NX AUVMPC_EST_NX
#define NZ AUVMPC_EST_NZ
#define EST_MAGIC 0x45535431u /* "EST1" */

#define EST_SQRT(x) AUVMPC_SQRT(x) /* linalg.h: the FPU's instruction on the Cortex-M4F */
#ifdef AUVMPC_SINGLE_PRECISION
#define EST_FD AUVMPC_R(1e-3) /* finite-difference step of the Jacobian */
#else
#define EST_FD AUVMPC_R(1e-6)
#endif
/* Seconds as microseconds and back (durations within the horizon fit 32 bits:
 * no 64-bit float conversions from the runtime library). */
#define EST_US(s) ((int64_t)(int32_t)((s) * AUVMPC_R(1e6)))
#define EST_S(us) ((auvmpc_real_t)(int32_t)(us) * AUVMPC_R(1e-6))

/* Bound of every prediction loop: the longest horizon at the shortest step, plus a step per input. */
#define EST_STEP_MIN 0.001
#define EST_LOOP_MAX ((int)(AUVMPC_EST_HORIZON_MAX / EST_STEP_MIN) + AUVMPC_EST_INPUTS + 2)
#define EST_HORIZON_US ((int64_t)(AUVMPC_EST_HORIZON_MAX * 1e6))

void auvmpc_est_config_default(auvmpc_est_config_t *c)
{
    static const auvmpc_est_config_t def = {
        {AUVMPC_R(0.05), AUVMPC_R(0.05), AUVMPC_R(0.02), AUVMPC_R(0.0035), AUVMPC_R(0.0087), AUVMPC_R(0.01),
         AUVMPC_R(0.01), AUVMPC_R(0.01), AUVMPC_R(0.002), AUVMPC_R(0.002)},                   /* nav_sigma */
        {AUVMPC_R(0.002), AUVMPC_R(0.002), AUVMPC_R(0.002), AUVMPC_R(0.0005), AUVMPC_R(0.0005)}, /* q_eta */
        {AUVMPC_R(0.01), AUVMPC_R(0.01), AUVMPC_R(0.01), AUVMPC_R(0.003), AUVMPC_R(0.003)},      /* q_nu */
        AUVMPC_R(0.003), /* q_current */
        AUVMPC_R(0.3),   /* current_sigma0 */
        AUVMPC_R(6.0),   /* gate */
        {AUVMPC_R(0.5), AUVMPC_R(0.5), AUVMPC_R(0.5), AUVMPC_R(0.1), AUVMPC_R(0.1), AUVMPC_R(0.5), AUVMPC_R(0.5),
         AUVMPC_R(0.5), AUVMPC_R(0.2), AUVMPC_R(0.2)}, /* gate_min */
        3,               /* reset_after */
        AUVMPC_R(0.1),   /* step_max */
        AUVMPC_R(0.5),   /* cov_step */
        AUVMPC_R(1.0)    /* gap */
    };
    if (c != NULL) {
        *c = def;
    }
}

static bool est_finite(const auvmpc_real_t *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!AUVMPC_ISFINITE(v[i])) {
            return false;
        }
    }
    return true;
}

auvmpc_err_t auvmpc_est_config_check(const auvmpc_est_config_t *c)
{
    int i;
    bool ok;
    if (c == NULL) {
        return AUVMPC_ERR_NULL;
    }
    /* Every comparison is false for a NaN; an infinity fails the upper bounds. */
    ok = c->q_current >= 0 && c->q_current < AUVMPC_R(1e6) && c->current_sigma0 > 0 &&
         c->current_sigma0 < AUVMPC_R(1e6) && c->gate > 0 && c->gate < AUVMPC_R(1e6) && c->reset_after >= 1 &&
         c->reset_after <= 1000 && c->step_max >= AUVMPC_R(0.001) && c->step_max <= 1 &&
         c->cov_step >= c->step_max && c->cov_step <= 5 && c->gap > 0 && c->gap <= 1000;
    for (i = 0; i < NZ; ++i) {
        ok = ok && c->nav_sigma[i] > 0 && c->nav_sigma[i] < AUVMPC_R(1e6) && c->gate_min[i] >= 0 &&
             c->gate_min[i] < AUVMPC_R(1e6);
    }
    for (i = 0; i < N; ++i) {
        ok = ok && c->q_eta[i] >= 0 && c->q_eta[i] < AUVMPC_R(1e6) && c->q_nu[i] >= 0 && c->q_nu[i] < AUVMPC_R(1e6);
    }
    return ok ? AUVMPC_OK : AUVMPC_ERR_SETTING;
}

/* M^-1 = L^-T L^-1 from the Cholesky factor of M (positive definite): the core's linalg. */
static bool est_invert(auvmpc_real_t m[N * N], auvmpc_real_t inv[N * N])
{
    int i, j, k;
    if (auvmpc_la_cholesky(m, N, N, AUVMPC_R(1e-6)) != 0) {
        return false;
    }
    auvmpc_la_lower_inverse_transpose(m, N, N); /* U = L^-T in the upper triangle */
    for (i = 0; i < N; ++i) {
        for (j = 0; j < N; ++j) {
            auvmpc_real_t acc = 0;
            for (k = i > j ? i : j; k < N; ++k) {
                acc += m[i * N + k] * m[j * N + k];
            }
            inv[i * N + j] = acc;
        }
    }
    return true;
}

static void est_forget(auvmpc_est_t *e)
{
    e->have = false;
    e->t_us = 0;
    e->n_in = 0;
    e->n_gated = 0;
    memset(e->x, 0, sizeof e->x);
    memset(e->p, 0, sizeof e->p);
}

auvmpc_err_t auvmpc_est_init(auvmpc_est_t *e, const auvmpc_vehicle_t *vehicle, const auvmpc_est_config_t *c)
{
    auvmpc_real_t m[N * N];
    auvmpc_err_t err;
    if (e == NULL || vehicle == NULL || c == NULL) {
        return AUVMPC_ERR_NULL;
    }
    memset(e, 0, sizeof *e); /* no state, no inputs, counters zero; magic 0 until the end */
    err = auvmpc_vehicle_check(vehicle);
    if (err == AUVMPC_OK) {
        err = auvmpc_est_config_check(c);
    }
    if (err != AUVMPC_OK) {
        return err;
    }
    e->vehicle = *vehicle;
    e->cfg = *c;
    auvmpc_model_m(vehicle, m);
    if (!est_invert(m, e->minv)) {
        return AUVMPC_ERR_SETTING;
    }
    e->magic = EST_MAGIC;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_est_set_config(auvmpc_est_t *e, const auvmpc_est_config_t *c)
{
    auvmpc_err_t err;
    if (e == NULL || c == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (e->magic != EST_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    err = auvmpc_est_config_check(c);
    if (err == AUVMPC_OK) {
        e->cfg = *c;
    }
    return err;
}

auvmpc_err_t auvmpc_est_reset(auvmpc_est_t *e)
{
    if (e == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (e->magic != EST_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    est_forget(e);
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_est_input(auvmpc_est_t *e, int64_t t_us, const auvmpc_real_t tau[N])
{
    int i, slot;
    if (e == NULL || tau == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (e->magic != EST_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    if (!est_finite(tau, N)) {
        return AUVMPC_ERR_NONFINITE;
    }
    if (e->n_in > 0 && t_us < e->in_t[e->n_in - 1]) {
        est_forget(e); /* the clock went back: a new run */
    }
    slot = e->n_in;
    if (e->n_in > 0 && t_us == e->in_t[e->n_in - 1]) {
        slot = e->n_in - 1;
    } else if (e->n_in == AUVMPC_EST_INPUTS) {
        if (e->have && e->in_t[1] > e->t_us) {
            e->cnt.inputs_lost++; /* the filter still needed it: the next oldest stands in */
        }
        for (i = 1; i < AUVMPC_EST_INPUTS; ++i) {
            e->in_t[i - 1] = e->in_t[i];
        }
        for (i = N; i < AUVMPC_EST_INPUTS * N; ++i) {
            e->in_tau[i - N] = e->in_tau[i];
        }
        slot = AUVMPC_EST_INPUTS - 1;
        if (e->have && e->in_t[0] > e->t_us) {
            e->in_t[0] = e->t_us; /* it now covers the filter's time */
        }
    } else {
        e->n_in++;
    }
    e->in_t[slot] = t_us;
    for (i = 0; i < N; ++i) {
        e->in_tau[slot * N + i] = tau[i];
    }
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_est_tell_current(auvmpc_est_t *e, bool told, const auvmpc_real_t cur_ned[3])
{
    int i, k;
    if (e == NULL || (told && cur_ned == NULL)) {
        return AUVMPC_ERR_NULL;
    }
    if (e->magic != EST_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    if (told && !est_finite(cur_ned, 3)) {
        return AUVMPC_ERR_NONFINITE;
    }
    if (told) {
        for (i = 0; i < 3; ++i) {
            e->cur_ned[i] = cur_ned[i];
            e->x[2 * N + i] = cur_ned[i];
            for (k = 0; k < NX; ++k) {
                e->p[(2 * N + i) * NX + k] = 0;
                e->p[k * NX + 2 * N + i] = 0;
            }
        }
    } else if (e->cur_told) {
        for (i = 0; i < 3; ++i) {
            e->p[(2 * N + i) * (NX + 1)] = e->cfg.current_sigma0 * e->cfg.current_sigma0;
        }
    }
    e->cur_told = told;
    return AUVMPC_OK;
}

/* What the process model needs of a state's attitude: [sin theta, cos
 * theta, sin psi, cos psi], J and g (the trigonometry once per attitude). */
typedef struct {
    auvmpc_real_t sc[4];
    auvmpc_real_t j[N * N];
    auvmpc_real_t g[N];
} est_att_t;

static void est_att(const auvmpc_est_t *e, const auvmpc_real_t x[NX], est_att_t *a)
{
    a->sc[0] = AUVMPC_SIN(x[3]);
    a->sc[1] = AUVMPC_COS(x[3]);
    a->sc[2] = AUVMPC_SIN(x[4]);
    a->sc[3] = AUVMPC_COS(x[4]);
    auvmpc_model_j_sc(a->sc, a->j);
    auvmpc_model_g(&e->vehicle, x, a->g);
}

/* x_dot = f(x, tau) of the file's process model (a: the attitude of x). */
static void est_f(const auvmpc_est_t *e, const auvmpc_real_t x[NX], const est_att_t *at,
                  const auvmpc_real_t tau[N], auvmpc_real_t xd[NX])
{
    auvmpc_real_t c[N * N], d[N * N];
    auvmpc_real_t nuc[N], nur[N], acc[N];
    const auvmpc_real_t *nu = x + N;
    const auvmpc_real_t *cur = x + 2 * N;
    const auvmpc_real_t *sc = at->sc;
    auvmpc_real_t a, b;
    int i, k;
    auvmpc_model_current_body_sc(sc, cur, nuc);
    for (i = 0; i < N; ++i) {
        auvmpc_real_t s = 0;
        for (k = 0; k < N; ++k) {
            s += at->j[i * N + k] * nu[k];
        }
        xd[i] = s;
        nur[i] = nu[i] - nuc[i];
    }
    auvmpc_model_c(&e->vehicle, nur, c);
    auvmpc_model_d(&e->vehicle, nur, d);
    for (i = 0; i < N; ++i) {
        auvmpc_real_t s = tau[i] - at->g[i];
        for (k = 0; k < N; ++k) {
            s -= (c[i * N + k] + d[i * N + k]) * nur[k];
        }
        acc[i] = s;
    }
    for (i = 0; i < N; ++i) {
        auvmpc_real_t s = 0;
        for (k = 0; k < N; ++k) {
            s += e->minv[i * N + k] * acc[k];
        }
        xd[N + i] = s;
    }
    /* + d/dt(J1') v_c: the body-frame current turns with the vehicle */
    a = sc[3] * cur[0] + sc[2] * cur[1];
    b = -sc[2] * cur[0] + sc[3] * cur[1];
    xd[N + 0] += -sc[0] * xd[3] * a + sc[1] * xd[4] * b - sc[1] * xd[3] * cur[2];
    xd[N + 1] += -xd[4] * a;
    xd[N + 2] += sc[1] * xd[3] * a + sc[0] * xd[4] * b - sc[0] * xd[3] * cur[2];
    for (i = 2 * N; i < NX; ++i) {
        xd[i] = 0;
    }
}

/* The tau in force at t (zero before the first input; the oldest kept one
 * before it when inputs were dropped) and when the next input starts. */
static const auvmpc_real_t *est_tau_at(const auvmpc_est_t *e, int64_t t, int64_t *next)
{
    static const auvmpc_real_t zero[N] = {0, 0, 0, 0, 0};
    const auvmpc_real_t *tau = zero;
    int i;
    *next = INT64_MAX;
    for (i = 0; i < e->n_in; ++i) {
        if (e->in_t[i] <= t) {
            tau = e->in_tau + i * N;
        } else {
            *next = e->in_t[i];
            break;
        }
    }
    return tau;
}

/* One midpoint step of the state over h seconds. */
static void est_midpoint(const auvmpc_est_t *e, auvmpc_real_t x[NX], const auvmpc_real_t tau[N], auvmpc_real_t h)
{
    est_att_t at;
    auvmpc_real_t k1[NX], xm[NX];
    int i;
    est_att(e, x, &at);
    est_f(e, x, &at, tau, k1);
    for (i = 0; i < NX; ++i) {
        xm[i] = x[i] + AUVMPC_R(0.5) * h * k1[i];
    }
    est_att(e, xm, &at);
    est_f(e, xm, &at, tau, k1);
    for (i = 0; i < NX; ++i) {
        x[i] += h * k1[i];
    }
}

/* F = I + dt A with A = df/dx by forward differences (the position columns
 * are zero: f does not depend on x, y, z). */
static void est_transition(const auvmpc_est_t *e, const auvmpc_real_t x[NX], const auvmpc_real_t tau[N],
                           auvmpc_real_t dt, auvmpc_real_t f[NX * NX])
{
    est_att_t at, at1;
    auvmpc_real_t f0[NX], f1[NX], xp[NX];
    int r, k;
    est_att(e, x, &at);
    est_f(e, x, &at, tau, f0);
    for (r = 0; r < NX * NX; ++r) {
        f[r] = 0;
    }
    for (k = 3; k < NX; ++k) {
        const auvmpc_real_t h = EST_FD * (AUVMPC_R(1.0) + AUVMPC_FABSR(x[k]));
        for (r = 0; r < NX; ++r) {
            xp[r] = x[r];
        }
        xp[k] += h;
        if (k < N) { /* an angle: its own attitude */
            est_att(e, xp, &at1);
            est_f(e, xp, &at1, tau, f1);
        } else {
            est_f(e, xp, &at, tau, f1);
        }
        for (r = 0; r < NX; ++r) {
            f[r * NX + k] = dt * (f1[r] - f0[r]) / h;
        }
    }
    for (r = 0; r < NX; ++r) {
        f[r * NX + r] += AUVMPC_R(1.0);
    }
}

/* P = F P F' + Q dt, skipping F's zeros, the upper triangle mirrored. */
static void est_cov_predict(auvmpc_est_t *e, const auvmpc_real_t f[NX * NX], auvmpc_real_t dt)
{
    auvmpc_real_t *g = e->work; /* the struct's scratch: no 13 x 13 on the stack */
    auvmpc_real_t *p = e->p;
    int r, s, k;
    for (r = 0; r < NX * NX; ++r) {
        g[r] = 0;
    }
    for (r = 0; r < NX; ++r) { /* G = F P */
        for (k = 0; k < NX; ++k) {
            const auvmpc_real_t frk = f[r * NX + k];
            for (s = 0; s < NX && frk != 0; ++s) {
                g[r * NX + s] += frk * p[k * NX + s];
            }
        }
    }
    for (r = 0; r < NX; ++r) { /* P = G F' */
        for (s = r; s < NX; ++s) {
            auvmpc_real_t acc = 0;
            for (k = 0; k < NX; ++k) {
                acc += f[s * NX + k] != 0 ? g[r * NX + k] * f[s * NX + k] : AUVMPC_R(0.0);
            }
            p[r * NX + s] = acc;
            p[s * NX + r] = acc;
        }
    }
    for (r = 0; r < NX; ++r) {
        const auvmpc_real_t q = r < N ? e->cfg.q_eta[r] : (r < 2 * N ? e->cfg.q_nu[r - N] : e->cfg.q_current);
        p[r * (NX + 1)] += (r < 2 * N || !e->cur_told) ? q * q * dt : AUVMPC_R(0.0);
    }
}

/* Predict x (and p's covariance, when p is not NULL: then p is e and x its
 * state) from t0 to t1 >= t0: the state in
 * midpoint sub-steps of at most step_max split at the inputs' times, the
 * covariance once per cov_step with F at the start of each. */
static void est_predict(const auvmpc_est_t *e, auvmpc_real_t x[NX], auvmpc_est_t *p, int64_t t0, int64_t t1)
{
    const int64_t step_us = EST_US(e->cfg.step_max);
    const int64_t cov_us = p != NULL ? EST_US(e->cfg.cov_step) : t1 - t0;
    auvmpc_real_t f[NX * NX];
    int64_t t = t0;
    int guard = 0;
    while (t < t1 && guard < EST_LOOP_MAX) {
        const int64_t t_end = t1 - t > cov_us ? t + cov_us : t1;
        const int64_t t_chunk = t;
        int64_t next;
        if (p != NULL) {
            est_transition(e, x, est_tau_at(e, t, &next), EST_S(t_end - t), f);
        }
        while (t < t_end && guard < EST_LOOP_MAX) {
            const auvmpc_real_t *tau = est_tau_at(e, t, &next);
            int64_t tn = t_end - t > step_us ? t + step_us : t_end;
            tn = next < tn ? next : tn;
            est_midpoint(e, x, tau, EST_S(tn - t));
            t = tn;
            guard++;
        }
        if (p != NULL) {
            est_cov_predict(p, f, EST_S(t - t_chunk));
        }
    }
}

/* a - b in microseconds, saturated to the int64 range: the times come from
 * the navigation link (ODOMETRY time_usec), so any two may be far apart. */
static int64_t est_dt_us(int64_t a, int64_t b)
{
    if (b < 0 && a > INT64_MAX + b) {
        return INT64_MAX;
    }
    if (b > 0 && a < INT64_MIN + b) {
        return INT64_MIN;
    }
    return a - b;
}

/* Start on a solution: the state is it (the current told, or the last
 * estimate), the covariance the navigation's. */
static void est_start(auvmpc_est_t *e, int64_t t_us, const auvmpc_real_t z[NZ])
{
    int i;
    const bool keep_cur = e->have || e->cur_told;
    memset(e->p, 0, sizeof e->p);
    for (i = 0; i < NZ; ++i) {
        e->x[i] = z[i];
        e->p[i * (NX + 1)] = e->cfg.nav_sigma[i] * e->cfg.nav_sigma[i];
        e->innov[i] = 0;
    }
    for (i = 0; i < 3; ++i) {
        e->x[2 * N + i] = e->cur_told ? e->cur_ned[i] : (keep_cur ? e->x[2 * N + i] : AUVMPC_R(0.0));
        e->p[(2 * N + i) * (NX + 1)] = e->cur_told ? AUVMPC_R(0.0) : e->cfg.current_sigma0 * e->cfg.current_sigma0;
    }
    e->innov_max = 0;
    e->have = true;
    e->t_us = t_us;
    e->n_gated = 0;
    e->cnt.starts++;
}

/* Innovation of component i against x (angles wrapped). */
static auvmpc_real_t est_innov(const auvmpc_real_t x[NX], const auvmpc_real_t z[NZ], int i)
{
    const auvmpc_real_t y = z[i] - x[i];
    return (i == 3 || i == 4) ? auvmpc_wrap_pi(y) : y;
}

/* Ten sequential scalar updates (H picks state i; R diagonal). */
static void est_update(auvmpc_est_t *e, const auvmpc_real_t z[NZ])
{
    auvmpc_real_t pc[NX];
    int i, r, s;
    for (i = 0; i < NZ; ++i) {
        const auvmpc_real_t sg = e->cfg.nav_sigma[i];
        const auvmpc_real_t y = est_innov(e->x, z, i);
        const auvmpc_real_t sinv = AUVMPC_R(1.0) / (e->p[i * (NX + 1)] + sg * sg);
        for (r = 0; r < NX; ++r) {
            pc[r] = e->p[r * NX + i];
        }
        for (r = 0; r < NX; ++r) {
            const auvmpc_real_t k = pc[r] * sinv;
            e->x[r] += k * y;
            for (s = r; s < NX; ++s) {
                const auvmpc_real_t v = e->p[r * NX + s] - k * pc[s];
                e->p[r * NX + s] = v;
                e->p[s * NX + r] = v;
            }
        }
    }
    e->x[4] = z[4] + auvmpc_wrap_pi(e->x[4] - z[4]); /* yaw on the navigation's branch */
    e->x[3] = z[3] + auvmpc_wrap_pi(e->x[3] - z[3]);
}

/* Keep only the inputs from the one in force at the state's time on. */
static void est_prune(auvmpc_est_t *e)
{
    int drop = 0;
    int i;
    while (drop + 1 < e->n_in && e->in_t[drop + 1] <= e->t_us) {
        drop++;
    }
    for (i = drop; i < e->n_in && drop > 0; ++i) {
        int k;
        e->in_t[i - drop] = e->in_t[i];
        for (k = 0; k < N; ++k) {
            e->in_tau[(i - drop) * N + k] = e->in_tau[i * N + k];
        }
    }
    e->n_in -= drop;
}

auvmpc_est_result_t auvmpc_est_measure(auvmpc_est_t *e, int64_t t_us, const auvmpc_real_t eta[N],
                                       const auvmpc_real_t nu[N])
{
    auvmpc_real_t z[NZ];
    auvmpc_real_t worst = 0;
    bool gated = false;
    int i;
    if (e == NULL || e->magic != EST_MAGIC || eta == NULL || nu == NULL || !est_finite(eta, N) ||
        !est_finite(nu, N)) {
        if (e != NULL && e->magic == EST_MAGIC) {
            e->cnt.rej_nonfinite++;
        }
        return AUVMPC_EST_REJ_NONFINITE;
    }
    for (i = 0; i < N; ++i) {
        z[i] = eta[i];
        z[N + i] = nu[i];
    }
    if (e->have && t_us < e->t_us) {
        e->cnt.rej_old++;
        return AUVMPC_EST_REJ_OLD;
    }
    if (!e->have || est_dt_us(t_us, e->t_us) > EST_HORIZON_US || e->n_gated >= e->cfg.reset_after) {
        if (e->have && est_dt_us(t_us, e->t_us) > EST_US(e->cfg.gap)) {
            e->cnt.gaps++;
        }
        est_start(e, t_us, z);
        est_prune(e);
        return AUVMPC_EST_STARTED;
    }
    /* Predicted in place: a refused solution leaves the prediction to its time (as with none). */
    est_predict(e, e->x, e, e->t_us, t_us);
    if (est_dt_us(t_us, e->t_us) > EST_US(e->cfg.gap)) {
        e->cnt.gaps++;
    }
    e->t_us = t_us;
    est_prune(e);
    for (i = 0; i < NZ; ++i) { /* the gate, on the prediction */
        const auvmpc_real_t sg = e->cfg.nav_sigma[i];
        const auvmpc_real_t y = est_innov(e->x, z, i);
        const auvmpc_real_t v = y / EST_SQRT(e->p[i * (NX + 1)] + sg * sg);
        const auvmpc_real_t a = AUVMPC_FABSR(v);
        e->innov[i] = v;
        worst = a > worst ? a : worst;
        gated = gated || (a > e->cfg.gate && AUVMPC_FABSR(y) > e->cfg.gate_min[i]);
    }
    e->innov_max = worst;
    if (gated) {
        e->n_gated++;
        e->cnt.rej_gate++;
        return AUVMPC_EST_REJ_GATE;
    }
    e->n_gated = 0;
    est_update(e, z);
    e->cnt.fused++;
    return AUVMPC_EST_FUSED;
}

auvmpc_err_t auvmpc_est_estimate(const auvmpc_est_t *e, int64_t t_us, auvmpc_real_t eta[N], auvmpc_real_t nu[N],
                                 auvmpc_real_t cur_ned[3])
{
    auvmpc_real_t x[NX];
    int i;
    if (e == NULL || eta == NULL || nu == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (e->magic != EST_MAGIC || !e->have) {
        return AUVMPC_ERR_STATE;
    }
    if (est_dt_us(t_us, e->t_us) > EST_HORIZON_US) {
        return AUVMPC_ERR_DIMENSION;
    }
    for (i = 0; i < NX; ++i) {
        x[i] = e->x[i];
    }
    if (t_us > e->t_us) {
        est_predict(e, x, NULL, e->t_us, t_us);
    }
    for (i = 0; i < N; ++i) {
        eta[i] = x[i];
        nu[i] = x[N + i];
    }
    for (i = 0; i < 3 && cur_ned != NULL; ++i) {
        cur_ned[i] = x[2 * N + i];
    }
    return AUVMPC_OK;
}

int64_t auvmpc_est_age_us(const auvmpc_est_t *e, int64_t t_us)
{
    if (e == NULL || e->magic != EST_MAGIC || !e->have) {
        return -1;
    }
    return est_dt_us(t_us, e->t_us);
}
