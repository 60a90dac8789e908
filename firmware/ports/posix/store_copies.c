/* See store_copies.h. */
#include "store_copies.h"

#include <string.h>

uint32_t store_crc32(uint32_t crc, const uint8_t *p, size_t n)
{
    size_t i;
    unsigned k;
    crc = ~crc;
    for (i = 0; i < n; ++i) {
        crc ^= p[i];
        for (k = 0; k < 8u; ++k) {
            crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
        }
    }
    return ~crc;
}

static void put32(uint8_t *b, uint32_t v)
{
    b[0] = (uint8_t)v;
    b[1] = (uint8_t)(v >> 8);
    b[2] = (uint8_t)(v >> 16);
    b[3] = (uint8_t)(v >> 24);
}

static uint32_t get32(const uint8_t *b)
{
    return (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
}

size_t store_copy_encode(uint8_t *out, uint32_t seq, const uint8_t *img, size_t len)
{
    uint32_t crc;
    put32(out, STORE_COPY_MAGIC);
    put32(out + 4, seq);
    put32(out + 8, (uint32_t)len);
    memcpy(out + STORE_COPY_HDR, img, len);
    crc = store_crc32(0u, out + 4, 8u);
    crc = store_crc32(crc, img, len);
    put32(out + 12, crc);
    return STORE_COPY_HDR + len;
}

bool store_copy_check(const uint8_t *b, size_t n, uint32_t *seq, size_t *len)
{
    uint32_t l, crc;
    if (n < STORE_COPY_HDR || get32(b) != STORE_COPY_MAGIC) {
        return false;
    }
    l = get32(b + 8);
    if (l > AUVMPC_HAL_STORAGE_MAX || n != STORE_COPY_HDR + (size_t)l) {
        return false; /* truncated, or bytes after the image */
    }
    crc = store_crc32(0u, b + 4, 8u);
    crc = store_crc32(crc, b + STORE_COPY_HDR, l);
    if (crc != get32(b + 12)) {
        return false;
    }
    *seq = get32(b + 4);
    *len = l;
    return true;
}

void store_copies_pick(const store_file_t files[AUVMPC_HAL_STORAGE_COPIES], store_pick_t *out)
{
    unsigned k;
    bool any = false;
    memset(out, 0, sizeof *out);
    out->copy = -1;
    for (k = 0; k < AUVMPC_HAL_STORAGE_COPIES; ++k) {
        any = any || files[k].present || files[k].unreadable;
    }
    if (!any) {
        return; /* nothing stored yet */
    }
    for (k = 0; k < AUVMPC_HAL_STORAGE_COPIES; ++k) {
        uint32_t seq = 0;
        size_t len = 0;
        if (files[k].present && store_copy_check(files[k].bytes, files[k].n, &seq, &len)) {
            out->valid++;
            if (out->copy < 0 || (int32_t)(seq - out->seq) > 0) {
                out->copy = (int)k;
                out->seq = seq;
                out->off = STORE_COPY_HDR;
                out->len = len;
            }
        } else {
            out->bad++;
        }
    }
    /* The format before copies: one file holding the bare image, no second file. */
    if (out->valid == 0u && files[0].present && files[0].n >= 4u && files[0].n <= AUVMPC_HAL_STORAGE_MAX &&
        get32(files[0].bytes) == STORE_LEGACY_MAGIC && !files[1].present && !files[1].unreadable) {
        out->copy = 0;
        out->off = 0;
        out->len = files[0].n;
        out->seq = 0;
        out->valid = 1;
        out->bad = 0;
        out->legacy = true;
    }
}
