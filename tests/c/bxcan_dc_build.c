/*
 * DroneCAN transfers for the bxCAN frame program, built with the firmware's
 * own encoders (firmware/app/dronecan.c, dronecan_msg.c). See bxcan_dc.h.
 */
#include "bxcan_dc.h"

#include <string.h>

#include "dronecan.h"

/* frames and n are read after err was computed (the caller's call is
 * sequenced before this function runs, not the reading of n): n by pointer. */
static int copy_out(auvmpc_err_t err, const auvmpc_can_frame_t *frames, const size_t *np, bxdc_frame_t *out)
{
    size_t i, n = *np;
    if (err != AUVMPC_OK) {
        return -1;
    }
    for (i = 0; i < n; ++i) {
        out[i].id = frames[i].id;
        out[i].len = frames[i].len;
        memcpy(out[i].data, frames[i].data, 8u);
    }
    return (int)n;
}

int bxdc_raw_command(uint8_t node, const int16_t *cmd, size_t n, bxdc_frame_t out[BXDC_FRAMES_MAX])
{
    auvmpc_dc_tx_t tx;
    auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX];
    size_t nf = 0;
    if (auvmpc_dc_tx_init(&tx, node) != AUVMPC_OK) {
        return -1;
    }
    return copy_out(auvmpc_dc_publish_raw_command(&tx, cmd, n, AUVMPC_DC_PRIORITY_HIGH, frames, &nf), frames, &nf,
                    out);
}

int bxdc_node_status(uint8_t node, uint32_t uptime, bxdc_frame_t out[BXDC_FRAMES_MAX])
{
    auvmpc_dc_tx_t tx;
    auvmpc_dc_node_status_t st;
    auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX];
    size_t nf = 0;
    memset(&st, 0, sizeof st);
    st.uptime_sec = uptime;
    st.health = AUVMPC_DC_HEALTH_OK;
    st.mode = AUVMPC_DC_MODE_OPERATIONAL;
    st.vendor_specific_status_code = 0x1234u;
    if (auvmpc_dc_tx_init(&tx, node) != AUVMPC_OK) {
        return -1;
    }
    return copy_out(auvmpc_dc_publish_node_status(&tx, &st, AUVMPC_DC_PRIORITY_LOW, frames, &nf), frames, &nf, out);
}

int bxdc_esc_status(uint8_t node, uint8_t esc_index, int32_t rpm, float voltage, bxdc_frame_t out[BXDC_FRAMES_MAX])
{
    auvmpc_dc_tx_t tx;
    auvmpc_dc_esc_status_t st;
    uint8_t buf[AUVMPC_DC_ESC_STATUS_BYTES];
    size_t len = 0, nf = 0;
    auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX];
    memset(&st, 0, sizeof st);
    st.esc_index = esc_index;
    st.rpm = rpm;
    st.voltage = voltage;
    st.current = 1.5f;
    st.temperature = 300.0f;
    st.power_rating_pct = 40u;
    st.error_count = 7u;
    if (auvmpc_dc_tx_init(&tx, node) != AUVMPC_OK ||
        auvmpc_dc_esc_status_encode(&st, buf, sizeof buf, &len) != AUVMPC_OK) {
        return -1;
    }
    return copy_out(auvmpc_dc_tx_publish(&tx, AUVMPC_DC_ESC_STATUS_DTID, AUVMPC_DC_ESC_STATUS_SIGNATURE,
                                         AUVMPC_DC_PRIORITY_MEDIUM, buf, len, frames, &nf),
                    frames, &nf, out);
}

static int service(uint8_t node, uint8_t dest, uint8_t tid, bool request, const uint8_t *payload, size_t len,
                   bxdc_frame_t *out)
{
    auvmpc_dc_id_t id;
    auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX];
    size_t nf = 0;
    memset(&id, 0, sizeof id);
    id.priority = AUVMPC_DC_PRIORITY_LOW;
    id.service = true;
    id.request = request;
    id.data_type_id = AUVMPC_DC_GET_NODE_INFO_DTID;
    id.source_node = node;
    id.dest_node = dest;
    return copy_out(auvmpc_dc_frames_from_transfer(&id, AUVMPC_DC_GET_NODE_INFO_SIGNATURE, tid, payload, len, frames,
                                                   &nf),
                    frames, &nf, out);
}

int bxdc_get_node_info_request(uint8_t node, uint8_t dest, uint8_t tid, bxdc_frame_t out[BXDC_FRAMES_MAX])
{
    return service(node, dest, tid, true, NULL, 0u, out);
}

int bxdc_get_node_info_response(uint8_t node, uint8_t dest, uint8_t tid, uint32_t uptime, const char *name,
                                bxdc_frame_t out[BXDC_FRAMES_MAX])
{
    auvmpc_dc_node_info_t info;
    uint8_t buf[AUVMPC_DC_PAYLOAD_MAX];
    size_t len = 0;
    memset(&info, 0, sizeof info);
    info.status.uptime_sec = uptime;
    info.status.mode = AUVMPC_DC_MODE_OPERATIONAL;
    info.sw_major = 1u;
    info.sw_minor = 2u;
    info.hw_major = 3u;
    info.hw_minor = 4u;
    info.name = name;
    if (auvmpc_dc_node_info_encode(&info, buf, sizeof buf, &len) != AUVMPC_OK) {
        return -1;
    }
    return service(node, dest, tid, false, buf, len, out);
}

static auvmpc_dc_rx_t rx;

void bxdc_rx_init(uint8_t node)
{
    (void)auvmpc_dc_rx_init(&rx, node);
    (void)auvmpc_dc_rx_subscribe(&rx, AUVMPC_DC_ESC_STATUS_DTID, false, AUVMPC_DC_ESC_STATUS_SIGNATURE,
                                 AUVMPC_DC_ESC_STATUS_BYTES);
    (void)auvmpc_dc_rx_subscribe(&rx, AUVMPC_DC_NODE_STATUS_DTID, false, AUVMPC_DC_NODE_STATUS_SIGNATURE,
                                 AUVMPC_DC_NODE_STATUS_BYTES);
    (void)auvmpc_dc_rx_subscribe(&rx, AUVMPC_DC_GET_NODE_INFO_DTID, true, AUVMPC_DC_GET_NODE_INFO_SIGNATURE, 0u);
}

int bxdc_rx_frame(const bxdc_frame_t *f, uint64_t now_us, uint16_t *dtid, int *service_out, uint8_t *source,
                  uint8_t *tid)
{
    static auvmpc_dc_transfer_t out;
    auvmpc_can_frame_t cf;
    auvmpc_dc_rx_outcome_t outcome = AUVMPC_DC_RX_IGNORED;
    memset(&cf, 0, sizeof cf);
    cf.id = f->id;
#ifdef AUVMPC_CAN_FRAME_H /* dronecan.h on the seam's frame type */
    cf.extended = true;
#endif
    cf.len = f->len;
    memcpy(cf.data, f->data, 8u);
    if (auvmpc_dc_rx_accept(&rx, &cf, now_us, &out, &outcome) != AUVMPC_OK || outcome != AUVMPC_DC_RX_TRANSFER) {
        return 0;
    }
    *dtid = out.id.data_type_id;
    *service_out = out.id.service ? 1 : 0;
    *source = out.id.source_node;
    *tid = out.transfer_id;
    return 1;
}
