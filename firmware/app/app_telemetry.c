/*
 * Telemetry of the firmware application: one table of {message id, stream,
 * send function} (the send functions are in app_tel_msgs.c); the streams and
 * their rates (parameters, SET_MESSAGE_INTERVAL, REQUEST_DATA_STREAM); what
 * REQUEST_MESSAGE can have. A new message is one function and one row.
 */
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"

#define TEL_NONE 0xFFu /* a message sent only on request */

enum {
    APP_TF_HEARTBEAT,
    APP_TF_CURRENT_MODE,
    APP_TF_ATTITUDE,
    APP_TF_LOCAL_POSITION,
    APP_TF_GLOBAL_POSITION,
    APP_TF_VFR_HUD,
    APP_TF_TARGET,
    APP_TF_ACTUATORS,
    APP_TF_ESC_STATUS,
    APP_TF_SERVO_OUTPUT,
    APP_TF_MPC_STATUS,
    APP_TF_SYS_STATUS,
    APP_TF_BATTERY_STATUS,
    APP_TF_GPS_RAW,
    APP_TF_PRESSURE,
    APP_TF_EXT_STATE,
    APP_TF_LINK_STATS,
    APP_TF_MISSION_CURRENT,
    APP_TF_HOME,
    APP_TF_ORIGIN,
    APP_TF_AUTOPILOT_VERSION,
    APP_TF_PROTOCOL_VERSION,
};

/* The send function of a row, by number: a switch rather than function
 * pointers, so that the footprint tool's stack bound stays exact (an
 * indirect call could be any address-taken function). */
static bool app_tel_call(uint8_t f, uint64_t now, bool send)
{
    switch (f) {
    case APP_TF_HEARTBEAT: return app_tel_heartbeat(now, send);
    case APP_TF_CURRENT_MODE: return app_tel_current_mode(now, send);
    case APP_TF_ATTITUDE: return app_tel_attitude(now, send);
    case APP_TF_LOCAL_POSITION: return app_tel_local_position(now, send);
    case APP_TF_GLOBAL_POSITION: return app_tel_global_position(now, send);
    case APP_TF_VFR_HUD: return app_tel_vfr_hud(now, send);
    case APP_TF_TARGET: return app_tel_target(now, send);
    case APP_TF_ACTUATORS: return app_tel_actuators(now, send);
    case APP_TF_ESC_STATUS: return app_tel_esc_status(now, send);
    case APP_TF_SERVO_OUTPUT: return app_tel_servo_output(now, send);
    case APP_TF_MPC_STATUS: return app_tel_mpc_status(now, send);
    case APP_TF_SYS_STATUS: return app_tel_sys_status(now, send);
    case APP_TF_BATTERY_STATUS: return app_tel_battery_status(now, send);
    case APP_TF_GPS_RAW: return app_tel_gps_raw(now, send);
    case APP_TF_PRESSURE: return app_tel_pressure(now, send);
    case APP_TF_EXT_STATE: return app_tel_ext_state(now, send);
    case APP_TF_LINK_STATS: return app_tel_link_stats(now, send);
    case APP_TF_MISSION_CURRENT: return app_tel_mission_current(now, send);
    case APP_TF_HOME: return app_tel_home(now, send);
    case APP_TF_ORIGIN: return app_tel_origin(now, send);
    case APP_TF_AUTOPILOT_VERSION: return app_tel_autopilot_version(now, send);
    case APP_TF_PROTOCOL_VERSION: return app_tel_protocol_version(now, send);
    default: return false;
    }
}

/* The ids of the table fit 16 bits (a row is 4 bytes): the dialect's own are the largest. */
typedef char app_tel_ids_fit[(MAVLINK_MSG_ID_AUVMPC_MPC_STATUS <= 0xFFFF && MAVLINK_MSG_ID_AUVMPC_LINK_STATS <= 0xFFFF &&
                              MAVLINK_MSG_ID_AUVMPC_ESC_STATUS <= 0xFFFF) ? 1 : -1];

typedef struct {
    uint16_t id;
    uint8_t stream; /* TEL_*, or TEL_NONE */
    uint8_t fn;     /* APP_TF_*: the send function (app_tel_msgs.c) */
} app_tel_row_t;

/* Every message the firmware sends on its own or on request. Messages of one
 * stream go out in the order of their rows, and share its rate. */
