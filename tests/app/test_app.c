/*
 * The firmware application in process (firmware/app's modules with params.c,
 * trajectory.c, the CAN link and the core) on the fake HAL of tests/fuzz,
 * under clang's ASan and UBSan with float-cast-overflow: parameters,
 * signing, the control schedule, the clocks of a lockstep run, the zero
 * repeats, the parser restart, the standard modes protocol (its state in the
 * context, CURRENT_MODE on every change), and the CAN link's handling of bad
 * ESC data and of a missing peer, per-client parameter lists, a lost storage
 * locking signing and a failed save said. Each finding of the first
 * reliability pass has its regression test here (named after it). The invariants of tests/fuzz/app_harness.h hold in
 * every test (finite MAVLink floats, tau in bounds, one thruster command per
 * ODOMETRY plus the application's counted repeats).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#define HARNESS_FAIL(msg) fail_msg("invariant broken: %s", msg)
#include "../fuzz/app_harness.h"
#include "can_link.h"
#include "can_slcan.h"

static uint8_t in_buf[65536];
static size_t in_len;
static mavlink_status_t gcs_status; /* the ground station's side (signing when keyed) */
static mavlink_signing_t gcs_signing;
static mavlink_signing_streams_t gcs_streams;

static void gcs_send(mavlink_message_t *m)
{
    in_len += mavlink_msg_to_send_buffer(in_buf + in_len, m);
}

/* Give what was queued to the application, polling until it has read it all. */
static void deliver(uint64_t dt_us)
{
    size_t done = 0;
    int guard = 0;
    while (done < in_len && guard++ < 100) {
        fake_hal_feed(AUVMPC_HAL_STREAM_MAVLINK, in_buf + done, in_len - done);
        harness_poll(dt_us);
        done += fake_streams[AUVMPC_HAL_STREAM_MAVLINK].in_pos;
    }
    fake_hal_feed(AUVMPC_HAL_STREAM_MAVLINK, NULL, 0);
    in_len = 0;
}

static void finalize(mavlink_message_t *m, uint32_t msgid)
{
    const mavlink_msg_entry_t *e = mavlink_get_msg_entry(msgid);
    mavlink_finalize_message_buffer(m, 255, 190, &gcs_status, e->min_msg_len, e->max_msg_len, e->crc_extra);
}

static void odometry(uint64_t t_us, float x, float y, float z, float u)
{
    mavlink_message_t m;
    const float q[4] = {1.0f, 0.0f, 0.0f, 0.0f};
    float cov[21];
    memset(cov, 0, sizeof cov);
    cov[0] = NAN;
    mavlink_msg_odometry_pack_chan(255, 190, APP_CHAN, &m, t_us, MAV_FRAME_LOCAL_NED, MAV_FRAME_BODY_FRD, x, y, z,
                                   q, u, 0, 0, 0, 0, 0, cov, cov, 0, 0, 100);
    finalize(&m, MAVLINK_MSG_ID_ODOMETRY);
    gcs_send(&m);
}

static void command(uint16_t cmd, float p1)
{
    mavlink_message_t m;
    mavlink_msg_command_long_pack_chan(255, 190, APP_CHAN, &m, 1, 1, cmd, 0, p1, 0, 0, 0, 0, 0, 0);
    finalize(&m, MAVLINK_MSG_ID_COMMAND_LONG);
    gcs_send(&m);
}

static void param_set(const char *name, float v, uint8_t type)
{
    mavlink_message_t m;
    char id[16];
    memset(id, 0, sizeof id);
    strncpy(id, name, sizeof id);
    mavlink_msg_param_set_pack_chan(255, 190, APP_CHAN, &m, 1, 1, id, v, type);
    finalize(&m, MAVLINK_MSG_ID_PARAM_SET);
    gcs_send(&m);
}

static void water_current(float vn, float ve)
{
    mavlink_message_t m;
    mavlink_msg_auvmpc_water_current_pack_chan(255, 190, APP_CHAN, &m, 0, vn, ve, 0.0f, NAN, 100);
    finalize(&m, MAVLINK_MSG_ID_AUVMPC_WATER_CURRENT);
    gcs_send(&m);
}

/* The last frame of msgid the application sent, NULL when none. */
static const mavlink_message_t *sent(uint32_t msgid)
{
    size_t i;
    for (i = harness_out_n; i > 0; --i) {
        if (harness_out[i - 1].msgid == msgid) {
            return &harness_out[i - 1];
        }
    }
    return NULL;
}

static int setup(void **state)
{
    (void)state;
    memset(&gcs_status, 0, sizeof gcs_status);
    in_len = 0;
    harness_app_start(false);
    return 0;
}

/* Armed, the spiral started, on the lockstep protocol of hil_sim. */
static void arm_and_start(void)
{
    odometry(1, 0, 10, 0, 0);
    command(MAV_CMD_COMPONENT_ARM_DISARM, 1.0f);
    command(MAV_CMD_MISSION_START, 0.0f);
    deliver(1000);
    assert_true(app.modes.armed && app.modes.running);
}

/* ------------------------------------------------------- standard modes */

static void command2(uint16_t cmd, float p1, float p2)
{
    mavlink_message_t m;
    mavlink_msg_command_long_pack_chan(255, 190, APP_CHAN, &m, 1, 1, cmd, 0, p1, p2, 0, 0, 0, 0, 0);
    finalize(&m, MAVLINK_MSG_ID_COMMAND_LONG);
    gcs_send(&m);
}

/* The result of the last COMMAND_ACK of a command (-1: none). */
static int acked(uint16_t cmd)
{
    size_t i;
    for (i = harness_out_n; i > 0; --i) {
        if (harness_out[i - 1].msgid == MAVLINK_MSG_ID_COMMAND_ACK &&
            mavlink_msg_command_ack_get_command(&harness_out[i - 1]) == cmd) {
            return mavlink_msg_command_ack_get_result(&harness_out[i - 1]);
        }
    }
    return -1;
}

/* AVAILABLE_MODES (std_modes.h) after the acknowledgement of its request, in
 * index order, all or one, none for an index out of range; the request's
 * state lives in the context (app.tel.std), so a fuzz input restored from
 * the snapshot starts from the same state. DO_SET_STANDARD_MODE. */
static void test_std_modes_available_modes_and_set(void **state)
{
    size_t i, first_ack = SIZE_MAX;
    unsigned n = 0;
    (void)state;
    assert_int_equal(app.tel.std.seen, 0u);
    assert_int_equal(app.tel.std.next, 0u);
    command2(MAV_CMD_REQUEST_MESSAGE, (float)MAVLINK_MSG_ID_AVAILABLE_MODES, 0.0f);
    deliver(1000);
    assert_int_equal(acked(MAV_CMD_REQUEST_MESSAGE), MAV_RESULT_ACCEPTED);
    for (i = 0; i < harness_out_n; ++i) {
        const mavlink_message_t *m = &harness_out[i];
        if (m->msgid == MAVLINK_MSG_ID_COMMAND_ACK && first_ack == SIZE_MAX) {
            first_ack = i;
        }
        if (m->msgid == MAVLINK_MSG_ID_AVAILABLE_MODES) {
            mavlink_available_modes_t am;
            mavlink_msg_available_modes_decode(m, &am);
            assert_true(first_ack != SIZE_MAX && i > first_ack); /* after the acknowledgement */
            assert_int_equal(am.mode_index, n + 1u);
            assert_int_equal(am.number_modes, AUVMPC_STD_MODES_N);
            n++;
        }
    }
    assert_int_equal(n, AUVMPC_STD_MODES_N);
    /* one by index: CIRCLE, advanced */
    harness_out_n = 0;
    command2(MAV_CMD_REQUEST_MESSAGE, (float)MAVLINK_MSG_ID_AVAILABLE_MODES, 4.0f);
    deliver(1000);
    assert_int_equal(acked(MAV_CMD_REQUEST_MESSAGE), MAV_RESULT_ACCEPTED);
    {
        const mavlink_message_t *m = sent(MAVLINK_MSG_ID_AVAILABLE_MODES);
        mavlink_available_modes_t am;
        assert_non_null(m);
        mavlink_msg_available_modes_decode(m, &am);
        assert_int_equal(am.mode_index, 4);
        assert_int_equal(am.custom_mode, APP_MODE_CIRCLE);
        assert_int_equal(am.properties, MAV_MODE_PROPERTY_ADVANCED);
    }
    /* out of range: denied, nothing */
    harness_out_n = 0;
    command2(MAV_CMD_REQUEST_MESSAGE, (float)MAVLINK_MSG_ID_AVAILABLE_MODES, (float)AUVMPC_STD_MODES_N + 1.0f);
    deliver(1000);
    assert_int_equal(acked(MAV_CMD_REQUEST_MESSAGE), MAV_RESULT_DENIED);
    assert_null(sent(MAVLINK_MSG_ID_AVAILABLE_MODES));
    /* DO_SET_STANDARD_MODE: no such mode here, the mode in force, AUTO while disarmed */
    command(MAV_CMD_DO_SET_STANDARD_MODE, (float)MAV_STANDARD_MODE_ORBIT);
    deliver(1000);
    assert_int_equal(acked(MAV_CMD_DO_SET_STANDARD_MODE), MAV_RESULT_FAILED);
    command(MAV_CMD_DO_SET_STANDARD_MODE, (float)MAV_STANDARD_MODE_POSITION_HOLD);
    deliver(1000);
    assert_int_equal(acked(MAV_CMD_DO_SET_STANDARD_MODE), MAV_RESULT_ACCEPTED);
    command(MAV_CMD_DO_SET_STANDARD_MODE, (float)MAV_STANDARD_MODE_MISSION);
    deliver(1000);
    assert_int_equal(acked(MAV_CMD_DO_SET_STANDARD_MODE), MAV_RESULT_TEMPORARILY_REJECTED);
    assert_int_equal(app_mode(), APP_MODE_POSHOLD);
}

