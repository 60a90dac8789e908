/*
 * Commands of the firmware application: COMMAND_LONG and COMMAND_INT (one
 * table, app_command), SET_MODE, DO_REPOSITION, TIMESYNC, and the MAVFTP NAK.
 * The modes' and telemetry's own commands are in app_modes.c and
 * app_telemetry.c.
 */
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"

static void app_ack(const mavlink_message_t *m, uint16_t command, uint8_t result)
{
    mavlink_message_t msg;
    if (result != MAV_RESULT_ACCEPTED) {
        app.cnt.command_rejected++;
    }
    mavlink_msg_command_ack_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, command, result, 0, 0, m->sysid,
                                      m->compid);
    app_send(&msg);
}

/* DO_REPOSITION: GUIDED to a global position. lat/lon degrees * 1e7
 * (INT32_MAX: keep the vehicle's), alt m up in frame (NaN: keep the depth). */
static uint8_t app_cmd_reposition(float speed, float flags, int32_t lat, int32_t lon, float alt, uint8_t frame)
{
    app_item_t raw;
    auvmpc_traj_waypoint_t w;
    const bool change_mode = ((uint32_t)(flags >= 0.0f && flags < 256.0f ? flags : 0.0f) &
                              (uint32_t)MAV_DO_REPOSITION_FLAGS_CHANGE_MODE) != 0u;
    if (!app.mis.origin_set) {
        app_statustext(MAV_SEVERITY_WARNING, "reposition refused: no origin (SET_GPS_GLOBAL_ORIGIN)");
        return MAV_RESULT_DENIED;
    }
    if (!app_frame_global(frame)) {
        return MAV_RESULT_DENIED;
    }
    if (!app.modes.armed) {
        app_statustext(MAV_SEVERITY_WARNING, "reposition refused: disarmed");
        return MAV_RESULT_TEMPORARILY_REJECTED;
    }
    if (app_mode() != APP_MODE_GUIDED && !change_mode) {
        app_statustext(MAV_SEVERITY_WARNING, "reposition refused: not in GUIDED");
        return MAV_RESULT_DENIED;
    }
    {
        int32_t la, lo;
        app_local_to_global((float)app.nav.eta[0], (float)app.nav.eta[1], &la, &lo);
        raw.x = lat == INT32_MAX ? la : lat;
        raw.y = lon == INT32_MAX ? lo : lon;
    }
    raw.frame = frame;
    raw.z = alt == alt ? alt
                       : ((frame == MAV_FRAME_GLOBAL || frame == MAV_FRAME_GLOBAL_INT)
                              ? (float)app.mis.origin_alt_mm * 1e-3f - (float)app.nav.eta[2]
                              : -(float)app.nav.eta[2]);
    raw.radius = 0.0f;
    raw.yaw = (float)NAN;
    if (app_item_to_local(&raw, &w) != MAV_MISSION_ACCEPTED) {
        return MAV_RESULT_DENIED;
    }
    if (!app_within_limit(&w, "reposition", -1)) {
        return MAV_RESULT_DENIED;
    }
    app_guided_go(&w, speed);
    app_statustext(MAV_SEVERITY_INFO, "guided: going to the reposition target");
    return MAV_RESULT_ACCEPTED;
}

/* The operator's word on a thruster (MAV_CMD_AUVMPC_THRUSTER_HEALTH): p1 the
 * thruster 1..8, p2 1 failed / 0 healthy, to the thruster link through the
 * port's sink (app.h's auvmpc_app_set_thruster_word_sink; DENIED without
 * one); the allocation and the MPC's bounds follow at the next thruster
 * command (app_thrusters.c says it again with the count). */
