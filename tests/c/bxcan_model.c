/*
 * Register-level model of bxCAN (RM0090); see bxcan_model.h.
 */
#include "bxcan_model.h"

#include <string.h>

/* Reserved bits used as write marks (read as 0 on the part). */
#define MARK_MSR (1u << 31)
#define MARK_TSR (1u << 4)
#define MARK_RFR (1u << 31)
#define MARK_ESR (1u << 3)

#define MSR_RESET 0x00000C02u
#define MCR_RESET 0x00010002u
#define TSR_RESET 0x1C000000u
#define BTR_RESET 0x01230000u
#define FMR_RESET 0x2A1C0E01u

#define TSR_MB_FLAGS(mb) (0xFu << (8u * (mb)))

static uint32_t key_of_word(uint32_t ir)
{
    if ((ir & AUVMPC_BXCAN_IR_IDE) != 0u) {
        uint32_t id = ir >> AUVMPC_BXCAN_IR_EXID_SHIFT;
        return ((id >> 18) << 19) | (1u << 18) | (id & 0x3FFFFu);
    }
    return (ir >> AUVMPC_BXCAN_IR_STID_SHIFT) << 19;
}

static void frame_of_msg(const bxcan_model_msg_t *g, auvmpc_can_frame_t *f)
{
    unsigned i;
    memset(f, 0, sizeof *f);
    f->extended = (g->ir & AUVMPC_BXCAN_IR_IDE) != 0u;
    f->id = f->extended ? g->ir >> AUVMPC_BXCAN_IR_EXID_SHIFT : g->ir >> AUVMPC_BXCAN_IR_STID_SHIFT;
    f->len = (uint8_t)((g->dtr & 0xFu) > 8u ? 8u : (g->dtr & 0xFu));
    for (i = 0; i < 4u; ++i) {
        f->data[i] = (uint8_t)(g->dlr >> (8u * i));
        f->data[4u + i] = (uint8_t)(g->dhr >> (8u * i));
    }
}

static void msg_of_frame(const auvmpc_can_frame_t *f, bxcan_model_msg_t *g)
{
    unsigned i;
    memset(g, 0, sizeof *g);
    g->ir = AUVMPC_BXCAN_ID_WORD(f->id, f->extended);
    g->dtr = f->len;
    for (i = 0; i < 4u; ++i) {
        g->dlr |= (uint32_t)f->data[i] << (8u * i);
        g->dhr |= (uint32_t)f->data[4u + i] << (8u * i);
    }
}

void bxcan_model_reset(bxcan_model_t *m)
{
    bxcan_bus_t *bus = m->bus;
    memset(m, 0, sizeof *m);
    m->bus = bus;
    m->latency = 2u;
    m->on_wire = -1;
    m->regs.MCR = MCR_RESET;
    m->mcr_seen = MCR_RESET;
    m->msr = MSR_RESET;
    m->tsr = TSR_RESET;
    m->regs.BTR = BTR_RESET;
    m->regs.FMR = FMR_RESET;
    /* filter bank registers are undefined after reset: not zero here */
    memset((void *)m->regs.filter, 0xA5, sizeof m->regs.filter);
    m->regs.MSR = m->msr | MARK_MSR;
    m->regs.TSR = m->tsr | MARK_TSR;
    m->regs.RF0R = MARK_RFR;
    m->regs.RF1R = MARK_RFR;
    m->regs.ESR = MARK_ESR;
}

/* ------------------------------------------------------------ filters */

/* Filter numbers of a bank in its FIFO (RM0090 filter match index). */
static unsigned bank_numbers(const auvmpc_bxcan_regs_t *r, unsigned b)
{
    bool scale32 = (r->FS1R >> b) & 1u;
    bool list = (r->FM1R >> b) & 1u;
    return scale32 ? (list ? 2u : 1u) : (list ? 4u : 2u);
}

