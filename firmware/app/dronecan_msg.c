/* DroneCAN message codecs (see dronecan.h and docs/dronecan.md): DSDL bit
 * packing, float16, uavcan.equipment.esc.RawCommand and esc.Status,
 * uavcan.protocol.NodeStatus and GetNodeInfo, and publishing RawCommand and
 * NodeStatus through the transport (dronecan.c). */
#include "dronecan.h"

#include <string.h>

/* ------------------------------------------------------ bit packing */

/* Write the low bitlen bits of value at bit offset off: bytes of the value
 * least significant first, each byte's bits most significant first, the
 * last (partial) byte holding the top bits. buf must be zeroed beforehand. */
static void put_bits(uint8_t *buf, size_t off, uint64_t value, unsigned bitlen)
{
    unsigned done = 0;
    while (done < bitlen) {
        const unsigned n = bitlen - done > 8u ? 8u : bitlen - done;
        const unsigned sh = (unsigned)(off & 7u);
        /* the chunk's n bits, most significant first, from bit sh of byte
         * off / 8 on: a 16-bit window over that byte and the next */
        const unsigned w = (unsigned)((value >> done) & ((1u << n) - 1u)) << (16u - n - sh);
        buf[off >> 3] = (uint8_t)(buf[off >> 3] | (w >> 8));
        if (sh + n > 8u) {
            buf[(off >> 3) + 1u] = (uint8_t)(buf[(off >> 3) + 1u] | (w & 0xFFu));
        }
        off += n;
        done += n;
    }
}

/* The low bitlen bits put_bits wrote at bit offset off. */
static uint64_t get_bits(const uint8_t *buf, size_t off, unsigned bitlen)
{
    uint64_t value = 0;
    unsigned done = 0;
    while (done < bitlen) {
        const unsigned n = bitlen - done > 8u ? 8u : bitlen - done;
        const unsigned sh = (unsigned)(off & 7u);
        unsigned w = (unsigned)buf[off >> 3] << 8;
        if (sh + n > 8u) {
            w |= buf[(off >> 3) + 1u]; /* the next byte only when the chunk reaches it */
        }
        value |= (uint64_t)((w >> (16u - n - sh)) & ((1u << n) - 1u)) << done;
        off += n;
        done += n;
    }
    return value;
}

static int64_t sign_extend(uint64_t v, unsigned bitlen)
{
    uint64_t sign = (uint64_t)1 << (bitlen - 1u);
    return (int64_t)((v ^ sign)) - (int64_t)sign;
}

