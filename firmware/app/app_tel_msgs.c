/*
 * Telemetry messages of the firmware application (app_telemetry.h): one
 * send function per message, each of the form
 *
 *     bool app_tel_<name>(uint64_t now, bool send)
 *
 * true when the message can be had now (navigation seen, origin set, fresh
 * ESC data...), and then, when send is true, sent. The table of
 * app_telemetry.c maps message ids and streams to them; this file calls no
 * module above it (only app_text.h, app_frames.h and std_modes.h).
 */
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"

/* HEARTBEAT base_mode flags of a mode, as ArduPilot sets them: every mode
 * is stabilised; the pilot modes take manual input; guided and the
 * trajectories follow set-points; AUTO_ENABLED while a trajectory (mission
 * or spiral) runs unpaused. */
static uint8_t app_base_mode(uint32_t mode)
{
    uint8_t base = (uint8_t)(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED);
    if (app.modes.armed) {
        base |= MAV_MODE_FLAG_SAFETY_ARMED;
    }
    if (app.modes.running && app.modes.running_source == APP_SRC_MANUAL) {
        base |= MAV_MODE_FLAG_MANUAL_INPUT_ENABLED;
    } else if (mode != APP_MODE_POSHOLD) {
        base |= MAV_MODE_FLAG_GUIDED_ENABLED;
    }
    if ((mode == APP_MODE_AUTO || mode == APP_MODE_CIRCLE) && !app.modes.paused) {
        base |= MAV_MODE_FLAG_AUTO_ENABLED;
    }
    return base;
}

/* The generic face's HEARTBEAT custom mode: PX4's encoding (main mode in
 * bits 16..23, sub mode in 24..31), which a MAVLink SDK names for a
 * non-ArduPilot autopilot: MANUAL -> MANUAL, STABILIZE -> STABILIZED, ACRO ->
 * ACRO, ALT_HOLD -> ALTCTL, GUIDED -> OFFBOARD (set-points from outside),
 * POSHOLD -> AUTO.LOITER (hold), AUTO and CIRCLE -> AUTO.MISSION (a planned
 * path), SURFACE -> AUTO.LAND (to the boundary, then stay). */
typedef char app_px4_table_matches_modes[(APP_MODE_STABILIZE == 0u && APP_MODE_ACRO == 1u && APP_MODE_ALT_HOLD == 2u &&
                                          APP_MODE_AUTO == 3u && APP_MODE_GUIDED == 4u && APP_MODE_CIRCLE == 7u &&
                                          APP_MODE_SURFACE == 9u && APP_MODE_POSHOLD == 16u && APP_MODE_MANUAL == 19u)
                                             ? 1 : -1];
static uint32_t app_px4_of_mode(uint32_t mode)
{
    /* by ArduSub's number: PX4's sub mode in the high nibble, main mode in the low one (0: none) */
    static const uint8_t px4[20] = {0x07u, 0x05u, 0x02u, 0x44u, 0x06u, 0u, 0u, 0x44u, 0u, 0x64u,
                                    0u,    0u,    0u,    0u,    0u,    0u, 0x34u, 0u, 0u, 0x01u};
    const uint32_t v = mode < 20u ? px4[mode] : 0u;
    return ((v & 0x0Fu) << 16) | ((v >> 4) << 24);
}

bool app_tel_heartbeat(uint64_t now, bool send)
{
    mavlink_message_t msg;
    const uint32_t mode = app_mode(), custom = app_ardusub() ? mode : app_px4_of_mode(mode);
    uint8_t status;
    (void)now;
    if (!send) {
        return true;
    }
    if (app.sched.failsafe || !app.sched.ctl_ok || app.sched.fallback) {
        status = MAV_STATE_CRITICAL;
    } else if (app.modes.armed) {
        status = MAV_STATE_ACTIVE;
    } else {
        status = MAV_STATE_STANDBY;
    }
    mavlink_msg_heartbeat_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, MAV_TYPE_SUBMARINE,
                                    app_ardusub() ? MAV_AUTOPILOT_ARDUPILOTMEGA : MAV_AUTOPILOT_GENERIC,
                                    app_base_mode(mode), custom, status);
    app_send(&msg);
    return true;
}

