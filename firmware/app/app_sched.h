/**
 * @file app_sched.h
 * @brief Scheduler: poll loop, control step, thruster output, failsafe.
 *
 * State: the controller and its settings, the schedule on the control clock,
 * the tau in force and its sink, the failsafe and the last step's report.
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_SCHED_H
#define AUVMPC_APP_SCHED_H

/* (Fields by alignment, the 64-bit clocks first; the controller and the
 * reference horizon, the big ones, last.) */
typedef struct {
    uint64_t sched_us;     /* grid time of the last control step on the control clock */
    uint64_t last_step_us; /* control clock of the last control step */
    uint64_t sink_real_us; /* HAL time of the last call of the sink */
    bool ctl_ok;
    bool failsafe;
    bool fallback; /* a loop of the controller is in its fallback (QP failed > MPC_HOLD_MAX samples) */
    bool have_step;
    auvmpc_output_t out;
    auvmpc_real_t tau[AUVMPC_NDOF];
    auvmpc_real_t fs_tau[AUVMPC_NDOF]; /* tau held when the failsafe tripped */
    bool tau_enabled;
    bool fs_tau_enabled;
    bool step_error;
    bool current_used;
    bool current_estimated;                 /* not told, the controller estimated it (MPC_CEST_K > 0) */
    bool sink_called;        /* a thruster command went out once: zeros are repeated from then on */
    auvmpc_real_t current_step[3];          /* the NED current the last step's inner loop used */
    uint32_t step_us;
    /* cost of the last step's parts on the cost clock (APP_COST_HZ), docs/pil.md */
    uint32_t cost_ref, cost_outer, cost_inner, cost_alloc, cost_io;
    uint32_t cost_io_acc; /* telemetry since the last step */
    uint32_t cost_est;        /* the estimator's in the step: the estimate at the control instant */
    uint32_t cost_est_period; /* the estimator's over the period up to the step: fusions, estimates */
    uint32_t stack_used;
    float tracking_error;
    auvmpc_real_t ref_now[AUVMPC_NDOF];
    auvmpc_app_actuator_fn sink;
    void *sink_ctx;
    uint32_t sink_repeats;   /* calls of the sink not answering an ODOMETRY (zero repeats, failsafe) */
    auvmpc_app_health_fn health_fn; /* the thruster link's health (app_thrusters.c) */
    void *health_ctx;
    auvmpc_app_thruster_word_fn word_fn; /* the operator's thruster word to the link (app_command.c) */
    void *word_ctx;
    auvmpc_app_roll_fn roll_fn; /* the step's roll to the link's roll row */
    void *roll_ctx;
    uint32_t health_version;        /* the link's health version last acted on */
    uint32_t arms_seen;             /* app.modes.arms last acted on (the controller reset on arming) */
    uint8_t thr_failed;             /* failed thrusters, bit i: thruster i + 1 */
    int idx_use_cur, idx_fs_tmo, idx_fs_clk;
    bool est_rej_run; /* the last new solution was refused (one STATUSTEXT per run of them) */
    bool fs_stale;    /* the failsafe tripped for an estimator with nothing fused for FS_NAV_TMO */
    auvmpc_settings_t settings;
    auvmpc_vehicle_t vehicle;
    auvmpc_controller_t controller;
    auvmpc_real_t eta_ref[AUVMPC_NP_MAX * AUVMPC_NDOF];
} app_sched_t;

/** Give the tau in force to the thruster sink (if any) on the control clock; notes the HAL time of the call. */
void app_output(void);

/** After a thruster command: the link's health; on a change STATUSTEXT and the MPC's inner
 *  input bounds shrunk to what the remaining thrusters produce (app_thrusters.c). O(1) without one. */
void app_thruster_health_poll(void);

/**
 * Convert the parameters to controller settings and apply them (initialising the controller the first time, with
 * the VEHICLE preset's model); false (nothing changed) when they do not form valid settings. The caller then tells
 * the parameter link (app_param_applied, app_param_set_done). Cost: auvmpc_controller_init or _set_settings.
 */
bool app_apply_settings(void);

/** Zero the tau in force and mark it not enabled (the sink is not called). */
void app_zero_tau(void);

/** Zero the tau in force and give it to the sink now, counted as a repeat (failsafe, shutdown). O(1). */
void app_zero_now(void);

/**
 * Set the module's part of the context up after auvmpc_app_init zeroed it (parameter indices, defaults).
 * O(parameters).
 */
void app_sched_init(void);

/**
 * An accepted ODOMETRY moved the control clock (app_nav.c's event): run the
 * control step when Ts has elapsed on the grid, then give the tau in force to
 * the sink (every accepted ODOMETRY gets one sink call).
 * @param c_in  cost clock when the ODOMETRY began to be handled.
 */
void app_sched_on_navigation(uint32_t c_in);

#endif /* AUVMPC_APP_SCHED_H */
