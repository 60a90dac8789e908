/**
 * @file slcan.h
 * @brief SLCAN (Lawicel ASCII) on a byte stream: the firmware plays the
 *        CAN adapter, python-can's `slcan` interface (channel
 *        `socket://127.0.0.1:PORT`) is the other end.
 *
 * Lines end with CR ('\r'; LF is taken as a terminator too). Handled:
 *
 *   Tiiiiiiiildd..   extended data frame, 8 hex id digits, dlc 0..8, 2*dlc hex
 *                    digits -> AUVMPC_SLCAN_FRAME (only while the channel is open)
 *   O  L  C          open, open listen-only, close
 *   S0..S9, sxxyy    bit rate (index or BTR0/BTR1 register value); recorded only
 *   V  N  F          version "V0100", serial number "NAUV1", status flags "F00"
 *   Zn  Mxxxxxxxx  mxxxxxxxx   timestamps, acceptance code and mask: accepted, no effect
 *   (empty line)     nothing (python-can sends one after a bit-rate command)
 *
 * Answers follow Lawicel: '\r' for OK, '\a' (BEL) for an error, "Z\r" after
 * an accepted frame when ack_frames is set. Standard frames ('t'), remote
 * frames ('r', 'R') and CAN FD frames ('d', 'D', 'b', 'B') are well formed
 * but rejected ('\a') and counted: DroneCAN uses extended data frames only.
 * A line with bad syntax, or longer than AUVMPC_SLCAN_LINE_MAX, is dropped
 * and counted; the parser then continues with the next line.
 *
 * Memory: an auvmpc_slcan_t of about 80 bytes; no heap, no I/O.
 */
#ifndef AUVMPC_SLCAN_H
#define AUVMPC_SLCAN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "auvmpc/config.h"
#include "can_frame.h"
#include "dronecan.h" /* AUVMPC_CAN_EXT_ID_MAX */

/** Longest line kept, terminator excluded ('T' + 8 + 1 + 16 = 26 for the
 *  longest frame; longer lines are malformed). */
#define AUVMPC_SLCAN_LINE_MAX 32
/** Longest answer to one line, bytes. */
#define AUVMPC_SLCAN_REPLY_MAX 8
/** Longest formatted frame, bytes, CR included: "T" 8 "8" 16 "\r". */
#define AUVMPC_SLCAN_FRAME_TEXT_MAX 27

/** What one byte given to auvmpc_slcan_feed() completed. */
typedef enum {
    AUVMPC_SLCAN_NONE = 0,      /**< no complete line yet (or an empty line) */
    AUVMPC_SLCAN_FRAME = 1,     /**< an extended data frame: *frame is valid */
    AUVMPC_SLCAN_COMMAND = 2,   /**< a command, handled; the answer is in reply */
    AUVMPC_SLCAN_REJECTED = 3,  /**< a well-formed line not taken (standard, remote or FD frame,
                                     frame while closed or listen-only, unknown command) */
    AUVMPC_SLCAN_MALFORMED = 4  /**< bad syntax or an over-long line: dropped */
} auvmpc_slcan_event_t;

/** Counters of a parser. */
typedef struct {
    uint32_t lines;        /**< non-empty lines completed */
    uint32_t frames;       /**< AUVMPC_SLCAN_FRAME */
    uint32_t commands;     /**< AUVMPC_SLCAN_COMMAND */
    uint32_t rejected_std; /**< standard (11-bit) frames 't' */
    uint32_t rejected;     /**< other rejected lines (remote, FD, unknown command) */
    uint32_t closed;       /**< frames while the channel was closed or listen-only */
    uint32_t malformed;    /**< bad syntax, over-long lines included */
    uint32_t overflow;     /**< lines longer than AUVMPC_SLCAN_LINE_MAX */
    uint32_t dropped_partial; /**< partial lines dropped by auvmpc_slcan_restart_line() */
} auvmpc_slcan_stats_t;

/** Parser state and channel state. */
typedef struct {
    char line[AUVMPC_SLCAN_LINE_MAX];
    uint8_t len;           /**< characters in line */
    bool overflowed;       /**< the current line is too long: skipping to its end */
    bool bad_char;         /**< the current line holds a non-printable byte */
    bool open;             /**< channel opened with 'O' (or 'L') */
    bool listen_only;      /**< opened with 'L': frames from the peer are refused */
    bool ack_frames;       /**< answer "Z\r" to an accepted frame */
    int8_t bitrate_index;  /**< last S0..S9, -1 none, 10 after sxxyy */
    uint16_t btr;          /**< last sxxyy value */
    auvmpc_slcan_stats_t stats;
    uint32_t magic;
} auvmpc_slcan_t;

/**
 * Start a parser with the channel closed.
 * @param ack_frames answer "Z\r" to each accepted frame (Lawicel); python-can
 *        ignores these, so false keeps the stream lean.
 * @return AUVMPC_OK or AUVMPC_ERR_NULL. O(1).
 */
auvmpc_err_t auvmpc_slcan_init(auvmpc_slcan_t *s, bool ack_frames);

/**
 * Give one byte of the stream to the parser.
 * @param frame out, valid when *event is AUVMPC_SLCAN_FRAME.
 * @param reply out, the bytes to send back (*reply_len of them, 0 when none).
 * @param event out, what the byte completed.
 * @return AUVMPC_OK (whatever the event); AUVMPC_ERR_NULL; AUVMPC_ERR_STATE
 *         (not initialised). O(1) per byte, O(line) at a terminator.
 */
auvmpc_err_t auvmpc_slcan_feed(auvmpc_slcan_t *s, uint8_t byte, auvmpc_can_frame_t *frame,
                               uint8_t reply[AUVMPC_SLCAN_REPLY_MAX], size_t *reply_len,
                               auvmpc_slcan_event_t *event);

/**
 * Drop the line being received (the stream has a new peer, whose first
 * line must not be glued to the old peer's last partial one); counted in
 * dropped_partial when something was dropped. Channel state is kept.
 * Does nothing on NULL or an uninitialised parser. O(1).
 */
void auvmpc_slcan_restart_line(auvmpc_slcan_t *s);

/**
 * Format a data frame as an extended SLCAN line, "Tiiiiiiiild..\r",
 * upper-case hex (frame->extended is not read: the DroneCAN bus carries
 * extended frames only; the parser sets it for the frames it returns).
 * @param out cap bytes; AUVMPC_SLCAN_FRAME_TEXT_MAX always suffice.
 * @return bytes written; 0 when frame or out is NULL, the id has more than
 *         29 bits, len > 8 or cap is too small. O(len).
 */
size_t auvmpc_slcan_format(const auvmpc_can_frame_t *frame, uint8_t *out, size_t cap);

/** Name of an event ("frame", "malformed", ...); static, never NULL. */
const char *auvmpc_slcan_event_str(auvmpc_slcan_event_t event);

#endif /* AUVMPC_SLCAN_H */
