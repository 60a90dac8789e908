/*
 * libFuzzer harness: the MAVLink byte stream through the application's poll
 * with every handler (firmware/app's modules), under ASan and UBSan.
 *
 * Input: the bytes the ground station / simulator sends, delivered in slices
 * of up to 300 bytes per poll, the clock moving on 7 ms per poll (so that the
 * telemetry, the zero repeats, mission retries and, in long inputs, the
 * failsafe run too). Invariants (app_harness.h): every float sent is finite,
 * tau finite and within its bounds, one thruster command per accepted
 * ODOMETRY plus the application's own repeats, counters consistent, the
 * signing clock within 48 bits.
 *
 * LLVMFuzzerCustomMutator keeps the frames valid: it splits the input into
 * frames, changes one (its payload through libFuzzer's mutator, its message
 * id among the ones the application handles, its target ids, or its floats
 * to small finite values with a unit quaternion for ODOMETRY), inserts,
 * duplicates or drops one, and writes every frame back with its CRC; one
 * time in eight it mutates the raw bytes instead.
 */
#include "app_harness.h"
#include "mavlink_frames.h"

size_t LLVMFuzzerMutate(uint8_t *data, size_t size, size_t max_size);

static const uint32_t handled_ids[] = {
    MAVLINK_MSG_ID_ODOMETRY, MAVLINK_MSG_ID_AUVMPC_WATER_CURRENT, MAVLINK_MSG_ID_PARAM_REQUEST_LIST,
    MAVLINK_MSG_ID_PARAM_REQUEST_READ, MAVLINK_MSG_ID_PARAM_SET, MAVLINK_MSG_ID_MISSION_COUNT,
    MAVLINK_MSG_ID_MISSION_ITEM_INT, MAVLINK_MSG_ID_MISSION_REQUEST_LIST, MAVLINK_MSG_ID_MISSION_REQUEST_INT,
    MAVLINK_MSG_ID_MISSION_REQUEST, MAVLINK_MSG_ID_MISSION_CLEAR_ALL, MAVLINK_MSG_ID_MISSION_SET_CURRENT,
    MAVLINK_MSG_ID_COMMAND_LONG, MAVLINK_MSG_ID_COMMAND_INT, MAVLINK_MSG_ID_TIMESYNC,
    MAVLINK_MSG_ID_SETUP_SIGNING, MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL, MAVLINK_MSG_ID_HEARTBEAT,
    MAVLINK_MSG_ID_ODOMETRY, MAVLINK_MSG_ID_ODOMETRY, MAVLINK_MSG_ID_COMMAND_LONG,
};
#define N_HANDLED (sizeof handled_ids / sizeof handled_ids[0])

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    size_t pos = 0;
    unsigned polls = 0;
    harness_app_start(false);
    while (pos < size && polls < 4000u) {
        const size_t n = size - pos < 300u ? size - pos : 300u;
        fake_hal_feed(AUVMPC_HAL_STREAM_MAVLINK, data + pos, n);
        harness_poll(7000u);
        pos += fake_streams[AUVMPC_HAL_STREAM_MAVLINK].in_pos;
        polls++;
    }
    fake_hal_feed(AUVMPC_HAL_STREAM_MAVLINK, NULL, 0);
    harness_poll(7000u);
    harness_poll(600000u); /* a command period later: the repeats (and, with a short FS_NAV_TMO, the failsafe) */
    return 0;
}