bool bxcan_model_accepts(const bxcan_model_t *m, const auvmpc_can_frame_t *f, unsigned *fifo, unsigned *fmi)
{
    const auvmpc_bxcan_regs_t *r = &m->regs;
    uint32_t word = AUVMPC_BXCAN_ID_WORD(f->id, f->extended); /* RTR = 0: data frame */
    unsigned end = (r->FMR & AUVMPC_BXCAN_FMR_CAN2SB_MASK) >> AUVMPC_BXCAN_FMR_CAN2SB_SHIFT;
    unsigned pass, b;
    if ((r->FMR & AUVMPC_BXCAN_FMR_FINIT) != 0u) {
        return false; /* reception deactivated while the filters are initialised */
    }
    if (end > AUVMPC_BXCAN_FILTER_BANKS) {
        end = AUVMPC_BXCAN_FILTER_BANKS;
    }
    /* List-mode matches take priority over mask-mode ones; then the bank order. */
    for (pass = 0; pass < 2u; ++pass) {
        for (b = 0; b < end; ++b) {
            bool list = (r->FM1R >> b) & 1u;
            bool hit;
            unsigned ff, k, number = 0u, sub = 0u;
            if (((r->FA1R >> b) & 1u) == 0u || ((r->FS1R >> b) & 1u) == 0u || list != (pass == 0u)) {
                continue; /* inactive, 16-bit (not modelled) or not this pass */
            }
            if (list) {
                hit = word == r->filter[b].FR1 || word == r->filter[b].FR2;
                sub = word == r->filter[b].FR1 ? 0u : 1u;
            } else {
                hit = ((word ^ r->filter[b].FR1) & r->filter[b].FR2) == 0u;
            }
            if (!hit) {
                continue;
            }
            ff = (r->FFA1R >> b) & 1u;
            for (k = 0; k < b; ++k) {
                if (((r->FFA1R >> k) & 1u) == ff) {
                    number += bank_numbers(r, k);
                }
            }
            if (fifo != NULL) {
                *fifo = ff;
            }
            if (fmi != NULL) {
                *fmi = number + sub;
            }
            return true;
        }
    }
    return false;
}

static void store_rx(bxcan_model_t *m, const auvmpc_can_frame_t *f)
{
    unsigned ff = 0u, fmi = 0u;
    bxcan_model_msg_t g;
    if (!bxcan_model_accepts(m, f, &ff, &fmi)) {
        return;
    }
    msg_of_frame(f, &g);
    g.dtr |= (fmi & 0xFFu) << AUVMPC_BXCAN_RDTR_FMI_SHIFT;
    if (m->fifo_n[ff] < 3u) {
        m->fifo[ff][m->fifo_n[ff]++] = g;
        if (m->fifo_n[ff] == 3u) {
            m->rfr[ff] |= AUVMPC_BXCAN_RFR_FULL;
        }
        return;
    }
    m->rfr[ff] |= AUVMPC_BXCAN_RFR_FOVR;
    m->fifo_lost[ff]++;
    if ((m->mcr_seen & AUVMPC_BXCAN_MCR_RFLM) == 0u) {
        m->fifo[ff][2] = g; /* not locked: the last frame is overwritten */
    }
}

/* ------------------------------------------------------------- publish */

static bool in_normal(const bxcan_model_t *m)
{
    return (m->msr & (AUVMPC_BXCAN_MSR_INAK | AUVMPC_BXCAN_MSR_SLAK)) == 0u;
}

/* The lowest-priority pending mailbox, -1 if none. */
static int lowest_priority(const bxcan_model_t *m, int *n_pending)
{
    int worst = -1, mb;
    bool fifo_order = (m->mcr_seen & AUVMPC_BXCAN_MCR_TXFP) != 0u;
    *n_pending = 0;
    for (mb = 0; mb < 3; ++mb) {
        if (!m->pending[mb]) {
            continue;
        }
        ++*n_pending;
        if (worst < 0) {
            worst = mb;
        } else if (fifo_order ? (int32_t)(m->req_order[mb] - m->req_order[worst]) > 0
                              : key_of_word(m->txmsg[mb].ir) >= key_of_word(m->txmsg[worst].ir)) {
            worst = mb;
        }
    }
    return worst;
}

