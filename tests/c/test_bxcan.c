/*
 * cmocka tests of the bxCAN driver (firmware/drivers/stm32/bxcan.c) against
 * the register-level model of tests/c/bxcan_model.c: the initialisation
 * handshake and its timeouts, the bit timing, the DroneCAN filters (exactly
 * the wanted ids pass), transmit priority with three mailboxes and the
 * preemption of a lower-priority mailbox, both FIFOs, FIFO overrun, error
 * states, bus-off and its recovery, two nodes and loopback; and parts of the
 * model the driver does not use (sleep from normal mode, TXFP, NART).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "bxcan.h"
#include "bxcan_model.h"

#define NODE_ID 42u
#define WAIT_MAX 1000u

static bxcan_bus_t bus;
static bxcan_model_t model, model_b;
static auvmpc_bxcan_t drv, drv_b;
static auvmpc_bxcan_filter_t dc_filters[AUVMPC_BXCAN_DRONECAN_FILTERS];

static auvmpc_bxcan_config_t config_for(bxcan_model_t *m, bool dronecan)
{
    auvmpc_bxcan_config_t c;
    memset(&c, 0, sizeof c);
    c.regs = &m->regs;
    c.clock_hz = 42000000u;
    c.bitrate = 1000000u;
    c.wait_max = WAIT_MAX;
    c.hook = bxcan_model_hook;
    c.hook_ctx = m;
    if (dronecan) {
        auvmpc_bxcan_dronecan_filters(NODE_ID, dc_filters);
        c.filters = dc_filters;
        c.n_filters = AUVMPC_BXCAN_DRONECAN_FILTERS;
    }
    return c;
}

static int setup(void **state)
{
    auvmpc_bxcan_config_t c;
    (void)state;
    bxcan_bus_init(&bus);
    memset(&model, 0, sizeof model);
    bxcan_model_reset(&model);
    bxcan_bus_attach(&bus, &model);
    c = config_for(&model, true);
    assert_int_equal(auvmpc_bxcan_init(&drv, &c), AUVMPC_BXCAN_OK);
    return 0;
}

static uint32_t msg_id(uint8_t prio, uint16_t dtid, uint8_t src)
{
    return ((uint32_t)prio << 24) | ((uint32_t)dtid << 8) | src;
}

static uint32_t srv_id(uint8_t prio, uint8_t dtid, bool request, uint8_t dest, uint8_t src)
{
    return ((uint32_t)prio << 24) | ((uint32_t)dtid << 16) | ((request ? 1u : 0u) << 15) | ((uint32_t)dest << 8) |
           (1u << 7) | src;
}

static auvmpc_can_frame_t ext_frame(uint32_t id, uint8_t tag)
{
    auvmpc_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.extended = true;
    f.len = 2u;
    f.data[0] = tag;
    f.data[1] = 0xC0u;
    return f;
}

/* Step the bus and poll the driver until the bus is idle (bounded). */
static void run_bus(int max_steps)
{
    int k;
    for (k = 0; k < max_steps; ++k) {
        bool busy = bxcan_bus_step(&bus);
        auvmpc_bxcan_poll(&drv);
        if (!busy) {
            return;
        }
    }
}

/* -------------------------------------------------------------- init */

static void test_init_handshake(void **state)
{
    uint32_t syncs_before;
    auvmpc_bxcan_config_t c;
    (void)state;
    memset(&model, 0, sizeof model);
    bxcan_model_reset(&model);
    assert_true((model.regs.MSR & AUVMPC_BXCAN_MSR_SLAK) != 0u); /* reset: sleep mode */
    model.latency = 5u;
    c = config_for(&model, true);
    syncs_before = model.syncs;
    assert_int_equal(auvmpc_bxcan_init(&drv, &c), AUVMPC_BXCAN_OK);
    /* the handshakes were waited for: each took the model's latency */
    assert_true(model.syncs - syncs_before >= 2u * model.latency);
    assert_int_equal(model.regs.MSR & (AUVMPC_BXCAN_MSR_INAK | AUVMPC_BXCAN_MSR_SLAK), 0u);
    assert_int_equal(model.regs.MCR & (AUVMPC_BXCAN_MCR_INRQ | AUVMPC_BXCAN_MCR_SLEEP | AUVMPC_BXCAN_MCR_TXFP |
                                       AUVMPC_BXCAN_MCR_NART | AUVMPC_BXCAN_MCR_RFLM | AUVMPC_BXCAN_MCR_DBF),
                     0u);
    assert_true((model.regs.MCR & AUVMPC_BXCAN_MCR_ABOM) != 0u);
    assert_int_equal(model.regs.FMR & AUVMPC_BXCAN_FMR_FINIT, 0u);
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_ACTIVE);
    assert_int_equal(auvmpc_bxcan_tx_free(&drv), AUVMPC_BXCAN_TXQ_LEN);
}

