/*
 * Mission of the firmware application: the items as sent (MISSION_ITEM_INT)
 * and their local waypoints, the upload and download protocol, progress
 * along a running mission, and the global origin (home) the global frames
 * are converted around. Stored by app_store.c.
 */
#include "appmath.h"
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"

static void app_mission_ack(uint8_t sys, uint8_t comp, uint8_t type)
{
    mavlink_message_t msg;
    mavlink_msg_mission_ack_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, sys, comp, type,
                                      MAV_MISSION_TYPE_MISSION);
    app_send(&msg);
}

static void app_mission_request(void)
{
    mavlink_message_t msg;
    mavlink_msg_mission_request_int_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app.mis.upload_sys,
                                              app.mis.upload_comp, app.mis.upload_next, MAV_MISSION_TYPE_MISSION);
    app_send(&msg);
    app.mis.upload_last_us = auvmpc_hal_time_us();
}

static void app_mission_stop_if_running(void)
{
    if (app.modes.running && app.modes.running_source == APP_SRC_MISSION) {
        app_hold_here();
        app_statustext(MAV_SEVERITY_WARNING, "mission replaced: holding position");
    }
}

/* A held waypoint's radius field (app_mission.h): bit 30 set, the hold in
 * 0.1 s in bits 16..29 (at most 16000), the acceptance radius in cm in bits
 * 0..15: always a finite, normal, positive float, so copies keep its bits. */
#define APP_HOLD_MAX_RAD 655.0f /* m: a held waypoint's acceptance radius (16 bits of cm) */
static float app_hold_pack(float hold_s, float accept_m)
{
    const uint32_t ds = (uint32_t)(hold_s * 10.0f + 0.5f), cm = (uint32_t)(accept_m * 100.0f + 0.5f);
    const uint32_t bits = 0x40000000u | ((ds & 0x3FFFu) << 16) | (cm & 0xFFFFu);
    float f;
    memcpy(&f, &bits, sizeof f);
    return f;
}

static uint32_t app_hold_bits(const app_item_t *it)
{
    uint32_t b;
    memcpy(&b, &it->radius, sizeof b);
    return b;
}

float app_item_time(const app_item_t *it)
{
    const uint8_t kind = APP_ITEM_KIND(it->frame);
    if (kind == APP_KIND_WP_HOLD) {
        return (float)((app_hold_bits(it) >> 16) & 0x3FFFu) * 0.1f;
    }
    return (kind == APP_KIND_LOITER_TIME || kind == APP_KIND_DELAY) ? it->radius : 0.0f;
}

float app_item_accept(const app_item_t *it)
{
    const uint8_t kind = APP_ITEM_KIND(it->frame);
    if (kind == APP_KIND_WP_HOLD) {
        return (float)(app_hold_bits(it) & 0xFFFFu) * 0.01f;
    }
    if (kind != APP_KIND_WAYPOINT) {
        return 0.0f;
    }
    return it->radius < 0.0f ? -it->radius : it->radius; /* a pass radius is kept negative */
}

void app_on_mission_count(const mavlink_message_t *m)
{
    mavlink_mission_count_t r;
    mavlink_msg_mission_count_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    if (r.mission_type != MAV_MISSION_TYPE_MISSION) {
        app.cnt.mission_rejected++;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_UNSUPPORTED);
        return;
    }
    if (r.count > AUVMPC_TRAJ_WAYPOINTS_MAX) {
        app.cnt.mission_rejected++;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_NO_SPACE);
        return;
    }
    if (r.count == 0u) {
        app_mission_stop_if_running();
        app.mis.mission_count = 0;
        app.mis.mission_current = 0;
        app.mis.upload_active = false;
        app_store_save();
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_ACCEPTED);
        return;
    }
    app.mis.upload_active = true;
    app.mis.upload_count = r.count;
    app.mis.upload_next = 0;
    app.mis.upload_sys = m->sysid;
    app.mis.upload_comp = m->compid;
    app.mis.upload_retries = 0;
    app_mission_request();
}

