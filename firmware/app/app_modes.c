/*
 * Flight modes of the firmware application: arming, POSHOLD, AUTO (the
 * mission), CIRCLE (the paper's spiral), GUIDED (a path to a target, also
 * SET_POSITION_TARGET_LOCAL_NED and _GLOBAL_INT, guided_target.h) and MANUAL
 * (MANUAL_CONTROL sticks), and the reference each gives the control step.
 */
#include "appmath.h"
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"
#include "guided_target.h"

static void app_spiral(auvmpc_ref_spiral_t *s)
{
    s->radius = (auvmpc_real_t)app_p(app.modes.idx_spi[0]);
    s->omega = (auvmpc_real_t)app_p(app.modes.idx_spi[1]);
    s->vz = (auvmpc_real_t)app_p(app.modes.idx_spi[2]);
    s->cx = (auvmpc_real_t)app_p(app.modes.idx_spi[3]);
    s->cy = (auvmpc_real_t)app_p(app.modes.idx_spi[4]);
    s->z0 = (auvmpc_real_t)app_p(app.modes.idx_spi[5]);
}

/* Trajectory time at control clock t_us, seconds. */
static auvmpc_real_t app_traj_time(uint64_t t_us)
{
    const uint64_t at = app.modes.paused ? app.modes.pause_us : t_us;
    return at > app.modes.traj_t0_us ? (auvmpc_real_t)(at - app.modes.traj_t0_us) * AUVMPC_R(1e-6) : AUVMPC_R(0.0);
}

/* MANUAL: the moving reference dt seconds ahead: the sticks' velocities
 * (surge and sway along the reference's heading, heave, yaw rate) carried
 * on from man_pose, level. */
static void app_manual_sample(auvmpc_real_t dt, auvmpc_real_t eta[AUVMPC_NDOF])
{
    const auvmpc_real_t psi = app.modes.man_pose[4];
    const auvmpc_real_t c = APP_COS(psi), sn = APP_SIN(psi);
    const auvmpc_real_t u = (auvmpc_real_t)app.modes.man_vel[0], v = (auvmpc_real_t)app.modes.man_vel[1];
    eta[0] = app.modes.man_pose[0] + (c * u - sn * v) * dt;
    eta[1] = app.modes.man_pose[1] + (sn * u + c * v) * dt;
    eta[2] = app.modes.man_pose[2] + (auvmpc_real_t)app.modes.man_vel[2] * dt;
    eta[2] = eta[2] > AUVMPC_R(0.0) ? eta[2] : AUVMPC_R(0.0); /* no reference above the surface */
    eta[3] = AUVMPC_R(0.0);
    eta[4] = psi + (auvmpc_real_t)app.modes.man_vel[3] * dt;
}

/* The pilot modes' reference (docs/protocol.md, "Pilot modes"): what the
 * vehicle holds when the sticks are neutral. MANUAL holds the pose;
 * STABILIZE and ACRO the attitude (the reference's position follows the
 * vehicle); ALT_HOLD the depth and attitude; SURFACE ascends at MAN_SPEED
 * (the sticks ignored) to z = 0 and stays there, heading held. */
static void app_pilot_anchor(void)
{
    const uint32_t pm = app.modes.pilot_mode;
    if (pm == APP_MODE_MANUAL) {
        return;
    }
    app.modes.man_pose[0] = app.nav.eta[0];
    app.modes.man_pose[1] = app.nav.eta[1];
    if (pm == APP_MODE_SURFACE) {
        app.modes.man_vel[0] = 0.0f;
        app.modes.man_vel[1] = 0.0f;
        app.modes.man_vel[2] = -app_p(app.modes.idx_man_speed);
        app.modes.man_vel[3] = 0.0f;
        if (app.modes.man_pose[2] > app.nav.eta[2]) {
            app.modes.man_pose[2] = app.nav.eta[2]; /* never a reference deeper than the vehicle */
        }
    } else if (pm != APP_MODE_ALT_HOLD) {
        app.modes.man_pose[2] = app.nav.eta[2];
    }
}

/* MANUAL: advance man_pose by one step, on a leash of 2 s of full-stick
 * travel from the vehicle (a vehicle that cannot follow is not run away from). */
