/**
 * @file app_mission.h
 * @brief Mission: items, upload and download protocol, progress, origin.
 *
 * State: the items as sent and their local waypoints, the upload in
 * progress, the current item, the global origin.
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_MISSION_H
#define AUVMPC_APP_MISSION_H

/* A mission item as the ground station sent it (read back unchanged). */
typedef struct {
    int32_t x, y;       /* local: m * 10^MIS_LOC_SCALE; global: degrees * 1e7 */
    float z;            /* local: m down; global: m up (AMSL or above home) */
    float radius;       /* param2: acceptance radius, 0: MIS_ACC_RAD */
    float yaw;          /* param4: heading to end with, degrees (MAVLink's unit); NaN: none */
    uint8_t frame;      /* MAV_FRAME_* */
} app_item_t;
#define APP_ITEM_BYTES 21u /* stored size of one item */

/* What an item is, kept in the top 3 bits of its frame byte (the MAV_FRAME in
 * the low 5): a waypoint; a loiter at its position for the time in its radius
 * field (s) or without end; a delay (frame MISSION, the time in the radius); a
 * waypoint with a hold time (param1 > 0), its radius field the hold in 0.1 s
 * (bits 17..31) and the acceptance radius in cm (bits 0..16) of one uint32
 * (the stored item keeps its five fields: app_item_time, app_item_accept). */
#define APP_ITEM_FRAME(f) ((uint8_t)((f) & 0x1Fu))
#define APP_ITEM_KIND(f) ((uint8_t)((f) >> 5))
#define APP_KIND_WAYPOINT 0u
#define APP_KIND_LOITER_TIME 1u
#define APP_KIND_LOITER_UNLIM 2u
#define APP_KIND_DELAY 3u
#define APP_KIND_WP_HOLD 4u
#define APP_HOLD_MAX_S 3276.0f /* a waypoint's hold (param1), s: 15 bits of 0.1 s */

typedef struct {
    auvmpc_traj_waypoint_t mission[AUVMPC_TRAJ_WAYPOINTS_MAX];
    app_item_t mission_raw[AUVMPC_TRAJ_WAYPOINTS_MAX];
    uint16_t mission_count;
    uint16_t mission_current;
    app_item_t staging[AUVMPC_TRAJ_WAYPOINTS_MAX];
    bool upload_active;
    uint16_t upload_count, upload_next;
    uint8_t upload_sys, upload_comp;
    uint64_t upload_last_us;
    unsigned upload_retries;
    /* global origin (= home, local 0 0 0) */
    bool origin_set;
    int32_t origin_lat, origin_lon, origin_alt_mm;
    float origin_lon_scale; /* cos(latitude) */
    uint16_t starts_seen; /* app.modes.mission_starts when last synced */
    bool holding;         /* the current loiter or delay item's time runs */
    uint64_t hold_until_us; /* when it ends (app.nav.clock_us) */
    int idx_mis_acc, idx_loc_scale, idx_max_dist, idx_blend;
} app_mission_t;

/** The time of a timed item (loiter, delay, waypoint hold), s; 0 for the others. O(1). */
float app_item_time(const app_item_t *it);

/** The acceptance radius of an item with a position, m (0: MIS_ACC_RAD). O(1). */
float app_item_accept(const app_item_t *it);

/** Whether AUTO may fly through item k without a stop into the line to the
 * next item with a position (app_mission_skip(k + 1): over DO_CHANGE_SPEED
 * items): k a plain waypoint (no hold, no yaw), the next a position. O(items). */
bool app_join_ok(uint16_t k);

/** Whether a kept item is a DO_CHANGE_SPEED (frame MAV_FRAME_MISSION, kind 0:
 * the speed, param2, in its radius; param1 in z, param3's bits in y, param4 in yaw). */
#define APP_ITEM_SPEED(it) ((it).frame == MAV_FRAME_MISSION)

/** The first item at or after k that is (speed) or is not (!speed) a
 * DO_CHANGE_SPEED; mission_count when none. O(items), no memory. */
uint16_t app_mission_scan(uint16_t k, bool speed);

