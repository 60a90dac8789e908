/* Robustness of the firmware's CAN code under ASan/UBSan: random frames into
 * the DroneCAN receiver and random bytes into the SLCAN parser, each followed
 * by normal traffic that must still get through; and an encode -> frames ->
 * receiver -> decode round trip. (Agreement with the reference
 * implementations is checked in tests/python/test_dronecan.py and
 * test_slcan.py.) */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "dronecan.h"
#include "slcan.h"

static uint32_t lcg = 2463534242u;
static uint32_t next_rand(void)
{
    lcg = lcg * 1664525u + 1013904223u;
    return lcg >> 8;
}

static void subscribe_all(auvmpc_dc_rx_t *rx)
{
    assert_int_equal(auvmpc_dc_rx_init(rx, 100), AUVMPC_OK);
    assert_int_equal(auvmpc_dc_rx_subscribe(rx, AUVMPC_DC_RAW_COMMAND_DTID, false, AUVMPC_DC_RAW_COMMAND_SIGNATURE,
                                            AUVMPC_DC_RAW_COMMAND_BYTES_MAX),
                     AUVMPC_OK);
    assert_int_equal(auvmpc_dc_rx_subscribe(rx, AUVMPC_DC_ESC_STATUS_DTID, false, AUVMPC_DC_ESC_STATUS_SIGNATURE,
                                            AUVMPC_DC_ESC_STATUS_BYTES),
                     AUVMPC_OK);
    assert_int_equal(auvmpc_dc_rx_subscribe(rx, AUVMPC_DC_NODE_STATUS_DTID, false, AUVMPC_DC_NODE_STATUS_SIGNATURE,
                                            AUVMPC_DC_NODE_STATUS_BYTES),
                     AUVMPC_OK);
}

/* Publish 8 commands from node 7 and feed the frames to rx: the decoded
 * transfer must equal what was sent. */
static void round_trip(auvmpc_dc_tx_t *tx, auvmpc_dc_rx_t *rx, uint64_t now_us, int16_t base)
{
    int16_t cmd[8];
    auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX];
    size_t n = 0, i;
    auvmpc_dc_transfer_t out;
    auvmpc_dc_rx_outcome_t outcome = AUVMPC_DC_RX_PENDING;
    auvmpc_dc_raw_command_t msg;
    for (i = 0; i < 8u; ++i) {
        cmd[i] = (int16_t)(base + (int16_t)(i * 1000u) - 4000);
    }
    assert_int_equal(auvmpc_dc_publish_raw_command(tx, cmd, 8, AUVMPC_DC_PRIORITY_HIGH, frames, &n), AUVMPC_OK);
    assert_int_equal(n, 3);
    for (i = 0; i < n; ++i) {
        assert_int_equal(auvmpc_dc_rx_accept(rx, &frames[i], now_us, &out, &outcome), AUVMPC_OK);
        assert_int_equal(outcome, i + 1u < n ? AUVMPC_DC_RX_PENDING : AUVMPC_DC_RX_TRANSFER);
    }
    assert_int_equal(out.id.source_node, 7);
    assert_int_equal(out.id.data_type_id, AUVMPC_DC_RAW_COMMAND_DTID);
    assert_int_equal(auvmpc_dc_raw_command_decode(out.payload, out.len, &msg), AUVMPC_OK);
    assert_int_equal(msg.n, 8);
    assert_memory_equal(msg.cmd, cmd, sizeof cmd);
}