static uint8_t app_cmd_thruster_health(float thruster, float failed)
{
    char num[2] = {'0', '\0'};
    const bool f = failed == 1.0f;
    if (app.sched.word_fn == NULL) {
        return MAV_RESULT_DENIED;
    }
    if (!(thruster >= 1.0f && thruster <= 8.0f) || (!f && failed != 0.0f)) {
        return MAV_RESULT_FAILED;
    }
    num[0] = (char)('0' + (int)thruster);
    if (!app.sched.word_fn(app.sched.word_ctx, (unsigned)thruster - 1u, f)) {
        return MAV_RESULT_DENIED;
    }
    app_statustext3(f ? MAV_SEVERITY_CRITICAL : MAV_SEVERITY_NOTICE, "thruster ", num,
                    f ? " failed (operator)" : " healthy (operator)");
    return MAV_RESULT_ACCEPTED;
}

/* One command, from COMMAND_LONG (p[4], p[5] floats; x, y unused) or
 * COMMAND_INT (x, y the integers of params 5 and 6, frame given). */
static void app_command(const mavlink_message_t *m, uint16_t command, const float p[7], int32_t x, int32_t y,
                        uint8_t frame, bool is_int)
{
    uint8_t res;
    uint32_t reply = UINT32_MAX;
    bool interval_reply = false;
    switch (command) {
    case MAV_CMD_COMPONENT_ARM_DISARM:
        res = app_cmd_arm(p[0]);
        break;
    case MAV_CMD_MISSION_START:
        res = app_cmd_start();
        break;
    case MAV_CMD_DO_CHANGE_SPEED:
        res = app_cmd_change_speed(p[1]);
        break;
    case MAV_CMD_DO_PAUSE_CONTINUE:
        res = app_cmd_pause(p[0]);
        break;
    case MAV_CMD_DO_SET_MODE:
        res = app_cmd_do_set_mode(p[0], p[1], p[2]);
        break;
    case MAV_CMD_DO_SET_STANDARD_MODE: { /* std_modes.h */
        const uint32_t custom = auvmpc_std_modes_custom_of(p[0]);
        res = custom != 0u ? app_cmd_set_mode((float)MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, (float)custom)
                           : MAV_RESULT_FAILED;
        break;
    }
    case MAV_CMD_DO_REPOSITION:
        if (is_int) {
            res = app_cmd_reposition(p[0], p[1], x, y, p[6], frame);
        } else {
            /* COMMAND_LONG: degrees as floats, altitude above mean sea level */
            res = app_cmd_reposition(p[0], p[1], p[4] == p[4] ? (int32_t)(p[4] * 1e7f) : INT32_MAX,
                                     p[5] == p[5] ? (int32_t)(p[5] * 1e7f) : INT32_MAX, p[6], MAV_FRAME_GLOBAL);
        }
        break;
    case MAV_CMD_AUVMPC_THRUSTER_HEALTH:
        res = app_cmd_thruster_health(p[0], p[1]);
        break;
    case MAV_CMD_SET_MESSAGE_INTERVAL:
        res = app_cmd_message_interval(p[0], p[1]);
        break;
    case MAV_CMD_GET_MESSAGE_INTERVAL:
        res = MAV_RESULT_ACCEPTED;
        interval_reply = true;
        break;
    case MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
        reply = MAVLINK_MSG_ID_AUTOPILOT_VERSION;
        res = MAV_RESULT_ACCEPTED;
        break;
    case MAV_CMD_REQUEST_PROTOCOL_VERSION:
        reply = MAVLINK_MSG_ID_PROTOCOL_VERSION;
        res = MAV_RESULT_ACCEPTED;
        break;
    case MAV_CMD_GET_HOME_POSITION:
        reply = MAVLINK_MSG_ID_HOME_POSITION;
        res = app.mis.origin_set ? MAV_RESULT_ACCEPTED : MAV_RESULT_DENIED;
        break;
    case MAV_CMD_REQUEST_MESSAGE:
        reply = p[0] >= 0.0f && p[0] < 16777216.0f ? (uint32_t)p[0] : UINT32_MAX;
        res = app_can_send(reply) ? MAV_RESULT_ACCEPTED : app_tel_std_request(reply, p[1]);
        break;
    default:
        res = MAV_RESULT_UNSUPPORTED;
        break;
    }
    app_ack(m, command, res);
    app_mission_sync(); /* a mission the command started: MISSION_CURRENT of item 0 */
    /* The requested message follows its acknowledgement. */
    if (res == MAV_RESULT_ACCEPTED) {
        if (interval_reply) {
            app_send_message_interval(p[0]);
        } else if (reply != UINT32_MAX) {
            app_send_by_id(reply);
        }
    }
    app_send_available_modes(); /* the AVAILABLE_MODES asked for, if any (std_modes.h) */
}

