/*
 * The firmware application in a test process, with its internals in reach:
 * this header includes the app's private context (firmware/app/app_ctx.h:
 * the one app object and every module's functions; the includer links the
 * app's sources, APP_SRC in the Makefile), the fake HAL (fake_hal.h) and the
 * checks every harness and test of the application shares:
 *
 *   - every float of every MAVLink frame the application sends is finite;
 *   - the thruster sink gets a finite tau, zero when not enabled and within
 *     the inner loop's bounds [u_min, u_max] when enabled;
 *   - one sink call per accepted ODOMETRY, plus the calls the application
 *     makes on its own (zero repeats, failsafe), which it counts.
 *
 * Defines MAVLINK_USE_MESSAGE_INFO (the field tables of mavgen) for its
 * includer alone: include it before any other MAVLink header.
 * A broken invariant prints one line and aborts (libFuzzer reports it with
 * the input), unless the includer defines HARNESS_FAIL.
 */
#ifndef AUVMPC_APP_HARNESS_H
#define AUVMPC_APP_HARNESS_H

#include <math.h>
#include <stddef.h> /* offsetof, for mavgen's field tables */
#include <stdio.h>
#include <stdlib.h>

#define MAVLINK_USE_MESSAGE_INFO
#include "mavlink_cfg.h"
#include "app_ctx.h"
#include "fake_hal.h"

#ifndef HARNESS_FAIL
#define HARNESS_FAIL(msg)                                                      \
    do {                                                                       \
        fprintf(stderr, "invariant broken: %s (%s:%d)\n", msg, __FILE__, __LINE__); \
        abort();                                                               \
    } while (0)
#endif

typedef struct {
    uint64_t calls, enabled_calls;
    auvmpc_real_t last_tau[AUVMPC_NDOF];
    bool last_enabled;
    uint64_t last_time;
} harness_sink_t;

static harness_sink_t harness_sink;
/* What the tests look at: the last HARNESS_LOG sink calls and MAVLink frames out. */
#define HARNESS_LOG 2048
static auvmpc_real_t harness_tau_log[HARNESS_LOG][AUVMPC_NDOF];
static bool harness_enabled_log[HARNESS_LOG];
static mavlink_message_t harness_out[HARNESS_LOG];
static size_t harness_out_n;
static mavlink_message_t harness_rx_msg;
static mavlink_status_t harness_rx_status;
static uint64_t harness_frames_out;
static uint32_t harness_last_msgid;
static app_t harness_snapshot;
static bool harness_snapshot_ok;

static void harness_sink_fn(void *ctx, const auvmpc_real_t tau[AUVMPC_NDOF], bool enabled, uint64_t time_usec)
{
    int i;
    (void)ctx;
    harness_sink.calls++;
    harness_sink.last_enabled = enabled;
    harness_sink.last_time = time_usec;
    if (enabled) {
        harness_sink.enabled_calls++;
    }
    for (i = 0; i < AUVMPC_NDOF; ++i) {
        const auvmpc_real_t t = tau[i];
        if (!(t == t) || t > AUVMPC_R(1e30) || t < AUVMPC_R(-1e30)) {
            HARNESS_FAIL("tau not finite");
        }
        if (!enabled && t != AUVMPC_R(0.0)) {
            HARNESS_FAIL("tau not zero while not enabled");
        }
        if (enabled) {
            const auvmpc_real_t lo = app.sched.settings.inner.u_min[i], hi = app.sched.settings.inner.u_max[i];
            const auvmpc_real_t tol = AUVMPC_R(1e-3) * (AUVMPC_R(1.0) + hi - lo);
            if (t < lo - tol || t > hi + tol) {
                HARNESS_FAIL("tau outside [u_min, u_max]");
            }
        }
        harness_sink.last_tau[i] = t;
        harness_tau_log[(harness_sink.calls - 1u) % HARNESS_LOG][i] = t;
    }
    harness_enabled_log[(harness_sink.calls - 1u) % HARNESS_LOG] = enabled;
}