static const app_tel_row_t app_tel_table[] = {
    {MAVLINK_MSG_ID_HEARTBEAT, TEL_HB, APP_TF_HEARTBEAT},
    {MAVLINK_MSG_ID_CURRENT_MODE, TEL_HB, APP_TF_CURRENT_MODE}, /* std_modes.h */
    {MAVLINK_MSG_ID_ATTITUDE, TEL_ATT, APP_TF_ATTITUDE},
    {MAVLINK_MSG_ID_LOCAL_POSITION_NED, TEL_POS, APP_TF_LOCAL_POSITION},
    {MAVLINK_MSG_ID_GLOBAL_POSITION_INT, TEL_POS, APP_TF_GLOBAL_POSITION},
    {MAVLINK_MSG_ID_VFR_HUD, TEL_POS, APP_TF_VFR_HUD},
    {MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED, TEL_TGT, APP_TF_TARGET},
    {MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS, TEL_ACT, APP_TF_ACTUATORS},
    {MAVLINK_MSG_ID_AUVMPC_ESC_STATUS, TEL_ACT, APP_TF_ESC_STATUS},
    {MAVLINK_MSG_ID_SERVO_OUTPUT_RAW, TEL_ACT, APP_TF_SERVO_OUTPUT},
    {MAVLINK_MSG_ID_AUVMPC_MPC_STATUS, TEL_MPC, APP_TF_MPC_STATUS},
    {MAVLINK_MSG_ID_SYS_STATUS, TEL_SYS, APP_TF_SYS_STATUS},
    {MAVLINK_MSG_ID_BATTERY_STATUS, TEL_SYS, APP_TF_BATTERY_STATUS},
    {MAVLINK_MSG_ID_GPS_RAW_INT, TEL_SYS, APP_TF_GPS_RAW},
    {MAVLINK_MSG_ID_SCALED_PRESSURE2, TEL_SYS, APP_TF_PRESSURE},
    {MAVLINK_MSG_ID_EXTENDED_SYS_STATE, TEL_SYS, APP_TF_EXT_STATE},
    {MAVLINK_MSG_ID_AUVMPC_LINK_STATS, TEL_LINK, APP_TF_LINK_STATS},
    {MAVLINK_MSG_ID_MISSION_CURRENT, TEL_MISSION, APP_TF_MISSION_CURRENT},
    {MAVLINK_MSG_ID_HOME_POSITION, TEL_HOME, APP_TF_HOME},
    {MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN, TEL_HOME, APP_TF_ORIGIN},
    {MAVLINK_MSG_ID_AUTOPILOT_VERSION, TEL_NONE, APP_TF_AUTOPILOT_VERSION},
    {MAVLINK_MSG_ID_PROTOCOL_VERSION, TEL_NONE, APP_TF_PROTOCOL_VERSION},
};
#define APP_TEL_ROWS (sizeof app_tel_table / sizeof app_tel_table[0])

static const app_tel_row_t *app_tel_row(uint32_t id)
{
    size_t i;
    for (i = 0; i < APP_TEL_ROWS; ++i) {
        if (app_tel_table[i].id == id) {
            return &app_tel_table[i];
        }
    }
    return NULL;
}

/* Message id -> telemetry stream (SET_MESSAGE_INTERVAL); -1: none. */
static int app_stream_of(uint32_t id)
{
    const app_tel_row_t *r = app_tel_row(id);
    return (r != NULL && r->stream != TEL_NONE) ? (int)r->stream : -1;
}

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

/* A stream's rate from a request: Hz (< 0: the default again), at most 50 Hz. */
static void app_tel_set_rate(int k, float hz)
{
    app.tel.rate_override[k] = hz < 0.0f ? -1.0f : (hz > 50.0f ? 50.0f : hz);
    app.tel.tel_next[k] = 0u;
}

uint8_t app_cmd_message_interval(float id, float interval)
{
    const int k = (id >= 0.0f && id < 16777216.0f) ? app_stream_of((uint32_t)id) : -1;
    if (k < 0 || interval != interval) {
        return MAV_RESULT_DENIED;
    }
    app_tel_set_rate(k, interval == 0.0f ? -1.0f : (interval < 0.0f ? 0.0f : 1e6f / interval));
    return MAV_RESULT_ACCEPTED;
}