static void test_init_timeouts(void **state)
{
    auvmpc_bxcan_config_t c;
    auvmpc_can_frame_t f = ext_frame(1u, 0u);
    (void)state;
    memset(&model, 0, sizeof model);
    bxcan_model_reset(&model);
    model.never_inak = true;
    c = config_for(&model, true);
    assert_int_equal(auvmpc_bxcan_init(&drv, &c), AUVMPC_BXCAN_ERR_INAK_TIMEOUT);
    assert_true(model.syncs <= WAIT_MAX + 4u); /* bounded */
    assert_string_equal(auvmpc_bxcan_err_str(AUVMPC_BXCAN_ERR_INAK_TIMEOUT), "AUVMPC_BXCAN_ERR_INAK_TIMEOUT");
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_DOWN);
    assert_false(auvmpc_bxcan_send(&drv, &f));
    assert_int_equal(auvmpc_bxcan_stats(&drv)->tx_refused, 1u);
    assert_int_equal(auvmpc_bxcan_tx_free(&drv), 0u);

    memset(&model, 0, sizeof model);
    bxcan_model_reset(&model);
    model.never_leave = true; /* bus stuck dominant: no 11 recessive bits */
    assert_int_equal(auvmpc_bxcan_init(&drv, &c), AUVMPC_BXCAN_ERR_LEAVE_TIMEOUT);
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_DOWN);

    /* SLAK never clears: a model left in sleep, INRQ ignored */
    memset(&model, 0, sizeof model);
    bxcan_model_reset(&model);
    c.hook = NULL; /* nothing acts on the writes: SLAK stays set */
    assert_int_equal(auvmpc_bxcan_init(&drv, &c), AUVMPC_BXCAN_ERR_SLAK_TIMEOUT);

    assert_int_equal(auvmpc_bxcan_init(NULL, &c), AUVMPC_BXCAN_ERR_NULL);
    assert_int_equal(auvmpc_bxcan_init(&drv, NULL), AUVMPC_BXCAN_ERR_NULL);
}

/* ------------------------------------------------------------ timing */

static void test_timing_1mbit(void **state)
{
    auvmpc_bxcan_timing_t t;
    uint32_t ntq;
    (void)state;
    assert_int_equal(auvmpc_bxcan_timing(42000000u, 1000000u, &t), AUVMPC_BXCAN_OK);
    ntq = 1u + t.ts1 + t.ts2;
    assert_int_equal(42000000u % (t.brp * ntq), 0u);
    assert_int_equal(42000000u / (t.brp * ntq), 1000000u);
    assert_int_equal(t.brp, 3);
    assert_int_equal(t.ts1, 11);
    assert_int_equal(t.ts2, 2);
    assert_int_equal(t.sjw, 1);
    assert_int_equal(t.sample_permille, 857);
    /* the model's BTR after init (setup): values minus one in their fields */
    setup(NULL);
    assert_int_equal(model.regs.BTR, (2u << 0) | (10u << 16) | (1u << 20) | (0u << 24));
}

static void test_timing_others_and_refused(void **state)
{
    static const uint32_t rates[] = { 500000u, 250000u, 125000u };
    auvmpc_bxcan_timing_t t;
    auvmpc_bxcan_config_t c;
    size_t i;
    (void)state;
    for (i = 0; i < sizeof rates / sizeof rates[0]; ++i) {
        uint32_t ntq;
        assert_int_equal(auvmpc_bxcan_timing(42000000u, rates[i], &t), AUVMPC_BXCAN_OK);
        ntq = 1u + t.ts1 + t.ts2;
        assert_int_equal((uint64_t)t.brp * ntq * rates[i], 42000000u);
        assert_in_range(t.sample_permille, 850, 900);
        assert_true(t.sjw <= t.ts2);
    }
    /* 800 kbit/s (52.5 clocks a bit) and 1.1 Mbit/s cannot be made from 42 MHz;
     * 3 Mbit/s is above classic CAN; 0 is no rate */
    assert_int_equal(auvmpc_bxcan_timing(42000000u, 800000u, &t), AUVMPC_BXCAN_ERR_TIMING);
    assert_int_equal(t.brp, 0);
    assert_int_equal(auvmpc_bxcan_timing(42000000u, 1100000u, &t), AUVMPC_BXCAN_ERR_TIMING);
    assert_int_equal(auvmpc_bxcan_timing(42000000u, 3000000u, &t), AUVMPC_BXCAN_ERR_TIMING);
    assert_int_equal(auvmpc_bxcan_timing(42000000u, 0u, &t), AUVMPC_BXCAN_ERR_TIMING);
    /* init refuses it before touching the controller */
    memset(&model, 0, sizeof model);
    bxcan_model_reset(&model);
    c = config_for(&model, true);
    c.bitrate = 1100000u;
    assert_int_equal(auvmpc_bxcan_init(&drv, &c), AUVMPC_BXCAN_ERR_TIMING);
    assert_int_equal(model.regs.MCR, 0x00010002u);
    assert_int_equal(model.regs.BTR, 0x01230000u);
}

/* ----------------------------------------------------------- filters */