static void test_random_frames_then_normal_traffic(void **state)
{
    static auvmpc_dc_rx_t rx;
    auvmpc_dc_tx_t tx;
    static const uint16_t dtids[4] = {AUVMPC_DC_RAW_COMMAND_DTID, AUVMPC_DC_ESC_STATUS_DTID,
                                      AUVMPC_DC_NODE_STATUS_DTID, 1031};
    int k;
    uint64_t now = 0;
    (void)state;
    subscribe_all(&rx);
    assert_int_equal(auvmpc_dc_tx_init(&tx, 7), AUVMPC_OK);
    for (k = 0; k < 20000; ++k) {
        auvmpc_can_frame_t f;
        auvmpc_dc_transfer_t out;
        auvmpc_dc_rx_outcome_t outcome;
        unsigned i;
        memset(&f, 0, sizeof f);
        /* mostly plausible ids (subscribed types, a few sources), some junk */
        if (next_rand() % 8u == 0u) {
            f.id = next_rand() | (next_rand() << 24);
        } else {
            f.id = (next_rand() % 32u) << 24 | (uint32_t)dtids[next_rand() % 4u] << 8 | (next_rand() % 4u + 20u);
        }
        f.len = (uint8_t)(next_rand() % 10u); /* 9 is invalid on purpose */
        for (i = 0; i < 8u; ++i) {
            f.data[i] = (uint8_t)next_rand();
        }
        now += next_rand() % 200000u;
        assert_int_equal(auvmpc_dc_rx_accept(&rx, &f, now, &out, &outcome), AUVMPC_OK);
        if (outcome == AUVMPC_DC_RX_TRANSFER) {
            assert_true(out.len <= AUVMPC_DC_PAYLOAD_MAX);
        }
        if (k % 1000 == 999) {
            round_trip(&tx, &rx, now, (int16_t)(k % 100));
        }
    }
    assert_int_equal(rx.stats.frames, 20000u + 20u * 3u);
    assert_true(rx.stats.malformed > 0u && rx.stats.bad_order > 0u && rx.stats.ignored > 0u);
}

static void test_random_bytes_then_normal_lines(void **state)
{
    auvmpc_slcan_t s;
    auvmpc_can_frame_t frame;
    uint8_t reply[AUVMPC_SLCAN_REPLY_MAX];
    size_t reply_len;
    auvmpc_slcan_event_t ev;
    int k, j;
    (void)state;
    assert_int_equal(auvmpc_slcan_init(&s, true), AUVMPC_OK);
    for (k = 0; k < 300; ++k) {
        static const char alphabet[] = "TtOCLSVNrRdZ0123456789ABCDEFabcdefxyz\r\n\a \x01\xff";
        uint8_t line[AUVMPC_SLCAN_FRAME_TEXT_MAX];
        auvmpc_can_frame_t good;
        size_t n, i;
        int burst = (int)(next_rand() % 80u);
        for (j = 0; j < burst; ++j) {
            uint8_t b = (uint8_t)alphabet[next_rand() % (sizeof alphabet - 1u)];
            assert_int_equal(auvmpc_slcan_feed(&s, b, &frame, reply, &reply_len, &ev), AUVMPC_OK);
            assert_true(reply_len <= AUVMPC_SLCAN_REPLY_MAX);
        }
        /* terminate whatever the garbage left, open, then one good frame */
        assert_int_equal(auvmpc_slcan_feed(&s, '\r', &frame, reply, &reply_len, &ev), AUVMPC_OK);
        assert_int_equal(auvmpc_slcan_feed(&s, 'O', &frame, reply, &reply_len, &ev), AUVMPC_OK);
        assert_int_equal(auvmpc_slcan_feed(&s, '\r', &frame, reply, &reply_len, &ev), AUVMPC_OK);
        assert_int_equal(ev, AUVMPC_SLCAN_COMMAND);
        good.id = next_rand() & AUVMPC_CAN_EXT_ID_MAX;
        good.len = (uint8_t)(next_rand() % 9u);
        for (i = 0; i < 8u; ++i) {
            good.data[i] = (uint8_t)next_rand();
        }
        n = auvmpc_slcan_format(&good, line, sizeof line);
        assert_true(n == 11u + 2u * good.len);
        for (i = 0; i < n; ++i) {
            assert_int_equal(auvmpc_slcan_feed(&s, line[i], &frame, reply, &reply_len, &ev), AUVMPC_OK);
        }
        assert_int_equal(ev, AUVMPC_SLCAN_FRAME);
        assert_int_equal(reply_len, 2);
        assert_memory_equal(reply, "Z\r", 2);
        assert_int_equal(frame.id, good.id);
        assert_int_equal(frame.len, good.len);
        assert_memory_equal(frame.data, good.data, good.len);
    }
    assert_int_equal(s.stats.frames >= 300u, true);
    assert_true(s.stats.malformed > 0u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_frames_then_normal_traffic),
        cmocka_unit_test(test_random_bytes_then_normal_lines),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
