/*
 * Telemetry of the firmware application: sending frames, STATUSTEXT, the
 * streams and their rates (parameters, SET_MESSAGE_INTERVAL), and the
 * messages REQUEST_MESSAGE can have (also the standard modes protocol's
 * AVAILABLE_MODES and CURRENT_MODE, std_modes.h).
 */
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"

void app_send(const mavlink_message_t *msg)
{
    uint8_t buf[MAVLINK_MAX_PACKET_LEN];
    const uint16_t len = mavlink_msg_to_send_buffer(buf, msg);
    if (auvmpc_hal_write(AUVMPC_HAL_STREAM_MAVLINK, buf, len)) {
        app.cnt.tx_frames++;
    } else {
        app.cnt.tx_overflow++;
    }
}

void app_statustext(uint8_t severity, const char *text)
{
    mavlink_message_t msg;
    char buf[APP_STATUSTEXT_LEN + 1];
    strncpy(buf, text, APP_STATUSTEXT_LEN);
    buf[APP_STATUSTEXT_LEN] = '\0';
    mavlink_msg_statustext_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, severity, buf, 0, 0);
    app_send(&msg);
}

/* STATUSTEXT "<prefix><name>: <reason>" without stdio. */
void app_statustext3(uint8_t severity, const char *a, const char *b, const char *c)
{
    char buf[APP_STATUSTEXT_LEN + 1];
    size_t n = 0;
    const char *parts[3];
    size_t k;
    parts[0] = a;
    parts[1] = b;
    parts[2] = c;
    for (k = 0; k < 3; ++k) {
        const char *p = parts[k];
        size_t j;
        for (j = 0; p != NULL && p[j] != '\0' && j < AUVMPC_PARAM_NAME_LEN * 4u && n < APP_STATUSTEXT_LEN; ++j) {
            buf[n++] = p[j];
        }
    }
    buf[n] = '\0';
    app_statustext(severity, buf);
}

/* HEARTBEAT base_mode flags of a mode, as ArduPilot sets them for a generic
 * ground station: every mode is stabilised; manual takes pilot input; guided
 * and the trajectories follow set-points; AUTO_ENABLED while a trajectory
 * (mission or spiral) runs unpaused. */
static uint8_t app_base_mode(uint32_t mode)
{
    uint8_t base = (uint8_t)(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED);
    if (app.modes.armed) {
        base |= MAV_MODE_FLAG_SAFETY_ARMED;
    }
    if (mode == APP_MODE_MANUAL) {
        base |= MAV_MODE_FLAG_MANUAL_INPUT_ENABLED;
    } else if (mode != APP_MODE_POSHOLD) {
        base |= MAV_MODE_FLAG_GUIDED_ENABLED;
    }
    if ((mode == APP_MODE_AUTO || mode == APP_MODE_CIRCLE) && !app.modes.paused) {
        base |= MAV_MODE_FLAG_AUTO_ENABLED;
    }
    return base;
}

void app_send_heartbeat(void)
{
    mavlink_message_t msg;
    const uint32_t custom = app_mode();
    const uint8_t base = app_base_mode(custom);
    uint8_t status;
    if (app.sched.failsafe || !app.sched.ctl_ok || app.sched.fallback) {
        status = MAV_STATE_CRITICAL;
    } else if (app.modes.armed) {
        status = MAV_STATE_ACTIVE;
    } else {
        status = MAV_STATE_STANDBY;
    }
    mavlink_msg_heartbeat_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, MAV_TYPE_SUBMARINE,
                                    MAV_AUTOPILOT_GENERIC, base, custom, status);
    app_send(&msg);
}

static uint32_t app_time_boot_ms(void)
{
    return (uint32_t)(auvmpc_hal_time_us() / 1000u);
}