void app_send_heartbeat(void)
{
    (void)app_tel_heartbeat(0u, true);
}

bool app_tel_mission_current(uint64_t now, bool send)
{
    mavlink_message_t msg;
    uint8_t state = MISSION_STATE_NO_MISSION;
    (void)now;
    if (!send) {
        return true;
    }
    if (app.mis.mission_count > 0u) {
        if (app.modes.running && app.modes.running_source == APP_SRC_MISSION) {
            state = app.mis.mission_current >= app.mis.mission_count ? MISSION_STATE_COMPLETE
                    : (app.modes.paused ? MISSION_STATE_PAUSED : MISSION_STATE_ACTIVE);
        } else {
            state = MISSION_STATE_NOT_STARTED;
        }
    }
    mavlink_msg_mission_current_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app.mis.mission_current,
                                          app.mis.mission_count, state, 0);
    app_send(&msg);
    return true;
}

void app_send_mission_current(void)
{
    (void)app_tel_mission_current(0u, true);
}

static uint32_t app_time_boot_ms(void)
{
    return (uint32_t)(auvmpc_hal_time_us() / 1000u);
}

static uint16_t app_sat16(uint32_t v)
{
    return v > 0xFFFFu ? (uint16_t)0xFFFFu : (uint16_t)v;
}

static int16_t app_cA(float amps)
{
    const float c = amps * 100.0f;
    return (int16_t)(c > 32000.0f ? 32000.0f : (c < -32000.0f ? -32000.0f : c));
}

/* Battery from the ESCs' reports: the mean bus voltage of the ESCs with fresh
 * data and the sum of their currents. false when none has fresh data. */
static bool app_battery(uint64_t now, float *volts, float *amps)
{
    uint8_t first;
    float vsum = 0.0f, isum = 0.0f;
    unsigned nv = 0u, fresh = 0u;
    if (app.tel.esc_fn == NULL) {
        return false;
    }
    for (first = 0; first < 8u; first = (uint8_t)(first + 4u)) {
        int32_t rpm[4];
        float v[4], a[4];
        int k;
        if (app.tel.esc_fn(app.tel.esc_ctx, first, now, rpm, v, a) == 0u) {
            continue;
        }
        fresh++;
        for (k = 0; k < 4; ++k) {
            if (app_finite_range(v[k], 1.0e4f) && v[k] > 0.0f) {
                vsum += v[k];
                nv++;
            }
            isum += app_finite_range(a[k], 1.0e4f) ? a[k] : 0.0f;
        }
    }
    if (fresh == 0u || nv == 0u) {
        return false;
    }
    *volts = vsum / (float)nv;
    *amps = isum;
    return true;
}

/* SYS_STATUS bits (docs/protocol.md): the navigation source stands for the
 * attitude and position sensors (gyro, accelerometer, compass, AHRS, vision
 * position), healthy while its ODOMETRY is fresh, and, once an origin is set,
 * for the global position (the GPS bits, as GPS_RAW_INT's 3D fix: present
 * and enabled with the origin, healthy while fresh); the control bits are
 * enabled while armed; no fence is present and none is breached (its health
 * bit set, as ArduPilot does); the pre-arm check is healthy when arming
 * would be taken. */
#define APP_SENS_NAV (MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_3D_ACCEL | MAV_SYS_STATUS_SENSOR_3D_MAG | \
                      MAV_SYS_STATUS_AHRS | MAV_SYS_STATUS_SENSOR_VISION_POSITION)
#define APP_SENS_CTL (MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION | \
                      MAV_SYS_STATUS_SENSOR_YAW_POSITION | MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL |           \
                      MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS)

