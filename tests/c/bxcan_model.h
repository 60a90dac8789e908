/*
 * A register-level model of the STM32F405 bxCAN controller, written from the
 * reference manual RM0090, for host tests of firmware/drivers/stm32/bxcan.c.
 *
 * The driver reads and writes `model.regs`, a plain auvmpc_bxcan_regs_t; the
 * model acts on those writes when it is synchronised (bxcan_model_sync(),
 * which the driver's hook calls after every command write and in every
 * iteration of a bounded wait) and moves frames when the test steps the bus
 * (bxcan_bus_step(): one frame time, or one occurrence of 11 recessive bits
 * when nothing is sent).
 *
 * Modelled: the SLEEP/SLAK and INRQ/INAK handshakes (with a latency, and
 * faults: INAK never set, INAK never cleared); the three mailboxes (TXRQ,
 * TME, RQCP, TXOK, TERR, ABRQ, TSR CODE and LOW; id priority or request
 * order by TXFP; NART); the two FIFOs of three frames (FMP, FULL, FOVR, RFOM
 * release, RFLM); filter banks of 32-bit scale in mask and list mode with
 * FIFO assignment, activation, FINIT and the filter match index; ESR with
 * TEC/REC, LEC, EWGF/EPVF/BOFF by the rules of ISO 11898-1 fault confinement
 * (+8 per transmit error, -1 per success, no increment of an error-passive
 * transmitter's ack error); an abort that loses against a frame already on
 * the wire (abort_on_wire); bus-off and its recovery after 128 occurrences
 * of 11 recessive bits (at once with ABOM, after an INRQ set/clear without);
 * loopback (LBKM). Not modelled: 16-bit filter scale, time-triggered mode,
 * interrupts, wake-up, bit-level timing (BTR is stored, not used).
 *
 * Write detection: MCR and TIxR are compared with what the model saw last;
 * the registers with write-1-to-clear bits (MSR, TSR, RFxR, ESR) are
 * published with a reserved bit set (a mark), so a write by the driver,
 * which never sets reserved bits, is seen even when it repeats the value.
 * The mark also checks that the driver masks reserved bits it reads.
 */
#ifndef BXCAN_MODEL_H
#define BXCAN_MODEL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "bxcan.h"

#define BXCAN_MODEL_NODES_MAX 3
#define BXCAN_BUS_LOG_MAX 512
#define BXCAN_BUS_EXT_MAX 32

typedef struct bxcan_bus bxcan_bus_t;

/** A frame as the model keeps it (register words). */
typedef struct {
    uint32_t ir, dtr, dlr, dhr;
} bxcan_model_msg_t;

typedef struct {
    auvmpc_bxcan_regs_t regs;   /**< what the driver sees */
    /* true state */
    uint32_t mcr_seen;
    uint32_t msr, tsr, rfr[2], esr;
    bool pending[3];
    uint32_t req_order[3];
    uint32_t req_seq;
    bxcan_model_msg_t txmsg[3];
    bxcan_model_msg_t fifo[2][3];
    unsigned fifo_n[2];
    unsigned tec, rec, lec;
    bool bus_off, recovery_armed, init_seen_in_bus_off;
    unsigned recovery_count;
    unsigned mode_wait;         /**< syncs left before MSR follows MCR */
    /* knobs */
    unsigned latency;           /**< syncs before INAK/SLAK follow (default 2) */
    bool never_inak;            /**< INRQ is never acknowledged (no clock) */
    bool never_leave;           /**< INAK never clears: no 11 recessive bits */
    bool abort_on_wire;         /**< the next aborted mailbox is already on the wire: the abort
                                     loses, the frame completes (TXOK) at the next bus step */
    int on_wire;                /**< that mailbox, -1 none */
    /* ground truth for the tests */
    uint32_t fifo_lost[2];      /**< frames lost to overrun */
    uint32_t tx_ok, tx_errors;  /**< completed transmissions, failed attempts */
    uint32_t syncs;
    bxcan_bus_t *bus;
} bxcan_model_t;

/** Faults of the bus. */
typedef enum {
    BXCAN_FAULT_NONE = 0,
    BXCAN_FAULT_BIT = 1 /**< every transmission of a modelled node fails with a bit error */
} bxcan_fault_t;

/** One frame seen on the bus. */
typedef struct {
    auvmpc_can_frame_t frame;
    int sender; /**< node index, -1 for an injected frame */
} bxcan_bus_entry_t;

struct bxcan_bus {
    bxcan_model_t *node[BXCAN_MODEL_NODES_MAX];
    int n_nodes;
    bool external_ack;  /**< an external node acknowledges every frame */
    bxcan_fault_t fault;
    auvmpc_can_frame_t ext[BXCAN_BUS_EXT_MAX]; /**< frames of an external node, sent in id order */
    int n_ext;
    bxcan_bus_entry_t log[BXCAN_BUS_LOG_MAX];
    int n_log;
    uint32_t steps;
};

/** Reset a model to the register reset values of RM0090 (sleep mode). */
void bxcan_model_reset(bxcan_model_t *m);

/** Act on the driver's writes and advance the handshakes by one tick. */
void bxcan_model_sync(bxcan_model_t *m);

/** auvmpc_bxcan_hook_t for the driver: ctx is a bxcan_model_t. */
void bxcan_model_hook(void *ctx);

/** Start an empty bus (external node acking by default). */
void bxcan_bus_init(bxcan_bus_t *bus);

/** Attach a model to the bus. */
void bxcan_bus_attach(bxcan_bus_t *bus, bxcan_model_t *m);

/** Queue a frame from the external node. */
void bxcan_bus_inject(bxcan_bus_t *bus, const auvmpc_can_frame_t *f);

/** One frame time: arbitration among pending mailboxes and injected frames,
 *  transmission, acknowledgement, reception. @return true when a frame (or a
 *  failed attempt) used the bus, false when it was idle (11 recessive bits). */
bool bxcan_bus_step(bxcan_bus_t *bus);

/** Step until the bus has been idle once (or n steps). @return steps made. */
int bxcan_bus_run(bxcan_bus_t *bus, int n);

/** Receive errors seen by a node: REC += inc each, LEC = code. */
void bxcan_model_rx_errors(bxcan_model_t *m, unsigned n, unsigned inc, unsigned code);

/** Whether a frame would be accepted by the node's filters, and where. */
bool bxcan_model_accepts(const bxcan_model_t *m, const auvmpc_can_frame_t *f, unsigned *fifo, unsigned *fmi);

#endif /* BXCAN_MODEL_H */