/** The first item at or after k that is not a DO_CHANGE_SPEED (app_mission_scan). */
#define app_mission_skip(k) app_mission_scan((k), false)

/** The first DO_CHANGE_SPEED item at or after k (app_mission_scan). */
#define app_mission_speed_next(k) app_mission_scan((k), true)

/** The first mission item flown: after home (ArduSub face) and the
 * DO_CHANGE_SPEED items there. O(items). */
uint16_t app_mission_nav_first(void);

/** The leg to item k at the speed of the last DO_CHANGE_SPEED before it
 * (one with param2 -1 or -2 changes nothing): lim->speed set to it, unless a
 * speed override (DO_CHANGE_SPEED as a command) is in force or the mission has
 * none before k (lim->speed kept: MIS_SPEED). O(k), no memory. */
void app_leg_speed(uint16_t k, auvmpc_ref_limits_t *lim);

/**
 * AUTO's direct line to item `from` (app_auto_leg, which passes app.modes'
 * parts, their owner): from the pose now into *line, or (shift) *next, the
 * joined line that began at the corner just reached, with *t0_us (the
 * reference clock's start) moved on to that corner; then, where
 * app_join_ok(from), the line on to the next item into *next, joined at
 * from's corner at auvmpc_traj_corner_speed (its acceptance radius), and
 * *join_item = from + 1 (else 0): the reference turns the corner without a stop.
 * @return as auvmpc_traj_line_plan. Cost: O(1), no memory.
 */
auvmpc_err_t app_mission_direct(uint16_t from, const auvmpc_ref_limits_t *lim, bool shift, auvmpc_traj_direct_t *line,
                                auvmpc_traj_direct_t *next, uint16_t *join_item, uint64_t *t0_us);

/** MISSION_COUNT: start an upload (or clear the mission with count 0). */
void app_on_mission_count(const mavlink_message_t *m);

/** The local waypoints of the stored items again (the origin or MIS_LOC_SCALE
 * changed); an item that no longer converts ends the mission there. */
void app_mission_rebuild(void);

/** MISSION_ITEM_INT: the next item of an upload (or, current = 2, a GUIDED target). */
void app_on_mission_item_int(const mavlink_message_t *m);

/** Ask again for an upload item that did not come (up to APP_MISSION_RETRIES), then cancel. */
void app_mission_upload_poll(uint64_t now);

/** MISSION_REQUEST_LIST: MISSION_COUNT of the stored mission (0 for the other mission types). */
void app_on_mission_request_list(const mavlink_message_t *m);

/** MISSION_REQUEST(_INT) seq: the stored item as it was sent. */
void app_on_mission_request(const mavlink_message_t *m, uint16_t seq, uint8_t ts, uint8_t tc, uint8_t type);

/** MISSION_CLEAR_ALL: no mission (stored); a running mission stops and holds. */
void app_on_mission_clear_all(const mavlink_message_t *m);

/** MISSION_SET_CURRENT: the item to go for next. */
void app_on_mission_set_current(const mavlink_message_t *m);

/** A mission the modes started (app.modes.mission_starts moved on) begins at
 * item 0: MISSION_CURRENT. Called after a mode command and each control step. O(1). */
void app_mission_sync(void);

/**
 * After a control step: MISSION_ITEM_REACHED and the next item when the current
 * one is done: a waypoint reached (within its acceptance radius, and within
 * 0.1 rad of its yaw when it has one), a loiter's time over at its position, a
 * delay's time over (the simulated clock); a loiter without end stays current
 * until the next mode or mission command. The next part of the path
 * (app_auto_leg) when the one flown ends there. O(items) at a part's start, else O(1).
 */
void app_mission_progress(void);

/** SET_GPS_GLOBAL_ORIGIN: the origin of the local frame (= home), stored. */
void app_origin_apply(void);

/** SET_GPS_GLOBAL_ORIGIN: the origin of the local frame (= home), stored; the mission is converted again. */
void app_on_set_origin(const mavlink_message_t *m);

/**
 * Set the module's part of the context up after auvmpc_app_init zeroed it (parameter indices, defaults).
 * O(parameters).
 */
void app_mission_init(void);

#endif /* AUVMPC_APP_MISSION_H */