bool app_tel_sys_status(uint64_t now, bool send)
{
    mavlink_message_t msg;
    float volts = 0.0f, amps = 0.0f;
    bool batt, nav_ok;
    uint32_t present, enabled, health, gps;
    float ts_us;
    uint32_t load, errors;
    if (!send) {
        return true;
    }
    batt = app_battery(now, &volts, &amps);
    nav_ok = app.nav.nav_seen && !app.sched.failsafe;
    gps = app.mis.origin_set ? MAV_SYS_STATUS_SENSOR_GPS : 0u; /* a global position: GPS_RAW_INT's fix */
    present = APP_SENS_NAV | APP_SENS_CTL | MAV_SYS_STATUS_PREARM_CHECK | gps |
              (batt ? MAV_SYS_STATUS_SENSOR_BATTERY : 0u);
    enabled = APP_SENS_NAV | MAV_SYS_STATUS_PREARM_CHECK | gps | (app.modes.armed ? APP_SENS_CTL : 0u) |
              (batt ? MAV_SYS_STATUS_SENSOR_BATTERY : 0u);
    health = (nav_ok ? APP_SENS_NAV | gps : 0u) | MAV_SYS_STATUS_GEOFENCE | (batt ? MAV_SYS_STATUS_SENSOR_BATTERY : 0u) |
             ((app.sched.ctl_ok && !app.sched.step_error && !app.sched.fallback) ? APP_SENS_CTL : 0u) |
             ((nav_ok && app.sched.ctl_ok) ? MAV_SYS_STATUS_PREARM_CHECK : 0u);
    if (app.sched.thr_failed != 0u) {
        health &= ~(uint32_t)MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS; /* a thruster failed (docs/thrusters.md) */
    }
    ts_us = (float)app.sched.settings.ts * 1e6f;
    load = ts_us > 0.0f ? (uint32_t)((float)app.sched.step_us * 1000.0f / ts_us) : 0u;
    errors = app.cnt.rx_bad_crc + app.cnt.rx_unknown_id + app.cnt.rx_bad_signature;
    mavlink_msg_sys_status_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, present, enabled, health,
                                     app_sat16(load), batt ? app_sat16((uint32_t)(volts * 1000.0f + 0.5f)) : UINT16_MAX,
                                     batt ? app_cA(amps) : (int16_t)-1, -1, 0, app_sat16(errors),
                                     app_sat16(app.cnt.odometry_rejected), app_sat16(app.cnt.param_rejected),
                                     app_sat16(app.cnt.mission_rejected), app_sat16(app.cnt.command_rejected), 0, 0,
                                     0);
    app_send(&msg);
    return true;
}

bool app_tel_attitude(uint64_t now, bool send)
{
    mavlink_message_t msg;
    (void)now;
    if (!app.nav.nav_seen || !send) {
        return app.nav.nav_seen;
    }
    mavlink_msg_attitude_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app_time_boot_ms(), app.nav.roll,
                                   (float)app.nav.eta[3], (float)app.nav.eta[4], app.nav.rollspeed,
                                   (float)app.nav.nu[3], (float)app.nav.nu[4]);
    app_send(&msg);
    return true;
}

/* Body velocity (u v w) to NED through J1(eta). */
static void app_body_to_ned(const auvmpc_real_t eta[AUVMPC_NDOF], const auvmpc_real_t nu[AUVMPC_NDOF], float ned[3])
{
    auvmpc_real_t j[AUVMPC_NDOF * AUVMPC_NDOF];
    int r;
    auvmpc_model_j(eta, j);
    for (r = 0; r < 3; ++r) {
        ned[r] = (float)(j[r * AUVMPC_NDOF + 0] * nu[0] + j[r * AUVMPC_NDOF + 1] * nu[1] +
                         j[r * AUVMPC_NDOF + 2] * nu[2]);
    }
}

