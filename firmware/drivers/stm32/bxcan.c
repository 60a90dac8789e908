/*
 * bxCAN driver of the STM32F405/407 (RM0090), on a register block pointer:
 * the same source for the part and for the host model. See bxcan.h for the
 * behaviour and docs/firmware-stm32-drivers.md for the choices.
 */
#include "bxcan.h"

#include <string.h>

/* Bounded waits default to this many MSR reads (tens of microseconds to a
 * few milliseconds on the part; INAK needs 11 recessive bits, 11 us at
 * 1 Mbit/s, after the frame in progress). */
#define BXCAN_WAIT_DEFAULT 100000u

/* Largest identifiers. */
#define BXCAN_STD_MAX 0x7FFu
#define BXCAN_EXT_MAX 0x1FFFFFFFu

const char *auvmpc_bxcan_err_str(auvmpc_bxcan_err_t err)
{
    switch (err) {
    case AUVMPC_BXCAN_OK:
        return "AUVMPC_BXCAN_OK";
    case AUVMPC_BXCAN_ERR_NULL:
        return "AUVMPC_BXCAN_ERR_NULL";
    case AUVMPC_BXCAN_ERR_TIMING:
        return "AUVMPC_BXCAN_ERR_TIMING";
    case AUVMPC_BXCAN_ERR_FILTER:
        return "AUVMPC_BXCAN_ERR_FILTER";
    case AUVMPC_BXCAN_ERR_SLAK_TIMEOUT:
        return "AUVMPC_BXCAN_ERR_SLAK_TIMEOUT";
    case AUVMPC_BXCAN_ERR_INAK_TIMEOUT:
        return "AUVMPC_BXCAN_ERR_INAK_TIMEOUT";
    case AUVMPC_BXCAN_ERR_LEAVE_TIMEOUT:
        return "AUVMPC_BXCAN_ERR_LEAVE_TIMEOUT";
    case AUVMPC_BXCAN_ERR_STATE:
        return "AUVMPC_BXCAN_ERR_STATE";
    default:
        return "AUVMPC_BXCAN_ERR_UNKNOWN";
    }
}

/* ----------------------------------------------------------- bit timing */

auvmpc_bxcan_err_t auvmpc_bxcan_timing(uint32_t clock_hz, uint32_t bitrate, auvmpc_bxcan_timing_t *t)
{
    uint32_t ntq;
    uint32_t best_err = 0xFFFFFFFFu;
    if (t == NULL) {
        return AUVMPC_BXCAN_ERR_NULL;
    }
    memset(t, 0, sizeof *t);
    if (clock_hz == 0u || bitrate == 0u || bitrate > 1000000u) {
        return AUVMPC_BXCAN_ERR_TIMING; /* classic CAN: at most 1 Mbit/s */
    }
    /* From the most quanta per bit down: the first of equal sample-point
     * error is kept (finer resolution). */
    for (ntq = 25u; ntq >= 8u; --ntq) {
        uint64_t tq_rate = (uint64_t)bitrate * ntq;
        uint32_t brp, ts1, ts2, sp, err;
        if (tq_rate > clock_hz || (uint64_t)clock_hz % tq_rate != 0u) {
            continue;
        }
        brp = (uint32_t)((uint64_t)clock_hz / tq_rate);
        if (brp < 1u || brp > 1024u) {
            continue;
        }
        /* 1 + ts1 = round(0.875 ntq), within the segment ranges. */
        ts1 = (7u * ntq + 4u) / 8u - 1u;
        if (ts1 > 16u) {
            ts1 = 16u;
        }
        ts2 = ntq - 1u - ts1;
        if (ts2 > 8u) {
            ts2 = 8u;
            ts1 = ntq - 1u - ts2;
        }
        if (ts1 < 1u || ts1 > 16u || ts2 < 1u) {
            continue;
        }
        sp = (1000u * (1u + ts1) + ntq / 2u) / ntq;
        err = sp > 875u ? sp - 875u : 875u - sp;
        if (err < best_err) {
            best_err = err;
            t->brp = (uint16_t)brp;
            t->ts1 = (uint8_t)ts1;
            t->ts2 = (uint8_t)ts2;
            t->sjw = 1u;
            t->sample_permille = (uint16_t)sp;
        }
    }
    return best_err == 0xFFFFFFFFu ? AUVMPC_BXCAN_ERR_TIMING : AUVMPC_BXCAN_OK;
}