void app_on_command_long(const mavlink_message_t *m)
{
    mavlink_command_long_t c;
    float p[7];
    mavlink_msg_command_long_decode(m, &c);
    if (!app_for_us(c.target_system, c.target_component)) {
        return;
    }
    p[0] = c.param1;
    p[1] = c.param2;
    p[2] = c.param3;
    p[3] = c.param4;
    p[4] = c.param5;
    p[5] = c.param6;
    p[6] = c.param7;
    app_command(m, c.command, p, 0, 0, MAV_FRAME_GLOBAL, false);
}

void app_on_command_int(const mavlink_message_t *m)
{
    mavlink_command_int_t c;
    float p[7];
    mavlink_msg_command_int_decode(m, &c);
    if (!app_for_us(c.target_system, c.target_component)) {
        return;
    }
    p[0] = c.param1;
    p[1] = c.param2;
    p[2] = c.param3;
    p[3] = c.param4;
    p[4] = (float)c.x;
    p[5] = (float)c.y;
    p[6] = c.z;
    app_command(m, c.command, p, c.x, c.y, c.frame, true);
}

/* SET_MODE: acknowledged with COMMAND_ACK of command 11, as ArduPilot does. */
void app_on_set_mode(const mavlink_message_t *m)
{
    mavlink_set_mode_t r;
    mavlink_msg_set_mode_decode(m, &r);
    if (r.target_system != app.par.sysid && r.target_system != 0u) {
        return;
    }
    app_ack(m, MAVLINK_MSG_ID_SET_MODE, app_cmd_set_mode((float)r.base_mode, (float)r.custom_mode));
    app_mission_sync();
}

void app_on_timesync(const mavlink_message_t *m)
{
    mavlink_timesync_t t;
    mavlink_message_t msg;
    mavlink_msg_timesync_decode(m, &t);
    if (t.tc1 != 0) {
        return; /* a reply to someone's request */
    }
    mavlink_msg_timesync_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg,
                                   (int64_t)(auvmpc_hal_time_us() * 1000u), t.ts1);
    app_send(&msg);
}

/* MAVFTP is not offered: every request gets a NAK, so that ground stations
 * fall back to the parameter and mission protocols. */
void app_on_ftp(const mavlink_message_t *m)
{
    mavlink_file_transfer_protocol_t f;
    mavlink_message_t msg;
    uint8_t payload[251];
    uint16_t seq;
    const uint8_t opcode_nak = 129u;
    const uint8_t err_unknown_command = 7u;
    const uint8_t err_file_not_found = 10u;
    uint8_t req;
    mavlink_msg_file_transfer_protocol_decode(m, &f);
    if (!app_for_us(f.target_system, f.target_component)) {
        return;
    }
    memcpy(&seq, f.payload, 2);
    req = f.payload[3];
    memset(payload, 0, sizeof payload);
    seq = (uint16_t)(seq + 1u);
    memcpy(payload, &seq, 2);
    payload[2] = f.payload[2]; /* session */
    payload[3] = opcode_nak;
    payload[4] = 1u;           /* size of data */
    payload[5] = req;          /* the request's opcode */
    /* Opening or listing: "no such file"; anything else: "unknown command". */
    payload[12] = (req == 3u || req == 4u || req == 6u || req == 11u) ? err_file_not_found : err_unknown_command;
    mavlink_msg_file_transfer_protocol_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, f.target_network, m->sysid,
                                                 m->compid, payload);
    app_send(&msg);
}
