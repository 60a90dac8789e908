/**
 * @file dronecan.h
 * @brief DroneCAN (UAVCAN v0) on CAN 2.0B for the thruster link: frame ids,
 *        tail bytes, multi-frame transfers with the transfer CRC, transfer ids
 *        per subject, a receiver that reassembles transfers and drops (and
 *        counts) bad frames, and the codecs of the three data types the
 *        firmware speaks:
 *
 *   - uavcan.equipment.esc.RawCommand (1030): int14[<=20] cmd, out.
 *   - uavcan.equipment.esc.Status     (1034): in, one per ESC.
 *   - uavcan.protocol.NodeStatus      (341):  both ways, 1 Hz.
 *
 * Wire format (docs/dronecan.md): 29-bit id = priority(5) | type(16) |
 * service(1)=0 | source(7) for messages; priority(5) | type(8) | request(1)
 * | dest(7) | service(1)=1 | source(7) for services. Every frame ends with a
 * tail byte start(1) | end(1) | toggle(1) | transfer id(5). A payload of more
 * than 7 bytes is split over 7-byte chunks, preceded by the CRC-16-CCITT
 * (poly 0x1021, init 0xFFFF) of the payload, seeded with the 8 little-endian
 * bytes of the data type signature. Fields are bit-packed MSB first, values
 * wider than 8 bits in little-endian byte order; the last dynamic array of
 * a type omits its length (tail array optimization).
 *
 * Out-of-range field values are saturated, as DSDL's default cast mode says.
 *
 * Memory: every object is caller-owned with compile-time sizes; no heap, no
 * I/O, no clock (the caller passes timestamps). Nothing here blocks.
 */
#ifndef AUVMPC_DRONECAN_H
#define AUVMPC_DRONECAN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "auvmpc/config.h"
#include "can_frame.h"

/* auvmpc_can_frame_t: can_frame.h (every frame of DroneCAN is extended). */

/** Largest 29-bit identifier. */
#define AUVMPC_CAN_EXT_ID_MAX 0x1FFFFFFF

/** Transfer priorities: 0 is the highest, 31 the lowest. */
#define AUVMPC_DC_PRIORITY_HIGHEST 0
#define AUVMPC_DC_PRIORITY_HIGH 8
#define AUVMPC_DC_PRIORITY_MEDIUM 16
#define AUVMPC_DC_PRIORITY_LOW 24
#define AUVMPC_DC_PRIORITY_LOWEST 31

/** Largest payload of a transfer handled here, bytes. */
#define AUVMPC_DC_PAYLOAD_MAX 64
/** Frames of the largest transfer: ceil((64 + 2 CRC bytes) / 7). */
#define AUVMPC_DC_FRAMES_MAX 10

/** Tail byte bits. */
#define AUVMPC_DC_TAIL_START 0x80
#define AUVMPC_DC_TAIL_END 0x40
#define AUVMPC_DC_TAIL_TOGGLE 0x20
#define AUVMPC_DC_TAIL_TID_MASK 0x1F

/** Reassembly gives up on a transfer that is not complete after this long
 *  (the DroneCAN transfer timeout), microseconds. */
#define AUVMPC_DC_TRANSFER_TIMEOUT_US 2000000

/** uavcan.equipment.esc.RawCommand */
#define AUVMPC_DC_RAW_COMMAND_DTID 1030
#define AUVMPC_DC_RAW_COMMAND_SIGNATURE 0x217F5C87D7EC951DULL
#define AUVMPC_DC_RAW_COMMAND_CMD_MAX 20   /**< elements */
#define AUVMPC_DC_RAW_COMMAND_BYTES_MAX 35 /**< ceil(20 * 14 / 8) */
/** uavcan.equipment.esc.Status */
#define AUVMPC_DC_ESC_STATUS_DTID 1034
#define AUVMPC_DC_ESC_STATUS_SIGNATURE 0xA9AF28AEA2FBB254ULL
#define AUVMPC_DC_ESC_STATUS_BYTES 14      /**< 110 bits */
/** uavcan.protocol.NodeStatus */
#define AUVMPC_DC_NODE_STATUS_DTID 341
#define AUVMPC_DC_NODE_STATUS_SIGNATURE 0x0F0868D0C1A7C6F1ULL
#define AUVMPC_DC_NODE_STATUS_BYTES 7      /**< 56 bits */
/** uavcan.protocol.GetNodeInfo (service): request empty, response below. */
#define AUVMPC_DC_GET_NODE_INFO_DTID 1
#define AUVMPC_DC_GET_NODE_INFO_SIGNATURE 0xEE468A8121C46A9EULL
/** Longest node name the firmware sends (the DSDL allows 80; the payload buffer fits this). */
#define AUVMPC_DC_NODE_NAME_MAX 20