uint32_t auvmpc_bxcan_btr(const auvmpc_bxcan_timing_t *t)
{
    if (t == NULL || t->brp == 0u || t->ts1 == 0u || t->ts2 == 0u || t->sjw == 0u) {
        return 0u;
    }
    return ((uint32_t)(t->brp - 1u) & AUVMPC_BXCAN_BTR_BRP_MASK) |
           (((uint32_t)(t->ts1 - 1u) & 0xFu) << AUVMPC_BXCAN_BTR_TS1_SHIFT) |
           (((uint32_t)(t->ts2 - 1u) & 0x7u) << AUVMPC_BXCAN_BTR_TS2_SHIFT) |
           (((uint32_t)(t->sjw - 1u) & 0x3u) << AUVMPC_BXCAN_BTR_SJW_SHIFT);
}

/* -------------------------------------------------------------- filters */

void auvmpc_bxcan_dronecan_filters(uint8_t node_id, auvmpc_bxcan_filter_t out[AUVMPC_BXCAN_DRONECAN_FILTERS])
{
    /* DroneCAN ids: message = prio(5) | type(16) | service 0 (bit 7) | source(7);
     * service = prio(5) | type(8) | request (bit 15) | dest(7) | service 1 | source(7). */
    const uint32_t msg_mask = (0xFFFFu << 8) | (1u << 7);
    const uint32_t srv_mask = (0xFFu << 16) | (1u << 15) | (0x7Fu << 8) | (1u << 7);
    uint32_t node = node_id < 1u ? 1u : (node_id > 127u ? 127u : node_id);
    if (out == NULL) {
        return;
    }
    out[0].id = 1034u << 8; /* uavcan.equipment.esc.Status */
    out[0].mask = msg_mask;
    out[0].extended = true;
    out[0].fifo = 0u;
    out[1].id = 341u << 8; /* uavcan.protocol.NodeStatus */
    out[1].mask = msg_mask;
    out[1].extended = true;
    out[1].fifo = 1u;
    out[2].id = (1u << 16) | (1u << 15) | (node << 8) | (1u << 7); /* GetNodeInfo request to us */
    out[2].mask = srv_mask;
    out[2].extended = true;
    out[2].fifo = 1u;
}

/* -------------------------------------------------------------- helpers */

static void hook(const auvmpc_bxcan_t *d)
{
    if (d->hook != NULL) {
        d->hook(d->hook_ctx);
    }
}

/* Wait (bounded) until (MSR & mask) == want. */
static bool wait_msr(const auvmpc_bxcan_t *d, uint32_t mask, uint32_t want)
{
    uint32_t i;
    for (i = 0u; i < d->wait_max; ++i) {
        if ((d->regs->MSR & mask) == want) {
            return true;
        }
        hook(d);
    }
    return (d->regs->MSR & mask) == want;
}

/* The order of CAN arbitration: base id (11 bits), then a standard data frame
 * before an extended one, then the 18 extension bits. Lower wins. */
static uint32_t arb_key(const auvmpc_can_frame_t *f)
{
    if (f->extended) {
        return ((f->id >> 18) << 19) | (1u << 18) | (f->id & 0x3FFFFu);
    }
    return (f->id & BXCAN_STD_MAX) << 19;
}

static bool frame_valid(const auvmpc_can_frame_t *f)
{
    return f != NULL && f->len <= AUVMPC_CAN_FRAME_DATA_MAX && f->id <= (f->extended ? BXCAN_EXT_MAX : BXCAN_STD_MAX);
}

