/*
 * firmware/app/hal.h's streams, clocks and MAVLink peers on a
 * microcontroller board, over its board.h: each hal.h stream is the board's
 * UART of the same number (MAVLink, CAN/SLCAN; the board's interrupt-driven
 * rings), the clock is the board's SysTick clock, the cost clock its cycle
 * count (when built with AUVMPC_HAL_COST_CLOCK_HZ, as mk/board.mk does with
 * the port.mk's CLOCK_HZ). A UART has one peer: auvmpc_hal_mav_peer() is 0
 * and writes to a peer are writes to the stream. The board's storage is in
 * its own hal_<board>.c.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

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
#error "hal_uart: AUVMPC_HAL_COST_CLOCK_HZ must be the board's cycle clock (AUVMPC_BOARD_CYCLE_HZ)"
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

uint8_t auvmpc_hal_mav_peer(void)
{
    return 0u;
}

bool auvmpc_hal_mav_write_to(uint8_t peer, const uint8_t *buf, size_t len)
{
    (void)peer; /* one peer on a UART */
    return auvmpc_hal_write(AUVMPC_HAL_STREAM_MAVLINK, buf, len);
}

size_t auvmpc_hal_mav_write_space_to(uint8_t peer)
{
    (void)peer;
    return auvmpc_hal_write_space(AUVMPC_HAL_STREAM_MAVLINK);
}
