/**
 * @file bxcan.h
 * @brief Driver of the STM32F405/407 bxCAN controller (reference manual
 *        RM0090, "Controller area network (bxCAN)"), on a pointer to its
 *        register block so that the same source runs on the part (CAN1 at
 *        0x40006400, CAN2 at 0x40006800) and on the host against a
 *        register-level model (tests/c/bxcan_model.c).
 *
 * What it does (docs/firmware-stm32-drivers.md has the reasons):
 *   - the initialisation handshake: leave sleep (SLEEP/SLAK), enter
 *     initialisation (INRQ/INAK), program, leave (INAK cleared after 11
 *     recessive bits); every wait is bounded and a timeout is a clear error;
 *   - bit timing computed from the APB1 clock and the bit rate (BRP, TS1,
 *     TS2, SJW; sample point as near 87.5 % as the clock allows; a bit rate
 *     the clock cannot make exactly is refused);
 *   - 32-bit filter banks in mask mode, each routed to FIFO 0 or FIFO 1; the
 *     DroneCAN set of the thruster node is built by
 *     auvmpc_bxcan_dronecan_filters();
 *   - transmission by identifier priority (TXFP = 0) through the three
 *     mailboxes, fed from a software queue ordered by (identifier, order of
 *     submission): the mailboxes never hold two frames with the same id (the
 *     hardware would send those by mailbox number, not in order), and a new
 *     frame that outranks every pending one while all three mailboxes are
 *     busy aborts the lowest-priority mailbox (ABRQ), whose frame goes back
 *     to the queue (the inner priority inversion);
 *   - both receive FIFOs drained into one software ring (FMP, RFOM), FIFO
 *     overruns (FOVR) counted;
 *   - error counters (TEC, REC, LEC) and the error state (ESR EWGF/EPVF/BOFF)
 *     mapped to auvmpc_can_state_t; bus-off recovered by the hardware
 *     (ABOM = 1: after 128 occurrences of 11 recessive bits).
 *
 * Polling: auvmpc_bxcan_poll() is called from the main loop (or from one
 * interrupt context, with send/receive not called concurrently). Memory: the
 * caller owns one auvmpc_bxcan_t (static); nothing is allocated. Every loop
 * is bounded by a constant (queue sizes) or by cfg.wait_max.
 */
#ifndef AUVMPC_BXCAN_H
#define AUVMPC_BXCAN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "can_frame.h"

/* ------------------------------------------------------------ registers */

/** One transmit mailbox (RM0090 CAN_TIxR, TDTxR, TDLxR, TDHxR). */
typedef struct {
    uint32_t TIR;  /**< identifier, IDE, RTR, TXRQ */
    uint32_t TDTR; /**< DLC, TGT, time stamp */
    uint32_t TDLR; /**< data bytes 0..3 */
    uint32_t TDHR; /**< data bytes 4..7 */
} auvmpc_bxcan_tx_mailbox_t;

/** One receive FIFO's output mailbox (CAN_RIxR, RDTxR, RDLxR, RDHxR). */
typedef struct {
    uint32_t RIR;  /**< identifier, IDE, RTR */
    uint32_t RDTR; /**< DLC, filter match index, time stamp */
    uint32_t RDLR; /**< data bytes 0..3 */
    uint32_t RDHR; /**< data bytes 4..7 */
} auvmpc_bxcan_rx_mailbox_t;

/** One filter bank (CAN_FiR1, CAN_FiR2). */
typedef struct {
    uint32_t FR1; /**< identifier (32-bit scale) */
    uint32_t FR2; /**< mask (mask mode) or second identifier (list mode) */
} auvmpc_bxcan_filter_bank_t;

/** Number of filter banks (shared by CAN1 and CAN2, in CAN1's block). */
#define AUVMPC_BXCAN_FILTER_BANKS 28u

