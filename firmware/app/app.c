/*
 * The auvmpc firmware application (see app.h): MAVLink 2 endpoint over the
 * mavgen-generated C library (framing, CRC, signing), parameters, mission,
 * commands, failsafe and the control scheduler. Glue only: every computation
 * beyond bookkeeping is in the core library or trajectory.c.
 */
#include "app.h"

#include <string.h>

#include "appmath.h"
#include "auvmpc/auvmpc.h"
#include "hal.h"
#include "mavlink_cfg.h"
#include "params.h"
#include "trajectory.h"

#define APP_CHAN MAVLINK_COMM_0
#define APP_COMPID MAV_COMP_ID_AUTOPILOT1
#define APP_FW_VERSION 0x00010000u /* 0.1.0 */
#define APP_RX_CHUNK 256u
#define APP_RX_CHUNKS_PER_POLL 8u
#define APP_PARAMS_PER_POLL 8u
#define APP_MISSION_RETRY_US 1500000u
#define APP_MISSION_RETRIES 5u
#define APP_STATUSTEXT_LEN 50u

/* Sanity limits of a navigation message: beyond them ODOMETRY is dropped. */
#define APP_NAV_POS_MAX 1.0e5f
#define APP_NAV_VEL_MAX 20.0f
#define APP_NAV_RATE_MAX 10.0f
#define APP_MISSION_XY_MAX 1.0e5f
#define APP_MISSION_Z_MAX 1.0e4f

typedef char app_param_types_match[((int)AUVMPC_PARAM_TYPE_REAL32 == (int)MAV_PARAM_TYPE_REAL32 &&
                                     (int)AUVMPC_PARAM_TYPE_INT32 == (int)MAV_PARAM_TYPE_INT32 &&
                                     (int)AUVMPC_PARAM_TYPE_UINT8 == (int)MAV_PARAM_TYPE_UINT8) ? 1 : -1];

/* Telemetry streams with a rate parameter. */
enum { TEL_HB, TEL_ATT, TEL_POS, TEL_TGT, TEL_ACT, TEL_MPC, TEL_SYS, TEL_LINK, TEL_MISSION, TEL_N };

/* Storage image layout (little-endian on every supported target). */
#define APP_STORE_MAGIC 0x50564155u /* "AUVP" */
#define APP_STORE_VERSION 1u

typedef struct {
    uint32_t rx_frames, rx_bad_crc, rx_unknown_id, rx_bad_signature;
    uint32_t odometry_rejected, param_rejected, mission_rejected, command_rejected;
    uint32_t odometry_received, control_steps, tx_frames, tx_overflow;
} app_counters_t;

typedef struct {
    /* parameters and controller */
    auvmpc_params_t params;
    auvmpc_settings_t settings;
    auvmpc_vehicle_t vehicle;
    auvmpc_controller_t ctl;
    bool ctl_ok;
    uint8_t sysid;
    int idx_use_cur, idx_traj_source, idx_spi[6], idx_mis_speed, idx_mis_acc, idx_fs_tmo, idx_sysid;
    int idx_tel[TEL_N];
    /* navigation */
    bool nav_seen;
    bool failsafe;
    bool fallback; /* a loop of the controller is in its fallback (QP failed > MPC_HOLD_MAX samples) */
    uint64_t nav_real_us;
    uint64_t clock_us;
    auvmpc_real_t eta[AUVMPC_NDOF];
    auvmpc_real_t nu[AUVMPC_NDOF];
    float roll, rollspeed;
    bool cur_seen;
    uint64_t cur_real_us;
    auvmpc_real_t cur_ned[3];
    /* control */
    bool armed;
    bool running;
    bool paused;
    uint8_t running_source;
    uint64_t traj_t0_us;
    uint64_t pause_us;
    auvmpc_real_t hold[AUVMPC_NDOF];
    bool have_step;
    uint64_t next_step_us;
    uint64_t last_step_us;
    auvmpc_output_t out;
    auvmpc_real_t tau[AUVMPC_NDOF];
    bool tau_enabled;
    bool step_error;
    bool current_used;
    bool current_estimated;                 /* not told, the controller estimated it (MPC_CEST_K > 0) */
    auvmpc_real_t current_step[3];          /* the NED current the last step's inner loop used */
    uint32_t step_us;
    /* cost of the last step's parts on the cost clock (APP_COST_HZ), docs/pil.md */
    uint32_t cost_ref, cost_outer, cost_inner, cost_alloc, cost_io;
    uint32_t cost_io_acc; /* telemetry since the last step */
    uint32_t stack_used;
    float tracking_error;
    auvmpc_real_t ref_now[AUVMPC_NDOF];
    auvmpc_real_t eta_ref[AUVMPC_NP_MAX * AUVMPC_NDOF];
    auvmpc_app_actuator_fn sink;
    auvmpc_app_esc_fn esc_fn; /* ESC_STATUS telemetry source (NULL: none) */
    void *esc_ctx;
    void *sink_ctx;
    /* mission */
    auvmpc_traj_waypoint_t mission[AUVMPC_TRAJ_WAYPOINTS_MAX];
    uint16_t mission_count;
    uint16_t mission_current;
    auvmpc_traj_waypoint_t staging[AUVMPC_TRAJ_WAYPOINTS_MAX];
    bool upload_active;
    uint16_t upload_count, upload_next;
    uint8_t upload_sys, upload_comp;
    uint64_t upload_last_us;
    unsigned upload_retries;
    auvmpc_real_t path_start[4];
    /* parameter streaming */
    bool param_stream;
    uint16_t param_next;
    /* signing */
    bool keyed;
    mavlink_signing_t signing;
    mavlink_signing_streams_t signing_streams;
    /* telemetry */
    uint64_t tel_next[TEL_N];
    app_counters_t cnt;
    uint16_t statustext_id;
} app_t;

static app_t app;

/* The cost clock: the port's counter when it has one (hal.h), else the
 * microsecond HAL clock. Differences are taken modulo 2^32. */
#ifdef AUVMPC_HAL_COST_CLOCK_HZ
#define APP_COST_HZ ((uint32_t)(AUVMPC_HAL_COST_CLOCK_HZ))
static uint32_t app_ticks(void)
{
    return (uint32_t)auvmpc_hal_cost_ticks();
}
static uint32_t app_stack_used(void)
{
    return auvmpc_hal_stack_used();
}
#else
#define APP_COST_HZ 1000000u
static uint32_t app_ticks(void)
{
    return (uint32_t)auvmpc_hal_time_us();
}
static uint32_t app_stack_used(void)
{
    return 0u;
}
#endif

/* ------------------------------------------------------------------ sending */

static void app_send(const mavlink_message_t *msg)
{
    uint8_t buf[MAVLINK_MAX_PACKET_LEN];
    const uint16_t len = mavlink_msg_to_send_buffer(buf, msg);
    if (auvmpc_hal_write(AUVMPC_HAL_STREAM_MAVLINK, buf, len)) {
        app.cnt.tx_frames++;
    } else {
        app.cnt.tx_overflow++;
    }
}

static void app_statustext(uint8_t severity, const char *text)
{
    mavlink_message_t msg;
    char buf[APP_STATUSTEXT_LEN + 1];
    strncpy(buf, text, APP_STATUSTEXT_LEN);
    buf[APP_STATUSTEXT_LEN] = '\0';
    mavlink_msg_statustext_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, severity, buf, 0, 0);
    app_send(&msg);
}

/* STATUSTEXT "<prefix><name>: <reason>" without stdio. */
static void app_statustext3(uint8_t severity, const char *a, const char *b, const char *c)
{
    char buf[APP_STATUSTEXT_LEN + 1];
    size_t n = 0;
    const char *parts[3];
    size_t k;
    parts[0] = a;
    parts[1] = b;
    parts[2] = c;
    for (k = 0; k < 3; ++k) {
        const char *p = parts[k];
        size_t j;
        for (j = 0; p != NULL && p[j] != '\0' && j < AUVMPC_PARAM_NAME_LEN * 4u && n < APP_STATUSTEXT_LEN; ++j) {
            buf[n++] = p[j];
        }
    }
    buf[n] = '\0';
    app_statustext(severity, buf);
}

