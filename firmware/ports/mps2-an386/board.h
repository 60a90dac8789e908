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

/** Receive ring size per UART, bytes (power of two). */
#ifndef AUVMPC_BOARD_RX_RING
#define AUVMPC_BOARD_RX_RING 1024u
#endif
/** Transmit ring size per UART, bytes (power of two). */
#ifndef AUVMPC_BOARD_TX_RING
#define AUVMPC_BOARD_TX_RING 1024u
#endif

/** Frequency of auvmpc_board_cycles(), Hz. */
#define AUVMPC_BOARD_CYCLE_HZ 25000000u

/** Instructions per clock cycle when QEMU runs with `-icount shift=0`
 *  (1 ns per instruction, 40 ns per 25 MHz cycle). */
#define AUVMPC_BOARD_ICOUNT0_INSNS_PER_CYCLE 40u

/** Size of the parameter storage area, bytes: two 4 KiB pages, so that an
 *  image can be replaced atomically (hal_mps2.c writes the pages in turn). */
#define AUVMPC_BOARD_STORAGE_SIZE 8192u

/**
 * Bring the board up: SysTick clock, UARTs 0..2 (8N1, 115200 baud divisor;
 * QEMU ignores the rate), their interrupts, the MPU stack guard, the
 * configurable fault handlers. Call once, first thing in main (the reset
 * handler has already copied .data, cleared .bss, enabled the FPU and painted
 * the stack).
 * Cost: a few hundred instructions. Memory: none beyond the static rings.
 */
void auvmpc_board_init(void);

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
 * Queue bytes for transmission, all or nothing: when the ring cannot take all
 * of len the bytes are dropped and counted (a whole frame lost is better than
 * half a frame sent).
 * @return true when queued, false when dropped (or bad arguments).
 * Cost: O(len). Memory: none.
 */
bool auvmpc_board_uart_write_all(auvmpc_board_uart_t uart, const uint8_t *data, size_t len);

/** Free bytes in a UART's transmit ring (0 for an unknown stream). O(1). */
size_t auvmpc_board_uart_tx_free(auvmpc_board_uart_t uart);

/**
 * Take received bytes from a UART's receive ring. Never blocks.
 * @param uart  a stream; other values return 0.
 * @param buf   destination of cap bytes; may be NULL only when cap is 0.
 * @return bytes copied, 0..cap.
 * Cost: O(returned). Memory: none.
 */
size_t auvmpc_board_uart_read(auvmpc_board_uart_t uart, uint8_t *buf, size_t cap);

/**
 * Wait until a UART's transmit ring is empty, sleeping between interrupts,
 * for at most timeout_us of board time.
 * @return true when everything queued was handed to the UART.
 * Cost: O(queued bytes) plus the wait. Memory: none.
 */
bool auvmpc_board_uart_flush(auvmpc_board_uart_t uart, uint32_t timeout_us);

/** Counters of one UART. */
typedef struct {
    uint32_t rx_bytes;    /**< bytes received into the ring */
    uint32_t rx_dropped;  /**< bytes lost because the receive ring was full */
    uint32_t tx_bytes;    /**< bytes handed to the UART */
    uint32_t tx_dropped;  /**< bytes refused by auvmpc_board_uart_write_all */
} auvmpc_board_uart_stats_t;

/** Counters of a UART (all zero for an unknown stream). O(1). */
auvmpc_board_uart_stats_t auvmpc_board_uart_stats(auvmpc_board_uart_t uart);

/**
 * Monotonic cycle count at AUVMPC_BOARD_CYCLE_HZ since auvmpc_board_init()
 * (0 before it). Safe in interrupt handlers; consistent across the SysTick
 * wrap. Cost: about 20 instructions (interrupts masked for about 10).
 */
uint64_t auvmpc_board_cycles(void);

/** auvmpc_board_cycles() in microseconds. Same cost plus a 64-bit division. */
uint64_t auvmpc_board_time_us(void);

/**
 * Sleep until the next interrupt (WFI) when no UART has received bytes
 * waiting; returns at once otherwise. Saves host CPU under QEMU; under
 * `-icount` the idle time is not counted as instructions.
 */
void auvmpc_board_idle(void);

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

/** Bytes reserved for the main stack (by the linker script). O(1). */
size_t auvmpc_board_stack_size(void);

/**
 * Deepest main-stack use since reset, bytes: the reset handler paints the
 * stack with a pattern and this scans for the first overwritten word.
 * Cost: O(stack size / 4) reads, at most 1024. Memory: none.
 */
size_t auvmpc_board_stack_used(void);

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

/** Disarm the watchdog. O(1). */
void auvmpc_board_watchdog_stop(void);

/**
 * Write text to the console (UART2) through its ring; never blocks.
 * @return bytes accepted.
 */
size_t auvmpc_board_console_write(const char *text);

/**
 * Stop for good after an orderly shutdown: every interrupt source off, then
 * WFI for ever (QEMU stays up and idle). Unlike auvmpc_board_fault_report()
 * it writes nothing.
 */
__attribute__((noreturn)) void auvmpc_board_halt(void);

/**
 * Report a fatal condition and halt: writes one line
 * "AUVMPC-FAULT type=<what> ..." (and register fields when frame is not NULL)
 * and then "AUVMPC-HALT" on UART2 and UART0 by polling the hardware (the
 * rings and interrupts are not trusted any more), then sleeps for ever with
 * interrupts masked. Used by the fault handlers; the application may call it
 * for an unrecoverable error (frame NULL).
 * @param what   short name, not NULL.
 * @param frame  the exception stack frame (r0 r1 r2 r3 r12 lr pc xpsr) or NULL.
 * @param exc_return  EXC_RETURN of the handler (0 when not in a handler).
 */
__attribute__((noreturn)) void auvmpc_board_fault_report(const char *what, const uint32_t *frame,
                                                         uint32_t exc_return);

#endif /* AUVMPC_BOARD_H */