bool app_tel_local_position(uint64_t now, bool send)
{
    mavlink_message_t msg;
    float v[3];
    (void)now;
    if (!app.nav.nav_seen || !send) {
        return app.nav.nav_seen;
    }
    app_body_to_ned(app.nav.eta, app.nav.nu, v);
    mavlink_msg_local_position_ned_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app_time_boot_ms(),
                                             (float)app.nav.eta[0], (float)app.nav.eta[1], (float)app.nav.eta[2],
                                             v[0], v[1], v[2]);
    app_send(&msg);
    return true;
}

bool app_tel_target(uint64_t now, bool send)
{
    mavlink_message_t msg;
    float v[3];
    /* Position, velocity and yaw are set; acceleration and yaw rate ignored. */
    const uint16_t mask = POSITION_TARGET_TYPEMASK_AX_IGNORE | POSITION_TARGET_TYPEMASK_AY_IGNORE |
                          POSITION_TARGET_TYPEMASK_AZ_IGNORE | POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE;
    (void)now;
    if (!app.nav.nav_seen || !send) {
        return app.nav.nav_seen;
    }
    app_body_to_ned(app.nav.eta, app.sched.out.nu_cmd, v);
    mavlink_msg_position_target_local_ned_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app_time_boot_ms(),
                                                    MAV_FRAME_LOCAL_NED, mask, (float)app.sched.ref_now[0],
                                                    (float)app.sched.ref_now[1], (float)app.sched.ref_now[2], v[0],
                                                    v[1], v[2], 0.0f, 0.0f, 0.0f, (float)app.sched.ref_now[4], 0.0f);
    app_send(&msg);
    return true;
}

bool app_tel_actuators(uint64_t now, bool send)
{
    mavlink_message_t msg;
    float act[32];
    int i;
    (void)now;
    if (!send) {
        return true;
    }
    memset(act, 0, sizeof act);
    for (i = 0; i < AUVMPC_NDOF; ++i) {
        act[i] = (float)app.sched.tau[i];
    }
    mavlink_msg_actuator_output_status_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app.nav.clock_us, 0x1Fu,
                                                 act);
    app_send(&msg);
    return true;
}

/* SERVO_OUTPUT_RAW: the thrust command of each degree of freedom (surge,
 * sway, heave, pitch, yaw on outputs 1..5) as ArduSub's pulse widths:
 * 1500 us neutral, 1100..1900 us at -/+ the inner loop's bound (MPC_I_UMAX). */
bool app_tel_servo_output(uint64_t now, bool send)
{
    mavlink_message_t msg;
    uint16_t pwm[8];
    int i;
    (void)now;
    if (!send) {
        return true;
    }
    for (i = 0; i < 8; ++i) {
        pwm[i] = 0u; /* unused output */
    }
    for (i = 0; i < AUVMPC_NDOF && i < 8; ++i) {
        const float lim = (float)app.sched.settings.inner.u_max[i];
        float f = (app.sched.tau_enabled && lim > 0.0f) ? (float)app.sched.tau[i] / lim : 0.0f;
        f = f > 1.0f ? 1.0f : (f < -1.0f ? -1.0f : (f == f ? f : 0.0f));
        pwm[i] = (uint16_t)(1500.0f + 400.0f * f + 0.5f);
    }
    mavlink_msg_servo_output_raw_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, (uint32_t)now, 0u, pwm[0],
                                           pwm[1], pwm[2], pwm[3], pwm[4], pwm[5], pwm[6], pwm[7], 0, 0, 0, 0, 0, 0,
                                           0, 0);
    app_send(&msg);
    return true;
}