/* CURRENT_MODE goes with HEARTBEAT, and both go at once on a change of mode
 * that no mode command made (a disarm in CIRCLE falls back to POSHOLD), not
 * a HEARTBEAT period later. */
static void test_std_modes_current_mode_on_every_change(void **state)
{
    const mavlink_message_t *m;
    int k;
    (void)state;
    arm_and_start();
    assert_int_equal(app_mode(), APP_MODE_CIRCLE);
    for (k = 0; k < 20; ++k) {
        harness_poll(1000);
    }
    m = sent(MAVLINK_MSG_ID_CURRENT_MODE);
    assert_non_null(m);
    assert_int_equal(mavlink_msg_current_mode_get_custom_mode(m), APP_MODE_CIRCLE);
    assert_int_equal(mavlink_msg_current_mode_get_standard_mode(m), MAV_STANDARD_MODE_NON_STANDARD);
    harness_out_n = 0;
    harness_poll(1000);
    assert_null(sent(MAVLINK_MSG_ID_CURRENT_MODE)); /* not due yet: HEARTBEAT's 1 Hz */
    command(MAV_CMD_COMPONENT_ARM_DISARM, 0.0f);
    deliver(1000);
    harness_poll(1000);
    m = sent(MAVLINK_MSG_ID_CURRENT_MODE);
    assert_non_null(m);
    assert_int_equal(mavlink_msg_current_mode_get_custom_mode(m), APP_MODE_POSHOLD);
    assert_int_equal(mavlink_msg_current_mode_get_standard_mode(m), MAV_STANDARD_MODE_POSITION_HOLD);
    assert_non_null(sent(MAVLINK_MSG_ID_HEARTBEAT));
    assert_true(fake_now_us < 500000u); /* well before the next HEARTBEAT period */
}

/* -------------------------------------------------------------- findings */

/* Finding 3: PARAM_SET MPC_O_NP = 2.147e10 ran (float)(int32_t)value (UB) before the range check. */
static void test_finding3_param_int_cast_out_of_range(void **state)
{
    (void)state;
    const int idx = auvmpc_params_find("MPC_O_NP");
    const float before = app.par.params.value[idx];
    assert_int_equal(auvmpc_params_check((uint16_t)idx, 2.147e10f, MAV_PARAM_TYPE_INT32), AUVMPC_PARAM_OUT_OF_RANGE);
    assert_int_equal(auvmpc_params_check((uint16_t)idx, -3e9f, MAV_PARAM_TYPE_INT32), AUVMPC_PARAM_OUT_OF_RANGE);
    assert_int_equal(auvmpc_params_check((uint16_t)idx, 2.5f, MAV_PARAM_TYPE_INT32), AUVMPC_PARAM_NOT_INTEGER);
    param_set("MPC_O_NP", 2.147e10f, MAV_PARAM_TYPE_INT32);
    deliver(1000);
    assert_true(app.par.params.value[idx] == before);
    assert_int_equal(app.cnt.param_rejected, 1);
    assert_non_null(sent(MAVLINK_MSG_ID_PARAM_VALUE)); /* the old value re-sent */
    /* A telemetry rate of 1e-20 Hz: its period is bounded before the cast. */
    param_set("TEL_ATT_HZ", 1e-20f, MAV_PARAM_TYPE_REAL32);
    deliver(1000);
    odometry(1, 0, 0, 0, 0);
    deliver(200000);
    assert_true(app.tel.tel_next[TEL_ATT] <= fake_now_us + 1000000000000u);
}

/* Finding 2: an unsigned SETUP_SIGNING with initial_timestamp = 2^63 locked every signed sender out. */
static void test_finding2_signing_timestamp_beyond_48_bits(void **state)
{
    (void)state;
    mavlink_message_t m;
    uint8_t key[32];
    memset(key, 7, sizeof key);
    mavlink_msg_setup_signing_pack_chan(255, 190, APP_CHAN, &m, 1, 1, key, ((uint64_t)1u) << 63);
    finalize(&m, MAVLINK_MSG_ID_SETUP_SIGNING);
    gcs_send(&m);
    deliver(1000);
    assert_false(app.sign.keyed);
    assert_int_equal(fake_storage_saves, 0);
    /* An image that holds such a clock (written before the check) keeps its key, clock reset. */
    mavlink_msg_setup_signing_pack_chan(255, 190, APP_CHAN, &m, 1, 1, key, 1000);
    finalize(&m, MAVLINK_MSG_ID_SETUP_SIGNING);
    gcs_send(&m);
    deliver(1000);
    assert_true(app.sign.keyed);
    app.sign.signing.timestamp = ((uint64_t)1u) << 63;
    app_store_save();
    harness_app_start(true);
    assert_true(app.sign.keyed);
    assert_true(app.sign.signing.timestamp < 100u); /* 0, plus one per frame it has signed since */
}

/* Signing end to end: keyed, a signed command is taken, unsigned and replayed ones are refused. */
static void test_signing_signed_unsigned_replayed(void **state)
{
    (void)state;
    mavlink_message_t m;
    uint8_t key[32];
    uint8_t frame[MAVLINK_MAX_PACKET_LEN];
    uint16_t flen;
    uint32_t bad0;
    memset(key, 0x5A, sizeof key);
    mavlink_msg_setup_signing_pack_chan(255, 190, APP_CHAN, &m, 1, 1, key, 5000);
    finalize(&m, MAVLINK_MSG_ID_SETUP_SIGNING);
    gcs_send(&m);
    odometry(1, 0, 0, 0, 0);
    deliver(1000);
    assert_true(app.sign.keyed);
    bad0 = app.cnt.rx_bad_signature;
    command(MAV_CMD_COMPONENT_ARM_DISARM, 1.0f); /* unsigned */
    deliver(1000);
    assert_false(app.modes.armed);
    assert_int_equal(app.cnt.rx_bad_signature, bad0 + 1);
    memset(&gcs_signing, 0, sizeof gcs_signing);
    memcpy(gcs_signing.secret_key, key, 32);
    gcs_signing.timestamp = 6000;
    gcs_signing.flags = MAVLINK_SIGNING_FLAG_SIGN_OUTGOING;
    gcs_status.signing = &gcs_signing;
    gcs_status.signing_streams = &gcs_streams;
    command(MAV_CMD_COMPONENT_ARM_DISARM, 1.0f); /* signed */
    memcpy(frame, in_buf, in_len);
    flen = (uint16_t)in_len;
    deliver(1000);
    assert_true(app.modes.armed);
    command(MAV_CMD_COMPONENT_ARM_DISARM, 0.0f);
    deliver(1000);
    assert_false(app.modes.armed);
    memcpy(in_buf, frame, flen); /* the arm command again: a replay */
    in_len = flen;
    deliver(1000);
    assert_false(app.modes.armed);
    assert_int_equal(app.cnt.rx_bad_signature, bad0 + 2);
}

/* Finding 4 (MAVLink side): a peer that died 6 bytes into a frame took the next peer's first frame. */
static void test_finding4_parser_restart_on_new_peer(void **state)
{
    (void)state;
    int round;
    for (round = 0; round < 10; ++round) {
        mavlink_message_t m;
        uint8_t frame[MAVLINK_MAX_PACKET_LEN];
        uint16_t n;
        const uint32_t rx0 = app.cnt.rx_frames;
        mavlink_msg_param_request_read_pack_chan(255, 190, APP_CHAN, &m, 1, 1, "", (int16_t)round);
        finalize(&m, MAVLINK_MSG_ID_PARAM_REQUEST_READ);
        n = mavlink_msg_to_send_buffer(frame, &m);
        fake_hal_feed(AUVMPC_HAL_STREAM_MAVLINK, frame, 6); /* the old peer dies here */
        harness_poll(1000);
        auvmpc_app_link_restart();                      /* the port: a new peer */
        harness_out_n = 0;
        fake_hal_feed(AUVMPC_HAL_STREAM_MAVLINK, frame, n);
        harness_poll(1000);
        assert_int_equal(app.cnt.rx_frames, rx0 + 1);
        assert_non_null(sent(MAVLINK_MSG_ID_PARAM_VALUE));
    }
}

/* Finding 5: the failsafe's zero was sent once; disarmed or in failsafe, zero is now repeated every MPC_TS. */
static void test_finding5_zero_repeated_disarmed_and_failsafe(void **state)
{
    (void)state;
    uint64_t calls;
    int k;
    arm_and_start();
    odometry(0, 0, 10, 0, 0); /* the run's first step: a command */
    deliver(1000);
    calls = harness_sink.calls;
    /* armed and navigating: nothing on its own, however long the host takes */
    harness_poll(1500000); /* 1.5 s < FS_NAV_TMO = 2 s */
    assert_true(harness_sink.calls == calls);
    /* navigation lost: the failsafe's zero, then again every Ts (0.5 s) */
    harness_poll(1000000);
    assert_true(app.sched.failsafe);
    assert_true(harness_sink.calls == calls + 1);
    for (k = 0; k < 4; ++k) {
        harness_poll(500000);
        assert_true(harness_sink.calls == calls + 2 + (uint64_t)k);
        assert_false(harness_sink.last_enabled);
    }
    /* disarmed: the same */
    odometry(3000000, 0, 10, 0, 0);
    command(MAV_CMD_COMPONENT_ARM_DISARM, 0.0f);
    deliver(1000);
    calls = harness_sink.calls;
    harness_poll(499000);
    harness_poll(2000);
    assert_true(harness_sink.calls == calls + 1);
    assert_false(harness_sink.last_enabled);
}