static uint16_t app_sat16(uint32_t v)
{
    return v > 0xFFFFu ? (uint16_t)0xFFFFu : (uint16_t)v;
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
            if (v[k] > 0.0f) {
                vsum += v[k];
                nv++;
            }
            isum += a[k];
        }
    }
    if (fresh == 0u || nv == 0u) {
        return false;
    }
    *volts = vsum / (float)nv;
    *amps = isum;
    return true;
}

static void app_send_sys_status(void)
{
    mavlink_message_t msg;
    float volts = 0.0f, amps = 0.0f;
    const bool batt = app_battery(auvmpc_hal_time_us(), &volts, &amps);
    const uint32_t sensors = MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_VISION_POSITION |
                             MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | (batt ? MAV_SYS_STATUS_SENSOR_BATTERY : 0u);
    const uint32_t health = ((app.nav.nav_seen && !app.sched.failsafe) ? sensors
                                                                        : MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS) |
                            (batt ? MAV_SYS_STATUS_SENSOR_BATTERY : 0u);
    const uint16_t mv = batt ? app_sat16((uint32_t)(volts * 1000.0f + 0.5f)) : UINT16_MAX;
    const int16_t ca = batt ? (int16_t)(amps * 100.0f > 32000.0f ? 32000.0f : amps * 100.0f) : (int16_t)-1;
    const float ts_us = (float)app.sched.settings.ts * 1e6f;
    const uint32_t load = ts_us > 0.0f ? (uint32_t)((float)app.sched.step_us * 1000.0f / ts_us) : 0u;
    const uint32_t errors = app.cnt.rx_bad_crc + app.cnt.rx_unknown_id + app.cnt.rx_bad_signature;
    mavlink_msg_sys_status_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, sensors, sensors, health,
                                     app_sat16(load), mv, ca, -1, 0, app_sat16(errors),
                                     app_sat16(app.cnt.odometry_rejected), app_sat16(app.cnt.param_rejected),
                                     app_sat16(app.cnt.mission_rejected), app_sat16(app.cnt.command_rejected), 0,
                                     0, 0);
    app_send(&msg);
}

static void app_send_attitude(void)
{
    mavlink_message_t msg;
    mavlink_msg_attitude_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app_time_boot_ms(), app.nav.roll,
                                   (float)app.nav.eta[3], (float)app.nav.eta[4], app.nav.rollspeed,
                                   (float)app.nav.nu[3], (float)app.nav.nu[4]);
    app_send(&msg);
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

static void app_send_local_position(void)
{
    mavlink_message_t msg;
    float v[3];
    app_body_to_ned(app.nav.eta, app.nav.nu, v);
    mavlink_msg_local_position_ned_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app_time_boot_ms(),
                                             (float)app.nav.eta[0], (float)app.nav.eta[1], (float)app.nav.eta[2],
                                             v[0], v[1], v[2]);
    app_send(&msg);
}

static void app_send_target(void)
{
    mavlink_message_t msg;
    float v[3];
    /* Position, velocity and yaw are set; acceleration and yaw rate ignored. */
    const uint16_t mask = POSITION_TARGET_TYPEMASK_AX_IGNORE | POSITION_TARGET_TYPEMASK_AY_IGNORE |
                          POSITION_TARGET_TYPEMASK_AZ_IGNORE | POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE;
    app_body_to_ned(app.nav.eta, app.sched.out.nu_cmd, v);
    mavlink_msg_position_target_local_ned_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app_time_boot_ms(),
                                                    MAV_FRAME_LOCAL_NED, mask, (float)app.sched.ref_now[0],
                                                    (float)app.sched.ref_now[1], (float)app.sched.ref_now[2], v[0],
                                                    v[1], v[2], 0.0f, 0.0f, 0.0f, (float)app.sched.ref_now[4], 0.0f);
    app_send(&msg);
}

static void app_send_actuators(void)
{
    mavlink_message_t msg;
    float act[32];
    int i;
    memset(act, 0, sizeof act);
    for (i = 0; i < AUVMPC_NDOF; ++i) {
        act[i] = (float)app.sched.tau[i];
    }
    mavlink_msg_actuator_output_status_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app.nav.clock_us, 0x1Fu,
                                                 act);
    app_send(&msg);
}

