/*
 * The DroneCAN side of the bxCAN frame program (tests/c/bxcan_dc_frames.c):
 * transfers built and reassembled by firmware/app/dronecan.c and
 * dronecan_msg.c, handed over as plain frames, so that the program's driver
 * side (can_frame.h) and this side (dronecan.h) never share a translation
 * unit.
 */
#ifndef BXCAN_DC_H
#define BXCAN_DC_H

#include <stddef.h>
#include <stdint.h>

/** A 29-bit frame. */
typedef struct {
    uint32_t id;
    uint8_t len;
    uint8_t data[8];
} bxdc_frame_t;

#define BXDC_FRAMES_MAX 10

/** RawCommand of n commands from node. @return frames, -1 on error. */
int bxdc_raw_command(uint8_t node, const int16_t *cmd, size_t n, bxdc_frame_t out[BXDC_FRAMES_MAX]);
/** NodeStatus from node. */
int bxdc_node_status(uint8_t node, uint32_t uptime, bxdc_frame_t out[BXDC_FRAMES_MAX]);
/** esc.Status from node. */
int bxdc_esc_status(uint8_t node, uint8_t esc_index, int32_t rpm, float voltage, bxdc_frame_t out[BXDC_FRAMES_MAX]);
/** GetNodeInfo request from node to dest with transfer id tid. */
int bxdc_get_node_info_request(uint8_t node, uint8_t dest, uint8_t tid, bxdc_frame_t out[BXDC_FRAMES_MAX]);
/** GetNodeInfo response from node to dest (tid of the request). */
int bxdc_get_node_info_response(uint8_t node, uint8_t dest, uint8_t tid, uint32_t uptime, const char *name,
                                bxdc_frame_t out[BXDC_FRAMES_MAX]);

/** The receiver of node: subscribed to esc.Status, NodeStatus, GetNodeInfo. */
void bxdc_rx_init(uint8_t node);
/** Give it a frame. @return 1 when it completed a transfer (then *dtid,
 *  *service, *source, *tid describe it), 0 otherwise. */
int bxdc_rx_frame(const bxdc_frame_t *f, uint64_t now_us, uint16_t *dtid, int *service, uint8_t *source, uint8_t *tid);

#endif /* BXCAN_DC_H */