static void test_filters_exact(void **state)
{
    uint32_t t, dest, accepted = 0u;
    unsigned fifo, fmi;
    auvmpc_can_frame_t f;
    (void)state;
    /* every message data type from one source: only 1034 and 341 pass */
    for (t = 0u; t <= 0xFFFFu; ++t) {
        f = ext_frame(msg_id(16u, (uint16_t)t, 7u), 0u);
        if (bxcan_model_accepts(&model, &f, &fifo, &fmi)) {
            accepted++;
            assert_true(t == 1034u || t == 341u);
            assert_int_equal(fifo, t == 1034u ? 0u : 1u);
        }
    }
    assert_int_equal(accepted, 2u);
    /* every service type, destination and kind: only GetNodeInfo requests to us */
    accepted = 0u;
    for (t = 0u; t <= 0xFFu; ++t) {
        for (dest = 0u; dest <= 127u; ++dest) {
            unsigned rq;
            for (rq = 0u; rq < 2u; ++rq) {
                f = ext_frame(srv_id(30u, (uint8_t)t, rq == 1u, (uint8_t)dest, 9u), 0u);
                if (bxcan_model_accepts(&model, &f, &fifo, &fmi)) {
                    accepted++;
                    assert_int_equal(t, 1u);
                    assert_int_equal(dest, NODE_ID);
                    assert_int_equal(rq, 1u);
                    assert_int_equal(fifo, 1u);
                    assert_int_equal(fmi, 1u); /* second filter of FIFO 1 */
                }
            }
        }
    }
    assert_int_equal(accepted, 1u);
    /* priority and source are free */
    for (t = 0u; t < 32u; ++t) {
        f = ext_frame(msg_id((uint8_t)t, 1034u, (uint8_t)(1u + 4u * t)), 0u);
        assert_true(bxcan_model_accepts(&model, &f, &fifo, &fmi));
        assert_int_equal(fifo, 0u);
        assert_int_equal(fmi, 0u);
    }
    /* RawCommand (what we send) and a standard frame with the same low bits do not */
    f = ext_frame(msg_id(0u, 1030u, 5u), 0u);
    assert_false(bxcan_model_accepts(&model, &f, NULL, NULL));
    f.extended = false;
    f.id = 0x7FFu;
    assert_false(bxcan_model_accepts(&model, &f, NULL, NULL));
}

static void test_filters_end_to_end(void **state)
{
    auvmpc_can_frame_t f, got;
    uint8_t fifo = 9u;
    (void)state;
    f = ext_frame(msg_id(16u, 1030u, 3u), 1u); /* RawCommand: refused by the hardware */
    bxcan_bus_inject(&bus, &f);
    f = ext_frame(srv_id(30u, 1u, true, NODE_ID + 1u, 3u), 2u); /* GetNodeInfo to another node */
    bxcan_bus_inject(&bus, &f);
    f = ext_frame(srv_id(30u, 1u, true, NODE_ID, 3u), 3u);
    bxcan_bus_inject(&bus, &f);
    run_bus(10);
    assert_true(auvmpc_bxcan_receive(&drv, &got, &fifo));
    assert_int_equal(got.id, srv_id(30u, 1u, true, NODE_ID, 3u));
    assert_true(got.extended);
    assert_int_equal(got.len, 2);
    assert_int_equal(got.data[0], 3);
    assert_int_equal(fifo, 1);
    assert_false(auvmpc_bxcan_receive(&drv, &got, &fifo));
    assert_int_equal(bus.n_log, 3);
}

static void test_model_list_mode(void **state)
{
    auvmpc_can_frame_t f;
    unsigned fifo, fmi;
    (void)state;
    /* the model's list mode, written directly: bank 0 lists two ids, FIFO 1 */
    model.regs.FMR |= AUVMPC_BXCAN_FMR_FINIT;
    model.regs.FA1R = 0u;
    model.regs.FM1R = 1u;
    model.regs.FS1R = 1u;
    model.regs.FFA1R = 1u;
    model.regs.filter[0].FR1 = AUVMPC_BXCAN_ID_WORD(0x123u, false);
    model.regs.filter[0].FR2 = AUVMPC_BXCAN_ID_WORD(0x1ABCDEFu, true);
    model.regs.FA1R = 1u;
    f = ext_frame(0x1ABCDEFu, 0u);
    assert_false(bxcan_model_accepts(&model, &f, &fifo, &fmi)); /* FINIT: reception off */
    model.regs.FMR &= ~AUVMPC_BXCAN_FMR_FINIT;
    assert_true(bxcan_model_accepts(&model, &f, &fifo, &fmi));
    assert_int_equal(fifo, 1u);
    assert_int_equal(fmi, 1u);
    f.extended = false;
    f.id = 0x123u;
    assert_true(bxcan_model_accepts(&model, &f, &fifo, &fmi));
    assert_int_equal(fmi, 0u);
    f.id = 0x124u;
    assert_false(bxcan_model_accepts(&model, &f, &fifo, &fmi));
    f = ext_frame(0x1ABCDEEu, 0u);
    assert_false(bxcan_model_accepts(&model, &f, &fifo, &fmi));
}