/** NodeStatus health and mode values. */
#define AUVMPC_DC_HEALTH_OK 0
#define AUVMPC_DC_HEALTH_WARNING 1
#define AUVMPC_DC_HEALTH_ERROR 2
#define AUVMPC_DC_HEALTH_CRITICAL 3
#define AUVMPC_DC_MODE_OPERATIONAL 0
#define AUVMPC_DC_MODE_INITIALIZATION 1
#define AUVMPC_DC_MODE_MAINTENANCE 2
#define AUVMPC_DC_MODE_SOFTWARE_UPDATE 3
#define AUVMPC_DC_MODE_OFFLINE 7

/* ------------------------------------------------------------------ ids */

/** The fields of a 29-bit DroneCAN frame identifier. */
typedef struct {
    uint8_t priority;       /**< 0..31 */
    bool service;           /**< service transfer (request or response) */
    bool request;           /**< service only: request (true) or response */
    uint16_t data_type_id;  /**< message 0..65535 (anonymous: 0..3); service 0..255 */
    uint8_t source_node;    /**< 1..127; 0: anonymous message */
    uint8_t dest_node;      /**< service only, 1..127 */
    uint16_t discriminator; /**< anonymous message only, 0..16383 */
} auvmpc_dc_id_t;

/**
 * Pack identifier fields into a 29-bit CAN id.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_SETTING when a field is out
 *         of its range (then *can_id = 0). O(1).
 */
auvmpc_err_t auvmpc_dc_id_pack(const auvmpc_dc_id_t *id, uint32_t *can_id);

/**
 * Unpack a 29-bit CAN id. Fields that the frame kind does not carry are 0.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_SETTING when can_id has bits
 *         above bit 28 (then *id is zeroed). O(1).
 */
auvmpc_err_t auvmpc_dc_id_unpack(uint32_t can_id, auvmpc_dc_id_t *id);

/** A tail byte; transfer_id is taken modulo 32. O(1). */
uint8_t auvmpc_dc_tail(bool start, bool end, bool toggle, uint8_t transfer_id);

/* ------------------------------------------------------------------ CRC */

/**
 * Continue a CRC-16-CCITT (poly 0x1021, no reflection, no final xor) over
 * len bytes. data may be NULL only when len is 0. O(8 len).
 */
uint16_t auvmpc_dc_crc_add(uint16_t crc, const uint8_t *data, size_t len);

/**
 * The seed of a transfer CRC: the CRC from 0xFFFF over the 8 little-endian
 * bytes of the data type signature. O(64).
 */
uint16_t auvmpc_dc_crc_seed(uint64_t signature);

/* ------------------------------------------------------- transmission */

/**
 * Split one transfer into frames: single frame when len <= 7, else
 * CRC + payload in 7-byte chunks with toggling tail bytes.
 * @param id packed with auvmpc_dc_id_pack (ranges checked).
 * @param signature data type signature (seeds the CRC).
 * @param transfer_id 0..31 (taken modulo 32).
 * @param payload len bytes; NULL only when len is 0.
 * @param frames out, room for AUVMPC_DC_FRAMES_MAX frames.
 * @param n_frames out, frames written.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_DIMENSION when len >
 *         AUVMPC_DC_PAYLOAD_MAX; AUVMPC_ERR_SETTING for a bad id or an
 *         anonymous transfer that does not fit one frame. On error
 *         *n_frames = 0. Cost O(len). Memory: the frames only.
 */
auvmpc_err_t auvmpc_dc_frames_from_transfer(const auvmpc_dc_id_t *id, uint64_t signature, uint8_t transfer_id,
                                            const uint8_t *payload, size_t len,
                                            auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX], size_t *n_frames);

/** Subjects (message data types) a publisher keeps transfer ids for. */
#define AUVMPC_DC_TX_SUBJECTS_MAX 8