/* A pass radius (param3 > 0, MAVLink's clockwise pass by the waypoint at that
 * distance): the point flown to is the waypoint moved by the radius to the
 * left of the mean direction through it (from the position item before, to
 * the one after: unit vectors, the waypoints as sent), so that the vehicle
 * passes the waypoint at about that distance with it on its right. Where
 * the vehicle stops at the waypoint (the mission's last position, a yaw, a
 * delay after it) the point is not moved. */
static auvmpc_real_t app_len(auvmpc_real_t a, auvmpc_real_t b)
{
    return APP_SQRT(a * a + b * b);
}

static void app_mission_pass_by(void)
{
    const app_item_t *raw = app.mis.mission_raw;
    auvmpc_traj_waypoint_t *w = app.mis.mission;
    auvmpc_real_t px = AUVMPC_R(0.0), py = AUVMPC_R(0.0), x, y, dx, dy, l;
    bool have_p = false;
    uint16_t k, n;
    for (k = app_mission_nav_first(); k < app.mis.mission_count; ++k) {
        if (APP_ITEM_FRAME(raw[k].frame) == MAV_FRAME_MISSION) {
            continue; /* a delay, a speed: no position */
        }
        x = w[k].x;
        y = w[k].y;
        if (APP_ITEM_KIND(raw[k].frame) == APP_KIND_WAYPOINT && raw[k].radius < 0.0f && w[k].yaw != w[k].yaw &&
            (k + 1u >= app.mis.mission_count || APP_ITEM_KIND(raw[k + 1u].frame) != APP_KIND_DELAY)) {
            dx = AUVMPC_R(0.0);
            dy = AUVMPC_R(0.0);
            l = have_p ? app_len(x - px, y - py) : AUVMPC_R(0.0);
            if (l > AUVMPC_R(1e-3)) {
                dx = (x - px) / l;
                dy = (y - py) / l;
            }
            for (n = (uint16_t)(k + 1u); n < app.mis.mission_count && APP_ITEM_FRAME(raw[n].frame) == MAV_FRAME_MISSION;
                 ++n) {
            }
            if (n >= app.mis.mission_count) {
                break; /* the last position: the vehicle stops there, nothing to pass by */
            }
            l = app_len(w[n].x - x, w[n].y - y);
            if (l > AUVMPC_R(1e-3)) {
                dx += (w[n].x - x) / l;
                dy += (w[n].y - y) / l;
            }
            l = app_len(dx, dy);
            if (l > AUVMPC_R(1e-3)) { /* left of (dx, dy) in north-east: (dy, -dx) */
                w[k].x += (auvmpc_real_t)(-raw[k].radius) * dy / l;
                w[k].y -= (auvmpc_real_t)(-raw[k].radius) * dx / l;
            }
        }
        px = x;
        py = y;
        have_p = true;
    }
}

/* The local waypoints of the stored items again (the origin or MIS_LOC_SCALE
 * changed); an item that no longer converts ends the mission there. */
void app_mission_rebuild(void)
{
    uint16_t k;
    for (k = 0; k < app_mission_nav_first() && k < app.mis.mission_count; ++k) {
        memset(&app.mis.mission[k], 0, sizeof app.mis.mission[k]); /* home, the speed item: never flown */
    }
    for (k = app_mission_nav_first(); k < app.mis.mission_count; ++k) {
        app_item_t it = app.mis.mission_raw[k];
        it.frame = APP_ITEM_FRAME(it.frame);
        it.radius = app_item_accept(&app.mis.mission_raw[k]); /* a loiter's time, a packed hold: not a radius */
        if (it.frame == MAV_FRAME_MISSION) {
            memset(&app.mis.mission[k], 0, sizeof app.mis.mission[k]); /* a delay, a speed: no position */
            app.mis.mission[k].yaw = (auvmpc_real_t)NAN;
            continue;
        }
        if (app_item_to_local(&it, &app.mis.mission[k]) != MAV_MISSION_ACCEPTED) {
            app_statustext(MAV_SEVERITY_WARNING, "mission: item no longer valid, mission cut there");
            app.mis.mission_count = k;
            break;
        }
    }
    app_mission_pass_by();
    if (app.mis.mission_current > app.mis.mission_count) {
        app.mis.mission_current = app.mis.mission_count;
    }
}

