/**
 * @file thruster_health.h
 * @brief Failed-thruster detection (docs/thrusters.md, "Failed thrusters"):
 *        each ESC's esc.Status (error count, rpm, current) against what its
 *        command should give, a silent ESC, and the operator's word; the
 *        result as the thrust gains and stuck thrusts of the allocation
 *        (auvmpc_alloc_set_health).
 *
 * A rotor that follows its commands through a first-order lag turns, at any
 * time, at a speed between the smallest and the largest of its recent
 * commands (the last AUVMPC_THR_HIST sent, which covers the lag when the
 * control period is not much shorter than the rotor's time constant); no
 * clock is needed, so the check is the same in SIL, in lockstep HIL and on
 * the vehicle. A report whose rpm lies further than rpm_tol * rpm_max
 * outside that envelope, or whose error count went up, is suspect;
 * n_confirm suspect reports in a row fail the thruster: "dead" when its rpm
 * is near zero, else "stuck" at the command its rpm says. While the rotor
 * turns fast enough for more than about 14 % of full thrust, a current that
 * says less thrust than its speed gives (current ~ thrust^1.5, the ESC model
 * of docs/hil.md) n_confirm times in a row makes it "weak" with that gain.
 * No report for silent_us while commands are sent: "silent" (taken as
 * dead); times are the caller's clock (the thruster link: the control clock
 * of its RawCommands, the vehicle's time also in a lockstep run). A failure
 * is latched until the operator clears it; a weak thruster is still watched
 * for a rotor that stops or sticks.
 *
 * Detection time: at most (n_confirm + 1) status periods after the rotor
 * leaves the envelope of its commands by rpm_tol (a weak one: once it turns
 * for more than 14 % thrust); with the defaults and 5 Hz status,
 * 0.8 s. The allocation changes at the next control step.
 *
 * Memory: one auvmpc_thr_health_t (about 200 bytes), no heap, no I/O.
 * Every function O(AUVMPC_THR_N) at most.
 */
#ifndef AUVMPC_THRUSTER_HEALTH_H
#define AUVMPC_THRUSTER_HEALTH_H

#include <stdbool.h>
#include <stdint.h>

#include "auvmpc/alloc.h"

/** Thrusters watched. */
#define AUVMPC_THR_N 8
/** Recent commands whose envelope a rotor's speed must lie in. */
#define AUVMPC_THR_HIST 8

/** A thruster's state. */
typedef enum {
    AUVMPC_THR_OK = 0,       /**< healthy */
    AUVMPC_THR_DEAD = 1,     /**< no rotation whatever the command */
    AUVMPC_THR_STUCK = 2,    /**< turning at a speed the command does not change */
    AUVMPC_THR_WEAK = 3,     /**< turning as commanded, less thrust (gain < 1) */
    AUVMPC_THR_SILENT = 4,   /**< no esc.Status for silent_us */
    AUVMPC_THR_OPERATOR = 5  /**< failed by the operator */
} auvmpc_thr_state_t;

/** Detection settings (see the file comment). */
typedef struct {
    float rpm_max;       /**< rpm at full command (> 0) */
    float current_max;   /**< A at full thrust above idle (> 0) */
    float current_idle;  /**< A at rest (>= 0) */
    float rpm_tol;       /**< suspect beyond this fraction of rpm_max (0..1) */
    float weak_below;    /**< a current-implied gain below this is weak (0..1) */
    int32_t cmd_max;     /**< command of full thrust, counts */
    int32_t deadband;    /**< counts without thrust */
    uint32_t silent_us;  /**< no status this long: silent (0: the check is off) */
    uint8_t n_confirm;   /**< suspect reports in a row that fail a thruster (>= 1) */
} auvmpc_thr_health_cfg_t;

/** The detector's state. */
typedef struct {
    auvmpc_thr_health_cfg_t cfg;
    float hist[AUVMPC_THR_HIST][AUVMPC_THR_N]; /**< the last commands, counts (hist[0] newest) */
    uint64_t status_us[AUVMPC_THR_N];/**< last report (0: none yet) */
    uint32_t errors[AUVMPC_THR_N];   /**< last error count */
    uint8_t suspect[AUVMPC_THR_N];   /**< suspect reports in a row */
    uint8_t weak_seen[AUVMPC_THR_N]; /**< low-current reports in a row */
    uint8_t state[AUVMPC_THR_N];     /**< auvmpc_thr_state_t */
    float gain[AUVMPC_THR_N];        /**< 1 healthy, 0 failed, between: weak */
    float stuck_cmd[AUVMPC_THR_N];   /**< the command a stuck rotor turns at, counts */
    uint32_t version;                /**< incremented on every change of state */
    uint32_t applied;                /**< the version last given to the allocation */
    bool commanding;                 /**< commands are being sent (armed) */
    bool safe;                       /**< the remaining set cannot fly: every command zero (latched) */
} auvmpc_thr_health_t;

/** The defaults: the ESC model of hil_sim (3500 rpm, 20 A, 0.1 A idle), tolerance 0.2,
 *  weak below 0.8, 8191 counts, deadband 300, the silent check off (a link that loses status
 *  frames, as the PIL's one-byte UART does, would fail working thrusters), 3 reports. O(1). */
void auvmpc_thr_health_cfg_default(auvmpc_thr_health_cfg_t *cfg);

/** Start with every thruster healthy; cfg NULL: the defaults. O(N). */
void auvmpc_thr_health_init(auvmpc_thr_health_t *h, const auvmpc_thr_health_cfg_t *cfg);

/**
 * The commands sent (cmd NULL: none, the thrusters stopped) into the recent
 * history; now_us is not used (kept for the callers' clocks). O(N * HIST).
 */
void auvmpc_thr_health_command(auvmpc_thr_health_t *h, const int16_t cmd[AUVMPC_THR_N], uint64_t now_us);

/**
 * One esc.Status of thruster idx (0-based; others are ignored) received at
 * now_us. Returns true when it changed a thruster's state. O(1).
 */
bool auvmpc_thr_health_status(auvmpc_thr_health_t *h, int idx, uint32_t error_count, int32_t rpm, float current,
                              uint64_t now_us);

/** The silent-ESC check at now_us; true when a state changed. O(N). */
bool auvmpc_thr_health_poll(auvmpc_thr_health_t *h, uint64_t now_us);

/** The operator's word: fail (failed) or clear thruster idx (0-based). true when it changed. O(1). */
bool auvmpc_thr_health_operator(auvmpc_thr_health_t *h, int idx, bool failed);

/**
 * A change of health into the allocation (auvmpc_alloc_set_health): gains,
 * and the stuck rotors' thrusts through a's curve. When the remaining set
 * cannot produce all five components the safe state is latched (h->safe:
 * the caller sends zero commands). Returns true when it changed a (at most
 * once per change of state). Cost: about 700 flops on a change, else O(1).
 */
bool auvmpc_thr_health_apply(auvmpc_thr_health_t *h, auvmpc_alloc_t *a);

/** Number of thrusters not healthy. O(N). */
int auvmpc_thr_health_failed(const auvmpc_thr_health_t *h);

#endif /* AUVMPC_THRUSTER_HEALTH_H */