/* --------------------------------------------------------------- TX */

static void test_tx_priority_three_mailboxes(void **state)
{
    auvmpc_can_frame_t f;
    uint32_t tsr;
    (void)state;
    f = ext_frame(0x300u, 3u);
    assert_true(auvmpc_bxcan_send(&drv, &f));
    f = ext_frame(0x200u, 2u);
    assert_true(auvmpc_bxcan_send(&drv, &f));
    f = ext_frame(0x100u, 1u);
    assert_true(auvmpc_bxcan_send(&drv, &f));
    bxcan_model_sync(&model);
    tsr = model.regs.TSR;
    /* all three mailboxes pending: TME clear, CODE = mailbox of the lowest priority (0: id 0x300), LOW0 */
    assert_int_equal(tsr & (AUVMPC_BXCAN_TSR_TME(0) | AUVMPC_BXCAN_TSR_TME(1) | AUVMPC_BXCAN_TSR_TME(2)), 0u);
    assert_int_equal((tsr & AUVMPC_BXCAN_TSR_CODE_MASK) >> AUVMPC_BXCAN_TSR_CODE_SHIFT, 0u);
    assert_true((tsr & AUVMPC_BXCAN_TSR_LOW(0)) != 0u);
    assert_int_equal(tsr & (AUVMPC_BXCAN_TSR_LOW(1) | AUVMPC_BXCAN_TSR_LOW(2)), 0u);
    run_bus(10);
    assert_int_equal(bus.n_log, 3);
    assert_int_equal(bus.log[0].frame.id, 0x100u);
    assert_int_equal(bus.log[1].frame.id, 0x200u);
    assert_int_equal(bus.log[2].frame.id, 0x300u);
    assert_int_equal(auvmpc_bxcan_stats(&drv)->tx_sent, 3u);
    tsr = model.regs.TSR;
    assert_int_equal(tsr & 0x00FFFFFFu & ~(1u << 4) & ~(1u << 12) & ~(1u << 20), 0u); /* RQCP/TXOK cleared by poll */
    assert_int_equal(auvmpc_bxcan_tx_free(&drv), AUVMPC_BXCAN_TXQ_LEN);
}

static void test_tx_preemption(void **state)
{
    static const uint32_t ids[] = { 0x500u, 0x400u, 0x300u, 0x200u, 0x100u };
    auvmpc_can_frame_t f;
    size_t i;
    (void)state;
    for (i = 0; i < 5u; ++i) {
        f = ext_frame(ids[i], (uint8_t)i);
        assert_true(auvmpc_bxcan_send(&drv, &f));
        bxcan_model_sync(&model); /* an abort completes at once: the mailbox was pending */
        auvmpc_bxcan_poll(&drv);
    }
    assert_true(auvmpc_bxcan_stats(&drv)->tx_preempted >= 2u);
    run_bus(20);
    assert_int_equal(bus.n_log, 5);
    for (i = 0; i < 5u; ++i) {
        assert_int_equal(bus.log[i].frame.id, ids[4u - i]);
        assert_int_equal(bus.log[i].frame.data[0], 4u - i);
    }
    assert_int_equal(auvmpc_bxcan_stats(&drv)->tx_sent, 5u);
    assert_int_equal(auvmpc_bxcan_tx_free(&drv), AUVMPC_BXCAN_TXQ_LEN);
}

static void test_tx_abort_loses_race(void **state)
{
    static const uint32_t ids[] = { 0x500u, 0x400u, 0x300u, 0x100u };
    auvmpc_can_frame_t f;
    size_t i;
    int k, seen[4] = { 0, 0, 0, 0 };
    (void)state;
    /* the mailbox the driver aborts is already being transmitted: it goes out
     * (TXOK) instead; the driver counts it sent and does not send it twice */
    model.abort_on_wire = true;
    for (i = 0; i < 4u; ++i) {
        f = ext_frame(ids[i], (uint8_t)i);
        assert_true(auvmpc_bxcan_send(&drv, &f));
    }
    assert_int_equal(model.on_wire, 0); /* mailbox 0 (0x500) was aborted, and is on the wire */
    run_bus(20);
    assert_int_equal(bus.n_log, 4);
    assert_int_equal(bus.log[0].frame.id, 0x500u); /* the frame on the wire finished first */
    assert_int_equal(bus.log[1].frame.id, 0x100u);
    assert_int_equal(bus.log[2].frame.id, 0x300u);
    assert_int_equal(bus.log[3].frame.id, 0x400u);
    for (k = 0; k < bus.n_log; ++k) {
        seen[bus.log[k].frame.data[0]]++;
    }
    for (k = 0; k < 4; ++k) {
        assert_int_equal(seen[k], 1);
    }
    assert_int_equal(auvmpc_bxcan_stats(&drv)->tx_sent, 4u);
    assert_int_equal(auvmpc_bxcan_stats(&drv)->tx_preempted, 0u);
    assert_int_equal(auvmpc_bxcan_tx_free(&drv), AUVMPC_BXCAN_TXQ_LEN);
}