/* Check the floats of one frame the application sent. */
static void harness_check_frame(const mavlink_message_t *m)
{
    const mavlink_message_info_t *info = mavlink_get_message_info_by_id(m->msgid);
    uint8_t payload[256];
    unsigned f;
    harness_frames_out++;
    harness_last_msgid = m->msgid;
    if (harness_out_n < HARNESS_LOG) {
        harness_out[harness_out_n++] = *m;
    }
    if (info == NULL) {
        HARNESS_FAIL("the application sent a message id it has no definition of");
    }
    memset(payload, 0, sizeof payload);
    memcpy(payload, _MAV_PAYLOAD(m), m->len); /* MAVLink 2 trims trailing zeros */
    for (f = 0; f < info->num_fields; ++f) {
        const mavlink_field_info_t *fi = &info->fields[f];
        unsigned n = fi->array_length > 0 ? fi->array_length : 1u, k;
        if (fi->type != MAVLINK_TYPE_FLOAT) {
            continue;
        }
        for (k = 0; k < n; ++k) {
            float v;
            memcpy(&v, payload + fi->wire_offset + 4u * k, 4);
            if (isnan(v) && m->msgid == MAVLINK_MSG_ID_MISSION_ITEM_INT) {
                continue; /* a mission item's param read back as sent: NaN is MAVLink's "unset" (a yaw) */
            }
            if (!isfinite(v)) {
                fprintf(stderr, "message %s field %s[%u] = %g\n", info->name, fi->name, k, (double)v);
                HARNESS_FAIL("a non-finite float went out on MAVLink");
            }
        }
    }
}

/* Parse and check everything the application wrote on the MAVLink stream. */
static void harness_check_mavlink_out(void)
{
    size_t n, i;
    const uint8_t *out = fake_hal_take(AUVMPC_HAL_STREAM_MAVLINK, &n);
    for (i = 0; i < n; ++i) {
        mavlink_message_t msg;
        mavlink_status_t st;
        const uint8_t r = mavlink_frame_char_buffer(&harness_rx_msg, &harness_rx_status, out[i], &msg, &st);
        if (r == MAVLINK_FRAMING_OK) {
            harness_check_frame(&msg);
        } else if (r == MAVLINK_FRAMING_BAD_CRC) {
            HARNESS_FAIL("the application sent a frame with a bad CRC");
        }
    }
}

/* Application from scratch on an empty fake HAL (keep_storage: the storage image stays). */
static void harness_app_start(bool keep_storage)
{
    uint8_t img[AUVMPC_HAL_STORAGE_MAX];
    size_t len = fake_storage_len;
    const bool present = fake_storage_present;
    const auvmpc_hal_storage_info_t info = fake_storage_info;
    memcpy(img, fake_storage, len);
    fake_hal_reset();
    if (keep_storage) {
        memcpy(fake_storage, img, len);
        fake_storage_len = len;
        fake_storage_present = present;
        fake_storage_info = info;
    }
    memset(mavlink_get_channel_status(APP_CHAN), 0, sizeof(mavlink_status_t));
    memset(&harness_rx_msg, 0, sizeof harness_rx_msg);
    memset(&harness_rx_status, 0, sizeof harness_rx_status);
    memset(&harness_sink, 0, sizeof harness_sink);
    harness_frames_out = 0;
    harness_out_n = 0;
    if (!keep_storage && harness_snapshot_ok) {
        /* A start without storage is always the same: restore it (the
         * controller's initialisation is most of the cost of an input). */
        app = harness_snapshot;
        return;
    }
    auvmpc_app_init();
    auvmpc_app_set_actuator_sink(harness_sink_fn, NULL);
    harness_check_mavlink_out();
    if (!keep_storage) {
        harness_snapshot = app;
        harness_snapshot_ok = true;
    }
}

/* One poll with the invariants around it; the clock moves on by dt_us first. */
static void harness_poll(uint64_t dt_us)
{
    const uint32_t odo0 = app.cnt.odometry_received, rep0 = app.sched.sink_repeats;
    const uint64_t calls0 = harness_sink.calls;
    fake_now_us += dt_us;
    auvmpc_app_poll();
    harness_check_mavlink_out();
    if (harness_sink.calls - calls0 != (uint64_t)(app.cnt.odometry_received - odo0) + (app.sched.sink_repeats - rep0)) {
        HARNESS_FAIL("thruster sink calls != accepted ODOMETRY + the application's own repeats");
    }
    if (app.cnt.control_steps > app.cnt.odometry_received) {
        HARNESS_FAIL("more control steps than accepted ODOMETRY");
    }
    if (app.cnt.rx_frames < app.cnt.odometry_received) {
        HARNESS_FAIL("more ODOMETRY accepted than frames received");
    }
    if (app.sign.keyed && app.sign.signing.timestamp > APP_SIGN_TS_MAX + (((uint64_t)1u) << 32)) {
        HARNESS_FAIL("signing clock beyond 48 bits");
    }
}

#endif