static void app_send_heartbeat(void)
{
    mavlink_message_t msg;
    uint8_t base = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    uint8_t status;
    uint32_t custom = 0;
    if (app.armed) {
        base |= MAV_MODE_FLAG_SAFETY_ARMED;
    }
    if (app.running && !app.paused) {
        base |= MAV_MODE_FLAG_AUTO_ENABLED;
        custom = app.running_source == 0u ? 1u : 2u;
    }
    if (app.failsafe || !app.ctl_ok || app.fallback) {
        status = MAV_STATE_CRITICAL;
    } else if (app.armed) {
        status = MAV_STATE_ACTIVE;
    } else {
        status = MAV_STATE_STANDBY;
    }
    mavlink_msg_heartbeat_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, MAV_TYPE_SUBMARINE,
                                    MAV_AUTOPILOT_GENERIC, base, custom, status);
    app_send(&msg);
}

static uint32_t app_time_boot_ms(void)
{
    return (uint32_t)(auvmpc_hal_time_us() / 1000u);
}

static uint16_t app_sat16(uint32_t v)
{
    return v > 0xFFFFu ? (uint16_t)0xFFFFu : (uint16_t)v;
}

static void app_send_sys_status(void)
{
    mavlink_message_t msg;
    const uint32_t sensors = MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_VISION_POSITION |
                             MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS;
    const uint32_t health = (app.nav_seen && !app.failsafe) ? sensors : MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS;
    const float ts_us = (float)app.settings.ts * 1e6f;
    const uint32_t load = ts_us > 0.0f ? (uint32_t)((float)app.step_us * 1000.0f / ts_us) : 0u;
    const uint32_t errors = app.cnt.rx_bad_crc + app.cnt.rx_unknown_id + app.cnt.rx_bad_signature;
    mavlink_msg_sys_status_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, sensors, sensors, health,
                                     app_sat16(load), UINT16_MAX, -1, -1, 0, app_sat16(errors),
                                     app_sat16(app.cnt.odometry_rejected), app_sat16(app.cnt.param_rejected),
                                     app_sat16(app.cnt.mission_rejected), app_sat16(app.cnt.command_rejected), 0,
                                     0, 0);
    app_send(&msg);
}

static void app_send_attitude(void)
{
    mavlink_message_t msg;
    mavlink_msg_attitude_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, app_time_boot_ms(), app.roll,
                                   (float)app.eta[3], (float)app.eta[4], app.rollspeed, (float)app.nu[3],
                                   (float)app.nu[4]);
    app_send(&msg);
}

/* Body velocity (u v w) to NED through J1(eta). */
static void app_body_to_ned(const auvmpc_real_t eta[AUVMPC_NDOF], const auvmpc_real_t nu[AUVMPC_NDOF], float ned[3])
{
    auvmpc_real_t j[AUVMPC_NDOF * AUVMPC_NDOF];
    int r;
    auvmpc_model_j(eta, j);
    for (r = 0; r < 3; ++r) {
        ned[r] = (float)(j[r * AUVMPC_NDOF + 0] * nu[0] + j[r * AUVMPC_NDOF + 1] * nu[1] + j[r * AUVMPC_NDOF + 2] * nu[2]);
    }
}

static void app_send_local_position(void)
{
    mavlink_message_t msg;
    float v[3];
    app_body_to_ned(app.eta, app.nu, v);
    mavlink_msg_local_position_ned_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, app_time_boot_ms(),
                                             (float)app.eta[0], (float)app.eta[1], (float)app.eta[2], v[0], v[1],
                                             v[2]);
    app_send(&msg);
}

static void app_send_target(void)
{
    mavlink_message_t msg;
    float v[3];
    /* Position, velocity and yaw are set; acceleration and yaw rate ignored. */
    const uint16_t mask = POSITION_TARGET_TYPEMASK_AX_IGNORE | POSITION_TARGET_TYPEMASK_AY_IGNORE |
                          POSITION_TARGET_TYPEMASK_AZ_IGNORE | POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE;
    app_body_to_ned(app.eta, app.out.nu_cmd, v);
    mavlink_msg_position_target_local_ned_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, app_time_boot_ms(),
                                                    MAV_FRAME_LOCAL_NED, mask, (float)app.ref_now[0],
                                                    (float)app.ref_now[1], (float)app.ref_now[2], v[0], v[1],
                                                    v[2], 0.0f, 0.0f, 0.0f, (float)app.ref_now[4], 0.0f);
    app_send(&msg);
}

static void app_send_actuators(void)
{
    mavlink_message_t msg;
    float act[32];
    int i;
    memset(act, 0, sizeof act);
    for (i = 0; i < AUVMPC_NDOF; ++i) {
        act[i] = (float)app.tau[i];
    }
    mavlink_msg_actuator_output_status_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, app.clock_us, 0x1Fu, act);
    app_send(&msg);
}

/* AUVMPC_ESC_STATUS (the dialect's ESC_STATUS) of ESCs 0..3 and 4..7, when the source has fresh data. */
static void app_send_esc_status(uint64_t now)
{
    uint8_t first;
    if (app.esc_fn == NULL) {
        return;
    }
    for (first = 0; first < 8u; first = (uint8_t)(first + 4u)) {
        mavlink_message_t msg;
        int32_t rpm[4];
        float volts[4], amps[4];
        if (app.esc_fn(app.esc_ctx, first, now, rpm, volts, amps) == 0u) {
            continue;
        }
        mavlink_msg_auvmpc_esc_status_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, first, app.clock_us, rpm, volts,
                                                amps);
        app_send(&msg);
    }
}

static uint16_t app_flags(void)
{
    uint16_t f = 0;
    if (app.out.outer.held) f |= AUVMPC_MPC_FLAGS_OUTER_HELD;
    if (app.out.inner.held) f |= AUVMPC_MPC_FLAGS_INNER_HELD;
    if (app.armed) f |= AUVMPC_MPC_FLAGS_ARMED;
    if (app.running && !app.paused) f |= AUVMPC_MPC_FLAGS_TRAJECTORY_RUNNING;
    if (app.failsafe) f |= AUVMPC_MPC_FLAGS_FAILSAFE;
    if (app.current_used) f |= AUVMPC_MPC_FLAGS_CURRENT_KNOWN;
    if (app.current_estimated) f |= AUVMPC_MPC_FLAGS_CURRENT_ESTIMATED;
    if (app.step_error) f |= AUVMPC_MPC_FLAGS_STEP_ERROR;
    if (app.fallback) f |= AUVMPC_MPC_FLAGS_FALLBACK;
    return f;
}

static uint8_t app_u8(int v)
{
    return v < 0 ? (uint8_t)0 : (v > 255 ? (uint8_t)255 : (uint8_t)v);
}

static void app_send_mpc_status(void)
{
    mavlink_message_t msg;
    mavlink_msg_auvmpc_mpc_status_pack_chan(
        app.sysid, APP_COMPID, APP_CHAN, &msg, app.last_step_us, app.cnt.control_steps, app.step_us,
        (float)app.out.outer.cost, (float)app.out.inner.cost, (float)app.out.outer.slack,
        (float)app.out.inner.slack, app.tracking_error, app_sat16((uint32_t)app.out.outer.iterations),
        app_sat16((uint32_t)app.out.inner.iterations), app_flags(), app_u8((int)app.out.outer.status),
        app_u8((int)app.out.inner.status), app_u8(app.out.outer.n_active), app_u8(app.out.inner.n_active),
        APP_COST_HZ, app.cost_ref, app.cost_outer, app.cost_inner, app.cost_alloc, app.cost_io, app.stack_used,
        (float)app.current_step[0], (float)app.current_step[1], (float)app.current_step[2]);
    app_send(&msg);
}

static void app_send_link_stats(void)
{
    mavlink_message_t msg;
    const app_counters_t *c = &app.cnt;
    mavlink_msg_auvmpc_link_stats_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, c->rx_frames, c->rx_bad_crc,
                                            c->rx_unknown_id, c->rx_bad_signature, c->odometry_rejected,
                                            c->param_rejected, c->mission_rejected, c->command_rejected,
                                            c->odometry_received, c->control_steps, c->tx_frames,
                                            c->tx_overflow);
    app_send(&msg);
}

static void app_send_mission_current(void)
{
    mavlink_message_t msg;
    uint8_t state = MISSION_STATE_NO_MISSION;
    if (app.mission_count > 0u) {
        if (app.running && app.running_source == 1u) {
            state = app.mission_current >= app.mission_count ? MISSION_STATE_COMPLETE
                    : (app.paused ? MISSION_STATE_PAUSED : MISSION_STATE_ACTIVE);
        } else {
            state = MISSION_STATE_NOT_STARTED;
        }
    }
    mavlink_msg_mission_current_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, app.mission_current,
                                          app.mission_count, state, 0);
    app_send(&msg);
}

