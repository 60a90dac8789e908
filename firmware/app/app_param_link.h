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
    int set_idx;     /* the PARAM_SET being answered (app_on_param_set, app_param_set_done) */
    float set_old;   /* its value before, put back when the settings are refused */
    uint8_t set_res; /* auvmpc_param_result_t of its checks; AUVMPC_PARAM_OK: in force, for the scheduler to apply */
    app_param_client_t client[APP_PARAM_CLIENTS];
} app_param_link_t;

/** After settings from the parameters were applied (app_apply_settings true): the system id in force. O(1). */
void app_param_applied(void);

/** PARAM_REQUEST_LIST: start (or restart) the sender's own list of every parameter (app_param_stream_poll). O(clients). */
void app_on_param_request_list(const mavlink_message_t *m);

/** PARAM_REQUEST_READ: one PARAM_VALUE by index or name. */
void app_on_param_request_read(const mavlink_message_t *m);

/**
 * PARAM_SET, first half: decode and check the value (the result in app.par.set_res) and, when it passes, put it in
 * force. false: nothing to answer (not for us; an unknown name, said here). true: the scheduler applies the
 * settings when set_res is AUVMPC_PARAM_OK (app_apply_settings) and calls app_param_set_done. O(parameters).
 */
bool app_on_param_set(const mavlink_message_t *m);

/**
 * PARAM_SET, second half: a refused check said; put the old value back when the settings were refused (applied
 * false, the check passed), else the system
 * id in force and the value stored; answered with the value in force, on every link (the sender included). A value
 * applied but not stored is said in a STATUSTEXT (the answer still shows it: it is in force until a restart).
 * Cost: a store save.
 */
void app_param_set_done(bool applied);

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

/** Every parameter back to its default (the values in force; applied by the caller). O(parameters). */
void app_param_defaults(void);

#endif /* AUVMPC_APP_PARAM_LINK_H */
