/**
 * @file app_telemetry.h
 * @brief Telemetry: the messages (app_tel_msgs.c) in one table, streams and rates, requested messages.
 *
 * State: the stream rates (parameters, SET_MESSAGE_INTERVAL), when each is
 * next due, the ESC telemetry source.
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_TELEMETRY_H
#define AUVMPC_APP_TELEMETRY_H

/* Telemetry streams with a rate parameter. */
enum { TEL_HB, TEL_ATT, TEL_POS, TEL_TGT, TEL_ACT, TEL_MPC, TEL_SYS, TEL_LINK, TEL_MISSION, TEL_HOME, TEL_N };

typedef struct {
    int idx_tel[TEL_N];
    float rate_override[TEL_N]; /* SET_MESSAGE_INTERVAL, Hz; < 0: the parameter's rate */
    uint64_t tel_next[TEL_N];
    int idx_profile;          /* MAV_PROFILE: 0 ArduSub face, 1 generic */
    auvmpc_app_esc_fn esc_fn; /* ESC_STATUS telemetry source (NULL: none) */
    void *esc_ctx;
    auvmpc_std_modes_t std;   /* AVAILABLE_MODES asked for, the mode CURRENT_MODE last told (std_modes.h) */
} app_tel_t;

/* A message's send function (app_tel_msgs.c): whether the message can be
 * had now (navigation seen, origin set, fresh ESC data...) and, when send
 * is true, sending it then. now: the HAL clock, us. O(1) each. */

bool app_tel_heartbeat(uint64_t now, bool send);
bool app_tel_current_mode(uint64_t now, bool send);
bool app_tel_attitude(uint64_t now, bool send);
bool app_tel_local_position(uint64_t now, bool send);
bool app_tel_global_position(uint64_t now, bool send);
bool app_tel_vfr_hud(uint64_t now, bool send);
bool app_tel_target(uint64_t now, bool send);
bool app_tel_actuators(uint64_t now, bool send);
bool app_tel_esc_status(uint64_t now, bool send);
bool app_tel_servo_output(uint64_t now, bool send);
bool app_tel_mpc_status(uint64_t now, bool send);
bool app_tel_sys_status(uint64_t now, bool send);
bool app_tel_battery_status(uint64_t now, bool send);
bool app_tel_gps_raw(uint64_t now, bool send);
bool app_tel_pressure(uint64_t now, bool send);
bool app_tel_ext_state(uint64_t now, bool send);
bool app_tel_link_stats(uint64_t now, bool send);
bool app_tel_mission_current(uint64_t now, bool send);
bool app_tel_home(uint64_t now, bool send);
bool app_tel_origin(uint64_t now, bool send);
bool app_tel_autopilot_version(uint64_t now, bool send);
bool app_tel_protocol_version(uint64_t now, bool send);

/** MISSION_CURRENT: the item in progress, the count and the mission state. O(1). */
void app_send_mission_current(void);

/** HEARTBEAT: the mode in force, base_mode flags and the system status (the profile's autopilot). O(1). */
void app_send_heartbeat(void);

/** AUVMPC_MPC_STATUS: the last control step's report (costs, QP status, cost clock parts, current). O(1). */
void app_send_mpc_status(void);

/** STATUSTEXT with the project's name and version (and the profile). O(1). */
void app_send_boot_text(void);

/** AVAILABLE_MODES: every one a REQUEST_MESSAGE asked for (app_tel_std_request, kept in app.tel.std), at most AUVMPC_STD_MODES_N; none when nothing was asked. */
void app_send_available_modes(void);

/** A REQUEST_MESSAGE of AVAILABLE_MODES (param2 index) kept for app_send_available_modes:
 *  auvmpc_std_modes_request on app.tel.std. O(1). */
uint8_t app_tel_std_request(uint32_t msgid, float index);

/** The rate of a stream now, Hz (0: off). */
float app_tel_hz(int k);

/** SET_MESSAGE_INTERVAL: interval us (-1 off, 0 the default), at most 50 Hz. */
uint8_t app_cmd_message_interval(float id, float interval);

/** MESSAGE_INTERVAL of a message id (0: not available, -1: off). */
void app_send_message_interval(float id);

/** What REQUEST_MESSAGE can have: a message of the table available now. O(table). */
bool app_can_send(uint32_t id);

/** Send one message by id (REQUEST_MESSAGE, after its acknowledgement); ids app_can_send refuses are not sent. O(table). */
void app_send_by_id(uint32_t id);

/** REQUEST_DATA_STREAM: ArduPilot's stream groups onto the streams (app_telemetry.c). O(1). */
void app_on_request_data_stream(const mavlink_message_t *m);

/** Send each telemetry stream that is due at now (HAL clock), while the stream has room.
 * @return its cost on the cost clock (APP_COST_HZ), for the scheduler's I/O count. */
uint32_t app_telemetry_poll(uint64_t now);

/** HEARTBEAT (and CURRENT_MODE) due now: sent by the next app_telemetry_poll. O(1). */
void app_tel_hb_now(void);

/**
 * Set the module's part of the context up after auvmpc_app_init zeroed it (parameter indices, defaults).
 * O(parameters).
 */
void app_telemetry_init(void);

#endif /* AUVMPC_APP_TELEMETRY_H */