static void test_tx_same_id_in_order(void **state)
{
    auvmpc_can_frame_t f;
    uint8_t i;
    (void)state;
    /* frames of one multi-frame transfer share their id: the hardware would
     * send equal ids by mailbox number; the driver keeps them in order */
    for (i = 0; i < 6u; ++i) {
        f = ext_frame(0x123456u, i);
        assert_true(auvmpc_bxcan_send(&drv, &f));
    }
    f = ext_frame(0x100000u, 100u); /* a higher-priority frame in between */
    assert_true(auvmpc_bxcan_send(&drv, &f));
    run_bus(30);
    assert_int_equal(bus.n_log, 7);
    assert_int_equal(bus.log[0].frame.data[0], 100u);
    for (i = 0; i < 6u; ++i) {
        assert_int_equal(bus.log[1 + i].frame.id, 0x123456u);
        assert_int_equal(bus.log[1 + i].frame.data[0], i);
    }
}

static void test_tx_queue_full_and_bad_frames(void **state)
{
    auvmpc_can_frame_t f = ext_frame(0x10u, 0u);
    uint32_t i;
    (void)state;
    for (i = 0; i < AUVMPC_BXCAN_TXQ_LEN; ++i) {
        assert_true(auvmpc_bxcan_send(&drv, &f));
    }
    assert_int_equal(auvmpc_bxcan_tx_free(&drv), 0u);
    assert_false(auvmpc_bxcan_send(&drv, &f));
    f.len = 9u;
    assert_false(auvmpc_bxcan_send(&drv, &f));
    f.len = 1u;
    f.id = 0x20000000u;
    assert_false(auvmpc_bxcan_send(&drv, &f));
    f.extended = false;
    f.id = 0x800u;
    assert_false(auvmpc_bxcan_send(&drv, &f));
    assert_false(auvmpc_bxcan_send(&drv, NULL));
    assert_int_equal(auvmpc_bxcan_stats(&drv)->tx_refused, 5u);
    run_bus(40);
    assert_int_equal(bus.n_log, (int)AUVMPC_BXCAN_TXQ_LEN);
    assert_int_equal(auvmpc_bxcan_tx_free(&drv), AUVMPC_BXCAN_TXQ_LEN);
}

/* --------------------------------------------------------------- RX */

static void test_rx_both_fifos(void **state)
{
    auvmpc_can_frame_t f, got;
    uint8_t fifo;
    int n0 = 0, n1 = 0, k;
    (void)state;
    f = ext_frame(msg_id(16u, 1034u, 10u), 0u);
    bxcan_bus_inject(&bus, &f);
    f = ext_frame(msg_id(20u, 341u, 10u), 1u);
    bxcan_bus_inject(&bus, &f);
    f = ext_frame(msg_id(16u, 1034u, 11u), 2u);
    bxcan_bus_inject(&bus, &f);
    for (k = 0; k < 3; ++k) {
        assert_true(bxcan_bus_step(&bus));
    }
    /* before any poll: FMP0 = 2, FMP1 = 1; the filter match index of the frame in FIFO 1 */
    assert_int_equal(model.regs.RF0R & AUVMPC_BXCAN_RFR_FMP_MASK, 2u);
    assert_int_equal(model.regs.RF1R & AUVMPC_BXCAN_RFR_FMP_MASK, 1u);
    assert_int_equal((model.regs.rx[1].RDTR >> 8) & 0xFFu, 0u);
    while (auvmpc_bxcan_receive(&drv, &got, &fifo)) {
        if (fifo == 0u) {
            assert_int_equal((got.id >> 8) & 0xFFFFu, 1034u);
            n0++;
        } else {
            assert_int_equal((got.id >> 8) & 0xFFFFu, 341u);
            n1++;
        }
    }
    assert_int_equal(n0, 2);
    assert_int_equal(n1, 1);
    assert_int_equal(model.regs.RF0R & AUVMPC_BXCAN_RFR_FMP_MASK, 0u);
    assert_int_equal(model.regs.RF1R & AUVMPC_BXCAN_RFR_FMP_MASK, 0u);
    assert_int_equal(auvmpc_bxcan_stats(&drv)->rx_frames, 3u);
}

