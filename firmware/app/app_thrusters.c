/*
 * The application's side of failed thrusters (docs/thrusters.md, "Failed
 * thrusters"): after each thruster command, the link's health; on a change
 * a STATUSTEXT and the MPC's inner input bounds shrunk to what the remaining
 * thrusters produce (the parameters' bounds when all are healthy).
 */
#include "app_ctx.h"

#include "mavlink_cfg.h"

void app_thruster_health_poll(void)
{
    uint32_t version = app.sched.health_version; /* the source answers only when it has a newer one */
    uint8_t failed = 0u;
    bool safe = false;
    float lo[AUVMPC_NDOF];
    float hi[AUVMPC_NDOF];
    auvmpc_settings_t s;
    char num[4] = {'0', '\0', '\0', '\0'};
    int j;
    int n_failed = 0;
    if (app.sched.health_fn == NULL ||
        !app.sched.health_fn(app.sched.health_ctx, &version, &failed, &safe, lo, hi) ||
        version == app.sched.health_version) {
        return;
    }
    app.sched.health_version = version;
    app.sched.thr_failed = failed;
    for (j = 0; j < 8; ++j) {
        n_failed += ((unsigned)failed >> (unsigned)j) & 1u ? 1 : 0;
    }
    num[0] = (char)('0' + n_failed);
    if (safe) {
        app_statustext3(MAV_SEVERITY_CRITICAL, "thrusters: ", num, " failed, the rest cannot fly: all stopped");
        return;
    }
    s = app.sched.settings; /* the parameters' bounds, shrunk to the remaining set's */
    for (j = 0; j < AUVMPC_NDOF; ++j) {
        const auvmpc_real_t l = (auvmpc_real_t)lo[j];
        const auvmpc_real_t h = (auvmpc_real_t)hi[j];
        s.inner.u_min[j] = s.inner.u_min[j] > l ? s.inner.u_min[j] : l;
        s.inner.u_max[j] = s.inner.u_max[j] < h ? s.inner.u_max[j] : h;
    }
    if (app.sched.ctl_ok && auvmpc_controller_set_settings(&app.sched.controller, &s) != AUVMPC_OK) {
        app_statustext(MAV_SEVERITY_WARNING, "thrusters: the remaining set's bounds were refused");
    }
    app_statustext3(n_failed > 0 ? MAV_SEVERITY_CRITICAL : MAV_SEVERITY_NOTICE, "thrusters: ", num,
                    n_failed > 0 ? " failed, reallocated over the rest" : " failed");
}
