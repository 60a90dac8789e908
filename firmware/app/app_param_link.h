/**
 * @file app_param_link.h
 * @brief Parameter link: the PARAM_* protocol over params.c's table.
 *
 * State: the parameter values in force, the system id, a running list.
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_PARAM_LINK_H
#define AUVMPC_APP_PARAM_LINK_H

typedef struct {
    auvmpc_params_t params;
    int idx_sysid;
    uint16_t param_next;
    uint8_t sysid;
    bool param_stream; /* PARAM_REQUEST_LIST in progress */
} app_param_link_t;

/**
 * Convert the parameters to controller settings and apply them (initialising the controller the first time); false
 * (nothing changed) when they do not form valid settings.
 */
bool app_apply_settings(void);

/** PARAM_REQUEST_LIST: start streaming every parameter (app_param_stream_poll). */
void app_on_param_request_list(const mavlink_message_t *m);

/** PARAM_REQUEST_READ: one PARAM_VALUE by index or name. */
void app_on_param_request_read(const mavlink_message_t *m);

/** PARAM_SET: check, apply and store the value; answered with the value in force. */
void app_on_param_set(const mavlink_message_t *m);

/** Send the next few PARAM_VALUEs of a running list while the stream has room. */
void app_param_stream_poll(void);

/**
 * Set the module's part of the context up after auvmpc_app_init zeroed it (parameter indices, defaults).
 * O(parameters).
 */
void app_param_link_init(void);

#endif /* AUVMPC_APP_PARAM_LINK_H */
