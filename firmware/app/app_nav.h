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
} app_nav_t;

/** AUVMPC_WATER_CURRENT: the NED current told by navigation, stamped on the control clock (quality 0: not known). */
void app_on_water_current(const mavlink_message_t *m);

/**
 * ODOMETRY: check and take the pose and velocity, move the control clock, then the schedule (app_sched_on_navigation).
 */
void app_on_odometry(const mavlink_message_t *m);

#endif /* AUVMPC_APP_NAV_H */