static uint32_t load_le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void store_le32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static auvmpc_bxcan_err_t check_filters(const auvmpc_bxcan_config_t *cfg, uint32_t *can2sb)
{
    uint32_t i, n = cfg->n_filters == 0u ? 1u : cfg->n_filters;
    uint32_t end;
    *can2sb = cfg->can2_start_bank == 0u ? 14u : cfg->can2_start_bank;
    if (cfg->n_filters > AUVMPC_BXCAN_FILTERS_MAX || (cfg->n_filters > 0u && cfg->filters == NULL) ||
        *can2sb > AUVMPC_BXCAN_FILTER_BANKS - 1u) {
        return AUVMPC_BXCAN_ERR_FILTER;
    }
    /* CAN1 owns banks [0, CAN2SB), CAN2 [CAN2SB, 28). */
    end = cfg->first_bank == 0u ? *can2sb : AUVMPC_BXCAN_FILTER_BANKS;
    if ((uint32_t)cfg->first_bank + n > end) {
        return AUVMPC_BXCAN_ERR_FILTER;
    }
    for (i = 0u; i < cfg->n_filters; ++i) {
        const auvmpc_bxcan_filter_t *f = &cfg->filters[i];
        if (f->fifo > 1u || f->id > (f->extended ? BXCAN_EXT_MAX : BXCAN_STD_MAX)) {
            return AUVMPC_BXCAN_ERR_FILTER;
        }
    }
    return AUVMPC_BXCAN_OK;
}

/* Program the filter banks of this controller (FINIT set around it). */
static void program_filters(const auvmpc_bxcan_config_t *cfg, uint32_t can2sb)
{
    volatile auvmpc_bxcan_regs_t *fr = cfg->filter_regs != NULL ? cfg->filter_regs : cfg->regs;
    uint32_t first = cfg->first_bank;
    uint32_t end = first == 0u ? can2sb : AUVMPC_BXCAN_FILTER_BANKS;
    uint32_t i, own = 0u;
    if (first == 0u) {
        fr->FMR = (fr->FMR & ~AUVMPC_BXCAN_FMR_CAN2SB_MASK) | (can2sb << AUVMPC_BXCAN_FMR_CAN2SB_SHIFT) |
                  AUVMPC_BXCAN_FMR_FINIT;
    } else {
        fr->FMR |= AUVMPC_BXCAN_FMR_FINIT;
    }
    for (i = first; i < end; ++i) {
        own |= 1u << i;
    }
    fr->FA1R &= ~own; /* every bank of this controller off first */
    for (i = 0u; i < (cfg->n_filters == 0u ? 1u : cfg->n_filters); ++i) {
        uint32_t b = first + i, bit = 1u << b;
        auvmpc_bxcan_filter_t all = { 0u, 0u, false, 0u };
        const auvmpc_bxcan_filter_t *f = cfg->n_filters == 0u ? &all : &cfg->filters[i];
        uint32_t id_word = AUVMPC_BXCAN_ID_WORD(f->id, f->extended);
        uint32_t mask_word = AUVMPC_BXCAN_ID_WORD(f->mask, f->extended) & ~AUVMPC_BXCAN_IR_IDE;
        if (cfg->n_filters > 0u) {
            mask_word |= AUVMPC_BXCAN_IR_IDE | AUVMPC_BXCAN_IR_RTR; /* data frames of that kind only */
        }
        fr->FM1R &= ~bit; /* mask mode */
        fr->FS1R |= bit;  /* one 32-bit filter */
        if (f->fifo == 1u) {
            fr->FFA1R |= bit;
        } else {
            fr->FFA1R &= ~bit;
        }
        fr->filter[b].FR1 = id_word;
        fr->filter[b].FR2 = mask_word;
        fr->FA1R |= bit;
    }
    fr->FMR &= ~AUVMPC_BXCAN_FMR_FINIT;
}

/* ----------------------------------------------------------------- init */

