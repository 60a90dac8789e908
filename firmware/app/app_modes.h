/**
 * @file app_modes.h
 * @brief Modes: arming, POSHOLD, AUTO, CIRCLE, GUIDED, MANUAL and their reference.
 *
 * State: armed, the running reference source and its timing, the hold pose,
 * the guided target and path, the manual sticks and moving pose, the count
 * of armings (the scheduler resets the controller on each).
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_MODES_H
#define AUVMPC_APP_MODES_H

/* Reference sources of a running trajectory (app.modes.running_source). */
#define APP_SRC_SPIRAL 0u
#define APP_SRC_MISSION 1u
#define APP_SRC_GUIDED 2u
#define APP_SRC_MANUAL 3u

/* (Fields by alignment, the 64-bit clocks first; the path last.) */
typedef struct {
    uint64_t traj_t0_us;
    uint64_t pause_us;
    uint64_t man_last_us;
    bool armed;
    bool running;
    bool paused;
    uint8_t running_source;
    auvmpc_real_t hold[AUVMPC_NDOF];
    auvmpc_traj_waypoint_t guided_wp;
    float guided_speed;
    float man_vel[4];              /* surge, sway, heave m/s, yaw rate rad/s */
    auvmpc_real_t man_pose[AUVMPC_NDOF]; /* the moving reference of MANUAL */
    bool guided_reached;
    float speed_override;          /* DO_CHANGE_SPEED, m/s (0: MIS_SPEED, GUID_SPEED) */
    bool man_seen;                 /* a MANUAL_CONTROL since the pilot mode or the arming began */
    uint32_t pilot_mode;           /* the pilot mode of APP_SRC_MANUAL (MANUAL, STABILIZE, ALT_HOLD, SURFACE) */
    uint16_t mission_starts;       /* counts mission starts: the mission's event (app_mission_sync) */
    uint16_t path_item0;           /* the mission item of the path's node 1 (node 0: the start pose) */
    uint16_t leg_end;              /* AUTO: the last mission item of the part flown now (app_auto_leg) */
    bool leg_direct;               /* AUTO: that part is the direct path (app.modes.direct), not app.modes.path */
    auvmpc_traj_direct_t direct; /* the guided target's path (trajectory.h: turns while it translates) */
    auvmpc_traj_direct_t direct_next; /* AUTO: the line after direct's corner, joined (join_item > 0) */
    uint16_t join_item;            /* AUTO: the mission item direct_next ends at; 0: none */
    auvmpc_ref_path_t path; /* the running mission's reference (reference.h) */
    int idx_traj_source, idx_spi[6], idx_mis_speed, idx_mis_lim[6];
    int idx_guid_speed, idx_man_speed, idx_man_yawrate, idx_man_tmo, idx_mis_parts;
    uint32_t arms; /* armings so far: the scheduler resets the controller when it moves (app_sched.c) */
} app_modes_t;

/* The flight mode in force: app_mode(), app_ctx.h. */

/** POSHOLD: hold the pose where the vehicle is (a trajectory in progress ends). O(1). */
void app_hold_here(void);

/** The reference of this control step (reference.h): the pose now and the
 * horizon. The spiral and paths (mission, guided) come from the core's
 * reference module; MANUAL's moving pose from the sticks. The scheduler owns
 * the buffers and lends them: ref_now (out) the pose now, eta_ref (out) the
 * horizon's rows, AUVMPC_NP_MAX * AUVMPC_NDOF. O(MPC_NP). */
void app_build_reference(auvmpc_real_t ref_now[AUVMPC_NDOF], auvmpc_real_t *eta_ref);

/** MAV_CMD_COMPONENT_ARM_DISARM: p1 1 arms (holding the pose; needs navigation and a controller), 0 disarms. */
uint8_t app_cmd_arm(float p1);

/** MAV_CMD_MISSION_START: the trajectory TRAJ_SOURCE names (spiral, mission, or the mission when one is stored). */
uint8_t app_cmd_start(void);