/* AUVMPC_ESC_STATUS (the dialect's ESC_STATUS) of ESCs 0..3 and 4..7, when the source has fresh data. */
static void app_send_esc_status(uint64_t now)
{
    uint8_t first;
    if (app.tel.esc_fn == NULL) {
        return;
    }
    for (first = 0; first < 8u; first = (uint8_t)(first + 4u)) {
        mavlink_message_t msg;
        int32_t rpm[4];
        float volts[4], amps[4];
        unsigned j;
        if (app.tel.esc_fn(app.tel.esc_ctx, first, now, rpm, volts, amps) == 0u) {
            continue;
        }
        for (j = 0; j < 4u; ++j) { /* the source should not give NaN/Inf; if it does, 0 goes out */
            volts[j] = app_finite_range(volts[j], 3.0e38f) ? volts[j] : 0.0f;
            amps[j] = app_finite_range(amps[j], 3.0e38f) ? amps[j] : 0.0f;
        }
        mavlink_msg_auvmpc_esc_status_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, first, app.nav.clock_us,
                                                rpm, volts, amps);
        app_send(&msg);
    }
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

void app_send_mpc_status(void)
{
    mavlink_message_t msg;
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
        app.sched.cost_est, app.sched.cost_est_period, app.nav.est_rejected, (float)app.nav.est.innov_max);
    app_send(&msg);
}

static void app_send_link_stats(void)
{
    mavlink_message_t msg;
    const app_counters_t *c = &app.cnt;
    mavlink_msg_auvmpc_link_stats_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, c->rx_frames, c->rx_bad_crc,
                                            c->rx_unknown_id, c->rx_bad_signature, c->odometry_rejected,
                                            c->param_rejected, c->mission_rejected, c->command_rejected,
                                            c->odometry_received, c->control_steps, c->tx_frames,
                                            c->tx_overflow);
    app_send(&msg);
}

static void app_send_autopilot_version(void)
{
    mavlink_message_t msg;
    uint8_t custom[8];
    uint8_t uid2[18];
    /* What the firmware does: MAVLink 2, C-cast parameter values, missions in
     * MISSION_ITEM_INT, COMMAND_INT, SET_POSITION_TARGET_LOCAL_NED and
     * _GLOBAL_INT. (Not: FTP, fence, rally, float MISSION_ITEM, attitude
     * targets, terrain, flight termination.) */
    const uint64_t caps = MAV_PROTOCOL_CAPABILITY_MAVLINK2 | MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST |
                          MAV_PROTOCOL_CAPABILITY_MISSION_INT | MAV_PROTOCOL_CAPABILITY_COMMAND_INT |
                          MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED |
                          MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT;
    memset(custom, 0, sizeof custom);
    memset(uid2, 0, sizeof uid2);
    mavlink_msg_autopilot_version_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, caps, APP_FW_VERSION, 0, 0, 0,
                                            custom, custom, custom, 0, 0, 0, uid2);
    app_send(&msg);
}

static void app_send_protocol_version(void)
{
    mavlink_message_t msg;
    uint8_t hash[8];
    memset(hash, 0, sizeof hash); /* no git hashes on board */
    mavlink_msg_protocol_version_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, 200u, 200u, 200u, hash, hash);
    app_send(&msg);
}

static void app_send_battery_status(uint64_t now)
{
    mavlink_message_t msg;
    uint16_t cells[10];
    uint16_t ext[4];
    float volts, amps;
    int k;
    uint32_t mv;
    if (!app_battery(now, &volts, &amps)) {
        return;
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
                                         MAV_BATTERY_TYPE_UNKNOWN, INT16_MAX, cells,
                                         (int16_t)(amps * 100.0f > 32000.0f ? 32000.0f : amps * 100.0f), -1, -1,
                                         -1, 0, MAV_BATTERY_CHARGE_STATE_UNDEFINED, ext, 0, 0);
    app_send(&msg);
}

