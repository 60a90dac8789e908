/*
 * Navigation of the firmware application: ODOMETRY intake (checks, pose and
 * velocity, the control clock and its restarts) and the water current told
 * by navigation (AUVMPC_WATER_CURRENT), whose freshness the control step
 * judges on the control clock.
 */
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"
#include "attitude.h"

/* Whether an ODOMETRY can be taken: frames the firmware knows, every field
 * finite and within the sanity limits, a quaternion of about unit norm.
 * qn: its squared norm (attitude.h, the decode the host binds). */
static bool app_nav_check(const mavlink_odometry_t *o, float *qn)
{
    bool ok;
    int i;
    float q[4]; /* aligned copy (the message struct is packed) */
    ok = (o->frame_id == MAV_FRAME_LOCAL_NED || o->frame_id == MAV_FRAME_LOCAL_FRD) &&
         (o->child_frame_id == MAV_FRAME_BODY_FRD || o->child_frame_id == MAV_FRAME_BODY_NED);
    ok = ok && app_finite_range(o->x, APP_NAV_POS_MAX) && app_finite_range(o->y, APP_NAV_POS_MAX) &&
         app_finite_range(o->z, APP_NAV_POS_MAX);
    ok = ok && app_finite_range(o->vx, APP_NAV_VEL_MAX) && app_finite_range(o->vy, APP_NAV_VEL_MAX) &&
         app_finite_range(o->vz, APP_NAV_VEL_MAX);
    ok = ok && app_finite_range(o->rollspeed, APP_NAV_RATE_MAX) &&
         app_finite_range(o->pitchspeed, APP_NAV_RATE_MAX) && app_finite_range(o->yawspeed, APP_NAV_RATE_MAX);
    for (i = 0; i < 4; ++i) {
        ok = ok && app_finite_range(o->q[i], 2.0f);
    }
    memcpy(q, o->q, sizeof q);
    *qn = ok ? auvmpc_attitude_norm2(q) : 0.0f;
    return ok && *qn >= 0.81f && *qn <= 1.21f;
}

/* The pose (pitch and yaw of the normalised quaternion, attitude.h; roll for
 * telemetry) and the body velocity of a checked ODOMETRY. */
static void app_nav_take(const mavlink_odometry_t *o, float qn)
{
    float q[4]; /* aligned copy (the message struct is packed) */
    float att[3]; /* pitch, yaw, roll */
    memcpy(q, o->q, sizeof q);
    auvmpc_attitude_decode(q, qn, att);
    app.nav.eta[0] = (auvmpc_real_t)o->x;
    app.nav.eta[1] = (auvmpc_real_t)o->y;
    app.nav.eta[2] = (auvmpc_real_t)o->z;
    app.nav.eta[3] = (auvmpc_real_t)att[0];
    app.nav.eta[4] = (auvmpc_real_t)att[1];
    app.nav.roll = att[2];
    app.nav.nu[0] = (auvmpc_real_t)o->vx;
    app.nav.nu[1] = (auvmpc_real_t)o->vy;
    app.nav.nu[2] = (auvmpc_real_t)o->vz;
    app.nav.nu[3] = (auvmpc_real_t)o->pitchspeed;
    app.nav.nu[4] = (auvmpc_real_t)o->yawspeed;
    app.nav.rollspeed = o->rollspeed;
}

/* The control clock moves to an ODOMETRY's time_usec. Back to before the
 * last control step: the simulation restarted, the schedule restarts on the
 * new clock. (A message older than the last one but not than the last step
 * is taken without a step, so that a clock alternating backwards cannot
 * step every other time.) @return how far the clock moved (UINT64_MAX: back). */
static uint64_t app_nav_clock(uint64_t time_usec)
{
    const uint64_t nav_gap = time_usec >= app.nav.clock_us ? time_usec - app.nav.clock_us : UINT64_MAX;
    if (app.sched.have_step && time_usec < app.sched.last_step_us) {
        app.sched.have_step = false;
        /* A trajectory started later on the old clock starts now on the new one. */
        if (app.modes.running && !app.modes.paused && app.modes.traj_t0_us > time_usec) {
            app.modes.traj_t0_us = time_usec;
        }
        if (app.nav.cur_seen && app.nav.cur_clock_us > time_usec) {
            app.nav.cur_clock_us = time_usec; /* a current told on the old clock is kept on the new one */
        }
        app_statustext(MAV_SEVERITY_NOTICE, "navigation clock went back: schedule restarted");
    }
    app.nav.clock_us = time_usec;
    return nav_gap;
}

void app_on_odometry(const mavlink_message_t *m)
{
    mavlink_odometry_t o;
    float qn;
    uint64_t nav_gap;
    const uint32_t c_in = app_ticks();
    mavlink_msg_odometry_decode(m, &o);
    if (!app_nav_check(&o, &qn)) {
        app.cnt.odometry_rejected++;
        return;
    }
    app.cnt.odometry_received++;
    app_nav_take(&o, qn);
    app.nav.nav_real_us = auvmpc_hal_time_us();
    nav_gap = app_nav_clock(o.time_usec);
    if (!app.nav.nav_seen) {
        app.nav.nav_seen = true;
        memcpy(app.modes.hold, app.nav.eta, sizeof app.modes.hold);
        app.modes.hold[3] = AUVMPC_R(0.0);
    }
    if (app.sched.failsafe) {
        app_failsafe_recover(nav_gap);
    }
    app_sched_on_navigation(c_in);
}

void app_on_water_current(const mavlink_message_t *m)
{
    mavlink_auvmpc_water_current_t c;
    mavlink_msg_auvmpc_water_current_decode(m, &c);
    if (!app_finite_range(c.vn, 10.0f) || !app_finite_range(c.ve, 10.0f) || !app_finite_range(c.vd, 10.0f)) {
        app.cnt.odometry_rejected++;
        return;
    }
    if (c.quality == 0u) {
        app.nav.cur_seen = false;
        return;
    }
    app.nav.cur_ned[0] = (auvmpc_real_t)c.vn;
    app.nav.cur_ned[1] = (auvmpc_real_t)c.ve;
    app.nav.cur_ned[2] = (auvmpc_real_t)c.vd;
    app.nav.cur_seen = true;
    app.nav.cur_clock_us = app.nav.clock_us;
}
