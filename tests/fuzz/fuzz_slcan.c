/*
 * libFuzzer harness: the SLCAN parser (firmware/app/slcan.c) on any byte
 * stream, under ASan and UBSan. The first byte picks ack_frames and whether
 * the channel starts open. Invariants: every frame it hands out has a 29-bit
 * id and at most 8 bytes and comes back unchanged through
 * auvmpc_slcan_format() and a second parser; answers fit
 * AUVMPC_SLCAN_REPLY_MAX; the counters add up (every completed line is a
 * frame, a command, a rejection, a closed-channel refusal or malformed);
 * auvmpc_slcan_restart_line() at a random point loses only that line.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "slcan.h"

#define FAIL(msg)                                                      \
    do {                                                               \
        fprintf(stderr, "invariant broken: %s (line %d)\n", msg, __LINE__); \
        abort();                                                       \
    } while (0)

static void feed_ok(auvmpc_slcan_t *s, uint8_t b, auvmpc_can_frame_t *fr, auvmpc_slcan_event_t *ev)
{
    uint8_t reply[AUVMPC_SLCAN_REPLY_MAX];
    size_t reply_len = 99;
    if (auvmpc_slcan_feed(s, b, fr, reply, &reply_len, ev) != AUVMPC_OK) {
        FAIL("feed refused an initialised parser");
    }
    if (reply_len > AUVMPC_SLCAN_REPLY_MAX) {
        FAIL("answer longer than AUVMPC_SLCAN_REPLY_MAX");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    auvmpc_slcan_t s, echo;
    size_t i;
    uint32_t events[5] = {0, 0, 0, 0, 0};
    size_t restart_at;
    if (size < 2) {
        return 0;
    }
    auvmpc_slcan_init(&s, (data[0] & 1u) != 0u);
    auvmpc_slcan_init(&echo, false);
    s.open = (data[0] & 2u) != 0u;
    echo.open = true;
    restart_at = (data[0] & 4u) ? (size_t)data[1] : (size_t)-1;
    for (i = 2; i < size; ++i) {
        auvmpc_can_frame_t fr;
        auvmpc_slcan_event_t ev = AUVMPC_SLCAN_NONE;
        if (i == restart_at) {
            auvmpc_slcan_restart_line(&s);
            if (s.len != 0u || s.overflowed) {
                FAIL("restart_line left a partial line");
            }
        }
        feed_ok(&s, data[i], &fr, &ev);
        if ((unsigned)ev > 4u) {
            FAIL("unknown event");
        }
        events[ev]++;
        if (ev == AUVMPC_SLCAN_FRAME) {
            uint8_t text[AUVMPC_SLCAN_FRAME_TEXT_MAX];
            size_t n = auvmpc_slcan_format(&fr, text, sizeof text), k;
            auvmpc_can_frame_t back;
            auvmpc_slcan_event_t ev2 = AUVMPC_SLCAN_NONE;
            if (fr.id > AUVMPC_CAN_EXT_ID_MAX || fr.len > 8u) {
                FAIL("frame out of range");
            }
            if (n == 0) {
                FAIL("a parsed frame does not format");
            }
            for (k = 0; k < n; ++k) {
                feed_ok(&echo, text[k], &back, &ev2);
            }
            if (ev2 != AUVMPC_SLCAN_FRAME || back.id != fr.id || back.len != fr.len ||
                memcmp(back.data, fr.data, fr.len) != 0) {
                FAIL("format -> parse is not the identity");
            }
        }
    }
    if (s.stats.frames != events[AUVMPC_SLCAN_FRAME] || s.stats.commands != events[AUVMPC_SLCAN_COMMAND] ||
        s.stats.malformed != events[AUVMPC_SLCAN_MALFORMED] ||
        s.stats.rejected + s.stats.rejected_std + s.stats.closed != events[AUVMPC_SLCAN_REJECTED] ||
        s.stats.lines != events[1] + events[2] + events[3] + events[4] || s.stats.overflow > s.stats.malformed) {
        FAIL("counters do not add up");
    }
    return 0;
}