/* Finding 7: ODOMETRY time near 2^64 stepped on every message; a clock alternating backwards every other one. */
static void test_finding7_schedule_wrap_and_alternating_clock(void **state)
{
    (void)state;
    uint64_t t = UINT64_MAX - 2000000u;
    uint32_t steps0;
    int k;
    odometry(t, 0, 0, 0, 0);
    deliver(1000);
    steps0 = app.cnt.control_steps;
    for (k = 1; k <= 40; ++k) { /* 40 x 50 ms = 2 s: 4 steps at Ts = 0.5 s, the last messages at 2^64 - 1 */
        const uint64_t tk = t + (uint64_t)k * 50000u;
        odometry(tk > t ? tk : UINT64_MAX, 0, 0, 0, 0);
        deliver(1000);
    }
    assert_int_equal(app.cnt.control_steps - steps0, 4);
    for (k = 0; k < 10; ++k) { /* still 2^64 - 1: no step */
        odometry(UINT64_MAX, 0, 0, 0, 0);
        deliver(1000);
    }
    assert_int_equal(app.cnt.control_steps - steps0, 4);
    /* alternating 1000 s / 999.99 s */
    odometry(1000000000u, 0, 0, 0, 0); /* back: restart, a step */
    deliver(1000);
    steps0 = app.cnt.control_steps;
    for (k = 0; k < 20; ++k) {
        odometry(k % 2 ? 1000000000u : 999990000u, 0, 0, 0, 0);
        deliver(1000);
    }
    assert_true(app.cnt.control_steps - steps0 <= 1u);
}

/* Finding 1: an esc.Status with a valid CRC and NaN/Inf float16 voltage reached AUVMPC_ESC_STATUS. */
static auvmpc_can_link_t can;
static void can_send_esc_status_raw(const auvmpc_dc_esc_status_t *st, uint8_t node, uint8_t tid, bool inf_current)
{
    uint8_t payload[16], text[AUVMPC_DC_FRAMES_MAX * AUVMPC_SLCAN_FRAME_TEXT_MAX + 4];
    size_t len = 0, nf = 0, tl = 0, i;
    auvmpc_can_frame_t frames[AUVMPC_DC_FRAMES_MAX];
    auvmpc_dc_id_t id;
    memset(&id, 0, sizeof id);
    id.priority = 16;
    id.data_type_id = AUVMPC_DC_ESC_STATUS_DTID;
    id.source_node = node;
    assert_int_equal(auvmpc_dc_esc_status_encode(st, payload, sizeof payload, &len), AUVMPC_OK);
    if (inf_current) { /* the encoder saturates; a peer may still send float16 Inf (0x7C00, bits 48..63) */
        payload[6] = 0x00;
        payload[7] = 0x7C;
    }
    assert_int_equal(auvmpc_dc_frames_from_transfer(&id, AUVMPC_DC_ESC_STATUS_SIGNATURE, tid, payload, len, frames,
                                                    &nf), AUVMPC_OK);
    text[tl++] = 'O';
    text[tl++] = '\r';
    for (i = 0; i < nf; ++i) {
        tl += auvmpc_slcan_format(&frames[i], text + tl, sizeof text - tl);
    }
    fake_hal_feed(AUVMPC_HAL_STREAM_CAN, text, tl);
    auvmpc_can_link_poll(&can);
}

static void can_send_esc_status(const auvmpc_dc_esc_status_t *st, uint8_t node, uint8_t tid)
{
    can_send_esc_status_raw(st, node, tid, false);
}

static void test_finding1_nonfinite_esc_status(void **state)
{
    (void)state;
    auvmpc_dc_esc_status_t st;
    int32_t rpm[4];
    float v[4], c[4];
    const mavlink_message_t *m;
    auvmpc_can_slcan_init();
    assert_int_equal(auvmpc_can_link_init(&can), AUVMPC_OK);
    auvmpc_app_set_esc_source(auvmpc_can_link_esc_telemetry, &can);
    memset(&st, 0, sizeof st);
    st.esc_index = 1;
    st.rpm = 1200;
    st.voltage = NAN;
    st.current = 2.0f;
    can_send_esc_status(&st, 21, 1);
    st.voltage = 16.0f;
    can_send_esc_status_raw(&st, 21, 2, true);
    assert_int_equal(can.stats.esc_status_bad, 2);
    assert_int_equal(auvmpc_can_link_esc_report(&can, 0, fake_now_us, rpm, v, c), 0);
    st.current = 2.5f;
    can_send_esc_status(&st, 21, 3);
    assert_int_equal(can.stats.esc_status_rx, 1);
    odometry(1, 0, 0, 0, 0);
    deliver(200000); /* ACTUATOR_OUTPUT_STATUS, then AUVMPC_ESC_STATUS: its floats checked finite */
    m = sent(MAVLINK_MSG_ID_AUVMPC_ESC_STATUS);
    assert_non_null(m);
    assert_true(mavlink_msg_auvmpc_esc_status_get_index(m) == 0);
}

/* Finding 4 (CAN side) and hal_write honesty: half an SLCAN line of the old peer; no peer, no RawCommand counted. */
static void test_finding4_slcan_restart_and_no_peer(void **state)
{
    (void)state;
    const char *half = "T0000000";
    const auvmpc_real_t tau[AUVMPC_NDOF] = {1, 0, 0, 0, 0};
    auvmpc_can_slcan_init();
    assert_int_equal(auvmpc_can_link_init(&can), AUVMPC_OK);
    fake_hal_feed(AUVMPC_HAL_STREAM_CAN, (const uint8_t *)"O\r", 2);
    auvmpc_can_link_poll(&can);
    fake_hal_feed(AUVMPC_HAL_STREAM_CAN, (const uint8_t *)half, strlen(half));
    auvmpc_can_link_poll(&can);
    auvmpc_can_slcan_peer_changed();
    assert_int_equal(auvmpc_can_slcan_parser()->stats.dropped_partial, 1);
    fake_hal_feed(AUVMPC_HAL_STREAM_CAN, (const uint8_t *)"V\r", 2);
    auvmpc_can_link_poll(&can);
    assert_int_equal(auvmpc_can_slcan_parser()->stats.malformed, 0);
    assert_int_equal(auvmpc_can_slcan_parser()->stats.commands, 2);
    fake_streams[AUVMPC_HAL_STREAM_CAN].peer = false;
    auvmpc_can_link_actuator(&can, tau, true, 5);
    assert_int_equal(can.stats.raw_commands, 0);
    assert_int_equal(can.stats.raw_command_overflow, 1);
    fake_streams[AUVMPC_HAL_STREAM_CAN].peer = true;
    auvmpc_can_link_actuator(&can, tau, true, 6);
    assert_int_equal(can.stats.raw_commands, 1);
}

/* Whether the application sent a STATUSTEXT containing what. */
static bool said(const char *what)
{
    size_t i;
    for (i = 0; i < harness_out_n; ++i) {
        if (harness_out[i].msgid == MAVLINK_MSG_ID_STATUSTEXT) {
            char text[51];
            mavlink_msg_statustext_get_text(&harness_out[i], text);
            text[50] = '\0';
            if (strstr(text, what) != NULL) {
                return true;
            }
        }
    }
    return false;
}

/* MAV_CMD_AUVMPC_THRUSTER_HEALTH: DENIED without a thruster link; with one,
 * thruster 3 failed by the operator (ACCEPTED, said), the allocation's next
 * command reallocates over the rest (the health source's mask and its
 * STATUSTEXT, thruster 3's command zero), healthy again; bad arguments FAILED
 * and the health untouched. */