static void app_send_autopilot_version(void)
{
    mavlink_message_t msg;
    uint8_t custom[8];
    uint8_t uid2[18];
    const uint64_t caps = MAV_PROTOCOL_CAPABILITY_MAVLINK2 | MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST |
                          MAV_PROTOCOL_CAPABILITY_MISSION_INT;
    memset(custom, 0, sizeof custom);
    memset(uid2, 0, sizeof uid2);
    mavlink_msg_autopilot_version_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, caps, APP_FW_VERSION, 0, 0, 0,
                                            custom, custom, custom, 0, 0, 0, uid2);
    app_send(&msg);
}

/* --------------------------------------------------------------- parameters */

static void app_send_param(uint16_t index)
{
    mavlink_message_t msg;
    char id[AUVMPC_PARAM_NAME_LEN];
    const auvmpc_param_def_t *d = auvmpc_params_def(index);
    if (d == NULL) {
        return;
    }
    memset(id, 0, sizeof id);
    memcpy(id, d->name, strlen(d->name) < sizeof id ? strlen(d->name) : sizeof id);
    mavlink_msg_param_value_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, id, app.params.value[index], d->type,
                                      auvmpc_params_count(), index);
    app_send(&msg);
}

static float app_p(int idx)
{
    return idx >= 0 ? app.params.value[idx] : 0.0f;
}

static size_t app_put(uint8_t *img, size_t off, const void *src, size_t n)
{
    memcpy(img + off, src, n);
    return off + n;
}

static uint16_t app_crc(const uint8_t *buf, size_t len)
{
    uint16_t crc;
    crc_init(&crc);
    crc_accumulate_buffer(&crc, (const char *)buf, (uint16_t)len);
    return crc;
}

/* Image: magic u32, version u16, count u16, signature u32, values[count]
 * float, keyed u8, key[32], sign timestamp u64, crc16 over all before it. */
static uint8_t app_store_img[AUVMPC_HAL_STORAGE_MAX]; /* one buffer for load and save */

static void app_store_save(void)
{
    uint8_t *img = app_store_img;
    const uint32_t magic = APP_STORE_MAGIC;
    const uint16_t version = APP_STORE_VERSION;
    const uint16_t count = auvmpc_params_count();
    const uint32_t sig = auvmpc_params_signature();
    const uint8_t keyed = app.keyed ? 1u : 0u;
    uint16_t crc;
    size_t off = 0;
    off = app_put(img, off, &magic, sizeof magic);
    off = app_put(img, off, &version, sizeof version);
    off = app_put(img, off, &count, sizeof count);
    off = app_put(img, off, &sig, sizeof sig);
    off = app_put(img, off, app.params.value, sizeof(float) * count);
    off = app_put(img, off, &keyed, sizeof keyed);
    off = app_put(img, off, app.signing.secret_key, sizeof app.signing.secret_key);
    off = app_put(img, off, &app.signing.timestamp, sizeof app.signing.timestamp);
    crc = app_crc(img, off);
    off = app_put(img, off, &crc, sizeof crc);
    if (!auvmpc_hal_storage_save(img, off)) {
        app_statustext(MAV_SEVERITY_ERROR, "storage: save failed");
    }
}

static bool app_store_load(void)
{
    uint8_t *img = app_store_img;
    size_t len = 0;
    uint32_t magic, sig;
    uint16_t version, count, crc;
    uint8_t keyed;
    size_t off = 0;
    size_t need;
    if (!auvmpc_hal_storage_load(img, sizeof app_store_img, &len) || len < 12u) {
        return false;
    }
    memcpy(&magic, img + 0, 4);
    memcpy(&version, img + 4, 2);
    memcpy(&count, img + 6, 2);
    memcpy(&sig, img + 8, 4);
    need = 12u + sizeof(float) * count + 1u + 32u + 8u + 2u;
    if (magic != APP_STORE_MAGIC || version != APP_STORE_VERSION || count != auvmpc_params_count() ||
        sig != auvmpc_params_signature() || len != need) {
        return false;
    }
    memcpy(&crc, img + need - 2u, 2);
    if (crc != app_crc(img, need - 2u)) {
        return false;
    }
    off = 12u;
    memcpy(app.params.value, img + off, sizeof(float) * count);
    off += sizeof(float) * count;
    memcpy(&keyed, img + off, 1);
    off += 1u;
    memcpy(app.signing.secret_key, img + off, 32);
    off += 32u;
    memcpy(&app.signing.timestamp, img + off, 8);
    app.keyed = keyed != 0u;
    return true;
}

static bool app_apply_settings(void)
{
    auvmpc_settings_t s;
    if (auvmpc_params_to_settings(&app.params, &s) != AUVMPC_OK) {
        return false;
    }
    if (app.ctl_ok) {
        if (auvmpc_controller_set_settings(&app.ctl, &s) != AUVMPC_OK) {
            return false;
        }
    } else if (auvmpc_controller_init(&app.ctl, &app.vehicle, &s) != AUVMPC_OK) {
        return false;
    } else {
        app.ctl_ok = true;
    }
    app.settings = s;
    app.sysid = (uint8_t)app_p(app.idx_sysid);
    return true;
}

static bool app_for_us(uint8_t target_system, uint8_t target_component)
{
    return (target_system == app.sysid || target_system == 0u) &&
           (target_component == APP_COMPID || target_component == MAV_COMP_ID_ALL);
}

static void app_on_param_request_list(const mavlink_message_t *m)
{
    mavlink_param_request_list_t r;
    mavlink_msg_param_request_list_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    app.param_stream = true;
    app.param_next = 0;
}

static void app_on_param_request_read(const mavlink_message_t *m)
{
    mavlink_param_request_read_t r;
    char id[AUVMPC_PARAM_NAME_LEN + 1];
    int idx;
    mavlink_msg_param_request_read_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    if (r.param_index >= 0) {
        idx = r.param_index < (int)auvmpc_params_count() ? r.param_index : -1;
    } else {
        memcpy(id, r.param_id, AUVMPC_PARAM_NAME_LEN);
        id[AUVMPC_PARAM_NAME_LEN] = '\0';
        idx = auvmpc_params_find(id);
    }
    if (idx < 0) {
        app.cnt.param_rejected++;
        return;
    }
    app_send_param((uint16_t)idx);
}

static void app_on_param_set(const mavlink_message_t *m)
{
    mavlink_param_set_t r;
    char id[AUVMPC_PARAM_NAME_LEN + 1];
    int idx;
    auvmpc_param_result_t res;
    mavlink_msg_param_set_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    memcpy(id, r.param_id, AUVMPC_PARAM_NAME_LEN);
    id[AUVMPC_PARAM_NAME_LEN] = '\0';
    idx = auvmpc_params_find(id);
    if (idx < 0) {
        app.cnt.param_rejected++;
        app_statustext3(MAV_SEVERITY_WARNING, "param ", id, ": unknown");
        return;
    }
    res = auvmpc_params_check((uint16_t)idx, r.param_value, r.param_type);
    if (res == AUVMPC_PARAM_OK) {
        const float old = app.params.value[idx];
        app.params.value[idx] = r.param_value;
        if (!app_apply_settings()) {
            app.params.value[idx] = old;
            res = AUVMPC_PARAM_INCONSISTENT;
        }
    }
    if (res != AUVMPC_PARAM_OK) {
        app.cnt.param_rejected++;
        app_statustext3(MAV_SEVERITY_WARNING, id, ": refused, ", auvmpc_param_result_str(res));
    } else {
        app_store_save();
    }
    /* The protocol's answer either way: the value now in force. */
    app_send_param((uint16_t)idx);
}

static void app_param_stream_poll(void)
{
    unsigned k;
    for (k = 0; k < APP_PARAMS_PER_POLL && app.param_stream; ++k) {
        if (auvmpc_hal_write_space(AUVMPC_HAL_STREAM_MAVLINK) < MAVLINK_MAX_PACKET_LEN * 2u) {
            return;
        }
        app_send_param(app.param_next);
        app.param_next++;
        if (app.param_next >= auvmpc_params_count()) {
            app.param_stream = false;
        }
    }
}

/* ----------------------------------------------------------------- mission */

static void app_mission_ack(uint8_t sys, uint8_t comp, uint8_t type)
{
    mavlink_message_t msg;
    mavlink_msg_mission_ack_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, sys, comp, type,
                                      MAV_MISSION_TYPE_MISSION);
    app_send(&msg);
}

