/* See fake_hal.h. */
#include "fake_hal.h"

#include <string.h>

fake_stream_t fake_streams[AUVMPC_HAL_STREAM_COUNT];
uint64_t fake_now_us;
uint8_t fake_storage[AUVMPC_HAL_STORAGE_MAX];
size_t fake_storage_len;
bool fake_storage_present;
unsigned fake_storage_saves;
static uint8_t take_buf[FAKE_HAL_OUT_MAX];
auvmpc_hal_storage_info_t fake_storage_info = {0u, 0u, true, true, ""};
uint8_t fake_mav_peer = 0u;
bool fake_storage_fail = false;

void fake_hal_reset(void)
{
    int s;
    for (s = 0; s < AUVMPC_HAL_STREAM_COUNT; ++s) {
        memset(&fake_streams[s], 0, sizeof fake_streams[s]);
        fake_streams[s].peer = true;
        fake_streams[s].space = FAKE_HAL_OUT_MAX;
    }
    fake_now_us = 0;
    fake_storage_len = 0;
    fake_storage_present = false;
    fake_storage_saves = 0;
    fake_storage_info.copies_valid = 0u;
    fake_storage_info.copies_bad = 0u;
    fake_storage_info.readable = true;
    fake_storage_info.writable = true;
    fake_storage_info.reason = "";
    fake_mav_peer = 0u;
    fake_storage_fail = false;
}

void fake_hal_feed(auvmpc_hal_stream_t stream, const uint8_t *data, size_t len)
{
    fake_streams[stream].in = data;
    fake_streams[stream].in_len = len;
    fake_streams[stream].in_pos = 0;
}

const uint8_t *fake_hal_take(auvmpc_hal_stream_t stream, size_t *len)
{
    fake_stream_t *st = &fake_streams[stream];
    memcpy(take_buf, st->out, st->out_len);
    *len = st->out_len;
    st->out_len = 0;
    return take_buf;
}

size_t auvmpc_hal_read(auvmpc_hal_stream_t stream, uint8_t *buf, size_t cap)
{
    fake_stream_t *st;
    size_t n;
    if ((int)stream < 0 || stream >= AUVMPC_HAL_STREAM_COUNT || buf == NULL) {
        return 0;
    }
    st = &fake_streams[stream];
    if (!st->peer || st->in == NULL) {
        return 0;
    }
    n = st->in_len - st->in_pos;
    if (n > cap) {
        n = cap;
    }
    if (st->read_max > 0 && n > st->read_max) {
        n = st->read_max;
    }
    memcpy(buf, st->in + st->in_pos, n);
    st->in_pos += n;
    return n;
}

size_t auvmpc_hal_write_space(auvmpc_hal_stream_t stream)
{
    fake_stream_t *st;
    size_t room;
    if ((int)stream < 0 || stream >= AUVMPC_HAL_STREAM_COUNT) {
        return 0;
    }
    st = &fake_streams[stream];
    room = FAKE_HAL_OUT_MAX - st->out_len;
    return room < st->space ? room : st->space;
}

bool auvmpc_hal_write(auvmpc_hal_stream_t stream, const uint8_t *buf, size_t len)
{
    fake_stream_t *st;
    if ((int)stream < 0 || stream >= AUVMPC_HAL_STREAM_COUNT || (buf == NULL && len > 0)) {
        return false;
    }
    st = &fake_streams[stream];
    if (!st->peer || len > auvmpc_hal_write_space(stream)) {
        st->refused++;
        return false;
    }
    memcpy(st->out + st->out_len, buf, len);
    st->out_len += len;
    st->written++;
    return true;
}

uint64_t auvmpc_hal_time_us(void)
{
    return fake_now_us;
}

bool auvmpc_hal_storage_load(uint8_t *buf, size_t cap, size_t *len)
{
    if (!fake_storage_present || fake_storage_len > cap) {
        return false;
    }
    memcpy(buf, fake_storage, fake_storage_len);
    *len = fake_storage_len;
    return true;
}

bool auvmpc_hal_storage_save(const uint8_t *buf, size_t len)
{
    if (len > AUVMPC_HAL_STORAGE_MAX) {
        return false;
    }
    if (fake_storage_fail) {
        fake_storage_info.writable = false;
        fake_storage_info.reason = "fake storage: write failed";
        return false;
    }
    memcpy(fake_storage, buf, len);
    fake_storage_len = len;
    fake_storage_present = true;
    fake_storage_saves++;
    return true;
}


void auvmpc_hal_storage_info(auvmpc_hal_storage_info_t *out)
{
    *out = fake_storage_info;
}

uint8_t auvmpc_hal_mav_peer(void)
{
    return fake_mav_peer;
}

bool auvmpc_hal_mav_write_to(uint8_t peer, const uint8_t *buf, size_t len)
{
    (void)peer; /* one peer: as auvmpc_hal_write (hal.h) */
    return auvmpc_hal_write(AUVMPC_HAL_STREAM_MAVLINK, buf, len);
}

size_t auvmpc_hal_mav_write_space_to(uint8_t peer)
{
    (void)peer;
    return auvmpc_hal_write_space(AUVMPC_HAL_STREAM_MAVLINK);
}