static void test_operator_thruster_health_command(void **state)
{
    const auvmpc_real_t tau[AUVMPC_NDOF] = {10, 0, 5, 0, 0};
    (void)state;
    command2(MAV_CMD_AUVMPC_THRUSTER_HEALTH, 3.0f, 1.0f);
    deliver(1000);
    assert_int_equal(acked(MAV_CMD_AUVMPC_THRUSTER_HEALTH), MAV_RESULT_DENIED);
    auvmpc_can_slcan_init();
    assert_int_equal(auvmpc_can_link_init(&can), AUVMPC_OK);
    auvmpc_app_set_health_source(auvmpc_can_link_health, &can);
    auvmpc_app_set_thruster_word_sink(auvmpc_can_link_thruster_word, &can);
    fake_streams[AUVMPC_HAL_STREAM_CAN].peer = true;
    fake_hal_feed(AUVMPC_HAL_STREAM_CAN, (const uint8_t *)"O\r", 2);
    auvmpc_can_link_poll(&can);
    auvmpc_can_link_actuator(&can, tau, true, 10);
    assert_true(can.last_cmd[2] != 0);
    harness_out_n = 0;
    command2(MAV_CMD_AUVMPC_THRUSTER_HEALTH, 3.0f, 1.0f);
    deliver(1000);
    assert_int_equal(acked(MAV_CMD_AUVMPC_THRUSTER_HEALTH), MAV_RESULT_ACCEPTED);
    assert_true(said("thruster 3 failed (operator)"));
    assert_int_equal(can.health.state[2], AUVMPC_THR_OPERATOR);
    auvmpc_can_link_actuator(&can, tau, true, 20); /* the next control step's command */
    assert_int_equal(can.last_cmd[2], 0);
    app_thruster_health_poll();
    harness_poll(1000); /* the queued STATUSTEXT out */
    assert_int_equal(app.sched.thr_failed, 1u << 2);
    assert_true(said("thrusters: 1 failed, reallocated over the rest"));
    harness_out_n = 0;
    command2(MAV_CMD_AUVMPC_THRUSTER_HEALTH, 9.0f, 1.0f);
    command2(MAV_CMD_AUVMPC_THRUSTER_HEALTH, 2.0f, 0.5f);
    command2(MAV_CMD_AUVMPC_THRUSTER_HEALTH, NAN, 1.0f);
    deliver(1000);
    assert_int_equal(acked(MAV_CMD_AUVMPC_THRUSTER_HEALTH), MAV_RESULT_FAILED);
    assert_int_equal(can.health.state[1], AUVMPC_THR_OK);
    command2(MAV_CMD_AUVMPC_THRUSTER_HEALTH, 3.0f, 0.0f);
    deliver(1000);
    assert_int_equal(acked(MAV_CMD_AUVMPC_THRUSTER_HEALTH), MAV_RESULT_ACCEPTED);
    assert_true(said("thruster 3 healthy (operator)"));
    auvmpc_can_link_actuator(&can, tau, true, 30);
    assert_true(can.last_cmd[2] != 0);
    app_thruster_health_poll();
    assert_int_equal(app.sched.thr_failed, 0u);
    auvmpc_app_set_health_source(NULL, NULL);
    auvmpc_app_set_thruster_word_sink(NULL, NULL);
}

/* Finding 6: 16 start frames from fake nodes starved every multi-frame esc.Status for 2 s. */
static void test_finding6_fake_starts_cannot_starve(void **state)
{
    (void)state;
    auvmpc_dc_esc_status_t st;
    uint8_t text[64];
    int k;
    auvmpc_can_slcan_init();
    assert_int_equal(auvmpc_can_link_init(&can), AUVMPC_OK);
    fake_hal_feed(AUVMPC_HAL_STREAM_CAN, (const uint8_t *)"O\r", 2);
    auvmpc_can_link_poll(&can);
    for (k = 0; k < 16; ++k) { /* start frames of esc.Status that never continue, nodes 40..55 */
        auvmpc_can_frame_t f;
        size_t n;
        memset(&f, 0, sizeof f);
        f.id = (16u << 24) | ((uint32_t)AUVMPC_DC_ESC_STATUS_DTID << 8) | (uint32_t)(40 + k);
        f.len = 8;
        f.data[7] = 0x80u; /* start, not end, toggle 0, tid 0 */
        n = auvmpc_slcan_format(&f, text, sizeof text);
        fake_now_us += 1000;
        fake_hal_feed(AUVMPC_HAL_STREAM_CAN, text, n);
        auvmpc_can_link_poll(&can);
    }
    memset(&st, 0, sizeof st);
    st.esc_index = 3;
    st.voltage = 16.0f;
    st.rpm = 100;
    fake_now_us += 1000;
    can_send_esc_status(&st, 23, 9);
    assert_int_equal(can.stats.esc_status_rx, 1);
    assert_int_equal(can.rx.stats.no_session, 1);
}

/* The SLCAN implementation of hal.h's CAN frame seam: channel state from O/C, free slots from
 * the stream's room, a send refused whole when the line does not fit, a frame in, the scan bound. */
static void test_can_slcan_seam(void **state)
{
    (void)state;
    auvmpc_can_frame_t f, got;
    uint8_t line[AUVMPC_SLCAN_FRAME_TEXT_MAX];
    static uint8_t junk[AUVMPC_CAN_SLCAN_SCAN_MAX + 64];
    size_t n, len;
    const uint8_t *out;
    auvmpc_can_slcan_init();
    fake_hal_take(AUVMPC_HAL_STREAM_CAN, &len);
    assert_int_equal(auvmpc_hal_can_state(), AUVMPC_CAN_STATE_DOWN);
    fake_hal_feed(AUVMPC_HAL_STREAM_CAN, (const uint8_t *)"O\rV\r", 4);
    assert_false(auvmpc_hal_can_receive(&got)); /* commands only: answered, no frame */
    out = fake_hal_take(AUVMPC_HAL_STREAM_CAN, &len);
    assert_int_equal(len, 7);
    assert_memory_equal(out, "\rV0100\r", 7);
    assert_int_equal(auvmpc_hal_can_state(), AUVMPC_CAN_STATE_ACTIVE);
    memset(&f, 0, sizeof f);
    f.id = 0x10040A0Au;
    f.extended = true;
    f.len = 2;
    f.data[0] = 0xAB;
    f.data[1] = 0xC0;
    fake_streams[AUVMPC_HAL_STREAM_CAN].space = 3u * AUVMPC_SLCAN_FRAME_TEXT_MAX + 5u;
    assert_int_equal(auvmpc_hal_can_tx_free(), 3);
    fake_streams[AUVMPC_HAL_STREAM_CAN].space = 10u; /* "T10040A0A2ABC0\r" is 15 bytes */
    assert_false(auvmpc_hal_can_send(&f));
    fake_hal_take(AUVMPC_HAL_STREAM_CAN, &len);
    assert_int_equal(len, 0);
    assert_int_equal(auvmpc_can_slcan_stats()->frames_refused, 1);
    fake_streams[AUVMPC_HAL_STREAM_CAN].space = FAKE_HAL_OUT_MAX;
    assert_true(auvmpc_hal_can_send(&f));
    out = fake_hal_take(AUVMPC_HAL_STREAM_CAN, &len);
    assert_int_equal(len, 15);
    assert_memory_equal(out, "T10040A0A2ABC0\r", 15);
    /* the line back in is the frame, extended */
    n = auvmpc_slcan_format(&f, line, sizeof line);
    fake_hal_feed(AUVMPC_HAL_STREAM_CAN, line, n);
    assert_true(auvmpc_hal_can_receive(&got));
    assert_true(got.extended);
    assert_int_equal(got.id, f.id);
    assert_int_equal(got.len, 2);
    assert_memory_equal(got.data, f.data, 2);
    assert_false(auvmpc_hal_can_receive(&got));
    /* a long run of garbage: one call scans at most AUVMPC_CAN_SLCAN_SCAN_MAX bytes, the next goes on */
    memset(junk, 'x', sizeof junk);
    junk[sizeof junk - 1] = '\r';
    fake_hal_feed(AUVMPC_HAL_STREAM_CAN, junk, sizeof junk);
    assert_false(auvmpc_hal_can_receive(&got));
    assert_int_equal(fake_streams[AUVMPC_HAL_STREAM_CAN].in_pos, AUVMPC_CAN_SLCAN_SCAN_MAX);
    assert_false(auvmpc_hal_can_receive(&got));
    assert_int_equal(fake_streams[AUVMPC_HAL_STREAM_CAN].in_pos, sizeof junk);
    assert_int_equal(auvmpc_can_slcan_parser()->stats.overflow, 1);
    /* C closes the channel: DOWN */
    fake_hal_feed(AUVMPC_HAL_STREAM_CAN, (const uint8_t *)"C\r", 2);
    assert_false(auvmpc_hal_can_receive(&got));
    assert_int_equal(auvmpc_hal_can_state(), AUVMPC_CAN_STATE_DOWN);
}

/* ----------------------------------------------------- lockstep clocks */

/* Run a lockstep session of n plant steps of 50 ms (FS_NAV_TMO 2 s, the default; the current told
 * before each control step, as hil_sim does); at step stall_at the host stalls stall_us of HAL time
 * between the current and the ODOMETRY (a slow or loaded host). Records each ODOMETRY's answer. */
static void lockstep_run(int n, int stall_at, uint64_t stall_us, auvmpc_real_t out[][AUVMPC_NDOF])
{
    int k;
    setup(NULL);
    arm_and_start();
    for (k = 0; k < n; ++k) {
        const uint64_t t = (uint64_t)k * 50000u;
        uint64_t calls;
        if (k % 10 == 0) {
            water_current(0.15f, 0.15f);
            deliver(300);
        }
        if (k == stall_at) {
            harness_poll(stall_us); /* nothing arrives meanwhile */
        }
        calls = harness_sink.calls;
        odometry(t, 0.02f * (float)k, 10.0f - 0.01f * (float)k, 0.001f * (float)k, 0.05f);
        deliver(300);
        assert_true(harness_sink.calls == calls + 1); /* one answer per ODOMETRY */
        memcpy(out[k], harness_tau_log[(harness_sink.calls - 1u) % HARNESS_LOG], sizeof out[k]);
    }
}

static auvmpc_real_t run_a[60][AUVMPC_NDOF], run_b[60][AUVMPC_NDOF], run_c[60][AUVMPC_NDOF];

/* The told current's freshness followed the HAL clock (cur_real_us): a slow host made it untold;
 * a stall beyond FS_NAV_TMO reset the controller at recovery. Same commands now. */
