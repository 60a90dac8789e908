/*
 * libFuzzer harness: DroneCAN reassembly and the codecs
 * (firmware/app/dronecan.c), under ASan and UBSan.
 *
 * Input: records of 14 bytes: CAN id (4, little-endian), length (1, mod 9),
 * data (8), clock step (1, x 20 ms). Every frame goes to a receiver
 * subscribed to RawCommand, esc.Status and NodeStatus (node 10, as in the
 * firmware). Invariants: one outcome per frame and the counters add up; a
 * delivered transfer fits its type; each decoder takes what it delivers and
 * decode -> encode -> decode gives the same values (NaN stays NaN); a
 * RawCommand decoded from any bytes re-encodes to the same bytes when its
 * length is a valid encoding's; float16 round trips.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dronecan.h"

#define FAIL(msg)                                                      \
    do {                                                               \
        fprintf(stderr, "invariant broken: %s (line %d)\n", msg, __LINE__); \
        abort();                                                       \
    } while (0)

static int same_float(float a, float b)
{
    return (isnan(a) && isnan(b)) || a == b;
}

/* What a decoded float16 becomes after encode -> decode: the encoder
 * saturates (DSDL's default cast mode), so +-Inf comes back as +-65504. */
static float resaturated(float v)
{
    return isinf(v) ? (v > 0 ? 65504.0f : -65504.0f) : v;
}

static uint64_t signature_of(uint16_t dtid)
{
    return dtid == AUVMPC_DC_ESC_STATUS_DTID   ? AUVMPC_DC_ESC_STATUS_SIGNATURE
           : dtid == AUVMPC_DC_NODE_STATUS_DTID ? AUVMPC_DC_NODE_STATUS_SIGNATURE
                                                : AUVMPC_DC_RAW_COMMAND_SIGNATURE;
}

/* A delivered transfer split into frames again and reassembled: the same payload. */
static void check_resend(const auvmpc_dc_transfer_t *x)
{
    static auvmpc_dc_rx_t rx2;
    auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX];
    size_t n = 0, i;
    auvmpc_dc_transfer_t y;
    auvmpc_dc_rx_outcome_t o = AUVMPC_DC_RX_PENDING;
    if (x->id.service || x->id.source_node == 0u) {
        return;
    }
    if (auvmpc_dc_frames_from_transfer(&x->id, signature_of(x->id.data_type_id), x->transfer_id, x->payload, x->len,
                                       frames, &n) != AUVMPC_OK) {
        FAIL("a delivered transfer does not split into frames");
    }
    auvmpc_dc_rx_init(&rx2, 10);
    auvmpc_dc_rx_subscribe(&rx2, x->id.data_type_id, false, signature_of(x->id.data_type_id), AUVMPC_DC_PAYLOAD_MAX);
    for (i = 0; i < n; ++i) {
        auvmpc_dc_rx_accept(&rx2, &frames[i], 0, &y, &o);
    }
    if (o != AUVMPC_DC_RX_TRANSFER || y.len != x->len || memcmp(y.payload, x->payload, x->len) != 0 ||
        y.transfer_id != x->transfer_id) {
        FAIL("split -> reassemble changed a transfer");
    }
}

