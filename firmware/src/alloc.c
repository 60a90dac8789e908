/* Thrust allocation, thruster curve and quantization (see alloc.h and
 * docs/thrusters.md). */
#include "auvmpc/alloc.h"
#include "auvmpc/vehicles.h"

#include <math.h>

#ifdef AUVMPC_SINGLE_PRECISION
#define ALLOC_SQRT(x) sqrtf(x)
#define ALLOC_FABS(x) fabsf(x)
#define ALLOC_FLOOR(x) floorf(x)
#else
#define ALLOC_SQRT(x) sqrt(x)
#define ALLOC_FABS(x) fabs(x)
#define ALLOC_FLOOR(x) floor(x)
#endif

#define ALLOC_MAGIC 0x414c4c43u /* "ALLC" */
#define NT AUVMPC_ALLOC_NTHR
#define ND AUVMPC_NDOF

void auvmpc_alloc_geometry_default(auvmpc_thruster_t out[AUVMPC_ALLOC_NTHR])
{
    int i;
    if (out == NULL) {
        return;
    }
    for (i = 0; i < NT; ++i) {
        out[i] = auvmpc_vehicle_preset(0)->thr[i];
    }
}

void auvmpc_thruster_curve_default(auvmpc_thruster_curve_t *out)
{
    if (out == NULL) {
        return;
    }
    *out = auvmpc_vehicle_preset(0)->curve;
}

static bool is_finite(auvmpc_real_t x)
{
    return isfinite(x) != 0;
}

