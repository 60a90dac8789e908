/*
 * The firmware's DroneCAN thruster link (see can_link.h): glue between the
 * application's actuator sink, the allocation of the core library, the
 * DroneCAN transport/codecs and the CAN frames of the HAL (hal.h's seam).
 */
#include "can_link.h"
#include "auvmpc/vehicles.h"

#include <string.h>

#include "hal.h"

#define CAN_LINK_MAGIC 0x4B4E4C43u /* "CLNK" */

static bool can_link_ok(const auvmpc_can_link_t *link)
{
    return link != NULL && link->magic == CAN_LINK_MAGIC;
}

auvmpc_err_t auvmpc_can_link_init(auvmpc_can_link_t *link)
{
    auvmpc_err_t err;
    if (link == NULL) {
        return AUVMPC_ERR_NULL;
    }
    memset(link, 0, sizeof *link);
    err = auvmpc_alloc_init(&link->alloc, NULL, NULL);
    auvmpc_thr_health_init(&link->health, NULL);
    auvmpc_roll_alloc_init(&link->roll);
    link->detect = true;
    if (err == AUVMPC_OK) {
        err = auvmpc_dc_tx_init(&link->tx, (uint8_t)AUVMPC_CAN_LINK_NODE_ID);
    }
    if (err == AUVMPC_OK) {
        err = auvmpc_dc_rx_init(&link->rx, (uint8_t)AUVMPC_CAN_LINK_NODE_ID);
    }
    if (err == AUVMPC_OK) {
        err = auvmpc_dc_rx_subscribe(&link->rx, AUVMPC_DC_ESC_STATUS_DTID, false, AUVMPC_DC_ESC_STATUS_SIGNATURE,
                                     AUVMPC_DC_ESC_STATUS_BYTES);
    }
    if (err == AUVMPC_OK) {
        err = auvmpc_dc_rx_subscribe(&link->rx, AUVMPC_DC_NODE_STATUS_DTID, false,
                                     AUVMPC_DC_NODE_STATUS_SIGNATURE, AUVMPC_DC_NODE_STATUS_BYTES);
    }
    if (err == AUVMPC_OK) {
        err = auvmpc_dc_rx_subscribe(&link->rx, AUVMPC_DC_GET_NODE_INFO_DTID, true, AUVMPC_DC_GET_NODE_INFO_SIGNATURE,
                                     0u);
    }
    if (err != AUVMPC_OK) {
        link->magic = 0;
        return err;
    }
    link->next_node_status_us = auvmpc_hal_time_us();
    link->magic = CAN_LINK_MAGIC;
    return AUVMPC_OK;
}

/* Queue the frames of one transfer, all or none (the seam's free slots are
 * checked first, so that a transfer is never cut in half). */
static bool can_link_send_frames(const auvmpc_can_frame_t *frames, size_t n_frames)
{
    size_t i;
    if (n_frames == 0u || n_frames > AUVMPC_DC_FRAMES_MAX || auvmpc_hal_can_tx_free() < n_frames) {
        return false;
    }
    for (i = 0; i < n_frames; ++i) {
        if (!auvmpc_hal_can_send(&frames[i])) {
            return false;
        }
    }
    return true;
}

static void can_link_status(const auvmpc_can_link_t *link, uint64_t now_us, auvmpc_dc_node_status_t *out)
{
    auvmpc_dc_node_status_t st;
    unsigned i;
    bool stale = false;
    memset(&st, 0, sizeof st);
    st.uptime_sec = (uint32_t)(now_us / 1000000u);
    /* Health: a warning while an ESC that reported once has gone quiet, or
     * while the stream drops RawCommands. */
    for (i = 0; i < AUVMPC_ALLOC_NTHR; ++i) {
        if (link->esc[i].seen && now_us - link->esc[i].rx_us > AUVMPC_CAN_LINK_ESC_STALE_US) {
            stale = true;
        }
    }
    st.health = (stale || link->stats.raw_command_overflow > 0u) ? AUVMPC_DC_HEALTH_WARNING : AUVMPC_DC_HEALTH_OK;
    st.mode = AUVMPC_DC_MODE_OPERATIONAL;
    st.vendor_specific_status_code = (uint16_t)(link->stats.raw_commands & 0xFFFFu);
    *out = st;
}