/** The bxCAN register block, offsets of RM0090's CAN register map. */
typedef struct {
    uint32_t MCR;                                  /**< 0x000 master control */
    uint32_t MSR;                                  /**< 0x004 master status */
    uint32_t TSR;                                  /**< 0x008 transmit status */
    uint32_t RF0R;                                 /**< 0x00C receive FIFO 0 */
    uint32_t RF1R;                                 /**< 0x010 receive FIFO 1 */
    uint32_t IER;                                  /**< 0x014 interrupt enable */
    uint32_t ESR;                                  /**< 0x018 error status */
    uint32_t BTR;                                  /**< 0x01C bit timing */
    uint32_t reserved0[88];                        /**< 0x020..0x17F */
    auvmpc_bxcan_tx_mailbox_t tx[3];               /**< 0x180..0x1AF */
    auvmpc_bxcan_rx_mailbox_t rx[2];               /**< 0x1B0..0x1CF */
    uint32_t reserved1[12];                        /**< 0x1D0..0x1FF */
    uint32_t FMR;                                  /**< 0x200 filter master */
    uint32_t FM1R;                                 /**< 0x204 filter mode (0 mask, 1 list) */
    uint32_t reserved2;                            /**< 0x208 */
    uint32_t FS1R;                                 /**< 0x20C filter scale (1: 32-bit) */
    uint32_t reserved3;                            /**< 0x210 */
    uint32_t FFA1R;                                /**< 0x214 filter FIFO assignment */
    uint32_t reserved4;                            /**< 0x218 */
    uint32_t FA1R;                                 /**< 0x21C filter activation */
    uint32_t reserved5[8];                         /**< 0x220..0x23F */
    auvmpc_bxcan_filter_bank_t filter[AUVMPC_BXCAN_FILTER_BANKS]; /**< 0x240..0x31F */
} auvmpc_bxcan_regs_t;

/** Base addresses on the STM32F405/407 (APB1). */
#define AUVMPC_BXCAN1_BASE 0x40006400u
#define AUVMPC_BXCAN2_BASE 0x40006800u