static void test_lockstep_same_commands_under_host_stalls(void **state)
{
    (void)state;
    lockstep_run(60, -1, 0, run_a);
    assert_true(app.sched.current_used);
    lockstep_run(60, 30, 3000000u, run_b); /* 3 s: failsafe tripped, the current stale by the wall clock */
    assert_true(app.sched.current_used);
    assert_memory_equal(run_a, run_b, sizeof run_a);
    lockstep_run(60, 45, 30000000u, run_c); /* 30 s between two plant steps */
    assert_memory_equal(run_a, run_c, sizeof run_a);
}

/* ------------------------------------------- storage faults, parameter lists */

static void finalize_from(mavlink_message_t *m, uint32_t msgid, uint8_t sysid, uint8_t compid)
{
    const mavlink_msg_entry_t *e = mavlink_get_msg_entry(msgid);
    mavlink_status_t st;
    memset(&st, 0, sizeof st);
    mavlink_finalize_message_buffer(m, sysid, compid, &st, e->min_msg_len, e->max_msg_len, e->crc_extra);
}

static void param_request_list_from(uint8_t sysid, uint8_t compid)
{
    mavlink_message_t m;
    mavlink_msg_param_request_list_pack_chan(sysid, compid, APP_CHAN, &m, 1, 1);
    finalize_from(&m, MAVLINK_MSG_ID_PARAM_REQUEST_LIST, sysid, compid);
    gcs_send(&m);
}

/* How many PARAM_VALUEs of each index the application sent; the fewest. */
static unsigned param_values_sent(unsigned *per, unsigned cap)
{
    size_t i;
    unsigned k, fewest = ~0u;
    memset(per, 0, cap * sizeof *per);
    for (i = 0; i < harness_out_n; ++i) {
        if (harness_out[i].msgid == MAVLINK_MSG_ID_PARAM_VALUE) {
            const uint16_t idx = mavlink_msg_param_value_get_param_index(&harness_out[i]);
            if (idx < cap) {
                per[idx]++;
            }
        }
    }
    for (k = 0; k < auvmpc_params_count(); ++k) {
        fewest = per[k] < fewest ? per[k] : fewest;
    }
    return fewest;
}

/* Each client's PARAM_REQUEST_LIST has its own cursor: a second client asking
 * part-way does not restart the first one's list, and a client asking over
 * and over restarts only its own (before: one shared cursor, back to 0). */
static void test_param_lists_per_client(void **state)
{
    static unsigned per[AUVMPC_PARAM_COUNT_MAX];
    int k;
    (void)state;
    param_request_list_from(255, 190);
    deliver(1000);
    harness_poll(1000); /* part-way: a few polls of 8 */
    param_request_list_from(250, 1);
    deliver(1000);
    for (k = 0; k < 40; ++k) {
        param_request_list_from(250, 1); /* the chatty one, again and again */
        deliver(1000);
    }
    for (k = 0; k < 200 && param_values_sent(per, AUVMPC_PARAM_COUNT_MAX) < 2u; ++k) {
        harness_poll(1000);
    }
    assert_true(param_values_sent(per, AUVMPC_PARAM_COUNT_MAX) >= 2u);
    assert_true(per[auvmpc_params_count() - 1u] >= 2u);
}

/* A stored image that cannot be used locks signing: unsigned changes refused,
 * a zero key refused, an unsigned non-zero key sets it and lifts the lock. */
static void test_lost_storage_locks_signing(void **state)
{
    mavlink_message_t m;
    uint8_t key[32];
    (void)state;
    fake_hal_reset();
    memset(fake_storage, 0xA5, 100);
    fake_storage_len = 100;
    fake_storage_present = false; /* no copy valid... */
    fake_storage_info.copies_bad = 2; /* ...both present and bad */
    fake_storage_info.reason = "fake: both copies corrupt";
    harness_app_start(true);
    assert_true(app.sign.locked);
    assert_false(app.sign.keyed);
    param_set("SPI_RADIUS", 20.0f, MAV_PARAM_TYPE_REAL32);
    command(MAV_CMD_COMPONENT_ARM_DISARM, 1.0f);
    deliver(1000);
    assert_true(app.par.params.value[auvmpc_params_find("SPI_RADIUS")] != 20.0f);
    assert_false(app.modes.armed);
    assert_int_equal(fake_storage_saves, 0); /* the damaged copies stay for inspection */
    memset(key, 0, sizeof key);
    mavlink_msg_setup_signing_pack_chan(255, 190, APP_CHAN, &m, 1, 1, key, 1000);
    /* pack_chan trimmed the zero key and put its CRC after the 10 bytes left: clear them
     * before finalize() trims again from the full length */
    memset(_MAV_PAYLOAD_NON_CONST(&m) + m.len, 0, MAVLINK_MSG_ID_SETUP_SIGNING_LEN - m.len);
    finalize(&m, MAVLINK_MSG_ID_SETUP_SIGNING);
    gcs_send(&m);
    deliver(1000);
    assert_true(app.sign.locked);
    memset(key, 0x42, sizeof key);
    mavlink_msg_setup_signing_pack_chan(255, 190, APP_CHAN, &m, 1, 1, key, 1000);
    finalize(&m, MAVLINK_MSG_ID_SETUP_SIGNING);
    gcs_send(&m);
    deliver(1000);
    assert_false(app.sign.locked);
    assert_true(app.sign.keyed);
    assert_int_equal(fake_storage_saves, 1);
    /* A first boot (nothing stored) is neither keyed nor locked. */
    fake_hal_reset();
    harness_app_start(true);
    assert_false(app.sign.locked);
    assert_false(app.sign.keyed);
}

/* A PARAM_SET whose save failed: the value is in force, the answer shows it,
 * and STATUSTEXTs say the save failed and that it is not stored. */
static void test_unstored_param_set_says_so(void **state)
{
    size_t i;
    bool not_stored = false, save_failed = false;
    const mavlink_message_t *pv;
    (void)state;
    fake_storage_fail = true;
    param_set("SPI_RADIUS", 12.5f, MAV_PARAM_TYPE_REAL32);
    deliver(1000);
    pv = sent(MAVLINK_MSG_ID_PARAM_VALUE);
    assert_non_null(pv);
    assert_true(mavlink_msg_param_value_get_param_value(pv) == 12.5f);
    for (i = 0; i < harness_out_n; ++i) {
        if (harness_out[i].msgid == MAVLINK_MSG_ID_STATUSTEXT) {
            char text[51];
            mavlink_msg_statustext_get_text(&harness_out[i], text);
            text[50] = '\0';
            not_stored = not_stored || strstr(text, "NOT stored") != NULL;
            save_failed = save_failed || strstr(text, "save failed") != NULL;
        }
    }
    assert_true(not_stored && save_failed);
}

/* ------------------------------------------------ ground-station faces */

static void set_mode(float custom)
{
    command2(MAV_CMD_DO_SET_MODE, (float)MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom);
}

/* Parameter values on the wire (app_param_enc.h): C-cast in the ArduSub face
 * (the default), the integer's bytes in the generic one; MAV_PROFILE set
 * the MAVProxy way (REAL32, C-cast) switches it. */
static void test_param_encoding_follows_the_face(void **state)
{
    int32_t i;
    float wire;
    (void)state;
    assert_true(app_ardusub());
    assert_true(app_param_encode(7.0f, MAV_PARAM_TYPE_INT32) == 7.0f);
    assert_true(app_param_decode(7.0f, MAV_PARAM_TYPE_INT32) == 7.0f);
    param_set("MAV_PROFILE", 1.0f, MAV_PARAM_TYPE_REAL32);
    deliver(1000);
    assert_false(app_ardusub());
    wire = app_param_encode(7.0f, MAV_PARAM_TYPE_INT32);
    memcpy(&i, &wire, sizeof i);
    assert_int_equal(i, 7);
    assert_true(app_param_decode(wire, MAV_PARAM_TYPE_INT32) == 7.0f);
    wire = app_param_encode(1.0f, MAV_PARAM_TYPE_UINT8);
    memcpy(&i, &wire, sizeof i);
    assert_int_equal(i, 1); /* the byte first, the rest zero (little-endian host) */
    assert_true(app_param_decode(2.5f, MAV_PARAM_TYPE_REAL32) == 2.5f);
    /* negative integers as two's complement in their own bytes, every type back to itself */
    wire = app_param_encode(-2.0f, MAV_PARAM_TYPE_INT32);
    memcpy(&i, &wire, sizeof i);
    assert_int_equal(i, -2);
    wire = app_param_encode(-2.0f, MAV_PARAM_TYPE_INT16);
    memcpy(&i, &wire, sizeof i);
    assert_int_equal(i, 0xFFFE); /* two bytes, the rest zero */
    {
        static const struct { uint8_t type; float v; } rt[] = {
            {MAV_PARAM_TYPE_UINT8, 255.0f}, {MAV_PARAM_TYPE_INT8, -128.0f}, {MAV_PARAM_TYPE_UINT16, 65535.0f},
            {MAV_PARAM_TYPE_INT16, -32768.0f}, {MAV_PARAM_TYPE_INT32, -2147483648.0f},
            {MAV_PARAM_TYPE_INT32, 123456.0f}, {MAV_PARAM_TYPE_UINT32, 16777216.0f},
        };
        size_t k;
        for (k = 0; k < sizeof rt / sizeof rt[0]; ++k) {
            assert_true(app_param_decode(app_param_encode(rt[k].v, rt[k].type), rt[k].type) == rt[k].v);
        }
    }
    /* HEARTBEAT says generic now */
    harness_out_n = 0;
    command2(MAV_CMD_REQUEST_MESSAGE, (float)MAVLINK_MSG_ID_HEARTBEAT, 0.0f);
    deliver(1000);
    assert_non_null(sent(MAVLINK_MSG_ID_HEARTBEAT));
    assert_int_equal(mavlink_msg_heartbeat_get_autopilot(sent(MAVLINK_MSG_ID_HEARTBEAT)), MAV_AUTOPILOT_GENERIC);
}