static void app_mission_request(void)
{
    mavlink_message_t msg;
    mavlink_msg_mission_request_int_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, app.upload_sys,
                                              app.upload_comp, app.upload_next, MAV_MISSION_TYPE_MISSION);
    app_send(&msg);
    app.upload_last_us = auvmpc_hal_time_us();
}

static void app_mission_stop_if_running(void)
{
    if (app.running && app.running_source == 1u) {
        app.running = false;
        memcpy(app.hold, app.eta, sizeof app.hold);
        app.hold[3] = AUVMPC_R(0.0);
        app_statustext(MAV_SEVERITY_WARNING, "mission replaced: holding position");
    }
}

static void app_on_mission_count(const mavlink_message_t *m)
{
    mavlink_mission_count_t r;
    mavlink_msg_mission_count_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    if (r.mission_type != MAV_MISSION_TYPE_MISSION) {
        app.cnt.mission_rejected++;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_UNSUPPORTED);
        return;
    }
    if (r.count > AUVMPC_TRAJ_WAYPOINTS_MAX) {
        app.cnt.mission_rejected++;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_NO_SPACE);
        return;
    }
    if (r.count == 0u) {
        app_mission_stop_if_running();
        app.mission_count = 0;
        app.mission_current = 0;
        app.upload_active = false;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_ACCEPTED);
        return;
    }
    app.upload_active = true;
    app.upload_count = r.count;
    app.upload_next = 0;
    app.upload_sys = m->sysid;
    app.upload_comp = m->compid;
    app.upload_retries = 0;
    app_mission_request();
}

/* Check one item; MAV_MISSION_ACCEPTED when it can be flown. */
static uint8_t app_mission_item_check(const mavlink_mission_item_int_t *it)
{
    const float x = (float)it->x * 1e-4f;
    const float y = (float)it->y * 1e-4f;
    if (it->frame != MAV_FRAME_LOCAL_NED) {
        return MAV_MISSION_UNSUPPORTED_FRAME;
    }
    if (it->command != MAV_CMD_NAV_WAYPOINT) {
        return MAV_MISSION_UNSUPPORTED;
    }
    if (!(x >= -APP_MISSION_XY_MAX && x <= APP_MISSION_XY_MAX)) {
        return MAV_MISSION_INVALID_PARAM5_X;
    }
    if (!(y >= -APP_MISSION_XY_MAX && y <= APP_MISSION_XY_MAX)) {
        return MAV_MISSION_INVALID_PARAM6_Y;
    }
    if (!(it->z >= -APP_MISSION_Z_MAX && it->z <= APP_MISSION_Z_MAX)) {
        return MAV_MISSION_INVALID_PARAM7;
    }
    if (!(it->param2 >= 0.0f && it->param2 <= 1000.0f)) {
        return MAV_MISSION_INVALID_PARAM2;
    }
    return MAV_MISSION_ACCEPTED;
}

static void app_on_mission_item_int(const mavlink_message_t *m)
{
    mavlink_mission_item_int_t it;
    uint8_t res;
    mavlink_msg_mission_item_int_decode(m, &it);
    if (!app_for_us(it.target_system, it.target_component)) {
        return;
    }
    if (it.mission_type != MAV_MISSION_TYPE_MISSION) {
        app.cnt.mission_rejected++;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_UNSUPPORTED);
        return;
    }
    if (!app.upload_active) {
        app.cnt.mission_rejected++;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_DENIED);
        return;
    }
    if (it.seq != app.upload_next) {
        /* Out of order: drop it and ask again for the one expected. */
        app.cnt.mission_rejected++;
        app_mission_request();
        return;
    }
    res = app_mission_item_check(&it);
    if (res != MAV_MISSION_ACCEPTED) {
        app.cnt.mission_rejected++;
        app.upload_active = false;
        app_mission_ack(m->sysid, m->compid, res);
        app_statustext(MAV_SEVERITY_WARNING, "mission upload refused: bad item");
        return;
    }
    app.staging[it.seq].x = (auvmpc_real_t)((float)it.x * 1e-4f);
    app.staging[it.seq].y = (auvmpc_real_t)((float)it.y * 1e-4f);
    app.staging[it.seq].z = (auvmpc_real_t)it.z;
    app.staging[it.seq].accept_radius = (auvmpc_real_t)it.param2;
    app.upload_next++;
    app.upload_retries = 0;
    if (app.upload_next < app.upload_count) {
        app_mission_request();
        return;
    }
    app_mission_stop_if_running();
    memcpy(app.mission, app.staging, sizeof(app.mission[0]) * app.upload_count);
    app.mission_count = app.upload_count;
    app.mission_current = 0;
    app.upload_active = false;
    app_mission_ack(m->sysid, m->compid, MAV_MISSION_ACCEPTED);
    app_send_mission_current();
}

static void app_mission_upload_poll(uint64_t now)
{
    if (!app.upload_active || now - app.upload_last_us < APP_MISSION_RETRY_US) {
        return;
    }
    if (app.upload_retries >= APP_MISSION_RETRIES) {
        app.upload_active = false;
        app_mission_ack(app.upload_sys, app.upload_comp, MAV_MISSION_OPERATION_CANCELLED);
        app_statustext(MAV_SEVERITY_WARNING, "mission upload timed out");
        return;
    }
    app.upload_retries++;
    app_mission_request();
}

static void app_send_mission_item(uint8_t sys, uint8_t comp, uint16_t seq)
{
    mavlink_message_t msg;
    const auvmpc_traj_waypoint_t *w = &app.mission[seq];
    mavlink_msg_mission_item_int_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, sys, comp, seq,
                                           MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT,
                                           seq == app.mission_current ? 1u : 0u, 1u, 0.0f,
                                           (float)w->accept_radius, 0.0f, 0.0f,
                                           (int32_t)((float)w->x * 1e4f + ((float)w->x >= 0.0f ? 0.5f : -0.5f)),
                                           (int32_t)((float)w->y * 1e4f + ((float)w->y >= 0.0f ? 0.5f : -0.5f)),
                                           (float)w->z, MAV_MISSION_TYPE_MISSION);
    app_send(&msg);
}

static void app_on_mission_request_list(const mavlink_message_t *m)
{
    mavlink_mission_request_list_t r;
    mavlink_message_t msg;
    mavlink_msg_mission_request_list_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    if (r.mission_type != MAV_MISSION_TYPE_MISSION) {
        mavlink_msg_mission_count_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, m->sysid, m->compid, 0,
                                            r.mission_type);
    } else {
        mavlink_msg_mission_count_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, m->sysid, m->compid,
                                            app.mission_count, MAV_MISSION_TYPE_MISSION);
    }
    app_send(&msg);
}

static void app_on_mission_request(const mavlink_message_t *m, uint16_t seq, uint8_t ts, uint8_t tc, uint8_t type)
{
    if (!app_for_us(ts, tc)) {
        return;
    }
    if (type != MAV_MISSION_TYPE_MISSION || seq >= app.mission_count) {
        app.cnt.mission_rejected++;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_INVALID_SEQUENCE);
        return;
    }
    app_send_mission_item(m->sysid, m->compid, seq);
}

static void app_on_mission_clear_all(const mavlink_message_t *m)
{
    mavlink_mission_clear_all_t r;
    mavlink_msg_mission_clear_all_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    if (r.mission_type == MAV_MISSION_TYPE_MISSION || r.mission_type == MAV_MISSION_TYPE_ALL) {
        app_mission_stop_if_running();
        app.mission_count = 0;
        app.mission_current = 0;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_ACCEPTED);
    } else {
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_UNSUPPORTED);
    }
}

static void app_on_mission_set_current(const mavlink_message_t *m)
{
    mavlink_mission_set_current_t r;
    mavlink_msg_mission_set_current_decode(m, &r);
    if (!app_for_us(r.target_system, r.target_component)) {
        return;
    }
    if (r.seq >= app.mission_count) {
        app.cnt.mission_rejected++;
        app_statustext(MAV_SEVERITY_WARNING, "mission: no such item");
        return;
    }
    app.mission_current = r.seq;
    app_send_mission_current();
}

/* -------------------------------------------------------------- reference */

static void app_spiral(auvmpc_traj_spiral_t *s)
{
    s->radius = (auvmpc_real_t)app_p(app.idx_spi[0]);
    s->omega = (auvmpc_real_t)app_p(app.idx_spi[1]);
    s->vz = (auvmpc_real_t)app_p(app.idx_spi[2]);
    s->cx = (auvmpc_real_t)app_p(app.idx_spi[3]);
    s->cy = (auvmpc_real_t)app_p(app.idx_spi[4]);
    s->z0 = (auvmpc_real_t)app_p(app.idx_spi[5]);
}