static void publish(bxcan_model_t *m)
{
    int mb, n_pending, worst = lowest_priority(m, &n_pending);
    uint32_t tsr = m->tsr & ~(AUVMPC_BXCAN_TSR_CODE_MASK | (0x3Fu << 26));
    int free_mb = -1;
    for (mb = 2; mb >= 0; --mb) {
        if (!m->pending[mb]) {
            tsr |= AUVMPC_BXCAN_TSR_TME((uint32_t)mb);
            free_mb = mb;
        }
    }
    tsr |= (uint32_t)(free_mb >= 0 ? free_mb : worst) << AUVMPC_BXCAN_TSR_CODE_SHIFT;
    if (n_pending > 1) {
        tsr |= AUVMPC_BXCAN_TSR_LOW((uint32_t)worst);
    }
    m->tsr = tsr;
    m->esr = ((m->lec & 7u) << AUVMPC_BXCAN_ESR_LEC_SHIFT) |
             ((m->tec > 255u ? 255u : m->tec) << AUVMPC_BXCAN_ESR_TEC_SHIFT) |
             ((m->rec > 255u ? 255u : m->rec) << AUVMPC_BXCAN_ESR_REC_SHIFT);
    if (m->tec >= 96u || m->rec >= 96u) {
        m->esr |= AUVMPC_BXCAN_ESR_EWGF;
    }
    if (m->tec > 127u || m->rec > 127u) {
        m->esr |= AUVMPC_BXCAN_ESR_EPVF;
    }
    if (m->bus_off) {
        m->esr |= AUVMPC_BXCAN_ESR_BOFF;
    }
    m->regs.MSR = m->msr | MARK_MSR;
    m->regs.TSR = m->tsr | MARK_TSR;
    for (mb = 0; mb < 2; ++mb) {
        m->rfr[mb] = (m->rfr[mb] & ~AUVMPC_BXCAN_RFR_FMP_MASK) | m->fifo_n[mb];
        if (m->fifo_n[mb] > 0u) {
            m->regs.rx[mb].RIR = m->fifo[mb][0].ir;
            m->regs.rx[mb].RDTR = m->fifo[mb][0].dtr;
            m->regs.rx[mb].RDLR = m->fifo[mb][0].dlr;
            m->regs.rx[mb].RDHR = m->fifo[mb][0].dhr;
        }
    }
    m->regs.RF0R = m->rfr[0] | MARK_RFR;
    m->regs.RF1R = m->rfr[1] | MARK_RFR;
    m->regs.ESR = m->esr | MARK_ESR;
}

/* --------------------------------------------------------------- sync */

static void complete_mailbox(bxcan_model_t *m, unsigned mb, bool ok)
{
    m->pending[mb] = false;
    m->tsr &= ~TSR_MB_FLAGS(mb);
    m->tsr |= AUVMPC_BXCAN_TSR_RQCP(mb) | (ok ? AUVMPC_BXCAN_TSR_TXOK(mb) : 0u);
    m->regs.tx[mb].TIR &= ~AUVMPC_BXCAN_TIR_TXRQ;
}