/* The generic face takes PX4's custom modes (what a MAVLink SDK sends a
 * vehicle that is not ArduPilot) as the nearest mode; the ArduSub face does not. */
static void test_px4_modes_in_the_generic_face(void **state)
{
    (void)state;
    odometry(1, 0, 10, 2, 0);
    command(MAV_CMD_COMPONENT_ARM_DISARM, 1.0f);
    set_mode((float)(2u << 16)); /* PX4 ALTCTL in the ArduSub face: no such mode */
    deliver(1000);
    assert_int_equal(acked(MAV_CMD_DO_SET_MODE), MAV_RESULT_DENIED);
    param_set("MAV_PROFILE", 1.0f, MAV_PARAM_TYPE_REAL32);
    set_mode((float)(2u << 16));
    deliver(1000);
    assert_int_equal(app_mode(), APP_MODE_ALT_HOLD);
    set_mode((float)((4u << 16) | (3u << 24))); /* AUTO.LOITER: hold */
    deliver(1000);
    assert_int_equal(app_mode(), APP_MODE_POSHOLD);
    set_mode((float)(6u << 16)); /* OFFBOARD: set-points, GUIDED */
    deliver(1000);
    assert_int_equal(app_mode(), APP_MODE_GUIDED);
    set_mode((float)((4u << 16) | (5u << 24))); /* AUTO.RTL: none here */
    deliver(1000);
    assert_int_equal(acked(MAV_CMD_DO_SET_MODE), MAV_RESULT_DENIED);
    assert_int_equal(app_mode(), APP_MODE_GUIDED);
    /* the HEARTBEAT names the mode in PX4's encoding too (GUIDED as OFFBOARD, POSHOLD as AUTO.LOITER) */
    harness_out_n = 0;
    command2(MAV_CMD_REQUEST_MESSAGE, (float)MAVLINK_MSG_ID_HEARTBEAT, 0.0f);
    deliver(1000);
    assert_int_equal(mavlink_msg_heartbeat_get_custom_mode(sent(MAVLINK_MSG_ID_HEARTBEAT)), 6u << 16);
    assert_true(mavlink_msg_heartbeat_get_base_mode(sent(MAVLINK_MSG_ID_HEARTBEAT)) &
                MAV_MODE_FLAG_CUSTOM_MODE_ENABLED);
    set_mode((float)((4u << 16) | (6u << 24))); /* AUTO.LAND: SURFACE */
    deliver(1000);
    assert_int_equal(app_mode(), APP_MODE_SURFACE);
    set_mode((float)((4u << 16) | (3u << 24)));
    deliver(1000);
    harness_out_n = 0;
    command2(MAV_CMD_REQUEST_MESSAGE, (float)MAVLINK_MSG_ID_HEARTBEAT, 0.0f);
    deliver(1000);
    assert_int_equal(mavlink_msg_heartbeat_get_custom_mode(sent(MAVLINK_MSG_ID_HEARTBEAT)), (4u << 16) | (3u << 24));
}

static void manual(int16_t x, int16_t z)
{
    mavlink_message_t m;
    mavlink_msg_manual_control_pack_chan(255, 190, APP_CHAN, &m, 1, x, 0, z, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0);
    finalize(&m, MAVLINK_MSG_ID_MANUAL_CONTROL);
    gcs_send(&m);
}

/* The pilot modes' references with the vehicle standing still at 2 m depth:
 * ALT_HOLD holds the depth and runs ahead with the stick; STABILIZE does not
 * hold the depth (the reference follows the vehicle's); SURFACE rises to
 * z = 0 and no further. Chosen disarmed (ArduSub's way), kept on arming. */
static void test_pilot_modes_references(void **state)
{
    uint64_t t = 1;
    int k;
    (void)state;
    odometry(t, 0, 0, 2, 0);
    set_mode((float)APP_MODE_ALT_HOLD);
    deliver(1000);
    assert_int_equal(app_mode(), APP_MODE_ALT_HOLD);
    command(MAV_CMD_COMPONENT_ARM_DISARM, 1.0f);
    deliver(1000);
    assert_true(app.modes.armed);
    assert_int_equal(app_mode(), APP_MODE_ALT_HOLD);
    for (k = 0; k < 4; ++k) {
        manual(1000, 250); /* full forward, half down: ALT_HOLD moves the held depth with the stick */
        t += 500000u;
        odometry(t, 0, 0, 2, 0);
        deliver(1000);
    }
    assert_true(app.sched.ref_now[0] > 0.2f && app.sched.ref_now[2] > 2.1f);
    for (k = 0; k < 4; ++k) {
        manual(0, 500); /* neutral: depth held where the stick left it */
        t += 500000u;
        odometry(t, 0, 0, 2, 0);
        deliver(1000);
    }
    assert_true(app.sched.ref_now[2] > 2.1f);
    set_mode((float)APP_MODE_STABILIZE);
    for (k = 0; k < 3; ++k) {
        manual(0, 500);
        t += 500000u;
        odometry(t, 0, 0, 2, 0);
        deliver(1000);
    }
    assert_true(fabsf((float)app.sched.ref_now[2] - 2.0f) < 1e-3f); /* STABILIZE: the vehicle's depth */
    set_mode((float)APP_MODE_SURFACE);
    for (k = 0; k < 40; ++k) {
        t += 500000u;
        odometry(t, 0, 0, 0.2f, 0);
        deliver(1000);
        assert_true(app.sched.eta_ref[2] >= 0.0f); /* never above the surface */
    }
    assert_int_equal(app_mode(), APP_MODE_SURFACE);
    assert_true(app.sched.ref_now[2] < 0.2f);
}

/* The telemetry table: each message a station reads can be requested, and
 * SYS_STATUS says no fence breach and the navigation healthy. */
static void test_telemetry_table_and_health(void **state)
{
    static const uint32_t ids[] = {MAVLINK_MSG_ID_GPS_RAW_INT, MAVLINK_MSG_ID_VFR_HUD,
                                   MAVLINK_MSG_ID_SCALED_PRESSURE2, MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
                                   MAVLINK_MSG_ID_SERVO_OUTPUT_RAW, MAVLINK_MSG_ID_SYS_STATUS};
    const mavlink_message_t *st;
    size_t i;
    (void)state;
    odometry(1, 0, 10, 3, 0);
    deliver(1000);
    for (i = 0; i < sizeof ids / sizeof ids[0]; ++i) {
        harness_out_n = 0;
        command2(MAV_CMD_REQUEST_MESSAGE, (float)ids[i], 0.0f);
        deliver(1000);
        assert_int_equal(acked(MAV_CMD_REQUEST_MESSAGE), MAV_RESULT_ACCEPTED);
        assert_non_null(sent(ids[i]));
    }
    st = sent(MAVLINK_MSG_ID_SYS_STATUS);
    assert_true(mavlink_msg_sys_status_get_onboard_control_sensors_health(st) & MAV_SYS_STATUS_GEOFENCE);
    assert_true(mavlink_msg_sys_status_get_onboard_control_sensors_health(st) & MAV_SYS_STATUS_AHRS);
    assert_false(mavlink_msg_sys_status_get_onboard_control_sensors_present(st) & MAV_SYS_STATUS_GEOFENCE);
    /* no origin: no global position claimed (the GPS bits, GPS_RAW_INT without a fix) */
    assert_false(app.mis.origin_set);
    assert_false(mavlink_msg_sys_status_get_onboard_control_sensors_present(st) & MAV_SYS_STATUS_SENSOR_GPS);
    assert_false(mavlink_msg_sys_status_get_onboard_control_sensors_health(st) & MAV_SYS_STATUS_SENSOR_GPS);
    {   /* with an origin: present, enabled and, while the navigation is fresh, healthy */
        mavlink_message_t m;
        mavlink_msg_set_gps_global_origin_pack_chan(255, 190, APP_CHAN, &m, 1, 473977420, 85455940, 0, 0);
        finalize(&m, MAVLINK_MSG_ID_SET_GPS_GLOBAL_ORIGIN);
        gcs_send(&m);
        odometry(2, 0, 10, 3, 0);
        deliver(1000);
        harness_out_n = 0;
        command2(MAV_CMD_REQUEST_MESSAGE, (float)MAVLINK_MSG_ID_SYS_STATUS, 0.0f);
        deliver(1000);
        st = sent(MAVLINK_MSG_ID_SYS_STATUS);
        assert_true(app.mis.origin_set);
        assert_true(mavlink_msg_sys_status_get_onboard_control_sensors_present(st) & MAV_SYS_STATUS_SENSOR_GPS);
        assert_true(mavlink_msg_sys_status_get_onboard_control_sensors_enabled(st) & MAV_SYS_STATUS_SENSOR_GPS);
        assert_true(mavlink_msg_sys_status_get_onboard_control_sensors_health(st) & MAV_SYS_STATUS_SENSOR_GPS);
    }
    command2(MAV_CMD_REQUEST_MESSAGE, 62.0f, 0.0f); /* NAV_CONTROLLER_OUTPUT: not in the table */
    deliver(1000);
    assert_int_equal(acked(MAV_CMD_REQUEST_MESSAGE), MAV_RESULT_DENIED);
}

