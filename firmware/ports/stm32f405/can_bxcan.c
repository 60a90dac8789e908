/*
 * hal.h's CAN frame seam on CAN1 of the STM32F405: the board variant
 * stm32f405-can (firmware/ports/stm32f405-can/port.mk) links this file and
 * the bxCAN driver (firmware/drivers/stm32/bxcan.c) instead of the SLCAN
 * implementation (firmware/app/can_slcan.c). Each seam call is one driver
 * call; the driver is polled from the main loop (auvmpc_board_can_poll, the
 * board's auvmpc_port_poll hook). QEMU models no CAN: this variant runs on
 * the part only; the driver is tested on the host against a register model
 * (docs/firmware-stm32-drivers.md).
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "board.h"
#include "bxcan.h"
#include "hal.h"
#include "stm32f405_regs.h"

static auvmpc_bxcan_t auvmpc_can1;
static auvmpc_bxcan_filter_t auvmpc_can1_filters[AUVMPC_BXCAN_DRONECAN_FILTERS];

/* PB8 CAN1_RX, PB9 CAN1_TX: alternate function 9 (RM0090 / datasheet table 9). */
static void auvmpc_can1_pins(void)
{
    AUVMPC_RCC_AHB1ENR |= AUVMPC_RCC_AHB1ENR_GPIOB;
    AUVMPC_RCC_APB1ENR |= AUVMPC_RCC_APB1ENR_CAN1;
    AUVMPC_GPIO_MODER(AUVMPC_GPIOB_BASE) = (AUVMPC_GPIO_MODER(AUVMPC_GPIOB_BASE) & ~((3u << 16) | (3u << 18))) |
                                           (2u << 16) | (2u << 18);
    AUVMPC_GPIO_AFRH(AUVMPC_GPIOB_BASE) = (AUVMPC_GPIO_AFRH(AUVMPC_GPIOB_BASE) & ~((0xFu << 0) | (0xFu << 4))) |
                                          (9u << 0) | (9u << 4);
}

bool auvmpc_board_can_start(uint8_t node_id)
{
    auvmpc_bxcan_config_t cfg;
    if (auvmpc_board_hse_failed()) {
        return false;
    }
    auvmpc_can1_pins();
    auvmpc_bxcan_dronecan_filters(node_id, auvmpc_can1_filters);
    cfg.regs = (volatile auvmpc_bxcan_regs_t *)(uintptr_t)AUVMPC_CAN1_BASE;
    cfg.filter_regs = NULL;
    cfg.first_bank = 0u;
    cfg.can2_start_bank = 14u;
    cfg.clock_hz = AUVMPC_BOARD_APB1_HZ;
    cfg.bitrate = 1000000u;
    cfg.wait_max = 100000u;
    cfg.loopback = false;
    cfg.silent = false;
    cfg.filters = auvmpc_can1_filters;
    cfg.n_filters = (uint8_t)AUVMPC_BXCAN_DRONECAN_FILTERS;
    cfg.hook = NULL;
    cfg.hook_ctx = NULL;
    return auvmpc_bxcan_init(&auvmpc_can1, &cfg) == AUVMPC_BXCAN_OK;
}

void auvmpc_board_can_poll(void)
{
    auvmpc_bxcan_poll(&auvmpc_can1);
}

bool auvmpc_hal_can_send(const auvmpc_can_frame_t *frame)
{
    return auvmpc_bxcan_send(&auvmpc_can1, frame);
}

bool auvmpc_hal_can_receive(auvmpc_can_frame_t *frame)
{
    return auvmpc_bxcan_receive(&auvmpc_can1, frame, NULL);
}

size_t auvmpc_hal_can_tx_free(void)
{
    return auvmpc_bxcan_tx_free(&auvmpc_can1);
}

auvmpc_can_state_t auvmpc_hal_can_state(void)
{
    return auvmpc_bxcan_state(&auvmpc_can1);
}
