/**
 * @file app_telemetry.h
 * @brief Telemetry: frames out, STATUSTEXT, streams and rates, requested messages.
 *
 * State: the stream rates (parameters, SET_MESSAGE_INTERVAL), when each is
 * next due, the ESC telemetry source.
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_TELEMETRY_H
#define AUVMPC_APP_TELEMETRY_H

/* Telemetry streams with a rate parameter. */
enum { TEL_HB, TEL_ATT, TEL_POS, TEL_TGT, TEL_ACT, TEL_MPC, TEL_SYS, TEL_LINK, TEL_MISSION, TEL_HOME, TEL_N };

/* A STATUSTEXT assembled from pieces and numbers, without stdio. */
typedef struct {
    char buf[APP_STATUSTEXT_LEN + 1];
    size_t n;
} app_text_t;

typedef struct {
    int idx_tel[TEL_N];
    float rate_override[TEL_N]; /* SET_MESSAGE_INTERVAL, Hz; < 0: the parameter's rate */
    uint64_t tel_next[TEL_N];
    auvmpc_app_esc_fn esc_fn; /* ESC_STATUS telemetry source (NULL: none) */
    void *esc_ctx;
} app_tel_t;

/** Frame one message and write it to the MAVLink stream (counts tx_frames or tx_overflow). */
void app_send(const mavlink_message_t *msg);

/** STATUSTEXT of a severity; text cut at APP_STATUSTEXT_LEN characters. */
void app_statustext(uint8_t severity, const char *text);

/** STATUSTEXT "<prefix><name>: <reason>" without stdio. */
void app_statustext3(uint8_t severity, const char *a, const char *b, const char *c);

/** HEARTBEAT: the mode in force, base_mode flags and the system status. */
void app_send_heartbeat(void);

/** AUVMPC_MPC_STATUS: the last control step's report (costs, QP status, cost clock parts, current). */
void app_send_mpc_status(void);

/** GPS_GLOBAL_ORIGIN, when an origin is set. */
void app_send_origin(void);

/** HOME_POSITION: home is the origin (local 0 0 0), level, heading north. */
void app_send_home(void);

/** Append a string to a STATUSTEXT under construction (cut at its room). */
void app_text_s(app_text_t *t, const char *s);

/** Append an unsigned number in decimal to a STATUSTEXT under construction. */
void app_text_u(app_text_t *t, uint32_t v);

/** The rate of a stream now, Hz (0: off). */
float app_tel_hz(int k);

/** SET_MESSAGE_INTERVAL: interval us (-1 off, 0 the default), at most 50 Hz. */
uint8_t app_cmd_message_interval(float id, float interval);

/** MESSAGE_INTERVAL of a message id (0: not available, -1: off). */
void app_send_message_interval(float id);

/** What REQUEST_MESSAGE can have. */
bool app_can_send(uint32_t id);

/** Send one message by id (REQUEST_MESSAGE, after its acknowledgement); ids app_can_send refuses are not sent. */
void app_send_by_id(uint32_t id);

/** AVAILABLE_MODES: every one a REQUEST_MESSAGE asked for (auvmpc_std_modes_request kept in app.modes.std), at most AUVMPC_STD_MODES_N; none when nothing was asked. */
void app_send_available_modes(void);

/** Send each telemetry stream that is due at now (HAL clock), while the stream has room. */
void app_telemetry_poll(uint64_t now);

/**
 * Set the module's part of the context up after auvmpc_app_init zeroed it (parameter indices, defaults).
 * O(parameters).
 */
void app_telemetry_init(void);

#endif /* AUVMPC_APP_TELEMETRY_H */