static void test_rx_overrun_counted(void **state)
{
    auvmpc_can_frame_t f, got;
    uint8_t i, fifo;
    uint32_t rf0r;
    (void)state;
    for (i = 0; i < 5u; ++i) {
        f = ext_frame(msg_id(16u, 1034u, (uint8_t)(1u + i)), i);
        bxcan_bus_inject(&bus, &f);
    }
    for (i = 0; i < 5u; ++i) {
        assert_true(bxcan_bus_step(&bus)); /* no poll: the FIFO overflows */
    }
    rf0r = model.regs.RF0R;
    assert_int_equal(rf0r & AUVMPC_BXCAN_RFR_FMP_MASK, 3u);
    assert_true((rf0r & AUVMPC_BXCAN_RFR_FULL) != 0u);
    assert_true((rf0r & AUVMPC_BXCAN_RFR_FOVR) != 0u);
    assert_int_equal(model.fifo_lost[0], 2u);
    auvmpc_bxcan_poll(&drv);
    assert_int_equal(auvmpc_bxcan_stats(&drv)->rx_fifo_overrun[0], 1u);
    assert_int_equal(auvmpc_bxcan_stats(&drv)->rx_fifo_overrun[1], 0u);
    assert_int_equal(model.regs.RF0R & (AUVMPC_BXCAN_RFR_FULL | AUVMPC_BXCAN_RFR_FOVR | 3u), 0u);
    /* RFLM = 0: the last frame was overwritten, so 0, 1, 4 are left */
    assert_true(auvmpc_bxcan_receive(&drv, &got, &fifo));
    assert_int_equal(got.data[0], 0u);
    assert_true(auvmpc_bxcan_receive(&drv, &got, &fifo));
    assert_int_equal(got.data[0], 1u);
    assert_true(auvmpc_bxcan_receive(&drv, &got, &fifo));
    assert_int_equal(got.data[0], 4u);
    assert_false(auvmpc_bxcan_receive(&drv, &got, &fifo));
}

/* ------------------------------------------------------------ errors */

static void test_error_states_tx(void **state)
{
    auvmpc_can_frame_t f = ext_frame(0x42u, 0u);
    int k;
    (void)state;
    bus.external_ack = false; /* alone on the bus: every attempt is an ack error */
    assert_true(auvmpc_bxcan_send(&drv, &f));
    for (k = 0; k < 11; ++k) {
        assert_true(bxcan_bus_step(&bus));
    }
    auvmpc_bxcan_poll(&drv);
    assert_int_equal(drv.stats.tec, 88u);
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_ACTIVE);
    assert_int_equal(auvmpc_bxcan_stats(&drv)->last_lec, 3u); /* acknowledgement error */
    assert_true(bxcan_bus_step(&bus));
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_WARNING); /* 96 */
    for (k = 0; k < 4; ++k) {
        assert_true(bxcan_bus_step(&bus));
    }
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_PASSIVE); /* 128 > 127 */
    assert_int_equal(drv.stats.tec, 128u);
    /* an error-passive transmitter's ack errors do not count: never bus-off alone */
    for (k = 0; k < 100; ++k) {
        assert_true(bxcan_bus_step(&bus));
    }
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_PASSIVE);
    assert_int_equal(drv.stats.tec, 128u);
    /* a peer comes: the frame goes, TEC - 1 each success */
    bus.external_ack = true;
    run_bus(5);
    assert_int_equal(bus.n_log, 1);
    assert_int_equal(drv.stats.tec, 127u);
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_WARNING);
    assert_int_equal(auvmpc_bxcan_stats(&drv)->tx_sent, 1u);
    for (k = 0; k < 31; ++k) {
        assert_true(auvmpc_bxcan_send(&drv, &f));
        run_bus(5);
    }
    assert_int_equal(drv.stats.tec, 96u);
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_WARNING);
    assert_true(auvmpc_bxcan_send(&drv, &f));
    run_bus(5);
    assert_int_equal(drv.stats.tec, 95u);
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_ACTIVE);
}

static void test_error_states_rx(void **state)
{
    auvmpc_can_frame_t f = ext_frame(msg_id(16u, 1034u, 3u), 0u);
    (void)state;
    bxcan_model_rx_errors(&model, 96u, 1u, 1u); /* stuff errors */
    auvmpc_bxcan_poll(&drv);
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_WARNING);
    assert_int_equal(auvmpc_bxcan_stats(&drv)->last_lec, 1u);
    assert_int_equal(drv.stats.rec, 96u);
    bxcan_model_rx_errors(&model, 4u, 8u, 6u); /* CRC errors, +8 each */
    auvmpc_bxcan_poll(&drv);
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_PASSIVE);
    assert_int_equal(auvmpc_bxcan_stats(&drv)->last_lec, 6u);
    assert_int_equal(auvmpc_bxcan_stats(&drv)->lec_events, 2u);
    bxcan_bus_inject(&bus, &f); /* a good frame: REC back to 119..127 */
    run_bus(5);
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_WARNING);
    assert_in_range(drv.stats.rec, 119u, 127u);
}