/* MISSION_ITEM_INT with current = 2: a GUIDED target (MAVProxy's `guided`,
 * ArduPilot's convention); answered with MISSION_ACK. */
static void app_on_guided_item(const mavlink_message_t *m, const mavlink_mission_item_int_t *it)
{
    app_item_t raw;
    auvmpc_traj_waypoint_t w;
    uint8_t res;
    raw.x = it->x;
    raw.y = it->y;
    raw.z = it->z;
    raw.radius = 0.0f;
    raw.yaw = (float)NAN; /* the heading of the way there */
    raw.frame = it->frame;
    res = app_item_to_local(&raw, &w);
    if (res == MAV_MISSION_ACCEPTED && !app_within_limit(&w, "guided target", -1)) {
        res = MAV_MISSION_INVALID;
    }
    if (res == MAV_MISSION_ACCEPTED && (!app.modes.armed || app_mode() != APP_MODE_GUIDED)) {
        app_statustext(MAV_SEVERITY_WARNING, "guided target refused: not armed in GUIDED");
        res = MAV_MISSION_DENIED;
    }
    if (res != MAV_MISSION_ACCEPTED) {
        app.cnt.mission_rejected++;
    } else {
        app_guided_go(&w, app_p(app.modes.idx_guid_speed));
    }
    app_mission_ack(m->sysid, m->compid, res);
}

/* What the firmware flies of an item: NAV_WAYPOINT with a hold time (param1,
 * 0..1600 s, NaN 0), an acceptance radius (param2, 0..1000 m, 0 or NaN
 * MIS_ACC_RAD; at most 655 m with a hold) and a pass radius (param3, 0..1000
 * m, not with a hold; 0 or NaN passes through; docs/protocol.md), NAV_LOITER_TIME (param1 0..65535 s),
 * NAV_LOITER_UNLIM, NAV_DELAY (param1 0..65535 s; no time of day), and
 * DO_CHANGE_SPEED anywhere (param2 0..5 m/s from there on, -1 or -2 no change); the
 * loiters' radius (param3) is not used (a hold at the point); anything else is refused with a STATUSTEXT
 * naming the item and the reason (MISSION_ACK says which field). */