auvmpc_bxcan_err_t auvmpc_bxcan_init(auvmpc_bxcan_t *d, const auvmpc_bxcan_config_t *cfg)
{
    auvmpc_bxcan_err_t err;
    uint32_t can2sb, btr, i;
    if (d == NULL) {
        return AUVMPC_BXCAN_ERR_NULL;
    }
    memset(d, 0, sizeof *d);
    for (i = 0u; i < 3u; ++i) {
        d->mailbox_slot[i] = -1;
    }
    if (cfg == NULL || cfg->regs == NULL) {
        return AUVMPC_BXCAN_ERR_NULL;
    }
    d->regs = cfg->regs;
    d->hook = cfg->hook;
    d->hook_ctx = cfg->hook_ctx;
    d->wait_max = cfg->wait_max == 0u ? BXCAN_WAIT_DEFAULT : cfg->wait_max;
    /* Everything that can be refused is checked before the hardware is touched. */
    err = auvmpc_bxcan_timing(cfg->clock_hz, cfg->bitrate, &d->timing);
    if (err != AUVMPC_BXCAN_OK) {
        return err;
    }
    err = check_filters(cfg, &can2sb);
    if (err != AUVMPC_BXCAN_OK) {
        return err;
    }
    /* Leave sleep (the reset state) and request initialisation, one write. */
    d->regs->MCR = (d->regs->MCR & ~AUVMPC_BXCAN_MCR_SLEEP) | AUVMPC_BXCAN_MCR_INRQ;
    hook(d);
    if (!wait_msr(d, AUVMPC_BXCAN_MSR_SLAK, 0u)) {
        return AUVMPC_BXCAN_ERR_SLAK_TIMEOUT;
    }
    if (!wait_msr(d, AUVMPC_BXCAN_MSR_INAK, AUVMPC_BXCAN_MSR_INAK)) {
        return AUVMPC_BXCAN_ERR_INAK_TIMEOUT;
    }
    /* Id priority (TXFP 0), automatic bus-off recovery, FIFOs not locked,
     * automatic retransmission, no time-triggered mode, run in debug. */
    d->regs->MCR = AUVMPC_BXCAN_MCR_INRQ | AUVMPC_BXCAN_MCR_ABOM;
    hook(d);
    btr = auvmpc_bxcan_btr(&d->timing);
    if (cfg->loopback) {
        btr |= AUVMPC_BXCAN_BTR_LBKM;
    }
    if (cfg->silent) {
        btr |= AUVMPC_BXCAN_BTR_SILM;
    }
    d->regs->BTR = btr;
    d->regs->IER = 0u;
    program_filters(cfg, can2sb);
    hook(d);
    d->regs->MCR &= ~AUVMPC_BXCAN_MCR_INRQ;
    hook(d);
    if (!wait_msr(d, AUVMPC_BXCAN_MSR_INAK, 0u)) {
        return AUVMPC_BXCAN_ERR_LEAVE_TIMEOUT;
    }
    d->ready = true;
    return AUVMPC_BXCAN_OK;
}

/* ------------------------------------------------------------- transmit */

/* The queued (not in a mailbox) slot that goes first: lowest arbitration
 * key, then the oldest. -1 when none. */
static int best_queued(const auvmpc_bxcan_t *d)
{
    int best = -1;
    uint32_t i;
    for (i = 0u; i < AUVMPC_BXCAN_TXQ_LEN; ++i) {
        const auvmpc_bxcan_txslot_t *s = &d->txq[i];
        if (!s->used || s->mailbox >= 0) {
            continue;
        }
        if (best < 0) {
            best = (int)i;
        } else {
            uint32_t ka = arb_key(&s->frame), kb = arb_key(&d->txq[best].frame);
            if (ka < kb || (ka == kb && (int32_t)(s->seq - d->txq[best].seq) < 0)) {
                best = (int)i;
            }
        }
    }
    return best;
}