static void test_bus_off_and_recovery(void **state)
{
    auvmpc_can_frame_t f = ext_frame(0x77u, 7u);
    int k;
    (void)state;
    bus.fault = BXCAN_FAULT_BIT;
    assert_true(auvmpc_bxcan_send(&drv, &f));
    for (k = 0; k < 31; ++k) {
        assert_true(bxcan_bus_step(&bus));
        auvmpc_bxcan_poll(&drv);
    }
    assert_int_equal(drv.stats.tec, 248u);
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_PASSIVE);
    assert_true(bxcan_bus_step(&bus)); /* 256 > 255 */
    auvmpc_bxcan_poll(&drv);
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_BUS_OFF);
    assert_int_equal(auvmpc_bxcan_stats(&drv)->bus_off_events, 1u);
    assert_int_equal(auvmpc_bxcan_stats(&drv)->last_lec, 5u);
    bus.fault = BXCAN_FAULT_NONE;
    /* bus-off: nothing sent; ABOM counts 128 occurrences of 11 recessive bits */
    for (k = 0; k < 127; ++k) {
        assert_false(bxcan_bus_step(&bus));
        auvmpc_bxcan_poll(&drv);
    }
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_BUS_OFF);
    assert_int_equal(bus.n_log, 0);
    assert_false(bxcan_bus_step(&bus));
    auvmpc_bxcan_poll(&drv);
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_ACTIVE);
    assert_int_equal(drv.stats.tec, 0u);
    /* the frame that was pending goes out after recovery */
    run_bus(5);
    assert_int_equal(bus.n_log, 1);
    assert_int_equal(bus.log[0].frame.data[0], 7u);
    assert_int_equal(auvmpc_bxcan_stats(&drv)->bus_off_events, 1u);
}

static void test_model_bus_off_without_abom(void **state)
{
    auvmpc_can_frame_t f = ext_frame(0x77u, 7u);
    int k;
    (void)state;
    /* ABOM cleared behind the driver's back (init mode needed for MCR bits) */
    model.regs.MCR &= ~AUVMPC_BXCAN_MCR_ABOM;
    bus.fault = BXCAN_FAULT_BIT;
    assert_true(auvmpc_bxcan_send(&drv, &f));
    for (k = 0; k < 32; ++k) {
        assert_true(bxcan_bus_step(&bus));
    }
    bus.fault = BXCAN_FAULT_NONE;
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_BUS_OFF);
    for (k = 0; k < 300; ++k) {
        assert_false(bxcan_bus_step(&bus));
    }
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_BUS_OFF); /* stays off without software */
    /* software recovery: enter and leave initialisation, then 128 x 11 recessive bits */
    model.regs.MCR |= AUVMPC_BXCAN_MCR_INRQ;
    for (k = 0; k < 10; ++k) {
        bxcan_model_sync(&model);
    }
    assert_true((model.regs.MSR & AUVMPC_BXCAN_MSR_INAK) != 0u);
    model.regs.MCR &= ~AUVMPC_BXCAN_MCR_INRQ;
    for (k = 0; k < 10; ++k) {
        bxcan_model_sync(&model);
    }
    for (k = 0; k < 127; ++k) {
        assert_false(bxcan_bus_step(&bus));
    }
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_BUS_OFF);
    assert_false(bxcan_bus_step(&bus));
    assert_int_equal(auvmpc_bxcan_state(&drv), AUVMPC_CAN_STATE_ACTIVE);
}

/* ----------------------------------------------------- peer, loopback */

static void test_two_nodes(void **state)
{
    auvmpc_bxcan_config_t c;
    auvmpc_can_frame_t f = ext_frame(msg_id(16u, 1034u, 5u), 0x5Au), got;
    uint8_t fifo;
    int k;
    (void)state;
    bus.external_ack = false; /* the only acknowledgement is the peer's */
    memset(&model_b, 0, sizeof model_b);
    bxcan_model_reset(&model_b);
    bxcan_bus_attach(&bus, &model_b);
    c = config_for(&model_b, false); /* accept everything into FIFO 0 */
    assert_int_equal(auvmpc_bxcan_init(&drv_b, &c), AUVMPC_BXCAN_OK);
    f.len = 8u;
    for (k = 0; k < 8; ++k) {
        f.data[k] = (uint8_t)(0x10 + k);
    }
    assert_true(auvmpc_bxcan_send(&drv, &f));
    run_bus(5);
    assert_true(auvmpc_bxcan_receive(&drv_b, &got, &fifo));
    assert_int_equal(got.id, f.id);
    assert_int_equal(got.len, 8u);
    assert_memory_equal(got.data, f.data, 8u);
    assert_int_equal(fifo, 0u);
    assert_int_equal(drv.stats.tec, 0u);
    /* and back: node B's esc.Status reaches A through A's DroneCAN filter in FIFO 0 */
    f.data[0] = 0xA5u;
    assert_true(auvmpc_bxcan_send(&drv_b, &f));
    for (k = 0; k < 5; ++k) {
        (void)bxcan_bus_step(&bus);
        auvmpc_bxcan_poll(&drv_b);
    }
    assert_true(auvmpc_bxcan_receive(&drv, &got, &fifo));
    assert_int_equal(got.data[0], 0xA5u);
    assert_int_equal(fifo, 0u);
}