/** A publishing node: its id and one transfer-id counter per subject. */
typedef struct {
    uint8_t node_id;                                    /**< 1..127 */
    uint8_t n_subjects;                                 /**< counters in use */
    uint16_t subject_dtid[AUVMPC_DC_TX_SUBJECTS_MAX];   /**< data type of each counter */
    uint8_t next_tid[AUVMPC_DC_TX_SUBJECTS_MAX];        /**< next transfer id, 0..31 */
    uint32_t transfers;                                 /**< transfers published */
    uint32_t frames;                                    /**< frames produced */
} auvmpc_dc_tx_t;

/**
 * Start a publisher. @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_SETTING
 * when node_id is not 1..127. O(1).
 */
auvmpc_err_t auvmpc_dc_tx_init(auvmpc_dc_tx_t *tx, uint8_t node_id);

/**
 * Publish a message: frames of one transfer with the subject's next
 * transfer id (then incremented modulo 32).
 * @return as auvmpc_dc_frames_from_transfer(); AUVMPC_ERR_DIMENSION also
 *         when a new subject does not fit AUVMPC_DC_TX_SUBJECTS_MAX.
 *         On error no transfer id is used. Cost O(len + subjects).
 */
auvmpc_err_t auvmpc_dc_tx_publish(auvmpc_dc_tx_t *tx, uint16_t data_type_id, uint64_t signature, uint8_t priority,
                                  const uint8_t *payload, size_t len,
                                  auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX], size_t *n_frames);

/* ------------------------------------------------------------ codecs */

/** uavcan.equipment.esc.RawCommand: one command per ESC, -8192..8191. */
typedef struct {
    uint8_t n;                                  /**< elements, 0..20 */
    int16_t cmd[AUVMPC_DC_RAW_COMMAND_CMD_MAX]; /**< saturated to int14 when encoded */
} auvmpc_dc_raw_command_t;

/** uavcan.equipment.esc.Status. */
typedef struct {
    uint32_t error_count;
    float voltage;            /**< V, float16 on the wire (saturated to +-65504) */
    float current;            /**< A, float16 */
    float temperature;        /**< K, float16 */
    int32_t rpm;              /**< int18: -131072..131071 */
    uint8_t power_rating_pct; /**< uint7: 0..127 */
    uint8_t esc_index;        /**< uint5: 0..31, index into RawCommand.cmd */
} auvmpc_dc_esc_status_t;

/** uavcan.protocol.NodeStatus. */
typedef struct {
    uint32_t uptime_sec;
    uint8_t health;   /**< uint2, AUVMPC_DC_HEALTH_* */
    uint8_t mode;     /**< uint3, AUVMPC_DC_MODE_* */
    uint8_t sub_mode; /**< uint3 */
    uint16_t vendor_specific_status_code;
} auvmpc_dc_node_status_t;

/**
 * Serialize a RawCommand (tail array: no length field; 14 bits per element).
 * @param buf out, cap bytes; AUVMPC_DC_RAW_COMMAND_BYTES_MAX always suffice.
 * @param len out, bytes written: ceil(14 n / 8).
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_DIMENSION when n > 20 or
 *         the bytes do not fit cap. O(n).
 */
auvmpc_err_t auvmpc_dc_raw_command_encode(const auvmpc_dc_raw_command_t *msg, uint8_t *buf, size_t cap,
                                          size_t *len);

/**
 * Deserialize a RawCommand: floor(8 len / 14) elements.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_DIMENSION when more than 20
 *         elements, or when 8 or more bits are left over (not the padding of
 *         a valid encoding). On error msg->n = 0. O(len).
 */
auvmpc_err_t auvmpc_dc_raw_command_decode(const uint8_t *buf, size_t len, auvmpc_dc_raw_command_t *msg);

/**
 * Serialize an esc.Status into exactly AUVMPC_DC_ESC_STATUS_BYTES bytes.
 * Floats are rounded to float16 as libuavcan does (ties away from zero);
 * NaN stays NaN. @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_DIMENSION
 * when cap < 14. O(1).
 */
auvmpc_err_t auvmpc_dc_esc_status_encode(const auvmpc_dc_esc_status_t *msg, uint8_t *buf, size_t cap, size_t *len);

/**
 * Deserialize an esc.Status. @return AUVMPC_OK; AUVMPC_ERR_NULL;
 * AUVMPC_ERR_DIMENSION when len != 14 (msg is then zeroed). O(1).
 */
auvmpc_err_t auvmpc_dc_esc_status_decode(const uint8_t *buf, size_t len, auvmpc_dc_esc_status_t *msg);