/* AUVMPC_ESC_STATUS (the dialect's ESC_STATUS) of ESCs 0..3 and 4..7, when the source has fresh data. */
bool app_tel_esc_status(uint64_t now, bool send)
{
    uint8_t first;
    bool any = false;
    if (app.tel.esc_fn == NULL) {
        return false;
    }
    for (first = 0; first < 8u; first = (uint8_t)(first + 4u)) {
        mavlink_message_t msg;
        int32_t rpm[4];
        float volts[4], amps[4];
        unsigned j;
        if (app.tel.esc_fn(app.tel.esc_ctx, first, now, rpm, volts, amps) == 0u) {
            continue;
        }
        any = true;
        if (!send) {
            break;
        }
        for (j = 0; j < 4u; ++j) { /* the source should not give NaN/Inf; if it does, 0 goes out */
            volts[j] = app_finite_range(volts[j], 3.0e38f) ? volts[j] : 0.0f;
            amps[j] = app_finite_range(amps[j], 3.0e38f) ? amps[j] : 0.0f;
        }
        mavlink_msg_auvmpc_esc_status_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, first, app.nav.clock_us,
                                                rpm, volts, amps);
        app_send(&msg);
    }
    return any;
}

static uint16_t app_flags(void)
{
    uint16_t f = 0;
    if (app.sched.out.outer.held) f |= AUVMPC_MPC_FLAGS_OUTER_HELD;
    if (app.sched.out.inner.held) f |= AUVMPC_MPC_FLAGS_INNER_HELD;
    if (app.modes.armed) f |= AUVMPC_MPC_FLAGS_ARMED;
    if (app.modes.running && !app.modes.paused) f |= AUVMPC_MPC_FLAGS_TRAJECTORY_RUNNING;
    if (app.sched.failsafe) f |= AUVMPC_MPC_FLAGS_FAILSAFE;
    if (app.sched.current_used) f |= AUVMPC_MPC_FLAGS_CURRENT_KNOWN;
    if (app.sched.current_estimated) f |= AUVMPC_MPC_FLAGS_CURRENT_ESTIMATED;
    if (app.sched.step_error) f |= AUVMPC_MPC_FLAGS_STEP_ERROR;
    if (app.sched.fallback) f |= AUVMPC_MPC_FLAGS_FALLBACK;
    return f;
}

static uint8_t app_u8(int v)
{
    return v < 0 ? (uint8_t)0 : (v > 255 ? (uint8_t)255 : (uint8_t)v);
}

bool app_tel_mpc_status(uint64_t now, bool send)
{
    mavlink_message_t msg;
    (void)now;
    if (!send) {
        return true;
    }
    mavlink_msg_auvmpc_mpc_status_pack_chan(
        app.par.sysid, APP_COMPID, APP_CHAN, &msg, app.sched.last_step_us, app.cnt.control_steps, app.sched.step_us,
        (float)app.sched.out.outer.cost, (float)app.sched.out.inner.cost, (float)app.sched.out.outer.slack,
        (float)app.sched.out.inner.slack, app.sched.tracking_error, app_sat16((uint32_t)app.sched.out.outer.iterations),
        app_sat16((uint32_t)app.sched.out.inner.iterations), app_flags(), app_u8((int)app.sched.out.outer.status),
        app_u8((int)app.sched.out.inner.status), app_u8(app.sched.out.outer.n_active),
        app_u8(app.sched.out.inner.n_active),
        APP_COST_HZ, app.sched.cost_ref, app.sched.cost_outer, app.sched.cost_inner, app.sched.cost_alloc,
        app.sched.cost_io, app.sched.stack_used,
        (float)app.sched.current_step[0], (float)app.sched.current_step[1], (float)app.sched.current_step[2],
        app.sched.cost_est, app.sched.cost_est_period, app.nav.est_rejected, (float)app.nav.est.innov_max,
        app.sched.thr_failed);
    app_send(&msg);
    return true;
}

void app_send_mpc_status(void)
{
    (void)app_tel_mpc_status(0u, true);
}