static uint8_t app_item_check(const mavlink_mission_item_int_t *it)
{
    app_text_t t = {{0}, 0u};
    uint8_t res = MAV_MISSION_ACCEPTED;
    const char *why = NULL;
    if (it->command == MAV_CMD_DO_CHANGE_SPEED && !(it->param2 > 0.0f && it->param2 <= 5.0f) &&
        it->param2 != -1.0f && it->param2 != -2.0f) {
        res = MAV_MISSION_INVALID_PARAM2;
        why = "speed not in 0..5 m/s, -1, -2";
    } else if (it->command == MAV_CMD_DO_CHANGE_SPEED) {
        res = MAV_MISSION_ACCEPTED;
    } else if ((it->command == MAV_CMD_NAV_LOITER_TIME || it->command == MAV_CMD_NAV_DELAY) &&
               !(it->param1 >= 0.0f && it->param1 <= 65535.0f)) {
        res = MAV_MISSION_INVALID_PARAM1;
        why = "time (param1) not in 0..65535 s";
    } else if (it->command == MAV_CMD_NAV_LOITER_TIME || it->command == MAV_CMD_NAV_LOITER_UNLIM ||
               it->command == MAV_CMD_NAV_DELAY) {
        res = MAV_MISSION_ACCEPTED;
    } else if (it->command != MAV_CMD_NAV_WAYPOINT) {
        res = MAV_MISSION_UNSUPPORTED;
        why = "command not supported";
    } else if (it->param1 == it->param1 && !(it->param1 >= 0.0f && it->param1 <= APP_HOLD_MAX_S)) { /* NaN: 0 */
        res = MAV_MISSION_INVALID_PARAM1;
        why = "hold (param1) not in 0..1600 s";
    } else if (it->param2 == it->param2 && !(it->param2 >= 0.0f && it->param2 <= 1000.0f)) { /* NaN: 0 */
        res = MAV_MISSION_INVALID_PARAM2;
        why = "acceptance radius (param2) not in 0..1000 m";
    } else if (it->param1 > 0.0f && it->param2 > APP_HOLD_MAX_RAD) {
        res = MAV_MISSION_INVALID_PARAM2;
        why = "acceptance radius (param2) over 655 m with a hold";
    } else if ((it->param3 == it->param3 && !(it->param3 >= 0.0f && it->param3 <= 1000.0f)) || /* NaN: 0 */
               (it->param3 > 0.0f && it->param1 > 0.0f)) { /* < 0: a counter-clockwise pass; a hold stops */
        res = MAV_MISSION_INVALID_PARAM3;
        why = "pass radius <0, >1000 m or held";
    }
    if (why != NULL) {
        app_text_s(&t, "mission item ");
        app_text_u(&t, it->seq);
        app_text_s(&t, ": ");
        app_text_s(&t, why);
        app_statustext(MAV_SEVERITY_WARNING, t.buf);
    }
    return res;
}

/* An item as it is kept, its kind in the frame's top bits: a waypoint's
 * acceptance radius and yaw (with its hold packed, APP_KIND_WP_HOLD); a timed
 * loiter's time in the radius, no yaw; an unlimited loiter's yaw. */
static void app_item_raw(const mavlink_mission_item_int_t *it, app_item_t *raw)
{
    raw->x = it->x;
    raw->y = it->y;
    raw->z = it->z;
    raw->radius = it->param2 == it->param2 ? it->param2 : 0.0f; /* NaN: MIS_ACC_RAD */
    if (it->command == MAV_CMD_NAV_WAYPOINT && it->param3 > 0.0f) {
        raw->radius = -it->param3; /* a pass radius: negative (it is the corner's radius too) */
    }
    raw->yaw = it->param4;
    raw->frame = (uint8_t)(it->frame & 0x1Fu);
    if (it->command == MAV_CMD_NAV_LOITER_TIME) {
        raw->radius = it->param1; /* the time; the radius MIS_ACC_RAD */
        raw->yaw = (float)NAN;    /* the heading of the way there (param4 is not a yaw) */
        raw->frame = (uint8_t)(raw->frame | (APP_KIND_LOITER_TIME << 5));
    } else if (it->command == MAV_CMD_NAV_LOITER_UNLIM) {
        raw->radius = 0.0f;
        raw->frame = (uint8_t)(raw->frame | (APP_KIND_LOITER_UNLIM << 5));
    } else if (it->command == MAV_CMD_NAV_WAYPOINT && it->param1 > 0.0f && raw->radius >= 0.0f &&
               raw->radius <= APP_HOLD_MAX_RAD && it->param1 <= APP_HOLD_MAX_S) {
        raw->radius = app_hold_pack(it->param1, raw->radius);
        raw->frame = (uint8_t)(raw->frame | (APP_KIND_WP_HOLD << 5));
    }
}

