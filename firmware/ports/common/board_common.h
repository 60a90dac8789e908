/**
 * @file board_common.h
 * @brief The board services every microcontroller board of firmware/ports
 *        offers with the same contract (included by each board's board.h
 *        after its stream enum auvmpc_board_uart_t, AUVMPC_BOARD_UART_COUNT
 *        and AUVMPC_BOARD_CYCLE_HZ), and the UARTs' ring sizes. The
 *        clock, stack and fatal-report functions are the shared Cortex-M
 *        core's (cortexm.c); the UART functions the board's driver's; the
 *        streams of hal.h sit on them (hal_uart.c).
 *
 * Memory: everything is static; no function allocates. Concurrency: thread
 * mode, except auvmpc_board_cycles(), auvmpc_board_time_us() and
 * auvmpc_board_fault_report(), which interrupt handlers may call too.
 */
#ifndef AUVMPC_BOARD_COMMON_H
#define AUVMPC_BOARD_COMMON_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/** Receive ring size per UART, bytes (power of two; a board or a test
 *  image, BOARD_EXTRA_CFLAGS, may set its own). */
#ifndef AUVMPC_BOARD_RX_RING
#define AUVMPC_BOARD_RX_RING 1024u
#endif
/** Transmit ring size per UART, bytes (power of two). */
#ifndef AUVMPC_BOARD_TX_RING
#define AUVMPC_BOARD_TX_RING 1024u
#endif

#if (AUVMPC_BOARD_RX_RING & (AUVMPC_BOARD_RX_RING - 1u)) != 0u || AUVMPC_BOARD_RX_RING > 32768u
#error "AUVMPC_BOARD_RX_RING must be a power of two <= 32768"
#endif
#if (AUVMPC_BOARD_TX_RING & (AUVMPC_BOARD_TX_RING - 1u)) != 0u || AUVMPC_BOARD_TX_RING > 32768u
#error "AUVMPC_BOARD_TX_RING must be a power of two <= 32768"
#endif

/**
 * Bring the board up (clocks, SysTick, the UARTs and their interrupts, the
 * MPU stack guard, the configurable fault handlers, the board's watchdog).
 * Call once, first thing in main (the reset handler has already copied
 * .data, cleared .bss, enabled the FPU and painted the stack).
 * Cost: a few hundred instructions (plus a part's oscillator start-up).
 */
void auvmpc_board_init(void);

/**
 * Queue bytes for transmission on a UART, all or nothing: when the ring
 * cannot take all of len the bytes are dropped and counted (a whole frame
 * lost is better than half a frame sent). Never blocks.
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
 * @return bytes copied, 0..cap. Cost: O(returned). Memory: none.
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
    uint32_t rx_dropped;  /**< bytes lost: ring full on a part, or an overrun */
    uint32_t tx_bytes;    /**< bytes handed to the UART */
    uint32_t tx_dropped;  /**< bytes refused by auvmpc_board_uart_write_all */
} auvmpc_board_uart_stats_t;

/** Counters of a UART (all zero for an unknown stream). O(1). */
auvmpc_board_uart_stats_t auvmpc_board_uart_stats(auvmpc_board_uart_t uart);

/**
 * Monotonic cycle count at AUVMPC_BOARD_CYCLE_HZ since auvmpc_board_init()
 * (0 before it): SysTick (1 ms period) extended to 64 bits by counting its
 * interrupts. Safe in interrupt handlers; consistent across the wrap.
 * Cost: about 20 instructions (interrupts masked for about 10).
 */
uint64_t auvmpc_board_cycles(void);

/** auvmpc_board_cycles() in microseconds. Same cost plus a 64-bit division. */
uint64_t auvmpc_board_time_us(void);

/**
 * Sleep until the next interrupt (WFI) when no UART has received bytes
 * waiting; returns at once otherwise (SysTick wakes it every millisecond).
 * Under QEMU's `-icount` the idle time is not counted as instructions.
 */
void auvmpc_board_idle(void);

/** Bytes reserved for the main stack (by the linker script). O(1). */
size_t auvmpc_board_stack_size(void);

/**
 * Deepest main-stack use since reset, bytes: the reset handler paints the
 * stack with a pattern and this scans for the first overwritten word.
 * Cost: O(stack size / 4) reads. Memory: none.
 */
size_t auvmpc_board_stack_used(void);

/** Disarm the watchdog of the poll (auvmpc_board_watchdog_start). O(1). */
void auvmpc_board_watchdog_stop(void);

/**
 * Stop for good after an orderly shutdown: every interrupt source off, then
 * WFI for ever (QEMU stays up and idle). Unlike auvmpc_board_fault_report()
 * it writes nothing.
 */
__attribute__((noreturn)) void auvmpc_board_halt(void);

/**
 * Report a fatal condition and halt: one line "AUVMPC-FAULT type=<what> ..."
 * (the fault registers, the stacked registers when frame is readable, the
 * stack used, "cause=stack_overflow" when it looks like one) and then
 * "AUVMPC-HALT" on the console and the MAVLink UART by polling the hardware
 * (the rings and interrupts are not trusted any more), then sleep for ever
 * with interrupts masked. Used by the fault handlers; the application may
 * call it for an unrecoverable error (frame NULL).
 * @param what   short name, not NULL.
 * @param frame  the exception stack frame (r0 r1 r2 r3 r12 lr pc xpsr) or NULL.
 * @param exc_return  EXC_RETURN of the handler (0 when not in a handler).
 */
__attribute__((noreturn)) void auvmpc_board_fault_report(const char *what, const uint32_t *frame,
                                                         uint32_t exc_return);

#endif /* AUVMPC_BOARD_COMMON_H */
