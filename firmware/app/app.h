/**
 * @file app.h
 * @brief The auvmpc firmware application: MAVLink 2 endpoint, parameters,
 *        missions, commands, signing, navigation failsafe and the scheduler
 *        that runs the double closed-loop MPC at Ts on the ODOMETRY clock.
 *
 * The application is one static object (no heap): a port calls
 * auvmpc_app_init() once, then auvmpc_app_poll() as often as it can (at least
 * every few milliseconds), and provides hal.h. Everything is single-threaded.
 *
 * Clocks: the control clock is ODOMETRY's time_usec (lockstep with a
 * simulator): the control schedule and the freshness of a told current follow
 * it. Telemetry rates, the navigation failsafe (FS_NAV_TMO), the repeat of
 * zero commands and protocol timeouts run on auvmpc_hal_time_us(); none of
 * them changes a command answering an ODOMETRY of a run that is alive
 * (docs/protocol.md, "Clocks").
 */
#ifndef AUVMPC_APP_H
#define AUVMPC_APP_H

#include <stdint.h>
#include <stdbool.h>

#include "auvmpc/config.h"

/**
 * Where the thruster command goes: called after every accepted ODOMETRY with
 * the tau in force (zero-order hold between control steps); with zero when
 * the navigation failsafe trips, and again with zero whenever no command has
 * gone out for one command period (MPC_TS, HAL clock) while disarmed, in
 * failsafe or without a controller (never while armed and navigating). The DroneCAN link (allocation
 * tau -> 8 thrusters, one uavcan.equipment.esc.RawCommand per call) plugs in
 * here.
 * @param ctx        the pointer given to auvmpc_app_set_actuator_sink.
 * @param tau        forces and moments [X Y Z M N]; all zero when !enabled.
 * @param enabled    armed, navigation fresh and the step succeeded.
 * @param time_usec  control clock (ODOMETRY time_usec) of the command.
 */
typedef void (*auvmpc_app_actuator_fn)(void *ctx, const auvmpc_real_t tau[AUVMPC_NDOF], bool enabled,
                                       uint64_t time_usec);

/**
 * Initialise the application: load parameters and the signing key from
 * storage (defaults when the image is missing or from another parameter
 * table), initialise the controller, send a boot STATUSTEXT.
 * Precondition: the HAL is up. Cost: O(parameters). Memory: static only.
 */
void auvmpc_app_init(void);

/**
 * Do all pending work without waiting: parse received bytes (bounded per
 * call), answer protocol messages, run a control step when an ODOMETRY made Ts
 * elapse, send due telemetry, check the failsafe and protocol timeouts.
 * Cost: at most one controller step per ODOMETRY; bounded loops only.
 */
void auvmpc_app_poll(void);

/**
 * The port's MAVLink byte stream has a new peer (a TCP client replaced the
 * old one): drop the part of a frame the old peer left in the parser, so
 * that the new peer's first frame is taken. Signing state and counters are
 * kept. O(1).
 */
void auvmpc_app_link_restart(void);

/**
 * Register the thruster sink (NULL: none; the default). O(1).
 */
void auvmpc_app_set_actuator_sink(auvmpc_app_actuator_fn fn, void *ctx);

/**
 * Where ESC telemetry comes from: fills rpm, bus voltage and current of ESCs
 * first..first+3 (zeros for those without fresh data) and returns how many
 * of them have fresh data (0: nothing is sent for this group).
 * @param ctx     the pointer given to auvmpc_app_set_esc_source.
 * @param first   0 or 4.
 * @param now_us  auvmpc_hal_time_us() (staleness).
 */
typedef unsigned (*auvmpc_app_esc_fn)(const void *ctx, uint8_t first, uint64_t now_us, int32_t rpm[4],
                                      float voltage[4], float current[4]);

/**
 * Register the ESC telemetry source (NULL: none; the default). With one, each
 * ACTUATOR_OUTPUT_STATUS (TEL_ACT_HZ) is followed by the dialect's
 * AUVMPC_ESC_STATUS with index 0 and 4 for the groups that have fresh data. O(1).
 */
void auvmpc_app_set_esc_source(auvmpc_app_esc_fn fn, void *ctx);

/**
 * The thruster link's word on its thrusters (docs/thrusters.md, "Failed
 * thrusters"): version (in: the last one seen; out: the current one, which
 * changes with every change of health; false when they are equal), the failed
 * thrusters as a bit mask (bit i: thruster i + 1), whether the remaining set
 * cannot fly (the link stopped them), and what the remaining set produces
 * along each axis alone. Returns false when it has nothing (no link).
 */
typedef bool (*auvmpc_app_health_fn)(const void *ctx, uint32_t *version, uint8_t *failed, bool *safe,
                                     float tau_min[5], float tau_max[5]);

/**
 * Register the thruster-health source (NULL: none; the default). With one,
 * after each thruster command the application asks it; on a change it says
 * so (STATUSTEXT) and shrinks the MPC's inner input bounds to what the
 * remaining thrusters produce (never beyond the parameters'). O(1).
 */
void auvmpc_app_set_health_source(auvmpc_app_health_fn fn, void *ctx);

/**
 * The operator's word on one thruster (MAV_CMD_AUVMPC_THRUSTER_HEALTH), to
 * the thruster link: idx 0-based (0..7, checked by the application), failed
 * true to take it out of the allocation, false to put it back. The link's
 * health source then reports the change at the next thruster command.
 * Returns false when the link cannot take it (not initialised).
 */
typedef bool (*auvmpc_app_thruster_word_fn)(void *ctx, unsigned idx, bool failed);

/**
 * Register the sink of the operator's thruster word (NULL: none, the default;
 * the command is then DENIED). The DroneCAN link's is
 * auvmpc_can_link_thruster_word (can_link.h). O(1).
 */
void auvmpc_app_set_thruster_word_sink(auvmpc_app_thruster_word_fn fn, void *ctx);

/**
 * The measured roll (rad) and roll rate (rad/s) of a control step's ODOMETRY,
 * to the thruster link: its allocation's roll row latches its demand from
 * them with the step's tau (roll_alloc.h).
 */
typedef void (*auvmpc_app_roll_fn)(void *ctx, float phi, float p);

/**
 * Register the sink of the roll at each control step (NULL: none, the
 * default). The DroneCAN link's is auvmpc_can_link_roll (can_link.h). O(1).
 */
void auvmpc_app_set_roll_sink(auvmpc_app_roll_fn fn, void *ctx);

/**
 * The value of a parameter by name (as stored or the default), for the
 * port's own set-up (e.g. CAN_NODE_ID for the DroneCAN link).
 * @return the value; NaN for an unknown name. O(parameters).
 */
float auvmpc_app_param(const char *name);

/** Firmware version major, minor (AUTOPILOT_VERSION, DroneCAN GetNodeInfo). */
#define AUVMPC_APP_VERSION_MAJOR 0u
#define AUVMPC_APP_VERSION_MINOR 1u

/**
 * Orderly stop (the port received SIGTERM, or a board's shutdown request):
 * zero thrust through the sink, a STATUSTEXT, disarm. O(1).
 */
void auvmpc_app_shutdown(void);

#endif /* AUVMPC_APP_H */
