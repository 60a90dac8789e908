/*
 * Internal to firmware/app: the one place that includes the mavgen-generated
 * MAVLink C library (build/protocol/c/auvmpc, on the include path with
 * -isystem), with the firmware's configuration. One channel: the MAVLink
 * byte stream of hal.h.
 */
#ifndef AUVMPC_APP_MAVLINK_CFG_H
#define AUVMPC_APP_MAVLINK_CFG_H

#define MAVLINK_COMM_NUM_BUFFERS 1

#include "mavlink.h"

#endif /* AUVMPC_APP_MAVLINK_CFG_H */