/** uavcan.protocol.GetNodeInfo response (hardware certificate empty). */
typedef struct {
    auvmpc_dc_node_status_t status;
    uint8_t sw_major, sw_minor;  /**< software version */
    uint8_t hw_major, hw_minor;  /**< hardware version */
    uint8_t unique_id[16];       /**< all zeros: not available */
    const char *name;            /**< reverse-domain name, 1..AUVMPC_DC_NODE_NAME_MAX characters */
} auvmpc_dc_node_info_t;

/**
 * Serialize a GetNodeInfo response: NodeStatus, SoftwareVersion (no optional
 * fields), HardwareVersion (unique id, empty certificate with its 8-bit
 * length), the name as the tail array.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_DIMENSION when cap is short
 *         or the name is empty or longer than AUVMPC_DC_NODE_NAME_MAX.
 * Cost O(name). Memory: buf only.
 */
auvmpc_err_t auvmpc_dc_node_info_encode(const auvmpc_dc_node_info_t *msg, uint8_t *buf, size_t cap, size_t *len);

/** Serialize a NodeStatus into AUVMPC_DC_NODE_STATUS_BYTES bytes.
 *  @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_DIMENSION when cap < 7. O(1). */
auvmpc_err_t auvmpc_dc_node_status_encode(const auvmpc_dc_node_status_t *msg, uint8_t *buf, size_t cap,
                                          size_t *len);

/** Deserialize a NodeStatus. @return AUVMPC_OK; AUVMPC_ERR_NULL;
 *  AUVMPC_ERR_DIMENSION when len != 7 (msg is then zeroed). O(1). */
auvmpc_err_t auvmpc_dc_node_status_decode(const uint8_t *buf, size_t len, auvmpc_dc_node_status_t *msg);

/** float <-> IEEE half, as on the wire (the rounding of libuavcan). O(1). */
uint16_t auvmpc_dc_f16_from_float(float value);
float auvmpc_dc_float_from_f16(uint16_t half);

/**
 * Encode and publish a RawCommand of n commands in one call (what the
 * firmware does after every ODOMETRY).
 * @return as auvmpc_dc_raw_command_encode() and auvmpc_dc_tx_publish().
 */
auvmpc_err_t auvmpc_dc_publish_raw_command(auvmpc_dc_tx_t *tx, const int16_t *cmd, size_t n, uint8_t priority,
                                           auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX], size_t *n_frames);

/** Encode and publish a NodeStatus (one frame). @return as above. */
auvmpc_err_t auvmpc_dc_publish_node_status(auvmpc_dc_tx_t *tx, const auvmpc_dc_node_status_t *status,
                                           uint8_t priority, auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX],
                                           size_t *n_frames);

/* ----------------------------------------------------------- reception */

/** Data types a receiver accepts, and transfers it reassembles at once. */
#define AUVMPC_DC_RX_TYPES_MAX 8
#define AUVMPC_DC_RX_SESSIONS_MAX 16

/** What happened to one frame given to auvmpc_dc_rx_accept(). */
typedef enum {
    AUVMPC_DC_RX_PENDING = 0,     /**< part of a transfer still in progress */
    AUVMPC_DC_RX_TRANSFER = 1,    /**< completed a transfer: *out is valid */
    AUVMPC_DC_RX_IGNORED = 2,     /**< not for us: type not subscribed, service for another node, anonymous */
    AUVMPC_DC_RX_BAD_CRC = 3,     /**< last frame of a transfer whose CRC did not match: dropped */
    AUVMPC_DC_RX_BAD_TOGGLE = 4,  /**< toggle bit out of sequence: transfer dropped */
    AUVMPC_DC_RX_BAD_ORDER = 5,   /**< no start of transfer, another transfer id, or a restart: dropped */
    AUVMPC_DC_RX_MALFORMED = 6,   /**< empty or short frame, id above 29 bits: dropped */
    AUVMPC_DC_RX_OVERFLOW = 7,    /**< payload longer than the type allows: transfer dropped */
    AUVMPC_DC_RX_NO_SESSION = 8,  /**< no longer returned: with every slot busy the oldest transfer is
                                       dropped instead (counted in stats.no_session) and the frame taken */
    AUVMPC_DC_RX_TIMEOUT = 9      /**< continued a transfer older than the timeout: dropped */
} auvmpc_dc_rx_outcome_t;