static void sync_writes(bxcan_model_t *m)
{
    unsigned mb, f;
    if ((m->regs.TSR & MARK_TSR) == 0u) {
        uint32_t w = m->regs.TSR;
        for (mb = 0; mb < 3u; ++mb) {
            if ((w & AUVMPC_BXCAN_TSR_RQCP(mb)) != 0u) {
                m->tsr &= ~TSR_MB_FLAGS(mb); /* RQCP clears TXOK, ALST, TERR with it */
            }
            if ((w & AUVMPC_BXCAN_TSR_ABRQ(mb)) != 0u && m->pending[mb]) {
                if (m->abort_on_wire && m->on_wire < 0) {
                    m->on_wire = (int)mb; /* being transmitted: the abort has no effect */
                } else if (m->on_wire != (int)mb) {
                    complete_mailbox(m, mb, false); /* pending, not on the bus: aborted at once */
                }
            }
        }
    }
    for (f = 0; f < 2u; ++f) {
        volatile uint32_t *reg = f == 0u ? &m->regs.RF0R : &m->regs.RF1R;
        uint32_t w = *reg;
        if ((w & MARK_RFR) != 0u) {
            continue;
        }
        m->rfr[f] &= ~(w & (AUVMPC_BXCAN_RFR_FULL | AUVMPC_BXCAN_RFR_FOVR));
        if ((w & AUVMPC_BXCAN_RFR_RFOM) != 0u && m->fifo_n[f] > 0u) {
            m->fifo[f][0] = m->fifo[f][1];
            m->fifo[f][1] = m->fifo[f][2];
            m->fifo_n[f]--;
        }
    }
    if ((m->regs.MSR & MARK_MSR) == 0u) {
        m->msr &= ~(m->regs.MSR & (AUVMPC_BXCAN_MSR_ERRI | AUVMPC_BXCAN_MSR_WKUI | AUVMPC_BXCAN_MSR_SLAKI));
    }
    if ((m->regs.ESR & MARK_ESR) == 0u) {
        m->lec = (m->regs.ESR & AUVMPC_BXCAN_ESR_LEC_MASK) >> AUVMPC_BXCAN_ESR_LEC_SHIFT;
    }
    /* Transmit requests: a mailbox is taken (and its content latched) when TXRQ is set. */
    for (mb = 0; mb < 3u; ++mb) {
        volatile auvmpc_bxcan_tx_mailbox_t *t = &m->regs.tx[mb];
        if ((t->TIR & AUVMPC_BXCAN_TIR_TXRQ) != 0u && !m->pending[mb]) {
            m->pending[mb] = true;
            m->req_order[mb] = m->req_seq++;
            m->txmsg[mb].ir = t->TIR & ~AUVMPC_BXCAN_TIR_TXRQ;
            m->txmsg[mb].dtr = t->TDTR;
            m->txmsg[mb].dlr = t->TDLR;
            m->txmsg[mb].dhr = t->TDHR;
        }
    }
}

static void sync_mode(bxcan_model_t *m)
{
    uint32_t mcr = m->regs.MCR;
    uint32_t want;
    if ((mcr & AUVMPC_BXCAN_MCR_RESET) != 0u) {
        bxcan_bus_t *bus = m->bus;
        bxcan_model_reset(m); /* software master reset: back to sleep */
        m->bus = bus;
        return;
    }
    if (mcr != m->mcr_seen) {
        m->mode_wait = m->latency;
        m->mcr_seen = mcr;
    }
    want = (mcr & AUVMPC_BXCAN_MCR_INRQ) != 0u   ? AUVMPC_BXCAN_MSR_INAK
           : (mcr & AUVMPC_BXCAN_MCR_SLEEP) != 0u ? AUVMPC_BXCAN_MSR_SLAK
                                                  : 0u;
    if ((m->msr & (AUVMPC_BXCAN_MSR_INAK | AUVMPC_BXCAN_MSR_SLAK)) == want) {
        return;
    }
    if (m->mode_wait > 0u) {
        m->mode_wait--;
        return;
    }
    if (want == AUVMPC_BXCAN_MSR_INAK && m->never_inak) {
        m->msr &= ~AUVMPC_BXCAN_MSR_SLAK; /* sleep left, initialisation never acknowledged */
        return;
    }
    if ((m->msr & AUVMPC_BXCAN_MSR_INAK) != 0u && want != AUVMPC_BXCAN_MSR_INAK) {
        if (m->never_leave) {
            return; /* waits for 11 recessive bits that never come */
        }
        if (m->bus_off && m->init_seen_in_bus_off) {
            m->recovery_armed = true; /* software-managed recovery (ABOM = 0) */
        }
    }
    if (want == AUVMPC_BXCAN_MSR_INAK && m->bus_off) {
        m->init_seen_in_bus_off = true;
    }
    m->msr = (m->msr & ~(AUVMPC_BXCAN_MSR_INAK | AUVMPC_BXCAN_MSR_SLAK)) | want;
}