/* ------------------------------------------------------------ missions */

/* The payload after a packed message's length zeroed (finalize trims again). */
static void clear_tail(mavlink_message_t *m)
{
    memset(_MAV_PAYLOAD_NON_CONST(m) + m->len, 0, MAVLINK_MAX_PAYLOAD_LEN - m->len);
}

/* The type of the last MISSION_ACK (-1: none). */
static int mission_acked(void)
{
    const mavlink_message_t *a = sent(MAVLINK_MSG_ID_MISSION_ACK);

    return a != NULL ? (int)mavlink_msg_mission_ack_get_type(a) : -1;
}

/* One mission item as a ground station uploads it (the app asks for each in turn). */
static void mission_item(uint16_t seq, uint8_t frame, uint16_t cmd, float p1, float p4, float x, float y, float z)
{
    mavlink_message_t m;
    mavlink_msg_mission_item_int_pack_chan(255, 190, APP_CHAN, &m, 1, 1, seq, frame, cmd, 0, 1, p1, 0, 0, p4,
                                           (int32_t)(x * 1e4f), (int32_t)(y * 1e4f), z, MAV_MISSION_TYPE_MISSION);
    clear_tail(&m); /* a trimmed zero tail holds the first pack's checksum: zero it again */
    finalize(&m, MAVLINK_MSG_ID_MISSION_ITEM_INT);
    gcs_send(&m);
    deliver(1000);
}

static void mission_count(uint16_t n)
{
    mavlink_message_t m;
    mavlink_msg_mission_count_pack_chan(255, 190, APP_CHAN, &m, 1, 1, n, MAV_MISSION_TYPE_MISSION);
    clear_tail(&m); /* a trimmed zero tail holds the first pack's checksum: zero it again */
    finalize(&m, MAVLINK_MSG_ID_MISSION_COUNT);
    gcs_send(&m);
    deliver(1000);
}

/* AUTO's parts (app_auto_leg): legs ahead on the core's path up to a yaw; a
 * run into a sharp turn on joined direct lines (the core's path would end at
 * rest there); a first leg behind the vehicle on the direct path; a yaw ends a
 * part; a delay holds for its time on the navigation clock; bad times refused. */
static void test_mission_parts_delay_and_refusals(void **state)
{
    uint64_t t = 1, t_start;
    int k;
    (void)state;
    odometry(t, 0, 10, 3, 0); /* facing north (yaw 0) */
    command(MAV_CMD_COMPONENT_ARM_DISARM, 1.0f);
    deliver(1000);
    /* home; two waypoints straight ahead, the second with a yaw: the core's path to item 2 */
    mission_count(3);
    mission_item(0, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, 0);
    mission_item(1, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, NAN, 10, 10, 3);
    mission_item(2, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, 0.0f, 20, 10, 3);
    assert_int_equal(mission_acked(), MAV_MISSION_ACCEPTED);
    set_mode((float)APP_MODE_AUTO);
    deliver(1000);
    assert_int_equal(app_mode(), APP_MODE_AUTO);
    assert_false(app.modes.leg_direct);
    assert_int_equal(app.modes.path_item0, 1);
    assert_int_equal(app.modes.leg_end, 2);
    /* then a 90 degree turn at item 2: joined direct lines, through item 1 at speed into item 2 */
    mission_count(4);
    mission_item(0, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, 0);
    mission_item(1, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, NAN, 10, 10, 3);
    mission_item(2, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, NAN, 20, 10, 3);
    mission_item(3, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, NAN, 20, 20, 3);
    assert_int_equal(mission_acked(), MAV_MISSION_ACCEPTED);
    command(MAV_CMD_MISSION_START, 0.0f);
    deliver(1000);
    assert_true(app.modes.leg_direct);
    assert_int_equal(app.modes.join_item, 2);
    assert_true(app.modes.direct.v1 > 0.1f && app.modes.direct_next.v0 > 0.1f);
    /* the first waypoint behind, with a yaw: the direct path to it alone, ending at its yaw */
    mission_count(3);
    mission_item(0, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, 0);
    mission_item(1, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, 90.0f, -8, 10, 3);
    mission_item(2, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, NAN, -8, 20, 3);
    assert_int_equal(mission_acked(), MAV_MISSION_ACCEPTED);
    command(MAV_CMD_MISSION_START, 0.0f);
    deliver(1000);
    assert_true(app.modes.leg_direct && app.modes.leg_end == 1);
    assert_true(fabsf((float)app.modes.direct.dist - 8.0f) < 1e-3f);
    assert_true(fabsf((float)app.modes.direct.dyaw - 1.5707963f) < 1e-3f); /* 90 degrees, not pi */
    /* a delay first: REACHED 1 after its 2 s on the navigation clock, not before */
    mission_count(3);
    mission_item(0, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, 0);
    mission_item(1, MAV_FRAME_MISSION, MAV_CMD_NAV_DELAY, 2.0f, -1, 0, 0, 0);
    mission_item(2, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_LOITER_UNLIM, 0, NAN, 0, 12, 3);
    assert_int_equal(mission_acked(), MAV_MISSION_ACCEPTED);
    command(MAV_CMD_MISSION_START, 0.0f);
    deliver(1000);
    t_start = t;
    harness_out_n = 0;
    for (k = 0; k < 12 && sent(MAVLINK_MSG_ID_MISSION_ITEM_REACHED) == NULL; ++k) {
        harness_out_n = 0;
        t += 500000u;
        odometry(t, 0, 10, 3, 0);
        deliver(1000);
    }
    assert_non_null(sent(MAVLINK_MSG_ID_MISSION_ITEM_REACHED));
    assert_int_equal(mavlink_msg_mission_item_reached_get_seq(sent(MAVLINK_MSG_ID_MISSION_ITEM_REACHED)), 1);
    assert_true(t - t_start >= 2000000u && t - t_start <= 2500000u);
    assert_int_equal(app.mis.mission_current, 2);
    /* the unlimited loiter at its point: current, never reached */
    for (k = 0; k < 10; ++k) {
        harness_out_n = 0;
        t += 500000u;
        odometry(t, 0, 12, 3, 0);
        deliver(1000);
        assert_null(sent(MAVLINK_MSG_ID_MISSION_ITEM_REACHED));
    }
    assert_int_equal(app.mis.mission_current, 2);
    /* refused: a delay by time of day, a negative loiter time */
    mission_count(2);
    mission_item(0, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, 0);
    mission_item(1, MAV_FRAME_MISSION, MAV_CMD_NAV_DELAY, -1.0f, 0, 0, 0, 0);
    assert_int_equal(mission_acked(), MAV_MISSION_INVALID_PARAM1);
    mission_count(2);
    mission_item(0, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, 0);
    mission_item(1, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_LOITER_TIME, -3.0f, 0, 1, 1, 3);
    assert_int_equal(mission_acked(), MAV_MISSION_INVALID_PARAM1);
    assert_int_equal(app.mis.mission_count, 3); /* the mission flown is kept */
}

/* A DO_CHANGE_SPEED item (param1..4 as sent; MAV_FRAME_MISSION, no position). */
static void mission_speed(uint16_t seq, float p1, float p2, float p3, float p4)
{
    mavlink_message_t m;
    mavlink_msg_mission_item_int_pack_chan(255, 190, APP_CHAN, &m, 1, 1, seq, MAV_FRAME_MISSION,
                                           MAV_CMD_DO_CHANGE_SPEED, 0, 1, p1, p2, p3, p4, 0, 0, NAN,
                                           MAV_MISSION_TYPE_MISSION);
    clear_tail(&m);
    finalize(&m, MAVLINK_MSG_ID_MISSION_ITEM_INT);
    gcs_send(&m);
    deliver(1000);
}

/* Item seq read back (MISSION_REQUEST_INT): the MISSION_ITEM_INT answered into *out. */
static void mission_read(uint16_t seq, mavlink_mission_item_int_t *out)
{
    mavlink_message_t m;
    harness_out_n = 0;
    mavlink_msg_mission_request_int_pack_chan(255, 190, APP_CHAN, &m, 1, 1, seq, MAV_MISSION_TYPE_MISSION);
    clear_tail(&m);
    finalize(&m, MAVLINK_MSG_ID_MISSION_REQUEST_INT);
    gcs_send(&m);
    deliver(1000);
    assert_non_null(sent(MAVLINK_MSG_ID_MISSION_ITEM_INT));
    mavlink_msg_mission_item_int_decode(sent(MAVLINK_MSG_ID_MISSION_ITEM_INT), out);
}

/* DO_CHANGE_SPEED anywhere in a mission (MAVSDK's Mission puts one after each
 * waypoint with a speed): taken, read back as sent, the legs after it planned
 * at its speed (the joined corner no faster than the slower leg), -1 no
 * change; the speed items passed with their MISSION_ITEM_REACHED and
 * MISSION_CURRENT on the next waypoint; with MIS_PARTS 0 the one path ends
 * before a speed item; a speed out of 0..5 refused. */
