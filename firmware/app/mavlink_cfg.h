/*
 * Internal to firmware/app: the one place that includes the mavgen-generated
 * MAVLink C library (build/protocol/c/auvmpc, on the include path with
 * -isystem), with the firmware's configuration. One channel: the MAVLink
 * byte stream of hal.h.
 *
 * The library's helpers (framing, parser, channel status, signing, CRC
 * table) are compiled once, in mavlink_lib.c (MAVLINK_SEPARATE_HELPERS):
 * every module of the app then shares one channel status (sequence numbers,
 * signing state, parser) and one copy of the message table.
 */
#ifndef AUVMPC_APP_MAVLINK_CFG_H
#define AUVMPC_APP_MAVLINK_CFG_H

#define MAVLINK_COMM_NUM_BUFFERS 1
#define MAVLINK_SEPARATE_HELPERS

#include "mavlink.h"
#include "../checksum.h" /* CRC-16 (X.25) inline, as without separate helpers */

#endif /* AUVMPC_APP_MAVLINK_CFG_H */