static uint32_t rng_next(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

/* Set a field by name to v (1 to 4 bytes) if the message has it. */
static void set_field(mf_frame_t *f, const char *name, uint32_t v)
{
    const mavlink_message_info_t *info = mavlink_get_message_info_by_id(f->msgid);
    unsigned k;
    if (info == NULL) {
        return;
    }
    for (k = 0; k < info->num_fields; ++k) {
        if (strcmp(info->fields[k].name, name) == 0) {
            const unsigned off = info->fields[k].wire_offset;
            unsigned b, w = info->fields[k].type == MAVLINK_TYPE_UINT8_T ? 1u
                            : (info->fields[k].type == MAVLINK_TYPE_UINT16_T ? 2u : 4u);
            for (b = 0; b < w && off + b < 255u; ++b) {
                f->payload[off + b] = (uint8_t)(v >> (8u * b));
            }
            if (off + w > f->len) {
                f->len = (uint8_t)(off + w);
            }
        }
    }
}

/* Small finite floats everywhere; ODOMETRY gets frames the application takes and a unit quaternion. */
static void tame_floats(mf_frame_t *f, uint32_t *rng)
{
    const mavlink_message_info_t *info = mavlink_get_message_info_by_id(f->msgid);
    unsigned k, j;
    const mavlink_msg_entry_t *e = mavlink_get_msg_entry(f->msgid);
    if (info == NULL) {
        return;
    }
    if (e != NULL && f->len < e->max_msg_len) {
        f->len = e->max_msg_len;
    }
    for (k = 0; k < info->num_fields; ++k) {
        const mavlink_field_info_t *fi = &info->fields[k];
        const unsigned n = fi->array_length > 0 ? fi->array_length : 1u;
        if (fi->type != MAVLINK_TYPE_FLOAT) {
            continue;
        }
        for (j = 0; j < n && fi->wire_offset + 4u * j + 4u <= 255u; ++j) {
            float v = ((float)(rng_next(rng) % 2001u) - 1000.0f) / 100.0f;
            if (f->msgid == MAVLINK_MSG_ID_ODOMETRY && strcmp(fi->name, "q") == 0) {
                v = j == 0 ? 1.0f : v * 0.01f;
            }
            memcpy(f->payload + fi->wire_offset + 4u * j, &v, 4);
        }
    }
    if (f->msgid == MAVLINK_MSG_ID_ODOMETRY) {
        f->len = MAVLINK_MSG_ID_ODOMETRY_LEN;
        set_field(f, "frame_id", MAV_FRAME_LOCAL_NED);
        set_field(f, "child_frame_id", MAV_FRAME_BODY_FRD);
    }
}

size_t LLVMFuzzerCustomMutator(uint8_t *data, size_t size, size_t max_size, unsigned int seed)
{
    static mf_frame_t frames[MF_MAX_FRAMES + 1];
    uint32_t rng = seed;
    size_t n, i, out = 0;
    if (size == 0 || rng_next(&rng) % 8u == 0u) {
        return LLVMFuzzerMutate(data, size, max_size);
    }
    n = mf_split(data, size, frames, MF_MAX_FRAMES);
    switch (n == 0 ? 0u : rng_next(&rng) % 7u) {
    case 0: { /* insert a new frame of a handled id */
        mf_frame_t *f;
        const size_t at = n == 0 ? 0 : rng_next(&rng) % (n + 1);
        const mavlink_msg_entry_t *e;
        if (n >= MF_MAX_FRAMES) {
            break;
        }
        memmove(&frames[at + 1], &frames[at], (n - at) * sizeof frames[0]);
        f = &frames[at];
        memset(f, 0, sizeof *f);
        f->msgid = handled_ids[rng_next(&rng) % N_HANDLED];
        f->sysid = 255;
        f->compid = 190;
        e = mavlink_get_msg_entry(f->msgid);
        f->len = e != NULL ? e->max_msg_len : 0;
        for (i = 0; i < f->len; ++i) {
            f->payload[i] = (uint8_t)rng_next(&rng);
        }
        tame_floats(f, &rng);
        set_field(f, "target_system", 1);
        set_field(f, "target_component", 1);
        n++;
        break;
    }
    case 1: { /* the payload of one frame through libFuzzer's mutator */
        mf_frame_t *f = &frames[rng_next(&rng) % n];
        f->len = (uint8_t)LLVMFuzzerMutate(f->payload, f->len, 255);
        break;
    }
    case 2: { /* another handled message id */
        frames[rng_next(&rng) % n].msgid = handled_ids[rng_next(&rng) % N_HANDLED];
        break;
    }
    case 3: { /* addressed to us (or broadcast) */
        mf_frame_t *f = &frames[rng_next(&rng) % n];
        const uint32_t t = rng_next(&rng) % 3u;
        set_field(f, "target_system", t == 2u ? 0u : 1u);
        set_field(f, "target_component", t == 2u ? 0u : 1u);
        break;
    }
    case 4:
        tame_floats(&frames[rng_next(&rng) % n], &rng);
        break;
    case 5: /* duplicate */
        if (n < MF_MAX_FRAMES) {
            const size_t k = rng_next(&rng) % n;
            memmove(&frames[k + 1], &frames[k], (n - k) * sizeof frames[0]);
            n++;
        }
        break;
    default: { /* drop */
        const size_t k = rng_next(&rng) % n;
        memmove(&frames[k], &frames[k + 1], (n - k - 1) * sizeof frames[0]);
        n--;
        break;
    }
    }
    for (i = 0; i < n; ++i) {
        const size_t w = mf_write(&frames[i], data + out, max_size - out);
        if (w == 0) {
            break;
        }
        out += w;
    }
    return out;
}
