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
#include "guided_target.h"
#include "params.h"
#include "std_modes.h"
#include "trajectory.h"

#define APP_CHAN MAVLINK_COMM_0
#define APP_COMPID MAV_COMP_ID_AUTOPILOT1
#define APP_FW_VERSION ((AUVMPC_APP_VERSION_MAJOR << 24) | (AUVMPC_APP_VERSION_MINOR << 16)) /* 0.1.0 */
#define APP_RX_CHUNK 256u
#define APP_RX_CHUNKS_PER_POLL 8u
#define APP_PARAMS_PER_POLL 8u
#define APP_MISSION_RETRY_US 1500000u
#define APP_MISSION_RETRIES 5u
#define APP_STATUSTEXT_LEN 50u
/* Largest signing clock taken (SETUP_SIGNING, storage): 48 bits on the wire,
 * less 2^32 of room for the frames this firmware signs. */
#define APP_SIGN_TS_MAX ((((uint64_t)1u) << 48) - (((uint64_t)1u) << 32))

/* Sanity limits of a navigation message: beyond them ODOMETRY is dropped. */
#define APP_NAV_POS_MAX 1.0e5f
#define APP_NAV_VEL_MAX 20.0f
#define APP_NAV_RATE_MAX 10.0f
#define APP_MISSION_XY_MAX 1.0e5f
#define APP_MISSION_Z_MAX 1.0e4f

/* Flight modes (HEARTBEAT custom_mode, the dialect's AUVMPC_MODE): ArduSub's
 * numbers, which pymavlink and MAVProxy name for a MAV_TYPE_SUBMARINE. */
#define APP_MODE_AUTO 3u     /* the uploaded mission */
#define APP_MODE_GUIDED 4u   /* a path to a target */
#define APP_MODE_CIRCLE 7u   /* the paper's spiral */
#define APP_MODE_POSHOLD 16u /* hold the pose */
#define APP_MODE_MANUAL 19u  /* MANUAL_CONTROL sticks as velocities */

/* Reference sources of a running trajectory (app.running_source). */
#define APP_SRC_SPIRAL 0u
#define APP_SRC_MISSION 1u
#define APP_SRC_GUIDED 2u
#define APP_SRC_MANUAL 3u

/* Metres per 1e-7 degree of latitude (WGS-84 equatorial radius), the
 * flat-earth conversion between the local NED frame and global positions. */
#define APP_M_PER_E7 0.011131884502145034f
#define APP_HOME_HZ 0.2f

typedef char app_param_types_match[((int)AUVMPC_PARAM_TYPE_REAL32 == (int)MAV_PARAM_TYPE_REAL32 &&
                                     (int)AUVMPC_PARAM_TYPE_INT32 == (int)MAV_PARAM_TYPE_INT32 &&
                                     (int)AUVMPC_PARAM_TYPE_UINT8 == (int)MAV_PARAM_TYPE_UINT8) ? 1 : -1];

/* Telemetry streams with a rate parameter. */
enum { TEL_HB, TEL_ATT, TEL_POS, TEL_TGT, TEL_ACT, TEL_MPC, TEL_SYS, TEL_LINK, TEL_MISSION, TEL_HOME, TEL_N };

/* Storage image layout (little-endian on every supported target). */
#define APP_STORE_MAGIC 0x50564155u /* "AUVP" */
#define APP_STORE_VERSION 2u /* 1: parameters and key; 2: + origin and mission */

/* A mission item as the ground station sent it (read back unchanged). */
typedef struct {
    int32_t x, y;       /* local: m * 10^MIS_LOC_SCALE; global: degrees * 1e7 */
    float z;            /* local: m down; global: m up (AMSL or above home) */
    float radius;       /* param2: acceptance radius, 0: MIS_ACC_RAD */
    float yaw;          /* param4: heading to end with, rad; NaN: none */
    uint8_t frame;      /* MAV_FRAME_* */
} app_item_t;
#define APP_ITEM_BYTES 21u /* stored size of one item */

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
    int idx_use_cur, idx_traj_source, idx_spi[6], idx_mis_speed, idx_mis_acc, idx_mis_lim[6], idx_fs_tmo, idx_sysid;
    int idx_loc_scale, idx_max_dist, idx_guid_speed, idx_man_speed, idx_man_yawrate, idx_man_tmo;
    int idx_tel[TEL_N];
    float rate_override[TEL_N]; /* SET_MESSAGE_INTERVAL, Hz; < 0: the parameter's rate */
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
    uint64_t cur_clock_us; /* control clock (last ODOMETRY time) when the current was told */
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
    uint64_t sched_us;     /* grid time of the last control step on the control clock */
    uint64_t last_step_us; /* control clock of the last control step */
    auvmpc_output_t out;
    auvmpc_real_t tau[AUVMPC_NDOF];
    bool tau_enabled;
    auvmpc_real_t fs_tau[AUVMPC_NDOF]; /* tau held when the failsafe tripped */
    bool fs_tau_enabled;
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
    bool sink_called;        /* a thruster command went out once: zeros are repeated from then on */
    uint64_t sink_real_us;   /* HAL time of the last call of the sink */
    uint32_t sink_repeats;   /* calls of the sink not answering an ODOMETRY (zero repeats, failsafe) */
    auvmpc_app_esc_fn esc_fn; /* ESC_STATUS telemetry source (NULL: none) */
    void *esc_ctx;
    void *sink_ctx;
    /* mission */
    auvmpc_traj_waypoint_t mission[AUVMPC_TRAJ_WAYPOINTS_MAX];
    app_item_t mission_raw[AUVMPC_TRAJ_WAYPOINTS_MAX];
    uint16_t mission_count;
    uint16_t mission_current;
    app_item_t staging[AUVMPC_TRAJ_WAYPOINTS_MAX];
    /* global origin (= home, local 0 0 0) */
    bool origin_set;
    int32_t origin_lat, origin_lon, origin_alt_mm;
    float origin_lon_scale; /* cos(latitude) */
    /* guided and manual */
    auvmpc_traj_waypoint_t guided_wp;
    float guided_speed;
    bool guided_reached;
    float man_vel[4];              /* surge, sway, heave m/s, yaw rate rad/s */
    auvmpc_real_t man_pose[AUVMPC_NDOF]; /* the moving reference of MANUAL */
    uint64_t man_last_us;
    bool upload_active;
    uint16_t upload_count, upload_next;
    uint8_t upload_sys, upload_comp;
    uint64_t upload_last_us;
    unsigned upload_retries;
    auvmpc_ref_path_t path; /* the running mission's or guided target's reference (reference.h) */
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

static void app_mission_rebuild(void);
static float app_tel_hz(int k);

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

static bool app_finite_range(float v, float lim)
{
    return v == v && v >= -lim && v <= lim;
}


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

/* The flight mode in force (AUVMPC_MODE). */
static uint32_t app_mode(void)
{
    if (!app.running) {
        return APP_MODE_POSHOLD;
    }
    switch (app.running_source) {
    case APP_SRC_SPIRAL: return APP_MODE_CIRCLE;
    case APP_SRC_MISSION: return APP_MODE_AUTO;
    case APP_SRC_GUIDED: return APP_MODE_GUIDED;
    default: return APP_MODE_MANUAL;
    }
}

/* HEARTBEAT base_mode flags of a mode, as ArduPilot sets them for a generic
 * ground station: every mode is stabilised; manual takes pilot input; guided
 * and the trajectories follow set-points; AUTO_ENABLED while a trajectory
 * (mission or spiral) runs unpaused. */
static uint8_t app_base_mode(uint32_t mode)
{
    uint8_t base = (uint8_t)(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED);
    if (app.armed) {
        base |= MAV_MODE_FLAG_SAFETY_ARMED;
    }
    if (mode == APP_MODE_MANUAL) {
        base |= MAV_MODE_FLAG_MANUAL_INPUT_ENABLED;
    } else if (mode != APP_MODE_POSHOLD) {
        base |= MAV_MODE_FLAG_GUIDED_ENABLED;
    }
    if ((mode == APP_MODE_AUTO || mode == APP_MODE_CIRCLE) && !app.paused) {
        base |= MAV_MODE_FLAG_AUTO_ENABLED;
    }
    return base;
}

