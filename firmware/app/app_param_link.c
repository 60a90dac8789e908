/*
 * Parameter link of the firmware application: the MAVLink parameter protocol
 * (PARAM_REQUEST_LIST/READ, PARAM_SET, PARAM_VALUE) over params.c's table,
 * and applying the parameters to the controller.
 */
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"

/* PARAM_VALUE of a parameter: to every peer (to < 0) or to one. */
static void app_send_param_to(uint16_t index, int to)
{
    mavlink_message_t msg;
    char id[AUVMPC_PARAM_NAME_LEN];
    const auvmpc_param_def_t *d = auvmpc_params_def(index);
    if (d == NULL) {
        return;
    }
    memset(id, 0, sizeof id);
    memcpy(id, d->name, strlen(d->name) < sizeof id ? strlen(d->name) : sizeof id);
    mavlink_msg_param_value_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, id,
                                      app_param_encode(app.par.params.value[index], d->type), /* app_param_enc.h */
                                      d->type, auvmpc_params_count(), index);
    if (to < 0) {
        app_send(&msg);
    } else {
        uint8_t buf[MAVLINK_MAX_PACKET_LEN];
        const uint16_t len = mavlink_msg_to_send_buffer(buf, &msg);
        if (auvmpc_hal_mav_write_to((uint8_t)to, buf, len)) {
            app.cnt.tx_frames++;
        } else {
            app.cnt.tx_overflow++;
        }
    }
}

static void app_send_param(uint16_t index)
{
    app_send_param_to(index, -1);
}

void app_param_applied(void)
{
    app.par.sysid = (uint8_t)app_p(app.par.idx_sysid);
}

void app_on_param_request_list(const mavlink_message_t *m)
{
    mavlink_param_request_list_t r;
    const uint8_t peer = auvmpc_hal_mav_peer();
    app_param_client_t *c = NULL;
    unsigned k;
    mavlink_msg_param_request_list_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    for (k = 0; k < APP_PARAM_CLIENTS && c == NULL; ++k) {
        app_param_client_t *e = &app.par.client[k];
        if (e->active && e->sysid == m->sysid && e->compid == m->compid && e->peer == peer) {
            c = e; /* the same client asks again: its own list restarts */
        }
    }
    for (k = 0; k < APP_PARAM_CLIENTS && c == NULL; ++k) {
        if (!app.par.client[k].active) {
            c = &app.par.client[k];
        }
    }
    if (c == NULL) {
        c = &app.par.client[0];
        for (k = 1; k < APP_PARAM_CLIENTS; ++k) {
            if ((int32_t)(app.par.client[k].started - c->started) < 0) {
                c = &app.par.client[k]; /* the table is full: the oldest list gives way */
            }
        }
    }
    c->sysid = m->sysid;
    c->compid = m->compid;
    c->peer = peer;
    c->next = 0;
    c->active = true;
    c->started = app.par.starts++;
}

void app_on_param_request_read(const mavlink_message_t *m)
{
    mavlink_param_request_read_t r;
    char id[AUVMPC_PARAM_NAME_LEN + 1];
    int idx;
    mavlink_msg_param_request_read_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    if (r.param_index >= 0) {
        idx = r.param_index < (int)auvmpc_params_count() ? r.param_index : -1;
    } else {
        memcpy(id, r.param_id, AUVMPC_PARAM_NAME_LEN);
        id[AUVMPC_PARAM_NAME_LEN] = '\0';
        idx = auvmpc_params_find(id);
    }
    if (idx < 0) {
        app.cnt.param_rejected++;
        return;
    }
    app_send_param((uint16_t)idx);
}