static void load_mailbox(auvmpc_bxcan_t *d, uint32_t m, int slot)
{
    volatile auvmpc_bxcan_tx_mailbox_t *mb = &d->regs->tx[m];
    const auvmpc_can_frame_t *f = &d->txq[slot].frame;
    uint8_t data[8] = { 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u };
    uint32_t idw = AUVMPC_BXCAN_ID_WORD(f->id, f->extended);
    memcpy(data, f->data, f->len);
    mb->TIR = idw; /* TXRQ clear while the mailbox is filled */
    mb->TDTR = f->len;
    mb->TDLR = load_le32(&data[0]);
    mb->TDHR = load_le32(&data[4]);
    mb->TIR = idw | AUVMPC_BXCAN_TIR_TXRQ;
    d->txq[slot].mailbox = (int8_t)m;
    d->mailbox_slot[m] = (int8_t)slot;
    hook(d);
}

/* Fill free mailboxes from the queue, in queue order; preempt when all three
 * are busy with frames the queue head outranks. */
static void tx_refill(auvmpc_bxcan_t *d)
{
    uint32_t round;
    for (round = 0u; round < 3u; ++round) {
        int best = best_queued(d);
        uint32_t m, key, tsr;
        int free_mb = -1, worst_mb = -1;
        bool aborting = false;
        if (best < 0) {
            return;
        }
        key = arb_key(&d->txq[best].frame);
        tsr = d->regs->TSR;
        for (m = 0u; m < 3u; ++m) {
            int s = d->mailbox_slot[m];
            if (s < 0) {
                if (free_mb < 0 && (tsr & AUVMPC_BXCAN_TSR_TME(m)) != 0u) {
                    free_mb = (int)m;
                }
                continue;
            }
            if (arb_key(&d->txq[s].frame) == key) {
                return; /* its predecessor of the same id goes first */
            }
            aborting = aborting || d->txq[s].aborting;
            if (worst_mb < 0 || arb_key(&d->txq[s].frame) > arb_key(&d->txq[d->mailbox_slot[worst_mb]].frame)) {
                worst_mb = (int)m;
            }
        }
        if (free_mb >= 0) {
            load_mailbox(d, (uint32_t)free_mb, best);
            continue;
        }
        /* All busy: abort the lowest-priority one if the head outranks it (one
         * abort at a time; its frame returns to the queue on completion). */
        if (!aborting && worst_mb >= 0 && key < arb_key(&d->txq[d->mailbox_slot[worst_mb]].frame)) {
            d->txq[d->mailbox_slot[worst_mb]].aborting = true;
            d->regs->TSR = AUVMPC_BXCAN_TSR_ABRQ((uint32_t)worst_mb);
            hook(d);
        }
        return;
    }
}

/* Mailbox completions (RQCP): sent, aborted back to the queue, or failed. */
static void tx_complete(auvmpc_bxcan_t *d)
{
    uint32_t tsr = d->regs->TSR, clear = 0u, m;
    for (m = 0u; m < 3u; ++m) {
        int s = d->mailbox_slot[m];
        if ((tsr & AUVMPC_BXCAN_TSR_RQCP(m)) == 0u) {
            continue;
        }
        clear |= AUVMPC_BXCAN_TSR_RQCP(m);
        if (s < 0) {
            continue;
        }
        if ((tsr & AUVMPC_BXCAN_TSR_TXOK(m)) != 0u) {
            d->stats.tx_sent++;
            d->txq[s].used = false;
        } else if (d->txq[s].aborting) {
            d->stats.tx_preempted++;
        } else {
            d->stats.tx_failed++;
            d->txq[s].used = false;
        }
        d->txq[s].mailbox = -1;
        d->txq[s].aborting = false;
        d->mailbox_slot[m] = -1;
    }
    if (clear != 0u) {
        d->regs->TSR = clear; /* rc_w1: clears RQCP, TXOK, ALST, TERR of those mailboxes */
        hook(d);
    }
}

