/*
 * Parameter link of the firmware application: the MAVLink parameter protocol
 * (PARAM_REQUEST_LIST/READ, PARAM_SET, PARAM_VALUE) over params.c's table,
 * and applying the parameters to the controller.
 */
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"

static void app_send_param(uint16_t index)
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
    app_send(&msg);
}

bool app_apply_settings(void)
{
    auvmpc_settings_t s;
    if (auvmpc_params_to_settings(&app.par.params, &s) != AUVMPC_OK) {
        return false;
    }
    if (app.sched.ctl_ok) {
        if (auvmpc_controller_set_settings(&app.sched.controller, &s) != AUVMPC_OK) {
            return false;
        }
    } else if (auvmpc_controller_init(&app.sched.controller, &app.sched.vehicle, &s) != AUVMPC_OK) {
        return false;
    } else {
        app.sched.ctl_ok = true;
    }
    app.sched.settings = s;
    app.par.sysid = (uint8_t)app_p(app.par.idx_sysid);
    return true;
}

void app_on_param_request_list(const mavlink_message_t *m)
{
    mavlink_param_request_list_t r;
    mavlink_msg_param_request_list_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    app.par.param_stream = true;
    app.par.param_next = 0;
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

void app_on_param_set(const mavlink_message_t *m)
{
    mavlink_param_set_t r;
    char id[AUVMPC_PARAM_NAME_LEN + 1];
    int idx;
    float value;
    const auvmpc_param_def_t *def;
    auvmpc_param_result_t res;
    mavlink_msg_param_set_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    memcpy(id, r.param_id, AUVMPC_PARAM_NAME_LEN);
    id[AUVMPC_PARAM_NAME_LEN] = '\0';
    idx = auvmpc_params_find(id);
    if (idx < 0) {
        app.cnt.param_rejected++;
        app_statustext3(MAV_SEVERITY_WARNING, "param ", id, ": unknown");
        return;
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
    if (res == AUVMPC_PARAM_OK) {
        const float old = app.par.params.value[idx];
        app.par.params.value[idx] = value;
        if (!app_apply_settings()) {
            app.par.params.value[idx] = old;
            res = AUVMPC_PARAM_INCONSISTENT;
        }
    }
    if (res != AUVMPC_PARAM_OK) {
        app.cnt.param_rejected++;
        app_statustext3(MAV_SEVERITY_WARNING, id, ": refused, ", auvmpc_param_result_str(res));
    } else {
        if (idx == app.mis.idx_loc_scale) {
            app_mission_rebuild(); /* local items are read with the new scale */
        }
        app_store_save();
    }
    /* The protocol's answer either way: the value now in force. */
    app_send_param((uint16_t)idx);
}

void app_param_stream_poll(void)
{
    unsigned k;
    for (k = 0; k < APP_PARAMS_PER_POLL && app.par.param_stream; ++k) {
        if (auvmpc_hal_write_space(AUVMPC_HAL_STREAM_MAVLINK) < MAVLINK_MAX_PACKET_LEN * 2u) {
            return;
        }
        app_send_param(app.par.param_next);
        app.par.param_next++;
        if (app.par.param_next >= auvmpc_params_count()) {
            app.par.param_stream = false;
        }
    }
}

void app_param_link_init(void)
{
    app.par.idx_sysid = auvmpc_params_find("SYSID_THISMAV");
    auvmpc_params_defaults(&app.par.params);
    app.par.sysid = (uint8_t)app_p(app.par.idx_sysid);
}