bool app_tel_link_stats(uint64_t now, bool send)
{
    mavlink_message_t msg;
    const app_counters_t *c = &app.cnt;
    (void)now;
    if (!send) {
        return true;
    }
    mavlink_msg_auvmpc_link_stats_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, c->rx_frames, c->rx_bad_crc,
                                            c->rx_unknown_id, c->rx_bad_signature, c->odometry_rejected,
                                            c->param_rejected, c->mission_rejected, c->command_rejected,
                                            c->odometry_received, c->control_steps, c->tx_frames,
                                            c->tx_overflow);
    app_send(&msg);
    return true;
}

/* AUTOPILOT_VERSION. ArduSub profile: the ArduSub release whose face this
 * is in ArduPilot's encoding (major<<24 | minor<<16 | patch<<8 | type), so
 * that stations take their Sub metadata; the project's own version in
 * middleware_sw_version and its name in flight_custom_version. Generic
 * profile: the project's version, parameters byte-wise. */
bool app_tel_autopilot_version(uint64_t now, bool send)
{
    mavlink_message_t msg;
    uint8_t custom[8];
    uint8_t zero[8];
    uint8_t uid2[18];
    const bool sub = app_ardusub();
    /* What the firmware does: MAVLink 2, the parameter encoding of the
     * profile, missions in MISSION_ITEM_INT, COMMAND_INT,
     * SET_POSITION_TARGET_LOCAL_NED and _GLOBAL_INT. (Not: FTP, fence,
     * rally, float MISSION_ITEM, attitude targets, terrain, termination.) */
    const uint64_t caps = MAV_PROTOCOL_CAPABILITY_MAVLINK2 |
                          (sub ? MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                               : MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE) |
                          MAV_PROTOCOL_CAPABILITY_MISSION_INT | MAV_PROTOCOL_CAPABILITY_COMMAND_INT |
                          MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED |
                          MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT;
    (void)now;
    if (!send) {
        return true;
    }
    memset(zero, 0, sizeof zero);
    memset(uid2, 0, sizeof uid2);
    memcpy(custom, "auvmpc\0\0", sizeof custom);
    mavlink_msg_autopilot_version_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, caps,
                                            sub ? APP_ARDUSUB_VERSION : APP_FW_VERSION, APP_FW_VERSION, 0, 0,
                                            custom, zero, zero, 0, 0, 0, uid2);
    app_send(&msg);
    return true;
}

bool app_tel_protocol_version(uint64_t now, bool send)
{
    mavlink_message_t msg;
    uint8_t hash[8];
    (void)now;
    if (!send) {
        return true;
    }
    memset(hash, 0, sizeof hash); /* no git hashes on board */
    mavlink_msg_protocol_version_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, 200u, 200u, 200u, hash, hash);
    app_send(&msg);
    return true;
}

bool app_tel_battery_status(uint64_t now, bool send)
{
    mavlink_message_t msg;
    uint16_t cells[10];
    uint16_t ext[4];
    float volts, amps;
    int k;
    uint32_t mv;
    if (!app_battery(now, &volts, &amps) || !send) {
        return app_battery(now, &volts, &amps);
    }
    for (k = 0; k < 10; ++k) {
        cells[k] = UINT16_MAX;
    }
    memset(ext, 0, sizeof ext);
    /* cells unknown: the whole battery in cell 0 (cell 1 takes what exceeds 65534 mV) */
    mv = (uint32_t)(volts * 1000.0f + 0.5f);
    cells[0] = mv > 65534u ? (uint16_t)65534u : (uint16_t)mv;
    if (mv > 65534u) {
        cells[1] = app_sat16(mv - 65534u);
    }
    mavlink_msg_battery_status_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, 0, MAV_BATTERY_FUNCTION_ALL,
                                         MAV_BATTERY_TYPE_UNKNOWN, INT16_MAX, cells, app_cA(amps), -1, -1, -1, 0,
                                         MAV_BATTERY_CHARGE_STATE_UNDEFINED, ext, 0, 0);
    app_send(&msg);
    return true;
}

