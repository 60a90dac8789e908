/* SLCAN (Lawicel ASCII) parser and formatter (see slcan.h). */
#include "slcan.h"

#include <string.h>

#define SLCAN_MAGIC 0x534c434eu /* "SLCN" */

static const char hex_digits[] = "0123456789ABCDEF";

const char *auvmpc_slcan_event_str(auvmpc_slcan_event_t event)
{
    switch (event) {
    case AUVMPC_SLCAN_NONE: return "none";
    case AUVMPC_SLCAN_FRAME: return "frame";
    case AUVMPC_SLCAN_COMMAND: return "command";
    case AUVMPC_SLCAN_REJECTED: return "rejected";
    case AUVMPC_SLCAN_MALFORMED: return "malformed";
    default: return "unknown";
    }
}

auvmpc_err_t auvmpc_slcan_init(auvmpc_slcan_t *s, bool ack_frames)
{
    if (s == NULL) {
        return AUVMPC_ERR_NULL;
    }
    memset(s, 0, sizeof *s);
    s->ack_frames = ack_frames;
    s->bitrate_index = -1;
    s->magic = SLCAN_MAGIC;
    return AUVMPC_OK;
}

void auvmpc_slcan_restart_line(auvmpc_slcan_t *s)
{
    if (s == NULL || s->magic != SLCAN_MAGIC) {
        return;
    }
    if (s->len > 0u || s->overflowed) {
        s->stats.dropped_partial++;
    }
    s->len = 0;
    s->overflowed = false;
    s->bad_char = false;
}

static int hex_value(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    return -1;
}

/* n hex digits at p into *value; false on a non-hex digit. */
static bool parse_hex(const char *p, unsigned n, uint32_t *value)
{
    uint32_t v = 0;
    unsigned i;
    for (i = 0; i < n; ++i) {
        int d = hex_value(p[i]);
        if (d < 0) {
            return false;
        }
        v = (v << 4) | (uint32_t)d;
    }
    *value = v;
    return true;
}

/* A data frame line: prefix, id_digits hex digits, dlc digit, 2*dlc hex
 * digits, nothing more. Returns false on bad syntax. */
static bool parse_frame(const char *line, size_t len, unsigned id_digits, unsigned max_dlc, bool has_data,
                        auvmpc_can_frame_t *frame)
{
    uint32_t id, byte;
    unsigned dlc, i;
    if (len < 2u + id_digits || !parse_hex(&line[1], id_digits, &id)) {
        return false;
    }
    if (line[1 + id_digits] < '0' || line[1 + id_digits] > '9') {
        return false;
    }
    dlc = (unsigned)(line[1 + id_digits] - '0');
    if (dlc > max_dlc) {
        return false;
    }
    if (len != 2u + id_digits + (has_data ? 2u * dlc : 0u)) {
        return false;
    }
    frame->id = id;
    frame->extended = id_digits == 8u;
    frame->len = (uint8_t)dlc;
    for (i = 0; has_data && i < dlc; ++i) {
        if (!parse_hex(&line[2u + id_digits + 2u * i], 2u, &byte)) {
            return false;
        }
        frame->data[i] = (uint8_t)byte;
    }
    return true;
}

static void set_reply(uint8_t reply[AUVMPC_SLCAN_REPLY_MAX], size_t *reply_len, const char *text)
{
    size_t n = strlen(text);
    if (n > (size_t)AUVMPC_SLCAN_REPLY_MAX) {
        n = AUVMPC_SLCAN_REPLY_MAX;
    }
    memcpy(reply, text, n);
    *reply_len = n;
}

static auvmpc_slcan_event_t reject(auvmpc_slcan_t *s, uint8_t *reply, size_t *reply_len)
{
    s->stats.rejected++;
    set_reply(reply, reply_len, "\a");
    return AUVMPC_SLCAN_REJECTED;
}

static auvmpc_slcan_event_t malformed(auvmpc_slcan_t *s, uint8_t *reply, size_t *reply_len)
{
    s->stats.malformed++;
    set_reply(reply, reply_len, "\a");
    return AUVMPC_SLCAN_MALFORMED;
}

static auvmpc_slcan_event_t command_ok(auvmpc_slcan_t *s, uint8_t *reply, size_t *reply_len, const char *text)
{
    s->stats.commands++;
    set_reply(reply, reply_len, text);
    return AUVMPC_SLCAN_COMMAND;
}

