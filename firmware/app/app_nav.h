/**
 * @file app_nav.h
 * @brief Navigation: ODOMETRY intake, the control clock, the told current.
 *
 * State: the pose and velocity, the control clock (ODOMETRY time_usec), the
 * HAL time of the last ODOMETRY (failsafe) and the told current.
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_NAV_H
#define AUVMPC_APP_NAV_H

/* What an ODOMETRY did, for the scheduler to act on (navigation never calls up into it). */
typedef struct {
    uint64_t nav_gap;    /* how far the control clock moved (UINT64_MAX: back) */
    uint32_t c_in;       /* cost clock when the ODOMETRY began to be handled */
    bool accepted;       /* passed the checks: pose, velocity and clock taken */
    bool clock_back;     /* the control clock went back (a new simulation run): the schedule restarts */
    bool first;          /* the first accepted ODOMETRY: the hold pose starts at it (app_hold_pose_here) */
} app_nav_event_t;

/* What the estimator did after an ODOMETRY's control step (app_nav_after). */
typedef struct {
    bool fused_new;      /* a new solution went to it */
    bool rejected;       /* and it refused it (gate, out of order) */
    bool stale;          /* no solution fused for FS_NAV_TMO of control clock (held, refused): failsafe */
} app_nav_est_event_t;

/* (Fields by alignment, the 64-bit clocks first: no padding.) */
typedef struct {
    uint64_t nav_real_us;  /* HAL time of the last accepted ODOMETRY (failsafe) */
    uint64_t clock_us;     /* the control clock: time_usec of the last accepted ODOMETRY */
    uint64_t cur_clock_us; /* control clock (last ODOMETRY time) when the current was told */
    auvmpc_real_t eta[AUVMPC_NDOF];
    auvmpc_real_t nu[AUVMPC_NDOF];
    float roll, rollspeed;
    auvmpc_real_t cur_ned[3];
    bool nav_seen;
    bool cur_seen;
    /* The state estimator (auvmpc/estimator.h, docs/estimator.md; EST_ENABLE). */
    bool est_on;                                  /* EST_ENABLE at the last ODOMETRY */
    bool est_have_last;                           /* est_last holds the last solution given to it */
    bool est_pending;                             /* est_last is new and waits for app_nav_after */
    bool est_cache_ok;                            /* est_cache_* is the estimate at est_cache_t */
    uint8_t est_result;                           /* auvmpc_est_result_t of the last new solution */
    int64_t est_cache_t;                          /* control clock the cached estimate is for */
    int64_t est_meas_t;                           /* measurement time of the pending solution */
    uint64_t est_ok_us;                           /* control clock of the ODOMETRY last fused */
    auvmpc_real_t est_last[AUVMPC_EST_NZ];        /* that solution: a repeat of it is not a new one */
    auvmpc_real_t est_cache[AUVMPC_EST_NZ + 3];   /* eta, nu, current predicted to est_cache_t */
    uint32_t est_cost_acc;                        /* cost clock ticks of the estimator since the last step */
    uint32_t est_rejected;                        /* solutions the estimator refused */
    int idx_est[12];                              /* parameter indices (app_nav.c) */
    auvmpc_est_t est;
} app_nav_t;

/** Set the module's part of the context up (parameter indices, the estimator). O(parameters). */
void app_nav_init(void);

/**
 * The state for the control step at the control clock: the estimate
 * predicted to it (EST_ENABLE and a solution fused; prepared by
 * app_nav_after when the instant was the expected one, else computed now)
 * or the navigation as received. cur_est: out, the estimated current (NED),
 * written when the estimate is used. @return whether the estimate is used.
 * Cost: a copy, or auvmpc_est_estimate. *ticks: its cost.
 */
bool app_nav_state(auvmpc_real_t eta[AUVMPC_NDOF], auvmpc_real_t nu[AUVMPC_NDOF], auvmpc_real_t cur_est[3],
                   uint32_t *ticks);

/**
 * After a control step: the tau applied from the control clock on (zero
 * when none) and whether the step was told the current (cur), for the
 * estimator. O(AUVMPC_EST_NX).
 */
void app_nav_applied(const auvmpc_real_t tau[AUVMPC_NDOF], bool told, const auvmpc_real_t cur[3]);

/**
 * After the ODOMETRY's step and output (off the path from ODOMETRY to the
 * command): fuse its solution when new, then prepare the estimate for the
 * next control instant next_us. Cost: auvmpc_est_measure and
 * auvmpc_est_estimate (counted in est_cost_acc).
 */
app_nav_est_event_t app_nav_after(uint64_t next_us);

/** Take (and zero) the estimator's cost since the last call, in cost clock ticks. */
uint32_t app_nav_est_cost(void);

/** AUVMPC_WATER_CURRENT: the NED current told by navigation, stamped on the control clock (quality 0: not known). */
void app_on_water_current(const mavlink_message_t *m);

/**
 * ODOMETRY: check and take the pose and velocity, move the control clock,
 * keep a new solution for the estimator with its measurement time (the
 * control clock less EST_NAV_LAT; fused by app_nav_after). The scheduler acts
 * on the returned event (app_sched_on_odometry). Cost: the checks, O(1).
 */
app_nav_event_t app_on_odometry(const mavlink_message_t *m);

#endif /* AUVMPC_APP_NAV_H */