static void app_send_heartbeat(void)
{
    mavlink_message_t msg;
    const uint32_t custom = app_mode();
    const uint8_t base = app_base_mode(custom);
    uint8_t status;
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

/* Battery from the ESCs' reports: the mean bus voltage of the ESCs with fresh
 * data and the sum of their currents. false when none has fresh data. */
static bool app_battery(uint64_t now, float *volts, float *amps)
{
    uint8_t first;
    float vsum = 0.0f, isum = 0.0f;
    unsigned nv = 0u, fresh = 0u;
    if (app.esc_fn == NULL) {
        return false;
    }
    for (first = 0; first < 8u; first = (uint8_t)(first + 4u)) {
        int32_t rpm[4];
        float v[4], a[4];
        int k;
        if (app.esc_fn(app.esc_ctx, first, now, rpm, v, a) == 0u) {
            continue;
        }
        fresh++;
        for (k = 0; k < 4; ++k) {
            if (v[k] > 0.0f) {
                vsum += v[k];
                nv++;
            }
            isum += a[k];
        }
    }
    if (fresh == 0u || nv == 0u) {
        return false;
    }
    *volts = vsum / (float)nv;
    *amps = isum;
    return true;
}

static void app_send_sys_status(void)
{
    mavlink_message_t msg;
    float volts = 0.0f, amps = 0.0f;
    const bool batt = app_battery(auvmpc_hal_time_us(), &volts, &amps);
    const uint32_t sensors = MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_VISION_POSITION |
                             MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | (batt ? MAV_SYS_STATUS_SENSOR_BATTERY : 0u);
    const uint32_t health = ((app.nav_seen && !app.failsafe) ? sensors : MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS) |
                            (batt ? MAV_SYS_STATUS_SENSOR_BATTERY : 0u);
    const uint16_t mv = batt ? app_sat16((uint32_t)(volts * 1000.0f + 0.5f)) : UINT16_MAX;
    const int16_t ca = batt ? (int16_t)(amps * 100.0f > 32000.0f ? 32000.0f : amps * 100.0f) : (int16_t)-1;
    const float ts_us = (float)app.settings.ts * 1e6f;
    const uint32_t load = ts_us > 0.0f ? (uint32_t)((float)app.step_us * 1000.0f / ts_us) : 0u;
    const uint32_t errors = app.cnt.rx_bad_crc + app.cnt.rx_unknown_id + app.cnt.rx_bad_signature;
    mavlink_msg_sys_status_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, sensors, sensors, health,
                                     app_sat16(load), mv, ca, -1, 0, app_sat16(errors),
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
        unsigned j;
        if (app.esc_fn(app.esc_ctx, first, now, rpm, volts, amps) == 0u) {
            continue;
        }
        for (j = 0; j < 4u; ++j) { /* the source should not give NaN/Inf; if it does, 0 goes out */
            volts[j] = app_finite_range(volts[j], 3.0e38f) ? volts[j] : 0.0f;
            amps[j] = app_finite_range(amps[j], 3.0e38f) ? amps[j] : 0.0f;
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
        if (app.running && app.running_source == APP_SRC_MISSION) {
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
    /* What the firmware does: MAVLink 2, C-cast parameter values, missions in
     * MISSION_ITEM_INT, COMMAND_INT, SET_POSITION_TARGET_LOCAL_NED and
     * _GLOBAL_INT. (Not: FTP, fence, rally, float MISSION_ITEM, attitude
     * targets, terrain, flight termination.) */
    const uint64_t caps = MAV_PROTOCOL_CAPABILITY_MAVLINK2 | MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST |
                          MAV_PROTOCOL_CAPABILITY_MISSION_INT | MAV_PROTOCOL_CAPABILITY_COMMAND_INT |
                          MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED |
                          MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT;
    memset(custom, 0, sizeof custom);
    memset(uid2, 0, sizeof uid2);
    mavlink_msg_autopilot_version_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, caps, APP_FW_VERSION, 0, 0, 0,
                                            custom, custom, custom, 0, 0, 0, uid2);
    app_send(&msg);
}

static void app_send_protocol_version(void)
{
    mavlink_message_t msg;
    uint8_t hash[8];
    memset(hash, 0, sizeof hash); /* no git hashes on board */
    mavlink_msg_protocol_version_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, 200u, 200u, 200u, hash, hash);
    app_send(&msg);
}

static void app_send_battery_status(uint64_t now)
{
    mavlink_message_t msg;
    uint16_t cells[10];
    uint16_t ext[4];
    float volts, amps;
    int k;
    uint32_t mv;
    if (!app_battery(now, &volts, &amps)) {
        return;
    }
    for (k = 0; k < 10; ++k) {
        cells[k] = UINT16_MAX;
    }
    memset(ext, 0, sizeof ext);
    /* cells unknown: the whole battery in cell 0 (cell 1 takes what exceeds 65534 mV) */
    mv = (uint32_t)(volts * 1000.0f + 0.5f);
    cells[0] = mv > 65534u ? (uint16_t)65534u : (uint16_t)mv;
    if (mv > 65534u) {
        cells[1] = app_sat16(mv - 65534u);
    }
    mavlink_msg_battery_status_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, 0, MAV_BATTERY_FUNCTION_ALL,
                                         MAV_BATTERY_TYPE_UNKNOWN, INT16_MAX, cells,
                                         (int16_t)(amps * 100.0f > 32000.0f ? 32000.0f : amps * 100.0f), -1, -1,
                                         -1, 0, MAV_BATTERY_CHARGE_STATE_UNDEFINED, ext, 0, 0);
    app_send(&msg);
}

/* Local NED metres to global degrees * 1e7 around the origin (flat earth). */
static void app_local_to_global(float north, float east, int32_t *lat, int32_t *lon)
{
    *lat = app.origin_lat + (int32_t)(north / APP_M_PER_E7);
    *lon = app.origin_lon + (int32_t)(east / (APP_M_PER_E7 * app.origin_lon_scale));
}

static void app_global_to_local(int32_t lat, int32_t lon, float *north, float *east)
{
    *north = (float)((int64_t)lat - (int64_t)app.origin_lat) * APP_M_PER_E7;
    *east = (float)((int64_t)lon - (int64_t)app.origin_lon) * APP_M_PER_E7 * app.origin_lon_scale;
}

static void app_send_global_position(void)
{
    mavlink_message_t msg;
    float v[3];
    int32_t lat, lon;
    float hdg;
    if (!app.origin_set) {
        return;
    }
    app_body_to_ned(app.eta, app.nu, v);
    app_local_to_global((float)app.eta[0], (float)app.eta[1], &lat, &lon);
    hdg = (float)app.eta[4] * 5729.578f;
    while (hdg < 0.0f) {
        hdg += 36000.0f;
    }
    while (hdg >= 36000.0f) {
        hdg -= 36000.0f;
    }
    mavlink_msg_global_position_int_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, app_time_boot_ms(), lat, lon,
                                              app.origin_alt_mm - (int32_t)((float)app.eta[2] * 1000.0f),
                                              -(int32_t)((float)app.eta[2] * 1000.0f), (int16_t)(v[0] * 100.0f),
                                              (int16_t)(v[1] * 100.0f), (int16_t)(v[2] * 100.0f), (uint16_t)hdg);
    app_send(&msg);
}

static void app_send_origin(void)
{
    mavlink_message_t msg;
    if (!app.origin_set) {
        return;
    }
    mavlink_msg_gps_global_origin_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, app.origin_lat, app.origin_lon,
                                            app.origin_alt_mm, app.clock_us);
    app_send(&msg);
}

/* HOME_POSITION: home is the origin (local 0 0 0), level, heading north. */
static void app_send_home(void)
{
    mavlink_message_t msg;
    const float q[4] = {1.0f, 0.0f, 0.0f, 0.0f};
    if (!app.origin_set) {
        return;
    }
    mavlink_msg_home_position_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, app.origin_lat, app.origin_lon,
                                        app.origin_alt_mm, 0.0f, 0.0f, 0.0f, q, 0.0f, 0.0f, 0.0f, app.clock_us);
    app_send(&msg);
}

/* ----------------------------------------------------------- status texts */

/* A STATUSTEXT assembled from pieces and numbers, without stdio. */
typedef struct {
    char buf[APP_STATUSTEXT_LEN + 1];
    size_t n;
} app_text_t;

static void app_text_s(app_text_t *t, const char *s)
{
    const char *c = s;
    while (*c != '\0' && t->n < APP_STATUSTEXT_LEN) { /* bounded by the text's room */
        t->buf[t->n++] = *c++;
    }
    t->buf[t->n] = '\0';
}