/* Interpret a complete, non-empty, printable line. */
static auvmpc_slcan_event_t handle_line(auvmpc_slcan_t *s, auvmpc_can_frame_t *frame, uint8_t *reply,
                                        size_t *reply_len)
{
    const char *l = s->line;
    size_t n = s->len;
    uint32_t v;
    auvmpc_can_frame_t scratch;
    switch (l[0]) {
    case 'T':
        if (!parse_frame(l, n, 8u, 8u, true, &scratch) || scratch.id > (uint32_t)AUVMPC_CAN_EXT_ID_MAX) {
            return malformed(s, reply, reply_len);
        }
        if (!s->open || s->listen_only) {
            s->stats.closed++;
            set_reply(reply, reply_len, "\a");
            return AUVMPC_SLCAN_REJECTED;
        }
        *frame = scratch;
        s->stats.frames++;
        if (s->ack_frames) {
            set_reply(reply, reply_len, "Z\r");
        }
        return AUVMPC_SLCAN_FRAME;
    case 't':
        if (!parse_frame(l, n, 3u, 8u, true, &scratch) || scratch.id > 0x7FFu) {
            return malformed(s, reply, reply_len);
        }
        s->stats.rejected_std++;
        set_reply(reply, reply_len, "\a");
        return AUVMPC_SLCAN_REJECTED;
    case 'r':
    case 'R':
        if (!parse_frame(l, n, l[0] == 'r' ? 3u : 8u, 8u, false, &scratch)) {
            return malformed(s, reply, reply_len);
        }
        return reject(s, reply, reply_len);
    case 'd':
    case 'D':
    case 'b':
    case 'B':
        return reject(s, reply, reply_len); /* CAN FD: not on this bus */
    case 'O':
    case 'L':
        if (n != 1u) {
            return malformed(s, reply, reply_len);
        }
        s->open = true;
        s->listen_only = l[0] == 'L';
        return command_ok(s, reply, reply_len, "\r");
    case 'C':
        if (n != 1u) {
            return malformed(s, reply, reply_len);
        }
        s->open = false;
        s->listen_only = false;
        return command_ok(s, reply, reply_len, "\r");
    case 'S':
        if (n != 2u || l[1] < '0' || l[1] > '9') {
            return malformed(s, reply, reply_len);
        }
        s->bitrate_index = (int8_t)(l[1] - '0');
        return command_ok(s, reply, reply_len, "\r");
    case 's':
        if (n != 5u || !parse_hex(&l[1], 4u, &v)) {
            return malformed(s, reply, reply_len);
        }
        s->bitrate_index = 10;
        s->btr = (uint16_t)v;
        return command_ok(s, reply, reply_len, "\r");
    case 'V':
        if (n != 1u) {
            return malformed(s, reply, reply_len);
        }
        return command_ok(s, reply, reply_len, "V0100\r");
    case 'N':
        if (n != 1u) {
            return malformed(s, reply, reply_len);
        }
        return command_ok(s, reply, reply_len, "NAUV1\r");
    case 'F':
        if (n != 1u) {
            return malformed(s, reply, reply_len);
        }
        return command_ok(s, reply, reply_len, "F00\r");
    case 'Z':
        if (n != 2u || (l[1] != '0' && l[1] != '1')) {
            return malformed(s, reply, reply_len);
        }
        return command_ok(s, reply, reply_len, "\r");
    case 'M':
    case 'm':
        if (n != 9u || !parse_hex(&l[1], 8u, &v)) {
            return malformed(s, reply, reply_len);
        }
        return command_ok(s, reply, reply_len, "\r");
    default:
        return reject(s, reply, reply_len);
    }
}

auvmpc_err_t auvmpc_slcan_feed(auvmpc_slcan_t *s, uint8_t byte, auvmpc_can_frame_t *frame,
                               uint8_t reply[AUVMPC_SLCAN_REPLY_MAX], size_t *reply_len,
                               auvmpc_slcan_event_t *event)
{
    auvmpc_slcan_event_t ev = AUVMPC_SLCAN_NONE;
    if (event != NULL) {
        *event = AUVMPC_SLCAN_NONE;
    }
    if (reply_len != NULL) {
        *reply_len = 0;
    }
    if (s == NULL || frame == NULL || reply == NULL || reply_len == NULL || event == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (s->magic != SLCAN_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    if (byte == (uint8_t)'\r' || byte == (uint8_t)'\n') {
        if (s->overflowed) {
            s->stats.lines++;
            s->stats.overflow++;
            ev = malformed(s, reply, reply_len);
        } else if (s->len > 0u) {
            s->stats.lines++;
            ev = s->bad_char ? malformed(s, reply, reply_len) : handle_line(s, frame, reply, reply_len);
        }
        s->len = 0;
        s->overflowed = false;
        s->bad_char = false;
        *event = ev;
        return AUVMPC_OK;
    }
    if (s->overflowed) {
        return AUVMPC_OK;
    }
    if (s->len >= (uint8_t)AUVMPC_SLCAN_LINE_MAX) {
        s->overflowed = true;
        return AUVMPC_OK;
    }
    if (byte < 0x20u || byte > 0x7Eu) {
        s->bad_char = true;
    }
    s->line[s->len] = (char)byte;
    s->len++;
    return AUVMPC_OK;
}

size_t auvmpc_slcan_format(const auvmpc_can_frame_t *frame, uint8_t *out, size_t cap)
{
    size_t n, i;
    int shift;
    if (frame == NULL || out == NULL || frame->id > (uint32_t)AUVMPC_CAN_EXT_ID_MAX || frame->len > 8u) {
        return 0;
    }
    n = 1u + 8u + 1u + 2u * (size_t)frame->len + 1u;
    if (cap < n) {
        return 0;
    }
    out[0] = (uint8_t)'T';
    for (shift = 28, i = 1; shift >= 0; shift -= 4, ++i) {
        out[i] = (uint8_t)hex_digits[(frame->id >> (unsigned)shift) & 0xFu];
    }
    out[9] = (uint8_t)('0' + frame->len);
    for (i = 0; i < frame->len; ++i) {
        out[10u + 2u * i] = (uint8_t)hex_digits[frame->data[i] >> 4];
        out[11u + 2u * i] = (uint8_t)hex_digits[frame->data[i] & 0xFu];
    }
    out[n - 1u] = (uint8_t)'\r';
    return n;
}