static void app_ref_sample(auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF])
{
    if (!app.running) {
        memcpy(eta, app.hold, sizeof app.hold);
        return;
    }
    if (app.running_source == 0u) {
        auvmpc_traj_spiral_t s;
        app_spiral(&s);
        auvmpc_traj_spiral_sample(&s, t, eta);
    } else {
        auvmpc_traj_path_t p;
        p.start[0] = app.path_start[0];
        p.start[1] = app.path_start[1];
        p.start[2] = app.path_start[2];
        p.start_psi = app.path_start[3];
        p.wp = app.mission;
        p.n = app.mission_count;
        p.speed = (auvmpc_real_t)app_p(app.idx_mis_speed);
        (void)auvmpc_traj_path_sample(&p, t, eta);
    }
}

/* Trajectory time at control clock t_us, seconds. */
static auvmpc_real_t app_traj_time(uint64_t t_us)
{
    const uint64_t at = app.paused ? app.pause_us : t_us;
    return at > app.traj_t0_us ? (auvmpc_real_t)(at - app.traj_t0_us) * AUVMPC_R(1e-6) : AUVMPC_R(0.0);
}

static void app_build_reference(void)
{
    const int np = app.settings.outer.np;
    const auvmpc_real_t t = app_traj_time(app.clock_us);
    const auvmpc_real_t ts = app.settings.ts;
    auvmpc_real_t prev_psi;
    int k;
    app_ref_sample(t, app.ref_now);
    prev_psi = app.eta[4] + auvmpc_wrap_pi(app.ref_now[4] - app.eta[4]);
    app.ref_now[4] = prev_psi;
    if (app.running && app.running_source == 0u) {
        /* The spiral's horizon in one pass (trajectory.h); while paused
         * every row is the same pose. */
        auvmpc_traj_spiral_t s;
        app_spiral(&s);
        auvmpc_traj_spiral_horizon(&s, t, app.paused ? AUVMPC_R(0.0) : ts, np < AUVMPC_NP_MAX ? np : AUVMPC_NP_MAX,
                                   app.eta_ref);
    }
    for (k = 0; k < np && k < AUVMPC_NP_MAX; ++k) {
        auvmpc_real_t *row = &app.eta_ref[k * AUVMPC_NDOF];
        if (!(app.running && app.running_source == 0u)) {
            /* While paused (or holding) every sample is the same pose. */
            app_ref_sample(app.paused ? t : t + ts * (auvmpc_real_t)(k + 1), row);
        }
        row[4] = prev_psi + auvmpc_wrap_pi(row[4] - prev_psi);
        prev_psi = row[4];
    }
}

static void app_mission_progress(void)
{
    const auvmpc_traj_waypoint_t *w;
    auvmpc_real_t dx, dy, dz, rad;
    mavlink_message_t msg;
    if (!app.running || app.running_source != 1u || app.mission_current >= app.mission_count) {
        return;
    }
    w = &app.mission[app.mission_current];
    dx = app.eta[0] - w->x;
    dy = app.eta[1] - w->y;
    dz = app.eta[2] - w->z;
    rad = w->accept_radius > AUVMPC_R(0.0) ? w->accept_radius : (auvmpc_real_t)app_p(app.idx_mis_acc);
    if (dx * dx + dy * dy + dz * dz > rad * rad) {
        return;
    }
    mavlink_msg_mission_item_reached_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, app.mission_current);
    app_send(&msg);
    app.mission_current++;
    app_send_mission_current();
    if (app.mission_current >= app.mission_count) {
        app_statustext(MAV_SEVERITY_INFO, "mission complete");
    }
}

/* ----------------------------------------------------------------- control */

static void app_output(void)
{
    if (app.sink != NULL) {
        app.sink(app.sink_ctx, app.tau, app.tau_enabled, app.clock_us);
    }
}

static void app_zero_tau(void)
{
    memset(app.tau, 0, sizeof app.tau);
    app.tau_enabled = false;
}

/* The controller's degradation (docs/mpc.md, "Outputs are safe"): a
 * STATUSTEXT when a loop enters its fallback and when it leaves it; the
 * flag feeds HEARTBEAT (critical) and AUVMPC_MPC_STATUS. */
static void app_fallback_report(bool fallback)
{
    if (fallback && !app.fallback) {
        app_statustext(MAV_SEVERITY_CRITICAL, "controller: QP failed, fallback: ramp to zero");
    } else if (!fallback && app.fallback) {
        app_statustext(MAV_SEVERITY_NOTICE, "controller: QP solved again, fallback ended");
    }
    app.fallback = fallback;
}

static void app_control_step(void)
{
    auvmpc_input_t in;
    auvmpc_output_t out;
    auvmpc_err_t err;
    uint64_t t0;
    uint32_t c0, c1;
    auvmpc_real_t ex, ey, ez;
    app.last_step_us = app.clock_us;
    app.cnt.control_steps++;
    app.cost_outer = 0u;
    app.cost_inner = 0u;
    c0 = app_ticks();
    app_build_reference();
    app.cost_ref = app_ticks() - c0;
    ex = app.eta[0] - app.ref_now[0];
    ey = app.eta[1] - app.ref_now[1];
    ez = app.eta[2] - app.ref_now[2];
    app.tracking_error = (float)APP_SQRT(ex * ex + ey * ey + ez * ez);
    if (!app.armed || app.failsafe || !app.ctl_ok) {
        app.fallback = false; /* no controller step: no controller state to report */
        app_zero_tau();
        return;
    }
    memcpy(in.eta, app.eta, sizeof in.eta);
    memcpy(in.nu, app.nu, sizeof in.nu);
    app.current_used = app_p(app.idx_use_cur) != 0.0f && app.cur_seen &&
                       auvmpc_hal_time_us() - app.cur_real_us <=
                           (uint64_t)(app_p(app.idx_fs_tmo) * 1e6f);
    in.current_known = app.current_used;
    memcpy(in.current_ned, app.cur_ned, sizeof in.current_ned);
    in.eta_ref = app.eta_ref;
    /* The two halves of auvmpc_controller_step, timed apart (same result bit
     * for bit; on an error of either the state is as before the step). */
    t0 = auvmpc_hal_time_us();
    c0 = app_ticks();
    err = auvmpc_controller_step_outer(&app.ctl, &in, &out);
    c1 = app_ticks();
    app.cost_outer = c1 - c0;
    if (err == AUVMPC_OK) {
        err = auvmpc_controller_step_inner(&app.ctl, &in, &out);
        app.cost_inner = app_ticks() - c1;
    }
    app.step_us = (uint32_t)(auvmpc_hal_time_us() - t0);
    app.stack_used = app_stack_used();
    if (err != AUVMPC_OK) {
        if (!app.step_error) {
            app_statustext3(MAV_SEVERITY_ERROR, "controller step: ", auvmpc_err_str(err), ", thrust zero");
        }
        app.step_error = true;
        app_zero_tau();
        return;
    }
    app.step_error = false;
    app.out = out;
    app_fallback_report(out.outer.fallback || out.inner.fallback);
    app.current_estimated = !app.current_used && app.settings.current_estimate_gain > AUVMPC_R(0.0);
    (void)auvmpc_controller_current(&app.ctl, app.current_step);
    memcpy(app.tau, out.tau, sizeof app.tau);
    app.tau_enabled = true;
    app_mission_progress();
}

static bool app_finite_range(float v, float lim)
{
    return v == v && v >= -lim && v <= lim;
}