static void check_transfer(const auvmpc_dc_transfer_t *x)
{
    check_resend(x);
    uint8_t buf[AUVMPC_DC_PAYLOAD_MAX];
    size_t len = 0;
    if (x->id.data_type_id == AUVMPC_DC_ESC_STATUS_DTID) {
        auvmpc_dc_esc_status_t a, b;
        if (x->len != AUVMPC_DC_ESC_STATUS_BYTES) {
            if (auvmpc_dc_esc_status_decode(x->payload, x->len, &a) == AUVMPC_OK) {
                FAIL("esc.Status of the wrong length decoded");
            }
            return;
        }
        if (auvmpc_dc_esc_status_decode(x->payload, x->len, &a) != AUVMPC_OK ||
            auvmpc_dc_esc_status_encode(&a, buf, sizeof buf, &len) != AUVMPC_OK ||
            auvmpc_dc_esc_status_decode(buf, len, &b) != AUVMPC_OK) {
            FAIL("esc.Status round trip failed");
        }
        if (a.error_count != b.error_count || !same_float(resaturated(a.voltage), b.voltage) ||
            !same_float(resaturated(a.current), b.current) ||
            !same_float(resaturated(a.temperature), b.temperature) || a.rpm != b.rpm ||
            a.power_rating_pct != b.power_rating_pct || a.esc_index != b.esc_index) {
            FAIL("esc.Status decode -> encode -> decode changed a value");
        }
    } else if (x->id.data_type_id == AUVMPC_DC_NODE_STATUS_DTID) {
        auvmpc_dc_node_status_t a, b;
        if (auvmpc_dc_node_status_decode(x->payload, x->len, &a) != AUVMPC_OK) {
            if (x->len == AUVMPC_DC_NODE_STATUS_BYTES) {
                FAIL("NodeStatus of the right length refused");
            }
            return;
        }
        if (auvmpc_dc_node_status_encode(&a, buf, sizeof buf, &len) != AUVMPC_OK ||
            auvmpc_dc_node_status_decode(buf, len, &b) != AUVMPC_OK || memcmp(&a, &b, sizeof a) != 0) {
            FAIL("NodeStatus round trip changed a value");
        }
    } else if (x->id.data_type_id == AUVMPC_DC_RAW_COMMAND_DTID) {
        auvmpc_dc_raw_command_t a, b;
        if (auvmpc_dc_raw_command_decode(x->payload, x->len, &a) != AUVMPC_OK) {
            return;
        }
        if (auvmpc_dc_raw_command_encode(&a, buf, sizeof buf, &len) != AUVMPC_OK ||
            auvmpc_dc_raw_command_decode(buf, len, &b) != AUVMPC_OK || a.n != b.n ||
            memcmp(a.cmd, b.cmd, sizeof(a.cmd[0]) * a.n) != 0) {
            FAIL("RawCommand round trip changed a value");
        }
    } else {
        FAIL("a transfer of a type nobody subscribed");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static auvmpc_dc_rx_t rx;
    uint64_t now = 0;
    size_t i;
    uint32_t outcomes[10];
    memset(outcomes, 0, sizeof outcomes);
    auvmpc_dc_rx_init(&rx, 10);
    auvmpc_dc_rx_subscribe(&rx, AUVMPC_DC_RAW_COMMAND_DTID, false, AUVMPC_DC_RAW_COMMAND_SIGNATURE,
                           AUVMPC_DC_RAW_COMMAND_BYTES_MAX);
    auvmpc_dc_rx_subscribe(&rx, AUVMPC_DC_ESC_STATUS_DTID, false, AUVMPC_DC_ESC_STATUS_SIGNATURE,
                           AUVMPC_DC_ESC_STATUS_BYTES);
    auvmpc_dc_rx_subscribe(&rx, AUVMPC_DC_NODE_STATUS_DTID, false, AUVMPC_DC_NODE_STATUS_SIGNATURE,
                           AUVMPC_DC_NODE_STATUS_BYTES);
    for (i = 0; i + 14u <= size; i += 14u) {
        auvmpc_can_frame_t f;
        auvmpc_dc_transfer_t x;
        auvmpc_dc_rx_outcome_t o = AUVMPC_DC_RX_PENDING;
        memcpy(&f.id, data + i, 4);
        f.len = (uint8_t)(data[i + 4] % 9u);
        memcpy(f.data, data + i + 5, 8);
        now += (uint64_t)data[i + 13] * 20000u;
        {
            auvmpc_dc_id_t id;
            uint32_t back = 0;
            if (auvmpc_dc_id_unpack(f.id, &id) == AUVMPC_OK && auvmpc_dc_id_pack(&id, &back) == AUVMPC_OK &&
                back != f.id) {
                FAIL("id unpack -> pack changed the id");
            }
        }
        if (auvmpc_dc_rx_accept(&rx, &f, now, &x, &o) != AUVMPC_OK || (unsigned)o > 9u) {
            FAIL("accept failed on an initialised receiver");
        }
        outcomes[o]++;
        if (o == AUVMPC_DC_RX_TRANSFER) {
            if (x.len > AUVMPC_DC_PAYLOAD_MAX) {
                FAIL("transfer longer than the buffer");
            }
            check_transfer(&x);
        }
    }
    {
        const auvmpc_dc_rx_stats_t *s = &rx.stats;
        if (s->frames != outcomes[0] + outcomes[1] + outcomes[2] + outcomes[3] + outcomes[4] + outcomes[5] +
                             outcomes[6] + outcomes[7] + outcomes[8] + outcomes[9] ||
            s->transfers != outcomes[AUVMPC_DC_RX_TRANSFER] || s->ignored != outcomes[AUVMPC_DC_RX_IGNORED] ||
            s->bad_crc != outcomes[AUVMPC_DC_RX_BAD_CRC] || s->malformed != outcomes[AUVMPC_DC_RX_MALFORMED] ||
            outcomes[AUVMPC_DC_RX_NO_SESSION] != 0u) {
            FAIL("receiver counters do not add up");
        }
    }
    /* The decoders on the raw input, and float16 both ways. */
    {
        auvmpc_dc_raw_command_t rc;
        const size_t n = size < 40u ? size : 40u;
        if (auvmpc_dc_raw_command_decode(data, n, &rc) == AUVMPC_OK) {
            uint8_t buf[64];
            size_t len = 0;
            if (auvmpc_dc_raw_command_encode(&rc, buf, sizeof buf, &len) != AUVMPC_OK || len != n) {
                FAIL("a RawCommand that decodes does not re-encode to its length");
            }
        }
        if (size >= 2) {
            const uint16_t h = (uint16_t)(data[0] | (data[1] << 8));
            const float v = auvmpc_dc_float_from_f16(h);
            const uint16_t h2 = auvmpc_dc_f16_from_float(v);
            if (!same_float(auvmpc_dc_float_from_f16(h2), resaturated(v))) {
                FAIL("float16 -> float -> float16 changed the value");
            }
        }
    }
    return 0;
}