bool auvmpc_bxcan_send(auvmpc_bxcan_t *d, const auvmpc_can_frame_t *frame)
{
    uint32_t i;
    if (d == NULL) {
        return false;
    }
    if (!d->ready || !frame_valid(frame)) {
        d->stats.tx_refused++;
        return false;
    }
    for (i = 0u; i < AUVMPC_BXCAN_TXQ_LEN; ++i) {
        if (!d->txq[i].used) {
            break;
        }
    }
    if (i == AUVMPC_BXCAN_TXQ_LEN) {
        tx_complete(d); /* room may have been made since the last poll */
        for (i = 0u; i < AUVMPC_BXCAN_TXQ_LEN && d->txq[i].used; ++i) {
        }
        if (i == AUVMPC_BXCAN_TXQ_LEN) {
            d->stats.tx_refused++;
            return false;
        }
    }
    d->txq[i].frame = *frame;
    d->txq[i].seq = d->next_seq++;
    d->txq[i].mailbox = -1;
    d->txq[i].used = true;
    d->txq[i].aborting = false;
    tx_refill(d);
    return true;
}

size_t auvmpc_bxcan_tx_free(const auvmpc_bxcan_t *d)
{
    size_t n = 0u;
    uint32_t i;
    if (d == NULL || !d->ready) {
        return 0u;
    }
    for (i = 0u; i < AUVMPC_BXCAN_TXQ_LEN; ++i) {
        n += d->txq[i].used ? 0u : 1u;
    }
    return n;
}

/* -------------------------------------------------------------- receive */

static void ring_push(auvmpc_bxcan_t *d, const auvmpc_can_frame_t *f, uint8_t fifo)
{
    uint16_t next = (uint16_t)((d->rx_head + 1u) % AUVMPC_BXCAN_RXQ_LEN);
    if (next == d->rx_tail) {
        d->stats.rx_ring_overrun++;
        return;
    }
    d->rxq[d->rx_head] = *f;
    d->rx_fifo_of[d->rx_head] = fifo;
    d->rx_head = next;
}

/* Take every frame (at most 3) out of one FIFO. */
static void drain_fifo(auvmpc_bxcan_t *d, uint32_t fifo)
{
    volatile uint32_t *rfr = fifo == 0u ? &d->regs->RF0R : &d->regs->RF1R;
    volatile auvmpc_bxcan_rx_mailbox_t *mb = &d->regs->rx[fifo];
    uint32_t v = *rfr, k, w;
    if ((v & (AUVMPC_BXCAN_RFR_FOVR | AUVMPC_BXCAN_RFR_FULL)) != 0u) {
        if ((v & AUVMPC_BXCAN_RFR_FOVR) != 0u) {
            d->stats.rx_fifo_overrun[fifo]++;
        }
        *rfr = v & (AUVMPC_BXCAN_RFR_FOVR | AUVMPC_BXCAN_RFR_FULL); /* rc_w1 */
        hook(d);
    }
    for (k = 0u; k < 3u; ++k) {
        auvmpc_can_frame_t f;
        uint32_t rir, dlc;
        uint8_t data[8];
        v = *rfr;
        if ((v & AUVMPC_BXCAN_RFR_FMP_MASK) == 0u || (v & AUVMPC_BXCAN_RFR_RFOM) != 0u) {
            return;
        }
        rir = mb->RIR;
        dlc = mb->RDTR & 0xFu;
        store_le32(&data[0], mb->RDLR);
        store_le32(&data[4], mb->RDHR);
        memset(&f, 0, sizeof f);
        f.extended = (rir & AUVMPC_BXCAN_IR_IDE) != 0u;
        f.id = f.extended ? (rir >> AUVMPC_BXCAN_IR_EXID_SHIFT) : (rir >> AUVMPC_BXCAN_IR_STID_SHIFT);
        f.len = (uint8_t)(dlc > 8u ? 8u : dlc);
        memcpy(f.data, data, f.len);
        *rfr = AUVMPC_BXCAN_RFR_RFOM; /* release the output mailbox */
        hook(d);
        d->stats.rx_frames++;
        if ((rir & AUVMPC_BXCAN_IR_RTR) == 0u) {
            ring_push(d, &f, (uint8_t)fifo);
        }
        /* The next frame is readable once the hardware cleared RFOM. */
        for (w = 0u; w < d->wait_max && (*rfr & AUVMPC_BXCAN_RFR_RFOM) != 0u; ++w) {
            hook(d);
        }
    }
}