void bxcan_model_sync(bxcan_model_t *m)
{
    m->syncs++;
    sync_writes(m);
    sync_mode(m);
    if (m->bus_off && (m->mcr_seen & AUVMPC_BXCAN_MCR_ABOM) != 0u) {
        m->recovery_armed = true;
    }
    publish(m);
}

void bxcan_model_hook(void *ctx)
{
    bxcan_model_sync((bxcan_model_t *)ctx);
}

void bxcan_model_rx_errors(bxcan_model_t *m, unsigned n, unsigned inc, unsigned code)
{
    unsigned i;
    for (i = 0; i < n; ++i) {
        m->rec += inc;
    }
    m->lec = code & 7u;
    publish(m);
}

/* ---------------------------------------------------------------- bus */

void bxcan_bus_init(bxcan_bus_t *bus)
{
    memset(bus, 0, sizeof *bus);
    bus->external_ack = true;
}

void bxcan_bus_attach(bxcan_bus_t *bus, bxcan_model_t *m)
{
    if (bus->n_nodes < BXCAN_MODEL_NODES_MAX) {
        bus->node[bus->n_nodes++] = m;
        m->bus = bus;
    }
}

void bxcan_bus_inject(bxcan_bus_t *bus, const auvmpc_can_frame_t *f)
{
    if (bus->n_ext < BXCAN_BUS_EXT_MAX) {
        bus->ext[bus->n_ext++] = *f;
    }
}

/* The mailbox a node would send next (-1 none): lowest id, then lowest
 * mailbox number; or the oldest request with TXFP. */
static int next_mailbox(const bxcan_model_t *m)
{
    int best = -1, mb;
    bool fifo_order = (m->mcr_seen & AUVMPC_BXCAN_MCR_TXFP) != 0u;
    if (!in_normal(m) || m->bus_off) {
        return -1;
    }
    if (m->on_wire >= 0 && m->pending[m->on_wire]) {
        return m->on_wire; /* it won arbitration already */
    }
    for (mb = 0; mb < 3; ++mb) {
        if (!m->pending[mb]) {
            continue;
        }
        if (best < 0 || (fifo_order ? (int32_t)(m->req_order[mb] - m->req_order[best]) < 0
                                    : key_of_word(m->txmsg[mb].ir) < key_of_word(m->txmsg[best].ir))) {
            best = mb;
        }
    }
    return best;
}

static void log_frame(bxcan_bus_t *bus, const auvmpc_can_frame_t *f, int sender)
{
    if (bus->n_log < BXCAN_BUS_LOG_MAX) {
        bus->log[bus->n_log].frame = *f;
        bus->log[bus->n_log].sender = sender;
        bus->n_log++;
    }
}

static void rx_ok(bxcan_model_t *m)
{
    if (m->rec > 127u) {
        m->rec = 120u; /* ISO 11898-1: back to between 119 and 127 */
    } else if (m->rec > 0u) {
        m->rec--;
    }
}

static bool others_ack(const bxcan_bus_t *bus, int sender)
{
    int i;
    if (bus->external_ack) {
        return true;
    }
    for (i = 0; i < bus->n_nodes; ++i) {
        const bxcan_model_t *o = bus->node[i];
        if (i != sender && in_normal(o) && !o->bus_off && (o->regs.BTR & AUVMPC_BXCAN_BTR_SILM) == 0u) {
            return true;
        }
    }
    return false;
}

static void deliver(bxcan_bus_t *bus, const auvmpc_can_frame_t *f, int sender)
{
    int i;
    for (i = 0; i < bus->n_nodes; ++i) {
        bxcan_model_t *o = bus->node[i];
        bool self = i == sender;
        if (!in_normal(o) || o->bus_off || (self && (o->regs.BTR & AUVMPC_BXCAN_BTR_LBKM) == 0u)) {
            continue;
        }
        if (!self) {
            rx_ok(o);
            o->lec = 0u;
        }
        store_rx(o, f);
    }
    log_frame(bus, f, sender);
}