void app_on_mission_item_int(const mavlink_message_t *m)
{
    mavlink_mission_item_int_t it;
    app_item_t raw;
    auvmpc_traj_waypoint_t w;
    uint8_t res;
    bool no_pos; /* home, or a DO_CHANGE_SPEED: kept, no position to check */
    mavlink_msg_mission_item_int_decode(m, &it);
    if (!app_for_us(it.target_system, it.target_component)) {
        return;
    }
    if (it.mission_type != MAV_MISSION_TYPE_MISSION) {
        app.cnt.mission_rejected++;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_UNSUPPORTED);
        return;
    }
    if (it.current == 2u && it.command == MAV_CMD_NAV_WAYPOINT) {
        app_on_guided_item(m, &it);
        return;
    }
    if (!app.mis.upload_active) {
        app.cnt.mission_rejected++;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_DENIED);
        return;
    }
    if (it.seq != app.mis.upload_next) {
        /* Out of order: drop it and ask again for the one expected. */
        app.cnt.mission_rejected++;
        app_mission_request();
        return;
    }
    app_item_raw(&it, &raw);
    /* ArduSub face: item 0 is home (ArduPilot's convention): kept as sent, never flown nor checked */
    no_pos = it.seq == 0u && app_mission_first() > 0u;
    res = no_pos ? MAV_MISSION_ACCEPTED : app_item_check(&it);
    if (!no_pos && res == MAV_MISSION_ACCEPTED && it.command == MAV_CMD_DO_CHANGE_SPEED) {
        no_pos = true; /* no position: kept as sent (APP_ITEM_SPEED) */
        memset(&raw, 0, sizeof raw);
        raw.frame = MAV_FRAME_MISSION;
        raw.radius = it.param2;
        raw.z = it.param1;
        memcpy(&raw.y, &it.param3, sizeof raw.y);
        raw.yaw = it.param4;
    } else if (!no_pos && res == MAV_MISSION_ACCEPTED && it.command == MAV_CMD_NAV_DELAY) {
        no_pos = true; /* no position: kept as frame MISSION, the time in the radius */
        memset(&raw, 0, sizeof raw);
        raw.frame = (uint8_t)(MAV_FRAME_MISSION | (APP_KIND_DELAY << 5));
        raw.radius = it.param1;
        raw.yaw = (float)NAN;
    }
    if (res == MAV_MISSION_ACCEPTED && !no_pos && it.frame > 0x1Fu) {
        res = MAV_MISSION_UNSUPPORTED_FRAME;
    }
    if (res == MAV_MISSION_ACCEPTED && !no_pos) {
        app_item_t conv = raw; /* the frame and the acceptance radius alone (not a time, not packed) */
        conv.frame = APP_ITEM_FRAME(raw.frame);
        conv.radius = app_item_accept(&raw);
        res = app_item_to_local(&conv, &w);
        if (res == MAV_MISSION_UNSUPPORTED_FRAME && app_frame_global(it.frame)) {
            app_statustext(MAV_SEVERITY_WARNING, "mission: global item needs an origin (SET_GPS_GLOBAL_ORIGIN)");
        }
    }
    if (res == MAV_MISSION_ACCEPTED && !no_pos && !app_within_limit(&w, "mission item", (int)it.seq)) {
        res = MAV_MISSION_INVALID;
    }
    if (res != MAV_MISSION_ACCEPTED) {
        app.cnt.mission_rejected++;
        app.mis.upload_active = false;
        app_mission_ack(m->sysid, m->compid, res);
        app_statustext(MAV_SEVERITY_WARNING, "mission upload refused: bad item");
        return;
    }
    app.mis.staging[it.seq] = raw;
    app.mis.upload_next++;
    app.mis.upload_retries = 0;
    if (app.mis.upload_next < app.mis.upload_count) {
        app_mission_request();
        return;
    }
    app_mission_stop_if_running();
    memcpy(app.mis.mission_raw, app.mis.staging, sizeof(app.mis.staging[0]) * app.mis.upload_count);
    app.mis.mission_count = app.mis.upload_count;
    app_mission_rebuild();
    app.mis.mission_current = app_mission_first();
    app.mis.upload_active = false;
    app_store_save();
    app_mission_ack(m->sysid, m->compid, MAV_MISSION_ACCEPTED);
    app_send_mission_current();
}