static void rx_drain(auvmpc_bxcan_t *d)
{
    drain_fifo(d, d->next_fifo);
    drain_fifo(d, d->next_fifo ^ 1u);
    d->next_fifo ^= 1u;
}

bool auvmpc_bxcan_receive(auvmpc_bxcan_t *d, auvmpc_can_frame_t *frame, uint8_t *fifo)
{
    if (d == NULL || frame == NULL || !d->ready) {
        return false;
    }
    if (d->rx_head == d->rx_tail) {
        rx_drain(d);
        if (d->rx_head == d->rx_tail) {
            return false;
        }
    }
    *frame = d->rxq[d->rx_tail];
    if (fifo != NULL) {
        *fifo = d->rx_fifo_of[d->rx_tail];
    }
    d->rx_tail = (uint16_t)((d->rx_tail + 1u) % AUVMPC_BXCAN_RXQ_LEN);
    return true;
}

/* --------------------------------------------------------------- errors */

static void read_errors(auvmpc_bxcan_t *d)
{
    uint32_t esr = d->regs->ESR;
    uint32_t lec = (esr & AUVMPC_BXCAN_ESR_LEC_MASK) >> AUVMPC_BXCAN_ESR_LEC_SHIFT;
    bool boff = (esr & AUVMPC_BXCAN_ESR_BOFF) != 0u;
    d->stats.tec = (uint8_t)(esr >> AUVMPC_BXCAN_ESR_TEC_SHIFT);
    d->stats.rec = (uint8_t)(esr >> AUVMPC_BXCAN_ESR_REC_SHIFT);
    if (lec != 0u && lec != 7u) {
        d->stats.lec_events++;
        d->stats.last_lec = (uint8_t)lec;
        /* LEC = 7 (software): the hardware overwrites it with the next code,
         * or with 0 after the next frame without error. */
        d->regs->ESR = AUVMPC_BXCAN_ESR_LEC_MASK;
        hook(d);
    }
    if (boff && !d->was_bus_off) {
        d->stats.bus_off_events++;
    }
    d->was_bus_off = boff;
}

auvmpc_can_state_t auvmpc_bxcan_state(auvmpc_bxcan_t *d)
{
    uint32_t esr;
    if (d == NULL || !d->ready) {
        return AUVMPC_CAN_STATE_DOWN;
    }
    esr = d->regs->ESR;
    d->stats.tec = (uint8_t)(esr >> AUVMPC_BXCAN_ESR_TEC_SHIFT);
    d->stats.rec = (uint8_t)(esr >> AUVMPC_BXCAN_ESR_REC_SHIFT);
    if ((esr & AUVMPC_BXCAN_ESR_BOFF) != 0u) {
        return AUVMPC_CAN_STATE_BUS_OFF;
    }
    if ((esr & AUVMPC_BXCAN_ESR_EPVF) != 0u) {
        return AUVMPC_CAN_STATE_PASSIVE;
    }
    if ((esr & AUVMPC_BXCAN_ESR_EWGF) != 0u) {
        return AUVMPC_CAN_STATE_WARNING;
    }
    return AUVMPC_CAN_STATE_ACTIVE;
}

void auvmpc_bxcan_poll(auvmpc_bxcan_t *d)
{
    if (d == NULL || !d->ready) {
        return;
    }
    tx_complete(d);
    tx_refill(d);
    rx_drain(d);
    read_errors(d);
}

const auvmpc_bxcan_stats_t *auvmpc_bxcan_stats(const auvmpc_bxcan_t *d)
{
    return d == NULL ? NULL : &d->stats;
}