/* MCR */
#define AUVMPC_BXCAN_MCR_INRQ (1u << 0)
#define AUVMPC_BXCAN_MCR_SLEEP (1u << 1)
#define AUVMPC_BXCAN_MCR_TXFP (1u << 2)
#define AUVMPC_BXCAN_MCR_RFLM (1u << 3)
#define AUVMPC_BXCAN_MCR_NART (1u << 4)
#define AUVMPC_BXCAN_MCR_AWUM (1u << 5)
#define AUVMPC_BXCAN_MCR_ABOM (1u << 6)
#define AUVMPC_BXCAN_MCR_TTCM (1u << 7)
#define AUVMPC_BXCAN_MCR_RESET (1u << 15)
#define AUVMPC_BXCAN_MCR_DBF (1u << 16)
/* MSR */
#define AUVMPC_BXCAN_MSR_INAK (1u << 0)
#define AUVMPC_BXCAN_MSR_SLAK (1u << 1)
#define AUVMPC_BXCAN_MSR_ERRI (1u << 2)
#define AUVMPC_BXCAN_MSR_WKUI (1u << 3)
#define AUVMPC_BXCAN_MSR_SLAKI (1u << 4)
/* TSR: per mailbox m, the flags are shifted by 8 m */
#define AUVMPC_BXCAN_TSR_RQCP(m) (1u << (8u * (m)))
#define AUVMPC_BXCAN_TSR_TXOK(m) (2u << (8u * (m)))
#define AUVMPC_BXCAN_TSR_ALST(m) (4u << (8u * (m)))
#define AUVMPC_BXCAN_TSR_TERR(m) (8u << (8u * (m)))
#define AUVMPC_BXCAN_TSR_ABRQ(m) (0x80u << (8u * (m)))
#define AUVMPC_BXCAN_TSR_CODE_SHIFT 24u
#define AUVMPC_BXCAN_TSR_CODE_MASK (3u << 24)
#define AUVMPC_BXCAN_TSR_TME(m) (1u << (26u + (m)))
#define AUVMPC_BXCAN_TSR_LOW(m) (1u << (29u + (m)))
/* RFxR */
#define AUVMPC_BXCAN_RFR_FMP_MASK 3u
#define AUVMPC_BXCAN_RFR_FULL (1u << 3)
#define AUVMPC_BXCAN_RFR_FOVR (1u << 4)
#define AUVMPC_BXCAN_RFR_RFOM (1u << 5)
/* ESR */
#define AUVMPC_BXCAN_ESR_EWGF (1u << 0)
#define AUVMPC_BXCAN_ESR_EPVF (1u << 1)
#define AUVMPC_BXCAN_ESR_BOFF (1u << 2)
#define AUVMPC_BXCAN_ESR_LEC_SHIFT 4u
#define AUVMPC_BXCAN_ESR_LEC_MASK (7u << 4)
#define AUVMPC_BXCAN_ESR_TEC_SHIFT 16u
#define AUVMPC_BXCAN_ESR_REC_SHIFT 24u
/* BTR */
#define AUVMPC_BXCAN_BTR_BRP_MASK 0x3FFu
#define AUVMPC_BXCAN_BTR_TS1_SHIFT 16u
#define AUVMPC_BXCAN_BTR_TS2_SHIFT 20u
#define AUVMPC_BXCAN_BTR_SJW_SHIFT 24u
#define AUVMPC_BXCAN_BTR_LBKM (1u << 30)
#define AUVMPC_BXCAN_BTR_SILM (1u << 31)
/* TIxR / RIxR */
#define AUVMPC_BXCAN_TIR_TXRQ (1u << 0)
#define AUVMPC_BXCAN_IR_RTR (1u << 1)
#define AUVMPC_BXCAN_IR_IDE (1u << 2)
#define AUVMPC_BXCAN_IR_EXID_SHIFT 3u
#define AUVMPC_BXCAN_IR_STID_SHIFT 21u
/* RDTxR */
#define AUVMPC_BXCAN_RDTR_FMI_SHIFT 8u
/* FMR */
#define AUVMPC_BXCAN_FMR_FINIT (1u << 0)
#define AUVMPC_BXCAN_FMR_CAN2SB_SHIFT 8u
#define AUVMPC_BXCAN_FMR_CAN2SB_MASK (0x3Fu << 8)

/** Register-layout identifier word (TIxR, RIxR, FiRx in 32-bit scale) of a
 *  frame id: extended ids in EXID[28:0] with IDE, standard in STID[10:0]. */
#define AUVMPC_BXCAN_ID_WORD(id, ext) \
    ((ext) ? ((((uint32_t)(id)) << AUVMPC_BXCAN_IR_EXID_SHIFT) | AUVMPC_BXCAN_IR_IDE) \
           : (((uint32_t)(id)) << AUVMPC_BXCAN_IR_STID_SHIFT))

/* -------------------------------------------------------------- results */

/** Result of the driver's set-up calls. */
typedef enum {
    AUVMPC_BXCAN_OK = 0,
    AUVMPC_BXCAN_ERR_NULL = -1,          /**< a required pointer was NULL */
    AUVMPC_BXCAN_ERR_TIMING = -2,        /**< the bit rate cannot be made exactly from the clock */
    AUVMPC_BXCAN_ERR_FILTER = -3,        /**< too many filters, bad bank range or FIFO number */
    AUVMPC_BXCAN_ERR_SLAK_TIMEOUT = -4,  /**< MSR.SLAK did not clear after SLEEP was cleared */
    AUVMPC_BXCAN_ERR_INAK_TIMEOUT = -5,  /**< MSR.INAK did not set after INRQ (no clock, held in reset) */
    AUVMPC_BXCAN_ERR_LEAVE_TIMEOUT = -6, /**< MSR.INAK did not clear: no 11 recessive bits (bus stuck) */
    AUVMPC_BXCAN_ERR_STATE = -7          /**< the driver was not initialised */
} auvmpc_bxcan_err_t;