static void app_manual_advance(auvmpc_real_t ts)
{
    auvmpc_real_t next[AUVMPC_NDOF];
    auvmpc_real_t d[3], dist, leash;
    int k;
    app_pilot_anchor();
    app_manual_sample(ts, next);
    leash = (auvmpc_real_t)(2.0f * app_p(app.modes.idx_man_speed));
    for (k = 0; k < 3; ++k) {
        d[k] = next[k] - app.nav.eta[k];
    }
    dist = APP_SQRT(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (dist > leash && dist > AUVMPC_R(0.0)) {
        for (k = 0; k < 3; ++k) {
            next[k] = app.nav.eta[k] + d[k] * leash / dist;
        }
    }
    next[4] = app.nav.eta[4] + auvmpc_wrap_pi(next[4] - app.nav.eta[4]);
    memcpy(app.modes.man_pose, next, sizeof next);
}

/* The reference of this control step (reference.h): the pose now and the
 * horizon. The spiral and paths (mission, guided) come from the core's
 * reference module; MANUAL's moving pose from the sticks. */
void app_build_reference(auvmpc_real_t ref_now[AUVMPC_NDOF], auvmpc_real_t *eta_ref)
{
    const int np = app.sched.settings.outer.np < AUVMPC_NP_MAX ? app.sched.settings.outer.np : AUVMPC_NP_MAX;
    const auvmpc_real_t dt = app.modes.paused ? AUVMPC_R(0.0) : app.sched.settings.ts;
    int k;
    if (app.modes.running && app.modes.running_source == APP_SRC_SPIRAL) {
        auvmpc_ref_spiral_t s;
        app_spiral(&s);
        auvmpc_ref_spiral_horizon(&s, app_traj_time(app.nav.clock_us), dt, np, app.nav.eta[4], ref_now,
                                  eta_ref);
    } else if (app.modes.running && app.modes.running_source == APP_SRC_MANUAL) {
        auvmpc_real_t prev_psi;
        if (!app.modes.paused) {
            app_manual_advance(app.sched.settings.ts);
        }
        app_manual_sample(AUVMPC_R(0.0), ref_now);
        prev_psi = app.nav.eta[4] + auvmpc_wrap_pi(ref_now[4] - app.nav.eta[4]);
        ref_now[4] = prev_psi;
        for (k = 0; k < np; ++k) {
            auvmpc_real_t *row = &eta_ref[k * AUVMPC_NDOF];
            app_manual_sample(dt * (auvmpc_real_t)(k + 1), row);
            row[4] = prev_psi + auvmpc_wrap_pi(row[4] - prev_psi);
            prev_psi = row[4];
        }
    } else if (app.modes.running && (app.modes.running_source == APP_SRC_GUIDED ||
                                      (app.modes.running_source == APP_SRC_MISSION && app.modes.leg_direct))) {
        /* the direct path (trajectory.h), rows at now + k dt, yaw unwrapped along them */
        const auvmpc_real_t t = app_traj_time(app.nav.clock_us);
        auvmpc_real_t prev_psi;
        const auvmpc_traj_direct_t *nx = app.modes.running_source == APP_SRC_MISSION && app.modes.join_item > 0u
                                             ? &app.modes.direct_next : NULL; /* AUTO's joined corner */
        auvmpc_traj_chain_sample(&app.modes.direct, nx, t, ref_now);
        prev_psi = app.nav.eta[4] + auvmpc_wrap_pi(ref_now[4] - app.nav.eta[4]);
        ref_now[4] = prev_psi;
        for (k = 0; k < np; ++k) {
            auvmpc_real_t *row = &eta_ref[k * AUVMPC_NDOF];
            auvmpc_traj_chain_sample(&app.modes.direct, nx, t + dt * (auvmpc_real_t)(k + 1), row);
            row[4] = prev_psi + auvmpc_wrap_pi(row[4] - prev_psi);
            prev_psi = row[4];
        }
    } else if (app.modes.running) {
        auvmpc_ref_path_update(&app.modes.path, dt, app.nav.eta, np, ref_now, eta_ref);
    } else {
        /* holding: every row the hold pose, yaw within pi of the vehicle's */
        memcpy(ref_now, app.modes.hold, sizeof app.modes.hold);
        ref_now[4] = app.nav.eta[4] + auvmpc_wrap_pi(app.modes.hold[4] - app.nav.eta[4]);
        for (k = 0; k < np; ++k) {
            memcpy(&eta_ref[k * AUVMPC_NDOF], ref_now, AUVMPC_NDOF * sizeof *ref_now);
        }
    }
}

/* The path limits from the MIS_* parameters. */
static void app_path_limits(auvmpc_ref_limits_t *l)
{
    l->speed = (auvmpc_real_t)(app.modes.speed_override > 0.0f ? app.modes.speed_override
                                                                : app_p(app.modes.idx_mis_speed));
    l->accel = (auvmpc_real_t)app_p(app.modes.idx_mis_lim[0]);
    l->jerk = (auvmpc_real_t)app_p(app.modes.idx_mis_lim[1]);
    l->yaw_rate = (auvmpc_real_t)app_p(app.modes.idx_mis_lim[2]);
    l->pitch_rate = (auvmpc_real_t)app_p(app.modes.idx_mis_lim[3]);
    l->blend = (auvmpc_real_t)app_p(app.modes.idx_mis_lim[4]);
    l->leash = (auvmpc_real_t)app_p(app.modes.idx_mis_lim[5]);
}

static void app_guided_here(void);

uint8_t app_cmd_arm(float p1)
{
    if (p1 == 0.0f) {
        if (app.modes.armed) {
            app.modes.armed = false;
            app.modes.speed_override = 0.0f; /* DO_CHANGE_SPEED lasts until a disarm */
            app.modes.running = false;
            app.modes.paused = false;
            /* the scheduler zeroes tau at its next output (app_output); a tau it held at a failsafe is
             * never restored: arming is refused in failsafe, so its recovery finds the vehicle disarmed */
            app_statustext(MAV_SEVERITY_INFO, "disarmed");
        }
        return MAV_RESULT_ACCEPTED;
    }
    if (p1 != 1.0f) {
        return MAV_RESULT_DENIED;
    }
    if (!app.sched.ctl_ok) {
        app_statustext(MAV_SEVERITY_WARNING, "arm refused: controller not initialised");
        return MAV_RESULT_FAILED;
    }
    if (!app.nav.nav_seen || app.sched.failsafe) {
        app_statustext(MAV_SEVERITY_WARNING, "arm refused: no navigation");
        return MAV_RESULT_TEMPORARILY_REJECTED;
    }
    if (!app.modes.armed) {
        const bool pilot = app.modes.running && app.modes.running_source == APP_SRC_MANUAL;
        const bool guided = app.modes.running && app.modes.running_source == APP_SRC_GUIDED;
        app.modes.arms++; /* the scheduler resets the controller after this message (app_sched.c) */
        app_hold_pose_here();
        app.modes.running = pilot; /* a pilot mode set while disarmed stays (ArduSub's way); else POSHOLD */
        app.modes.paused = false;
        memcpy(app.modes.man_pose, app.modes.hold, sizeof app.modes.man_pose);
        memset(app.modes.man_vel, 0, sizeof app.modes.man_vel);
        app.modes.man_last_us = auvmpc_hal_time_us();
        app.modes.man_seen = false;
        app.modes.armed = true;
        if (guided) {
            app_guided_here(); /* GUIDED chosen disarmed: holding where it is until a target comes */
        }
        app_statustext(MAV_SEVERITY_INFO, (pilot || guided) ? "armed" : "armed: holding position");
    }
    return MAV_RESULT_ACCEPTED;
}

/* Start the trajectory of a source from the pose now. */
static void app_start_source(uint8_t src)
{
    app.modes.running_source = src;
    app.modes.traj_t0_us = app.nav.clock_us;
    app.modes.paused = false;
    app.modes.running = true;
}

static uint8_t app_start_trajectory(uint8_t src)
{
    if (!app.modes.armed) {
        app_statustext(MAV_SEVERITY_WARNING, "start refused: disarmed");
        return MAV_RESULT_TEMPORARILY_REJECTED;
    }
    if (src == APP_SRC_MISSION && app.mis.mission_count <= app_mission_nav_first()) {
        app_statustext(MAV_SEVERITY_WARNING, "start refused: no mission");
        return MAV_RESULT_DENIED;
    }
    app.modes.leg_direct = false;
    if (src == APP_SRC_MISSION) {
        /* the path from the pose now through the mission (app_auto_leg) */
        const auvmpc_err_t err = app_auto_leg(app_mission_nav_first());
        if (err != AUVMPC_OK) {
            app.modes.leg_direct = false;
            app_statustext3(MAV_SEVERITY_WARNING, "start refused: mission path: ", auvmpc_err_str(err), "");
            return MAV_RESULT_DENIED;
        }
    }
    app_start_source(src);
    if (src == APP_SRC_MISSION) {
        app.modes.mission_starts++; /* the mission's event: it restarts at item 0 (app_mission_sync) */
    }
    app_statustext(MAV_SEVERITY_INFO,
                   src == APP_SRC_SPIRAL ? "trajectory started: spiral" : "trajectory started: mission");
    return MAV_RESULT_ACCEPTED;
}

uint8_t app_cmd_start(void)
{
    const uint8_t src = (uint8_t)app_p(app.modes.idx_traj_source);
    const bool mission = src == 1u || (src == 2u && app.mis.mission_count > app_mission_nav_first());
    return app_start_trajectory(mission ? APP_SRC_MISSION : APP_SRC_SPIRAL);
}

void app_hold_pose_here(void)
{
    memcpy(app.modes.hold, app.nav.eta, sizeof app.modes.hold);
    app.modes.hold[3] = AUVMPC_R(0.0);
}

/* Hold the pose where the vehicle is (POSHOLD). */
void app_hold_here(void)
{
    app.modes.running = false;
    app.modes.paused = false;
    app_hold_pose_here();
}

/* GUIDED: a path from the pose now to target at speed (m/s; <= 0: GUID_SPEED). */
void app_guided_go(const auvmpc_traj_waypoint_t *target, float speed)
{
    auvmpc_ref_limits_t lim;
    auvmpc_real_t to[3];
    auvmpc_err_t err;
    app.modes.guided_wp = *target;
    app.modes.guided_wp.accept_radius = AUVMPC_R(0.0);
    app.modes.guided_speed = speed > 0.0f ? (speed > 5.0f ? 5.0f : speed)
                             : (app.modes.speed_override > 0.0f ? app.modes.speed_override
                                                                : app_p(app.modes.idx_guid_speed));
    app.modes.guided_reached = false;
    /* A direct path to the point (trajectory.h), at the guided speed with
     * the mission's acceleration and yaw-rate limits, turning while it
     * translates; the heading of the way there (NaN) unless the target is
     * where the vehicle is, where it keeps its heading. */
    app_path_limits(&lim);
    lim.speed = (auvmpc_real_t)app.modes.guided_speed;
    to[0] = target->x;
    to[1] = target->y;
    to[2] = target->z > AUVMPC_R(0.0) ? target->z : AUVMPC_R(0.0); /* not above the surface */
    err = auvmpc_traj_direct_plan(&app.modes.direct, &lim, app.nav.eta, to,
                                  target->yaw == target->yaw ? target->yaw : (auvmpc_real_t)NAN);
    if (err != AUVMPC_OK) {
        app_statustext3(MAV_SEVERITY_WARNING, "guided: no path to the target: ", auvmpc_err_str(err),
                        "; holding");
        app.modes.running_source = APP_SRC_GUIDED;
        app_hold_here();
        return;
    }
    app_start_source(APP_SRC_GUIDED);
}

#define APP_AUTO_TURN_MAX AUVMPC_R(0.785) /* rad: a larger turn at a leg's start is flown direct */

/* The horizontal bearing from (ax, ay) to b into *psi; false (psi kept) under 0.5 m. */
static bool app_bearing(auvmpc_real_t ax, auvmpc_real_t ay, const auvmpc_traj_waypoint_t *b, auvmpc_real_t *psi)
{
    const auvmpc_real_t dx = b->x - ax, dy = b->y - ay;
    if (dx * dx + dy * dy < AUVMPC_R(0.25)) {
        return false;
    }
    *psi = APP_ATAN2(dy, dx);
    return true;
}

auvmpc_err_t app_auto_leg(uint16_t from)
{
    const auvmpc_traj_waypoint_t *w = app.mis.mission;
    const app_item_t *raw = app.mis.mission_raw;
    auvmpc_ref_limits_t lim;
    auvmpc_real_t psi = app.nav.eta[4], b = psi;
    uint16_t j = from;
    bool corner = false; /* the run below ends at a corner to join */
    auvmpc_err_t err;
    const bool shift = app.modes.leg_direct && app.modes.join_item == from && from > 0u; /* the joined line on */
    const uint64_t t0 = app.modes.traj_t0_us;
    app_path_limits(&lim);
    app_leg_speed(from, &lim); /* the mission's DO_CHANGE_SPEED before it */
    app.modes.traj_t0_us = app.nav.clock_us;
    app.modes.leg_end = from;
    app.modes.path_item0 = from;
    app.modes.leg_direct = true;
    app.modes.join_item = 0u;
    if (from >= app.mis.mission_count) {
        return AUVMPC_ERR_SETTING;
    }
    if (app_p(app.modes.idx_mis_parts) == 0.0f) {
        /* MIS_PARTS 0: one path from the pose now through every item (what the host's reference plans) */
        j = (uint16_t)(app_mission_speed_next(from) - 1u); /* up to a DO_CHANGE_SPEED */
        err = auvmpc_traj_mission_start(&app.modes.path, &lim, app.nav.eta, &w[from], (int)(j - from + 1u));
        app.modes.leg_end = j;
        app.modes.leg_direct = false;
        return err;
    }
    if (APP_ITEM_KIND(raw[from].frame) == APP_KIND_DELAY) {
        return auvmpc_traj_direct_plan(&app.modes.direct, &lim, app.nav.eta, app.nav.eta, psi); /* hold here */
    }
    if (shift || (app_bearing(app.nav.eta[0], app.nav.eta[1], &w[from], &b) &&
                  APP_FABS(auvmpc_wrap_pi(b - psi)) > APP_AUTO_TURN_MAX)) {
        app.modes.traj_t0_us = shift ? t0 : app.modes.traj_t0_us;
        return app_mission_direct(from, &lim, shift, &app.modes.direct, &app.modes.direct_next, &app.modes.join_item,
                                  &app.modes.traj_t0_us);
    }
    psi = b;
    /* the core's path on while the item is a plain waypoint and the next one a position without a sharp
     * turn. The core's path ends at rest: a run that meets a corner to join (a sharp turn, or a pass
     * radius, param3, a speed change) is flown on the joined direct lines, which do not stop at it. */
    while (j + 1u < app.mis.mission_count && APP_ITEM_KIND(raw[j].frame) == APP_KIND_WAYPOINT && w[j].yaw != w[j].yaw &&
           APP_ITEM_KIND(raw[j + 1u].frame) != APP_KIND_DELAY) {
        b = psi;
        if (raw[j].radius < 0.0f || APP_ITEM_SPEED(raw[j + 1u]) || /* a pass radius, a speed change on */
            (app_bearing(w[j].x, w[j].y, &w[j + 1u], &b) && APP_FABS(auvmpc_wrap_pi(b - psi)) > APP_AUTO_TURN_MAX)) {
            corner = true;
            break;
        }
        psi = b;
        ++j;
    }
    if (corner && app_join_ok(from)) {
        return app_mission_direct(from, &lim, false, &app.modes.direct, &app.modes.direct_next, /* lines joined */
                                  &app.modes.join_item, &app.modes.traj_t0_us);    /* at each corner on */
    }
    err = auvmpc_traj_mission_start(&app.modes.path, &lim, app.nav.eta, &w[from], (int)(j - from + 1u));
    app.modes.leg_end = j;
    app.modes.leg_direct = false;
    return err;
}

/* Whether a mode is one of the pilot modes (MANUAL_CONTROL, APP_SRC_MANUAL). */
static bool app_pilot_mode(uint32_t mode)
{
    return mode == APP_MODE_MANUAL || mode == APP_MODE_STABILIZE || mode == APP_MODE_ACRO ||
           mode == APP_MODE_ALT_HOLD || mode == APP_MODE_SURFACE;
}

/* GUIDED with the pose now as its target (nothing to reach yet). */
static void app_guided_here(void)
{
    auvmpc_traj_waypoint_t here;
    here.x = app.nav.eta[0];
    here.y = app.nav.eta[1];
    here.z = app.nav.eta[2];
    here.accept_radius = AUVMPC_R(0.0);
    here.yaw = app.nav.eta[4];
    app_guided_go(&here, 0.0f);
    app.modes.guided_reached = true;
}

/* Switch to a mode (SET_MODE, DO_SET_MODE). The trajectory modes (AUTO,
 * CIRCLE) need the vehicle armed; POSHOLD, GUIDED (holding where it is) and
 * the pilot modes do not (ArduSub's way, which QGroundControl's mission start
 * relies on: GUIDED, arm, MISSION_START); AUTO needs a mission. Asking for the mode in force keeps it
 * as it is (a mission is not restarted). */
static uint8_t app_set_mode(uint32_t mode)
{
    app_text_t t = {{0}, 0u};
    uint8_t res = MAV_RESULT_ACCEPTED;
    if (mode == app_mode()) {
        return MAV_RESULT_ACCEPTED;
    }
    if (mode != APP_MODE_POSHOLD && mode != APP_MODE_AUTO && mode != APP_MODE_GUIDED && mode != APP_MODE_CIRCLE &&
        !app_pilot_mode(mode)) {
        app_text_s(&t, "mode ");
        app_text_u(&t, mode);
        app_text_s(&t, " refused: not a mode of this vehicle");
        app_statustext(MAV_SEVERITY_WARNING, t.buf);
        return MAV_RESULT_DENIED;
    }
    if ((mode == APP_MODE_AUTO || mode == APP_MODE_CIRCLE) && !app.modes.armed) {
        app_text_s(&t, "mode ");
        app_text_s(&t, auvmpc_std_modes_name(mode));
        app_text_s(&t, " refused: disarmed");
        app_statustext(MAV_SEVERITY_WARNING, t.buf);
        return MAV_RESULT_TEMPORARILY_REJECTED;
    }
    switch (mode) {
    case APP_MODE_POSHOLD:
        app_hold_here();
        break;
    case APP_MODE_AUTO:
        res = app_start_trajectory(APP_SRC_MISSION);
        break;
    case APP_MODE_CIRCLE:
        res = app_start_trajectory(APP_SRC_SPIRAL);
        break;
    case APP_MODE_GUIDED:
        app_guided_here();
        break;
    default: /* the pilot modes */
        memcpy(app.modes.man_pose, app.nav.eta, sizeof app.modes.man_pose);
        app.modes.man_pose[3] = AUVMPC_R(0.0);
        memset(app.modes.man_vel, 0, sizeof app.modes.man_vel);
        app.modes.man_last_us = auvmpc_hal_time_us();
        app.modes.man_seen = false;
        app.modes.pilot_mode = mode;
        app_start_source(APP_SRC_MANUAL);
        break;
    }
    if (res == MAV_RESULT_ACCEPTED) {
        app_text_s(&t, "mode ");
        app_text_s(&t, auvmpc_std_modes_name(mode));
        app_statustext(MAV_SEVERITY_INFO, t.buf);
        app_tel_hb_now(); /* the new mode's HEARTBEAT right after the acknowledgement */
    }
    return res;
}

/* PX4's custom mode (main mode in bits 16..23, sub mode in 24..31), what a
 * MAVLink SDK sends a vehicle that is not ArduPilot (the generic face): the
 * nearest mode, 0xFFFFFFFF for none (RTL, take-off...). MANUAL ->
 * MANUAL, ALTCTL -> ALT_HOLD, POSCTL -> POSHOLD, ACRO and STABILIZED ->
 * STABILIZE, OFFBOARD -> GUIDED, AUTO: MISSION -> AUTO, LOITER -> POSHOLD,
 * LAND -> SURFACE (the heartbeat's map back, app_tel_msgs.c). */
static uint32_t app_mode_of_px4(uint32_t custom)
{
    static const uint8_t main_modes[8] = {0xFFu, APP_MODE_MANUAL, APP_MODE_ALT_HOLD, APP_MODE_POSHOLD, 0xFEu,
                                          APP_MODE_STABILIZE, APP_MODE_GUIDED, APP_MODE_STABILIZE};
    const uint32_t main_mode = (custom >> 16) & 0xFFu, sub = (custom >> 24) & 0xFFu;
    const uint8_t m = main_mode < 8u ? main_modes[main_mode] : 0xFFu;
    if (m == 0xFEu) { /* AUTO */
        return sub == 4u ? APP_MODE_AUTO : (sub == 3u ? APP_MODE_POSHOLD : (sub == 6u ? APP_MODE_SURFACE : 0xFFFFFFFFu));
    }
    return m == 0xFFu ? 0xFFFFFFFFu : (uint32_t)m;
}

/* A mode from base_mode flags alone (a ground station without our custom
 * modes): auto -> AUTO, guided -> GUIDED, manual input -> MANUAL, else POSHOLD. */
static uint32_t app_mode_of_base(uint8_t base)
{
    if (base & MAV_MODE_FLAG_AUTO_ENABLED) return APP_MODE_AUTO;
    if (base & MAV_MODE_FLAG_GUIDED_ENABLED) return APP_MODE_GUIDED;
    if (base & MAV_MODE_FLAG_MANUAL_INPUT_ENABLED) return APP_MODE_MANUAL;
    return APP_MODE_POSHOLD;
}

uint8_t app_cmd_set_mode(float base, float custom)
{
    const uint8_t b = (base >= 0.0f && base < 256.0f) ? (uint8_t)base : 0u;
    if (b & MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) {
        if (!app_ardusub() && custom >= 65536.0f && custom < 4294967296.0f) {
            return app_set_mode(app_mode_of_px4((uint32_t)custom)); /* the generic face: PX4's numbers too */
        }
        return (custom >= 0.0f && custom < 1e6f) ? app_set_mode((uint32_t)custom) : MAV_RESULT_DENIED;
    }
    return app_set_mode(app_mode_of_base(b));
}

uint8_t app_cmd_do_set_mode(float base, float custom, float sub)
{
    const uint8_t b = (base >= 0.0f && base < 256.0f) ? (uint8_t)base : 0u;
    if (!app_ardusub() && (b & MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) && custom >= 1.0f && custom <= 8.0f &&
        sub >= 0.0f && sub < 256.0f) { /* PX4's and MAVSDK's DO_SET_MODE: main mode param2, sub mode param3 */
        return app_set_mode(app_mode_of_px4(((uint32_t)custom << 16) | ((uint32_t)sub << 24)));
    }
    return app_cmd_set_mode(base, custom);
}

uint8_t app_cmd_change_speed(float speed)
{
    if (speed == -1.0f || speed == -2.0f) {
        return MAV_RESULT_ACCEPTED; /* "no change" (-1), "default" (-2): kept */
    }
    if (!(speed > 0.0f && speed <= 5.0f)) {
        app_statustext(MAV_SEVERITY_WARNING, "speed refused: not in 0..5 m/s");
        return MAV_RESULT_DENIED;
    }
    app.modes.speed_override = speed;
    if (app.modes.running && app.modes.running_source == APP_SRC_GUIDED && !app.modes.guided_reached) {
        const auvmpc_traj_waypoint_t w = app.modes.guided_wp;
        app_guided_go(&w, speed); /* the rest of the way at the new speed */
    } else if (app.modes.running && app.modes.running_source == APP_SRC_MISSION &&
               app.mis.mission_current < app.mis.mission_count) {
        if (app_auto_leg(app.mis.mission_current) != AUVMPC_OK) {
            app_hold_here();
            app_statustext(MAV_SEVERITY_WARNING, "speed: no path, holding");
            return MAV_RESULT_FAILED;
        }
    }
    return MAV_RESULT_ACCEPTED;
}

uint8_t app_cmd_pause(float p1)
{
    if (!app.modes.running) {
        return MAV_RESULT_DENIED;
    }
    if (p1 == 0.0f && !app.modes.paused) {
        app.modes.paused = true;
        app.modes.pause_us = app.nav.clock_us;
        app_statustext(MAV_SEVERITY_INFO, "trajectory paused");
    } else if (p1 == 1.0f && app.modes.paused) {
        app.modes.traj_t0_us += app.nav.clock_us - app.modes.pause_us;
        app.modes.paused = false;
        app_statustext(MAV_SEVERITY_INFO, "trajectory continued");
    } else if (p1 != 0.0f && p1 != 1.0f) {
        return MAV_RESULT_DENIED;
    }
    return MAV_RESULT_ACCEPTED;
}

/* SET_POSITION_TARGET_LOCAL_NED and _GLOBAL_INT: a GUIDED target (app_modes.h). */
void app_on_set_position_target(const mavlink_message_t *m)
{
    mavlink_set_position_target_local_ned_t r; /* or _GLOBAL_INT: the same layout (guided_target.h) */
    auvmpc_traj_waypoint_t w;
    const bool global = m->msgid == MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT;
    const char *why = auvmpc_guided_target_decode(m, APP_MISSION_XY_MAX, APP_MISSION_Z_MAX, &r);
    if (!app_for_us(r.target_system, r.target_component == 0u ? APP_COMPID : r.target_component)) {
        return;
    }
    if (why == NULL && (!app.modes.armed || app_mode() != APP_MODE_GUIDED)) {
        why = "not armed in GUIDED";
    }
    if (why == NULL && global) {
        app_item_t raw;
        memcpy(&raw.x, &r.x, sizeof raw.x); /* lat_int */
        memcpy(&raw.y, &r.y, sizeof raw.y); /* lon_int */
        raw.z = r.z;
        raw.radius = 0.0f;
        raw.yaw = (float)NAN; /* the target's yaw is in radians: taken as it is below */
        raw.frame = r.coordinate_frame;
        if (app_item_to_local(&raw, &w) != MAV_MISSION_ACCEPTED) {
            why = app.mis.origin_set ? "bad position" : "no origin (SET_GPS_GLOBAL_ORIGIN)";
        }
        w.yaw = (auvmpc_real_t)r.yaw;
    } else if (why == NULL) {
        const auvmpc_real_t c = APP_COS(app.nav.eta[4]), sn = APP_SIN(app.nav.eta[4]);
        const bool body = r.coordinate_frame == MAV_FRAME_BODY_NED || r.coordinate_frame == MAV_FRAME_BODY_OFFSET_NED;
        const bool offset = r.coordinate_frame != MAV_FRAME_LOCAL_NED;
        w.x = (offset ? app.nav.eta[0] : AUVMPC_R(0.0)) +
              (body ? c * (auvmpc_real_t)r.x - sn * (auvmpc_real_t)r.y : (auvmpc_real_t)r.x);
        w.y = (offset ? app.nav.eta[1] : AUVMPC_R(0.0)) +
              (body ? sn * (auvmpc_real_t)r.x + c * (auvmpc_real_t)r.y : (auvmpc_real_t)r.y);
        w.z = (offset ? app.nav.eta[2] : AUVMPC_R(0.0)) + (auvmpc_real_t)r.z;
        w.yaw = (auvmpc_real_t)r.yaw + (body ? app.nav.eta[4] : AUVMPC_R(0.0)); /* NaN stays NaN */
    }
    if (why != NULL) {
        app.cnt.command_rejected++;
        app_statustext3(MAV_SEVERITY_WARNING, "position target refused: ", why, "");
        return;
    }
    w.accept_radius = AUVMPC_R(0.0);
    if (!app_within_limit(&w, "position target", -1)) {
        app.cnt.command_rejected++;
        return;
    }
    app_guided_go(&w, 0.0f);
}

/* MANUAL_CONTROL in a pilot mode, ArduSub's convention (what QGroundControl
 * and Cockpit send): x forward, y right, r clockwise, -1000..1000; z
 * throttle 0..1000, 500 neutral, above it up (INT16_MAX: axis unused) ->
 * surge, sway, heave at MAN_SPEED and yaw rate at MAN_YAWRATE at full stick. */
void app_on_manual_control(const mavlink_message_t *m)
{
    mavlink_manual_control_t r;
    int16_t v[4];
    int k;
    float spd, yr;
    mavlink_msg_manual_control_decode(m, &r);
    if (r.target != app.par.sysid && r.target != 0u) {
        return;
    }
    if (!app_pilot_mode(app_mode())) {
        return;
    }
    v[0] = r.x;
    v[1] = r.y;
    v[2] = r.z == INT16_MAX ? INT16_MAX : (int16_t)((r.z - 500) * 2); /* 0..1000 -> -1000..1000 */
    v[3] = r.r;
    spd = app_p(app.modes.idx_man_speed);
    yr = app_p(app.modes.idx_man_yawrate);
    for (k = 0; k < 4; ++k) {
        float a = v[k] == INT16_MAX ? 0.0f : (float)v[k] / 1000.0f;
        a = a > 1.0f ? 1.0f : (a < -1.0f ? -1.0f : a);
        app.modes.man_vel[k] = a * (k == 3 ? yr : spd);
    }
    app.modes.man_vel[2] = -app.modes.man_vel[2]; /* z up -> heave down positive */
    app.modes.man_last_us = auvmpc_hal_time_us();
    app.modes.man_seen = true;
}

/* Lost pilot input (the pilot modes but SURFACE, armed, once MANUAL_CONTROL
 * has come since the mode or the arming began): none for MAN_TMO -> POSHOLD.
 * Without a joystick the reference does not move: the mode holds. */
void app_manual_poll(uint64_t now)
{
    const uint32_t mode = app_mode();
    if (!app_pilot_mode(mode) || mode == APP_MODE_SURFACE || !app.modes.armed || !app.modes.man_seen) {
        return;
    }
    if (now - app.modes.man_last_us > (uint64_t)(app_p(app.modes.idx_man_tmo) * 1e6f)) {
        app_hold_here();
        app_statustext(MAV_SEVERITY_WARNING, "pilot input lost: holding (POSHOLD)");
        app_send_heartbeat();
    }
}

void app_modes_init(void)
{
    static const char *const spi_names[6] = {"SPI_RADIUS", "SPI_OMEGA", "SPI_VZ", "SPI_CX", "SPI_CY", "SPI_Z0"};
    static const char *const mis_names[6] = {"MIS_ACCEL", "MIS_JERK", "MIS_YAWRATE", "MIS_PITCHRATE", "MIS_BLEND",
                                             "MIS_LEASH"};
    int k;
    app.modes.idx_traj_source = auvmpc_params_find("TRAJ_SOURCE");
    for (k = 0; k < 6; ++k) {
        app.modes.idx_spi[k] = auvmpc_params_find(spi_names[k]);
    }
    app.modes.idx_mis_speed = auvmpc_params_find("MIS_SPEED");
    for (k = 0; k < 6; ++k) {
        app.modes.idx_mis_lim[k] = auvmpc_params_find(mis_names[k]);
    }
    app.modes.idx_guid_speed = auvmpc_params_find("GUID_SPEED");
    app.modes.idx_man_speed = auvmpc_params_find("MAN_SPEED");
    app.modes.idx_mis_parts = auvmpc_params_find("MIS_PARTS");
    app.modes.idx_man_yawrate = auvmpc_params_find("MAN_YAWRATE");
    app.modes.idx_man_tmo = auvmpc_params_find("MAN_TMO");
}

void app_guided_progress(void)
{
    if (app.modes.running && app.modes.running_source == APP_SRC_GUIDED && !app.modes.guided_reached) {
        const auvmpc_real_t gx = app.nav.eta[0] - app.modes.guided_wp.x, gy = app.nav.eta[1] - app.modes.guided_wp.y;
        const auvmpc_real_t gz = app.nav.eta[2] - app.modes.guided_wp.z;
        const auvmpc_real_t grad = (auvmpc_real_t)app_p(app.mis.idx_mis_acc);
        if (gx * gx + gy * gy + gz * gz <= grad * grad) {
            app.modes.guided_reached = true;
            app_statustext(MAV_SEVERITY_INFO, "guided: target reached");
        }
    }
}

void app_modes_stop(void)
{
    app.modes.armed = false;
    app.modes.running = false;
}

void app_modes_clock_back(uint64_t now)
{
    if (app.modes.running && !app.modes.paused && app.modes.traj_t0_us > now) {
        app.modes.traj_t0_us = now;
    }
}