static void app_on_odometry(const mavlink_message_t *m)
{
    mavlink_odometry_t o;
    float qn, qw, qx, qy, qz, s;
    int i;
    bool ok;
    bool stepped = false;
    const uint32_t c_in = app_ticks();
    uint32_t c_decode = 0u;
    mavlink_msg_odometry_decode(m, &o);
    ok = (o.frame_id == MAV_FRAME_LOCAL_NED || o.frame_id == MAV_FRAME_LOCAL_FRD) &&
         (o.child_frame_id == MAV_FRAME_BODY_FRD || o.child_frame_id == MAV_FRAME_BODY_NED);
    ok = ok && app_finite_range(o.x, APP_NAV_POS_MAX) && app_finite_range(o.y, APP_NAV_POS_MAX) &&
         app_finite_range(o.z, APP_NAV_POS_MAX);
    ok = ok && app_finite_range(o.vx, APP_NAV_VEL_MAX) && app_finite_range(o.vy, APP_NAV_VEL_MAX) &&
         app_finite_range(o.vz, APP_NAV_VEL_MAX);
    ok = ok && app_finite_range(o.rollspeed, APP_NAV_RATE_MAX) && app_finite_range(o.pitchspeed, APP_NAV_RATE_MAX) &&
         app_finite_range(o.yawspeed, APP_NAV_RATE_MAX);
    for (i = 0; i < 4; ++i) {
        ok = ok && app_finite_range(o.q[i], 2.0f);
    }
    qn = ok ? o.q[0] * o.q[0] + o.q[1] * o.q[1] + o.q[2] * o.q[2] + o.q[3] * o.q[3] : 0.0f;
    if (!ok || qn < 0.81f || qn > 1.21f) {
        app.cnt.odometry_rejected++;
        return;
    }
    s = 1.0f / sqrtf(qn);
    qw = o.q[0] * s;
    qx = o.q[1] * s;
    qy = o.q[2] * s;
    qz = o.q[3] * s;
    app.cnt.odometry_received++;
    app.eta[0] = (auvmpc_real_t)o.x;
    app.eta[1] = (auvmpc_real_t)o.y;
    app.eta[2] = (auvmpc_real_t)o.z;
    {
        float sp = 2.0f * (qw * qy - qz * qx);
        sp = sp > 1.0f ? 1.0f : (sp < -1.0f ? -1.0f : sp);
        app.eta[3] = (auvmpc_real_t)asinf(sp);
        app.eta[4] = (auvmpc_real_t)atan2f(2.0f * (qw * qz + qx * qy), 1.0f - 2.0f * (qy * qy + qz * qz));
        app.roll = atan2f(2.0f * (qw * qx + qy * qz), 1.0f - 2.0f * (qx * qx + qy * qy));
    }
    app.nu[0] = (auvmpc_real_t)o.vx;
    app.nu[1] = (auvmpc_real_t)o.vy;
    app.nu[2] = (auvmpc_real_t)o.vz;
    app.nu[3] = (auvmpc_real_t)o.pitchspeed;
    app.nu[4] = (auvmpc_real_t)o.yawspeed;
    app.rollspeed = o.rollspeed;
    app.nav_real_us = auvmpc_hal_time_us();
    if (app.have_step && o.time_usec < app.clock_us) {
        /* The simulation restarted: restart the schedule on the new clock. */
        app.have_step = false;
        /* A trajectory started later on the old clock starts now on the new one. */
        if (app.running && !app.paused && app.traj_t0_us > o.time_usec) {
            app.traj_t0_us = o.time_usec;
        }
        app_statustext(MAV_SEVERITY_NOTICE, "navigation clock went back: schedule restarted");
    }
    app.clock_us = o.time_usec;
    if (!app.nav_seen) {
        app.nav_seen = true;
        memcpy(app.hold, app.eta, sizeof app.hold);
        app.hold[3] = AUVMPC_R(0.0);
    }
    if (app.failsafe) {
        app.failsafe = false;
        if (app.ctl_ok) {
            (void)auvmpc_controller_reset(&app.ctl, NULL, NULL);
        }
        app_statustext(MAV_SEVERITY_NOTICE, "navigation recovered");
    }
    {
        const uint64_t ts_us = (uint64_t)((float)app.settings.ts * 1e6f + 0.5f);
        if (!app.have_step || app.clock_us >= app.next_step_us) {
            /* Keep the grid when on time; re-anchor after a gap. */
            app.next_step_us = (app.have_step && app.clock_us - app.next_step_us < ts_us)
                                   ? app.next_step_us + ts_us
                                   : app.clock_us + ts_us;
            app.have_step = true;
            c_decode = app_ticks() - c_in;
            app_control_step();
            stepped = true;
        }
    }
    if (stepped) {
        const uint32_t c_out = app_ticks();
        app_output();
        app.cost_alloc = app_ticks() - c_out;
        app.cost_io = c_decode + app.cost_io_acc;
        app.cost_io_acc = 0u;
        /* Every step's report, so that a PIL run sees the cost of each one;
         * its own cost counts in the next step's I/O. */
        if (app_p(app.idx_tel[TEL_MPC]) > 0.0f &&
            auvmpc_hal_write_space(AUVMPC_HAL_STREAM_MAVLINK) >= MAVLINK_MAX_PACKET_LEN) {
            const uint32_t c_tel = app_ticks();
            app_send_mpc_status();
            app.cost_io_acc += app_ticks() - c_tel;
        }
    } else {
        app_output();
    }
}

static void app_on_water_current(const mavlink_message_t *m)
{
    mavlink_auvmpc_water_current_t c;
    mavlink_msg_auvmpc_water_current_decode(m, &c);
    if (!app_finite_range(c.vn, 10.0f) || !app_finite_range(c.ve, 10.0f) || !app_finite_range(c.vd, 10.0f)) {
        app.cnt.odometry_rejected++;
        return;
    }
    if (c.quality == 0u) {
        app.cur_seen = false;
        return;
    }
    app.cur_ned[0] = (auvmpc_real_t)c.vn;
    app.cur_ned[1] = (auvmpc_real_t)c.ve;
    app.cur_ned[2] = (auvmpc_real_t)c.vd;
    app.cur_seen = true;
    app.cur_real_us = auvmpc_hal_time_us();
}

static void app_failsafe_poll(uint64_t now)
{
    const uint64_t tmo = (uint64_t)(app_p(app.idx_fs_tmo) * 1e6f);
    if (!app.nav_seen || app.failsafe || now - app.nav_real_us <= tmo) {
        return;
    }
    app.failsafe = true;
    app_zero_tau();
    app_output();
    app_statustext(MAV_SEVERITY_CRITICAL, "failsafe: no navigation, thrust zero");
    app_send_heartbeat();
}

/* ---------------------------------------------------------------- commands */

static void app_ack(const mavlink_message_t *m, uint16_t command, uint8_t result)
{
    mavlink_message_t msg;
    if (result != MAV_RESULT_ACCEPTED) {
        app.cnt.command_rejected++;
    }
    mavlink_msg_command_ack_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, command, result, 0, 0, m->sysid,
                                      m->compid);
    app_send(&msg);
}

static uint8_t app_cmd_arm(float p1)
{
    if (p1 == 0.0f) {
        if (app.armed) {
            app.armed = false;
            app.running = false;
            app.paused = false;
            app_zero_tau();
            app_statustext(MAV_SEVERITY_INFO, "disarmed");
        }
        return MAV_RESULT_ACCEPTED;
    }
    if (p1 != 1.0f) {
        return MAV_RESULT_DENIED;
    }
    if (!app.ctl_ok) {
        app_statustext(MAV_SEVERITY_WARNING, "arm refused: controller not initialised");
        return MAV_RESULT_FAILED;
    }
    if (!app.nav_seen || app.failsafe) {
        app_statustext(MAV_SEVERITY_WARNING, "arm refused: no navigation");
        return MAV_RESULT_TEMPORARILY_REJECTED;
    }
    if (!app.armed) {
        (void)auvmpc_controller_reset(&app.ctl, NULL, NULL);
        memcpy(app.hold, app.eta, sizeof app.hold);
        app.hold[3] = AUVMPC_R(0.0);
        app.running = false;
        app.paused = false;
        app.armed = true;
        app_statustext(MAV_SEVERITY_INFO, "armed: holding position");
    }
    return MAV_RESULT_ACCEPTED;
}

static uint8_t app_cmd_start(void)
{
    const uint8_t src = (uint8_t)app_p(app.idx_traj_source);
    if (!app.armed) {
        app_statustext(MAV_SEVERITY_WARNING, "start refused: disarmed");
        return MAV_RESULT_TEMPORARILY_REJECTED;
    }
    if (src == 1u && app.mission_count == 0u) {
        app_statustext(MAV_SEVERITY_WARNING, "start refused: no mission");
        return MAV_RESULT_DENIED;
    }
    app.running_source = src;
    app.traj_t0_us = app.clock_us;
    app.paused = false;
    app.path_start[0] = app.eta[0];
    app.path_start[1] = app.eta[1];
    app.path_start[2] = app.eta[2];
    app.path_start[3] = app.eta[4];
    app.mission_current = 0;
    app.running = true;
    app_statustext(MAV_SEVERITY_INFO, src == 0u ? "trajectory started: spiral" : "trajectory started: mission");
    if (src == 1u) {
        app_send_mission_current();
    }
    return MAV_RESULT_ACCEPTED;
}