/** Name of a result ("AUVMPC_BXCAN_ERR_INAK_TIMEOUT", ...); static, never NULL. O(1). */
const char *auvmpc_bxcan_err_str(auvmpc_bxcan_err_t err);

/* ----------------------------------------------------------- bit timing */

/** Bit timing in time quanta (tq), the values themselves (BTR holds them minus one). */
typedef struct {
    uint16_t brp;          /**< prescaler 1..1024: tq = brp / clock */
    uint8_t ts1;           /**< time segment 1 (propagation + phase 1), 1..16 tq */
    uint8_t ts2;           /**< time segment 2 (phase 2), 1..8 tq */
    uint8_t sjw;           /**< resynchronisation jump width, 1..4 tq (<= ts2) */
    uint16_t sample_permille; /**< sample point (1 + ts1) / (1 + ts1 + ts2), per mille */
} auvmpc_bxcan_timing_t;

/**
 * Bit timing for a bit rate from the controller clock (APB1): the bit of
 * 1 + ts1 + ts2 = 8..25 tq with an integer prescaler whose sample point is
 * nearest 87.5 % (ties: more tq per bit); sjw = 1.
 * 42 MHz and 1 Mbit/s give brp 3, ts1 11, ts2 2 (14 tq, 85.7 %).
 * @return AUVMPC_BXCAN_OK; AUVMPC_BXCAN_ERR_NULL; AUVMPC_BXCAN_ERR_TIMING when
 *         no prescaler gives the bit rate exactly, the rate is above
 *         1 Mbit/s (classic CAN) or a rate or clock is 0
 *         (then *t is zeroed). Cost O(18). Memory: none.
 */
auvmpc_bxcan_err_t auvmpc_bxcan_timing(uint32_t clock_hz, uint32_t bitrate, auvmpc_bxcan_timing_t *t);

/** The BTR value of a timing (SILM and LBKM clear). O(1). */
uint32_t auvmpc_bxcan_btr(const auvmpc_bxcan_timing_t *t);

/* -------------------------------------------------------------- filters */

/** One 32-bit filter in mask mode: a frame passes when
 *  (frame word & mask_word) == (id_word & mask_word), words in the register
 *  layout (AUVMPC_BXCAN_ID_WORD). */
typedef struct {
    uint32_t id;    /**< the identifier bits to match (29-bit for extended) */
    uint32_t mask;  /**< 1: the id bit must match; 0: any (same layout as id) */
    bool extended;  /**< match IDE = 1 (extended) or IDE = 0; IDE and RTR are always compared */
    uint8_t fifo;   /**< 0 or 1 */
} auvmpc_bxcan_filter_t;

/** Filters one controller may have (its banks). */
#define AUVMPC_BXCAN_FILTERS_MAX 14u

/** The DroneCAN filters of the thruster node. */
#define AUVMPC_BXCAN_DRONECAN_FILTERS 3u

/**
 * The DroneCAN filters of a node: esc.Status (1034) messages to FIFO 0,
 * NodeStatus (341) messages and GetNodeInfo requests addressed to node_id to
 * FIFO 1; priority and source node are free (mask 0), the data type, the
 * service bit (and request bit and destination of the service) are matched.
 * @param node_id 1..127 (others are clamped into that range).
 * @param out room for AUVMPC_BXCAN_DRONECAN_FILTERS. O(1). Memory: out only.
 */
void auvmpc_bxcan_dronecan_filters(uint8_t node_id, auvmpc_bxcan_filter_t out[AUVMPC_BXCAN_DRONECAN_FILTERS]);

/* --------------------------------------------------------------- driver */

