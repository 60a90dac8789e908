/**
 * @file app_param_link.h
 * @brief Parameter link: the PARAM_* protocol over params.c's table.
 *
 * State: the parameter values in force, the system id, and one list cursor
 * per client: a client is the (system id, component id) of the
 * PARAM_REQUEST_LIST and the link peer it came from (hal.h's
 * auvmpc_hal_mav_peer); its list goes to that peer only, at its own pace, and
 * a client asking again restarts its own list, never another's. The table is
 * bounded (APP_PARAM_CLIENTS): a new client takes a free entry, else the one
 * started longest ago.
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_PARAM_LINK_H
#define AUVMPC_APP_PARAM_LINK_H

#define APP_PARAM_CLIENTS 4u /* parameter lists streaming at once */

/** One client's PARAM_REQUEST_LIST in progress. */
typedef struct {
    uint32_t started; /* start order (app_param_link_t.starts when it began) */
    uint16_t next;    /* next index to send */
    uint8_t sysid, compid, peer;
    bool active;
} app_param_client_t;

typedef struct {
    auvmpc_params_t params;
    int idx_sysid;
    uint8_t sysid;
    uint8_t rr;      /* the client served first on the next poll (round robin) */
    uint32_t starts; /* lists started so far */
    app_param_client_t client[APP_PARAM_CLIENTS];
} app_param_link_t;

/**
 * Convert the parameters to controller settings and apply them (initialising the controller the first time); false
 * (nothing changed) when they do not form valid settings.
 */
bool app_apply_settings(void);

/** PARAM_REQUEST_LIST: start (or restart) the sender's own list of every parameter (app_param_stream_poll). O(clients). */
void app_on_param_request_list(const mavlink_message_t *m);

/** PARAM_REQUEST_READ: one PARAM_VALUE by index or name. */
void app_on_param_request_read(const mavlink_message_t *m);

/**
 * PARAM_SET: check, apply and store the value; answered with the value in force, on every link (the sender
 * included). A value applied but not stored is said in a STATUSTEXT (the answer still shows it: it is in force
 * until a restart).
 */
void app_on_param_set(const mavlink_message_t *m);

/**
 * Send the next few PARAM_VALUEs of the running lists (at most APP_PARAMS_PER_POLL in all, the clients in turn,
 * each while its peer has room); also the storage's fault reminders (app_store_poll). O(APP_PARAMS_PER_POLL).
 */
void app_param_stream_poll(void);

/**
 * Set the module's part of the context up after auvmpc_app_init zeroed it (parameter indices, defaults).
 * O(parameters).
 */
void app_param_link_init(void);

#endif /* AUVMPC_APP_PARAM_LINK_H */
