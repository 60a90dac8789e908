/*
 * firmware/app/hal.h on the mps2-an386 board: streams on UART0 (MAVLink) and
 * UART1 (SLCAN), the SysTick clock, the cost clock (SysTick cycles at 25 MHz,
 * when built with AUVMPC_HAL_COST_CLOCK_HZ, as mk/m4.mk does), and the
 * parameter image in the reserved storage area.
 *
 * Storage: two 4 KiB pages, each a header (magic, sequence number, length,
 * CRC-32 of the data) followed by the data. A save writes the page that does
 * not hold the newest valid image, data first and header last; a load takes
 * the valid page with the higher sequence number. An interrupted save leaves
 * a page whose CRC fails, so the previous image survives: old or new, never
 * a mix, as hal.h requires.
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

/* The page with the newest valid image, or -1. */
static int auvmpc_hal_newest(auvmpc_hal_page_header_t *h)
{
    auvmpc_hal_page_header_t h0;
    auvmpc_hal_page_header_t h1;
    bool v0 = auvmpc_hal_page_valid(0u, &h0);
    bool v1 = auvmpc_hal_page_valid(1u, &h1);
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

size_t auvmpc_hal_read(auvmpc_hal_stream_t stream, uint8_t *buf, size_t cap)
{
    if ((unsigned)stream >= (unsigned)AUVMPC_HAL_STREAM_COUNT) {
        return 0u;
    }
    return auvmpc_board_uart_read((auvmpc_board_uart_t)stream, buf, cap);
}

bool auvmpc_hal_write(auvmpc_hal_stream_t stream, const uint8_t *buf, size_t len)
{
    if ((unsigned)stream >= (unsigned)AUVMPC_HAL_STREAM_COUNT) {
        return false;
    }
    return auvmpc_board_uart_write_all((auvmpc_board_uart_t)stream, buf, len);
}

size_t auvmpc_hal_write_space(auvmpc_hal_stream_t stream)
{
    if ((unsigned)stream >= (unsigned)AUVMPC_HAL_STREAM_COUNT) {
        return 0u;
    }
    return auvmpc_board_uart_tx_free((auvmpc_board_uart_t)stream);
}

uint64_t auvmpc_hal_time_us(void)
{
    return auvmpc_board_time_us();
}

#ifdef AUVMPC_HAL_COST_CLOCK_HZ
#if AUVMPC_HAL_COST_CLOCK_HZ != AUVMPC_BOARD_CYCLE_HZ
#error "hal_mps2: AUVMPC_HAL_COST_CLOCK_HZ must be the board's cycle clock (AUVMPC_BOARD_CYCLE_HZ)"
#endif
uint64_t auvmpc_hal_cost_ticks(void)
{
    return auvmpc_board_cycles();
}

uint32_t auvmpc_hal_stack_used(void)
{
    return (uint32_t)auvmpc_board_stack_used();
}
#endif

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

    if ((buf == NULL && len > 0u) || len > AUVMPC_HAL_STORAGE_MAX) {
        return false;
    }
    current = auvmpc_hal_newest(&newest);
    target = (current == 0) ? 1u : 0u;
    h.magic = AUVMPC_HAL_MAGIC;
    h.seq = (current < 0) ? 1u : newest.seq + 1u;
    h.len = (uint32_t)len;
    h.crc = ~auvmpc_hal_crc32_update(0xFFFFFFFFu, buf, len);
    /* Invalidate, write the data, then commit with the header. */
    if (auvmpc_board_storage_write(target * AUVMPC_HAL_PAGE, &blank, sizeof blank) != AUVMPC_OK ||
        auvmpc_board_storage_write(target * AUVMPC_HAL_PAGE + 16u, buf, len) != AUVMPC_OK ||
        auvmpc_board_storage_write(target * AUVMPC_HAL_PAGE, &h, sizeof h) != AUVMPC_OK) {
        return false;
    }
    return auvmpc_hal_page_valid(target, &h);
}