void app_mission_upload_poll(uint64_t now)
{
    if (!app.mis.upload_active || now - app.mis.upload_last_us < APP_MISSION_RETRY_US) {
        return;
    }
    if (app.mis.upload_retries >= APP_MISSION_RETRIES) {
        app.mis.upload_active = false;
        app_mission_ack(app.mis.upload_sys, app.mis.upload_comp, MAV_MISSION_OPERATION_CANCELLED);
        app_statustext(MAV_SEVERITY_WARNING, "mission upload timed out");
        return;
    }
    app.mis.upload_retries++;
    app_mission_request();
}

static void app_send_mission_item(uint8_t sys, uint8_t comp, uint16_t seq)
{
    mavlink_message_t msg;
    const app_item_t *w = &app.mis.mission_raw[seq]; /* as it was sent */
    const bool speed = APP_ITEM_SPEED(*w);
    float p3;
    static const uint16_t cmd[5] = {MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_TIME, MAV_CMD_NAV_LOITER_UNLIM,
                                    MAV_CMD_NAV_DELAY, MAV_CMD_NAV_WAYPOINT};
    const uint8_t kind = APP_ITEM_KIND(w->frame) <= APP_KIND_WP_HOLD ? APP_ITEM_KIND(w->frame) : 0u;
    const bool timed = kind == APP_KIND_LOITER_TIME || kind == APP_KIND_DELAY; /* no yaw */
    const bool pass = !speed && kind == APP_KIND_WAYPOINT && w->radius < 0.0f; /* a pass radius (param3) */
    memcpy(&p3, &w->y, sizeof p3); /* a speed's param3 */
    mavlink_msg_mission_item_int_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, sys, comp, seq,
                                           APP_ITEM_FRAME(w->frame), speed ? MAV_CMD_DO_CHANGE_SPEED : cmd[kind],
                                           seq == app.mis.mission_current ? 1u : 0u, 1u,
                                           speed ? w->z : app_item_time(w), speed ? w->radius : pass ? 0.0f : app_item_accept(w),
                                           speed ? p3 : (pass ? -w->radius : 0.0f), (timed || (speed && w->yaw != w->yaw)) ? 0.0f : w->yaw, w->x,
                                           speed ? 0 : w->y, speed ? 0.0f : w->z, MAV_MISSION_TYPE_MISSION);
    app_send(&msg);
}

void app_on_mission_request_list(const mavlink_message_t *m)
{
    mavlink_mission_request_list_t r;
    mavlink_message_t msg;
    mavlink_msg_mission_request_list_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    if (app.mis.upload_active && r.mission_type == MAV_MISSION_TYPE_MISSION) {
        /* Someone is uploading: no read-back of a mission in flux (as ArduPilot). */
        app.cnt.mission_rejected++;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_DENIED);
        return;
    }
    if (r.mission_type != MAV_MISSION_TYPE_MISSION) {
        mavlink_msg_mission_count_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, m->sysid, m->compid, 0,
                                            r.mission_type);
    } else {
        mavlink_msg_mission_count_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, m->sysid, m->compid,
                                            app.mis.mission_count, MAV_MISSION_TYPE_MISSION);
    }
    app_send(&msg);
}

void app_on_mission_request(const mavlink_message_t *m, uint16_t seq, uint8_t ts, uint8_t tc, uint8_t type)
{
    if (!app_for_us(ts, tc)) {
        return;
    }
    if (type != MAV_MISSION_TYPE_MISSION || seq >= app.mis.mission_count) {
        app.cnt.mission_rejected++;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_INVALID_SEQUENCE);
        return;
    }
    app_send_mission_item(m->sysid, m->compid, seq);
}

