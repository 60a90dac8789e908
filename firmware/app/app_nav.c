/*
 * Navigation of the firmware application: ODOMETRY intake (checks, pose and
 * velocity, the control clock and its restarts), the state estimator
 * (auvmpc/estimator.h: each new solution fused at its measurement time, the
 * estimate predicted to the control instant) and the water current told
 * by navigation (AUVMPC_WATER_CURRENT), whose freshness the control step
 * judges on the control clock. What the scheduler must do about an
 * ODOMETRY is returned to it as an event (app_nav_event_t).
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
 * last control step: the simulation restarted (ev->clock_back; the
 * scheduler restarts the schedule on the new clock, the estimator starts
 * again). (A message older than the last one but not than the last step is
 * taken without a step, so that a clock alternating backwards cannot step
 * every other time.) ev->nav_gap: how far the clock moved (UINT64_MAX: back). */
static void app_nav_clock(uint64_t time_usec, app_nav_event_t *ev)
{
    ev->nav_gap = time_usec >= app.nav.clock_us ? time_usec - app.nav.clock_us : UINT64_MAX;
    ev->clock_back = app.sched.have_step && time_usec < app.sched.last_step_us;
    if (ev->clock_back) {
        if (app.nav.cur_seen && app.nav.cur_clock_us > time_usec) {
            app.nav.cur_clock_us = time_usec; /* a current told on the old clock is kept on the new one */
        }
        (void)auvmpc_est_reset(&app.nav.est);
        app.nav.est_have_last = false;
        app.nav.est_pending = false;
        app.nav.est_cache_ok = false;
        app.nav.est_ok_us = time_usec;
    }
    app.nav.clock_us = time_usec;
}

/* Parameters of the estimator, in the order of app_nav_t.idx_est. */
static const char *const app_nav_est_params[12] = {"EST_ENABLE", "EST_NAV_LAT", "EST_SIG_XY", "EST_SIG_Z",
                                                   "EST_SIG_TH", "EST_SIG_PS", "EST_SIG_UVW", "EST_SIG_QR",
                                                   "EST_Q_CUR", "EST_GATE", "FS_NAV_CLK", "EST_HELD"};

void app_nav_init(void)
{
    auvmpc_est_config_t c;
    int i;
    for (i = 0; i < 12; ++i) {
        app.nav.idx_est[i] = auvmpc_params_find(app_nav_est_params[i]);
    }
    auvmpc_est_config_default(&c);
    (void)auvmpc_est_init(&app.nav.est, &app.sched.vehicle, &c);
}

/* The estimator's configuration from the parameters (replaced when one
 * changed): nav_sigma[i] is the parameter idx_est[app_nav_sigma_param[i]]. */
static void app_nav_est_config(void)
{
    static const uint8_t app_nav_sigma_param[AUVMPC_EST_NZ] = {2, 2, 3, 4, 5, 6, 6, 6, 7, 7};
    auvmpc_est_config_t c = app.nav.est.cfg;
    int i;
    for (i = 0; i < AUVMPC_EST_NZ; ++i) {
        c.nav_sigma[i] = (auvmpc_real_t)app_p(app.nav.idx_est[app_nav_sigma_param[i]]);
    }
    c.q_current = (auvmpc_real_t)app_p(app.nav.idx_est[8]);
    c.gate = (auvmpc_real_t)app_p(app.nav.idx_est[9]);
    if (memcmp(&c, &app.nav.est.cfg, sizeof c) != 0) {
        (void)auvmpc_est_set_config(&app.nav.est, &c); /* the parameters' ranges keep it valid */
    }
}

/* A solution new to the estimator waits for app_nav_after with its
 * measurement time. With EST_HELD a repeat of the last one is the same
 * solution (a lockstep host holds its source's between updates), not new. */
static void app_nav_keep(void)
{
    auvmpc_real_t z[AUVMPC_EST_NZ];
    memcpy(z, app.nav.eta, sizeof app.nav.eta);
    memcpy(z + AUVMPC_NDOF, app.nav.nu, sizeof app.nav.nu);
    if (app.nav.est_have_last && app_p(app.nav.idx_est[11]) != 0.0f && memcmp(z, app.nav.est_last, sizeof z) == 0) {
        return;
    }
    memcpy(app.nav.est_last, z, sizeof z);
    app.nav.est_have_last = true;
    app.nav.est_pending = true;
    app.nav.est_meas_t = (int64_t)app.nav.clock_us - (int64_t)(int32_t)(app_p(app.nav.idx_est[1]) * 1e6f + 0.5f);
}

