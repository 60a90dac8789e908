/**
 * @file board.h
 * @brief Board support for the MPS2 AN386 (Cortex-M4F, 25 MHz) as QEMU's
 *        `mps2-an386` machine models it: byte streams on the CMSDK UARTs, a
 *        64-bit cycle clock, parameter storage, stack measurement, a
 *        watchdog for stuck computations, and fault reports.
 *
 * Streams: UART0 carries MAVLink, UART1 SLCAN, UART2 is the console (fault
 * reports also go to UART0, so that a host watching only the first two serial
 * ports still sees them). All three are interrupt driven with a ring buffer in
 * each direction; no call ever blocks (docs/firmware-m4.md explains why and how
 * QEMU's one-byte CMSDK UART model behaves).
 *
 * Clock: SysTick on the processor clock (25 MHz) with a 1 ms period,
 * extended to 64 bits by counting its interrupts (which also wake
 * auvmpc_board_idle() every millisecond). Under `qemu-system-arm -icount shift=0` one instruction is
 * one nanosecond of virtual time, so one cycle of this clock is exactly
 * AUVMPC_BOARD_ICOUNT0_INSNS_PER_CYCLE (40) instructions. QEMU does not model
 * the DWT cycle counter (CYCCNT reads as zero), so SysTick is the counter.
 *
 * Memory: everything is static (sizes below); no function allocates.
 * Concurrency: every function may be called from thread mode; only
 * auvmpc_board_cycles(), auvmpc_board_time_us() and
 * auvmpc_board_fault_report() may also be called from an interrupt handler.
 */
#ifndef AUVMPC_BOARD_H
#define AUVMPC_BOARD_H

#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "auvmpc/config.h"

/** Byte streams of the board. */
typedef enum {
    AUVMPC_BOARD_UART_MAVLINK = 0, /**< UART0, 0x40004000 (QEMU's first -serial) */
    AUVMPC_BOARD_UART_CAN = 1,     /**< UART1, 0x40005000 (second -serial): SLCAN */
    AUVMPC_BOARD_UART_CONSOLE = 2  /**< UART2, 0x40006000 (third -serial, optional) */
} auvmpc_board_uart_t;

/** Number of byte streams. */
#define AUVMPC_BOARD_UART_COUNT 3

/** Frequency of auvmpc_board_cycles(), Hz. */
#define AUVMPC_BOARD_CYCLE_HZ 25000000u

/** Instructions per clock cycle when QEMU runs with `-icount shift=0`
 *  (1 ns per instruction, 40 ns per 25 MHz cycle). */
#define AUVMPC_BOARD_ICOUNT0_INSNS_PER_CYCLE 40u

/** Size of the parameter storage area, bytes: two 4 KiB pages, so that an
 *  image can be replaced atomically (hal_mps2.c writes the pages in turn). */
#define AUVMPC_BOARD_STORAGE_SIZE 8192u

#include "board_common.h" /* the services every board shares */

/**
 * Queue bytes for transmission on a UART. Never blocks: takes what fits in
 * the transmit ring and returns how much that was.
 * @param uart  a stream; other values return 0.
 * @param data  bytes; may be NULL only when len is 0.
 * @return bytes accepted, 0..len. Bytes not accepted are counted in
 *         auvmpc_board_uart_stats().tx_dropped only when the caller says so
 *         by calling auvmpc_board_uart_write_all().
 * Cost: O(len). Memory: none.
 */
size_t auvmpc_board_uart_write(auvmpc_board_uart_t uart, const uint8_t *data, size_t len);

/**
 * Read from the parameter storage area (AUVMPC_BOARD_STORAGE_SIZE bytes,
 * reserved at the end of the code memory, 0x003FE000).
 * @return AUVMPC_OK, AUVMPC_ERR_NULL (buf NULL and len > 0) or
 *         AUVMPC_ERR_DIMENSION (offset + len beyond the area).
 * Cost: O(len). Memory: none.
 */
auvmpc_err_t auvmpc_board_storage_read(size_t offset, void *buf, size_t len);

/**
 * Write to the parameter storage area. In QEMU the sector is RAM: the data
 * survive a warm reset (AIRCR.SYSRESETREQ) but not a restart of QEMU (it can
 * be preloaded with `-device loader,file=params.bin,addr=0x003FE000`).
 * @return as auvmpc_board_storage_read.
 * Cost: O(len). Memory: none.
 */
auvmpc_err_t auvmpc_board_storage_write(size_t offset, const void *buf, size_t len);

/**
 * Arm the watchdog (CMSDK APB timer 1): if auvmpc_board_watchdog_kick() or
 * _stop() is not called within timeout_us of virtual time, the watchdog
 * interrupt (highest priority) reports "AUVMPC-FAULT type=Watchdog" with the
 * interrupted PC and halts, so a stuck computation cannot hang a run
 * silently. timeout_us is clamped to 1..171 000 000.
 */
void auvmpc_board_watchdog_start(uint32_t timeout_us);

/** Restart the watchdog's countdown. O(1). */
void auvmpc_board_watchdog_kick(void);

/**
 * Write text to the console (UART2) through its ring; never blocks.
 * @return bytes accepted.
 */
size_t auvmpc_board_console_write(const char *text);

#endif /* AUVMPC_BOARD_H */
