/**
 * @file can_slcan.h
 * @brief The SLCAN implementation of the HAL's CAN frame seam (hal.h's
 *        auvmpc_hal_can_*): frames as Lawicel lines on the byte stream
 *        AUVMPC_HAL_STREAM_CAN, the firmware playing the CAN adapter
 *        (python-can's `slcan` interface, hil_sim, the SITL's bus are the
 *        other end).
 *
 * auvmpc_hal_can_receive() reads the stream, answers the peer's SLCAN
 * commands (O, L, C, S, s, V, N, F, Z, M, m: slcan.h) as it meets them, and
 * returns the next extended data frame; auvmpc_hal_can_send() writes one
 * "T..." line. The stream is the bus: the lines go out whether or not the
 * peer has opened the channel (python-can reads the stream whatever the
 * channel state, and the firmware's zero RawCommands from boot on are part
 * of the lockstep), so the channel state is reported by
 * auvmpc_hal_can_state() (AUVMPC_CAN_STATE_DOWN while closed, ACTIVE while
 * open) but does not gate sending; a send is refused only when the stream
 * cannot take the line (full, or no peer where the port can tell).
 *
 * One instance per image (static state, about 400 bytes: the parser and a
 * 256-byte read buffer). It starts itself on first use with the channel
 * closed; auvmpc_can_slcan_init() restarts it. Used by the POSIX and MPS2
 * ports and the STM32F405 image under QEMU; a board with a CAN controller
 * links its driver instead of this file.
 */
#ifndef AUVMPC_CAN_SLCAN_H
#define AUVMPC_CAN_SLCAN_H

#include <stdint.h>

#include "slcan.h"

/** Bytes auvmpc_hal_can_receive() scans per call at most (then it returns
 *  false and the next call goes on where it stopped). */
#define AUVMPC_CAN_SLCAN_SCAN_MAX 512u

/** Counters of the SLCAN seam (the parser's own are in auvmpc_can_slcan_parser()). */
typedef struct {
    uint32_t frames_tx;       /**< frame lines written */
    uint32_t frames_refused;  /**< sends refused: the stream could not take the line */
    uint32_t replies_dropped; /**< answers to SLCAN commands not written: no room */
} auvmpc_can_slcan_stats_t;

/**
 * (Re)start the seam: parser reset with the channel closed, read buffer
 * emptied, counters zeroed. Optional (first use starts it). O(1).
 */
void auvmpc_can_slcan_init(void);

/**
 * The stream has a new peer (the port accepted a new TCP client): drop the
 * partial line the old peer left and the bytes read but not yet parsed, so
 * that the new peer's first line is read whole. Channel state kept. O(1).
 */
void auvmpc_can_slcan_peer_changed(void);

/** The SLCAN parser (channel state, its counters). Never NULL. O(1). */
const auvmpc_slcan_t *auvmpc_can_slcan_parser(void);

/** Counters of the seam. Never NULL. O(1). */
const auvmpc_can_slcan_stats_t *auvmpc_can_slcan_stats(void);

#endif /* AUVMPC_CAN_SLCAN_H */