static uint8_t app_cmd_pause(float p1)
{
    if (!app.running) {
        return MAV_RESULT_DENIED;
    }
    if (p1 == 0.0f && !app.paused) {
        app.paused = true;
        app.pause_us = app.clock_us;
        app_statustext(MAV_SEVERITY_INFO, "trajectory paused");
    } else if (p1 == 1.0f && app.paused) {
        app.traj_t0_us += app.clock_us - app.pause_us;
        app.paused = false;
        app_statustext(MAV_SEVERITY_INFO, "trajectory continued");
    } else if (p1 != 0.0f && p1 != 1.0f) {
        return MAV_RESULT_DENIED;
    }
    return MAV_RESULT_ACCEPTED;
}

static void app_on_command_long(const mavlink_message_t *m)
{
    mavlink_command_long_t c;
    uint8_t res;
    uint32_t reply = UINT32_MAX;
    mavlink_msg_command_long_decode(m, &c);
    if (!app_for_us(c.target_system, c.target_component)) {
        return;
    }
    switch (c.command) {
    case MAV_CMD_COMPONENT_ARM_DISARM:
        res = app_cmd_arm(c.param1);
        break;
    case MAV_CMD_MISSION_START:
        res = app_cmd_start();
        break;
    case MAV_CMD_DO_PAUSE_CONTINUE:
        res = app_cmd_pause(c.param1);
        break;
    case MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
        reply = MAVLINK_MSG_ID_AUTOPILOT_VERSION;
        res = MAV_RESULT_ACCEPTED;
        break;
    case MAV_CMD_REQUEST_MESSAGE:
        reply = c.param1 >= 0.0f && c.param1 < 65536.0f ? (uint32_t)c.param1 : UINT32_MAX;
        res = (reply == MAVLINK_MSG_ID_AUTOPILOT_VERSION || reply == MAVLINK_MSG_ID_HEARTBEAT ||
               reply == MAVLINK_MSG_ID_SYS_STATUS || reply == MAVLINK_MSG_ID_MISSION_CURRENT ||
               reply == MAVLINK_MSG_ID_AUVMPC_LINK_STATS || reply == MAVLINK_MSG_ID_AUVMPC_MPC_STATUS)
                  ? MAV_RESULT_ACCEPTED
                  : MAV_RESULT_DENIED;
        break;
    default:
        res = MAV_RESULT_UNSUPPORTED;
        break;
    }
    app_ack(m, c.command, res);
    /* The requested message follows its acknowledgement. */
    if (res == MAV_RESULT_ACCEPTED) {
        switch (reply) {
        case MAVLINK_MSG_ID_AUTOPILOT_VERSION: app_send_autopilot_version(); break;
        case MAVLINK_MSG_ID_HEARTBEAT: app_send_heartbeat(); break;
        case MAVLINK_MSG_ID_SYS_STATUS: app_send_sys_status(); break;
        case MAVLINK_MSG_ID_MISSION_CURRENT: app_send_mission_current(); break;
        case MAVLINK_MSG_ID_AUVMPC_LINK_STATS: app_send_link_stats(); break;
        case MAVLINK_MSG_ID_AUVMPC_MPC_STATUS: app_send_mpc_status(); break;
        default: break;
        }
    }
}

static void app_on_command_int(const mavlink_message_t *m)
{
    mavlink_command_int_t c;
    mavlink_msg_command_int_decode(m, &c);
    if (!app_for_us(c.target_system, c.target_component)) {
        return;
    }
    app_ack(m, c.command, MAV_RESULT_UNSUPPORTED);
}

static void app_on_timesync(const mavlink_message_t *m)
{
    mavlink_timesync_t t;
    mavlink_message_t msg;
    mavlink_msg_timesync_decode(m, &t);
    if (t.tc1 != 0) {
        return; /* a reply to someone's request */
    }
    mavlink_msg_timesync_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg,
                                   (int64_t)(auvmpc_hal_time_us() * 1000u), t.ts1);
    app_send(&msg);
}

/* MAVFTP is not offered: every request gets a NAK, so that ground stations
 * fall back to the parameter and mission protocols. */
static void app_on_ftp(const mavlink_message_t *m)
{
    mavlink_file_transfer_protocol_t f;
    mavlink_message_t msg;
    uint8_t payload[251];
    uint16_t seq;
    const uint8_t opcode_nak = 129u;
    const uint8_t err_unknown_command = 7u;
    const uint8_t err_file_not_found = 10u;
    uint8_t req;
    mavlink_msg_file_transfer_protocol_decode(m, &f);
    if (!app_for_us(f.target_system, f.target_component)) {
        return;
    }
    memcpy(&seq, f.payload, 2);
    req = f.payload[3];
    memset(payload, 0, sizeof payload);
    seq = (uint16_t)(seq + 1u);
    memcpy(payload, &seq, 2);
    payload[2] = f.payload[2]; /* session */
    payload[3] = opcode_nak;
    payload[4] = 1u;           /* size of data */
    payload[5] = req;          /* the request's opcode */
    /* Opening or listing: "no such file"; anything else: "unknown command". */
    payload[12] = (req == 3u || req == 4u || req == 6u || req == 11u) ? err_file_not_found : err_unknown_command;
    mavlink_msg_file_transfer_protocol_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, f.target_network, m->sysid,
                                                 m->compid, payload);
    app_send(&msg);
}

/* ----------------------------------------------------------------- signing */

/* Once keyed, these (read-only or navigation) messages are still accepted
 * unsigned; everything that changes the vehicle must be signed. */
static bool app_accept_unsigned(const mavlink_status_t *status, uint32_t msgid)
{
    (void)status;
    switch (msgid) {
    case MAVLINK_MSG_ID_HEARTBEAT:
    case MAVLINK_MSG_ID_ODOMETRY:
    case MAVLINK_MSG_ID_AUVMPC_WATER_CURRENT:
    case MAVLINK_MSG_ID_PARAM_REQUEST_LIST:
    case MAVLINK_MSG_ID_PARAM_REQUEST_READ:
    case MAVLINK_MSG_ID_MISSION_REQUEST_LIST:
    case MAVLINK_MSG_ID_MISSION_REQUEST_INT:
    case MAVLINK_MSG_ID_MISSION_REQUEST:
    case MAVLINK_MSG_ID_MISSION_ACK:
    case MAVLINK_MSG_ID_TIMESYNC:
    case MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL:
    case MAVLINK_MSG_ID_REQUEST_DATA_STREAM:
        return true;
    default:
        return false;
    }
}

static void app_signing_apply(void)
{
    mavlink_status_t *st = mavlink_get_channel_status(APP_CHAN);
    if (app.keyed) {
        app.signing.link_id = 0;
        app.signing.flags = MAVLINK_SIGNING_FLAG_SIGN_OUTGOING;
        app.signing.accept_unsigned_callback = app_accept_unsigned;
        memset(&app.signing_streams, 0, sizeof app.signing_streams);
        st->signing = &app.signing;
        st->signing_streams = &app.signing_streams;
    } else {
        st->signing = NULL;
        st->signing_streams = NULL;
    }
}

static void app_on_setup_signing(const mavlink_message_t *m)
{
    mavlink_setup_signing_t s;
    size_t i;
    bool zero = true;
    mavlink_msg_setup_signing_decode(m, &s);
    if (!app_for_us(s.target_system, s.target_component)) {
        return;
    }
    for (i = 0; i < sizeof s.secret_key; ++i) {
        zero = zero && s.secret_key[i] == 0u;
    }
    if (zero) {
        app.keyed = false;
        memset(app.signing.secret_key, 0, sizeof app.signing.secret_key);
        app.signing.timestamp = 0;
        app_signing_apply();
        app_store_save();
        app_statustext(MAV_SEVERITY_NOTICE, "signing disabled");
        return;
    }
    memcpy(app.signing.secret_key, s.secret_key, sizeof s.secret_key);
    if (s.initial_timestamp > app.signing.timestamp || !app.keyed) {
        app.signing.timestamp = s.initial_timestamp;
    }
    app.keyed = true;
    app_signing_apply();
    app_store_save();
    app_statustext(MAV_SEVERITY_NOTICE, "signing key set");
}

/* -------------------------------------------------------------- dispatcher */