/** GUIDED: a path from the pose now to target at speed (m/s; <= 0: GUID_SPEED). */
void app_guided_go(const auvmpc_traj_waypoint_t *target, float speed);

/**
 * AUTO: the path of the running mission from item `from` on, from the pose now.
 * A delay item: holding here. A first leg that turns more than 45 degrees from
 * the heading now: the direct path to that item alone (turning while it
 * translates, trajectory.h), ending at the item's yaw, or joined at the item
 * to the line to the next one without a stop (app_mission_direct); a part
 * that would be the core's path to one item before a sharp turn is flown so too. Else the core's path
 * through the items from there up to the first that has a yaw, is a loiter, is
 * followed by a delay or by a turn of more than 45 degrees (ending at its yaw).
 * Sets leg_end, leg_direct, path_item0 and the path's clock; not the source.
 * @return as auvmpc_traj_mission_start / auvmpc_traj_direct_plan.
 * Cost: O(items) plus the path's planning, once per part. No memory.
 */
auvmpc_err_t app_auto_leg(uint16_t from);

/** MAV_CMD_DO_SET_MODE / SET_MODE: a custom mode, or one from the base_mode flags alone. */
uint8_t app_cmd_set_mode(float base, float custom);

/** MAV_CMD_DO_SET_MODE: as app_cmd_set_mode; in the generic face a custom mode
 * 1..8 is PX4's main mode with param3 its sub mode (what PX4 and MAVSDK send:
 * AUTO 4 with sub mode MISSION 4 -> AUTO, LOITER 3 -> POSHOLD). O(1). */
uint8_t app_cmd_do_set_mode(float base, float custom, float sub);

/** MAV_CMD_DO_CHANGE_SPEED (param2 m/s; -1, -2: no change): the speed of the
 * paths from now on; a running guided path or mission is planned again from
 * the pose now at it. O(path planning). */
uint8_t app_cmd_change_speed(float speed);

/** MAV_CMD_DO_PAUSE_CONTINUE: p1 0 pauses the running trajectory, 1 continues it. */
uint8_t app_cmd_pause(float p1);

/** SET_POSITION_TARGET_LOCAL_NED and _GLOBAL_INT: a GUIDED target, decoded
 * and checked by guided_target.h (position given; the yaw the heading to end
 * with unless ignored; the path's speed GUID_SPEED). Local frames: LOCAL_NED
 * (absolute), LOCAL_OFFSET_NED (from the vehicle, NED axes), BODY_NED and
 * BODY_OFFSET_NED (from the vehicle, x forward along its heading, yaw
 * relative to it: ArduPilot's and MAVProxy's `position` convention). Global
 * frames as mission items (the origin; altitude AMSL or above home). */
void app_on_set_position_target(const mavlink_message_t *m);

/** MANUAL_CONTROL in MANUAL: x forward, y right, z up (thrust convention),
 * r clockwise, each -1000..1000 (INT16_MAX: axis unused) -> surge, sway,
 * heave at MAN_SPEED and yaw rate at MAN_YAWRATE at full stick. */
void app_on_manual_control(const mavlink_message_t *m);

/** MANUAL: sticks quiet for MAN_TMO -> POSHOLD. */
void app_manual_poll(uint64_t now);

/**
 * Set the module's part of the context up after auvmpc_app_init zeroed it (parameter indices, defaults).
 * O(parameters).
 */
void app_modes_init(void);

/** After a control step: the GUIDED target reached (a STATUSTEXT, once per target). */
void app_guided_progress(void);

/** Disarm and end the trajectory without a word (the port's shutdown; auvmpc_app_shutdown). O(1). */
void app_modes_stop(void);

/** The control clock went back to now: a running trajectory started later on the old clock starts now. O(1). */
void app_modes_clock_back(uint64_t now);

/** The hold pose where the vehicle is, pitch zero (arming, POSHOLD, and the first accepted ODOMETRY:
 * app_nav_event_t.first). O(1). */
void app_hold_pose_here(void);

#endif /* AUVMPC_APP_MODES_H */
