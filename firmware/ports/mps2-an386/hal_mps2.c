/*
 * firmware/app/hal.h's storage on the mps2-an386 board: the parameter image
 * in the reserved storage area. The streams (UART0 MAVLink, UART1 SLCAN),
 * the clocks and the MAVLink peer are the shared ring HAL's over board.h
 * (firmware/ports/common/hal_uart.c).
 *
 * Storage: two 4 KiB pages, two copies of the image (hal.h's
 * AUVMPC_HAL_STORAGE_COPIES), each a header (magic, sequence number, length,
 * CRC-32 of the data) followed by the data. A save writes the page that does
 * not hold the newest valid image, data first and header last, checks it,
 * then the other page the same way: both copies hold the new image. A load
 * takes the valid page with the higher sequence number. An interrupted save
 * leaves a page whose CRC fails and the other one whole (old or new, never a
 * mix, as hal.h requires); a single corruption of a page (a flipped bit, a
 * torn write) leaves the other copy, so nothing stored is lost. A page whose
 * header is all 0x00 or all 0xFF is blank (never written, or invalidated by
 * a save in progress); any other invalid page counts as a bad copy.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "hal.h"
#include "board.h"

#define AUVMPC_HAL_PAGE 4096u
#define AUVMPC_HAL_MAGIC 0x50564D41u /* "AMVP" little-endian */

typedef struct {
    uint32_t magic;
    uint32_t seq;
    uint32_t len;
    uint32_t crc;
} auvmpc_hal_page_header_t;

#if AUVMPC_HAL_STORAGE_MAX + 16u > AUVMPC_HAL_PAGE || 2u * AUVMPC_HAL_PAGE > AUVMPC_BOARD_STORAGE_SIZE
#error "hal_mps2: the storage image does not fit two pages of the board's storage area"
#endif

static uint32_t auvmpc_hal_crc32_update(uint32_t crc, const uint8_t *p, size_t n)
{
    size_t i;
    unsigned k;
    for (i = 0u; i < n; ++i) {
        crc ^= p[i];
        for (k = 0u; k < 8u; ++k) {
            crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
        }
    }
    return crc;
}

/* CRC-32 of len bytes of a page's data, read from storage in chunks. */
static bool auvmpc_hal_page_crc(unsigned page, uint32_t len, uint32_t *crc_out)
{
    uint8_t chunk[64];
    uint32_t crc = 0xFFFFFFFFu;
    uint32_t done = 0u;
    while (done < len) {
        uint32_t n = (len - done < sizeof chunk) ? len - done : (uint32_t)sizeof chunk;
        if (auvmpc_board_storage_read(page * AUVMPC_HAL_PAGE + 16u + done, chunk, n) != AUVMPC_OK) {
            return false;
        }
        crc = auvmpc_hal_crc32_update(crc, chunk, n);
        done += n;
    }
    *crc_out = ~crc;
    return true;
}

/* Whether a page holds a valid image; its header in *h. */
static bool auvmpc_hal_page_valid(unsigned page, auvmpc_hal_page_header_t *h)
{
    uint32_t crc;
    if (auvmpc_board_storage_read(page * AUVMPC_HAL_PAGE, h, sizeof *h) != AUVMPC_OK) {
        return false;
    }
    if (h->magic != AUVMPC_HAL_MAGIC || h->len > AUVMPC_HAL_STORAGE_MAX) {
        return false;
    }
    return auvmpc_hal_page_crc(page, h->len, &crc) && crc == h->crc;
}

static auvmpc_hal_storage_info_t auvmpc_hal_info = { 0u, 0u, true, true, "" };

/* Whether a header is blank: all 0x00 (invalidated) or all 0xFF (erased). */
static bool auvmpc_hal_blank(const auvmpc_hal_page_header_t *h)
{
    const bool zero = h->magic == 0u && h->seq == 0u && h->len == 0u && h->crc == 0u;
    const bool ones = h->magic == 0xFFFFFFFFu && h->seq == 0xFFFFFFFFu && h->len == 0xFFFFFFFFu && h->crc == 0xFFFFFFFFu;
    return zero || ones;
}