static void app_text_u(app_text_t *t, uint32_t v)
{
    char d[11];
    int k = 0;
    do {
        d[k++] = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v != 0u && k < 10);
    while (k > 0 && t->n < APP_STATUSTEXT_LEN) {
        t->buf[t->n++] = d[--k];
    }
    t->buf[t->n] = '\0';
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
 * float, keyed u8, key[32], sign timestamp u64, then (version 2) origin set
 * u8, lat i32, lon i32, alt mm i32, mission count u16, count items of
 * (frame u8, x i32, y i32, z f32, radius f32), and a crc16 over all before it.
 * A version 1 image (no origin, no mission) still loads. */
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
    {
        const uint8_t oset = app.origin_set ? 1u : 0u;
        uint16_t k;
        off = app_put(img, off, &oset, 1);
        off = app_put(img, off, &app.origin_lat, 4);
        off = app_put(img, off, &app.origin_lon, 4);
        off = app_put(img, off, &app.origin_alt_mm, 4);
        off = app_put(img, off, &app.mission_count, 2);
        for (k = 0; k < app.mission_count; ++k) {
            const app_item_t *it = &app.mission_raw[k];
            off = app_put(img, off, &it->frame, 1);
            off = app_put(img, off, &it->x, 4);
            off = app_put(img, off, &it->y, 4);
            off = app_put(img, off, &it->z, 4);
            off = app_put(img, off, &it->radius, 4);
            off = app_put(img, off, &it->yaw, 4);
        }
    }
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
    if (version == 2u) {
        uint16_t nm = 0;
        if (len < need + 15u) {
            return false;
        }
        memcpy(&nm, img + need - 2u + 13u, 2);
        if (nm > AUVMPC_TRAJ_WAYPOINTS_MAX) {
            return false;
        }
        need += 15u + APP_ITEM_BYTES * nm;
    }
    if (magic != APP_STORE_MAGIC || (version != 1u && version != APP_STORE_VERSION) ||
        count != auvmpc_params_count() || sig != auvmpc_params_signature() || len != need) {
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
    off += 8u;
    app.keyed = keyed != 0u;
    if (version == 2u) {
        uint8_t oset;
        uint16_t k, nm;
        memcpy(&oset, img + off, 1);
        memcpy(&app.origin_lat, img + off + 1u, 4);
        memcpy(&app.origin_lon, img + off + 5u, 4);
        memcpy(&app.origin_alt_mm, img + off + 9u, 4);
        memcpy(&nm, img + off + 13u, 2);
        off += 15u;
        app.origin_set = oset != 0u;
        for (k = 0; k < nm; ++k) {
            app_item_t *it = &app.mission_raw[k];
            memcpy(&it->frame, img + off, 1);
            memcpy(&it->x, img + off + 1u, 4);
            memcpy(&it->y, img + off + 5u, 4);
            memcpy(&it->z, img + off + 9u, 4);
            memcpy(&it->radius, img + off + 13u, 4);
            memcpy(&it->yaw, img + off + 17u, 4);
            off += APP_ITEM_BYTES;
        }
        app.mission_count = nm;
    }
    if (app.signing.timestamp > APP_SIGN_TS_MAX) {
        /* An image written before timestamps were checked: keep the key,
         * restart the signing clock rather than lock every sender out. */
        app.signing.timestamp = 0;
    }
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
    float value;
    const auvmpc_param_def_t *def;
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
    /* By name, whatever param_type says (MAVProxy sends REAL32 for every
     * parameter of a non-PX4 autopilot): the value is C-cast (the encoding
     * AUTOPILOT_VERSION announces), converted to the parameter's own type and
     * checked against its range. A REAL32 value for an integer parameter is
     * rounded to the nearest integer, as ArduPilot does; a fractional value
     * sent as an integer type is refused. */
    value = r.param_value;
    def = auvmpc_params_def((uint16_t)idx);
    if (def->type != AUVMPC_PARAM_TYPE_REAL32 && r.param_type == MAV_PARAM_TYPE_REAL32 && value == value &&
        value > -2.0e9f && value < 2.0e9f) {
        value = (float)(int32_t)(value + (value >= 0.0f ? 0.5f : -0.5f));
    }
    res = auvmpc_params_check((uint16_t)idx, value, 0u);
    if (res == AUVMPC_PARAM_OK) {
        const float old = app.params.value[idx];
        app.params.value[idx] = value;
        if (!app_apply_settings()) {
            app.params.value[idx] = old;
            res = AUVMPC_PARAM_INCONSISTENT;
        }
    }
    if (res != AUVMPC_PARAM_OK) {
        app.cnt.param_rejected++;
        app_statustext3(MAV_SEVERITY_WARNING, id, ": refused, ", auvmpc_param_result_str(res));
    } else {
        if (idx == app.idx_loc_scale) {
            app_mission_rebuild(); /* local items are read with the new scale */
        }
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
    if (app.running && app.running_source == APP_SRC_MISSION) {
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
        app_store_save();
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

static bool app_frame_global(uint8_t frame)
{
    return frame == MAV_FRAME_GLOBAL || frame == MAV_FRAME_GLOBAL_INT || frame == MAV_FRAME_GLOBAL_RELATIVE_ALT ||
           frame == MAV_FRAME_GLOBAL_RELATIVE_ALT_INT;
}

/* An item (or a guided target) in the local NED frame. Local frames: x, y in
 * m * 10^MIS_LOC_SCALE, z m down. Global frames (needs the origin): x, y in
 * degrees * 1e7, z m up above mean sea level (GLOBAL, GLOBAL_INT) or above
 * home (the RELATIVE_ALT frames); depth is its negative.
 * @return MAV_MISSION_ACCEPTED, or the error of MISSION_ACK. */
static uint8_t app_item_to_local(const app_item_t *it, auvmpc_traj_waypoint_t *w)
{
    static const float scale[8] = {1.0f, 1e-1f, 1e-2f, 1e-3f, 1e-4f, 1e-5f, 1e-6f, 1e-7f};
    float x, y, z;
    if (it->frame == MAV_FRAME_LOCAL_NED) {
        int e = (int)app_p(app.idx_loc_scale);
        e = e < 0 ? 0 : (e > 7 ? 7 : e);
        x = (float)it->x * scale[e];
        y = (float)it->y * scale[e];
        z = it->z;
    } else if (app_frame_global(it->frame)) {
        if (!app.origin_set) {
            return MAV_MISSION_UNSUPPORTED_FRAME;
        }
        if (it->x < -900000000 || it->x > 900000000) {
            return MAV_MISSION_INVALID_PARAM5_X;
        }
        if (it->y < -1800000000 || it->y > 1800000000) {
            return MAV_MISSION_INVALID_PARAM6_Y;
        }
        app_global_to_local(it->x, it->y, &x, &y);
        z = (it->frame == MAV_FRAME_GLOBAL || it->frame == MAV_FRAME_GLOBAL_INT)
                ? -(it->z - (float)app.origin_alt_mm * 1e-3f)
                : -it->z;
    } else {
        return MAV_MISSION_UNSUPPORTED_FRAME;
    }
    if (!(x >= -APP_MISSION_XY_MAX && x <= APP_MISSION_XY_MAX)) {
        return MAV_MISSION_INVALID_PARAM5_X;
    }
    if (!(y >= -APP_MISSION_XY_MAX && y <= APP_MISSION_XY_MAX)) {
        return MAV_MISSION_INVALID_PARAM6_Y;
    }
    if (!(z >= -APP_MISSION_Z_MAX && z <= APP_MISSION_Z_MAX)) {
        return MAV_MISSION_INVALID_PARAM7;
    }
    if (!(it->radius >= 0.0f && it->radius <= 1000.0f)) {
        return MAV_MISSION_INVALID_PARAM2;
    }
    if (it->yaw == it->yaw && !(it->yaw >= -7.0f && it->yaw <= 7.0f)) {
        return MAV_MISSION_INVALID_PARAM4; /* yaw: NaN (none) or an angle */
    }
    w->x = (auvmpc_real_t)x;
    w->y = (auvmpc_real_t)y;
    w->z = (auvmpc_real_t)z;
    w->accept_radius = (auvmpc_real_t)it->radius;
    w->yaw = (auvmpc_real_t)it->yaw;
    return MAV_MISSION_ACCEPTED;
}

/* Distance of a local point from home (the local origin), m. */
static float app_home_dist(const auvmpc_traj_waypoint_t *w)
{
    return (float)APP_SQRT(w->x * w->x + w->y * w->y + w->z * w->z);
}

/* STATUSTEXT "<what> <n>: <d> m > MIS_MAX_DIST <lim>" (d: from home) when beyond the limit. */
static bool app_within_limit(const auvmpc_traj_waypoint_t *w, const char *what, int n)
{
    const float d = app_home_dist(w);
    const float lim = app_p(app.idx_max_dist);
    app_text_t t = {{0}, 0u};
    if (d <= lim) {
        return true;
    }
    app_text_s(&t, what);
    if (n >= 0) {
        app_text_s(&t, " ");
        app_text_u(&t, (uint32_t)n);
    }
    app_text_s(&t, ": ");
    app_text_u(&t, (uint32_t)(d + 0.5f));
    app_text_s(&t, " m > MIS_MAX_DIST ");
    app_text_u(&t, (uint32_t)(lim + 0.5f));
    app_statustext(MAV_SEVERITY_WARNING, t.buf);
    return false;
}

/* The local waypoints of the stored items again (the origin or MIS_LOC_SCALE
 * changed); an item that no longer converts ends the mission there. */
static void app_mission_rebuild(void)
{
    uint16_t k;
    for (k = 0; k < app.mission_count; ++k) {
        if (app_item_to_local(&app.mission_raw[k], &app.mission[k]) != MAV_MISSION_ACCEPTED) {
            app_statustext(MAV_SEVERITY_WARNING, "mission: item no longer valid, mission cut there");
            app.mission_count = k;
            break;
        }
    }
    if (app.mission_current > app.mission_count) {
        app.mission_current = app.mission_count;
    }
}

static void app_guided_go(const auvmpc_traj_waypoint_t *target, float speed);

/* MISSION_ITEM_INT with current = 2: a GUIDED target (MAVProxy's `guided`,
 * ArduPilot's convention); answered with MISSION_ACK. */
static void app_on_guided_item(const mavlink_message_t *m, const mavlink_mission_item_int_t *it)
{
    app_item_t raw;
    auvmpc_traj_waypoint_t w;
    uint8_t res;
    raw.x = it->x;
    raw.y = it->y;
    raw.z = it->z;
    raw.radius = 0.0f;
    raw.yaw = (float)NAN; /* the heading of the way there */
    raw.frame = it->frame;
    res = app_item_to_local(&raw, &w);
    if (res == MAV_MISSION_ACCEPTED && !app_within_limit(&w, "guided target", -1)) {
        res = MAV_MISSION_INVALID;
    }
    if (res == MAV_MISSION_ACCEPTED && (!app.armed || app_mode() != APP_MODE_GUIDED)) {
        app_statustext(MAV_SEVERITY_WARNING, "guided target refused: not armed in GUIDED");
        res = MAV_MISSION_DENIED;
    }
    if (res != MAV_MISSION_ACCEPTED) {
        app.cnt.mission_rejected++;
    } else {
        app_guided_go(&w, app_p(app.idx_guid_speed));
    }
    app_mission_ack(m->sysid, m->compid, res);
}

static void app_on_mission_item_int(const mavlink_message_t *m)
{
    mavlink_mission_item_int_t it;
    app_item_t raw;
    auvmpc_traj_waypoint_t w;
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
    if (it.current == 2u && it.command == MAV_CMD_NAV_WAYPOINT) {
        app_on_guided_item(m, &it);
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
    raw.x = it.x;
    raw.y = it.y;
    raw.z = it.z;
    raw.radius = it.param2;
    raw.yaw = it.param4;
    raw.frame = it.frame;
    res = it.command == MAV_CMD_NAV_WAYPOINT ? app_item_to_local(&raw, &w) : MAV_MISSION_UNSUPPORTED;
    if (res == MAV_MISSION_UNSUPPORTED_FRAME && app_frame_global(it.frame)) {
        app_statustext(MAV_SEVERITY_WARNING, "mission: global item needs an origin (SET_GPS_GLOBAL_ORIGIN)");
    }
    if (res == MAV_MISSION_ACCEPTED && !app_within_limit(&w, "mission item", (int)it.seq)) {
        res = MAV_MISSION_INVALID;
    }
    if (res != MAV_MISSION_ACCEPTED) {
        app.cnt.mission_rejected++;
        app.upload_active = false;
        app_mission_ack(m->sysid, m->compid, res);
        app_statustext(MAV_SEVERITY_WARNING, "mission upload refused: bad item");
        return;
    }
    app.staging[it.seq] = raw;
    app.upload_next++;
    app.upload_retries = 0;
    if (app.upload_next < app.upload_count) {
        app_mission_request();
        return;
    }
    app_mission_stop_if_running();
    memcpy(app.mission_raw, app.staging, sizeof(app.staging[0]) * app.upload_count);
    app.mission_count = app.upload_count;
    app_mission_rebuild();
    app.mission_current = 0;
    app.upload_active = false;
    app_store_save();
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
    const app_item_t *w = &app.mission_raw[seq]; /* as it was sent */
    mavlink_msg_mission_item_int_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, sys, comp, seq, w->frame,
                                           MAV_CMD_NAV_WAYPOINT, seq == app.mission_current ? 1u : 0u, 1u, 0.0f,
                                           w->radius, 0.0f, w->yaw, w->x, w->y, w->z, MAV_MISSION_TYPE_MISSION);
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
    if (app.upload_active && r.mission_type == MAV_MISSION_TYPE_MISSION) {
        /* Someone is uploading: no read-back of a mission in flux (as ArduPilot). */
        app.cnt.mission_rejected++;
        app_mission_ack(m->sysid, m->compid, MAV_MISSION_DENIED);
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
        app_store_save();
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

static void app_spiral(auvmpc_ref_spiral_t *s)
{
    s->radius = (auvmpc_real_t)app_p(app.idx_spi[0]);
    s->omega = (auvmpc_real_t)app_p(app.idx_spi[1]);
    s->vz = (auvmpc_real_t)app_p(app.idx_spi[2]);
    s->cx = (auvmpc_real_t)app_p(app.idx_spi[3]);
    s->cy = (auvmpc_real_t)app_p(app.idx_spi[4]);
    s->z0 = (auvmpc_real_t)app_p(app.idx_spi[5]);
}

/* Trajectory time at control clock t_us, seconds. */
static auvmpc_real_t app_traj_time(uint64_t t_us)
{
    const uint64_t at = app.paused ? app.pause_us : t_us;
    return at > app.traj_t0_us ? (auvmpc_real_t)(at - app.traj_t0_us) * AUVMPC_R(1e-6) : AUVMPC_R(0.0);
}

/* MANUAL: the moving reference dt seconds ahead: the sticks' velocities
 * (surge and sway along the reference's heading, heave, yaw rate) carried
 * on from man_pose, level. */
static void app_manual_sample(auvmpc_real_t dt, auvmpc_real_t eta[AUVMPC_NDOF])
{
    const auvmpc_real_t psi = app.man_pose[4];
    const auvmpc_real_t c = APP_COS(psi), sn = APP_SIN(psi);
    const auvmpc_real_t u = (auvmpc_real_t)app.man_vel[0], v = (auvmpc_real_t)app.man_vel[1];
    eta[0] = app.man_pose[0] + (c * u - sn * v) * dt;
    eta[1] = app.man_pose[1] + (sn * u + c * v) * dt;
    eta[2] = app.man_pose[2] + (auvmpc_real_t)app.man_vel[2] * dt;
    eta[3] = AUVMPC_R(0.0);
    eta[4] = psi + (auvmpc_real_t)app.man_vel[3] * dt;
}

/* MANUAL: advance man_pose by one step, on a leash of 2 s of full-stick
 * travel from the vehicle (a vehicle that cannot follow is not run away from). */
static void app_manual_advance(auvmpc_real_t ts)
{
    auvmpc_real_t next[AUVMPC_NDOF];
    auvmpc_real_t d[3], dist, leash;
    int k;
    app_manual_sample(ts, next);
    leash = (auvmpc_real_t)(2.0f * app_p(app.idx_man_speed));
    for (k = 0; k < 3; ++k) {
        d[k] = next[k] - app.eta[k];
    }
    dist = APP_SQRT(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (dist > leash && dist > AUVMPC_R(0.0)) {
        for (k = 0; k < 3; ++k) {
            next[k] = app.eta[k] + d[k] * leash / dist;
        }
    }
    next[4] = app.eta[4] + auvmpc_wrap_pi(next[4] - app.eta[4]);
    memcpy(app.man_pose, next, sizeof next);
}

/* The reference of this control step (reference.h): the pose now and the
 * horizon. The spiral and paths (mission, guided) come from the core's
 * reference module; MANUAL's moving pose from the sticks. */
static void app_build_reference(void)
{
    const int np = app.settings.outer.np < AUVMPC_NP_MAX ? app.settings.outer.np : AUVMPC_NP_MAX;
    const auvmpc_real_t dt = app.paused ? AUVMPC_R(0.0) : app.settings.ts;
    int k;
    if (app.running && app.running_source == APP_SRC_SPIRAL) {
        auvmpc_ref_spiral_t s;
        app_spiral(&s);
        auvmpc_ref_spiral_horizon(&s, app_traj_time(app.clock_us), dt, np, app.eta[4], app.ref_now, app.eta_ref);
    } else if (app.running && app.running_source == APP_SRC_MANUAL) {
        auvmpc_real_t prev_psi;
        if (!app.paused) {
            app_manual_advance(app.settings.ts);
        }
        app_manual_sample(AUVMPC_R(0.0), app.ref_now);
        prev_psi = app.eta[4] + auvmpc_wrap_pi(app.ref_now[4] - app.eta[4]);
        app.ref_now[4] = prev_psi;
        for (k = 0; k < np; ++k) {
            auvmpc_real_t *row = &app.eta_ref[k * AUVMPC_NDOF];
            app_manual_sample(dt * (auvmpc_real_t)(k + 1), row);
            row[4] = prev_psi + auvmpc_wrap_pi(row[4] - prev_psi);
            prev_psi = row[4];
        }
    } else if (app.running) {
        auvmpc_ref_path_update(&app.path, dt, app.eta, np, app.ref_now, app.eta_ref);
    } else {
        /* holding: every row the hold pose, yaw within pi of the vehicle's */
        memcpy(app.ref_now, app.hold, sizeof app.hold);
        app.ref_now[4] = app.eta[4] + auvmpc_wrap_pi(app.hold[4] - app.eta[4]);
        for (k = 0; k < np; ++k) {
            memcpy(&app.eta_ref[k * AUVMPC_NDOF], app.ref_now, sizeof app.ref_now);
        }
    }
}

/* The path limits from the MIS_* parameters. */
static void app_path_limits(auvmpc_ref_limits_t *l)
{
    l->speed = (auvmpc_real_t)app_p(app.idx_mis_speed);
    l->accel = (auvmpc_real_t)app_p(app.idx_mis_lim[0]);
    l->jerk = (auvmpc_real_t)app_p(app.idx_mis_lim[1]);
    l->yaw_rate = (auvmpc_real_t)app_p(app.idx_mis_lim[2]);
    l->pitch_rate = (auvmpc_real_t)app_p(app.idx_mis_lim[3]);
    l->blend = (auvmpc_real_t)app_p(app.idx_mis_lim[4]);
    l->leash = (auvmpc_real_t)app_p(app.idx_mis_lim[5]);
}

static void app_mission_progress(void)
{
    const auvmpc_traj_waypoint_t *w;
    auvmpc_real_t dx, dy, dz, rad;
    mavlink_message_t msg;
    if (app.running && app.running_source == APP_SRC_GUIDED && !app.guided_reached) {
        const auvmpc_real_t gx = app.eta[0] - app.guided_wp.x, gy = app.eta[1] - app.guided_wp.y;
        const auvmpc_real_t gz = app.eta[2] - app.guided_wp.z;
        const auvmpc_real_t grad = (auvmpc_real_t)app_p(app.idx_mis_acc);
        if (gx * gx + gy * gy + gz * gz <= grad * grad) {
            app.guided_reached = true;
            app_statustext(MAV_SEVERITY_INFO, "guided: target reached");
        }
    }
    if (!app.running || app.running_source != APP_SRC_MISSION || app.mission_current >= app.mission_count) {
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
        app.sink_called = true;
        app.sink_real_us = auvmpc_hal_time_us();
    }
}

/* Disarmed, in failsafe or without a controller the thrusters get zero; once
 * a command has gone out, zero is sent again whenever none has gone out for
 * one command period (MPC_TS) on the HAL clock, so that an ESC that missed
 * one still hears zero. Never while armed and navigating: in lockstep every
 * command then answers an ODOMETRY. */
static void app_zero_repeat_poll(uint64_t now)
{
    const uint64_t period = (uint64_t)((float)app.settings.ts * 1e6f + 0.5f);
    if (app.sink == NULL || !app.sink_called || (app.armed && !app.failsafe && app.ctl_ok) ||
        now - app.sink_real_us < period) {
        return;
    }
    memset(app.tau, 0, sizeof app.tau);
    app.tau_enabled = false;
    app.sink_repeats++;
    app_output();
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
    /* Freshness on the control clock (lockstep: the ODOMETRY time), never the HAL clock. */
    app.current_used = app_p(app.idx_use_cur) != 0.0f && app.cur_seen && app.clock_us >= app.cur_clock_us &&
                       app.clock_us - app.cur_clock_us <= (uint64_t)(app_p(app.idx_fs_tmo) * 1e6f);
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

static void app_on_odometry(const mavlink_message_t *m)
{
    mavlink_odometry_t o;
    float qn, qw, qx, qy, qz, s;
    int i;
    bool ok;
    bool stepped = false;
    uint64_t nav_gap;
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
    /* How far the navigation clock moved since the last accepted ODOMETRY (UINT64_MAX: back). */
    nav_gap = o.time_usec >= app.clock_us ? o.time_usec - app.clock_us : UINT64_MAX;
    if (app.have_step && o.time_usec < app.last_step_us) {
        /* Back to before the last control step: the simulation restarted,
         * restart the schedule on the new clock. (A message older than the
         * last one but not than the last step is taken without a step, so
         * that a clock alternating backwards cannot step every other time.) */
        app.have_step = false;
        /* A trajectory started later on the old clock starts now on the new one. */
        if (app.running && !app.paused && app.traj_t0_us > o.time_usec) {
            app.traj_t0_us = o.time_usec;
        }
        if (app.cur_seen && app.cur_clock_us > o.time_usec) {
            app.cur_clock_us = o.time_usec; /* a current told on the old clock is kept on the new one */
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
        /* The failsafe trips on the HAL clock. When the navigation clock lost
         * nothing (it moved on by at most FS_NAV_TMO: a stalled simulator, not
         * a navigation loss) the controller and the held tau go on as if no
         * failsafe had been, so that a live lockstep run gets the same
         * commands; otherwise the controller state is reset. */
        if (app.ctl_ok && nav_gap > (uint64_t)(app_p(app.idx_fs_tmo) * 1e6f)) {
            (void)auvmpc_controller_reset(&app.ctl, NULL, NULL);
        } else if (app.fs_tau_enabled && app.armed) {
            memcpy(app.tau, app.fs_tau, sizeof app.tau);
            app.tau_enabled = true;
        }
        app_statustext(MAV_SEVERITY_NOTICE, "navigation recovered");
    }
    {
        const uint64_t ts_us = (uint64_t)((float)app.settings.ts * 1e6f + 0.5f);
        /* Due when Ts has elapsed since the last step's grid time; the grid is
         * kept when on time and re-anchored after a gap. Differences only:
         * no sum can wrap near 2^64. */
        if (!app.have_step || app.clock_us - app.sched_us >= ts_us) {
            app.sched_us = (app.have_step && app.clock_us - app.sched_us < 2u * ts_us) ? app.sched_us + ts_us
                                                                                        : app.clock_us;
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
        if (app_tel_hz(TEL_MPC) > 0.0f &&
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
    app.cur_clock_us = app.clock_us;
}

static void app_failsafe_poll(uint64_t now)
{
    const uint64_t tmo = (uint64_t)(app_p(app.idx_fs_tmo) * 1e6f);
    if (!app.nav_seen || app.failsafe || now - app.nav_real_us <= tmo) {
        return;
    }
    app.failsafe = true;
    memcpy(app.fs_tau, app.tau, sizeof app.fs_tau); /* what was held, for a recovery that loses nothing */
    app.fs_tau_enabled = app.tau_enabled;
    app_zero_tau();
    app.sink_repeats++;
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
            app.fs_tau_enabled = false;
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

/* Start the trajectory of a source from the pose now. */
static void app_start_source(uint8_t src)
{
    app.running_source = src;
    app.traj_t0_us = app.clock_us;
    app.paused = false;
    app.running = true;
}

static uint8_t app_start_trajectory(uint8_t src)
{
    if (!app.armed) {
        app_statustext(MAV_SEVERITY_WARNING, "start refused: disarmed");
        return MAV_RESULT_TEMPORARILY_REJECTED;
    }
    if (src == APP_SRC_MISSION && app.mission_count == 0u) {
        app_statustext(MAV_SEVERITY_WARNING, "start refused: no mission");
        return MAV_RESULT_DENIED;
    }
    if (src == APP_SRC_MISSION) {
        /* the path from the pose now through the mission (reference.h) */
        auvmpc_ref_limits_t lim;
        auvmpc_err_t err;
        app_path_limits(&lim);
        err = auvmpc_traj_mission_start(&app.path, &lim, app.eta, app.mission, (int)app.mission_count);
        if (err != AUVMPC_OK) {
            app_statustext3(MAV_SEVERITY_WARNING, "start refused: mission path: ", auvmpc_err_str(err), "");
            return MAV_RESULT_DENIED;
        }
    }
    app_start_source(src);
    app.mission_current = 0;
    app_statustext(MAV_SEVERITY_INFO,
                   src == APP_SRC_SPIRAL ? "trajectory started: spiral" : "trajectory started: mission");
    if (src == APP_SRC_MISSION) {
        app_send_mission_current();
    }
    return MAV_RESULT_ACCEPTED;
}

static uint8_t app_cmd_start(void)
{
    return app_start_trajectory((uint8_t)app_p(app.idx_traj_source) == 1u ? APP_SRC_MISSION : APP_SRC_SPIRAL);
}

/* Hold the pose where the vehicle is (POSHOLD). */
static void app_hold_here(void)
{
    app.running = false;
    app.paused = false;
    memcpy(app.hold, app.eta, sizeof app.hold);
    app.hold[3] = AUVMPC_R(0.0);
}

/* GUIDED: a path from the pose now to target at speed (m/s; <= 0: GUID_SPEED). */
static void app_guided_go(const auvmpc_traj_waypoint_t *target, float speed)
{
    auvmpc_ref_limits_t lim;
    auvmpc_real_t to[3];
    auvmpc_err_t err;
    app.guided_wp = *target;
    app.guided_wp.accept_radius = AUVMPC_R(0.0);
    app.guided_speed = speed > 0.0f ? (speed > 5.0f ? 5.0f : speed) : app_p(app.idx_guid_speed);
    app.guided_reached = false;
    /* The core's path to one point (reference.h), at the guided speed with
     * the mission's other limits; the heading of the way there (NaN) unless
     * the target is where the vehicle is, where it keeps its heading. */
    app_path_limits(&lim);
    lim.speed = (auvmpc_real_t)app.guided_speed;
    to[0] = target->x;
    to[1] = target->y;
    to[2] = target->z;
    err = auvmpc_traj_goto(&app.path, &lim, app.eta, to,
                           target->yaw == target->yaw ? target->yaw : (auvmpc_real_t)NAN);
    if (err != AUVMPC_OK) {
        app_statustext3(MAV_SEVERITY_WARNING, "guided: no path to the target: ", auvmpc_err_str(err),
                        "; holding");
        app.running_source = APP_SRC_GUIDED;
        app_hold_here();
        return;
    }
    app_start_source(APP_SRC_GUIDED);
}

static const char *app_mode_name(uint32_t mode)
{
    switch (mode) {
    case APP_MODE_AUTO: return "AUTO";
    case APP_MODE_GUIDED: return "GUIDED";
    case APP_MODE_CIRCLE: return "CIRCLE";
    case APP_MODE_POSHOLD: return "POSHOLD";
    case APP_MODE_MANUAL: return "MANUAL";
    default: return "?";
    }
}

/* Switch to a mode (SET_MODE, DO_SET_MODE). Every mode but POSHOLD needs the
 * vehicle armed; AUTO needs a mission. Asking for the mode in force keeps it
 * as it is (a mission is not restarted). */
static uint8_t app_set_mode(uint32_t mode)
{
    app_text_t t = {{0}, 0u};
    uint8_t res = MAV_RESULT_ACCEPTED;
    if (mode == app_mode()) {
        return MAV_RESULT_ACCEPTED;
    }
    if (mode != APP_MODE_POSHOLD && mode != APP_MODE_AUTO && mode != APP_MODE_GUIDED && mode != APP_MODE_CIRCLE &&
        mode != APP_MODE_MANUAL) {
        app_text_s(&t, "mode ");
        app_text_u(&t, mode);
        app_text_s(&t, " refused: not a mode of this vehicle");
        app_statustext(MAV_SEVERITY_WARNING, t.buf);
        return MAV_RESULT_DENIED;
    }
    if (mode != APP_MODE_POSHOLD && !app.armed) {
        app_text_s(&t, "mode ");
        app_text_s(&t, app_mode_name(mode));
        app_text_s(&t, " refused: disarmed");
        app_statustext(MAV_SEVERITY_WARNING, t.buf);
        return MAV_RESULT_TEMPORARILY_REJECTED;
    }
    switch (mode) {
    case APP_MODE_POSHOLD:
        app_hold_here();
        break;
    case APP_MODE_AUTO:
        res = app_start_trajectory(APP_SRC_MISSION);
        break;
    case APP_MODE_CIRCLE:
        res = app_start_trajectory(APP_SRC_SPIRAL);
        break;
    case APP_MODE_GUIDED: {
        auvmpc_traj_waypoint_t here;
        here.x = app.eta[0];
        here.y = app.eta[1];
        here.z = app.eta[2];
        here.accept_radius = AUVMPC_R(0.0);
        here.yaw = app.eta[4];
        app_guided_go(&here, 0.0f);
        app.guided_reached = true; /* nothing to reach yet */
        break;
    }
    default: /* MANUAL */
        memcpy(app.man_pose, app.eta, sizeof app.man_pose);
        app.man_pose[3] = AUVMPC_R(0.0);
        memset(app.man_vel, 0, sizeof app.man_vel);
        app.man_last_us = auvmpc_hal_time_us();
        app_start_source(APP_SRC_MANUAL);
        break;
    }
    if (res == MAV_RESULT_ACCEPTED) {
        app_text_s(&t, "mode ");
        app_text_s(&t, app_mode_name(mode));
        app_statustext(MAV_SEVERITY_INFO, t.buf);
        app.tel_next[TEL_HB] = 0u; /* the new mode's HEARTBEAT right after the acknowledgement */
    }
    return res;
}

/* A mode from base_mode flags alone (a ground station without our custom
 * modes): auto -> AUTO, guided -> GUIDED, manual input -> MANUAL, else POSHOLD. */
static uint32_t app_mode_of_base(uint8_t base)
{
    if (base & MAV_MODE_FLAG_AUTO_ENABLED) return APP_MODE_AUTO;
    if (base & MAV_MODE_FLAG_GUIDED_ENABLED) return APP_MODE_GUIDED;
    if (base & MAV_MODE_FLAG_MANUAL_INPUT_ENABLED) return APP_MODE_MANUAL;
    return APP_MODE_POSHOLD;
}

static uint8_t app_cmd_set_mode(float base, float custom)
{
    const uint8_t b = (base >= 0.0f && base < 256.0f) ? (uint8_t)base : 0u;
    if (b & MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) {
        return (custom >= 0.0f && custom < 1e6f) ? app_set_mode((uint32_t)custom) : MAV_RESULT_DENIED;
    }
    return app_set_mode(app_mode_of_base(b));
}

/* DO_REPOSITION: GUIDED to a global position. lat/lon degrees * 1e7
 * (INT32_MAX: keep the vehicle's), alt m up in frame (NaN: keep the depth). */
static uint8_t app_cmd_reposition(float speed, float flags, int32_t lat, int32_t lon, float alt, uint8_t frame)
{
    app_item_t raw;
    auvmpc_traj_waypoint_t w;
    const bool change_mode = ((uint32_t)(flags >= 0.0f && flags < 256.0f ? flags : 0.0f) &
                              (uint32_t)MAV_DO_REPOSITION_FLAGS_CHANGE_MODE) != 0u;
    if (!app.origin_set) {
        app_statustext(MAV_SEVERITY_WARNING, "reposition refused: no origin (SET_GPS_GLOBAL_ORIGIN)");
        return MAV_RESULT_DENIED;
    }
    if (!app_frame_global(frame)) {
        return MAV_RESULT_DENIED;
    }
    if (!app.armed) {
        app_statustext(MAV_SEVERITY_WARNING, "reposition refused: disarmed");
        return MAV_RESULT_TEMPORARILY_REJECTED;
    }
    if (app_mode() != APP_MODE_GUIDED && !change_mode) {
        app_statustext(MAV_SEVERITY_WARNING, "reposition refused: not in GUIDED");
        return MAV_RESULT_DENIED;
    }
    {
        int32_t la, lo;
        app_local_to_global((float)app.eta[0], (float)app.eta[1], &la, &lo);
        raw.x = lat == INT32_MAX ? la : lat;
        raw.y = lon == INT32_MAX ? lo : lon;
    }
    raw.frame = frame;
    raw.z = alt == alt ? alt
                       : ((frame == MAV_FRAME_GLOBAL || frame == MAV_FRAME_GLOBAL_INT)
                              ? (float)app.origin_alt_mm * 1e-3f - (float)app.eta[2]
                              : -(float)app.eta[2]);
    raw.radius = 0.0f;
    raw.yaw = (float)NAN;
    if (app_item_to_local(&raw, &w) != MAV_MISSION_ACCEPTED) {
        return MAV_RESULT_DENIED;
    }
    if (!app_within_limit(&w, "reposition", -1)) {
        return MAV_RESULT_DENIED;
    }
    app_guided_go(&w, speed);
    app_statustext(MAV_SEVERITY_INFO, "guided: going to the reposition target");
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

/* CURRENT_MODE of the mode in force (std_modes.h). */
static void app_send_current_mode(void)
{
    mavlink_current_mode_t c;
    mavlink_message_t msg;
    auvmpc_std_modes_current(app_mode(), &c);
    mavlink_msg_current_mode_encode_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, &c);
    app_send(&msg);
}

/* Message id -> telemetry stream (SET_MESSAGE_INTERVAL); -1: none. Messages
 * that share a stream share its rate. */
static int app_stream_of(uint32_t id)
{
    switch (id) {
    case MAVLINK_MSG_ID_HEARTBEAT:
    case MAVLINK_MSG_ID_CURRENT_MODE: return TEL_HB; /* std_modes.h */
    case MAVLINK_MSG_ID_ATTITUDE: return TEL_ATT;
    case MAVLINK_MSG_ID_LOCAL_POSITION_NED:
    case MAVLINK_MSG_ID_GLOBAL_POSITION_INT: return TEL_POS;
    case MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: return TEL_TGT;
    case MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS:
    case MAVLINK_MSG_ID_AUVMPC_ESC_STATUS: return TEL_ACT;
    case MAVLINK_MSG_ID_AUVMPC_MPC_STATUS: return TEL_MPC;
    case MAVLINK_MSG_ID_SYS_STATUS:
    case MAVLINK_MSG_ID_BATTERY_STATUS: return TEL_SYS;
    case MAVLINK_MSG_ID_AUVMPC_LINK_STATS: return TEL_LINK;
    case MAVLINK_MSG_ID_MISSION_CURRENT: return TEL_MISSION;
    case MAVLINK_MSG_ID_HOME_POSITION:
    case MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: return TEL_HOME;
    default: return -1;
    }
}

/* The rate of a stream now, Hz (0: off). */
static float app_tel_hz(int k)
{
    if (app.rate_override[k] >= 0.0f) {
        return app.rate_override[k];
    }
    if (k == TEL_HB) return 1.0f;
    if (k == TEL_MISSION) return app.mission_count > 0u ? 1.0f : 0.0f;
    if (k == TEL_HOME) return app.origin_set ? APP_HOME_HZ : 0.0f;
    return app_p(app.idx_tel[k]);
}

/* SET_MESSAGE_INTERVAL: interval us (-1 off, 0 the default), at most 50 Hz. */
static uint8_t app_cmd_message_interval(float id, float interval)
{
    const int k = (id >= 0.0f && id < 16777216.0f) ? app_stream_of((uint32_t)id) : -1;
    if (k < 0 || interval != interval) {
        return MAV_RESULT_DENIED;
    }
    if (interval == 0.0f) {
        app.rate_override[k] = -1.0f;
    } else if (interval < 0.0f) {
        app.rate_override[k] = 0.0f;
    } else {
        const float hz = 1e6f / interval;
        app.rate_override[k] = hz > 50.0f ? 50.0f : hz;
    }
    app.tel_next[k] = 0u;
    return MAV_RESULT_ACCEPTED;
}

static void app_send_message_interval(float id)
{
    mavlink_message_t msg;
    const uint32_t mid = (id >= 0.0f && id < 16777216.0f) ? (uint32_t)id : 0u;
    const int k = app_stream_of(mid);
    float hz;
    int32_t us;
    if (k < 0) {
        us = 0; /* not available */
    } else {
        hz = app_tel_hz(k);
        us = hz > 0.0f ? (int32_t)(1e6f / hz) : -1;
    }
    mavlink_msg_message_interval_pack_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, (uint16_t)mid, us);
    app_send(&msg);
}

/* What REQUEST_MESSAGE can have. */
static bool app_can_send(uint32_t id)
{
    switch (id) {
    case MAVLINK_MSG_ID_AUTOPILOT_VERSION:
    case MAVLINK_MSG_ID_PROTOCOL_VERSION:
    case MAVLINK_MSG_ID_HEARTBEAT:
    case MAVLINK_MSG_ID_SYS_STATUS:
    case MAVLINK_MSG_ID_MISSION_CURRENT:
    case MAVLINK_MSG_ID_AUVMPC_LINK_STATS:
    case MAVLINK_MSG_ID_AUVMPC_MPC_STATUS:
    case MAVLINK_MSG_ID_CURRENT_MODE:
        return true;
    case MAVLINK_MSG_ID_ATTITUDE:
    case MAVLINK_MSG_ID_LOCAL_POSITION_NED:
        return app.nav_seen;
    case MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
        return app.nav_seen && app.origin_set;
    case MAVLINK_MSG_ID_HOME_POSITION:
    case MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN:
        return app.origin_set;
    case MAVLINK_MSG_ID_BATTERY_STATUS: {
        float v, a;
        return app_battery(auvmpc_hal_time_us(), &v, &a);
    }
    default:
        return false;
    }
}

static void app_send_by_id(uint32_t id)
{
    switch (id) {
    case MAVLINK_MSG_ID_AUTOPILOT_VERSION: app_send_autopilot_version(); break;
    case MAVLINK_MSG_ID_PROTOCOL_VERSION: app_send_protocol_version(); break;
    case MAVLINK_MSG_ID_HEARTBEAT: app_send_heartbeat(); break;
    case MAVLINK_MSG_ID_SYS_STATUS: app_send_sys_status(); break;
    case MAVLINK_MSG_ID_MISSION_CURRENT: app_send_mission_current(); break;
    case MAVLINK_MSG_ID_AUVMPC_LINK_STATS: app_send_link_stats(); break;
    case MAVLINK_MSG_ID_AUVMPC_MPC_STATUS: app_send_mpc_status(); break;
    case MAVLINK_MSG_ID_ATTITUDE: app_send_attitude(); break;
    case MAVLINK_MSG_ID_LOCAL_POSITION_NED: app_send_local_position(); break;
    case MAVLINK_MSG_ID_GLOBAL_POSITION_INT: app_send_global_position(); break;
    case MAVLINK_MSG_ID_HOME_POSITION: app_send_home(); break;
    case MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: app_send_origin(); break;
    case MAVLINK_MSG_ID_BATTERY_STATUS: app_send_battery_status(auvmpc_hal_time_us()); break;
    case MAVLINK_MSG_ID_CURRENT_MODE: app_send_current_mode(); break;
    default: break;
    }
}

/* One command, from COMMAND_LONG (p[4], p[5] floats; x, y unused) or
 * COMMAND_INT (x, y the integers of params 5 and 6, frame given). */
static void app_command(const mavlink_message_t *m, uint16_t command, const float p[7], int32_t x, int32_t y,
                        uint8_t frame, bool is_int)
{
    uint8_t res;
    uint32_t reply = UINT32_MAX;
    bool interval_reply = false;
    switch (command) {
    case MAV_CMD_COMPONENT_ARM_DISARM:
        res = app_cmd_arm(p[0]);
        break;
    case MAV_CMD_MISSION_START:
        res = app_cmd_start();
        break;
    case MAV_CMD_DO_PAUSE_CONTINUE:
        res = app_cmd_pause(p[0]);
        break;
    case MAV_CMD_DO_SET_MODE:
        res = app_cmd_set_mode(p[0], p[1]);
        break;
    case MAV_CMD_DO_SET_STANDARD_MODE: { /* std_modes.h */
        const uint32_t custom = auvmpc_std_modes_custom_of(p[0]);
        res = custom != 0u ? app_set_mode(custom) : MAV_RESULT_FAILED;
        break;
    }
    case MAV_CMD_DO_REPOSITION:
        if (is_int) {
            res = app_cmd_reposition(p[0], p[1], x, y, p[6], frame);
        } else {
            /* COMMAND_LONG: degrees as floats, altitude above mean sea level */
            res = app_cmd_reposition(p[0], p[1], p[4] == p[4] ? (int32_t)(p[4] * 1e7f) : INT32_MAX,
                                     p[5] == p[5] ? (int32_t)(p[5] * 1e7f) : INT32_MAX, p[6], MAV_FRAME_GLOBAL);
        }
        break;
    case MAV_CMD_SET_MESSAGE_INTERVAL:
        res = app_cmd_message_interval(p[0], p[1]);
        break;
    case MAV_CMD_GET_MESSAGE_INTERVAL:
        res = MAV_RESULT_ACCEPTED;
        interval_reply = true;
        break;
    case MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
        reply = MAVLINK_MSG_ID_AUTOPILOT_VERSION;
        res = MAV_RESULT_ACCEPTED;
        break;
    case MAV_CMD_REQUEST_PROTOCOL_VERSION:
        reply = MAVLINK_MSG_ID_PROTOCOL_VERSION;
        res = MAV_RESULT_ACCEPTED;
        break;
    case MAV_CMD_GET_HOME_POSITION:
        reply = MAVLINK_MSG_ID_HOME_POSITION;
        res = app.origin_set ? MAV_RESULT_ACCEPTED : MAV_RESULT_DENIED;
        break;
    case MAV_CMD_REQUEST_MESSAGE:
        reply = p[0] >= 0.0f && p[0] < 16777216.0f ? (uint32_t)p[0] : UINT32_MAX;
        res = app_can_send(reply) ? MAV_RESULT_ACCEPTED : auvmpc_std_modes_request(reply, p[1]);
        break;
    default:
        res = MAV_RESULT_UNSUPPORTED;
        break;
    }
    app_ack(m, command, res);
    /* The requested message follows its acknowledgement. */
    if (res == MAV_RESULT_ACCEPTED) {
        if (interval_reply) {
            app_send_message_interval(p[0]);
        } else if (reply != UINT32_MAX) {
            app_send_by_id(reply);
        }
    }
    {
        mavlink_available_modes_t am; /* std_modes.h: the AVAILABLE_MODES asked for (at most its 5) */
        mavlink_message_t msg;
        while (auvmpc_std_modes_next(&am)) {
            mavlink_msg_available_modes_encode_chan(app.sysid, APP_COMPID, APP_CHAN, &msg, &am);
            app_send(&msg);
        }
    }
}

static void app_on_command_long(const mavlink_message_t *m)
{
    mavlink_command_long_t c;
    float p[7];
    mavlink_msg_command_long_decode(m, &c);
    if (!app_for_us(c.target_system, c.target_component)) {
        return;
    }
    p[0] = c.param1;
    p[1] = c.param2;
    p[2] = c.param3;
    p[3] = c.param4;
    p[4] = c.param5;
    p[5] = c.param6;
    p[6] = c.param7;
    app_command(m, c.command, p, 0, 0, MAV_FRAME_GLOBAL, false);
}

static void app_on_command_int(const mavlink_message_t *m)
{
    mavlink_command_int_t c;
    float p[7];
    mavlink_msg_command_int_decode(m, &c);
    if (!app_for_us(c.target_system, c.target_component)) {
        return;
    }
    p[0] = c.param1;
    p[1] = c.param2;
    p[2] = c.param3;
    p[3] = c.param4;
    p[4] = (float)c.x;
    p[5] = (float)c.y;
    p[6] = c.z;
    app_command(m, c.command, p, c.x, c.y, c.frame, true);
}

/* SET_MODE: acknowledged with COMMAND_ACK of command 11, as ArduPilot does. */
static void app_on_set_mode(const mavlink_message_t *m)
{
    mavlink_set_mode_t r;
    mavlink_msg_set_mode_decode(m, &r);
    if (r.target_system != app.sysid && r.target_system != 0u) {
        return;
    }
    app_ack(m, MAVLINK_MSG_ID_SET_MODE, app_cmd_set_mode((float)r.base_mode, (float)r.custom_mode));
}

/* SET_POSITION_TARGET_LOCAL_NED and _GLOBAL_INT: a GUIDED target, decoded
 * and checked by guided_target.h (position given; the yaw the heading to end
 * with unless ignored). Local frames: LOCAL_NED (absolute), LOCAL_OFFSET_NED
 * (from the vehicle, NED axes), BODY_NED and BODY_OFFSET_NED (from the
 * vehicle, x forward along its heading, yaw relative to it: ArduPilot's and
 * MAVProxy's `position` convention). Global frames as mission items (the
 * origin; altitude AMSL or above home). */
static void app_on_set_position_target(const mavlink_message_t *m)
{
    mavlink_set_position_target_local_ned_t r; /* or _GLOBAL_INT: the same layout (guided_target.h) */
    auvmpc_traj_waypoint_t w;
    const bool global = m->msgid == MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT;
    const char *why = auvmpc_guided_target_decode(m, APP_MISSION_XY_MAX, APP_MISSION_Z_MAX, &r);
    if (!app_for_us(r.target_system, r.target_component == 0u ? APP_COMPID : r.target_component)) {
        return;
    }
    if (why == NULL && (!app.armed || app_mode() != APP_MODE_GUIDED)) {
        why = "not armed in GUIDED";
    }
    if (why == NULL && global) {
        app_item_t raw;
        memcpy(&raw.x, &r.x, sizeof raw.x); /* lat_int */
        memcpy(&raw.y, &r.y, sizeof raw.y); /* lon_int */
        raw.z = r.z;
        raw.radius = 0.0f;
        raw.yaw = r.yaw;
        raw.frame = r.coordinate_frame;
        if (app_item_to_local(&raw, &w) != MAV_MISSION_ACCEPTED) {
            why = app.origin_set ? "bad position" : "no origin (SET_GPS_GLOBAL_ORIGIN)";
        }
    } else if (why == NULL) {
        const auvmpc_real_t c = APP_COS(app.eta[4]), sn = APP_SIN(app.eta[4]);
        const bool body = r.coordinate_frame == MAV_FRAME_BODY_NED || r.coordinate_frame == MAV_FRAME_BODY_OFFSET_NED;
        const bool offset = r.coordinate_frame != MAV_FRAME_LOCAL_NED;
        w.x = (offset ? app.eta[0] : AUVMPC_R(0.0)) +
              (body ? c * (auvmpc_real_t)r.x - sn * (auvmpc_real_t)r.y : (auvmpc_real_t)r.x);
        w.y = (offset ? app.eta[1] : AUVMPC_R(0.0)) +
              (body ? sn * (auvmpc_real_t)r.x + c * (auvmpc_real_t)r.y : (auvmpc_real_t)r.y);
        w.z = (offset ? app.eta[2] : AUVMPC_R(0.0)) + (auvmpc_real_t)r.z;
        w.yaw = (auvmpc_real_t)r.yaw + (body ? app.eta[4] : AUVMPC_R(0.0)); /* NaN stays NaN */
    }
    if (why != NULL) {
        app.cnt.command_rejected++;
        app_statustext3(MAV_SEVERITY_WARNING, "position target refused: ", why, "");
        return;
    }
    w.accept_radius = AUVMPC_R(0.0);
    if (!app_within_limit(&w, "position target", -1)) {
        app.cnt.command_rejected++;
        return;
    }
    app_guided_go(&w, 0.0f);
}

/* MANUAL_CONTROL in MANUAL: x forward, y right, z up (thrust convention),
 * r clockwise, each -1000..1000 (INT16_MAX: axis unused) -> surge, sway,
 * heave at MAN_SPEED and yaw rate at MAN_YAWRATE at full stick. */
static void app_on_manual_control(const mavlink_message_t *m)
{
    mavlink_manual_control_t r;
    int16_t v[4];
    int k;
    float spd, yr;
    mavlink_msg_manual_control_decode(m, &r);
    if (r.target != app.sysid && r.target != 0u) {
        return;
    }
    if (app_mode() != APP_MODE_MANUAL) {
        return;
    }
    v[0] = r.x;
    v[1] = r.y;
    v[2] = r.z;
    v[3] = r.r;
    spd = app_p(app.idx_man_speed);
    yr = app_p(app.idx_man_yawrate);
    for (k = 0; k < 4; ++k) {
        float a = v[k] == INT16_MAX ? 0.0f : (float)v[k] / 1000.0f;
        a = a > 1.0f ? 1.0f : (a < -1.0f ? -1.0f : a);
        app.man_vel[k] = a * (k == 3 ? yr : spd);
    }
    app.man_vel[2] = -app.man_vel[2]; /* z up -> heave down positive */
    app.man_last_us = auvmpc_hal_time_us();
}

/* MANUAL: sticks quiet for MAN_TMO -> POSHOLD. */
static void app_manual_poll(uint64_t now)
{
    if (app_mode() != APP_MODE_MANUAL) {
        return;
    }
    if (now - app.man_last_us > (uint64_t)(app_p(app.idx_man_tmo) * 1e6f)) {
        app_hold_here();
        app_statustext(MAV_SEVERITY_WARNING, "manual: no MANUAL_CONTROL, holding (POSHOLD)");
        app_send_heartbeat();
    }
}

/* SET_GPS_GLOBAL_ORIGIN: the origin of the local frame (= home), stored. */
static void app_origin_apply(void)
{
    const auvmpc_real_t lat = (auvmpc_real_t)((float)app.origin_lat * 1e-7f * 0.017453292f);
    app.origin_lon_scale = (float)APP_COS(lat);
    if (app.origin_lon_scale < 0.01f) {
        app.origin_lon_scale = 0.01f;
    }
}

static void app_on_set_origin(const mavlink_message_t *m)
{
    mavlink_set_gps_global_origin_t r;
    mavlink_msg_set_gps_global_origin_decode(m, &r);
    if (r.target_system != app.sysid && r.target_system != 0u) {
        return;
    }
    if (r.latitude < -900000000 || r.latitude > 900000000 || r.longitude < -1800000000 ||
        r.longitude > 1800000000 || r.altitude < -1000000 || r.altitude > 10000000) {
        app.cnt.command_rejected++;
        app_statustext(MAV_SEVERITY_WARNING, "origin refused: out of range");
        return;
    }
    app.origin_set = true;
    app.origin_lat = r.latitude;
    app.origin_lon = r.longitude;
    app.origin_alt_mm = r.altitude;
    app_origin_apply();
    app_mission_rebuild();
    app_store_save();
    app_statustext(MAV_SEVERITY_INFO, "origin set (home)");
    app_send_origin();
    app_send_home();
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
    if (s.initial_timestamp > APP_SIGN_TS_MAX) {
        /* Signed frames carry 48 bits of timestamp: a clock beyond them would
         * make every later frame stale (a lock-out only erasing the storage
         * would end). Refused, nothing changes. */
        app.cnt.command_rejected++;
        app_statustext(MAV_SEVERITY_WARNING, "signing refused: timestamp beyond 48 bits");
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
    case MAVLINK_MSG_ID_SET_MODE:
        app_on_set_mode(m);
        break;
    case MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED:
    case MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT: /* guided_target.h */
        app_on_set_position_target(m);
        break;
    case MAVLINK_MSG_ID_MANUAL_CONTROL:
        app_on_manual_control(m);
        break;
    case MAVLINK_MSG_ID_SET_GPS_GLOBAL_ORIGIN:
        app_on_set_origin(m);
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
    int k;
    uint32_t c0;
    for (k = 0; k < TEL_N; ++k) {
        const float hz = app_tel_hz(k);
        if (hz <= 0.0f || now < app.tel_next[k]) {
            continue;
        }
        if (auvmpc_hal_write_space(AUVMPC_HAL_STREAM_MAVLINK) < MAVLINK_MAX_PACKET_LEN) {
            return;
        }
        {
            /* A rate below 1e-6 Hz is taken as 1e-6 Hz (the cast stays in range). */
            const float period_us = 1e6f / hz;
            app.tel_next[k] = now + (period_us < 1e12f ? (uint64_t)period_us : (uint64_t)1000000000000u);
        }
        c0 = app_ticks();
        switch (k) {
        case TEL_HB:
            app_send_heartbeat();
            app_send_current_mode(); /* std_modes.h */
            break;
        case TEL_ATT: if (app.nav_seen) app_send_attitude(); break;
        case TEL_POS:
            if (app.nav_seen) {
                app_send_local_position();
                app_send_global_position();
            }
            break;
        case TEL_TGT: if (app.nav_seen) app_send_target(); break;
        case TEL_ACT: app_send_actuators(); app_send_esc_status(now); break;
        case TEL_MPC: app_send_mpc_status(); break;
        case TEL_SYS:
            app_send_sys_status();
            app_send_battery_status(now);
            break;
        case TEL_HOME:
            app_send_home();
            app_send_origin();
            break;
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
                                                 "TEL_MPC_HZ", "TEL_SYS_HZ", "TEL_LINK_HZ", NULL, NULL};
    static const char *const spi_names[6] = {"SPI_RADIUS", "SPI_OMEGA", "SPI_VZ", "SPI_CX", "SPI_CY", "SPI_Z0"};
    static const char *const mis_names[6] = {"MIS_ACCEL", "MIS_JERK", "MIS_YAWRATE", "MIS_PITCHRATE", "MIS_BLEND",
                                             "MIS_LEASH"};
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
    for (k = 0; k < 6; ++k) {
        app.idx_mis_lim[k] = auvmpc_params_find(mis_names[k]);
    }
    app.idx_fs_tmo = auvmpc_params_find("FS_NAV_TMO");
    app.idx_sysid = auvmpc_params_find("SYSID_THISMAV");
    app.idx_loc_scale = auvmpc_params_find("MIS_LOC_SCALE");
    app.idx_max_dist = auvmpc_params_find("MIS_MAX_DIST");
    app.idx_guid_speed = auvmpc_params_find("GUID_SPEED");
    app.idx_man_speed = auvmpc_params_find("MAN_SPEED");
    app.idx_man_yawrate = auvmpc_params_find("MAN_YAWRATE");
    app.idx_man_tmo = auvmpc_params_find("MAN_TMO");
    for (k = 0; k < TEL_N; ++k) {
        app.idx_tel[k] = tel_names[k] != NULL ? auvmpc_params_find(tel_names[k]) : -1;
        app.rate_override[k] = -1.0f;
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
        app.origin_set = false;
        app.mission_count = 0;
    }
    if (!app_apply_settings()) {
        auvmpc_params_defaults(&app.params);
        loaded = false;
        if (!app_apply_settings()) {
            app.ctl_ok = false;
        }
    }
    app_signing_apply();
    app_origin_apply();
    app_mission_rebuild();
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
    app_zero_repeat_poll(now);
    app_mission_upload_poll(now);
    app_manual_poll(now);
    app_param_stream_poll();
    if (auvmpc_std_modes_changed(app_mode())) {
        app.tel_next[TEL_HB] = 0u; /* HEARTBEAT and CURRENT_MODE on every change (std_modes.h) */
    }
    app_telemetry_poll(now);
}

void auvmpc_app_link_restart(void)
{
    /* A frame cut off by the old peer must not swallow the new peer's first one. */
    mavlink_reset_channel_status(APP_CHAN);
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

float auvmpc_app_param(const char *name)
{
    const int idx = auvmpc_params_find(name);
    if (idx < 0) {
        const uint32_t quiet_nan = 0x7FC00000u;
        float v;
        memcpy(&v, &quiet_nan, sizeof v);
        return v;
    }
    return app.params.value[idx];
}

void auvmpc_app_shutdown(void)
{
    app.armed = false;
    app.running = false;
    app_zero_tau();
    app.sink_repeats++;
    app_output();
    if (app.keyed) {
        app_store_save(); /* keep the signing clock: replays from before stay stale */
    }
    app_statustext(MAV_SEVERITY_NOTICE, "auvmpc-fw shutting down");
}