void app_on_mission_clear_all(const mavlink_message_t *m)
{
    mavlink_mission_clear_all_t r;
    mavlink_msg_mission_clear_all_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    if (r.mission_type == MAV_MISSION_TYPE_MISSION || r.mission_type == MAV_MISSION_TYPE_ALL) {
        app_mission_stop_if_running();
        app.mis.mission_count = 0;
        app.mis.mission_current = 0;
        app_store_save();
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_ACCEPTED);
    } else {
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_UNSUPPORTED);
    }
}

void app_on_mission_set_current(const mavlink_message_t *m)
{
    mavlink_mission_set_current_t r;
    mavlink_msg_mission_set_current_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    if (r.seq >= app.mis.mission_count) {
        app.cnt.mission_rejected++;
        app_statustext(MAV_SEVERITY_WARNING, "mission: no such item");
        return;
    }
    app.mis.mission_current = r.seq > app_mission_nav_first() ? app_mission_skip(r.seq) : app_mission_nav_first();
    if (app.mis.mission_current >= app.mis.mission_count) {
        app.mis.mission_current = app_mission_nav_first(); /* only speed items on: from the start */
    }
    app.mis.holding = false;
    if (app.modes.running && app.modes.running_source == APP_SRC_MISSION &&
        app_auto_leg(app.mis.mission_current) != AUVMPC_OK) {
        app_hold_here();
    }
    app_send_mission_current();
}

void app_mission_sync(void)
{
    if (app.mis.starts_seen != app.modes.mission_starts) {
        app.mis.starts_seen = app.modes.mission_starts;
        app.mis.mission_current = app_mission_nav_first();
        app.mis.holding = false;
        app_send_mission_current();
    }
}

/* Whether the vehicle is at the current item (a waypoint or a loiter's position). */
static bool app_item_at(const auvmpc_traj_waypoint_t *w)
{
    const auvmpc_real_t dx = app.nav.eta[0] - w->x, dy = app.nav.eta[1] - w->y, dz = app.nav.eta[2] - w->z;
    const auvmpc_real_t rad =
        w->accept_radius > AUVMPC_R(0.0) ? w->accept_radius : (auvmpc_real_t)app_p(app.mis.idx_mis_acc);
    /* a joined corner (app_mission_direct): reached once the reference is on the next line, not
     * before (the line on runs from the corner's time: reached early, the reference would wait there) */
    const bool joined = app.modes.leg_direct && app.modes.join_item == app_mission_skip((uint16_t)(app.mis.mission_current + 1u));
    const bool turned =
        joined && app.nav.clock_us >= app.modes.traj_t0_us + (uint64_t)(app.modes.direct.t_end * AUVMPC_R(1e6));
    if ((w->yaw == w->yaw && APP_FABS(auvmpc_wrap_pi(app.nav.eta[4] - w->yaw)) > AUVMPC_R(0.1)) ||
        (joined && !turned)) {
        return false; /* its yaw not there yet, or the reference not round its corner */
    }
    if (dx * dx + dy * dy + dz * dz > rad * rad) {
        /* A corner the path rounds (MIS_BLEND) may pass farther than the radius: the item is
         * reached too once the reference is past its arc and the vehicle within blend + radius. */
        const int k = (int)app.mis.mission_current - (int)app.modes.path_item0 + 1;
        const auvmpc_ref_path_t *p = &app.modes.path;
        const auvmpc_real_t far = rad + (auvmpc_real_t)app_p(app.mis.idx_blend);
        const bool past = !app.modes.leg_direct && k >= 1 && k < p->n - 1 &&
                          (p->cursor > k || (p->cursor == k && p->tau >= p->node[k].t_line));
        return (past || turned) && dx * dx + dy * dy + dz * dz <= far * far;
    }
    return true;
}

/* The time of loiter, delay or held waypoint k starts now (app_item_time). */
static void app_hold_start(unsigned k)
{
    app.mis.holding = true;
    app.mis.hold_until_us = app.nav.clock_us + (uint64_t)(app_item_time(&app.mis.mission_raw[k]) * 1e6f);
}