app_nav_est_event_t app_nav_after(uint64_t next_us)
{
    app_nav_est_event_t ev = {false, false, false};
    uint32_t c0;
    if (!app.nav.est_on) {
        app.nav.est_ok_us = app.nav.clock_us; /* off: nothing to go stale */
        return ev;
    }
    c0 = app_ticks();
    if (app.nav.est_pending) {
        app_nav_est_config();
        app.nav.est_pending = false;
        app.nav.est_cache_ok = false;
        app.nav.est_result = (uint8_t)auvmpc_est_measure(&app.nav.est, app.nav.est_meas_t, app.nav.est_last,
                                                        app.nav.est_last + AUVMPC_NDOF);
        ev.fused_new = true;
        ev.rejected = app.nav.est_result == (uint8_t)AUVMPC_EST_REJ_GATE ||
                      app.nav.est_result == (uint8_t)AUVMPC_EST_REJ_OLD;
        app.nav.est_rejected += ev.rejected ? 1u : 0u;
        if (app.nav.est_result == (uint8_t)AUVMPC_EST_FUSED || app.nav.est_result == (uint8_t)AUVMPC_EST_STARTED) {
            app.nav.est_ok_us = app.nav.clock_us;
        }
    }
    ev.stale = app.nav.clock_us >= app.nav.est_ok_us &&
               app.nav.clock_us - app.nav.est_ok_us > (uint64_t)(app_p(app.sched.idx_fs_tmo) * 1e6f);
    if (!app.nav.est_cache_ok || app.nav.est_cache_t != (int64_t)next_us) {
        app.nav.est_cache_t = (int64_t)next_us;
        app.nav.est_cache_ok = auvmpc_est_estimate(&app.nav.est, (int64_t)next_us, app.nav.est_cache,
                                                   app.nav.est_cache + AUVMPC_NDOF,
                                                   app.nav.est_cache + AUVMPC_EST_NZ) == AUVMPC_OK;
    }
    app.nav.est_cost_acc += app_ticks() - c0;
    return ev;
}

bool app_nav_state(auvmpc_real_t eta[AUVMPC_NDOF], auvmpc_real_t nu[AUVMPC_NDOF], auvmpc_real_t cur_est[3],
                   uint32_t *ticks)
{
    const uint32_t c0 = app_ticks();
    bool used = false;
    if (app.nav.est_on && app.nav.est_cache_ok && app.nav.est_cache_t == (int64_t)app.nav.clock_us) {
        memcpy(eta, app.nav.est_cache, sizeof app.nav.eta); /* prepared after the last ODOMETRY */
        memcpy(nu, app.nav.est_cache + AUVMPC_NDOF, sizeof app.nav.nu);
        memcpy(cur_est, app.nav.est_cache + AUVMPC_EST_NZ, 3 * sizeof cur_est[0]);
        used = true;
    } else if (app.nav.est_on) {
        used = auvmpc_est_estimate(&app.nav.est, (int64_t)app.nav.clock_us, eta, nu, cur_est) == AUVMPC_OK;
    }
    if (!used) {
        memcpy(eta, app.nav.eta, sizeof app.nav.eta);
        memcpy(nu, app.nav.nu, sizeof app.nav.nu);
    }
    *ticks = app_ticks() - c0;
    app.nav.est_cost_acc += *ticks;
    return used;
}

void app_nav_applied(const auvmpc_real_t tau[AUVMPC_NDOF], bool told, const auvmpc_real_t cur[3])
{
    if (app.nav.est_on) {
        (void)auvmpc_est_tell_current(&app.nav.est, told, cur);
        (void)auvmpc_est_input(&app.nav.est, (int64_t)app.nav.clock_us, tau);
        app.nav.est_cache_ok = false;
    }
}

uint32_t app_nav_est_cost(void)
{
    const uint32_t c = app.nav.est_cost_acc;
    app.nav.est_cost_acc = 0u;
    return c;
}

app_nav_event_t app_on_odometry(const mavlink_message_t *m)
{
    mavlink_odometry_t o;
    float qn;
    app_nav_event_t ev;
    memset(&ev, 0, sizeof ev);
    ev.c_in = app_ticks();
    mavlink_msg_odometry_decode(m, &o);
    if (!app_nav_check(&o, &qn)) {
        app.cnt.odometry_rejected++;
        return ev;
    }
    ev.accepted = true;
    app.cnt.odometry_received++;
    app_nav_take(&o, qn);
    app.nav.nav_real_us = auvmpc_hal_time_us();
    app_nav_clock(o.time_usec, &ev);
    app.nav.est_on = app_p(app.nav.idx_est[0]) != 0.0f;
    if (app.nav.est_on) {
        app_nav_keep();
    }
    if (!app.nav.nav_seen) {
        app.nav.nav_seen = true;
        app.nav.est_ok_us = app.nav.clock_us;
        ev.first = true; /* the modes' hold starts at this pose (app_hold_pose_here) */
    }
    return ev;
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