static float app_hypot(float a, float b)
{
    return (float)APP_SQRT((auvmpc_real_t)(a * a + b * b));
}

/* Heading, centidegrees 0..35999. */
static uint16_t app_cdeg(float rad)
{
    float h = rad * 5729.578f;
    unsigned k;
    for (k = 0; k < 4u && h < 0.0f; ++k) {
        h += 36000.0f;
    }
    for (k = 0; k < 4u && h >= 36000.0f; ++k) {
        h -= 36000.0f;
    }
    return (h >= 0.0f && h < 36000.0f) ? (uint16_t)h : 0u;
}

bool app_tel_global_position(uint64_t now, bool send)
{
    mavlink_message_t msg;
    float v[3];
    int32_t lat, lon;
    const bool ok = app.nav.nav_seen && app.mis.origin_set;
    (void)now;
    if (!ok || !send) {
        return ok;
    }
    app_body_to_ned(app.nav.eta, app.nav.nu, v);
    app_local_to_global((float)app.nav.eta[0], (float)app.nav.eta[1], &lat, &lon);
    mavlink_msg_global_position_int_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app_time_boot_ms(), lat, lon,
                                              app.mis.origin_alt_mm - (int32_t)((float)app.nav.eta[2] * 1000.0f),
                                              -(int32_t)((float)app.nav.eta[2] * 1000.0f), (int16_t)(v[0] * 100.0f),
                                              (int16_t)(v[1] * 100.0f), (int16_t)(v[2] * 100.0f),
                                              app_cdeg((float)app.nav.eta[4]));
    app_send(&msg);
    return true;
}

/* GPS_RAW_INT from the navigation source: its position around the origin
 * as a 3D fix while the ODOMETRY is fresh (no fix without an origin or in
 * the navigation failsafe); accuracies and satellites unknown. */
bool app_tel_gps_raw(uint64_t now, bool send)
{
    mavlink_message_t msg;
    float v[3];
    int32_t lat = 0, lon = 0;
    uint8_t fix = GPS_FIX_TYPE_NO_FIX;
    int32_t alt = 0;
    if (!app.nav.nav_seen || !send) {
        return app.nav.nav_seen;
    }
    app_body_to_ned(app.nav.eta, app.nav.nu, v);
    if (app.mis.origin_set) {
        app_local_to_global((float)app.nav.eta[0], (float)app.nav.eta[1], &lat, &lon);
        alt = app.mis.origin_alt_mm - (int32_t)((float)app.nav.eta[2] * 1000.0f);
        fix = app.sched.failsafe ? GPS_FIX_TYPE_NO_FIX : GPS_FIX_TYPE_3D_FIX;
    }
    mavlink_msg_gps_raw_int_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, now, fix, lat, lon, alt, UINT16_MAX,
                                      UINT16_MAX, app_sat16((uint32_t)(app_hypot(v[0], v[1]) * 100.0f)),
                                      app_cdeg((float)APP_ATAN2((auvmpc_real_t)v[1], (auvmpc_real_t)v[0])), 255u, 0, 0, 0, 0, 0, 0);
    app_send(&msg);
    return true;
}

/* VFR_HUD: speed over ground (m/s) as both speeds, heading (deg), the surge
 * thrust's share of its bound as throttle (%), altitude = -depth, climb = -vz. */
bool app_tel_vfr_hud(uint64_t now, bool send)
{
    mavlink_message_t msg;
    float v[3], gs, thr;
    const float lim = (float)app.sched.settings.inner.u_max[0];
    (void)now;
    if (!app.nav.nav_seen || !send) {
        return app.nav.nav_seen;
    }
    app_body_to_ned(app.nav.eta, app.nav.nu, v);
    gs = app_hypot(v[0], v[1]);
    thr = (app.sched.tau_enabled && lim > 0.0f) ? (float)APP_FABS(app.sched.tau[0]) * 100.0f / lim : 0.0f;
    mavlink_msg_vfr_hud_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, gs, gs,
                                  (int16_t)(app_cdeg((float)app.nav.eta[4]) / 100u),
                                  (uint16_t)(thr > 100.0f ? 100.0f : (thr == thr ? thr : 0.0f)),
                                  -(float)app.nav.eta[2], -v[2]);
    app_send(&msg);
    return true;
}