/** A hook the driver calls after each register write that commands the
 *  peripheral and in each iteration of a bounded wait. NULL on the part; the
 *  host model uses it to act on the write at once, as the hardware does. */
typedef void (*auvmpc_bxcan_hook_t)(void *ctx);

/** Configuration, read by auvmpc_bxcan_init(). */
typedef struct {
    volatile auvmpc_bxcan_regs_t *regs;        /**< the controller (CAN1 or CAN2) */
    volatile auvmpc_bxcan_regs_t *filter_regs; /**< CAN1's block (filters live there); NULL: regs */
    uint8_t first_bank;       /**< first filter bank of this controller: 0 for CAN1, CAN2SB for CAN2 */
    uint8_t can2_start_bank;  /**< CAN2SB written to FMR (CAN1 only; 14 is the reset value) */
    uint32_t clock_hz;        /**< APB1 clock, e.g. 42000000 */
    uint32_t bitrate;         /**< e.g. 1000000 */
    uint32_t wait_max;        /**< iterations of each bounded wait (each reads MSR once) */
    bool loopback;            /**< BTR.LBKM (self test) */
    bool silent;              /**< BTR.SILM (listen only) */
    const auvmpc_bxcan_filter_t *filters; /**< n_filters of them; NULL with 0: accept all into FIFO 0 */
    uint8_t n_filters;        /**< 0..AUVMPC_BXCAN_FILTERS_MAX */
    auvmpc_bxcan_hook_t hook; /**< NULL on the part */
    void *hook_ctx;
} auvmpc_bxcan_config_t;

/** Frames of the software transmit queue (the three mailboxes included). */
#define AUVMPC_BXCAN_TXQ_LEN 16u
/** Frames of the software receive ring. */
#define AUVMPC_BXCAN_RXQ_LEN 32u

/** Counters of a driver. */
typedef struct {
    uint32_t tx_sent;        /**< frames whose mailbox reported TXOK */
    uint32_t tx_refused;     /**< send() refused: queue full or not initialised */
    uint32_t tx_preempted;   /**< mailboxes aborted to make room for a higher-priority frame */
    uint32_t tx_failed;      /**< mailbox completions without TXOK that were not our aborts */
    uint32_t rx_frames;      /**< frames taken out of the hardware FIFOs */
    uint32_t rx_fifo_overrun[2]; /**< FOVR events per FIFO (frames were lost in hardware) */
    uint32_t rx_ring_overrun;    /**< frames dropped because the software ring was full */
    uint32_t lec_events;     /**< new last-error codes seen in ESR (each poll re-arms LEC with 7) */
    uint32_t bus_off_events; /**< entries into bus-off */
    uint8_t last_lec;        /**< last error code 1..6 seen, 0 none */
    uint8_t tec;             /**< transmit error counter at the last poll */
    uint8_t rec;             /**< receive error counter at the last poll */
} auvmpc_bxcan_stats_t;

/** One frame of the transmit queue (internal). */
typedef struct {
    auvmpc_can_frame_t frame;
    uint32_t seq;     /**< submission order */
    int8_t mailbox;   /**< -1 queued, 0..2 in that mailbox */
    bool used;
    bool aborting;    /**< ABRQ written for its mailbox */
} auvmpc_bxcan_txslot_t;

/** A driver instance. */
typedef struct {
    volatile auvmpc_bxcan_regs_t *regs;
    auvmpc_bxcan_hook_t hook;
    void *hook_ctx;
    uint32_t wait_max;
    bool ready;               /**< initialised and running */
    bool was_bus_off;
    auvmpc_bxcan_timing_t timing;
    uint32_t next_seq;
    auvmpc_bxcan_txslot_t txq[AUVMPC_BXCAN_TXQ_LEN];
    int8_t mailbox_slot[3];   /**< slot index in each mailbox, -1 none */
    auvmpc_can_frame_t rxq[AUVMPC_BXCAN_RXQ_LEN];
    uint8_t rx_fifo_of[AUVMPC_BXCAN_RXQ_LEN]; /**< FIFO each ring frame came from */
    uint16_t rx_head;         /**< next write */
    uint16_t rx_tail;         /**< next read */
    uint8_t next_fifo;        /**< FIFO drained first by the next poll (alternates) */
    auvmpc_bxcan_stats_t stats;
} auvmpc_bxcan_t;

