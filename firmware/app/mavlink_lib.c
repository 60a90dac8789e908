/*
 * The MAVLink C library's helpers (mavgen's mavlink_helpers.h: framing,
 * parser, channel status, signing, the message CRC table), compiled once for
 * every module of the app (mavlink_cfg.h: MAVLINK_SEPARATE_HELPERS declares
 * them elsewhere). No code of the project's own.
 */
#include "mavlink_cfg.h"

#include "../mavlink_helpers.h" /* next to mavgen's protocol.h (-isystem .../c/auvmpc) */