static void tx_error(bxcan_model_t *m, unsigned mb, unsigned lec, bool counts)
{
    m->tx_errors++;
    m->lec = lec;
    if (counts) {
        m->tec += 8u;
    }
    m->tsr |= AUVMPC_BXCAN_TSR_TERR(mb);
    if (m->tec > 255u) {
        m->bus_off = true;
        m->recovery_armed = false;
        m->init_seen_in_bus_off = false;
        m->recovery_count = 0u;
    }
    if ((m->mcr_seen & AUVMPC_BXCAN_MCR_NART) != 0u) {
        complete_mailbox(m, mb, false);
    }
}

static void idle_bits(bxcan_bus_t *bus)
{
    int i;
    for (i = 0; i < bus->n_nodes; ++i) {
        bxcan_model_t *m = bus->node[i];
        if (m->bus_off && m->recovery_armed && ++m->recovery_count >= 128u) {
            m->bus_off = false;
            m->recovery_armed = false;
            m->tec = 0u;
            m->rec = 0u;
            m->lec = 0u;
        }
        publish(m);
    }
}

bool bxcan_bus_step(bxcan_bus_t *bus)
{
    int i, winner = -1, ext_best = -1, mb_w = -1;
    uint32_t best_key = 0xFFFFFFFFu;
    bxcan_model_t *m;
    auvmpc_can_frame_t f;
    bus->steps++;
    for (i = 0; i < bus->n_nodes; ++i) {
        bxcan_model_sync(bus->node[i]);
    }
    for (i = 0; i < bus->n_nodes; ++i) {
        int mb = next_mailbox(bus->node[i]);
        if (mb >= 0 && key_of_word(bus->node[i]->txmsg[mb].ir) < best_key) {
            best_key = key_of_word(bus->node[i]->txmsg[mb].ir);
            winner = i;
            mb_w = mb;
        }
    }
    for (i = 0; i < bus->n_ext; ++i) {
        bxcan_model_msg_t g;
        msg_of_frame(&bus->ext[i], &g);
        if (key_of_word(g.ir) < best_key) {
            best_key = key_of_word(g.ir);
            ext_best = i;
            winner = -1;
        }
    }
    if (ext_best >= 0) {
        f = bus->ext[ext_best];
        for (i = ext_best; i + 1 < bus->n_ext; ++i) {
            bus->ext[i] = bus->ext[i + 1];
        }
        bus->n_ext--;
        deliver(bus, &f, -1);
        for (i = 0; i < bus->n_nodes; ++i) {
            publish(bus->node[i]);
        }
        return true;
    }
    if (winner < 0) {
        idle_bits(bus);
        return false;
    }
    m = bus->node[winner];
    frame_of_msg(&m->txmsg[mb_w], &f);
    if (bus->fault == BXCAN_FAULT_BIT) {
        tx_error(m, (unsigned)mb_w, 5u, true); /* bit dominant error */
    } else if ((m->regs.BTR & AUVMPC_BXCAN_BTR_LBKM) == 0u && !others_ack(bus, winner)) {
        /* ack error: an error-passive transmitter's ack error does not count */
        tx_error(m, (unsigned)mb_w, 3u, m->tec <= 127u);
    } else {
        if (m->tec > 0u) {
            m->tec--;
        }
        m->lec = 0u;
        m->tx_ok++;
        if (m->on_wire == mb_w) {
            m->on_wire = -1;
        }
        complete_mailbox(m, (unsigned)mb_w, true);
        deliver(bus, &f, winner);
    }
    for (i = 0; i < bus->n_nodes; ++i) {
        publish(bus->node[i]);
    }
    return true;
}

int bxcan_bus_run(bxcan_bus_t *bus, int n)
{
    int k;
    for (k = 0; k < n; ++k) {
        if (!bxcan_bus_step(bus)) {
            return k + 1;
        }
    }
    return n;
}