/* REQUEST_DATA_STREAM (ArduPilot's stream groups, what QGroundControl's and
 * MAVProxy's ArduPilot support send at connect): EXTENDED_STATUS -> SYS,
 * RC_CHANNELS -> ACT, POSITION -> POS, EXTRA1 -> ATT; ALL -> all four.
 * start_stop 0 stops the streams; a rate of 0 keeps the default. The
 * firmware's own streams (MPC, LINK, TGT) and HEARTBEAT keep theirs. */
void app_on_request_data_stream(const mavlink_message_t *m)
{
    static const uint8_t groups[4][2] = {{MAV_DATA_STREAM_EXTENDED_STATUS, TEL_SYS},
                                         {MAV_DATA_STREAM_RC_CHANNELS, TEL_ACT},
                                         {MAV_DATA_STREAM_POSITION, TEL_POS},
                                         {MAV_DATA_STREAM_EXTRA1, TEL_ATT}};
    mavlink_request_data_stream_t r;
    unsigned g;
    mavlink_msg_request_data_stream_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    for (g = 0; g < 4u; ++g) {
        if (r.req_stream_id == groups[g][0] || r.req_stream_id == MAV_DATA_STREAM_ALL) {
            app_tel_set_rate((int)groups[g][1],
                             r.start_stop == 0u ? 0.0f : (r.req_message_rate == 0u ? -1.0f : (float)r.req_message_rate));
        }
    }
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

bool app_can_send(uint32_t id)
{
    const app_tel_row_t *r = app_tel_row(id);
    return r != NULL && app_tel_call(r->fn, auvmpc_hal_time_us(), false);
}

void app_send_by_id(uint32_t id)
{
    const app_tel_row_t *r = app_tel_row(id);
    if (r != NULL) {
        (void)app_tel_call(r->fn, auvmpc_hal_time_us(), true);
        if (id == MAVLINK_MSG_ID_AUTOPILOT_VERSION && app_ardusub()) {
            app_send_boot_text(); /* the project's own name beside the ArduSub version */
        }
    }
}

void app_tel_hb_now(void)
{
    app.tel.tel_next[TEL_HB] = 0u;
}

void app_send_available_modes(void)
{
    mavlink_available_modes_t am;
    mavlink_message_t msg;
    while (auvmpc_std_modes_next(&app.tel.std, &am)) { /* at most AUVMPC_STD_MODES_N */
        mavlink_msg_available_modes_encode_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, &am);
        app_send(&msg);
    }
}

uint8_t app_tel_std_request(uint32_t msgid, float index)
{
    return auvmpc_std_modes_request(&app.tel.std, msgid, index);
}

uint32_t app_telemetry_poll(uint64_t now)
{
    uint32_t cost = 0u;
    int k;
    if (auvmpc_std_modes_changed(&app.tel.std, app_mode())) {
        app_tel_hb_now(); /* HEARTBEAT and CURRENT_MODE on every change (std_modes.h) */
    }
    for (k = 0; k < TEL_N; ++k) {
        const float hz = app_tel_hz(k);
        uint32_t c0;
        size_t i;
        if (hz <= 0.0f || now < app.tel.tel_next[k]) {
            continue;
        }
        if (auvmpc_hal_write_space(AUVMPC_HAL_STREAM_MAVLINK) < MAVLINK_MAX_PACKET_LEN) {
            return cost;
        }
        {
            /* A rate below 1e-6 Hz is taken as 1e-6 Hz (the cast stays in range). */
            const float period_us = 1e6f / hz;
            app.tel.tel_next[k] = now + (period_us < 1e12f ? (uint64_t)period_us : (uint64_t)1000000000000u);
        }
        c0 = app_ticks();
        for (i = 0; i < APP_TEL_ROWS; ++i) {
            if (app_tel_table[i].stream == (uint8_t)k) {
                (void)app_tel_call(app_tel_table[i].fn, now, true);
            }
        }
        cost += app_ticks() - c0;
    }
    return cost;
}

void auvmpc_app_set_esc_source(auvmpc_app_esc_fn fn, void *ctx)
{
    app.tel.esc_fn = fn;
    app.tel.esc_ctx = ctx;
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
    app.tel.idx_profile = auvmpc_params_find("MAV_PROFILE");
}