static void test_loopback(void **state)
{
    auvmpc_bxcan_config_t c;
    auvmpc_can_frame_t f = ext_frame(msg_id(16u, 341u, 5u), 0x33u), got;
    uint8_t fifo;
    (void)state;
    bus.external_ack = false;
    memset(&model, 0, sizeof model);
    bxcan_model_reset(&model);
    model.bus = &bus;
    c = config_for(&model, true);
    c.loopback = true;
    assert_int_equal(auvmpc_bxcan_init(&drv, &c), AUVMPC_BXCAN_OK);
    assert_true((model.regs.BTR & AUVMPC_BXCAN_BTR_LBKM) != 0u);
    assert_true(auvmpc_bxcan_send(&drv, &f));
    run_bus(5);
    assert_true(auvmpc_bxcan_receive(&drv, &got, &fifo));
    assert_int_equal(got.data[0], 0x33u);
    assert_int_equal(fifo, 1u);
    assert_int_equal(drv.stats.tec, 0u);
}

static void test_model_sleep_txfp_nart(void **state)
{
    auvmpc_can_frame_t f;
    int k;
    (void)state;
    /* sleep request from normal mode: SLAK follows SLEEP, and clears again */
    model.regs.MCR |= AUVMPC_BXCAN_MCR_SLEEP;
    for (k = 0; k < 5; ++k) {
        bxcan_model_sync(&model);
    }
    assert_true((model.regs.MSR & AUVMPC_BXCAN_MSR_SLAK) != 0u);
    f = ext_frame(0x55u, 0u);
    assert_true(auvmpc_bxcan_send(&drv, &f));
    assert_false(bxcan_bus_step(&bus)); /* asleep: nothing sent */
    model.regs.MCR &= ~AUVMPC_BXCAN_MCR_SLEEP;
    for (k = 0; k < 5; ++k) {
        bxcan_model_sync(&model);
    }
    assert_int_equal(model.regs.MSR & AUVMPC_BXCAN_MSR_SLAK, 0u);
    run_bus(5);
    assert_int_equal(bus.n_log, 1);
    /* TXFP = 1: the model sends by request order, not by id */
    model.regs.MCR |= AUVMPC_BXCAN_MCR_TXFP;
    bxcan_model_sync(&model);
    f = ext_frame(0x300u, 3u);
    assert_true(auvmpc_bxcan_send(&drv, &f));
    f = ext_frame(0x200u, 2u);
    assert_true(auvmpc_bxcan_send(&drv, &f));
    f = ext_frame(0x100u, 1u);
    assert_true(auvmpc_bxcan_send(&drv, &f));
    run_bus(10);
    assert_int_equal(bus.n_log, 4);
    assert_int_equal(bus.log[1].frame.id, 0x300u);
    assert_int_equal(bus.log[2].frame.id, 0x200u);
    assert_int_equal(bus.log[3].frame.id, 0x100u);
    /* NART: one attempt, RQCP without TXOK: the driver counts a failure and frees the frame */
    model.regs.MCR = (model.regs.MCR & ~AUVMPC_BXCAN_MCR_TXFP) | AUVMPC_BXCAN_MCR_NART;
    bxcan_model_sync(&model);
    bus.external_ack = false;
    f = ext_frame(0x66u, 6u);
    assert_true(auvmpc_bxcan_send(&drv, &f));
    assert_true(bxcan_bus_step(&bus));
    auvmpc_bxcan_poll(&drv);
    assert_false(bxcan_bus_step(&bus));
    assert_int_equal(auvmpc_bxcan_stats(&drv)->tx_failed, 1u);
    assert_int_equal(auvmpc_bxcan_tx_free(&drv), AUVMPC_BXCAN_TXQ_LEN);
    assert_int_equal(drv.stats.tec, 8u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_init_handshake),
        cmocka_unit_test(test_init_timeouts),
        cmocka_unit_test(test_timing_1mbit),
        cmocka_unit_test(test_timing_others_and_refused),
        cmocka_unit_test_setup(test_filters_exact, setup),
        cmocka_unit_test_setup(test_filters_end_to_end, setup),
        cmocka_unit_test_setup(test_model_list_mode, setup),
        cmocka_unit_test_setup(test_tx_priority_three_mailboxes, setup),
        cmocka_unit_test_setup(test_tx_preemption, setup),
        cmocka_unit_test_setup(test_tx_abort_loses_race, setup),
        cmocka_unit_test_setup(test_tx_same_id_in_order, setup),
        cmocka_unit_test_setup(test_tx_queue_full_and_bad_frames, setup),
        cmocka_unit_test_setup(test_rx_both_fifos, setup),
        cmocka_unit_test_setup(test_rx_overrun_counted, setup),
        cmocka_unit_test_setup(test_error_states_tx, setup),
        cmocka_unit_test_setup(test_error_states_rx, setup),
        cmocka_unit_test_setup(test_bus_off_and_recovery, setup),
        cmocka_unit_test_setup(test_model_bus_off_without_abom, setup),
        cmocka_unit_test_setup(test_two_nodes, setup),
        cmocka_unit_test_setup(test_loopback, setup),
        cmocka_unit_test_setup(test_model_sleep_txfp_nart, setup),
    };
    return cmocka_run_group_tests_name("bxcan", tests, NULL, NULL);
}
