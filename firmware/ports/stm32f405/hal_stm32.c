/*
 * firmware/app/hal.h on the stm32f405 board: streams on USART1 (MAVLink) and
 * USART2 (SLCAN: the CAN frame seam is firmware/app/can_slcan.c on top of
 * it), the SysTick clock, the cost clock (core cycles at 168 MHz, when built
 * with AUVMPC_HAL_COST_CLOCK_HZ as the board's port.mk does), and storage.
 *
 * STORAGE STUB (RAM ONLY): the parameter image is kept in a static buffer,
 * so a save holds until the next reset and a power cycle loses it. The
 * flash-sector store (firmware/drivers/stm32/flash_store.[ch], two sectors
 * used alternately) replaces the two storage functions below when it lands;
 * docs/firmware-stm32.md says what is missing meanwhile. Under QEMU the
 * flash is ROM anyway.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>
#include <string.h>

#include "hal.h"
#include "board.h"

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
#error "hal_stm32: AUVMPC_HAL_COST_CLOCK_HZ must be the board's cycle clock (AUVMPC_BOARD_CYCLE_HZ)"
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

/* ---- RAM-only storage stub (see the file comment) ---- */
static uint8_t auvmpc_stub_image[AUVMPC_HAL_STORAGE_MAX];
static size_t auvmpc_stub_len;
static bool auvmpc_stub_valid;

bool auvmpc_hal_storage_load(uint8_t *buf, size_t cap, size_t *len)
{
    if (buf == NULL || len == NULL || !auvmpc_stub_valid || auvmpc_stub_len > cap) {
        return false;
    }
    memcpy(buf, auvmpc_stub_image, auvmpc_stub_len);
    *len = auvmpc_stub_len;
    return true;
}

bool auvmpc_hal_storage_save(const uint8_t *buf, size_t len)
{
    if ((buf == NULL && len > 0u) || len > AUVMPC_HAL_STORAGE_MAX) {
        return false;
    }
    if (len > 0u) {
        memcpy(auvmpc_stub_image, buf, len);
    }
    auvmpc_stub_len = len;
    auvmpc_stub_valid = true;
    return true;
}
