/*
 * GUIDED's position-target messages, decoded and checked (guided_target.h).
 */
#include "guided_target.h"

#include <math.h>
#include <stddef.h>

#include "mavlink_cfg.h"

/* v within [-lim, lim] (false for NaN and infinities). */
static bool gt_within(float v, float lim)
{
    return fabsf(v) <= lim;
}

/* The two messages have one layout: _GLOBAL_INT's lat_int, lon_int, alt are
 * where _LOCAL_NED's x, y, z are (int32, int32, float), everything else the
 * same; one decode serves both. */
typedef char gt_same_layout[(sizeof(mavlink_set_position_target_global_int_t) ==
                                 sizeof(mavlink_set_position_target_local_ned_t) &&
                             offsetof(mavlink_set_position_target_global_int_t, lat_int) ==
                                 offsetof(mavlink_set_position_target_local_ned_t, x) &&
                             offsetof(mavlink_set_position_target_global_int_t, lon_int) ==
                                 offsetof(mavlink_set_position_target_local_ned_t, y) &&
                             offsetof(mavlink_set_position_target_global_int_t, alt) ==
                                 offsetof(mavlink_set_position_target_local_ned_t, z) &&
                             offsetof(mavlink_set_position_target_global_int_t, yaw) ==
                                 offsetof(mavlink_set_position_target_local_ned_t, yaw) &&
                             offsetof(mavlink_set_position_target_global_int_t, type_mask) ==
                                 offsetof(mavlink_set_position_target_local_ned_t, type_mask) &&
                             offsetof(mavlink_set_position_target_global_int_t, coordinate_frame) ==
                                 offsetof(mavlink_set_position_target_local_ned_t, coordinate_frame) &&
                             MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT_LEN ==
                                 MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED_LEN) ? 1 : -1];

/* The frames taken (bit f: MAV_FRAME f). Local: LOCAL_NED, LOCAL_OFFSET_NED,
 * BODY_NED, BODY_OFFSET_NED. Global: GLOBAL, GLOBAL_RELATIVE_ALT, GLOBAL_INT,
 * GLOBAL_RELATIVE_ALT_INT (AMSL or above home; not above terrain: no terrain
 * data on board). */
#define GT_LOCAL_FRAMES ((1u << MAV_FRAME_LOCAL_NED) | (1u << MAV_FRAME_LOCAL_OFFSET_NED) | \
                         (1u << MAV_FRAME_BODY_NED) | (1u << MAV_FRAME_BODY_OFFSET_NED))
#define GT_GLOBAL_FRAMES ((1u << MAV_FRAME_GLOBAL) | (1u << MAV_FRAME_GLOBAL_RELATIVE_ALT) | \
                          (1u << MAV_FRAME_GLOBAL_INT) | (1u << MAV_FRAME_GLOBAL_RELATIVE_ALT_INT))

const char *auvmpc_guided_target_decode(const mavlink_message_t *m, float xy_max, float z_max,
                                        mavlink_set_position_target_local_ned_t *r)
{
    const bool global = m->msgid == MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT;
    mavlink_msg_set_position_target_local_ned_decode(m, r);
    if ((r->type_mask & POSITION_TARGET_TYPEMASK_YAW_IGNORE) != 0u) {
        r->yaw = (float)NAN;
    }
    if (r->coordinate_frame >= 32u ||
        ((global ? GT_GLOBAL_FRAMES : GT_LOCAL_FRAMES) & (1u << r->coordinate_frame)) == 0u) {
        return "unsupported frame";
    }
    if ((r->type_mask & (POSITION_TARGET_TYPEMASK_X_IGNORE | POSITION_TARGET_TYPEMASK_Y_IGNORE |
                         POSITION_TARGET_TYPEMASK_Z_IGNORE)) != 0u ||
        (!global && (!gt_within(r->x, xy_max) || !gt_within(r->y, xy_max))) || !gt_within(r->z, z_max)) {
        return "no or bad position";
    }
    if (r->yaw == r->yaw && !gt_within(r->yaw, AUVMPC_GUIDED_YAW_MAX)) {
        return "yaw out of range";
    }
    return NULL;
}