/* SCALED_PRESSURE2, where ArduSub reports its depth sensor: the pressure of
 * the navigation's depth, hPa (1013.25 at the surface, sea water 1025 kg/m^3,
 * the density ArduSub assumes by default); temperature unknown (0). */
bool app_tel_pressure(uint64_t now, bool send)
{
    mavlink_message_t msg;
    const float depth = (float)app.nav.eta[2];
    (void)now;
    if (!app.nav.nav_seen || !send) {
        return app.nav.nav_seen;
    }
    mavlink_msg_scaled_pressure2_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app_time_boot_ms(),
                                           1013.25f + (depth > 0.0f ? depth : 0.0f) * 100.52f, 0.0f, 0, 0);
    app_send(&msg);
    return true;
}

/* EXTENDED_SYS_STATE: no VTOL; an underwater vehicle is "in air" while armed. */
bool app_tel_ext_state(uint64_t now, bool send)
{
    mavlink_message_t msg;
    (void)now;
    if (!send) {
        return true;
    }
    mavlink_msg_extended_sys_state_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, MAV_VTOL_STATE_UNDEFINED,
                                             app.modes.armed ? MAV_LANDED_STATE_IN_AIR : MAV_LANDED_STATE_ON_GROUND);
    app_send(&msg);
    return true;
}

bool app_tel_origin(uint64_t now, bool send)
{
    mavlink_message_t msg;
    (void)now;
    if (!app.mis.origin_set || !send) {
        return app.mis.origin_set;
    }
    mavlink_msg_gps_global_origin_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app.mis.origin_lat,
                                            app.mis.origin_lon, app.mis.origin_alt_mm, app.nav.clock_us);
    app_send(&msg);
    return true;
}

/* HOME_POSITION: home is the origin (local 0 0 0), level, heading north. */
bool app_tel_home(uint64_t now, bool send)
{
    mavlink_message_t msg;
    const float q[4] = {1.0f, 0.0f, 0.0f, 0.0f};
    (void)now;
    if (!app.mis.origin_set || !send) {
        return app.mis.origin_set;
    }
    mavlink_msg_home_position_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app.mis.origin_lat,
                                        app.mis.origin_lon, app.mis.origin_alt_mm, 0.0f, 0.0f, 0.0f, q, 0.0f, 0.0f,
                                        0.0f, app.nav.clock_us);
    app_send(&msg);
    return true;
}

/* CURRENT_MODE of the mode in force (std_modes.h). */
bool app_tel_current_mode(uint64_t now, bool send)
{
    mavlink_current_mode_t c;
    mavlink_message_t msg;
    (void)now;
    if (!send) {
        return true;
    }
    auvmpc_std_modes_current(app_mode(), &c);
    mavlink_msg_current_mode_encode_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, &c);
    app_send(&msg);
    return true;
}

/* The project's name and version where a person reads them (a STATUSTEXT
 * at boot and on AUTOPILOT_VERSION's request in the ArduSub profile). */
/* The version as text: change it with AUVMPC_APP_VERSION_* (app.h; the check fails otherwise). */
#define APP_NAME_VERSION "auvmpc-fw V0.1.0"
typedef char app_name_version_current[(AUVMPC_APP_VERSION_MAJOR == 0u && AUVMPC_APP_VERSION_MINOR == 1u) ? 1 : -1];

void app_send_boot_text(void)
{
    app_statustext(MAV_SEVERITY_INFO, app_ardusub() ? APP_NAME_VERSION " ArduSub 4.1 face"
                                                    : APP_NAME_VERSION " generic face");
}