bool app_on_param_set(const mavlink_message_t *m)
{
    mavlink_param_set_t r;
    char id[AUVMPC_PARAM_NAME_LEN + 1];
    int idx;
    float value;
    const auvmpc_param_def_t *def;
    auvmpc_param_result_t res;
    mavlink_msg_param_set_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return false;
    }
    memcpy(id, r.param_id, AUVMPC_PARAM_NAME_LEN);
    id[AUVMPC_PARAM_NAME_LEN] = '\0';
    idx = auvmpc_params_find(id);
    if (idx < 0) {
        app.cnt.param_rejected++;
        app_statustext3(MAV_SEVERITY_WARNING, "param ", id, ": unknown");
        return false;
    }
    /* By name, whatever param_type says (MAVProxy sends REAL32 for every
     * parameter of a non-PX4 autopilot): the value is C-cast (the encoding
     * AUTOPILOT_VERSION announces), converted to the parameter's own type and
     * checked against its range. A REAL32 value for an integer parameter is
     * rounded to the nearest integer, as ArduPilot does; a fractional value
     * sent as an integer type is refused. */
    value = app_param_decode(r.param_value, r.param_type); /* the face's encoding (app_param_enc.h) */
    def = auvmpc_params_def((uint16_t)idx);
    if (def->type != AUVMPC_PARAM_TYPE_REAL32 && r.param_type == MAV_PARAM_TYPE_REAL32 && value == value &&
        value > -2.0e9f && value < 2.0e9f) {
        value = (float)(int32_t)(value + (value >= 0.0f ? 0.5f : -0.5f));
    }
    res = auvmpc_params_check((uint16_t)idx, value, 0u);
    app.par.set_idx = idx;
    app.par.set_res = (uint8_t)res;
    if (res == AUVMPC_PARAM_OK) {
        app.par.set_old = app.par.params.value[idx];
        app.par.params.value[idx] = value; /* in force: the scheduler applies it */
    }
    return true;
}

void app_param_set_done(bool applied)
{
    const int idx = app.par.set_idx;
    const char *id = auvmpc_params_def((uint16_t)idx)->name; /* the name as sent (found by it) */
    auvmpc_param_result_t res = (auvmpc_param_result_t)app.par.set_res;
    if (res == AUVMPC_PARAM_OK) {
        if (!applied) {
            app.par.params.value[idx] = app.par.set_old;
            res = AUVMPC_PARAM_INCONSISTENT;
        } else {
            app_param_applied();
        }
    }
    if (res != AUVMPC_PARAM_OK) {
        app.cnt.param_rejected++;
        app_statustext3(MAV_SEVERITY_WARNING, id, ": refused, ", auvmpc_param_result_str(res));
    } else {
        if (idx == app.mis.idx_loc_scale) {
            app_mission_rebuild(); /* local items are read with the new scale */
        }
        if (!app_store_save()) {
            app_statustext3(MAV_SEVERITY_WARNING, id, ": in force, NOT stored", " (lost at restart)");
        }
    }
    /* The protocol's answer either way: the value now in force. */
    app_send_param((uint16_t)idx);
}

void app_param_stream_poll(void)
{
    unsigned sent = 0, turn;
    app_store_poll(auvmpc_hal_time_us());
    /* The clients in turn, one PARAM_VALUE each per round, each while its peer has room. */
    for (turn = 0; turn < APP_PARAMS_PER_POLL * APP_PARAM_CLIENTS && sent < APP_PARAMS_PER_POLL; ++turn) {
        app_param_client_t *c = &app.par.client[app.par.rr];
        app.par.rr = (uint8_t)((app.par.rr + 1u) % APP_PARAM_CLIENTS);
        if (!c->active || auvmpc_hal_mav_write_space_to(c->peer) < MAVLINK_MAX_PACKET_LEN * 2u) {
            continue;
        }
        app_send_param_to(c->next, (int)c->peer);
        ++sent;
        c->next++;
        if (c->next >= auvmpc_params_count()) {
            c->active = false;
        }
    }
}

void app_param_defaults(void)
{
    auvmpc_params_defaults(&app.par.params);
}

void app_param_link_init(void)
{
    app.par.idx_sysid = auvmpc_params_find("SYSID_THISMAV");
    auvmpc_params_defaults(&app.par.params);
    app.par.sysid = (uint8_t)app_p(app.par.idx_sysid);
}