static void app_send_global_position(void)
{
    mavlink_message_t msg;
    float v[3];
    int32_t lat, lon;
    float hdg;
    if (!app.mis.origin_set) {
        return;
    }
    app_body_to_ned(app.nav.eta, app.nav.nu, v);
    app_local_to_global((float)app.nav.eta[0], (float)app.nav.eta[1], &lat, &lon);
    hdg = (float)app.nav.eta[4] * 5729.578f;
    while (hdg < 0.0f) {
        hdg += 36000.0f;
    }
    while (hdg >= 36000.0f) {
        hdg -= 36000.0f;
    }
    mavlink_msg_global_position_int_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app_time_boot_ms(), lat, lon,
                                              app.mis.origin_alt_mm - (int32_t)((float)app.nav.eta[2] * 1000.0f),
                                              -(int32_t)((float)app.nav.eta[2] * 1000.0f), (int16_t)(v[0] * 100.0f),
                                              (int16_t)(v[1] * 100.0f), (int16_t)(v[2] * 100.0f), (uint16_t)hdg);
    app_send(&msg);
}

void app_send_origin(void)
{
    mavlink_message_t msg;
    if (!app.mis.origin_set) {
        return;
    }
    mavlink_msg_gps_global_origin_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app.mis.origin_lat,
                                            app.mis.origin_lon, app.mis.origin_alt_mm, app.nav.clock_us);
    app_send(&msg);
}

/* HOME_POSITION: home is the origin (local 0 0 0), level, heading north. */
void app_send_home(void)
{
    mavlink_message_t msg;
    const float q[4] = {1.0f, 0.0f, 0.0f, 0.0f};
    if (!app.mis.origin_set) {
        return;
    }
    mavlink_msg_home_position_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app.mis.origin_lat,
                                        app.mis.origin_lon, app.mis.origin_alt_mm, 0.0f, 0.0f, 0.0f, q, 0.0f, 0.0f,
                                        0.0f, app.nav.clock_us);
    app_send(&msg);
}

void app_text_s(app_text_t *t, const char *s)
{
    const char *c = s;
    while (*c != '\0' && t->n < APP_STATUSTEXT_LEN) { /* bounded by the text's room */
        t->buf[t->n++] = *c++;
    }
    t->buf[t->n] = '\0';
}

void app_text_u(app_text_t *t, uint32_t v)
{
    char d[11];
    int k = 0;
    do {
        d[k++] = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v != 0u && k < 10);
    while (k > 0 && t->n < APP_STATUSTEXT_LEN) {
        t->buf[t->n++] = d[--k];
    }
    t->buf[t->n] = '\0';
}

/* CURRENT_MODE of the mode in force (std_modes.h). */
static void app_send_current_mode(void)
{
    mavlink_current_mode_t c;
    mavlink_message_t msg;
    auvmpc_std_modes_current(app_mode(), &c);
    mavlink_msg_current_mode_encode_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, &c);
    app_send(&msg);
}

void app_send_available_modes(void)
{
    mavlink_available_modes_t am;
    mavlink_message_t msg;
    while (auvmpc_std_modes_next(&app.modes.std, &am)) { /* at most AUVMPC_STD_MODES_N */
        mavlink_msg_available_modes_encode_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, &am);
        app_send(&msg);
    }
}

/* Message id -> telemetry stream (SET_MESSAGE_INTERVAL); -1: none. Messages
 * that share a stream share its rate. */
