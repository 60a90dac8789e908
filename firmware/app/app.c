/*
 * The auvmpc firmware application's public API (app.h): the one context
 * object (app_ctx.h), start-up from storage and the calls a port makes
 * besides the poll loop (app_sched.c). The modules, each owning a part of
 * the context:
 *
 *   app_sched.c       scheduler: poll loop, receive and dispatch, control step, failsafe
 *   app_nav.c         navigation: ODOMETRY intake, its clock, the told current
 *   app_modes.c       modes: arm, POSHOLD/AUTO/GUIDED/CIRCLE/MANUAL, the reference
 *   app_command.c     commands: COMMAND_LONG/INT, SET_MODE, TIMESYNC, FTP
 *   app_mission.c     mission: items, upload and download protocol, origin
 *   app_store.c       storage image: parameters, key, origin, mission
 *   app_param_link.c  parameter link: the PARAM_* protocol (params.c is the table)
 *   app_telemetry.c   telemetry: streams, rates, STATUSTEXT, requested messages
 *   app_signing.c     MAVLink 2 signing
 *
 * Glue only: every computation beyond bookkeeping is in the core library or
 * trajectory.c.
 */
#include "app.h"

#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"

app_t app;

void auvmpc_app_init(void)
{
    bool loaded;
    memset(&app, 0, sizeof app);
    app_sched_init();
    app_modes_init();
    app_mission_init();
    app_telemetry_init();
    app_param_link_init();
    loaded = app_store_boot();
    if (!app_apply_settings()) {
        auvmpc_params_defaults(&app.par.params);
        loaded = false;
        if (!app_apply_settings()) {
            app.sched.ctl_ok = false;
        }
    }
    app_signing_apply();
    app_origin_apply();
    app_mission_rebuild();
    app_send_heartbeat();
    app_statustext(MAV_SEVERITY_INFO, loaded ? "auvmpc-fw up: stored parameters"
                                             : (app.sign.locked ? "auvmpc-fw up: defaults, storage lost"
                                                                : "auvmpc-fw up: defaults"));
    app_send_boot_text(); /* the project's name and version, the MAVLink face */
    app_store_report();
    if (app.store.repaired) {
        (void)app_store_save(); /* both copies whole again */
    }
    if (!app.sched.ctl_ok) {
        app_statustext(MAV_SEVERITY_CRITICAL, "controller init failed");
    }
}

void auvmpc_app_link_restart(void)
{
    /* A frame cut off by the old peer must not swallow the new peer's first one. */
    mavlink_reset_channel_status(APP_CHAN);
}

void auvmpc_app_set_actuator_sink(auvmpc_app_actuator_fn fn, void *ctx)
{
    app.sched.sink = fn;
    app.sched.sink_ctx = ctx;
}

void auvmpc_app_set_health_source(auvmpc_app_health_fn fn, void *ctx)
{
    app.sched.health_fn = fn;
    app.sched.health_ctx = ctx;
}

void auvmpc_app_set_esc_source(auvmpc_app_esc_fn fn, void *ctx)
{
    app.tel.esc_fn = fn;
    app.tel.esc_ctx = ctx;
}

float auvmpc_app_param(const char *name)
{
    const int idx = auvmpc_params_find(name);
    if (idx < 0) {
        const uint32_t quiet_nan = 0x7FC00000u;
        float v;
        memcpy(&v, &quiet_nan, sizeof v);
        return v;
    }
    return app.par.params.value[idx];
}

void auvmpc_app_shutdown(void)
{
    app.modes.armed = false;
    app.modes.running = false;
    app_zero_tau();
    app.sched.sink_repeats++;
    app_output();
    if (app.sign.keyed) {
        app_store_save(); /* keep the signing clock: replays from before stay stale */
    }
    app_statustext(MAV_SEVERITY_NOTICE, "auvmpc-fw shutting down");
}
