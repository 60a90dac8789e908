/**
 * @file app_ctx.h
 * @brief The firmware application's shared context (private to firmware/app).
 *
 * The application is one static object, `app` (defined in app.c), made of
 * one part per module; each module owns its part (its header: the type, the
 * functions the other modules call, its init). A part is written only in its
 * owner's .c file (and by the writers named in brackets); the other modules
 * read it or call the owner. The table below is the one source of that rule:
 * tools/check_layers.py reads it and fails `make layer-check` (part of
 * `make test`) on an assignment, ++/--, memset/memcpy into app.<part> or a
 * non-const pointer taken to it in any other file (tools/layers.toml lists
 * the writes known today, to be moved to their owners).
 *
 *   app.sched  app_sched.h       scheduler: controller, schedule, tau and sink, failsafe
 *                                [app_thrusters.c: the scheduler's, the thrusters' health after each command]
 *   app.nav    app_nav.h         navigation: pose, velocity, control clock, told current
 *   app.modes  app_modes.h       modes: armed (and the armings counted), running source, hold,
 *                                guided, manual
 *   app.mis    app_mission.h     mission: items, upload, current item, origin
 *                                [app_store.c: restores items and origin at boot]
 *   app.par    app_param_link.h  parameter link: values in force, system id, a list in progress
 *                                [app_store.c: restores the values at boot]
 *   app.tel    app_telemetry.h   telemetry: stream rates and due times, ESC source, the standard
 *                                modes protocol's state (std_modes.h)
 *   app.sign   app_signing.h     signing: key, clock, incoming streams, locked after a lost storage
 *                                [app_store.c: restores key and clock at boot, sets the lock]
 *   app.store  app_store.h       storage: what start-up found, fault reminders
 *   app.cnt    (here)            link and protocol counters, every module counts
 *
 * app_command.h (commands) has no state of its own. Everything is single-threaded (a port calls the public API
 * of app.h only).
 */
#ifndef AUVMPC_APP_CTX_H
#define AUVMPC_APP_CTX_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "app.h"
#include "appmath.h"
#include "auvmpc/auvmpc.h"
#include "hal.h"
#include "mavlink_cfg.h"
#include "params.h"
#include "std_modes.h"
#include "trajectory.h"

#define APP_CHAN MAVLINK_COMM_0
#define APP_COMPID MAV_COMP_ID_AUTOPILOT1
#define APP_FW_VERSION ((AUVMPC_APP_VERSION_MAJOR << 24) | (AUVMPC_APP_VERSION_MINOR << 16)) /* 0.1.0 */
/* The ArduSub release whose MAVLink face the ArduSub profile presents, in
 * ArduPilot's encoding (major<<24 | minor<<16 | patch<<8 | FIRMWARE_VERSION_TYPE_OFFICIAL). */
#define APP_ARDUSUB_VERSION ((4u << 24) | (1u << 16) | (0u << 8) | 255u)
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
#define APP_MODE_STABILIZE 0u /* pilot: attitude held, sticks as velocities */
#define APP_MODE_ACRO 1u      /* pilot: as STABILIZE */
#define APP_MODE_ALT_HOLD 2u  /* pilot: depth and attitude held */
#define APP_MODE_SURFACE 9u   /* ascend to the surface, stay there */
#define APP_MODE_AUTO 3u     /* the uploaded mission */
#define APP_MODE_GUIDED 4u   /* a path to a target */
#define APP_MODE_CIRCLE 7u   /* the paper's spiral */
#define APP_MODE_POSHOLD 16u /* hold the pose */
#define APP_MODE_MANUAL 19u  /* MANUAL_CONTROL sticks as velocities */

/* Metres per 1e-7 degree of latitude (WGS-84 equatorial radius), the
 * flat-earth conversion between the local NED frame and global positions. */
#define APP_M_PER_E7 0.011131884502145034f
#define APP_HOME_HZ 0.2f

typedef char app_param_types_match[((int)AUVMPC_PARAM_TYPE_REAL32 == (int)MAV_PARAM_TYPE_REAL32 &&
                                     (int)AUVMPC_PARAM_TYPE_INT32 == (int)MAV_PARAM_TYPE_INT32 &&
                                     (int)AUVMPC_PARAM_TYPE_UINT8 == (int)MAV_PARAM_TYPE_UINT8) ? 1 : -1];