static int64_t clamp_i64(int64_t v, int64_t lo, int64_t hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

/* ------------------------------------------------------------ float16 */

static uint32_t float_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

static float bits_float(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

uint16_t auvmpc_dc_f16_from_float(float value)
{
    uint32_t u, sign, out;
    /* DSDL saturated cast: finite range of float16 */
    if (value > 65504.0f) {
        value = 65504.0f;
    } else if (value < -65504.0f) {
        value = -65504.0f;
    }
    u = float_bits(value);
    sign = u & 0x80000000u;
    u ^= sign;
    if (u >= 0x7F800000u) {
        out = u > 0x7F800000u ? 0x7FFFu : 0x7C00u;
    } else {
        /* drop the bits below the rounding bit, rebias the exponent by a
         * multiplication (which also denormalizes), then round half up */
        float scaled = bits_float(u & ~0xFFFu) * bits_float(15u << 23);
        u = float_bits(scaled) + 0x1000u;
        if (u > (31u << 23)) {
            u = 31u << 23;
        }
        out = (u >> 13) & 0xFFFFu;
    }
    return (uint16_t)(out | (sign >> 16));
}

float auvmpc_dc_float_from_f16(uint16_t half)
{
    uint32_t sign = ((uint32_t)half & 0x8000u) << 16;
    uint32_t exponent = ((uint32_t)half >> 10) & 0x1Fu;
    uint32_t mantissa = (uint32_t)half & 0x3FFu;
    float magnitude;
    if (exponent == 0u) {
        magnitude = (float)mantissa * bits_float(103u << 23); /* m * 2^-24, exact */
    } else if (exponent == 31u) {
        magnitude = bits_float(0x7F800000u | (mantissa << 13)); /* Inf or NaN */
    } else {
        magnitude = bits_float(((exponent + 112u) << 23) | (mantissa << 13));
    }
    return bits_float(float_bits(magnitude) | sign);
}

/* ------------------------------------------------------------ codecs */

auvmpc_err_t auvmpc_dc_raw_command_encode(const auvmpc_dc_raw_command_t *msg, uint8_t *buf, size_t cap,
                                          size_t *len)
{
    size_t bytes;
    unsigned i;
    if (len == NULL) {
        return AUVMPC_ERR_NULL;
    }
    *len = 0;
    if (msg == NULL || buf == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (msg->n > AUVMPC_DC_RAW_COMMAND_CMD_MAX) {
        return AUVMPC_ERR_DIMENSION;
    }
    bytes = ((size_t)msg->n * 14u + 7u) / 8u;
    if (bytes > cap) {
        return AUVMPC_ERR_DIMENSION;
    }
    memset(buf, 0, bytes);
    for (i = 0; i < msg->n; ++i) {
        int64_t c = clamp_i64(msg->cmd[i], -8192, 8191);
        put_bits(buf, (size_t)i * 14u, (uint64_t)c, 14u);
    }
    *len = bytes;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_dc_raw_command_decode(const uint8_t *buf, size_t len, auvmpc_dc_raw_command_t *msg)
{
    size_t n, i;
    if (msg == NULL) {
        return AUVMPC_ERR_NULL;
    }
    msg->n = 0;
    if (buf == NULL && len > 0u) {
        return AUVMPC_ERR_NULL;
    }
    if (len > (size_t)AUVMPC_DC_RAW_COMMAND_BYTES_MAX) {
        return AUVMPC_ERR_DIMENSION;
    }
    n = len * 8u / 14u;
    if (len * 8u - n * 14u >= 8u || n > (size_t)AUVMPC_DC_RAW_COMMAND_CMD_MAX) {
        return AUVMPC_ERR_DIMENSION;
    }
    for (i = 0; i < n; ++i) {
        msg->cmd[i] = (int16_t)sign_extend(get_bits(buf, i * 14u, 14u), 14u);
    }
    msg->n = (uint8_t)n;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_dc_esc_status_encode(const auvmpc_dc_esc_status_t *msg, uint8_t *buf, size_t cap, size_t *len)
{
    int64_t rpm;
    if (len == NULL) {
        return AUVMPC_ERR_NULL;
    }
    *len = 0;
    if (msg == NULL || buf == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (cap < (size_t)AUVMPC_DC_ESC_STATUS_BYTES) {
        return AUVMPC_ERR_DIMENSION;
    }
    memset(buf, 0, AUVMPC_DC_ESC_STATUS_BYTES);
    rpm = clamp_i64(msg->rpm, -131072, 131071);
    put_bits(buf, 0, msg->error_count, 32u);
    put_bits(buf, 32, auvmpc_dc_f16_from_float(msg->voltage), 16u);
    put_bits(buf, 48, auvmpc_dc_f16_from_float(msg->current), 16u);
    put_bits(buf, 64, auvmpc_dc_f16_from_float(msg->temperature), 16u);
    put_bits(buf, 80, (uint64_t)rpm, 18u);
    put_bits(buf, 98, msg->power_rating_pct > 127u ? 127u : msg->power_rating_pct, 7u);
    put_bits(buf, 105, msg->esc_index > 31u ? 31u : msg->esc_index, 5u);
    *len = AUVMPC_DC_ESC_STATUS_BYTES;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_dc_esc_status_decode(const uint8_t *buf, size_t len, auvmpc_dc_esc_status_t *msg)
{
    if (msg == NULL) {
        return AUVMPC_ERR_NULL;
    }
    memset(msg, 0, sizeof *msg);
    if (buf == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (len != (size_t)AUVMPC_DC_ESC_STATUS_BYTES) {
        return AUVMPC_ERR_DIMENSION;
    }
    msg->error_count = (uint32_t)get_bits(buf, 0, 32u);
    msg->voltage = auvmpc_dc_float_from_f16((uint16_t)get_bits(buf, 32, 16u));
    msg->current = auvmpc_dc_float_from_f16((uint16_t)get_bits(buf, 48, 16u));
    msg->temperature = auvmpc_dc_float_from_f16((uint16_t)get_bits(buf, 64, 16u));
    msg->rpm = (int32_t)sign_extend(get_bits(buf, 80, 18u), 18u);
    msg->power_rating_pct = (uint8_t)get_bits(buf, 98, 7u);
    msg->esc_index = (uint8_t)get_bits(buf, 105, 5u);
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_dc_node_status_encode(const auvmpc_dc_node_status_t *msg, uint8_t *buf, size_t cap,
                                          size_t *len)
{
    if (len == NULL) {
        return AUVMPC_ERR_NULL;
    }
    *len = 0;
    if (msg == NULL || buf == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (cap < (size_t)AUVMPC_DC_NODE_STATUS_BYTES) {
        return AUVMPC_ERR_DIMENSION;
    }
    memset(buf, 0, AUVMPC_DC_NODE_STATUS_BYTES);
    put_bits(buf, 0, msg->uptime_sec, 32u);
    put_bits(buf, 32, msg->health > 3u ? 3u : msg->health, 2u);
    put_bits(buf, 34, msg->mode > 7u ? 7u : msg->mode, 3u);
    put_bits(buf, 37, msg->sub_mode > 7u ? 7u : msg->sub_mode, 3u);
    put_bits(buf, 40, msg->vendor_specific_status_code, 16u);
    *len = AUVMPC_DC_NODE_STATUS_BYTES;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_dc_node_status_decode(const uint8_t *buf, size_t len, auvmpc_dc_node_status_t *msg)
{
    if (msg == NULL) {
        return AUVMPC_ERR_NULL;
    }
    memset(msg, 0, sizeof *msg);
    if (buf == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (len != (size_t)AUVMPC_DC_NODE_STATUS_BYTES) {
        return AUVMPC_ERR_DIMENSION;
    }
    msg->uptime_sec = (uint32_t)get_bits(buf, 0, 32u);
    msg->health = (uint8_t)get_bits(buf, 32, 2u);
    msg->mode = (uint8_t)get_bits(buf, 34, 3u);
    msg->sub_mode = (uint8_t)get_bits(buf, 37, 3u);
    msg->vendor_specific_status_code = (uint16_t)get_bits(buf, 40, 16u);
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_dc_publish_raw_command(auvmpc_dc_tx_t *tx, const int16_t *cmd, size_t n, uint8_t priority,
                                           auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX], size_t *n_frames)
{
    auvmpc_dc_raw_command_t msg;
    uint8_t buf[AUVMPC_DC_RAW_COMMAND_BYTES_MAX];
    size_t len, i;
    auvmpc_err_t err;
    if (n_frames == NULL) {
        return AUVMPC_ERR_NULL;
    }
    *n_frames = 0;
    if (cmd == NULL && n > 0u) {
        return AUVMPC_ERR_NULL;
    }
    if (n > (size_t)AUVMPC_DC_RAW_COMMAND_CMD_MAX) {
        return AUVMPC_ERR_DIMENSION;
    }
    msg.n = (uint8_t)n;
    for (i = 0; i < n; ++i) {
        msg.cmd[i] = cmd[i];
    }
    err = auvmpc_dc_raw_command_encode(&msg, buf, sizeof buf, &len);
    if (err != AUVMPC_OK) {
        return err;
    }
    return auvmpc_dc_tx_publish(tx, AUVMPC_DC_RAW_COMMAND_DTID, AUVMPC_DC_RAW_COMMAND_SIGNATURE, priority, buf, len,
                                frames, n_frames);
}

auvmpc_err_t auvmpc_dc_publish_node_status(auvmpc_dc_tx_t *tx, const auvmpc_dc_node_status_t *status,
                                           uint8_t priority, auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX],
                                           size_t *n_frames)
{
    uint8_t buf[AUVMPC_DC_NODE_STATUS_BYTES];
    size_t len;
    auvmpc_err_t err;
    if (n_frames == NULL) {
        return AUVMPC_ERR_NULL;
    }
    *n_frames = 0;
    err = auvmpc_dc_node_status_encode(status, buf, sizeof buf, &len);
    if (err != AUVMPC_OK) {
        return err;
    }
    return auvmpc_dc_tx_publish(tx, AUVMPC_DC_NODE_STATUS_DTID, AUVMPC_DC_NODE_STATUS_SIGNATURE, priority, buf, len,
                                frames, n_frames);
}

auvmpc_err_t auvmpc_dc_node_info_encode(const auvmpc_dc_node_info_t *msg, uint8_t *buf, size_t cap, size_t *len)
{
    size_t name_len = 0;
    size_t need;
    size_t n = 0;
    size_t st_len = 0;
    if (msg == NULL || buf == NULL || len == NULL || msg->name == NULL) {
        return AUVMPC_ERR_NULL;
    }
    *len = 0;
    while (name_len <= AUVMPC_DC_NODE_NAME_MAX && msg->name[name_len] != '\0') {
        ++name_len;
    }
    need = AUVMPC_DC_NODE_STATUS_BYTES + 15u + 19u + name_len;
    if (name_len == 0u || name_len > AUVMPC_DC_NODE_NAME_MAX || cap < need) {
        return AUVMPC_ERR_DIMENSION;
    }
    if (auvmpc_dc_node_status_encode(&msg->status, buf, cap, &st_len) != AUVMPC_OK) {
        return AUVMPC_ERR_DIMENSION;
    }
    n = st_len;
    /* SoftwareVersion: major, minor, optional_field_flags = 0, vcs_commit u32, image_crc u64 */
    buf[n++] = msg->sw_major;
    buf[n++] = msg->sw_minor;
    memset(buf + n, 0, 13u);
    n += 13u;
    /* HardwareVersion: major, minor, unique_id[16], certificate_of_authenticity (length 0) */
    buf[n++] = msg->hw_major;
    buf[n++] = msg->hw_minor;
    memcpy(buf + n, msg->unique_id, 16u);
    n += 16u;
    buf[n++] = 0u;
    /* name: the last field, a tail array (no length) */
    memcpy(buf + n, msg->name, name_len);
    n += name_len;
    *len = n;
    return AUVMPC_OK;
}
