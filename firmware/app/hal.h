/**
 * @file hal.h
 * @brief Hardware abstraction of the auvmpc firmware application: what a
 *        board (or the POSIX process) provides to firmware/app.
 *
 * Four services, nothing else: byte streams (MAVLink on one, SLCAN on the
 * other), CAN frames (the thruster bus), a monotonic clock, and a small
 * persistent storage area read and written as one image. Every function is
 * non-blocking and safe to call at any time after the port has started; none
 * of them allocates.
 *
 * The application never waits: the port's main loop calls auvmpc_app_poll()
 * (app.h) repeatedly and may sleep between calls (poll() on POSIX, WFI on a
 * microcontroller).
 */
#ifndef AUVMPC_HAL_H
#define AUVMPC_HAL_H

#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#include "can_frame.h"

/** The byte streams of a target. POSIX: TCP ports on 127.0.0.1;
 *  mps2-an386: UART0 and UART1; stm32f405: USART1 and USART2. */
typedef enum {
    AUVMPC_HAL_STREAM_MAVLINK = 0, /**< MAVLink 2 ground-station / navigation link */
    AUVMPC_HAL_STREAM_CAN = 1,     /**< SLCAN (the CAN frames of can_slcan.c: the DroneCAN thruster bus) */
    AUVMPC_HAL_STREAM_COUNT = 2
} auvmpc_hal_stream_t;

/**
 * Read the bytes that have arrived on a stream, without waiting.
 * @param stream  a stream id.
 * @param buf     out, cap bytes.
 * @param cap     room in buf.
 * @return bytes written to buf, 0 when none arrived (or no peer is
 *         connected, or stream is invalid). Cost O(returned bytes).
 */
size_t auvmpc_hal_read(auvmpc_hal_stream_t stream, uint8_t *buf, size_t cap);

/**
 * Queue bytes for sending, all or nothing.
 * @return true when all len bytes were queued; false when they were not:
 *         the stream cannot take them now (buffer full, invalid stream) or
 *         no peer is connected (a port that can tell, as the POSIX one: the
 *         bytes are discarded and the caller counts them as not sent; a UART
 *         always has its peer). Cost O(len).
 */
bool auvmpc_hal_write(auvmpc_hal_stream_t stream, const uint8_t *buf, size_t len);

/**
 * Bytes that auvmpc_hal_write() would accept now on this stream.
 * @return free room, 0 for an invalid stream. O(1).
 */
size_t auvmpc_hal_write_space(auvmpc_hal_stream_t stream);

/**
 * Monotonic time since the port started, in microseconds. This is the real
 * (wall) clock of the board: the application uses it for telemetry rates,
 * the navigation failsafe, timeouts and solve-time measurement. (The control
 * clock is ODOMETRY's time_usec, not this.) Never decreases. O(1).
 */
uint64_t auvmpc_hal_time_us(void);

/*
 * Optional cost clock (docs/pil.md). A port with a counter finer than 1 us
 * defines AUVMPC_HAL_COST_CLOCK_HZ (its frequency, on the compiler's command
 * line) and provides the two functions below; the application then reports
 * the cost of each part of a control step in ticks of that counter (the
 * extension fields of AUVMPC_MPC_STATUS). Without it the application counts
 * in auvmpc_hal_time_us() microseconds (cost_clock_hz = 1000000) and reports
 * stack_used as 0.
 */
#ifdef AUVMPC_HAL_COST_CLOCK_HZ
/**
 * Free-running cost counter at AUVMPC_HAL_COST_CLOCK_HZ; only differences of
 * its low 32 bits are used (so it may wrap). Never decreases between wraps.
 * Cost: a few instructions (mps2-an386: SysTick with interrupts masked). O(1).
 */
uint64_t auvmpc_hal_cost_ticks(void);

/**
 * Deepest use of the main stack since start, bytes (stack painting).
 * Cost: O(stack size) words read. Memory: none.
 */
uint32_t auvmpc_hal_stack_used(void);
#endif

/*
 * CAN frames: the thruster bus (can_link.c speaks DroneCAN through these four
 * calls only). Implementations: the SLCAN one over AUVMPC_HAL_STREAM_CAN
 * (can_slcan.c, used by the POSIX and MPS2 ports and the STM32F405 image
 * under QEMU), a board's CAN controller driver (bxCAN on the STM32F405). A
 * board links exactly one of them.
 */

/**
 * Queue one frame for transmission.
 * @param frame  the frame (len <= 8; extended ids only on the DroneCAN bus).
 * @return true when queued; false when there is no free transmit slot
 *         (mailbox, ring room), the controller cannot transmit (bus-off,
 *         initialisation failed, no peer on the SLCAN stream) or frame is
 *         NULL or malformed; then nothing was queued. A caller that must send
 *         several frames whole checks auvmpc_hal_can_tx_free() first.
 * Cost: O(len) (SLCAN: one formatted line, at most 27 bytes). No wait.
 */
bool auvmpc_hal_can_send(const auvmpc_can_frame_t *frame);

/**
 * Take the next received frame, without waiting.
 * @param frame out, valid when true is returned.
 * @return false when no frame is waiting (or frame is NULL).
 * Cost: O(1) for a controller with a FIFO; SLCAN: the bytes scanned, at most
 * a bounded number per call (can_slcan.h), answering the peer's SLCAN
 * commands on the way.
 */
bool auvmpc_hal_can_receive(auvmpc_can_frame_t *frame);

/**
 * Frames auvmpc_hal_can_send() would accept now, one after the other.
 * @return 0..(transmit slots); 0 when the controller cannot transmit. O(1).
 */
size_t auvmpc_hal_can_tx_free(void);

/**
 * Fault-confinement state of the controller (can_frame.h), or
 * AUVMPC_CAN_STATE_DOWN when there is none to speak to. O(1).
 */
auvmpc_can_state_t auvmpc_hal_can_state(void);

/** Largest storage image the port keeps, in bytes (at least 2048). */
#define AUVMPC_HAL_STORAGE_MAX 2048u

/**
 * Load the persistent image saved last by auvmpc_hal_storage_save().
 * @param buf  out, cap bytes.
 * @param cap  room in buf.
 * @param len  out: bytes loaded.
 * @return false when there is no image (first boot, erased, unreadable) or it
 *         does not fit in cap; the application then uses its defaults.
 *         Validity of the content (magic, CRC) is the application's concern.
 */
bool auvmpc_hal_storage_load(uint8_t *buf, size_t cap, size_t *len);

/**
 * Replace the persistent image with len bytes, atomically with respect to a
 * power cut or a kill (the old image or the new one survives, never a mix).
 * @return false when len > AUVMPC_HAL_STORAGE_MAX or the medium failed.
 * Cost: a file write on POSIX, a flash page program on a board; the
 * application calls it only on a parameter or key change.
 */
bool auvmpc_hal_storage_save(const uint8_t *buf, size_t len);

#endif /* AUVMPC_HAL_H */
