/*
 * The allocation's roll row (roll_alloc.h): a roll stabiliser's moment K
 * allocated in the null space of the MPC's five rows over the remaining
 * thrusters, below them in priority.
 */
#include "roll_alloc.h"

#include <math.h>

#define NT AUVMPC_ALLOC_NTHR
#define ND AUVMPC_NDOF

void auvmpc_roll_alloc_init(auvmpc_roll_alloc_t *r)
{
    int k;
    if (r == NULL) {
        return;
    }
    for (k = 0; k < NT; ++k) {
        r->k_row[k] = AUVMPC_R(0.0);
        r->v[k] = AUVMPC_R(0.0);
    }
    r->k_fixed = AUVMPC_R(0.0);
    r->kp = (auvmpc_real_t)AUVMPC_ROLL_KP_DEFAULT;
    r->kd = (auvmpc_real_t)AUVMPC_ROLL_KD_DEFAULT;
    r->k_max = (auvmpc_real_t)AUVMPC_ROLL_KMAX_DEFAULT;
    r->k_demand = AUVMPC_R(0.0);
    r->k_commanded = AUVMPC_R(0.0);
    r->enabled = false;
    r->authority = false;
}

auvmpc_err_t auvmpc_roll_alloc_set_gains(auvmpc_roll_alloc_t *r, auvmpc_real_t kp, auvmpc_real_t kd,
                                         auvmpc_real_t k_max)
{
    if (r == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (!isfinite(kp) || !isfinite(kd) || !isfinite(k_max)) {
        return AUVMPC_ERR_NONFINITE;
    }
    if (kp < AUVMPC_R(0.0) || kd < AUVMPC_R(0.0) || k_max < AUVMPC_R(0.0)) {
        return AUVMPC_ERR_SETTING;
    }
    r->kp = kp;
    r->kd = kd;
    r->k_max = k_max;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_roll_alloc_update(auvmpc_roll_alloc_t *r, const auvmpc_alloc_t *a, bool enabled)
{
    auvmpc_real_t kg[NT];
    auvmpc_real_t w[ND];
    auvmpc_real_t pk[NT];
    auvmpc_real_t s = AUVMPC_R(0.0);
    auvmpc_real_t n2 = AUVMPC_R(0.0);
    int i, k;
    if (r == NULL || a == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (auvmpc_alloc_tau_limits(a, w, pk) == AUVMPC_ERR_STATE) { /* the allocator's own check of init */
        return AUVMPC_ERR_STATE;
    }
    r->k_fixed = AUVMPC_R(0.0);
    for (k = 0; k < NT; ++k) {
        const auvmpc_thruster_t *t = &a->thr[k];
        r->k_row[k] = t->pos[1] * t->dir[2] - t->pos[2] * t->dir[1];
        kg[k] = a->gain[k] * r->k_row[k];
        r->k_fixed += r->k_row[k] * a->fixed[k];
        n2 += kg[k] * kg[k];
    }
    for (i = 0; i < ND; ++i) { /* w = B_g k_g */
        auvmpc_real_t acc = AUVMPC_R(0.0);
        for (k = 0; k < NT; ++k) {
            acc += a->b[i * NT + k] * a->gain[k] * kg[k];
        }
        w[i] = acc;
    }
    for (k = 0; k < NT; ++k) { /* P k_g = k_g - B_g+ B_g k_g */
        auvmpc_real_t acc = AUVMPC_R(0.0);
        for (i = 0; i < ND; ++i) {
            acc += a->b_pinv[k * ND + i] * w[i];
        }
        pk[k] = kg[k] - acc;
        s += kg[k] * pk[k];
    }
    r->enabled = enabled;
    r->authority = n2 > AUVMPC_R(0.0) && s > (auvmpc_real_t)AUVMPC_ROLL_AUTHORITY_MIN * n2;
    for (k = 0; k < NT; ++k) {
        r->v[k] = r->authority ? pk[k] / s : AUVMPC_R(0.0);
    }
    return AUVMPC_OK;
}

auvmpc_real_t auvmpc_roll_alloc_demand(auvmpc_roll_alloc_t *r, auvmpc_real_t phi, auvmpc_real_t p)
{
    auvmpc_real_t k;
    if (r == NULL) {
        return AUVMPC_R(0.0);
    }
    k = -r->kp * phi - r->kd * p;
    if (!isfinite(k)) {
        k = AUVMPC_R(0.0);
    } else if (k > r->k_max) {
        k = r->k_max;
    } else if (k < -r->k_max) {
        k = -r->k_max;
    }
    r->k_demand = k;
    return k;
}

/* Drop the components of d below AUVMPC_ROLL_D_TINY of its largest: rounding
 * (v has no part on a thruster outside the roll's null space), so that a
 * thruster at its limit is not taken as one the row moves. */
#define AUVMPC_ROLL_D_TINY 1e-4
static void roll_clean(auvmpc_real_t d[NT])
{
    auvmpc_real_t dmax = AUVMPC_R(0.0);
    int k;
    for (k = 0; k < NT; ++k) {
        const auvmpc_real_t ad = d[k] < AUVMPC_R(0.0) ? -d[k] : d[k];
        dmax = ad > dmax ? ad : dmax;
    }
    for (k = 0; k < NT; ++k) {
        if ((d[k] < AUVMPC_R(0.0) ? -d[k] : d[k]) <= (auvmpc_real_t)AUVMPC_ROLL_D_TINY * dmax) {
            d[k] = AUVMPC_R(0.0);
        }
    }
}

/* Largest s in [0, 1] with f + s d inside the limits (f inside them). */
static auvmpc_real_t roll_scale(const auvmpc_thruster_curve_t *c, const auvmpc_real_t f[NT],
                                const auvmpc_real_t d[NT])
{
    auvmpc_real_t mu = AUVMPC_R(1.0);
    int k;
    for (k = 0; k < NT; ++k) {
        if (f[k] + d[k] > c->thrust_fwd_max && d[k] > AUVMPC_R(0.0)) {
            const auvmpc_real_t m = (c->thrust_fwd_max - f[k]) / d[k];
            mu = m < mu ? m : mu;
        } else if (f[k] + d[k] < -c->thrust_rev_max && d[k] < AUVMPC_R(0.0)) {
            const auvmpc_real_t m = (-c->thrust_rev_max - f[k]) / d[k];
            mu = m < mu ? m : mu;
        }
    }
    return mu > AUVMPC_R(0.0) ? mu : AUVMPC_R(0.0);
}

/* f = a + lambda b with a = v K' (the roll alone) and b = f5 - v (k_g . f5)
 * (the five rows' thrusts, their roll taken out): lambda the largest in
 * [0, 1] inside the limits; when a alone is outside them, the roll scaled in
 * and lambda = 0. Returns lambda. */
static auvmpc_real_t roll_combine(const auvmpc_roll_alloc_t *r, const auvmpc_alloc_t *a, auvmpc_real_t f[NT])
{
    const auvmpc_real_t zero[NT] = {AUVMPC_R(0.0)};
    auvmpc_real_t fa[NT];
    auvmpc_real_t fb[NT];
    auvmpc_real_t c = AUVMPC_R(0.0);
    auvmpc_real_t lambda;
    int k;
    for (k = 0; k < NT; ++k) {
        c += a->gain[k] * r->k_row[k] * f[k];
    }
    for (k = 0; k < NT; ++k) {
        fa[k] = r->v[k] * (r->k_demand - r->k_fixed);
        fb[k] = f[k] - r->v[k] * c;
    }
    roll_clean(fa);
    roll_clean(fb);
    lambda = roll_scale(&a->curve, zero, fa); /* the roll alone: 1 unless it is beyond the limits */
    if (lambda < AUVMPC_R(1.0)) {
        for (k = 0; k < NT; ++k) {
            f[k] = lambda * fa[k];
        }
        return AUVMPC_R(0.0);
    }
    lambda = roll_scale(&a->curve, fa, fb);
    for (k = 0; k < NT; ++k) {
        f[k] = fa[k] + lambda * fb[k];
    }
    return lambda;
}

auvmpc_err_t auvmpc_roll_alloc_commands(auvmpc_roll_alloc_t *r, const auvmpc_alloc_t *a,
                                        const auvmpc_real_t tau[AUVMPC_NDOF], int16_t cmd[AUVMPC_ALLOC_NTHR],
                                        auvmpc_real_t thrust[AUVMPC_ALLOC_NTHR], auvmpc_alloc_info_t *info)
{
    auvmpc_real_t f[NT];
    auvmpc_real_t made[NT];
    auvmpc_real_t lambda;
    auvmpc_err_t err;
    int k;
    if (r == NULL || !r->enabled || !r->authority) {
        err = auvmpc_alloc_commands(a, tau, cmd, thrust, info);
        return r == NULL && err == AUVMPC_OK ? AUVMPC_ERR_NULL : err;
    }
    if (cmd != NULL) {
        for (k = 0; k < NT; ++k) {
            cmd[k] = 0;
        }
    }
    err = auvmpc_alloc_thrusts(a, tau, f, info);
    if (err == AUVMPC_OK && cmd == NULL) {
        err = AUVMPC_ERR_NULL;
    }
    if (err != AUVMPC_OK) {
        for (k = 0; k < NT; ++k) {
            f[k] = AUVMPC_R(0.0);
        }
    } else {
        lambda = roll_combine(r, a, f);
        if (info != NULL && lambda < AUVMPC_R(1.0)) { /* the five rows scaled down further for the roll */
            int i;
            info->scale *= lambda;
            info->saturated = true;
            for (i = 0; i < ND; ++i) {
                info->tau_achieved[i] *= lambda;
                info->tau_lost[i] = tau[i] - info->tau_achieved[i];
                info->tau_commanded[i] = info->tau_achieved[i];
            }
        }
    }
    if (thrust != NULL) {
        for (k = 0; k < NT; ++k) {
            thrust[k] = f[k];
        }
    }
    if (err != AUVMPC_OK) {
        return err;
    }
    r->k_commanded = r->k_fixed;
    for (k = 0; k < NT; ++k) {
        auvmpc_real_t c;
        auvmpc_real_t produced;
        (void)auvmpc_thruster_cmd(&a->curve, f[k], &c); /* curve checked at init, f finite */
        cmd[k] = auvmpc_thruster_quantize(c);
        (void)auvmpc_thruster_thrust(&a->curve, (auvmpc_real_t)cmd[k], &produced);
        made[k] = a->gain[k] * produced + a->fixed[k];
        r->k_commanded += a->gain[k] * r->k_row[k] * produced;
    }
    if (info != NULL) {
        (void)auvmpc_alloc_tau(a, made, info->tau_commanded);
    }
    return AUVMPC_OK;
}

/* The largest s >= 0 with f0 + s p inside the limits (0 when f0 is not). */
static auvmpc_real_t roll_reach(const auvmpc_thruster_curve_t *c, const auvmpc_real_t f0[NT],
                                const auvmpc_real_t p[NT], auvmpc_real_t sign)
{
    auvmpc_real_t s = AUVMPC_REAL_MAX;
    int k;
    for (k = 0; k < NT; ++k) {
        const auvmpc_real_t d = sign * p[k];
        auvmpc_real_t m = AUVMPC_REAL_MAX;
        if (f0[k] > c->thrust_fwd_max || f0[k] < -c->thrust_rev_max) {
            return AUVMPC_R(0.0);
        }
        if (d > AUVMPC_R(0.0)) {
            m = (c->thrust_fwd_max - f0[k]) / d;
        } else if (d < AUVMPC_R(0.0)) {
            m = (-c->thrust_rev_max - f0[k]) / d;
        }
        s = m < s ? m : s;
    }
    return s;
}

auvmpc_err_t auvmpc_roll_alloc_tau_limits(const auvmpc_roll_alloc_t *r, const auvmpc_alloc_t *a,
                                          auvmpc_real_t tau_min[AUVMPC_NDOF], auvmpc_real_t tau_max[AUVMPC_NDOF])
{
    auvmpc_real_t f0[NT];
    auvmpc_real_t p[NT];
    auvmpc_real_t made[ND];
    auvmpc_real_t roll;
    auvmpc_err_t err;
    int i, j, k;
    if (r == NULL || tau_min == NULL || tau_max == NULL) {
        return AUVMPC_ERR_NULL;
    }
    err = auvmpc_alloc_tau_limits(a, tau_min, tau_max);
    if (err != AUVMPC_OK || !r->enabled || !r->authority) {
        return err;
    }
    (void)auvmpc_alloc_tau(a, a->fixed, made); /* what the stuck rotors make */
    roll = -r->k_fixed;
    for (k = 0; k < NT; ++k) {
        auvmpc_real_t acc = AUVMPC_R(0.0);
        for (i = 0; i < ND; ++i) {
            acc -= a->b_pinv[k * ND + i] * made[i];
        }
        f0[k] = acc;
        roll -= a->gain[k] * r->k_row[k] * acc;
    }
    for (k = 0; k < NT; ++k) {
        f0[k] += r->v[k] * roll;
    }
    for (j = 0; j < ND; ++j) {
        roll = AUVMPC_R(0.0);
        for (k = 0; k < NT; ++k) {
            p[k] = a->b_pinv[k * ND + j];
            roll += a->gain[k] * r->k_row[k] * p[k];
        }
        for (k = 0; k < NT; ++k) {
            p[k] -= r->v[k] * roll;
        }
        tau_max[j] = roll_reach(&a->curve, f0, p, AUVMPC_R(1.0));
        tau_min[j] = -roll_reach(&a->curve, f0, p, AUVMPC_R(-1.0));
    }
    return AUVMPC_OK;
}
