/* The SLCAN implementation of hal.h's CAN frame seam (see can_slcan.h). */
#include "can_slcan.h"

#include <string.h>

#include "hal.h"

#define CAN_SLCAN_MAGIC 0x43534c43u /* "CLSC" */
#define CAN_SLCAN_RX_CHUNK 256u

static struct {
    auvmpc_slcan_t parser;
    uint8_t rx[CAN_SLCAN_RX_CHUNK]; /* bytes read from the stream, rx[pos..len) not parsed yet */
    uint16_t pos, len;
    auvmpc_can_slcan_stats_t stats;
    uint32_t magic;
} can_slcan;

void auvmpc_can_slcan_init(void)
{
    memset(&can_slcan, 0, sizeof can_slcan);
    (void)auvmpc_slcan_init(&can_slcan.parser, false);
    can_slcan.magic = CAN_SLCAN_MAGIC;
}

static void can_slcan_ready(void)
{
    if (can_slcan.magic != CAN_SLCAN_MAGIC) {
        auvmpc_can_slcan_init();
    }
}

void auvmpc_can_slcan_peer_changed(void)
{
    can_slcan_ready();
    auvmpc_slcan_restart_line(&can_slcan.parser);
    can_slcan.pos = 0;
    can_slcan.len = 0;
}

const auvmpc_slcan_t *auvmpc_can_slcan_parser(void)
{
    can_slcan_ready();
    return &can_slcan.parser;
}

const auvmpc_can_slcan_stats_t *auvmpc_can_slcan_stats(void)
{
    can_slcan_ready();
    return &can_slcan.stats;
}

bool auvmpc_hal_can_send(const auvmpc_can_frame_t *frame)
{
    uint8_t text[AUVMPC_SLCAN_FRAME_TEXT_MAX];
    size_t n;
    can_slcan_ready();
    n = auvmpc_slcan_format(frame, text, sizeof text);
    if (n == 0u) {
        return false;
    }
    if (auvmpc_hal_write_space(AUVMPC_HAL_STREAM_CAN) < n || !auvmpc_hal_write(AUVMPC_HAL_STREAM_CAN, text, n)) {
        can_slcan.stats.frames_refused++;
        return false;
    }
    can_slcan.stats.frames_tx++;
    return true;
}

bool auvmpc_hal_can_receive(auvmpc_can_frame_t *frame)
{
    unsigned scanned;
    can_slcan_ready();
    if (frame == NULL) {
        return false;
    }
    for (scanned = 0; scanned < AUVMPC_CAN_SLCAN_SCAN_MAX; ++scanned) {
        uint8_t reply[AUVMPC_SLCAN_REPLY_MAX];
        size_t reply_len = 0;
        auvmpc_slcan_event_t ev = AUVMPC_SLCAN_NONE;
        if (can_slcan.pos >= can_slcan.len) {
            can_slcan.len = (uint16_t)auvmpc_hal_read(AUVMPC_HAL_STREAM_CAN, can_slcan.rx, sizeof can_slcan.rx);
            can_slcan.pos = 0;
            if (can_slcan.len == 0u) {
                return false;
            }
        }
        if (auvmpc_slcan_feed(&can_slcan.parser, can_slcan.rx[can_slcan.pos++], frame, reply, &reply_len, &ev) !=
            AUVMPC_OK) {
            continue;
        }
        if (reply_len > 0u && !auvmpc_hal_write(AUVMPC_HAL_STREAM_CAN, reply, reply_len)) {
            can_slcan.stats.replies_dropped++;
        }
        if (ev == AUVMPC_SLCAN_FRAME) {
            return true;
        }
    }
    return false;
}

size_t auvmpc_hal_can_tx_free(void)
{
    return auvmpc_hal_write_space(AUVMPC_HAL_STREAM_CAN) / (size_t)AUVMPC_SLCAN_FRAME_TEXT_MAX;
}

auvmpc_can_state_t auvmpc_hal_can_state(void)
{
    can_slcan_ready();
    return can_slcan.parser.open ? AUVMPC_CAN_STATE_ACTIVE : AUVMPC_CAN_STATE_DOWN;
}
