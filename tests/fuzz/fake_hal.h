/*
 * A hal.h for tests and fuzz harnesses (tests/fuzz, tests/app): the two byte
 * streams are buffers the test fills and drains, the clock is a variable, the
 * storage an array. Not firmware: it may use anything of the C library.
 */
#ifndef AUVMPC_FAKE_HAL_H
#define AUVMPC_FAKE_HAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hal.h"

#define FAKE_HAL_OUT_MAX 65536u

typedef struct {
    const uint8_t *in;  /* bytes the firmware reads, in_len of them */
    size_t in_len, in_pos;
    size_t read_max;    /* at most this many bytes per auvmpc_hal_read() (0: no limit) */
    uint8_t out[FAKE_HAL_OUT_MAX];
    size_t out_len;     /* bytes the firmware wrote since the last fake_hal_take() */
    bool peer;          /* a peer is connected (false: writes fail, as hal.h says) */
    size_t space;       /* room auvmpc_hal_write_space() reports (and writes get) */
    uint64_t written, refused;
} fake_stream_t;

extern fake_stream_t fake_streams[AUVMPC_HAL_STREAM_COUNT];
extern uint64_t fake_now_us;
extern uint8_t fake_storage[AUVMPC_HAL_STORAGE_MAX];
extern size_t fake_storage_len;
extern bool fake_storage_present;
extern unsigned fake_storage_saves;

/* Streams empty with a peer and FAKE_HAL_OUT_MAX of room, clock 0, no storage image. */
void fake_hal_reset(void);

/* Give the firmware bytes to read on a stream (replaces what was unread). */
void fake_hal_feed(auvmpc_hal_stream_t stream, const uint8_t *data, size_t len);

/* Bytes written on a stream since the last call (*len of them); the buffer is then emptied. */
const uint8_t *fake_hal_take(auvmpc_hal_stream_t stream, size_t *len);

/* What auvmpc_hal_storage_info() reports (the test sets it; reset to all well by fake_hal_reset). */
extern auvmpc_hal_storage_info_t fake_storage_info;
/* What auvmpc_hal_mav_peer() reports (one peer: write_to is write). */
extern uint8_t fake_mav_peer;
/* Saves fail (the medium cannot be written) while set. */
extern bool fake_storage_fail;

#endif