static int app_stream_of(uint32_t id)
{
    switch (id) {
    case MAVLINK_MSG_ID_HEARTBEAT:
    case MAVLINK_MSG_ID_CURRENT_MODE: return TEL_HB; /* std_modes.h */
    case MAVLINK_MSG_ID_ATTITUDE: return TEL_ATT;
    case MAVLINK_MSG_ID_LOCAL_POSITION_NED:
    case MAVLINK_MSG_ID_GLOBAL_POSITION_INT: return TEL_POS;
    case MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: return TEL_TGT;
    case MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS:
    case MAVLINK_MSG_ID_AUVMPC_ESC_STATUS: return TEL_ACT;
    case MAVLINK_MSG_ID_AUVMPC_MPC_STATUS: return TEL_MPC;
    case MAVLINK_MSG_ID_SYS_STATUS:
    case MAVLINK_MSG_ID_BATTERY_STATUS: return TEL_SYS;
    case MAVLINK_MSG_ID_AUVMPC_LINK_STATS: return TEL_LINK;
    case MAVLINK_MSG_ID_MISSION_CURRENT: return TEL_MISSION;
    case MAVLINK_MSG_ID_HOME_POSITION:
    case MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: return TEL_HOME;
    default: return -1;
    }
}

/* The rate of a stream now, Hz (0: off). */
float app_tel_hz(int k)
{
    if (app.tel.rate_override[k] >= 0.0f) {
        return app.tel.rate_override[k];
    }
    if (k == TEL_HB) return 1.0f;
    if (k == TEL_MISSION) return app.mis.mission_count > 0u ? 1.0f : 0.0f;
    if (k == TEL_HOME) return app.mis.origin_set ? APP_HOME_HZ : 0.0f;
    return app_p(app.tel.idx_tel[k]);
}

/* SET_MESSAGE_INTERVAL: interval us (-1 off, 0 the default), at most 50 Hz. */
uint8_t app_cmd_message_interval(float id, float interval)
{
    const int k = (id >= 0.0f && id < 16777216.0f) ? app_stream_of((uint32_t)id) : -1;
    if (k < 0 || interval != interval) {
        return MAV_RESULT_DENIED;
    }
    if (interval == 0.0f) {
        app.tel.rate_override[k] = -1.0f;
    } else if (interval < 0.0f) {
        app.tel.rate_override[k] = 0.0f;
    } else {
        const float hz = 1e6f / interval;
        app.tel.rate_override[k] = hz > 50.0f ? 50.0f : hz;
    }
    app.tel.tel_next[k] = 0u;
    return MAV_RESULT_ACCEPTED;
}

void app_send_message_interval(float id)
{
    mavlink_message_t msg;
    const uint32_t mid = (id >= 0.0f && id < 16777216.0f) ? (uint32_t)id : 0u;
    const int k = app_stream_of(mid);
    float hz;
    int32_t us;
    if (k < 0) {
        us = 0; /* not available */
    } else {
        hz = app_tel_hz(k);
        us = hz > 0.0f ? (int32_t)(1e6f / hz) : -1;
    }
    mavlink_msg_message_interval_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, (uint16_t)mid, us);
    app_send(&msg);
}

/* What REQUEST_MESSAGE can have. */
bool app_can_send(uint32_t id)
{
    switch (id) {
    case MAVLINK_MSG_ID_AUTOPILOT_VERSION:
    case MAVLINK_MSG_ID_PROTOCOL_VERSION:
    case MAVLINK_MSG_ID_HEARTBEAT:
    case MAVLINK_MSG_ID_SYS_STATUS:
    case MAVLINK_MSG_ID_MISSION_CURRENT:
    case MAVLINK_MSG_ID_AUVMPC_LINK_STATS:
    case MAVLINK_MSG_ID_AUVMPC_MPC_STATUS:
    case MAVLINK_MSG_ID_CURRENT_MODE:
        return true;
    case MAVLINK_MSG_ID_ATTITUDE:
    case MAVLINK_MSG_ID_LOCAL_POSITION_NED:
        return app.nav.nav_seen;
    case MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
        return app.nav.nav_seen && app.mis.origin_set;
    case MAVLINK_MSG_ID_HOME_POSITION:
    case MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN:
        return app.mis.origin_set;
    case MAVLINK_MSG_ID_BATTERY_STATUS: {
        float v, a;
        return app_battery(auvmpc_hal_time_us(), &v, &a);
    }
    default:
        return false;
    }
}

