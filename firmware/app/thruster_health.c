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
    cfg->lag_s = 0.1f;
    cfg->rpm_tol = 0.2f;
    cfg->weak_below = 0.8f;
    cfg->cmd_max = 8191;
    cfg->deadband = 300;
    cfg->silent_us = 1000000u;
    cfg->n_confirm = 2u;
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
        h->expect[i] = 0.0f;
        h->cmd[i] = 0.0f;
        h->status_us[i] = 0u;
        h->errors[i] = 0u;
        h->suspect[i] = 0u;
        h->weak_seen[i] = 0u;
        h->state[i] = (uint8_t)AUVMPC_THR_OK;
        h->gain[i] = 1.0f;
        h->stuck_cmd[i] = 0.0f;
    }
    h->cmd_us = 0u;
    h->version = 0u;
    h->commanding = false;
}

static void health_advance(auvmpc_thr_health_t *h, uint64_t now_us)
{
    int i;
    float a = 0.0f;
    if (now_us > h->cmd_us && h->cfg.lag_s > 0.0f) {
        const float dt = (float)(now_us - h->cmd_us) * 1e-6f;
        a = expf(-dt / h->cfg.lag_s);
    }
    if (now_us < h->cmd_us) {
        return; /* time went back: keep the expectation */
    }
    if (now_us == h->cmd_us && h->cfg.lag_s > 0.0f) {
        a = 1.0f;
    }
    for (i = 0; i < AUVMPC_THR_N; ++i) {
        h->expect[i] = h->cmd[i] + (h->expect[i] - h->cmd[i]) * a;
    }
    h->cmd_us = now_us;
}

void auvmpc_thr_health_command(auvmpc_thr_health_t *h, const int16_t cmd[AUVMPC_THR_N], uint64_t now_us)
{
    int i;
    if (h == NULL) {
        return;
    }
    health_advance(h, now_us);
    h->commanding = false;
    for (i = 0; i < AUVMPC_THR_N; ++i) {
        h->cmd[i] = cmd != NULL ? (float)cmd[i] : 0.0f;
        h->commanding = h->commanding || h->cmd[i] != 0.0f;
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

bool auvmpc_thr_health_status(auvmpc_thr_health_t *h, int idx, uint32_t error_count, int32_t rpm, float current,
                              uint64_t now_us)
{
    const auvmpc_thr_health_cfg_t *c;
    float expect_rpm;
    bool suspect;
    bool errors_up;
    if (h == NULL || idx < 0 || idx >= AUVMPC_THR_N || !isfinite(current)) {
        return false;
    }
    c = &h->cfg;
    errors_up = h->status_us[idx] != 0u && error_count > h->errors[idx];
    h->errors[idx] = error_count;
    h->status_us[idx] = now_us;
    if (h->state[idx] != (uint8_t)AUVMPC_THR_OK && h->state[idx] != (uint8_t)AUVMPC_THR_WEAK) {
        return false; /* latched until the operator clears it; a weak one is still watched */
    }
    health_advance(h, now_us);
    expect_rpm = c->rpm_max * h->expect[idx] / (float)c->cmd_max;
    suspect = errors_up || fabsf((float)rpm - expect_rpm) > c->rpm_tol * c->rpm_max;
    h->suspect[idx] = suspect ? (uint8_t)(h->suspect[idx] + 1u) : 0u;
    if (h->suspect[idx] >= c->n_confirm) {
        if (fabsf((float)rpm) < c->rpm_tol * c->rpm_max) {
            health_fail(h, idx, AUVMPC_THR_DEAD, 0.0f, 0.0f);
        } else {
            health_fail(h, idx, AUVMPC_THR_STUCK, 0.0f, (float)rpm / c->rpm_max * (float)c->cmd_max);
        }
        return true;
    }
    if (!suspect && h->state[idx] == (uint8_t)AUVMPC_THR_OK) {
        /* the rpm follows: does the current say the thrust does? (weak) */
        const float ratio = health_thrust_ratio(c, h->expect[idx]);
        const float want = c->current_max * powf(ratio, 1.5f);
        if (want > 0.05f * c->current_max) { /* thrust above about 14 % of full: the current tells */
            const float got = current - c->current_idle > 0.0f ? current - c->current_idle : 0.0f;
            const float g = powf(got / want, 2.0f / 3.0f);
            h->weak_seen[idx] = g < c->weak_below ? (uint8_t)(h->weak_seen[idx] + 1u) : 0u;
            if (h->weak_seen[idx] >= c->n_confirm) {
                health_fail(h, idx, AUVMPC_THR_WEAK, g > 1.0f ? 1.0f : g, 0.0f);
                return true;
            }
        }
    }
    return false;
}

bool auvmpc_thr_health_poll(auvmpc_thr_health_t *h, uint64_t now_us)
{
    bool changed = false;
    int i;
    if (h == NULL || !h->commanding) {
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