static void can_link_send_node_status(auvmpc_can_link_t *link, uint64_t now_us)
{
    auvmpc_dc_node_status_t st;
    auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX];
    size_t n = 0;
    can_link_status(link, now_us, &st);
    if (auvmpc_dc_publish_node_status(&link->tx, &st, AUVMPC_DC_PRIORITY_LOW, frames, &n) == AUVMPC_OK &&
        can_link_send_frames(frames, n)) {
        link->stats.node_status_tx++;
    } else {
        link->stats.node_status_overflow++;
    }
}

/* GetNodeInfo request -> the response to its sender, with its transfer id. */
static void can_link_answer_node_info(auvmpc_can_link_t *link, const auvmpc_dc_transfer_t *x, uint64_t now_us)
{
    auvmpc_dc_node_info_t info;
    uint8_t payload[AUVMPC_DC_PAYLOAD_MAX];
    size_t len = 0, n = 0;
    auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX];
    auvmpc_dc_id_t id;
    memset(&info, 0, sizeof info);
    can_link_status(link, now_us, &info.status);
    info.sw_major = link->sw_major;
    info.sw_minor = link->sw_minor;
    memcpy(info.unique_id, link->unique_id, sizeof info.unique_id);
    info.name = AUVMPC_CAN_LINK_NODE_NAME;
    memset(&id, 0, sizeof id);
    id.priority = x->id.priority;
    id.service = true;
    id.request = false;
    id.data_type_id = AUVMPC_DC_GET_NODE_INFO_DTID;
    id.dest_node = x->id.source_node;
    id.source_node = link->tx.node_id;
    if (auvmpc_dc_node_info_encode(&info, payload, sizeof payload, &len) == AUVMPC_OK &&
        auvmpc_dc_frames_from_transfer(&id, AUVMPC_DC_GET_NODE_INFO_SIGNATURE, x->transfer_id, payload, len, frames,
                                       &n) == AUVMPC_OK &&
        can_link_send_frames(frames, n)) {
        link->stats.node_info_tx++;
    } else {
        link->stats.node_info_overflow++;
    }
}

static bool can_link_finite(float v)
{
    return v == v && v >= -3.0e38f && v <= 3.0e38f;
}

static void can_link_on_transfer(auvmpc_can_link_t *link, const auvmpc_dc_transfer_t *x, uint64_t now_us)
{
    if (x->id.service) {
        if (x->id.request && x->id.data_type_id == AUVMPC_DC_GET_NODE_INFO_DTID) {
            can_link_answer_node_info(link, x, now_us);
        }
        return;
    }
    if (x->id.data_type_id == AUVMPC_DC_ESC_STATUS_DTID) {
        auvmpc_dc_esc_status_t s;
        /* float16 carries NaN and Inf: such a report is refused (it would
         * reach the ground station as AUVMPC_ESC_STATUS). */
        if (auvmpc_dc_esc_status_decode(x->payload, x->len, &s) != AUVMPC_OK ||
            s.esc_index >= AUVMPC_ALLOC_NTHR || !can_link_finite(s.voltage) || !can_link_finite(s.current) ||
            !can_link_finite(s.temperature)) {
            link->stats.esc_status_bad++;
            return;
        }
        link->esc[s.esc_index].seen = true;
        link->esc[s.esc_index].node_id = x->id.source_node;
        link->esc[s.esc_index].rx_us = now_us;
        link->esc[s.esc_index].status = s;
        link->stats.esc_status_rx++;
        /* stamped on the control clock (the last RawCommand's): a silent ESC is judged in the
         * vehicle's time, also in lockstep runs whose HAL clock runs apart from it */
        if (link->detect) {
            (void)auvmpc_thr_health_status(&link->health, (int)s.esc_index, s.error_count, s.rpm, s.current,
                                           link->last_time_usec + 1u);
        }
    } else if (x->id.data_type_id == AUVMPC_DC_NODE_STATUS_DTID) {
        auvmpc_dc_node_status_t ns;
        if (auvmpc_dc_node_status_decode(x->payload, x->len, &ns) != AUVMPC_OK) {
            return;
        }
        link->stats.node_status_rx++;
        if (x->id.source_node >= AUVMPC_CAN_LINK_ESC_NODE_BASE &&
            x->id.source_node < AUVMPC_CAN_LINK_ESC_NODE_BASE + AUVMPC_ALLOC_NTHR) {
            auvmpc_can_link_esc_t *e = &link->esc[x->id.source_node - AUVMPC_CAN_LINK_ESC_NODE_BASE];
            e->node_seen = true;
            e->node = ns;
        }
    }
}