/** Name of an outcome ("transfer", "bad_crc", ...); static, never NULL. */
const char *auvmpc_dc_rx_outcome_str(auvmpc_dc_rx_outcome_t outcome);

/** Counters of a receiver, one per outcome. */
typedef struct {
    uint32_t frames;     /**< every frame given to auvmpc_dc_rx_accept() */
    uint32_t transfers;  /**< AUVMPC_DC_RX_TRANSFER */
    uint32_t ignored;
    uint32_t bad_crc;
    uint32_t bad_toggle;
    uint32_t bad_order;
    uint32_t malformed;
    uint32_t overflow;
    uint32_t no_session; /**< transfers dropped to make room for a new one (all slots busy) */
    uint32_t timeout;
} auvmpc_dc_rx_stats_t;

/** A complete transfer as delivered by the receiver. */
typedef struct {
    auvmpc_dc_id_t id;                       /**< unpacked frame id (priority of the first frame) */
    uint8_t transfer_id;                     /**< 0..31 */
    uint64_t timestamp_us;                   /**< now_us of its first frame */
    uint16_t len;                            /**< payload bytes */
    uint8_t payload[AUVMPC_DC_PAYLOAD_MAX];  /**< without the transfer CRC */
} auvmpc_dc_transfer_t;

/** A subscription (internal to the receiver). */
typedef struct {
    uint16_t data_type_id;
    bool service;
    uint16_t crc_seed;
    uint16_t max_len;
} auvmpc_dc_rx_type_t;

/** A transfer being reassembled (internal to the receiver). */
typedef struct {
    bool active;
    uint32_t key;                 /**< can id without the priority bits */
    uint8_t transfer_id;
    bool toggle;                  /**< expected toggle of the next frame */
    uint8_t type_index;
    uint16_t len;                 /**< bytes in buf, CRC included */
    uint64_t started_us;
    uint8_t priority;
    uint8_t buf[AUVMPC_DC_PAYLOAD_MAX + 2];
} auvmpc_dc_rx_session_t;

/** A receiver: subscriptions, reassembly slots and counters. */
typedef struct {
    uint8_t node_id;   /**< services addressed to other nodes are ignored; 0: none accepted */
    uint8_t n_types;
    auvmpc_dc_rx_type_t types[AUVMPC_DC_RX_TYPES_MAX];
    auvmpc_dc_rx_session_t sessions[AUVMPC_DC_RX_SESSIONS_MAX];
    auvmpc_dc_rx_stats_t stats;
    uint32_t magic;
} auvmpc_dc_rx_t;

/**
 * Start a receiver with no subscriptions.
 * @param node_id 1..127, or 0 to accept no service transfers.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_SETTING (node_id > 127). O(sessions).
 */
auvmpc_err_t auvmpc_dc_rx_init(auvmpc_dc_rx_t *rx, uint8_t node_id);

/**
 * Accept transfers of a data type.
 * @param max_len largest payload of the type in bytes, 0..AUVMPC_DC_PAYLOAD_MAX.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_STATE (not initialised);
 *         AUVMPC_ERR_SETTING (max_len, or a service type id above 255);
 *         AUVMPC_ERR_DIMENSION (AUVMPC_DC_RX_TYPES_MAX reached). O(types).
 */
auvmpc_err_t auvmpc_dc_rx_subscribe(auvmpc_dc_rx_t *rx, uint16_t data_type_id, bool service, uint64_t signature,
                                    uint16_t max_len);

/**
 * Give one received frame to the receiver. Bad frames are dropped and counted
 * in rx->stats; they never disturb other transfers in progress.
 * @param now_us the caller's clock (timeouts, timestamps).
 * @param out filled when *outcome is AUVMPC_DC_RX_TRANSFER.
 * @param outcome out: what happened to the frame.
 * @return AUVMPC_OK (whatever the outcome); AUVMPC_ERR_NULL;
 *         AUVMPC_ERR_STATE (not initialised). Cost O(sessions + types + 8),
 *         plus O(len) CRC on the last frame. Memory: none beyond *rx, *out.
 */
auvmpc_err_t auvmpc_dc_rx_accept(auvmpc_dc_rx_t *rx, const auvmpc_can_frame_t *frame, uint64_t now_us,
                                 auvmpc_dc_transfer_t *out, auvmpc_dc_rx_outcome_t *outcome);

#endif /* AUVMPC_DRONECAN_H */