/* The link's and protocols' counters (AUVMPC_LINK_STATS, SYS_STATUS). */
typedef struct {
    uint32_t rx_frames, rx_bad_crc, rx_unknown_id, rx_bad_signature;
    uint32_t odometry_rejected, param_rejected, mission_rejected, command_rejected;
    uint32_t odometry_received, control_steps, tx_frames, tx_overflow;
} app_counters_t;

#include "app_text.h"
#include "app_command.h"
#include "app_mission.h"
#include "app_frames.h"
#include "app_modes.h"
#include "app_nav.h"
#include "app_param_link.h"
#include "app_param_enc.h"
#include "app_sched.h"
#include "app_signing.h"
#include "app_store.h"
#include "app_telemetry.h"

/* The application's context: every module's part. The small parts first:
 * their fields stay within the 4 KiB of a Thumb-2 load's offset from the
 * object's address; the controller and the mission's arrays last. */
typedef struct {
    app_nav_t nav;
    app_modes_t modes;
    app_tel_t tel;
    app_counters_t cnt;
    app_sched_t sched;
    app_param_link_t par;
    app_signing_t sign;
    app_store_t store;
    app_mission_t mis;
} app_t;

/** The application's one context object (app.c); zeroed by auvmpc_app_init. */
extern app_t app;

/** The flight mode in force (AUVMPC_MODE, ArduSub's numbers), from the
 * modes' part (app_modes.h owns it; others read it through here). O(1). */
static inline uint32_t app_mode(void)
{
    if (!app.modes.running) {
        return APP_MODE_POSHOLD;
    }
    switch (app.modes.running_source) {
    case APP_SRC_SPIRAL: return APP_MODE_CIRCLE;
    case APP_SRC_MISSION: return APP_MODE_AUTO;
    case APP_SRC_GUIDED: return APP_MODE_GUIDED;
    default: return app.modes.pilot_mode;
    }
}

/* The cost clock: the port's counter when it has one (hal.h), else the
 * microsecond HAL clock. Differences are taken modulo 2^32. */
#ifdef AUVMPC_HAL_COST_CLOCK_HZ
#define APP_COST_HZ ((uint32_t)(AUVMPC_HAL_COST_CLOCK_HZ))
/** The cost clock now (the port's cycle counter). */
static inline uint32_t app_ticks(void)
{
    return (uint32_t)auvmpc_hal_cost_ticks();
}
/** Stack used so far, bytes (the port's watermark). */
static inline uint32_t app_stack_used(void)
{
    return auvmpc_hal_stack_used();
}
#else
#define APP_COST_HZ 1000000u
/** The cost clock now (the HAL's microseconds). */
static inline uint32_t app_ticks(void)
{
    return (uint32_t)auvmpc_hal_time_us();
}
/** Stack used so far: not measured without the port's watermark (0). */
static inline uint32_t app_stack_used(void)
{
    return 0u;
}
#endif

/** Whether v is a number within [-lim, lim] (false for NaN). */
static inline bool app_finite_range(float v, float lim)
{
    return v == v && v >= -lim && v <= lim;
}

/** The value of the parameter at idx (0 for an index the table lacks, -1). */
static inline float app_p(int idx)
{
    return idx >= 0 ? app.par.params.value[idx] : 0.0f;
}

/** Whether the MAVLink face is ArduSub's (MAV_PROFILE 0, the default) rather than the generic one. O(1). */
static inline bool app_ardusub(void)
{
    return app_p(app.tel.idx_profile) == 0.0f;
}

/** The first mission item flown: 1 in the ArduSub face (item 0 is home,
 * ArduPilot's convention, which QGroundControl and Cockpit follow), else 0. O(1). */
static inline uint16_t app_mission_first(void)
{
    return app_ardusub() ? 1u : 0u;
}

/** Whether a message's target is this system (or all) and component (or all). */
static inline bool app_for_us(uint8_t target_system, uint8_t target_component)
{
    return (target_system == app.par.sysid || target_system == 0u) &&
           (target_component == APP_COMPID || target_component == MAV_COMP_ID_ALL);
}

#endif /* AUVMPC_APP_CTX_H */
