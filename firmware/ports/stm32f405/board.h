/**
 * @file board.h
 * @brief Board support for an STM32F405 thruster controller (168 MHz
 *        Cortex-M4F, 1 MiB flash, 128 KiB SRAM + 64 KiB CCM), as flashed to
 *        a real board and as QEMU's `netduinoplus2` machine runs it.
 *
 * Streams: USART1 carries MAVLink, USART2 SLCAN (the thruster link through
 * the SLCAN implementation of hal.h's CAN frame seam), USART3 is the
 * console (fault reports go to USART1 too). All three are interrupt driven
 * with a ring buffer each way; no call blocks. QEMU maps its first three
 * `-serial` options to USART1, USART2, USART3 in that order.
 *
 * Clock: 168 MHz from an 8 MHz HSE through the PLL (M 8, N 336, P 2, Q 7),
 * AHB 168 MHz, APB1 42 MHz, APB2 84 MHz, five flash wait states. QEMU models
 * no RCC (its registers read 0) and runs the core at a fixed 168 MHz: the
 * clock set-up detects that (a real part always reads HSIRDY set at reset)
 * and skips the waits that would never end; auvmpc_board_emulated() says so.
 *
 * Time: SysTick on the core clock with a 1 ms period, extended to 64 bits by
 * counting its interrupts. Under `qemu-system-arm -icount shift=0` one
 * instruction is one nanosecond, so one cycle of this clock is 1000/168
 * instructions (docs/firmware-stm32.md).
 *
 * Memory: everything is static; no function allocates.
 * Concurrency: thread mode, except auvmpc_board_cycles(),
 * auvmpc_board_time_us() and auvmpc_board_fault_report() which interrupt
 * handlers may call too.
 */
#ifndef AUVMPC_BOARD_H
#define AUVMPC_BOARD_H

#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "auvmpc/config.h"

/** Byte streams of the board. */
typedef enum {
    AUVMPC_BOARD_UART_MAVLINK = 0, /**< USART1, 0x40011000, PA9/PA10 (QEMU's first -serial) */
    AUVMPC_BOARD_UART_CAN = 1,     /**< USART2, 0x40004400, PA2/PA3 (second -serial): SLCAN */
    AUVMPC_BOARD_UART_CONSOLE = 2  /**< USART3, 0x40004800, PB10/PB11 (third -serial) */
} auvmpc_board_uart_t;

/** Number of byte streams. */
#define AUVMPC_BOARD_UART_COUNT 3

/** Core clock and frequency of auvmpc_board_cycles(), Hz. */
#define AUVMPC_BOARD_CYCLE_HZ 168000000u
/** APB1 (USART2, USART3) and APB2 (USART1) clocks, Hz. */
#define AUVMPC_BOARD_APB1_HZ 42000000u
#define AUVMPC_BOARD_APB2_HZ 84000000u
/** Baud rate of the MAVLink and SLCAN USARTs (the console runs at 115200). */
#define AUVMPC_BOARD_BAUD 921600u

#include "board_common.h" /* the services every board shares */

/** Whether the clock set-up found no RCC (QEMU): true under emulation. O(1). */
bool auvmpc_board_emulated(void);

/** Whether the HSE failed to start on a real part (then the core runs on the
 *  16 MHz HSI, the clocks above do not hold and the console says so). O(1). */
bool auvmpc_board_hse_failed(void);

/* auvmpc_board_idle() kicks the IWDG too; auvmpc_board_watchdog_stop() disarms
 * the poll watchdog and kicks it. */

/** Write text to the console (USART3) through its ring; never blocks.
 *  @return true when queued whole. */
bool auvmpc_board_console_write(const char *text);

/**
 * Arm the poll watchdog: if auvmpc_board_watchdog_stop() is not called
 * within timeout_us, the SysTick handler (the highest priority) reports
 * "AUVMPC-FAULT type=Watchdog" with the interrupted PC and halts, so a stuck
 * computation cannot hang a run silently; resolution 1 ms. The IWDG, the
 * hardware's own watchdog, runs besides it with a window of about 4 s (kicked
 * by auvmpc_board_idle() and the watchdog calls).
 */
void auvmpc_board_watchdog_start(uint32_t timeout_us);

/**
 * Suspend an armed poll watchdog around a section that may stall the CPU on
 * purpose (a flash erase): returns the periods it had left (0: it was not
 * armed) for auvmpc_board_watchdog_release(), which re-arms it with them.
 * Both kick the IWDG. O(1).
 */
uint32_t auvmpc_board_watchdog_hold(void);

/** Re-arm the poll watchdog held by auvmpc_board_watchdog_hold(). O(1). */
void auvmpc_board_watchdog_release(uint32_t held);

/**
 * The stm32f405-can variant only (can_bxcan.c): start CAN1 at 1 Mbit/s from
 * APB1 (pins PB8 RX, PB9 TX, AF9) with the DroneCAN filters of node_id; the
 * bxCAN driver (firmware/drivers/stm32/bxcan.c) then serves hal.h's CAN
 * frame seam. Refused (false) after an HSE failure: APB1 is not 42 MHz then.
 * Cost: the driver's bounded initialisation handshakes.
 */
bool auvmpc_board_can_start(uint8_t node_id);

/** The stm32f405-can variant only: service CAN1 (mailboxes, FIFOs, error
 *  counters); call at least once per three frame times of traffic. */
void auvmpc_board_can_poll(void);

/** The part's 96-bit unique id (RM0090 39.1) in 16 bytes, zero-padded;
 *  zeros under QEMU, which does not model it. */
void auvmpc_board_unique_id(uint8_t uid[16]);

#endif /* AUVMPC_BOARD_H */