/**
 * Initialise a controller: reset the driver state, leave sleep mode, enter
 * initialisation mode, program MCR (TXFP = 0: id priority; ABOM = 1;
 * RFLM = 0: a full FIFO's last frame is overwritten; NART = 0; AWUM = 0;
 * DBF cleared), BTR from the clock and bit rate, the filter banks (FINIT
 * handshake of FMR; mask mode, 32-bit scale), then leave initialisation.
 * @return AUVMPC_BXCAN_OK; AUVMPC_BXCAN_ERR_NULL; AUVMPC_BXCAN_ERR_TIMING;
 *         AUVMPC_BXCAN_ERR_FILTER; AUVMPC_BXCAN_ERR_SLAK_TIMEOUT,
 *         _INAK_TIMEOUT, _LEAVE_TIMEOUT after cfg->wait_max reads of MSR.
 *         On error the controller is left in initialisation or sleep mode
 *         (off the bus) and the driver refuses frames.
 * Cost: O(wait_max) at most per handshake, O(filters). Memory: *d only.
 */
auvmpc_bxcan_err_t auvmpc_bxcan_init(auvmpc_bxcan_t *d, const auvmpc_bxcan_config_t *cfg);

/**
 * Queue a frame for transmission. It goes to a mailbox at once when one is
 * free and no pending mailbox holds the same id; when all three are busy and
 * it outranks (lower id) the lowest-priority pending frame, that mailbox is
 * aborted and the new frame takes it after the abort completes (next poll).
 * @return false (counted in tx_refused) when the driver is not initialised,
 *         the frame is invalid (len > 8, id too wide) or the queue is full.
 * Cost O(AUVMPC_BXCAN_TXQ_LEN). Memory: copies the frame into the queue.
 */
bool auvmpc_bxcan_send(auvmpc_bxcan_t *d, const auvmpc_can_frame_t *frame);

/**
 * Take the oldest received frame out of the software ring, draining the
 * hardware FIFOs first when the ring is empty.
 * @param fifo out (may be NULL): the FIFO it arrived in.
 * @return false when nothing was received. Cost O(1) (O(6) with a drain).
 */
bool auvmpc_bxcan_receive(auvmpc_bxcan_t *d, auvmpc_can_frame_t *frame, uint8_t *fifo);

/** Frames send() would accept now (0 when not initialised). O(AUVMPC_BXCAN_TXQ_LEN). */
size_t auvmpc_bxcan_tx_free(const auvmpc_bxcan_t *d);

/**
 * The error state from ESR (BOFF, EPVF, EWGF) and the counters; DOWN when not
 * initialised. Reads ESR once. O(1).
 */
auvmpc_can_state_t auvmpc_bxcan_state(auvmpc_bxcan_t *d);

/**
 * Service the controller: mailbox completions (RQCP/TXOK, aborts), refill the
 * mailboxes from the queue, drain both FIFOs into the ring (FOVR/FULL
 * counted and cleared), read ESR (TEC, REC, new LEC, bus-off entries).
 * Call it from the main loop at least as often as a FIFO (3 frames) fills.
 * Cost O(AUVMPC_BXCAN_TXQ_LEN + 6). Memory: none beyond *d.
 */
void auvmpc_bxcan_poll(auvmpc_bxcan_t *d);

/** The driver's counters (updated by poll). O(1). */
const auvmpc_bxcan_stats_t *auvmpc_bxcan_stats(const auvmpc_bxcan_t *d);

#endif /* AUVMPC_BXCAN_H */