auvmpc_err_t auvmpc_thruster_curve_check(const auvmpc_thruster_curve_t *curve)
{
    if (curve == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (!is_finite(curve->thrust_fwd_max) || !is_finite(curve->thrust_rev_max)) {
        return AUVMPC_ERR_NONFINITE;
    }
    if (!(curve->thrust_fwd_max > AUVMPC_R(0.0)) || !(curve->thrust_rev_max > AUVMPC_R(0.0))) {
        return AUVMPC_ERR_SETTING;
    }
    if (curve->cmd_max < 1 || curve->cmd_max > AUVMPC_CMD_MAX || curve->deadband < 0 ||
        curve->deadband >= curve->cmd_max) {
        return AUVMPC_ERR_SETTING;
    }
    return AUVMPC_OK;
}

/* Column i of B: force along d and moment r x d, pitch and yaw rows. */
static void form_b(auvmpc_alloc_t *a)
{
    int i;
    for (i = 0; i < NT; ++i) {
        const auvmpc_real_t *r = a->thr[i].pos;
        const auvmpc_real_t *d = a->thr[i].dir;
        a->b[0 * NT + i] = d[0];
        a->b[1 * NT + i] = d[1];
        a->b[2 * NT + i] = d[2];
        a->b[3 * NT + i] = r[2] * d[0] - r[0] * d[2]; /* M = z dx - x dz */
        a->b[4 * NT + i] = r[0] * d[1] - r[1] * d[0]; /* N = x dy - y dx */
    }
}

/* Lower Cholesky factor of the 5x5 SPD matrix g, in place. Returns false when
 * a pivot is not clearly positive (relative to the largest diagonal entry). */
static bool cholesky5(auvmpc_real_t g[ND * ND])
{
    int i, j, k;
    auvmpc_real_t dmax = AUVMPC_R(0.0);
    for (i = 0; i < ND; ++i) {
        if (g[i * ND + i] > dmax) {
            dmax = g[i * ND + i];
        }
    }
    if (!(dmax > AUVMPC_R(0.0))) {
        return false;
    }
    for (j = 0; j < ND; ++j) {
        auvmpc_real_t s = g[j * ND + j];
        for (k = 0; k < j; ++k) {
            s -= g[j * ND + k] * g[j * ND + k];
        }
        if (!(s > AUVMPC_R(1e3) * AUVMPC_EPS * dmax)) {
            return false;
        }
        s = ALLOC_SQRT(s);
        g[j * ND + j] = s;
        for (i = j + 1; i < ND; ++i) {
            auvmpc_real_t t = g[i * ND + j];
            for (k = 0; k < j; ++k) {
                t -= g[i * ND + k] * g[j * ND + k];
            }
            g[i * ND + j] = t / s;
        }
    }
    return true;
}

/* B+ = B'(BB')^-1: solve (BB') X = B for X (5 x 8), then B+ = X', for
 * B = a->b diag(gain) (gain NULL: a->b), into pinv. */
static bool form_pinv_of(const auvmpc_alloc_t *a, const auvmpc_real_t *gain, auvmpc_real_t pinv[NT * ND])
{
    auvmpc_real_t bg[ND * NT];
    auvmpc_real_t g[ND * ND];
    int i, j, k, c;
    for (i = 0; i < ND * NT; ++i) {
        bg[i] = gain != NULL ? a->b[i] * gain[i % NT] : a->b[i];
    }
    for (i = 0; i < ND; ++i) {
        for (j = 0; j < ND; ++j) {
            auvmpc_real_t s = AUVMPC_R(0.0);
            for (k = 0; k < NT; ++k) {
                s += bg[i * NT + k] * bg[j * NT + k];
            }
            g[i * ND + j] = s;
        }
    }
    if (!cholesky5(g)) {
        return false;
    }
    for (c = 0; c < NT; ++c) {
        auvmpc_real_t x[ND];
        for (i = 0; i < ND; ++i) {
            x[i] = AUVMPC_R(0.0);
        }
        for (i = 0; i < ND; ++i) { /* forward: L y = b_c */
            auvmpc_real_t s = bg[i * NT + c];
            for (k = 0; k < i; ++k) {
                s -= g[i * ND + k] * x[k];
            }
            x[i] = s / g[i * ND + i];
        }
        for (i = ND - 1; i >= 0; --i) { /* backward: L' x = y */
            auvmpc_real_t s = x[i];
            for (k = i + 1; k < ND; ++k) {
                s -= g[k * ND + i] * x[k];
            }
            x[i] = s / g[i * ND + i];
        }
        for (i = 0; i < ND; ++i) {
            pinv[c * ND + i] = x[i];
        }
    }
    return true;
}

static bool form_pinv(auvmpc_alloc_t *a)
{
    return form_pinv_of(a, NULL, a->b_pinv);
}

auvmpc_err_t auvmpc_alloc_init(auvmpc_alloc_t *a, const auvmpc_thruster_t *geometry,
                               const auvmpc_thruster_curve_t *curve)
{
    int i, k;
    auvmpc_err_t err;
    if (a == NULL) {
        return AUVMPC_ERR_NULL;
    }
    a->magic = 0u;
    if (geometry == NULL) {
        geometry = auvmpc_vehicle_preset(0)->thr;
    }
    if (curve == NULL) {
        auvmpc_thruster_curve_default(&a->curve);
    } else {
        a->curve = *curve;
    }
    err = auvmpc_thruster_curve_check(&a->curve);
    if (err != AUVMPC_OK) {
        return err;
    }
    for (i = 0; i < NT; ++i) {
        auvmpc_real_t n2 = AUVMPC_R(0.0);
        for (k = 0; k < 3; ++k) {
            if (!is_finite(geometry[i].pos[k]) || !is_finite(geometry[i].dir[k])) {
                return AUVMPC_ERR_NONFINITE;
            }
            n2 += geometry[i].dir[k] * geometry[i].dir[k];
        }
        if (ALLOC_FABS(n2 - AUVMPC_R(1.0)) > AUVMPC_R(2.0) * ALLOC_SQRT(AUVMPC_EPS)) {
            return AUVMPC_ERR_SETTING;
        }
        a->thr[i] = geometry[i];
    }
    form_b(a);
    if (!form_pinv(a)) {
        return AUVMPC_ERR_SETTING;
    }
    for (i = 0; i < NT; ++i) {
        a->gain[i] = AUVMPC_R(1.0);
        a->fixed[i] = AUVMPC_R(0.0);
    }
    a->any_fixed = false;
    a->magic = ALLOC_MAGIC;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_alloc_set_health(auvmpc_alloc_t *a, const auvmpc_real_t gain[AUVMPC_ALLOC_NTHR],
                                     const auvmpc_real_t fixed[AUVMPC_ALLOC_NTHR])
{
    auvmpc_real_t g[NT];
    auvmpc_real_t pinv[NT * ND];
    bool all_one = true;
    bool any_fixed = false;
    int i;
    if (a == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (a->magic != ALLOC_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    for (i = 0; i < NT; ++i) {
        g[i] = gain != NULL ? gain[i] : AUVMPC_R(1.0);
        if (!is_finite(g[i]) || (fixed != NULL && !is_finite(fixed[i]))) {
            return AUVMPC_ERR_NONFINITE;
        }
        if (g[i] < AUVMPC_R(0.0) || g[i] > AUVMPC_R(1.0)) {
            return AUVMPC_ERR_SETTING;
        }
        all_one = all_one && g[i] == AUVMPC_R(1.0);
        any_fixed = any_fixed || (fixed != NULL && fixed[i] != AUVMPC_R(0.0));
    }
    if (!form_pinv_of(a, all_one ? NULL : g, pinv)) {
        return AUVMPC_ERR_SETTING;
    }
    for (i = 0; i < NT * ND; ++i) {
        a->b_pinv[i] = pinv[i];
    }
    for (i = 0; i < NT; ++i) {
        a->gain[i] = g[i];
        a->fixed[i] = fixed != NULL ? fixed[i] : AUVMPC_R(0.0);
    }
    a->any_fixed = any_fixed;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_alloc_tau_limits(const auvmpc_alloc_t *a, auvmpc_real_t tau_min[AUVMPC_NDOF],
                                     auvmpc_real_t tau_max[AUVMPC_NDOF])
{
    int i, j;
    if (a == NULL || tau_min == NULL || tau_max == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (a->magic != ALLOC_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    for (j = 0; j < ND; ++j) {
        auvmpc_real_t up = AUVMPC_REAL_MAX;
        auvmpc_real_t down = AUVMPC_REAL_MAX;
        for (i = 0; i < NT; ++i) {
            const auvmpc_real_t p = a->b_pinv[i * ND + j];
            if (p > AUVMPC_R(0.0)) {
                up = a->curve.thrust_fwd_max / p < up ? a->curve.thrust_fwd_max / p : up;
                down = a->curve.thrust_rev_max / p < down ? a->curve.thrust_rev_max / p : down;
            } else if (p < AUVMPC_R(0.0)) {
                up = -a->curve.thrust_rev_max / p < up ? -a->curve.thrust_rev_max / p : up;
                down = -a->curve.thrust_fwd_max / p < down ? -a->curve.thrust_fwd_max / p : down;
            }
        }
        tau_max[j] = up;
        tau_min[j] = -down;
    }
    return AUVMPC_OK;
}

static void fill_zero_info(auvmpc_alloc_info_t *info)
{
    int i;
    if (info == NULL) {
        return;
    }
    info->scale = AUVMPC_R(0.0);
    info->saturated = false;
    for (i = 0; i < ND; ++i) {
        info->tau_achieved[i] = AUVMPC_R(0.0);
        info->tau_lost[i] = AUVMPC_R(0.0);
        info->tau_commanded[i] = AUVMPC_R(0.0);
    }
}

static void mul_b(const auvmpc_alloc_t *a, const auvmpc_real_t f[NT], auvmpc_real_t tau[ND])
{
    int i, k;
    for (i = 0; i < ND; ++i) {
        auvmpc_real_t s = AUVMPC_R(0.0);
        for (k = 0; k < NT; ++k) {
            s += a->b[i * NT + k] * f[k];
        }
        tau[i] = s;
    }
}

/* tau = B (diag(gain) f + fixed): what thrusts f commanded make with the
 * thrusters' health; mul_b itself for a healthy set (the same bits). */
static void mul_b_health(const auvmpc_alloc_t *a, const auvmpc_real_t f[NT], auvmpc_real_t tau[ND])
{
    auvmpc_real_t made[NT];
    bool healthy = !a->any_fixed;
    int k;
    for (k = 0; k < NT; ++k) {
        healthy = healthy && a->gain[k] == AUVMPC_R(1.0);
        made[k] = a->gain[k] * f[k] + a->fixed[k];
    }
    mul_b(a, healthy ? f : made, tau);
}

/* Largest lambda in [0, 1] with lambda * f inside every thruster's limits. */
static auvmpc_real_t saturation_scale(const auvmpc_thruster_curve_t *c, const auvmpc_real_t f[NT])
{
    auvmpc_real_t lambda = AUVMPC_R(1.0);
    int i;
    for (i = 0; i < NT; ++i) {
        if (f[i] > c->thrust_fwd_max && c->thrust_fwd_max / f[i] < lambda) {
            lambda = c->thrust_fwd_max / f[i];
        } else if (f[i] < -c->thrust_rev_max && -c->thrust_rev_max / f[i] < lambda) {
            lambda = -c->thrust_rev_max / f[i];
        }
    }
    return lambda;
}

auvmpc_err_t auvmpc_alloc_thrusts(const auvmpc_alloc_t *a, const auvmpc_real_t tau[AUVMPC_NDOF],
                                  auvmpc_real_t thrust[AUVMPC_ALLOC_NTHR], auvmpc_alloc_info_t *info)
{
    int i, k;
    auvmpc_real_t lambda;
    if (thrust != NULL) {
        for (i = 0; i < NT; ++i) {
            thrust[i] = AUVMPC_R(0.0);
        }
    }
    fill_zero_info(info);
    if (a == NULL || tau == NULL || thrust == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (a->magic != ALLOC_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    for (i = 0; i < ND; ++i) {
        if (!is_finite(tau[i])) {
            return AUVMPC_ERR_NONFINITE;
        }
    }
    {
        auvmpc_real_t want[ND];
        for (i = 0; i < ND; ++i) {
            want[i] = tau[i];
        }
        if (a->any_fixed) { /* what the stuck rotors make is not asked of the others */
            auvmpc_real_t made[ND];
            mul_b(a, a->fixed, made);
            for (i = 0; i < ND; ++i) {
                want[i] -= made[i];
            }
        }
        for (k = 0; k < NT; ++k) {
            auvmpc_real_t s = AUVMPC_R(0.0);
            for (i = 0; i < ND; ++i) {
                s += a->b_pinv[k * ND + i] * want[i];
            }
            thrust[k] = s;
        }
    }
    /* tau near AUVMPC_REAL_MAX can overflow B+ tau; stop rather than scale Inf. */
    for (k = 0; k < NT; ++k) {
        if (!is_finite(thrust[k])) {
            for (i = 0; i < NT; ++i) {
                thrust[i] = AUVMPC_R(0.0);
            }
            return AUVMPC_ERR_NONFINITE;
        }
    }
    lambda = saturation_scale(&a->curve, thrust);
    if (lambda < AUVMPC_R(1.0)) {
        for (k = 0; k < NT; ++k) {
            thrust[k] *= lambda;
            /* rounding of lambda * f may overshoot the limit by one ulp */
            if (thrust[k] > a->curve.thrust_fwd_max) {
                thrust[k] = a->curve.thrust_fwd_max;
            } else if (thrust[k] < -a->curve.thrust_rev_max) {
                thrust[k] = -a->curve.thrust_rev_max;
            }
        }
    }
    if (info != NULL) {
        info->scale = lambda;
        info->saturated = lambda < AUVMPC_R(1.0);
        mul_b_health(a, thrust, info->tau_achieved);
        for (i = 0; i < ND; ++i) {
            info->tau_lost[i] = tau[i] - info->tau_achieved[i];
            info->tau_commanded[i] = info->tau_achieved[i];
        }
    }
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_alloc_tau(const auvmpc_alloc_t *a, const auvmpc_real_t thrust[AUVMPC_ALLOC_NTHR],
                              auvmpc_real_t tau[AUVMPC_NDOF])
{
    int i;
    if (tau != NULL) {
        for (i = 0; i < ND; ++i) {
            tau[i] = AUVMPC_R(0.0);
        }
    }
    if (a == NULL || thrust == NULL || tau == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (a->magic != ALLOC_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    for (i = 0; i < NT; ++i) {
        if (!is_finite(thrust[i])) {
            return AUVMPC_ERR_NONFINITE;
        }
    }
    mul_b(a, thrust, tau);
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_thruster_thrust(const auvmpc_thruster_curve_t *curve, auvmpc_real_t cmd,
                                    auvmpc_real_t *thrust)
{
    auvmpc_err_t err;
    auvmpc_real_t mag, span, u;
    if (thrust == NULL) {
        return AUVMPC_ERR_NULL;
    }
    *thrust = AUVMPC_R(0.0);
    err = auvmpc_thruster_curve_check(curve);
    if (err != AUVMPC_OK) {
        return err == AUVMPC_ERR_NULL ? AUVMPC_ERR_NULL : AUVMPC_ERR_SETTING;
    }
    if (!is_finite(cmd)) {
        return AUVMPC_ERR_NONFINITE;
    }
    mag = ALLOC_FABS(cmd);
    if (mag > (auvmpc_real_t)curve->cmd_max) {
        mag = (auvmpc_real_t)curve->cmd_max;
    }
    if (mag <= (auvmpc_real_t)curve->deadband) {
        return AUVMPC_OK;
    }
    span = (auvmpc_real_t)(curve->cmd_max - curve->deadband);
    u = (mag - (auvmpc_real_t)curve->deadband) / span;
    *thrust = cmd > AUVMPC_R(0.0) ? curve->thrust_fwd_max * u * u : -curve->thrust_rev_max * u * u;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_thruster_cmd(const auvmpc_thruster_curve_t *curve, auvmpc_real_t thrust,
                                 auvmpc_real_t *cmd)
{
    auvmpc_err_t err;
    auvmpc_real_t tmax, ratio, span;
    if (cmd == NULL) {
        return AUVMPC_ERR_NULL;
    }
    *cmd = AUVMPC_R(0.0);
    err = auvmpc_thruster_curve_check(curve);
    if (err != AUVMPC_OK) {
        return err == AUVMPC_ERR_NULL ? AUVMPC_ERR_NULL : AUVMPC_ERR_SETTING;
    }
    if (!is_finite(thrust)) {
        return AUVMPC_ERR_NONFINITE;
    }
    if (thrust == AUVMPC_R(0.0)) {
        return AUVMPC_OK;
    }
    tmax = thrust > AUVMPC_R(0.0) ? curve->thrust_fwd_max : curve->thrust_rev_max;
    ratio = ALLOC_FABS(thrust) / tmax;
    if (ratio > AUVMPC_R(1.0)) {
        ratio = AUVMPC_R(1.0);
    }
    span = (auvmpc_real_t)(curve->cmd_max - curve->deadband);
    *cmd = (auvmpc_real_t)curve->deadband + span * ALLOC_SQRT(ratio);
    if (thrust < AUVMPC_R(0.0)) {
        *cmd = -*cmd;
    }
    return AUVMPC_OK;
}

int16_t auvmpc_thruster_quantize(auvmpc_real_t cmd)
{
    auvmpc_real_t r;
    if (!(cmd == cmd)) {
        return 0;
    }
    if (cmd >= (auvmpc_real_t)AUVMPC_CMD_MAX) {
        return (int16_t)AUVMPC_CMD_MAX;
    }
    if (cmd <= (auvmpc_real_t)AUVMPC_CMD_MIN) {
        return (int16_t)AUVMPC_CMD_MIN;
    }
    r = cmd >= AUVMPC_R(0.0) ? ALLOC_FLOOR(cmd + AUVMPC_R(0.5)) : -ALLOC_FLOOR(-cmd + AUVMPC_R(0.5));
    return (int16_t)r;
}

auvmpc_err_t auvmpc_alloc_commands(const auvmpc_alloc_t *a, const auvmpc_real_t tau[AUVMPC_NDOF],
                                   int16_t cmd[AUVMPC_ALLOC_NTHR], auvmpc_real_t thrust[AUVMPC_ALLOC_NTHR],
                                   auvmpc_alloc_info_t *info)
{
    auvmpc_real_t f[NT];
    auvmpc_real_t produced[NT];
    auvmpc_err_t err;
    int k;
    if (cmd != NULL) {
        for (k = 0; k < NT; ++k) {
            cmd[k] = 0;
        }
    }
    err = auvmpc_alloc_thrusts(a, tau, f, info);
    if (thrust != NULL) {
        for (k = 0; k < NT; ++k) {
            thrust[k] = f[k];
        }
    }
    if (err != AUVMPC_OK) {
        return err;
    }
    if (cmd == NULL) {
        if (thrust != NULL) {
            for (k = 0; k < NT; ++k) {
                thrust[k] = AUVMPC_R(0.0);
            }
        }
        fill_zero_info(info);
        return AUVMPC_ERR_NULL;
    }
    for (k = 0; k < NT; ++k) {
        auvmpc_real_t c;
        (void)auvmpc_thruster_cmd(&a->curve, f[k], &c); /* curve checked at init, f finite */
        cmd[k] = auvmpc_thruster_quantize(c);
        (void)auvmpc_thruster_thrust(&a->curve, (auvmpc_real_t)cmd[k], &produced[k]);
    }
    if (info != NULL) {
        mul_b_health(a, produced, info->tau_commanded);
    }
    return AUVMPC_OK;
}