void app_send_by_id(uint32_t id)
{
    switch (id) {
    case MAVLINK_MSG_ID_AUTOPILOT_VERSION: app_send_autopilot_version(); break;
    case MAVLINK_MSG_ID_PROTOCOL_VERSION: app_send_protocol_version(); break;
    case MAVLINK_MSG_ID_HEARTBEAT: app_send_heartbeat(); break;
    case MAVLINK_MSG_ID_SYS_STATUS: app_send_sys_status(); break;
    case MAVLINK_MSG_ID_MISSION_CURRENT: app_send_mission_current(); break;
    case MAVLINK_MSG_ID_AUVMPC_LINK_STATS: app_send_link_stats(); break;
    case MAVLINK_MSG_ID_AUVMPC_MPC_STATUS: app_send_mpc_status(); break;
    case MAVLINK_MSG_ID_ATTITUDE: app_send_attitude(); break;
    case MAVLINK_MSG_ID_LOCAL_POSITION_NED: app_send_local_position(); break;
    case MAVLINK_MSG_ID_GLOBAL_POSITION_INT: app_send_global_position(); break;
    case MAVLINK_MSG_ID_HOME_POSITION: app_send_home(); break;
    case MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: app_send_origin(); break;
    case MAVLINK_MSG_ID_BATTERY_STATUS: app_send_battery_status(auvmpc_hal_time_us()); break;
    case MAVLINK_MSG_ID_CURRENT_MODE: app_send_current_mode(); break;
    default: break;
    }
}

void app_telemetry_poll(uint64_t now)
{
    int k;
    uint32_t c0;
    for (k = 0; k < TEL_N; ++k) {
        const float hz = app_tel_hz(k);
        if (hz <= 0.0f || now < app.tel.tel_next[k]) {
            continue;
        }
        if (auvmpc_hal_write_space(AUVMPC_HAL_STREAM_MAVLINK) < MAVLINK_MAX_PACKET_LEN) {
            return;
        }
        {
            /* A rate below 1e-6 Hz is taken as 1e-6 Hz (the cast stays in range). */
            const float period_us = 1e6f / hz;
            app.tel.tel_next[k] = now + (period_us < 1e12f ? (uint64_t)period_us : (uint64_t)1000000000000u);
        }
        c0 = app_ticks();
        switch (k) {
        case TEL_HB:
            app_send_heartbeat();
            app_send_current_mode(); /* std_modes.h */
            break;
        case TEL_ATT: if (app.nav.nav_seen) app_send_attitude(); break;
        case TEL_POS:
            if (app.nav.nav_seen) {
                app_send_local_position();
                app_send_global_position();
            }
            break;
        case TEL_TGT: if (app.nav.nav_seen) app_send_target(); break;
        case TEL_ACT: app_send_actuators(); app_send_esc_status(now); break;
        case TEL_MPC: app_send_mpc_status(); break;
        case TEL_SYS:
            app_send_sys_status();
            app_send_battery_status(now);
            break;
        case TEL_HOME:
            app_send_home();
            app_send_origin();
            break;
        case TEL_LINK: app_send_link_stats(); break;
        case TEL_MISSION: app_send_mission_current(); break;
        default: break;
        }
        app.sched.cost_io_acc += app_ticks() - c0;
    }
}

void app_telemetry_init(void)
{
    static const char *const tel_names[TEL_N] = {NULL, "TEL_ATT_HZ", "TEL_POS_HZ", "TEL_TGT_HZ", "TEL_ACT_HZ",
                                                 "TEL_MPC_HZ", "TEL_SYS_HZ", "TEL_LINK_HZ", NULL, NULL};
    int k;
    for (k = 0; k < TEL_N; ++k) {
        app.tel.idx_tel[k] = tel_names[k] != NULL ? auvmpc_params_find(tel_names[k]) : -1;
        app.tel.rate_override[k] = -1.0f;
    }
}