static void can_link_on_frame(auvmpc_can_link_t *link, const auvmpc_can_frame_t *frame, uint64_t now_us)
{
    auvmpc_dc_transfer_t xfer;
    auvmpc_dc_rx_outcome_t outcome = AUVMPC_DC_RX_IGNORED;
    if (auvmpc_dc_rx_accept(&link->rx, frame, now_us, &xfer, &outcome) == AUVMPC_OK &&
        outcome == AUVMPC_DC_RX_TRANSFER) {
        can_link_on_transfer(link, &xfer, now_us);
    }
}

auvmpc_err_t auvmpc_can_link_set_identity(auvmpc_can_link_t *link, uint8_t node_id, uint8_t sw_major,
                                          uint8_t sw_minor, const uint8_t unique_id[16])
{
    if (!can_link_ok(link) || unique_id == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (node_id < 1u || node_id > 127u) {
        return AUVMPC_ERR_SETTING;
    }
    if (auvmpc_dc_tx_init(&link->tx, node_id) != AUVMPC_OK) {
        return AUVMPC_ERR_SETTING;
    }
    link->rx.node_id = node_id;
    link->sw_major = sw_major;
    link->sw_minor = sw_minor;
    memcpy(link->unique_id, unique_id, sizeof link->unique_id);
    return AUVMPC_OK;
}

void auvmpc_can_link_poll(auvmpc_can_link_t *link)
{
    auvmpc_can_frame_t frame;
    uint64_t now_us;
    unsigned k;
    if (!can_link_ok(link)) {
        return;
    }
    now_us = auvmpc_hal_time_us();
    for (k = 0; k < AUVMPC_CAN_LINK_RX_FRAMES_PER_POLL; ++k) {
        if (!auvmpc_hal_can_receive(&frame)) {
            break;
        }
        link->stats.frames_rx++;
        can_link_on_frame(link, &frame, now_us);
    }
    if (now_us >= link->next_node_status_us) {
        link->next_node_status_us = now_us + AUVMPC_CAN_LINK_NODE_STATUS_PERIOD_US;
        can_link_send_node_status(link, now_us);
    }
}

void auvmpc_can_link_actuator(void *ctx, const auvmpc_real_t tau[AUVMPC_NDOF], bool enabled, uint64_t time_usec)
{
    auvmpc_can_link_t *link = (auvmpc_can_link_t *)ctx;
    int16_t cmd[AUVMPC_ALLOC_NTHR];
    auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX];
    size_t n = 0;
    if (!can_link_ok(link)) {
        return;
    }
    memset(cmd, 0, sizeof cmd);
    (void)auvmpc_thr_health_poll(&link->health, time_usec + 1u);
    if (auvmpc_thr_health_apply(&link->health, &link->alloc)) { /* a failed thruster: reallocate now */
        (void)auvmpc_roll_alloc_update(&link->roll, &link->alloc, link->roll.enabled);
    }
    enabled = enabled && !link->health.safe;
    if (enabled && tau != NULL) {
        auvmpc_alloc_info_t info;
        if (auvmpc_roll_alloc_commands(&link->roll, &link->alloc, tau, cmd, NULL, &info) == AUVMPC_OK) {
            link->last_info = info;
            if (info.saturated) {
                link->stats.alloc_saturated++;
            }
        } else {
            link->stats.alloc_errors++; /* cmd is zero: the thrusters stop */
            enabled = false;
        }
    }
    if (auvmpc_dc_publish_raw_command(&link->tx, cmd, AUVMPC_ALLOC_NTHR, AUVMPC_DC_PRIORITY_HIGH, frames, &n) !=
            AUVMPC_OK ||
        !can_link_send_frames(frames, n)) {
        link->stats.raw_command_overflow++;
        return;
    }
    memcpy(link->last_cmd, cmd, sizeof cmd);
    auvmpc_thr_health_command(&link->health, cmd, time_usec + 1u);
    link->last_time_usec = time_usec;
    link->stats.raw_commands++;
    if (enabled) {
        link->stats.raw_commands_enabled++;
    }
}

