/*
 * MAVLink 2 frames for the fuzz harnesses: split a byte string into frames,
 * and write a frame with a valid CRC for any message id the dialect knows
 * (the custom mutator keeps frames valid so that the fuzzer reaches the
 * handlers instead of the CRC check). Needs app_harness.h (the mavgen C code).
 */
#ifndef AUVMPC_MAVLINK_FRAMES_H
#define AUVMPC_MAVLINK_FRAMES_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define MF_HDR 10u
#define MF_MAX_FRAMES 64

typedef struct {
    uint32_t msgid;
    uint8_t seq, sysid, compid;
    uint8_t len;
    uint8_t payload[255];
} mf_frame_t;

/* Every complete unsigned or signed MAVLink 2 frame in data (garbage between is skipped). */
static size_t mf_split(const uint8_t *data, size_t size, mf_frame_t *frames, size_t max)
{
    size_t i = 0, n = 0;
    while (i + MF_HDR + 2u <= size && n < max) {
        size_t total;
        if (data[i] != 0xFDu) {
            ++i;
            continue;
        }
        total = MF_HDR + data[i + 1] + 2u + ((data[i + 2] & 1u) ? 13u : 0u);
        if (i + total > size) {
            break;
        }
        frames[n].len = data[i + 1];
        frames[n].seq = data[i + 4];
        frames[n].sysid = data[i + 5];
        frames[n].compid = data[i + 6];
        frames[n].msgid = (uint32_t)data[i + 7] | ((uint32_t)data[i + 8] << 8) | ((uint32_t)data[i + 9] << 16);
        memcpy(frames[n].payload, data + i + MF_HDR, frames[n].len);
        ++n;
        i += total;
    }
    return n;
}

/* An unsigned frame with the right CRC (the id's CRC extra; 0 for unknown ids). Returns its size. */
static size_t mf_write(const mf_frame_t *f, uint8_t *out, size_t cap)
{
    const mavlink_msg_entry_t *e = mavlink_get_msg_entry(f->msgid);
    const size_t total = MF_HDR + f->len + 2u;
    uint16_t crc;
    if (cap < total) {
        return 0;
    }
    out[0] = 0xFDu;
    out[1] = f->len;
    out[2] = 0;
    out[3] = 0;
    out[4] = f->seq;
    out[5] = f->sysid;
    out[6] = f->compid;
    out[7] = (uint8_t)(f->msgid & 0xFFu);
    out[8] = (uint8_t)((f->msgid >> 8) & 0xFFu);
    out[9] = (uint8_t)((f->msgid >> 16) & 0xFFu);
    memcpy(out + MF_HDR, f->payload, f->len);
    crc_init(&crc);
    crc_accumulate_buffer(&crc, (const char *)out + 1, (uint16_t)(MF_HDR - 1u + f->len));
    crc_accumulate(e != NULL ? e->crc_extra : 0u, &crc);
    out[MF_HDR + f->len] = (uint8_t)(crc & 0xFFu);
    out[MF_HDR + f->len + 1u] = (uint8_t)(crc >> 8);
    return total;
}

#endif