static void test_mission_speed_anywhere(void **state)
{
    mavlink_mission_item_int_t it;
    uint64_t t = 1;
    uint16_t seen[8];
    unsigned n_seen = 0;
    size_t i;
    (void)state;
    odometry(t, 0, 10, 3, 0); /* facing north */
    command(MAV_CMD_COMPONENT_ARM_DISARM, 1.0f);
    deliver(1000);
    mission_count(8);
    mission_item(0, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, 0); /* home */
    mission_item(1, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, NAN, 10, 10, 3);
    mission_speed(2, 1.0f, 0.3f, -1.0f, 0.0f);
    mission_item(3, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, NAN, 20, 10, 3);
    mission_speed(4, 1.0f, 0.8f, -1.0f, 0.0f);
    mission_item(5, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, NAN, 20, 20, 3);
    mission_speed(6, 0.0f, -1.0f, 40.0f, 0.0f); /* no change: 0.8 on */
    mission_item(7, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, NAN, 30, 20, 3);
    assert_int_equal(mission_acked(), MAV_MISSION_ACCEPTED);
    assert_int_equal(app.mis.mission_count, 8);
    mission_read(2, &it);
    assert_int_equal(it.command, MAV_CMD_DO_CHANGE_SPEED);
    assert_int_equal(it.frame, MAV_FRAME_MISSION);
    assert_true(it.param1 == 1.0f && it.param2 == 0.3f && it.param3 == -1.0f && it.param4 == 0.0f);
    mission_read(6, &it);
    assert_true(it.param1 == 0.0f && it.param2 == -1.0f && it.param3 == 40.0f && it.param4 == 0.0f);
    command(MAV_CMD_MISSION_START, 0.0f);
    deliver(1000);
    assert_int_equal(app_mode(), APP_MODE_AUTO);
    /* to item 1 at MIS_SPEED (0.5), joined over the speed item into the line to 3 at 0.3 */
    assert_true(app.modes.leg_direct);
    assert_int_equal(app.modes.join_item, 3);
    assert_true(fabsf((float)app.modes.direct.vpk - 0.5f) < 1e-3f);
    assert_true(app.modes.direct.v1 > 0.1f && app.modes.direct.v1 <= 0.3f + 1e-4f);
    assert_true(fabsf((float)app.modes.direct_next.vpk - 0.3f) < 1e-3f);
    /* at item 1 once the reference has turned its corner: REACHED 1 and 2, current 3 */
    harness_out_n = 0;
    t += (uint64_t)(app.modes.direct.t_end * 1e6f) + 500000u;
    odometry(t, 10.2f, 10, 3, 0);
    deliver(1000);
    for (i = 0; i < harness_out_n && n_seen < 8u; ++i) {
        if (harness_out[i].msgid == MAVLINK_MSG_ID_MISSION_ITEM_REACHED) {
            seen[n_seen++] = mavlink_msg_mission_item_reached_get_seq(&harness_out[i]);
        }
    }
    assert_int_equal(n_seen, 2);
    assert_int_equal(seen[0], 1);
    assert_int_equal(seen[1], 2);
    assert_non_null(sent(MAVLINK_MSG_ID_MISSION_CURRENT));
    assert_int_equal(mavlink_msg_mission_current_get_seq(sent(MAVLINK_MSG_ID_MISSION_CURRENT)), 3);
    assert_int_equal(app.mis.mission_current, 3);
    /* the line to 3 at 0.3 now flown, the one on to 5 planned at 0.8 (above MIS_SPEED) */
    assert_true(fabsf((float)app.modes.direct.vpk - 0.3f) < 1e-3f);
    assert_int_equal(app.modes.join_item, 5);
    assert_true(app.modes.direct.v1 <= 0.3f + 1e-4f);
    assert_true(app.modes.direct_next.vpk > 0.6f && app.modes.direct_next.vpk <= 0.8f + 1e-3f);
    /* MIS_PARTS 0 (one core path): the path ends at the item before a speed item, the next at its speed */
    param_set("MIS_PARTS", 0.0f, MAV_PARAM_TYPE_UINT8);
    deliver(1000);
    command(MAV_CMD_MISSION_START, 0.0f);
    deliver(1000);
    assert_false(app.modes.leg_direct);
    assert_int_equal(app.modes.path_item0, 1);
    assert_int_equal(app.modes.leg_end, 1);
    app_auto_leg(3);
    assert_int_equal(app.modes.leg_end, 3);
    assert_true(fabsf((float)app.modes.path.lim.speed - 0.3f) < 1e-6f);
    /* refused with the item named: a speed over 5 m/s, a speed of 0 */
    mission_count(3);
    mission_item(0, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, 0);
    mission_item(1, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, NAN, 10, 10, 3);
    mission_speed(2, 1.0f, 6.0f, -1.0f, 0.0f);
    assert_int_equal(mission_acked(), MAV_MISSION_INVALID_PARAM2);
    mission_count(2);
    mission_item(0, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, 0);
    mission_speed(1, 1.0f, 0.0f, -1.0f, 0.0f);
    assert_int_equal(mission_acked(), MAV_MISSION_INVALID_PARAM2);
    assert_int_equal(app.mis.mission_count, 8); /* the mission flown is kept */
}

/* A pass radius (NAV_WAYPOINT param3 > 0, MAVLink's clockwise pass by the
 * waypoint at that distance): the point flown to is the waypoint moved by the
 * radius to the left of the mean direction through it, so the waypoint is on
 * the vehicle's right; the item reads back as sent; a plain waypoint stays put. */
static void test_mission_pass_radius_moves_the_point(void **state)
{
    mavlink_message_t m;
    mavlink_mission_item_int_t it;
    const float h = 2.0f / sqrtf(2.0f);
    (void)state;
    odometry(1, 0, 0, 3, 0);
    mission_count(4);
    mission_item(0, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, 0); /* home */
    mission_item(1, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, NAN, 10, 0, 3);
    /* east from (10, 0) to (10, 10), then north to (20, 10): a left turn, 2 m pass radius */
    mavlink_msg_mission_item_int_pack_chan(255, 190, APP_CHAN, &m, 1, 1, 2, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT,
                                           0, 1, 0.0f, 0.0f, 2.0f, NAN, 100000, 100000, 3.0f, MAV_MISSION_TYPE_MISSION);
    clear_tail(&m);
    finalize(&m, MAVLINK_MSG_ID_MISSION_ITEM_INT);
    gcs_send(&m);
    deliver(1000);
    mission_item(3, MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT, 0, NAN, 20, 10, 3);
    assert_int_equal(mission_acked(), MAV_MISSION_ACCEPTED);
    /* mean direction (1, 1)/sqrt 2 (north-east); its left (1, -1)/sqrt 2: inside the turn */
    assert_true(fabsf((float)app.mis.mission[2].x - (10.0f + h)) < 1e-3f);
    assert_true(fabsf((float)app.mis.mission[2].y - (10.0f - h)) < 1e-3f);
    assert_true(fabsf((float)app.mis.mission[1].x - 10.0f) < 1e-4f && fabsf((float)app.mis.mission[1].y) < 1e-4f);
    assert_true(fabsf((float)app.mis.mission[3].x - 20.0f) < 1e-4f && fabsf((float)app.mis.mission[3].y - 10.0f) < 1e-4f);
    mission_read(2, &it);
    assert_true(it.param2 == 0.0f && it.param3 == 2.0f && it.x == 100000 && it.y == 100000);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_finding1_nonfinite_esc_status, setup),
        cmocka_unit_test_setup(test_finding2_signing_timestamp_beyond_48_bits, setup),
        cmocka_unit_test_setup(test_finding3_param_int_cast_out_of_range, setup),
        cmocka_unit_test_setup(test_finding4_parser_restart_on_new_peer, setup),
        cmocka_unit_test_setup(test_finding4_slcan_restart_and_no_peer, setup),
        cmocka_unit_test_setup(test_finding5_zero_repeated_disarmed_and_failsafe, setup),
        cmocka_unit_test_setup(test_operator_thruster_health_command, setup),
        cmocka_unit_test_setup(test_finding6_fake_starts_cannot_starve, setup),
        cmocka_unit_test_setup(test_finding7_schedule_wrap_and_alternating_clock, setup),
        cmocka_unit_test_setup(test_signing_signed_unsigned_replayed, setup),
        cmocka_unit_test_setup(test_std_modes_available_modes_and_set, setup),
        cmocka_unit_test_setup(test_std_modes_current_mode_on_every_change, setup),
        cmocka_unit_test(test_lockstep_same_commands_under_host_stalls),
        cmocka_unit_test_setup(test_param_lists_per_client, setup),
        cmocka_unit_test_setup(test_lost_storage_locks_signing, setup),
        cmocka_unit_test_setup(test_unstored_param_set_says_so, setup),
        cmocka_unit_test_setup(test_can_slcan_seam, setup),
        cmocka_unit_test_setup(test_param_encoding_follows_the_face, setup),
        cmocka_unit_test_setup(test_px4_modes_in_the_generic_face, setup),
        cmocka_unit_test_setup(test_pilot_modes_references, setup),
        cmocka_unit_test_setup(test_telemetry_table_and_health, setup),
        cmocka_unit_test_setup(test_mission_parts_delay_and_refusals, setup),
        cmocka_unit_test_setup(test_mission_speed_anywhere, setup),
        cmocka_unit_test_setup(test_mission_pass_radius_moves_the_point, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
