/**
 * @file can_link.h
 * @brief The firmware's DroneCAN thruster link: tau -> thrust allocation ->
 *        eight uavcan.equipment.esc.RawCommand elements after every
 *        ODOMETRY, uavcan.protocol.NodeStatus out at 1 Hz, esc.Status and
 *        NodeStatus in, all as CAN frames through the HAL's frame seam
 *        (hal.h: auvmpc_hal_can_send/receive/tx_free/state; the SLCAN
 *        byte-stream implementation is can_slcan.c, a CAN controller's
 *        driver is another). The call sequence is the one of
 *        docs/dronecan.md; docs/hil.md tells how hil_sim talks to it.
 *
 * How the application uses it (one object, caller-owned, static memory):
 *
 *     static auvmpc_can_link_t can;
 *     auvmpc_can_link_init(&can);                                  once, after auvmpc_app_init()
 *     auvmpc_app_set_actuator_sink(auvmpc_can_link_actuator, &can);
 *     auvmpc_can_link_poll(&can);                                  every poll of the main loop
 *
 * The actuator sink (app.h's auvmpc_app_actuator_fn) publishes exactly one
 * RawCommand per call: the allocated and quantized commands when enabled,
 * eight zeros otherwise. Lockstep (docs/design.md) rests on this: every ODOMETRY
 * the application accepts is answered by one RawCommand.
 *
 * Node ids: this node AUVMPC_CAN_LINK_NODE_ID; ESC i is expected as node
 * AUVMPC_CAN_LINK_ESC_NODE_BASE + i reporting esc_index i (any node may
 * report any index; the index is what counts, the node is recorded).
 *
 * Bad input: bad CAN frames are dropped and counted by the DroneCAN
 * receiver (its stats are in the object; malformed SLCAN lines are the SLCAN
 * seam's, can_slcan.h); an esc.Status whose esc_index is not one of ours, or whose
 * payload does not decode, is counted in esc_status_bad. None of them stops
 * the RawCommand stream.
 *
 * Memory: sizeof(auvmpc_can_link_t), about 2.7 kB on the Cortex-M4F (the
 * DroneCAN receiver's 16 reassembly slots are most of it); no heap, no I/O
 * beyond hal.h's CAN frames and clock.
 */
#ifndef AUVMPC_CAN_LINK_H
#define AUVMPC_CAN_LINK_H

#include <stdbool.h>
#include <stdint.h>

#include "auvmpc/alloc.h"
#include "roll_alloc.h"
#include "auvmpc/config.h"
#include "can_frame.h"
#include "dronecan.h"
#include "thruster_health.h"

/** DroneCAN node id of the firmware. */
#define AUVMPC_CAN_LINK_NODE_ID 10u
/** Node name answered to uavcan.protocol.GetNodeInfo. */
#define AUVMPC_CAN_LINK_NODE_NAME "org.auvmpc.fw"
/** Node id of ESC 0; ESC i is node base + i. */
#define AUVMPC_CAN_LINK_ESC_NODE_BASE 20u
/** NodeStatus period of this node on the HAL clock, microseconds. */
#define AUVMPC_CAN_LINK_NODE_STATUS_PERIOD_US 1000000u
/** An ESC whose last esc.Status is older than this (HAL clock) is stale. */
#define AUVMPC_CAN_LINK_ESC_STALE_US 2000000u
/** Frames taken from the HAL per auvmpc_can_link_poll() call at most (the
 *  bytes of 76 SLCAN frame lines were the old per-poll read bound, 2048). */
#define AUVMPC_CAN_LINK_RX_FRAMES_PER_POLL 76u

/** Counters of the link (the DroneCAN receiver and the HAL's CAN seam keep their own). */
typedef struct {
    uint32_t raw_commands;          /**< RawCommand transfers written to the stream */
    uint32_t raw_commands_enabled;  /**< of which with the allocated commands (not zeros) */
    uint32_t raw_command_overflow;  /**< RawCommands not sent: no empty transmit slot for all frames, or the bus cannot take them */
    uint32_t alloc_saturated;       /**< allocations that had to scale tau down */
    uint32_t alloc_errors;          /**< allocations refused (non-finite tau): zeros sent */
    uint32_t node_status_tx;        /**< NodeStatus transfers written */
    uint32_t node_status_overflow;  /**< NodeStatus not sent: no room */
    uint32_t esc_status_rx;         /**< esc.Status transfers accepted */
    uint32_t esc_status_bad;        /**< esc.Status that did not decode, named an index >= 8 or carried NaN/Inf */
    uint32_t node_status_rx;        /**< NodeStatus transfers received from other nodes */
    uint32_t frames_rx;             /**< frames taken from the HAL's CAN seam */
    uint32_t node_info_tx;          /**< GetNodeInfo responses written */
    uint32_t node_info_overflow;    /**< GetNodeInfo responses not sent: no room */
} auvmpc_can_link_stats_t;