static void app_dispatch(const mavlink_message_t *m)
{
    switch (m->msgid) {
    case MAVLINK_MSG_ID_ODOMETRY:
        app_on_odometry(m);
        break;
    case MAVLINK_MSG_ID_AUVMPC_WATER_CURRENT:
        app_on_water_current(m);
        break;
    case MAVLINK_MSG_ID_PARAM_REQUEST_LIST:
        app_on_param_request_list(m);
        break;
    case MAVLINK_MSG_ID_PARAM_REQUEST_READ:
        app_on_param_request_read(m);
        break;
    case MAVLINK_MSG_ID_PARAM_SET:
        app_on_param_set(m);
        break;
    case MAVLINK_MSG_ID_MISSION_COUNT:
        app_on_mission_count(m);
        break;
    case MAVLINK_MSG_ID_MISSION_ITEM_INT:
        app_on_mission_item_int(m);
        break;
    case MAVLINK_MSG_ID_MISSION_REQUEST_LIST:
        app_on_mission_request_list(m);
        break;
    case MAVLINK_MSG_ID_MISSION_REQUEST_INT: {
        mavlink_mission_request_int_t r;
        mavlink_msg_mission_request_int_decode(m, &r);
        app_on_mission_request(m, r.seq, r.target_system, r.target_component, r.mission_type);
        break;
    }
    case MAVLINK_MSG_ID_MISSION_REQUEST: {
        mavlink_mission_request_t r;
        mavlink_msg_mission_request_decode(m, &r);
        app_on_mission_request(m, r.seq, r.target_system, r.target_component, r.mission_type);
        break;
    }
    case MAVLINK_MSG_ID_MISSION_CLEAR_ALL:
        app_on_mission_clear_all(m);
        break;
    case MAVLINK_MSG_ID_MISSION_SET_CURRENT:
        app_on_mission_set_current(m);
        break;
    case MAVLINK_MSG_ID_COMMAND_LONG:
        app_on_command_long(m);
        break;
    case MAVLINK_MSG_ID_COMMAND_INT:
        app_on_command_int(m);
        break;
    case MAVLINK_MSG_ID_TIMESYNC:
        app_on_timesync(m);
        break;
    case MAVLINK_MSG_ID_SETUP_SIGNING:
        app_on_setup_signing(m);
        break;
    case MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL:
        app_on_ftp(m);
        break;
    default:
        break; /* known, valid and not for us (HEARTBEAT, MISSION_ACK, ...) */
    }
}

static void app_rx_poll(void)
{
    static uint8_t buf[APP_RX_CHUNK];
    unsigned chunk;
    for (chunk = 0; chunk < APP_RX_CHUNKS_PER_POLL; ++chunk) {
        const size_t n = auvmpc_hal_read(AUVMPC_HAL_STREAM_MAVLINK, buf, sizeof buf);
        size_t i;
        for (i = 0; i < n; ++i) {
            mavlink_message_t msg;
            mavlink_status_t st;
            const uint8_t r = mavlink_frame_char(APP_CHAN, buf[i], &msg, &st);
            if (r == MAVLINK_FRAMING_OK) {
                app.cnt.rx_frames++;
                app_dispatch(&msg);
            } else if (r == MAVLINK_FRAMING_BAD_CRC) {
                if (mavlink_get_msg_entry(msg.msgid) == NULL) {
                    app.cnt.rx_unknown_id++;
                } else {
                    app.cnt.rx_bad_crc++;
                }
            } else if (r == MAVLINK_FRAMING_BAD_SIGNATURE) {
                app.cnt.rx_bad_signature++;
            }
        }
        if (n < sizeof buf) {
            break;
        }
    }
}

static void app_telemetry_poll(uint64_t now)
{
    static const float heartbeat_hz = 1.0f;
    static const float mission_hz = 1.0f;
    int k;
    uint32_t c0;
    for (k = 0; k < TEL_N; ++k) {
        float hz;
        if (k == TEL_HB) {
            hz = heartbeat_hz;
        } else if (k == TEL_MISSION) {
            hz = app.mission_count > 0u ? mission_hz : 0.0f;
        } else {
            hz = app_p(app.idx_tel[k]);
        }
        if (hz <= 0.0f || now < app.tel_next[k]) {
            continue;
        }
        if (auvmpc_hal_write_space(AUVMPC_HAL_STREAM_MAVLINK) < MAVLINK_MAX_PACKET_LEN) {
            return;
        }
        app.tel_next[k] = now + (uint64_t)(1e6f / hz);
        c0 = app_ticks();
        switch (k) {
        case TEL_HB: app_send_heartbeat(); break;
        case TEL_ATT: if (app.nav_seen) app_send_attitude(); break;
        case TEL_POS: if (app.nav_seen) app_send_local_position(); break;
        case TEL_TGT: if (app.nav_seen) app_send_target(); break;
        case TEL_ACT: app_send_actuators(); app_send_esc_status(now); break;
        case TEL_MPC: app_send_mpc_status(); break;
        case TEL_SYS: app_send_sys_status(); break;
        case TEL_LINK: app_send_link_stats(); break;
        case TEL_MISSION: app_send_mission_current(); break;
        default: break;
        }
        app.cost_io_acc += app_ticks() - c0;
    }
}

/* -------------------------------------------------------------- public API */

void auvmpc_app_init(void)
{
    static const char *const tel_names[TEL_N] = {NULL, "TEL_ATT_HZ", "TEL_POS_HZ", "TEL_TGT_HZ", "TEL_ACT_HZ",
                                                 "TEL_MPC_HZ", "TEL_SYS_HZ", "TEL_LINK_HZ", NULL};
    static const char *const spi_names[6] = {"SPI_RADIUS", "SPI_OMEGA", "SPI_VZ", "SPI_CX", "SPI_CY", "SPI_Z0"};
    bool loaded;
    int k;
    memset(&app, 0, sizeof app);
    auvmpc_vehicle_default(&app.vehicle);
    app.idx_use_cur = auvmpc_params_find("MPC_USE_CUR");
    app.idx_traj_source = auvmpc_params_find("TRAJ_SOURCE");
    for (k = 0; k < 6; ++k) {
        app.idx_spi[k] = auvmpc_params_find(spi_names[k]);
    }
    app.idx_mis_speed = auvmpc_params_find("MIS_SPEED");
    app.idx_mis_acc = auvmpc_params_find("MIS_ACC_RAD");
    app.idx_fs_tmo = auvmpc_params_find("FS_NAV_TMO");
    app.idx_sysid = auvmpc_params_find("SYSID_THISMAV");
    for (k = 0; k < TEL_N; ++k) {
        app.idx_tel[k] = tel_names[k] != NULL ? auvmpc_params_find(tel_names[k]) : -1;
    }
    auvmpc_params_defaults(&app.params);
    app.sysid = (uint8_t)app_p(app.idx_sysid);
    loaded = app_store_load();
    if (loaded) {
        /* Every stored value must still pass its own check. */
        uint16_t i;
        for (i = 0; i < auvmpc_params_count(); ++i) {
            if (auvmpc_params_check(i, app.params.value[i], 0) != AUVMPC_PARAM_OK) {
                loaded = false;
            }
        }
    }
    if (!loaded) {
        auvmpc_params_defaults(&app.params);
        app.keyed = false;
        memset(&app.signing, 0, sizeof app.signing);
    }
    if (!app_apply_settings()) {
        auvmpc_params_defaults(&app.params);
        loaded = false;
        if (!app_apply_settings()) {
            app.ctl_ok = false;
        }
    }
    app_signing_apply();
    app_send_heartbeat();
    app_statustext(MAV_SEVERITY_INFO, loaded ? "auvmpc-fw up: stored parameters" : "auvmpc-fw up: defaults");
    if (!app.ctl_ok) {
        app_statustext(MAV_SEVERITY_CRITICAL, "controller init failed");
    }
}

void auvmpc_app_poll(void)
{
    uint64_t now;
    app_rx_poll();
    now = auvmpc_hal_time_us();
    app_failsafe_poll(now);
    app_mission_upload_poll(now);
    app_param_stream_poll();
    app_telemetry_poll(now);
}

void auvmpc_app_set_actuator_sink(auvmpc_app_actuator_fn fn, void *ctx)
{
    app.sink = fn;
    app.sink_ctx = ctx;
}

void auvmpc_app_set_esc_source(auvmpc_app_esc_fn fn, void *ctx)
{
    app.esc_fn = fn;
    app.esc_ctx = ctx;
}

void auvmpc_app_shutdown(void)
{
    app.armed = false;
    app.running = false;
    app_zero_tau();
    app_output();
    if (app.keyed) {
        app_store_save(); /* keep the signing clock: replays from before stay stale */
    }
    app_statustext(MAV_SEVERITY_NOTICE, "auvmpc-fw shutting down");
}
