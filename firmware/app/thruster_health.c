/* Failed-thruster detection from esc.Status (thruster_health.h). */
#include "thruster_health.h"

#include <math.h>
#include <stddef.h>

void auvmpc_thr_health_cfg_default(auvmpc_thr_health_cfg_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    cfg->rpm_max = 3500.0f;
    cfg->current_max = 20.0f;
    cfg->current_idle = 0.1f;
    cfg->rpm_tol = 0.2f;
    cfg->weak_below = 0.8f;
    cfg->cmd_max = 8191;
    cfg->deadband = 300;
    cfg->silent_us = 0u; /* off: a lossy status link (the PIL's UART) loses reports of working ESCs */
    cfg->n_confirm = 3u;
}

void auvmpc_thr_health_init(auvmpc_thr_health_t *h, const auvmpc_thr_health_cfg_t *cfg)
{
    int i;
    if (h == NULL) {
        return;
    }
    if (cfg != NULL) {
        h->cfg = *cfg;
    } else {
        auvmpc_thr_health_cfg_default(&h->cfg);
    }
    if (h->cfg.n_confirm < 1u) {
        h->cfg.n_confirm = 1u;
    }
    if (h->cfg.cmd_max < 1) {
        h->cfg.cmd_max = 1;
    }
    for (i = 0; i < AUVMPC_THR_N; ++i) {
        int k;
        for (k = 0; k < AUVMPC_THR_HIST; ++k) {
            h->hist[k][i] = 0.0f;
        }
        h->status_us[i] = 0u;
        h->errors[i] = 0u;
        h->suspect[i] = 0u;
        h->weak_seen[i] = 0u;
        h->state[i] = (uint8_t)AUVMPC_THR_OK;
        h->gain[i] = 1.0f;
        h->stuck_cmd[i] = 0.0f;
    }
    h->version = 0u;
    h->applied = 0u;
    h->commanding = false;
    h->safe = false;
}

void auvmpc_thr_health_command(auvmpc_thr_health_t *h, const int16_t cmd[AUVMPC_THR_N], uint64_t now_us)
{
    int i, k;
    (void)now_us;
    if (h == NULL) {
        return;
    }
    h->commanding = false;
    for (i = 0; i < AUVMPC_THR_N; ++i) {
        for (k = AUVMPC_THR_HIST - 1; k > 0; --k) {
            h->hist[k][i] = h->hist[k - 1][i];
        }
        h->hist[0][i] = cmd != NULL ? (float)cmd[i] : 0.0f;
        h->commanding = h->commanding || h->hist[0][i] != 0.0f;
    }
}

static void health_fail(auvmpc_thr_health_t *h, int idx, auvmpc_thr_state_t st, float gain, float stuck)
{
    h->state[idx] = (uint8_t)st;
    h->gain[idx] = gain;
    h->stuck_cmd[idx] = stuck;
    h->suspect[idx] = 0u;
    h->weak_seen[idx] = 0u;
    h->version++;
}

#ifndef AUVMPC_PORT_ESC_REPORTS_LATE
/* Thrust fraction |T| / T_max of a command through the quadratic curve. */
static float health_thrust_ratio(const auvmpc_thr_health_cfg_t *c, float cmd)
{
    const float mag = fabsf(cmd);
    float u;
    if (mag <= (float)c->deadband) {
        return 0.0f;
    }
    u = (mag - (float)c->deadband) / (float)(c->cmd_max - c->deadband);
    u = u > 1.0f ? 1.0f : u;
    return u * u;
}
#endif

#ifndef AUVMPC_PORT_ESC_REPORTS_LATE
/* q^(2/3) for q >= 0 by Newton's method on g^3 = q^2 (six steps from g = q:
 * converged to float for q in [0, 4]; no libm pow, which would cost 2 KB of
 * flash). */
static float health_two_thirds(float q)
{
    float g = q > 1.0f ? q : 1.0f;
    int k;
    if (!(q > 0.0f)) {
        return 0.0f;
    }
    for (k = 0; k < 8; ++k) {
        g = (2.0f * g + q * q / (g * g)) / 3.0f;
    }
    return g;
}
#endif

