/*
 * libFuzzer harness: the firmware's CAN link (firmware/app/can_link.c with
 * SLCAN and DroneCAN) on a fake HAL, under ASan and UBSan.
 *
 * Input: 22 bytes of header (5 tau floats, enabled flag, room on the output
 * stream, peer present), then SLCAN bytes from the bus in slices of 64 per
 * poll, the clock moving on 50 ms each; the actuator sink is called after
 * every slice. Invariants: RawCommands written + not written == sink calls;
 * what the link writes is whole SLCAN frame lines (a second parser gets
 * frames only) that reassemble into RawCommand and NodeStatus transfers with
 * good CRCs; a RawCommand is zero when not enabled (or when tau is not
 * finite); the ESC report gives finite values, at most 4, only for ESCs seen.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_link.h"
#include "can_slcan.h"
#include "fake_hal.h"

#define FAIL(msg)                                                      \
    do {                                                               \
        fprintf(stderr, "invariant broken: %s (line %d)\n", msg, __LINE__); \
        abort();                                                       \
    } while (0)

static auvmpc_can_link_t link_;
static auvmpc_slcan_t echo;
static auvmpc_dc_rx_t bus;
static uint64_t raw_out;

static char line[64];
static size_t line_len;

/* One line the link wrote: a frame line ('T') must reassemble; answers to
 * SLCAN commands ("\r", "V0100", "NAUV1", "F00", "Z") are skipped. */
static void check_line(bool expect_zero)
{
    auvmpc_can_frame_t fr;
    uint8_t reply[AUVMPC_SLCAN_REPLY_MAX];
    size_t rl = 0, k;
    auvmpc_slcan_event_t ev = AUVMPC_SLCAN_NONE;
    auvmpc_dc_transfer_t x;
    auvmpc_dc_rx_outcome_t o = AUVMPC_DC_RX_PENDING;
    if (line_len == 0 || line[0] != 'T') {
        return;
    }
    for (k = 0; k < line_len; ++k) {
        auvmpc_slcan_feed(&echo, (uint8_t)line[k], &fr, reply, &rl, &ev);
    }
    auvmpc_slcan_feed(&echo, (uint8_t)'\r', &fr, reply, &rl, &ev);
    if (ev != AUVMPC_SLCAN_FRAME) {
        FAIL("the link wrote a frame line that does not parse");
    }
    auvmpc_dc_rx_accept(&bus, &fr, 0, &x, &o);
    if (o != AUVMPC_DC_RX_PENDING && o != AUVMPC_DC_RX_TRANSFER) {
        FAIL("the link's frames do not reassemble");
    }
    if (o == AUVMPC_DC_RX_TRANSFER && x.id.data_type_id == AUVMPC_DC_RAW_COMMAND_DTID) {
        auvmpc_dc_raw_command_t rc;
        raw_out++;
        if (auvmpc_dc_raw_command_decode(x.payload, x.len, &rc) != AUVMPC_OK || rc.n != AUVMPC_ALLOC_NTHR) {
            FAIL("RawCommand of the wrong shape");
        }
        for (k = 0; k < rc.n && expect_zero; ++k) {
            if (rc.cmd[k] != 0) {
                FAIL("not enabled (or tau not finite) but a non-zero command");
            }
        }
    }
}

static void check_output(bool expect_zero)
{
    size_t n, i;
    const uint8_t *out = fake_hal_take(AUVMPC_HAL_STREAM_CAN, &n);
    for (i = 0; i < n; ++i) {
        if (out[i] == '\r' || out[i] == '\a') {
            check_line(expect_zero);
            line_len = 0;
        } else if (line_len < sizeof line) {
            line[line_len++] = (char)out[i];
        } else {
            FAIL("the link wrote a line longer than any SLCAN line");
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    auvmpc_real_t tau[AUVMPC_NDOF];
    float tf[AUVMPC_NDOF];
    bool enabled, finite = true;
    size_t pos = 22, i;
    uint64_t calls = 0;
    if (size < 22) {
        return 0;
    }
    fake_hal_reset();
    memcpy(tf, data, sizeof tf);
    for (i = 0; i < AUVMPC_NDOF; ++i) {
        tau[i] = (auvmpc_real_t)tf[i];
        finite = finite && isfinite(tf[i]);
    }
    enabled = (data[20] & 1u) != 0u;
    fake_streams[AUVMPC_HAL_STREAM_CAN].space = (data[20] & 2u) ? (size_t)data[21] * 4u : FAKE_HAL_OUT_MAX;
    fake_streams[AUVMPC_HAL_STREAM_CAN].peer = (data[20] & 4u) == 0u;
    auvmpc_can_slcan_init();
    if (auvmpc_can_link_init(&link_) != AUVMPC_OK) {
        FAIL("link init failed");
    }
    auvmpc_slcan_init(&echo, false);
    echo.open = true;
    auvmpc_dc_rx_init(&bus, 0);
    auvmpc_dc_rx_subscribe(&bus, AUVMPC_DC_RAW_COMMAND_DTID, false, AUVMPC_DC_RAW_COMMAND_SIGNATURE,
                           AUVMPC_DC_RAW_COMMAND_BYTES_MAX);
    auvmpc_dc_rx_subscribe(&bus, AUVMPC_DC_NODE_STATUS_DTID, false, AUVMPC_DC_NODE_STATUS_SIGNATURE,
                           AUVMPC_DC_NODE_STATUS_BYTES);
    raw_out = 0;
    line_len = 0;
    do {
        const size_t n = size - pos < 64u ? size - pos : 64u;
        unsigned k;
        fake_hal_feed(AUVMPC_HAL_STREAM_CAN, data + pos, n);
        fake_now_us += 50000u;
        auvmpc_can_link_poll(&link_);
        if (n > 0 && data[pos] == '!') {
            auvmpc_can_slcan_peer_changed();
        }
        pos += n;
        auvmpc_can_link_actuator(&link_, tau, enabled, fake_now_us);
        calls++;
        check_output(!enabled || !finite);
        for (k = 0; k < 8u; k += 4u) {
            int32_t rpm[4];
            float v[4], c[4];
            unsigned j, fresh = auvmpc_can_link_esc_report(&link_, (uint8_t)k, fake_now_us, rpm, v, c);
            if (fresh > 4u) {
                FAIL("more than 4 fresh ESCs in a group");
            }
            for (j = 0; j < 4u; ++j) {
                if (!isfinite(v[j]) || !isfinite(c[j])) {
                    FAIL("a non-finite ESC value in the report");
                }
                if (!link_.esc[k + j].seen && (rpm[j] != 0 || v[j] != 0.0f || c[j] != 0.0f)) {
                    FAIL("values for an ESC never seen");
                }
            }
        }
    } while (pos < size);
    if (link_.stats.raw_commands + link_.stats.raw_command_overflow != calls) {
        FAIL("RawCommands sent + not sent != sink calls");
    }
    if (raw_out != link_.stats.raw_commands) {
        FAIL("RawCommands on the wire != RawCommands counted as sent");
    }
    if (!fake_streams[AUVMPC_HAL_STREAM_CAN].peer && link_.stats.raw_commands != 0u) {
        FAIL("RawCommands counted as sent with no peer");
    }
    return 0;
}
