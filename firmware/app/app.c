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

/* The parameters' settings to the controller (the scheduler's), then the system id (the parameter link's). */
static bool app_apply(void)
{
    if (!app_apply_settings()) {
        return false;
    }
    app_param_applied();
    return true;
}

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
    if (!app_apply()) {
        app_param_defaults();
        loaded = false;
        (void)app_apply(); /* refused: ctl_ok stays false (said below) */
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

/* The sinks and sources (auvmpc_app_set_actuator_sink, _health_source,
 * _esc_source) are set in their owners' files, app_sched.c and app_telemetry.c. */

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
    app_modes_stop();
    app_zero_now();
    if (app.sign.keyed) {
        app_store_save(); /* keep the signing clock: replays from before stay stale */
    }
    app_statustext(MAV_SEVERITY_NOTICE, "auvmpc-fw shutting down");
}