void app_mission_progress(void)
{
    mavlink_message_t msg;
    uint16_t c;
    uint8_t kind;
    app_mission_sync();
    if (!app.modes.running || app.modes.running_source != APP_SRC_MISSION ||
        app.mis.mission_current >= app.mis.mission_count) {
        return;
    }
    c = app.mis.mission_current;
    kind = APP_ITEM_KIND(app.mis.mission_raw[c].frame);
    if (!app.mis.holding && kind != APP_KIND_DELAY && !app_item_at(&app.mis.mission[c])) {
        return;
    }
    if (kind == APP_KIND_LOITER_UNLIM) {
        return; /* held until the next mode or mission command */
    }
    if (kind != APP_KIND_WAYPOINT) {
        if (!app.mis.holding) {
            app_hold_start(c);
        }
        if (app.nav.clock_us < app.mis.hold_until_us) {
            return;
        }
    }
    app.mis.holding = false;
    while (app.mis.mission_current < app_mission_skip((uint16_t)(c + 1u))) { /* c, and the speed items after it, passed */
        mavlink_msg_mission_item_reached_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, app.mis.mission_current++);
        app_send(&msg);
    }
    app_send_mission_current();
    if (app.mis.mission_current >= app.mis.mission_count) {
        app_statustext(MAV_SEVERITY_INFO, "mission complete");
    } else if ((c >= app.modes.leg_end || app.modes.leg_direct) && app_auto_leg(app.mis.mission_current) != AUVMPC_OK) {
        app_hold_here();
        app_statustext(MAV_SEVERITY_WARNING, "mission: no path on, holding");
    } else if (APP_ITEM_KIND(app.mis.mission_raw[app.mis.mission_current].frame) == APP_KIND_DELAY) {
        app_hold_start(app.mis.mission_current); /* a delay counts from now */
    }
}

/* SET_GPS_GLOBAL_ORIGIN: the origin of the local frame (= home), stored. */
void app_origin_apply(void)
{
    const auvmpc_real_t lat = (auvmpc_real_t)((float)app.mis.origin_lat * 1e-7f * 0.017453292f);
    app.mis.origin_lon_scale = (float)APP_COS(lat);
    if (app.mis.origin_lon_scale < 0.01f) {
        app.mis.origin_lon_scale = 0.01f;
    }
}

void app_on_set_origin(const mavlink_message_t *m)
{
    mavlink_set_gps_global_origin_t r;
    mavlink_msg_set_gps_global_origin_decode(m, &r);
    if (r.target_system != app.par.sysid && r.target_system != 0u) {
        return;
    }
    if (r.latitude < -900000000 || r.latitude > 900000000 || r.longitude < -1800000000 ||
        r.longitude > 1800000000 || r.altitude < -1000000 || r.altitude > 10000000) {
        app.cnt.command_rejected++;
        app_statustext(MAV_SEVERITY_WARNING, "origin refused: out of range");
        return;
    }
    app.mis.origin_set = true;
    app.mis.origin_lat = r.latitude;
    app.mis.origin_lon = r.longitude;
    app.mis.origin_alt_mm = r.altitude;
    app_origin_apply();
    app_mission_rebuild();
    app_store_save();
    app_statustext(MAV_SEVERITY_INFO, "origin set (home)");
    (void)app_tel_origin(0u, true);
    (void)app_tel_home(0u, true);
}

void app_mission_init(void)
{
    app.mis.idx_mis_acc = auvmpc_params_find("MIS_ACC_RAD");
    app.mis.idx_loc_scale = auvmpc_params_find("MIS_LOC_SCALE");
    app.mis.idx_max_dist = auvmpc_params_find("MIS_MAX_DIST");
    app.mis.idx_blend = auvmpc_params_find("MIS_BLEND");
}