/** What the link knows of one ESC. */
typedef struct {
    bool seen;                       /**< an esc.Status for this index has arrived */
    uint8_t node_id;                 /**< node that sent the last one */
    uint64_t rx_us;                  /**< HAL time of the last one */
    auvmpc_dc_esc_status_t status;   /**< the last esc.Status as decoded */
    bool node_seen;                  /**< a NodeStatus came from node base + index */
    auvmpc_dc_node_status_t node;    /**< the last such NodeStatus */
} auvmpc_can_link_esc_t;

/** The link: allocator, DroneCAN publisher and receiver, ESC table. */
typedef struct {
    auvmpc_alloc_t alloc;
    auvmpc_dc_tx_t tx;
    auvmpc_dc_rx_t rx;
    auvmpc_can_link_esc_t esc[AUVMPC_ALLOC_NTHR];
    int16_t last_cmd[AUVMPC_ALLOC_NTHR];   /**< commands of the last RawCommand */
    auvmpc_alloc_info_t last_info;         /**< allocation of the last enabled RawCommand */
    uint64_t last_time_usec;               /**< control clock of the last RawCommand */
    uint64_t next_node_status_us;          /**< HAL time of the next NodeStatus */
    auvmpc_can_link_stats_t stats;
    auvmpc_thr_health_t health;            /**< failed-thruster detection from esc.Status (thruster_health.h) */
    auvmpc_roll_alloc_t roll;              /**< the allocation's roll row (roll_alloc.h): a preset with six_dof */
    bool detect;                           /**< esc.Status feeds the detection (default; see set_detection) */
    uint8_t sw_major, sw_minor;            /**< software version in GetNodeInfo */
    uint8_t unique_id[16];                 /**< unique id in GetNodeInfo (zeros: not available) */
    uint32_t magic;
} auvmpc_can_link_t;

/**
 * Start the link: default layout and curve (alloc.h), DroneCAN node AUVMPC_CAN_LINK_NODE_ID subscribed
 * to esc.Status and NodeStatus. Does not register the actuator sink (the
 * caller does, see the file comment).
 * @param link out, not NULL.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; an error of auvmpc_alloc_init() or the
 *         DroneCAN inits (none with the defaults). On error the link is
 *         marked uninitialised and the other calls do nothing.
 * Cost: about 600 flops (the pseudo-inverse), once. Memory: *link only.
 */
auvmpc_err_t auvmpc_can_link_init(auvmpc_can_link_t *link);

/**
 * Take a vehicle preset's thruster layout and curve (vehicles.h; e.g. the
 * VEHICLE parameter at start-up): the allocator rebuilt, the thrusters'
 * health back to all healthy. Cost: as auvmpc_can_link_init's allocator.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL; AUVMPC_ERR_STATE (link not initialised);
 *         AUVMPC_ERR_SETTING (no such preset; the link is unchanged).
 */
auvmpc_err_t auvmpc_can_link_set_vehicle(auvmpc_can_link_t *link, int preset);

/**
 * The measured roll phi (rad) and roll rate p (rad/s) of a control step
 * (the application's ODOMETRY at each step): the roll row's demand K is
 * latched from them (auvmpc_roll_alloc_demand) and held, like tau, until the
 * next step. Without roll row (a preset without six_dof) it is unused. O(1).
 */
void auvmpc_can_link_set_roll(auvmpc_can_link_t *link, float phi, float p);

/**
 * auvmpc_can_link_set_roll in the shape of app.h's auvmpc_app_roll_fn (ctx:
 * the link): auvmpc_app_set_roll_sink(auvmpc_can_link_roll, &link). O(1).
 */
void auvmpc_can_link_roll(void *ctx, float phi, float p);

/**
 * Whether esc.Status reports feed the failed-thruster detection (on after
 * init). A port whose status path delivers reports late (the MPS2 image under
 * QEMU: its one-byte UART queues them for seconds) turns it off: a late report
 * of a rotor that was still spinning up reads as a dead one. The operator's
 * word (auvmpc_thr_health_operator on link->health) still works. O(1).
 */
void auvmpc_can_link_set_detection(auvmpc_can_link_t *link, bool on);

/**
 * The thrusters' health in the shape of app.h's auvmpc_app_health_fn (ctx: the
 * link): false at once when *version is already the version last applied to
 * the allocation; else that version, the failed mask, the safe state and
 * auvmpc_alloc_tau_limits of the remaining set. Register with
 * auvmpc_app_set_health_source(auvmpc_can_link_health, &link). Cost: O(1),
 * 100 flops on a change.
 */
bool auvmpc_can_link_health(const void *ctx, uint32_t *version, uint8_t *failed, bool *safe, float tau_min[5],
                            float tau_max[5]);

