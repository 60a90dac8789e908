/**
 * @file guided_target.h
 * @brief The position-target messages of GUIDED, decoded and checked:
 *        SET_POSITION_TARGET_LOCAL_NED (84) and SET_POSITION_TARGET_GLOBAL_INT
 *        (86). No vehicle state: the application converts the target to its
 *        local frame (the global origin), checks its distance and flies it.
 *
 * Position must be given (type_mask bits 0-2 clear); velocity, acceleration
 * and yaw rate are not used. The yaw is the heading to end with unless
 * type_mask ignores it (bit 10) or it is NaN; then the heading of the way
 * there. docs/protocol.md ("Modes", GUIDED).
 */
#ifndef AUVMPC_APP_GUIDED_TARGET_H
#define AUVMPC_APP_GUIDED_TARGET_H

#include <stdbool.h>
#include <stddef.h> /* offsetof, for mavgen's message info (MAVLINK_USE_MESSAGE_INFO) */
#include <stdint.h>

#include "mavlink_cfg.h"

/** Largest |yaw| of a target, rad: a full turn either way (0..2 pi and -pi..pi both fit). */
#define AUVMPC_GUIDED_YAW_MAX 6.2831853f

/**
 * Decode and check a SET_POSITION_TARGET_LOCAL_NED or _GLOBAL_INT. The two
 * have one layout (checked at compile time in guided_target.c): both decode
 * into the _LOCAL_NED struct, where a _GLOBAL_INT's lat_int, lon_int are the
 * bits of x, y (int32: read them with memcpy) and its alt is z.
 * @param m      the message (one of the two).
 * @param xy_max largest |x|, |y| of a local target, m.
 * @param z_max  largest |z| of a target (local: m down; global: the altitude, m up).
 * @param r      out: the fields (target_system and target_component always
 *               set); yaw NaN when type_mask ignores it (or it was NaN):
 *               the heading of the way there.
 * @return NULL when the target may be flown; otherwise the reason it is
 *         refused ("no or bad position", "yaw out of range", "unsupported
 *         frame"), for "position target refused: <reason>".
 */
const char *auvmpc_guided_target_decode(const mavlink_message_t *m, float xy_max, float z_max,
                                        mavlink_set_position_target_local_ned_t *r);

#endif /* AUVMPC_APP_GUIDED_TARGET_H */