bool auvmpc_thr_health_status(auvmpc_thr_health_t *h, int idx, uint32_t error_count, int32_t rpm, float current,
                              uint64_t now_us)
{
    const auvmpc_thr_health_cfg_t *c;
    bool suspect;
    bool errors_up;
    if (h == NULL || idx < 0 || idx >= AUVMPC_THR_N || !isfinite(current)) {
        return false;
    }
#ifdef AUVMPC_PORT_ESC_REPORTS_LATE
    /* a board whose reports arrive late detects nothing by itself (can_link_set_detection):
     * only the report's time is kept (the code of the checks would cost it flash) */
    (void)error_count;
    (void)rpm;
    (void)c;
    (void)suspect;
    (void)errors_up;
    h->status_us[idx] = now_us;
    return false;
#else
    c = &h->cfg;
    errors_up = h->status_us[idx] != 0u && error_count > h->errors[idx];
    h->errors[idx] = error_count;
    h->status_us[idx] = now_us;
    if (h->state[idx] != (uint8_t)AUVMPC_THR_OK && h->state[idx] != (uint8_t)AUVMPC_THR_WEAK) {
        return false; /* latched until the operator clears it; a weak one is still watched */
    }
    {
        /* the envelope of the recent commands, in counts */
        const float tol = c->rpm_tol * (float)c->cmd_max;
        const float seen = (float)rpm / c->rpm_max * (float)c->cmd_max;
        float lo = h->hist[0][idx];
        float hi = lo;
        int k;
        for (k = 1; k < AUVMPC_THR_HIST; ++k) {
            lo = h->hist[k][idx] < lo ? h->hist[k][idx] : lo;
            hi = h->hist[k][idx] > hi ? h->hist[k][idx] : hi;
        }
        suspect = errors_up || seen < lo - tol || seen > hi + tol;
        h->suspect[idx] = suspect ? (uint8_t)(h->suspect[idx] + 1u) : 0u;
        if (h->suspect[idx] >= c->n_confirm) {
            if (fabsf(seen) < tol) {
                health_fail(h, idx, AUVMPC_THR_DEAD, 0.0f, 0.0f);
            } else {
                health_fail(h, idx, AUVMPC_THR_STUCK, 0.0f, seen);
            }
            return true;
        }
        if (!suspect && h->state[idx] == (uint8_t)AUVMPC_THR_OK) {
            /* the rotor follows its commands: does the current say the thrust its speed gives? (weak) */
            const float ratio = health_thrust_ratio(c, seen);
            const float want = c->current_max * ratio * sqrtf(ratio); /* ratio^1.5 */
            if (want > 0.05f * c->current_max) { /* thrust above about 14 % of full: the current tells */
                const float got = current - c->current_idle > 0.0f ? current - c->current_idle : 0.0f;
                const float g = health_two_thirds(got / want);
                h->weak_seen[idx] = g < c->weak_below ? (uint8_t)(h->weak_seen[idx] + 1u) : 0u;
                if (h->weak_seen[idx] >= c->n_confirm) {
                    health_fail(h, idx, AUVMPC_THR_WEAK, g > 1.0f ? 1.0f : g, 0.0f);
                    return true;
                }
            }
        }
    }
    return false;
#endif
}

bool auvmpc_thr_health_poll(auvmpc_thr_health_t *h, uint64_t now_us)
{
    bool changed = false;
    int i;
    if (h == NULL || !h->commanding || h->cfg.silent_us == 0u) {
        return false;
    }
    for (i = 0; i < AUVMPC_THR_N; ++i) {
        if (h->state[i] == (uint8_t)AUVMPC_THR_OK && h->status_us[i] != 0u && now_us > h->status_us[i] &&
            now_us - h->status_us[i] > (uint64_t)h->cfg.silent_us) {
            health_fail(h, i, AUVMPC_THR_SILENT, 0.0f, 0.0f);
            changed = true;
        }
    }
    return changed;
}

bool auvmpc_thr_health_operator(auvmpc_thr_health_t *h, int idx, bool failed)
{
    if (h == NULL || idx < 0 || idx >= AUVMPC_THR_N) {
        return false;
    }
    if (failed) {
        if (h->state[idx] != (uint8_t)AUVMPC_THR_OK) {
            return false;
        }
        health_fail(h, idx, AUVMPC_THR_OPERATOR, 0.0f, 0.0f);
        return true;
    }
    if (h->state[idx] == (uint8_t)AUVMPC_THR_OK) {
        return false;
    }
    h->state[idx] = (uint8_t)AUVMPC_THR_OK;
    h->gain[idx] = 1.0f;
    h->stuck_cmd[idx] = 0.0f;
    h->suspect[idx] = 0u;
    h->weak_seen[idx] = 0u;
    h->version++;
    return true;
}

bool auvmpc_thr_health_apply(auvmpc_thr_health_t *h, auvmpc_alloc_t *a)
{
    auvmpc_real_t gain[AUVMPC_THR_N];
    auvmpc_real_t fixed[AUVMPC_THR_N];
    int i;
    if (h == NULL || a == NULL || h->version == h->applied) {
        return false;
    }
    h->applied = h->version;
    for (i = 0; i < AUVMPC_THR_N; ++i) {
        gain[i] = (auvmpc_real_t)h->gain[i];
        fixed[i] = 0;
        if (h->state[i] == (uint8_t)AUVMPC_THR_STUCK) {
            (void)auvmpc_thruster_thrust(&a->curve, (auvmpc_real_t)h->stuck_cmd[i], &fixed[i]);
        }
    }
    if (auvmpc_alloc_set_health(a, gain, fixed) != AUVMPC_OK) {
        h->safe = true;
    }
    return true;
}

int auvmpc_thr_health_failed(const auvmpc_thr_health_t *h)
{
    int i;
    int n = 0;
    if (h == NULL) {
        return 0;
    }
    for (i = 0; i < AUVMPC_THR_N; ++i) {
        n += h->state[i] != (uint8_t)AUVMPC_THR_OK ? 1 : 0;
    }
    return n;
}
