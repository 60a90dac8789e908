/**
 * @file std_modes.h
 * @brief The MAVLink standard modes protocol of the firmware (development.xml
 *        of pymavlink 2.4.50): the modes enumerated in AVAILABLE_MODES (435)
 *        on MAV_CMD_REQUEST_MESSAGE, the mode in force in CURRENT_MODE (436),
 *        and MAV_CMD_DO_SET_STANDARD_MODE (262) translated to a custom mode.
 *
 * With it a ground station that knows no custom modes of a
 * MAV_AUTOPILOT_GENERIC vehicle (QGroundControl's generic firmware plugin)
 * can name them. The module holds no vehicle state and frames nothing: the
 * application keeps its small state (auvmpc_std_modes_t, a field of the
 * modes part of the context, app_modes.h), passes the mode in force
 * (HEARTBEAT custom_mode, the dialect's AUVMPC_MODE) and its telemetry
 * module (app_telemetry.c) frames and sends the messages, as it sends every
 * other one (one path for the tx counters; the framing helpers themselves
 * are compiled once, mavlink_cfg.h). docs/protocol.md ("Standard modes").
 *
 * The set of modes never changes, so AVAILABLE_MODES_MONITOR (which the
 * protocol emits only after a change) is never sent.
 */
#ifndef AUVMPC_APP_STD_MODES_H
#define AUVMPC_APP_STD_MODES_H

#include <stdbool.h>
#include <stddef.h> /* offsetof, for mavgen's message info (MAVLINK_USE_MESSAGE_INFO) */
#include <stdint.h>

#include "mavlink_cfg.h"

/** Number of modes (AVAILABLE_MODES number_modes). */
#define AUVMPC_STD_MODES_N 9u

/** The protocol's state: all zero is the start (no request, no mode seen). */
typedef struct {
    uint32_t seen; /* the mode at the last auvmpc_std_modes_changed, + 1 (0: none yet) */
    uint8_t next;  /* the AVAILABLE_MODES indices next..last still to send (1-based; 0 or past last: none) */
    uint8_t last;
} auvmpc_std_modes_t;

/**
 * A MAV_CMD_REQUEST_MESSAGE of AVAILABLE_MODES, checked and kept for
 * auvmpc_std_modes_next (the application sends them after the acknowledgement).
 * @param s      the state (a request kept replaces one not yet sent).
 * @param msgid  param1: the message asked for.
 * @param index  param2: 0 (or NaN) every mode, 1..N that mode.
 * @return MAV_RESULT_ACCEPTED (kept); MAV_RESULT_DENIED for another message
 *         or an index out of range (nothing kept).
 */
uint8_t auvmpc_std_modes_request(auvmpc_std_modes_t *s, uint32_t msgid, float index);

/**
 * The next AVAILABLE_MODES of the request kept by auvmpc_std_modes_request;
 * once every one has been taken the request is done.
 * @param s   the state.
 * @param am  out: the message's fields.
 * @return true when am holds one to send; false: nothing (more) to send.
 * At most AUVMPC_STD_MODES_N per request (drained right after its
 * acknowledgement).
 */
bool auvmpc_std_modes_next(auvmpc_std_modes_t *s, mavlink_available_modes_t *am);

/**
 * CURRENT_MODE of a mode: its standard mode when it is one, the custom
 * mode, intended custom mode 0 (not supplied).
 * @param mode the mode in force (custom_mode).  @param cm out: the fields.
 */
void auvmpc_std_modes_current(uint32_t mode, mavlink_current_mode_t *cm);

/**
 * Whether the mode in force differs from the one seen at the last call
 * (the first call after the state was zeroed: true), for CURRENT_MODE on
 * every change.
 * @param s    the state.
 * @param mode the mode in force.
 * @return true when it changed.
 */
bool auvmpc_std_modes_changed(auvmpc_std_modes_t *s, uint32_t mode);

/**
 * MAV_CMD_DO_SET_STANDARD_MODE: the custom mode of a standard mode
 * (POSITION_HOLD: POSHOLD, MISSION: AUTO).
 * @param standard_mode param1 (MAV_STANDARD_MODE).
 * @return the custom mode; 0 when this vehicle has no such mode (the
 *         command's answer is then MAV_RESULT_FAILED, as the protocol says).
 */
uint32_t auvmpc_std_modes_custom_of(float standard_mode);

/** The name of a custom mode ("?" for a number the vehicle has not). O(modes). */
const char *auvmpc_std_modes_name(uint32_t mode);

#endif /* AUVMPC_APP_STD_MODES_H */