/**
 * The operator's word on thruster idx (0-based) in the shape of app.h's
 * auvmpc_app_thruster_word_fn (ctx: the link): auvmpc_thr_health_operator on
 * the link's health, so that the allocation and auvmpc_can_link_health follow
 * at the next command. false for a NULL link or an index beyond the
 * thrusters. Register with
 * auvmpc_app_set_thruster_word_sink(auvmpc_can_link_thruster_word, &link).
 * Cost: O(1). Memory: none.
 */
static inline bool auvmpc_can_link_thruster_word(void *ctx, unsigned idx, bool failed)
{
    auvmpc_can_link_t *link = (auvmpc_can_link_t *)ctx;
    if (link == NULL || idx >= (unsigned)AUVMPC_THR_N) {
        return false;
    }
    (void)auvmpc_thr_health_operator(&link->health, (int)idx, failed);
    return true;
}

/**
 * Service the CAN bus without waiting: take the frames that have arrived (at
 * most AUVMPC_CAN_LINK_RX_FRAMES_PER_POLL), reassemble DroneCAN transfers and record esc.Status / NodeStatus; send this node's
 * NodeStatus when its period has elapsed on the HAL clock.
 * Precondition: the HAL is up. Does nothing on an uninitialised link or NULL.
 * Cost: O(bytes read) plus one NodeStatus per second; bounded loops only.
 */
void auvmpc_can_link_poll(auvmpc_can_link_t *link);

/**
 * Node id (1..127, e.g. the CAN_NODE_ID parameter), software version and
 * 16-byte unique id of this node, answered to uavcan.protocol.GetNodeInfo
 * (the link answers every GetNodeInfo request addressed to its node id with
 * NodeStatus, this version, the unique id and AUVMPC_CAN_LINK_NODE_NAME).
 * Call once after auvmpc_can_link_init(): the transfer-id counters restart.
 * @return AUVMPC_OK; AUVMPC_ERR_NULL (uninitialised link, NULL id);
 *         AUVMPC_ERR_SETTING (node id out of range; the link is unchanged). O(1).
 */
auvmpc_err_t auvmpc_can_link_set_identity(auvmpc_can_link_t *link, uint8_t node_id, uint8_t sw_major,
                                          uint8_t sw_minor, const uint8_t unique_id[16]);

/**
 * The actuator sink of app.h (auvmpc_app_actuator_fn): allocate tau to the
 * eight thrusters (auvmpc_alloc_commands: direction-keeping saturation, the
 * inverse curve, quantization) when enabled, else command zero, and publish
 * one RawCommand of eight elements at high priority. When the HAL has no
 * free transmit slots for all of its frames nothing is queued (a transfer is
 * never cut in half) and raw_command_overflow counts it.
 * @param ctx an initialised auvmpc_can_link_t (NULL or uninitialised: ignored).
 * @param tau [X Y Z M N]; ignored when !enabled; NaN/Inf gives zeros and
 *        alloc_errors.
 * Cost: about 250 flops and 3 frames (SLCAN: 3 lines, 81 bytes). Memory: stack only.
 */
void auvmpc_can_link_actuator(void *ctx, const auvmpc_real_t tau[AUVMPC_NDOF], bool enabled,
                              uint64_t time_usec);

/**
 * One ESC's entry, for telemetry (MAVLink ESC_STATUS / ESC_INFO).
 * @param index 0..AUVMPC_ALLOC_NTHR-1.
 * @return NULL for a bad index, a NULL or uninitialised link. O(1).
 */
const auvmpc_can_link_esc_t *auvmpc_can_link_esc(const auvmpc_can_link_t *link, uint8_t index);

/**
 * Four ESCs in the shape of MAVLink's ESC_STATUS (index = first): rpm,
 * voltage and current of ESCs first..first+3 (zeros for ESCs not seen or
 * stale), so the application can send it without this file knowing MAVLink.
 * @param first 0 or 4.
 * @param now_us HAL time (staleness).
 * @return the number of these four ESCs with fresh data, 0..4; 0 and zeros
 *         for a bad first, a NULL or an uninitialised link. O(1).
 */
unsigned auvmpc_can_link_esc_report(const auvmpc_can_link_t *link, uint8_t first, uint64_t now_us,
                                    int32_t rpm[4], float voltage[4], float current[4]);

/**
 * auvmpc_can_link_esc_report() in the shape of app.h's auvmpc_app_esc_fn, so
 * that a port can register the link as the application's ESC telemetry
 * source: auvmpc_app_set_esc_source(auvmpc_can_link_esc_telemetry, &link).
 * @param ctx an auvmpc_can_link_t (NULL or uninitialised: zeros, returns 0).
 * @return as auvmpc_can_link_esc_report(). O(1).
 */
unsigned auvmpc_can_link_esc_telemetry(const void *ctx, uint8_t first, uint64_t now_us, int32_t rpm[4],
                                       float voltage[4], float current[4]);

#endif /* AUVMPC_CAN_LINK_H */