/* The page with the newest valid image, or -1; counts the copies in auvmpc_hal_info. */
static int auvmpc_hal_newest(auvmpc_hal_page_header_t *h)
{
    auvmpc_hal_page_header_t h0 = { 0u, 0u, 0u, 0u };
    auvmpc_hal_page_header_t h1 = { 0u, 0u, 0u, 0u };
    bool v0 = auvmpc_hal_page_valid(0u, &h0);
    bool v1 = auvmpc_hal_page_valid(1u, &h1);
    const bool b0 = !v0 && auvmpc_hal_blank(&h0);
    const bool b1 = !v1 && auvmpc_hal_blank(&h1);
    auvmpc_hal_info.copies_valid = (uint8_t)((v0 ? 1u : 0u) + (v1 ? 1u : 0u));
    /* Once a copy exists, both are expected (a save writes both). */
    auvmpc_hal_info.copies_bad = (uint8_t)((!v0 && !b0 ? 1u : 0u) + (!v1 && !b1 ? 1u : 0u));
    if (auvmpc_hal_info.copies_valid == 1u) {
        auvmpc_hal_info.copies_bad = 1u;
    }
    auvmpc_hal_info.reason = "";
    if (auvmpc_hal_info.copies_bad > 0u) {
        auvmpc_hal_info.reason = !v0 ? "board storage page 0: copy corrupt (CRC, length or magic)"
                                     : "board storage page 1: copy corrupt (CRC, length or magic)";
    }
    if (v0 && (!v1 || (int32_t)(h0.seq - h1.seq) > 0)) {
        *h = h0;
        return 0;
    }
    if (v1) {
        *h = h1;
        return 1;
    }
    return -1;
}

bool auvmpc_hal_storage_load(uint8_t *buf, size_t cap, size_t *len)
{
    auvmpc_hal_page_header_t h;
    int page;
    if (buf == NULL || len == NULL) {
        return false;
    }
    page = auvmpc_hal_newest(&h);
    if (page < 0 || h.len > cap) {
        return false;
    }
    if (auvmpc_board_storage_read((size_t)page * AUVMPC_HAL_PAGE + 16u, buf, h.len) != AUVMPC_OK) {
        return false;
    }
    *len = h.len;
    return true;
}

bool auvmpc_hal_storage_save(const uint8_t *buf, size_t len)
{
    auvmpc_hal_page_header_t newest;
    auvmpc_hal_page_header_t h;
    static const auvmpc_hal_page_header_t blank = { 0u, 0u, 0u, 0u };
    int current;
    unsigned target;
    unsigned k;

    if ((buf == NULL && len > 0u) || len > AUVMPC_HAL_STORAGE_MAX) {
        return false;
    }
    current = auvmpc_hal_newest(&newest);
    target = (current == 0) ? 1u : 0u;
    h.magic = AUVMPC_HAL_MAGIC;
    h.seq = (current < 0) ? 1u : newest.seq + 1u;
    h.len = (uint32_t)len;
    h.crc = ~auvmpc_hal_crc32_update(0xFFFFFFFFu, buf, len);
    for (k = 0u; k < AUVMPC_HAL_STORAGE_COPIES; ++k) {
        /* Invalidate, write the data, commit with the header, check; the
         * newest page last, only once the other one is whole. */
        const unsigned page = (k == 0u) ? target : 1u - target;
        auvmpc_hal_page_header_t back;
        if (auvmpc_board_storage_write(page * AUVMPC_HAL_PAGE, &blank, sizeof blank) != AUVMPC_OK ||
            auvmpc_board_storage_write(page * AUVMPC_HAL_PAGE + 16u, buf, len) != AUVMPC_OK ||
            auvmpc_board_storage_write(page * AUVMPC_HAL_PAGE, &h, sizeof h) != AUVMPC_OK ||
            !auvmpc_hal_page_valid(page, &back)) {
            auvmpc_hal_info.writable = false;
            auvmpc_hal_info.reason = "board storage: write failed or did not read back";
            return false;
        }
    }
    auvmpc_hal_info.writable = true;
    auvmpc_hal_info.copies_valid = (uint8_t)AUVMPC_HAL_STORAGE_COPIES;
    auvmpc_hal_info.copies_bad = 0u;
    auvmpc_hal_info.reason = "";
    return true;
}

void auvmpc_hal_storage_info(auvmpc_hal_storage_info_t *out)
{
    *out = auvmpc_hal_info;
}