auvmpc_err_t auvmpc_can_link_set_vehicle(auvmpc_can_link_t *link, int preset)
{
    const auvmpc_vehicle_preset_t *p = auvmpc_vehicle_preset(preset);
    auvmpc_alloc_t a;
    if (link == NULL) {
        return AUVMPC_ERR_NULL;
    }
    if (!can_link_ok(link)) {
        return AUVMPC_ERR_STATE;
    }
    if (p == NULL || auvmpc_alloc_init(&a, p->thr, &p->curve) != AUVMPC_OK) {
        return AUVMPC_ERR_SETTING;
    }
    link->alloc = a;
    (void)auvmpc_roll_alloc_update(&link->roll, &link->alloc, p->six_dof != 0);
    auvmpc_thr_health_init(&link->health, NULL);
    link->health.cfg.cmd_max = p->curve.cmd_max;
    link->health.cfg.deadband = p->curve.deadband;
    return AUVMPC_OK;
}

void auvmpc_can_link_set_roll(auvmpc_can_link_t *link, float phi, float p)
{
    if (can_link_ok(link)) {
        (void)auvmpc_roll_alloc_demand(&link->roll, (auvmpc_real_t)phi, (auvmpc_real_t)p);
    }
}

void auvmpc_can_link_roll(void *ctx, float phi, float p)
{
    auvmpc_can_link_set_roll((auvmpc_can_link_t *)ctx, phi, p);
}

void auvmpc_can_link_set_detection(auvmpc_can_link_t *link, bool on)
{
    if (can_link_ok(link)) {
        link->detect = on;
    }
}

bool auvmpc_can_link_health(const void *ctx, uint32_t *version, uint8_t *failed, bool *safe, float tau_min[5],
                            float tau_max[5])
{
    const auvmpc_can_link_t *link = (const auvmpc_can_link_t *)ctx;
    auvmpc_real_t lo[AUVMPC_NDOF];
    auvmpc_real_t hi[AUVMPC_NDOF];
    int i;
    if (!can_link_ok(link) || version == NULL || failed == NULL || safe == NULL || tau_min == NULL ||
        tau_max == NULL || *version == link->health.applied ||
        auvmpc_roll_alloc_tau_limits(&link->roll, &link->alloc, lo, hi) != AUVMPC_OK) {
        return false; /* nothing new (the caller's version is the link's): O(1) */
    }
    *version = link->health.applied;
    *safe = link->health.safe;
    *failed = 0u;
    for (i = 0; i < AUVMPC_THR_N; ++i) {
        if (link->health.state[i] != (uint8_t)AUVMPC_THR_OK) {
            *failed = (uint8_t)(*failed | (1u << i));
        }
    }
    for (i = 0; i < AUVMPC_NDOF; ++i) {
        tau_min[i] = (float)lo[i];
        tau_max[i] = (float)hi[i];
    }
    return true;
}

const auvmpc_can_link_esc_t *auvmpc_can_link_esc(const auvmpc_can_link_t *link, uint8_t index)
{
    if (!can_link_ok(link) || index >= AUVMPC_ALLOC_NTHR) {
        return NULL;
    }
    return &link->esc[index];
}

unsigned auvmpc_can_link_esc_report(const auvmpc_can_link_t *link, uint8_t first, uint64_t now_us,
                                    int32_t rpm[4], float voltage[4], float current[4])
{
    unsigned fresh = 0;
    unsigned k;
    if (rpm == NULL || voltage == NULL || current == NULL) {
        return 0;
    }
    for (k = 0; k < 4u; ++k) {
        rpm[k] = 0;
        voltage[k] = 0.0f;
        current[k] = 0.0f;
    }
    if (!can_link_ok(link) || (first != 0u && first != 4u)) {
        return 0;
    }
    for (k = 0; k < 4u; ++k) {
        const auvmpc_can_link_esc_t *e = &link->esc[first + k];
        if (e->seen && now_us - e->rx_us <= AUVMPC_CAN_LINK_ESC_STALE_US) {
            rpm[k] = e->status.rpm;
            voltage[k] = e->status.voltage;
            current[k] = e->status.current;
            fresh++;
        }
    }
    return fresh;
}

unsigned auvmpc_can_link_esc_telemetry(const void *ctx, uint8_t first, uint64_t now_us, int32_t rpm[4],
                                       float voltage[4], float current[4])
{
    return auvmpc_can_link_esc_report((const auvmpc_can_link_t *)ctx, first, now_us, rpm, voltage, current);
}
