/* DroneCAN transport (see dronecan.h and docs/dronecan.md): CAN ids, tail
 * bytes, the transfer CRC, splitting a transfer into frames and publishing it,
 * and the reassembly of received frames into transfers. The message codecs
 * are in dronecan_msg.c. */
#include "dronecan.h"

#include <string.h>

#define RX_MAGIC 0x44435258u /* "DCRX" */

/* ------------------------------------------------------------------ ids */

auvmpc_err_t auvmpc_dc_id_pack(const auvmpc_dc_id_t *id, uint32_t *can_id)
{
    uint32_t v;
    if (can_id == NULL) {
        return AUVMPC_ERR_NULL;
    }
    *can_id = 0u;
    if (id == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (id->priority > 31u || id->source_node > 127u) {
        return AUVMPC_ERR_SETTING;
    }
    v = ((uint32_t)id->priority << 24) | (uint32_t)id->source_node;
    if (id->service) {
        if (id->data_type_id > 255u || id->source_node == 0u || id->dest_node == 0u || id->dest_node > 127u) {
            return AUVMPC_ERR_SETTING;
        }
        v |= (uint32_t)id->data_type_id << 16;
        v |= (id->request ? 1u : 0u) << 15;
        v |= (uint32_t)id->dest_node << 8;
        v |= 1u << 7;
    } else if (id->source_node == 0u) {
        if (id->data_type_id > 3u || id->discriminator > 0x3FFFu) {
            return AUVMPC_ERR_SETTING;
        }
        v |= (uint32_t)id->discriminator << 10;
        v |= (uint32_t)id->data_type_id << 8;
    } else {
        v |= (uint32_t)id->data_type_id << 8;
    }
    *can_id = v;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_dc_id_unpack(uint32_t can_id, auvmpc_dc_id_t *id)
{
    if (id == NULL) {
        return AUVMPC_ERR_NULL;
    }
    memset(id, 0, sizeof *id);
    if (can_id > (uint32_t)AUVMPC_CAN_EXT_ID_MAX) {
        return AUVMPC_ERR_SETTING;
    }
    id->priority = (uint8_t)((can_id >> 24) & 0x1Fu);
    id->service = (can_id & 0x80u) != 0u;
    id->source_node = (uint8_t)(can_id & 0x7Fu);
    if (id->service) {
        id->data_type_id = (uint16_t)((can_id >> 16) & 0xFFu);
        id->request = (can_id & 0x8000u) != 0u;
        id->dest_node = (uint8_t)((can_id >> 8) & 0x7Fu);
    } else if (id->source_node == 0u) {
        id->discriminator = (uint16_t)((can_id >> 10) & 0x3FFFu);
        id->data_type_id = (uint16_t)((can_id >> 8) & 0x3u);
    } else {
        id->data_type_id = (uint16_t)((can_id >> 8) & 0xFFFFu);
    }
    return AUVMPC_OK;
}

uint8_t auvmpc_dc_tail(bool start, bool end, bool toggle, uint8_t transfer_id)
{
    unsigned t = (unsigned)transfer_id & AUVMPC_DC_TAIL_TID_MASK;
    if (start) {
        t |= AUVMPC_DC_TAIL_START;
    }
    if (end) {
        t |= AUVMPC_DC_TAIL_END;
    }
    if (toggle) {
        t |= AUVMPC_DC_TAIL_TOGGLE;
    }
    return (uint8_t)t;
}

/* ------------------------------------------------------------------ CRC */

/* CRC-16-CCITT of the 16 values of a nibble: four bits of the shift
 * register at a time, the same remainder as bit by bit. */
static const uint16_t auvmpc_dc_crc_nibble[16] = {
    0x0000u, 0x1021u, 0x2042u, 0x3063u, 0x4084u, 0x50A5u, 0x60C6u, 0x70E7u,
    0x8108u, 0x9129u, 0xA14Au, 0xB16Bu, 0xC18Cu, 0xD1ADu, 0xE1CEu, 0xF1EFu,
};

uint16_t auvmpc_dc_crc_add(uint16_t crc, const uint8_t *data, size_t len)
{
    size_t i;
    uint32_t c = crc;
    if (data == NULL) {
        return crc;
    }
    for (i = 0; i < len; ++i) {
        c = ((c << 4) ^ auvmpc_dc_crc_nibble[(c >> 12) ^ (uint32_t)(data[i] >> 4)]) & 0xFFFFu;
        c = ((c << 4) ^ auvmpc_dc_crc_nibble[(c >> 12) ^ (uint32_t)(data[i] & 0x0Fu)]) & 0xFFFFu;
    }
    return (uint16_t)c;
}

uint16_t auvmpc_dc_crc_seed(uint64_t signature)
{
    uint8_t le[8];
    unsigned i;
    for (i = 0; i < 8u; ++i) {
        le[i] = (uint8_t)(signature >> (8u * i));
    }
    return auvmpc_dc_crc_add(0xFFFFu, le, sizeof le);
}

/* ------------------------------------------------------- transmission */

auvmpc_err_t auvmpc_dc_frames_from_transfer(const auvmpc_dc_id_t *id, uint64_t signature, uint8_t transfer_id,
                                            const uint8_t *payload, size_t len,
                                            auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX], size_t *n_frames)
{
    uint32_t can_id;
    auvmpc_err_t err;
    uint8_t stream[AUVMPC_DC_PAYLOAD_MAX + 2];
    size_t total, pos, n;
    bool toggle = false;
    if (n_frames == NULL) {
        return AUVMPC_ERR_NULL;
    }
    *n_frames = 0;
    if (id == NULL || frames == NULL || (payload == NULL && len > 0u)) {
        return AUVMPC_ERR_NULL;
    }
    if (len > (size_t)AUVMPC_DC_PAYLOAD_MAX) {
        return AUVMPC_ERR_DIMENSION;
    }
    err = auvmpc_dc_id_pack(id, &can_id);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (len <= 7u) {
        frames[0].id = can_id;
        frames[0].extended = true;
        if (len > 0u) {
            memcpy(frames[0].data, payload, len);
        }
        frames[0].data[len] = auvmpc_dc_tail(true, true, false, transfer_id);
        frames[0].len = (uint8_t)(len + 1u);
        *n_frames = 1;
        return AUVMPC_OK;
    }
    if (!id->service && id->source_node == 0u) {
        return AUVMPC_ERR_SETTING; /* anonymous transfers are single-frame */
    }
    {
        uint16_t crc = auvmpc_dc_crc_add(auvmpc_dc_crc_seed(signature), payload, len);
        stream[0] = (uint8_t)(crc & 0xFFu);
        stream[1] = (uint8_t)(crc >> 8);
        memcpy(&stream[2], payload, len);
    }
    total = len + 2u;
    for (pos = 0, n = 0; pos < total; ++n) {
        size_t chunk = total - pos > 7u ? 7u : total - pos;
        memcpy(frames[n].data, &stream[pos], chunk);
        frames[n].data[chunk] = auvmpc_dc_tail(pos == 0u, pos + chunk == total, toggle, transfer_id);
        frames[n].len = (uint8_t)(chunk + 1u);
        frames[n].id = can_id;
        frames[n].extended = true;
        pos += chunk;
        toggle = !toggle;
    }
    *n_frames = n;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_dc_tx_init(auvmpc_dc_tx_t *tx, uint8_t node_id)
{
    if (tx == NULL) {
        return AUVMPC_ERR_NULL;
    }
    memset(tx, 0, sizeof *tx);
    if (node_id < 1u || node_id > 127u) {
        return AUVMPC_ERR_SETTING;
    }
    tx->node_id = node_id;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_dc_tx_publish(auvmpc_dc_tx_t *tx, uint16_t data_type_id, uint64_t signature, uint8_t priority,
                                  const uint8_t *payload, size_t len,
                                  auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX], size_t *n_frames)
{
    auvmpc_dc_id_t id;
    unsigned s;
    auvmpc_err_t err;
    if (n_frames == NULL) {
        return AUVMPC_ERR_NULL;
    }
    *n_frames = 0;
    if (tx == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (tx->node_id < 1u || tx->node_id > 127u) {
        return AUVMPC_ERR_STATE;
    }
    for (s = 0; s < tx->n_subjects; ++s) {
        if (tx->subject_dtid[s] == data_type_id) {
            break;
        }
    }
    if (s == tx->n_subjects && s >= (unsigned)AUVMPC_DC_TX_SUBJECTS_MAX) {
        return AUVMPC_ERR_DIMENSION;
    }
    memset(&id, 0, sizeof id);
    id.priority = priority;
    id.data_type_id = data_type_id;
    id.source_node = tx->node_id;
    err = auvmpc_dc_frames_from_transfer(&id, signature, s < tx->n_subjects ? tx->next_tid[s] : 0u, payload, len,
                                         frames, n_frames);
    if (err != AUVMPC_OK) {
        return err;
    }
    if (s == tx->n_subjects) {
        tx->subject_dtid[s] = data_type_id;
        tx->next_tid[s] = 0u;
        tx->n_subjects = (uint8_t)(s + 1u);
    }
    tx->next_tid[s] = (uint8_t)((tx->next_tid[s] + 1u) & AUVMPC_DC_TAIL_TID_MASK);
    tx->transfers++;
    tx->frames += (uint32_t)*n_frames;
    return AUVMPC_OK;
}

/* ----------------------------------------------------------- reception */

const char *auvmpc_dc_rx_outcome_str(auvmpc_dc_rx_outcome_t outcome)
{
    switch (outcome) {
    case AUVMPC_DC_RX_PENDING: return "pending";
    case AUVMPC_DC_RX_TRANSFER: return "transfer";
    case AUVMPC_DC_RX_IGNORED: return "ignored";
    case AUVMPC_DC_RX_BAD_CRC: return "bad_crc";
    case AUVMPC_DC_RX_BAD_TOGGLE: return "bad_toggle";
    case AUVMPC_DC_RX_BAD_ORDER: return "bad_order";
    case AUVMPC_DC_RX_MALFORMED: return "malformed";
    case AUVMPC_DC_RX_OVERFLOW: return "overflow";
    case AUVMPC_DC_RX_NO_SESSION: return "no_session";
    case AUVMPC_DC_RX_TIMEOUT: return "timeout";
    default: return "unknown";
    }
}

auvmpc_err_t auvmpc_dc_rx_init(auvmpc_dc_rx_t *rx, uint8_t node_id)
{
    if (rx == NULL) {
        return AUVMPC_ERR_NULL;
    }
    memset(rx, 0, sizeof *rx);
    if (node_id > 127u) {
        return AUVMPC_ERR_SETTING;
    }
    rx->node_id = node_id;
    rx->magic = RX_MAGIC;
    return AUVMPC_OK;
}

auvmpc_err_t auvmpc_dc_rx_subscribe(auvmpc_dc_rx_t *rx, uint16_t data_type_id, bool service, uint64_t signature,
                                    uint16_t max_len)
{
    unsigned i;
    auvmpc_dc_rx_type_t *t = NULL;
    if (rx == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (rx->magic != RX_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    if (max_len > AUVMPC_DC_PAYLOAD_MAX || (service && data_type_id > 255u)) {
        return AUVMPC_ERR_SETTING;
    }
    for (i = 0; i < rx->n_types; ++i) {
        if (rx->types[i].data_type_id == data_type_id && rx->types[i].service == service) {
            t = &rx->types[i]; /* subscribing again replaces the entry */
        }
    }
    if (t == NULL) {
        if (rx->n_types >= AUVMPC_DC_RX_TYPES_MAX) {
            return AUVMPC_ERR_DIMENSION;
        }
        t = &rx->types[rx->n_types];
        rx->n_types++;
    }
    t->data_type_id = data_type_id;
    t->service = service;
    t->crc_seed = auvmpc_dc_crc_seed(signature);
    t->max_len = max_len;
    return AUVMPC_OK;
}

static auvmpc_dc_rx_outcome_t count(auvmpc_dc_rx_t *rx, auvmpc_dc_rx_outcome_t o)
{
    switch (o) {
    case AUVMPC_DC_RX_TRANSFER: rx->stats.transfers++; break;
    case AUVMPC_DC_RX_IGNORED: rx->stats.ignored++; break;
    case AUVMPC_DC_RX_BAD_CRC: rx->stats.bad_crc++; break;
    case AUVMPC_DC_RX_BAD_TOGGLE: rx->stats.bad_toggle++; break;
    case AUVMPC_DC_RX_BAD_ORDER: rx->stats.bad_order++; break;
    case AUVMPC_DC_RX_MALFORMED: rx->stats.malformed++; break;
    case AUVMPC_DC_RX_OVERFLOW: rx->stats.overflow++; break;
    case AUVMPC_DC_RX_NO_SESSION: rx->stats.no_session++; break;
    case AUVMPC_DC_RX_TIMEOUT: rx->stats.timeout++; break;
    default: break;
    }
    return o;
}

static int find_type(const auvmpc_dc_rx_t *rx, const auvmpc_dc_id_t *id)
{
    unsigned i;
    for (i = 0; i < rx->n_types; ++i) {
        if (rx->types[i].data_type_id == id->data_type_id && rx->types[i].service == id->service) {
            return (int)i;
        }
    }
    return -1;
}

static bool timed_out(const auvmpc_dc_rx_session_t *s, uint64_t now_us)
{
    return now_us > s->started_us && now_us - s->started_us > (uint64_t)AUVMPC_DC_TRANSFER_TIMEOUT_US;
}

static void deliver(auvmpc_dc_transfer_t *out, uint32_t can_id, uint8_t priority, uint8_t tid, uint64_t ts,
                    const uint8_t *payload, size_t len)
{
    (void)auvmpc_dc_id_unpack(can_id, &out->id);
    out->id.priority = priority;
    out->transfer_id = tid;
    out->timestamp_us = ts;
    out->len = (uint16_t)len;
    if (len > 0u) {
        memcpy(out->payload, payload, len);
    }
}

/* Continue or finish the multi-frame transfer in session s with frame f. */
static auvmpc_dc_rx_outcome_t continue_session(auvmpc_dc_rx_t *rx, auvmpc_dc_rx_session_t *s,
                                               const auvmpc_can_frame_t *f, bool end, bool toggle,
                                               auvmpc_dc_transfer_t *out)
{
    size_t chunk = (size_t)f->len - 1u;
    const auvmpc_dc_rx_type_t *t = &rx->types[s->type_index];
    if (toggle != s->toggle) {
        s->active = false;
        return AUVMPC_DC_RX_BAD_TOGGLE;
    }
    if (!end && f->len != 8u) {
        s->active = false; /* only the last frame may be short */
        return AUVMPC_DC_RX_MALFORMED;
    }
    if ((size_t)s->len + chunk > (size_t)t->max_len + 2u) {
        s->active = false;
        return AUVMPC_DC_RX_OVERFLOW;
    }
    memcpy(&s->buf[s->len], f->data, chunk);
    s->len = (uint16_t)(s->len + chunk);
    s->toggle = !s->toggle;
    if (!end) {
        return AUVMPC_DC_RX_PENDING;
    }
    s->active = false;
    if (s->len < 2u) {
        return AUVMPC_DC_RX_MALFORMED;
    }
    {
        uint16_t want = (uint16_t)(s->buf[0] | (s->buf[1] << 8));
        uint16_t got = auvmpc_dc_crc_add(t->crc_seed, &s->buf[2], (size_t)s->len - 2u);
        if (want != got) {
            return AUVMPC_DC_RX_BAD_CRC;
        }
    }
    deliver(out, f->id, s->priority, s->transfer_id, s->started_us, &s->buf[2], (size_t)s->len - 2u);
    return AUVMPC_DC_RX_TRANSFER;
}

/* A session slot for a new multi-frame transfer: a free one, else one whose
 * transfer timed out (counted in timeout), else the one that started first. */
static auvmpc_dc_rx_session_t *claim_session(auvmpc_dc_rx_t *rx, uint64_t now_us)
{
    auvmpc_dc_rx_session_t *s = NULL;
    unsigned i;
    for (i = 0; i < AUVMPC_DC_RX_SESSIONS_MAX && s == NULL; ++i) {
        if (!rx->sessions[i].active) {
            s = &rx->sessions[i];
        }
    }
    for (i = 0; i < AUVMPC_DC_RX_SESSIONS_MAX && s == NULL; ++i) {
        if (timed_out(&rx->sessions[i], now_us)) {
            s = &rx->sessions[i];
            rx->stats.timeout++; /* the transfer it held is lost */
        }
    }
    if (s == NULL) {
        /* Every slot busy with a live transfer: the one that started
         * first gives its slot up (counted in no_session), so that
         * start frames that never continue (16 fake nodes) cannot
         * starve real transfers, which finish within milliseconds. */
        s = &rx->sessions[0];
        for (i = 1; i < AUVMPC_DC_RX_SESSIONS_MAX; ++i) {
            if (rx->sessions[i].started_us < s->started_us) {
                s = &rx->sessions[i];
            }
        }
        rx->stats.no_session++;
    }
    return s;
}

static auvmpc_dc_rx_outcome_t accept_frame(auvmpc_dc_rx_t *rx, const auvmpc_can_frame_t *f, uint64_t now_us,
                                           auvmpc_dc_transfer_t *out)
{
    auvmpc_dc_id_t id;
    uint8_t tail;
    bool start, end, toggle;
    uint8_t tid;
    int type;
    uint32_t key;
    unsigned i;
    auvmpc_dc_rx_session_t *s = NULL;

    if (f->len < 1u || f->len > 8u || auvmpc_dc_id_unpack(f->id, &id) != AUVMPC_OK) {
        return AUVMPC_DC_RX_MALFORMED;
    }
    if (!id.service && id.source_node == 0u) {
        return AUVMPC_DC_RX_IGNORED; /* anonymous: no node to reply to, nothing we use */
    }
    if (id.service && (rx->node_id == 0u || id.dest_node != rx->node_id)) {
        return AUVMPC_DC_RX_IGNORED;
    }
    type = find_type(rx, &id);
    if (type < 0) {
        return AUVMPC_DC_RX_IGNORED;
    }
    tail = f->data[f->len - 1u];
    start = (tail & AUVMPC_DC_TAIL_START) != 0u;
    end = (tail & AUVMPC_DC_TAIL_END) != 0u;
    toggle = (tail & AUVMPC_DC_TAIL_TOGGLE) != 0u;
    tid = (uint8_t)(tail & AUVMPC_DC_TAIL_TID_MASK);
    key = f->id & 0x00FFFFFFu;

    for (i = 0; i < AUVMPC_DC_RX_SESSIONS_MAX; ++i) {
        if (rx->sessions[i].active && rx->sessions[i].key == key) {
            s = &rx->sessions[i];
            break;
        }
    }

    if (start && end) { /* single-frame transfer */
        if (toggle) {
            return AUVMPC_DC_RX_BAD_TOGGLE;
        }
        if ((size_t)f->len - 1u > (size_t)rx->types[type].max_len) {
            return AUVMPC_DC_RX_OVERFLOW;
        }
        deliver(out, f->id, id.priority, tid, now_us, f->data, (size_t)f->len - 1u);
        return AUVMPC_DC_RX_TRANSFER;
    }

    if (start) {
        bool restarted = s != NULL;
        if (toggle) {
            if (s != NULL) {
                s->active = false;
            }
            return AUVMPC_DC_RX_BAD_TOGGLE;
        }
        if (s == NULL) {
            s = claim_session(rx, now_us);
        }
        s->active = true;
        s->key = key;
        s->transfer_id = tid;
        s->toggle = false;
        s->type_index = (uint8_t)type;
        s->len = 0;
        s->started_us = now_us;
        s->priority = id.priority;
        {
            auvmpc_dc_rx_outcome_t o = continue_session(rx, s, f, false, false, out);
            if (o == AUVMPC_DC_RX_PENDING && restarted) {
                rx->stats.bad_order++; /* the unfinished transfer is dropped, this one goes on */
            }
            return o;
        }
    }

    /* a continuation frame */
    if (s == NULL) {
        return AUVMPC_DC_RX_BAD_ORDER;
    }
    if (tid != s->transfer_id) {
        return AUVMPC_DC_RX_BAD_ORDER; /* a stray frame: the session goes on */
    }
    if (timed_out(s, now_us)) {
        s->active = false;
        return AUVMPC_DC_RX_TIMEOUT;
    }
    return continue_session(rx, s, f, end, toggle, out);
}

auvmpc_err_t auvmpc_dc_rx_accept(auvmpc_dc_rx_t *rx, const auvmpc_can_frame_t *frame, uint64_t now_us,
                                 auvmpc_dc_transfer_t *out, auvmpc_dc_rx_outcome_t *outcome)
{
    if (outcome == NULL) {
        return AUVMPC_ERR_NULL;
    }
    *outcome = AUVMPC_DC_RX_MALFORMED;
    if (rx == NULL || frame == NULL || out == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (rx->magic != RX_MAGIC) {
        return AUVMPC_ERR_STATE;
    }
    rx->stats.frames++;
    *outcome = count(rx, accept_frame(rx, frame, now_us, out));
    return AUVMPC_OK;
}
