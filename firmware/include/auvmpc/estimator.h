/**
 * @file estimator.h
 * @brief State estimator: an extended Kalman filter on the controller's own
 *        vehicle model (model.h) that fuses navigation solutions at their
 *        measurement time and predicts the state to the control instant
 *        (docs/estimator.md).
 *
 * State x = [eta (5); nu (5); v_c (3)]: the pose, the body velocity over
 * ground and the water current in NED (told, or estimated as a random walk).
 * Process model: eta_dot = J(eta) nu; M nu_r_dot = tau - C(nu_r) nu_r -
 * D(nu_r) nu_r - g(eta) with nu_r = nu - nu_c, nu_c = [J1' v_c; 0; 0], and
 * nu_dot = nu_r_dot + d/dt(J1') v_c; v_c_dot = 0. It is driven by the tau
 * actually applied (auvmpc_est_input, a short ring of time-stamped inputs).
 *
 * A solution (eta and nu, all ten measured) carries its measurement time.
 * The filter's state lives at the time of the newest fused solution: a new
 * one is predicted to (state with midpoint sub-steps, covariance with the
 * sparse Jacobian), gated (each component's normalised innovation against
 * the gate; a refused solution leaves the state predicted to its time) and fused by ten sequential scalar updates. auvmpc_est_estimate
 * predicts a copy of the state forward to the control instant, so a late
 * solution is compensated by the model and the inputs applied since. A
 * solution older than the filter's state (out of order) is refused and
 * counted; a gap longer than config.gap is counted; after config.reset_after
 * gated solutions in a row the filter starts again from the navigation (a
 * real jump of the source, not an outlier).
 *
 * Memory: an auvmpc_est_t (sizeof, a compile-time constant: about 1.8 kB in
 * float, 3.5 kB in double); no other storage, no allocation.
 * Cost per fused solution (13 states, 10 scalar measurements): one
 * covariance prediction per config.cov_step of elapsed time (the Jacobian by
 * eleven model evaluations, F P F' on F's non-zeros only, about 2 000
 * multiply-adds), two model evaluations per sub-step of the state, about
 * 1 200 multiply-adds for the updates (the attitude's trigonometry once per model
 * evaluation at a new attitude: 3 per Jacobian); docs/estimator.md gives the
 * Cortex-M4F instruction counts.
 */
#ifndef AUVMPC_ESTIMATOR_H
#define AUVMPC_ESTIMATOR_H

#include <stdint.h>

#include "auvmpc/config.h"
#include "auvmpc/model.h"

/** States: eta (5), nu (5), current NED (3). */
#define AUVMPC_EST_NX 13
/** Measured components of a solution: x y z theta psi u v w q r. */
#define AUVMPC_EST_NZ 10
/** Inputs (tau with the time from which it is applied) kept for prediction. */
#define AUVMPC_EST_INPUTS 8
/** Longest prediction, s: a longer one (a gap, the first estimate after a
 *  long silence) restarts the filter on the next solution instead. */
#define AUVMPC_EST_HORIZON_MAX 120.0

/** Settings of the filter (auvmpc_est_config_default; docs/estimator.md, "Tuning"). */
typedef struct {
    /** Standard deviation of each measured component: x y z (m), theta psi
     *  (rad), u v w (m/s), q r (rad/s); > 0. The navigation source's figures. */
    auvmpc_real_t nav_sigma[AUVMPC_EST_NZ];
    /** Process noise density of the pose, per DOF (units / sqrt(s)); >= 0. */
    auvmpc_real_t q_eta[AUVMPC_NDOF];
    /** Process noise density of the body velocity (the model's error), per DOF (units/s / sqrt(s)); >= 0. */
    auvmpc_real_t q_nu[AUVMPC_NDOF];
    /** Process noise density of the current (a random walk), m/s / sqrt(s); >= 0. */
    auvmpc_real_t q_current;
    /** Standard deviation of the current at the start, m/s; > 0. */
    auvmpc_real_t current_sigma0;
    /** Innovation gate: a solution with a component's |innovation| above
     *  gate standard deviations of it, and above gate_min of it, is refused; > 0. */
    auvmpc_real_t gate;
    /** The smallest |innovation| the gate refuses, per measured component (x y z m, theta psi
     *  rad, u v w m/s, q r rad/s), >= 0: a model that is wrong for a while (a vehicle held,
     *  a thrust that does not act) gives innovations of many standard deviations that are
     *  still the navigation's truth; outliers (a jump of metres) are above it. */
    auvmpc_real_t gate_min[AUVMPC_EST_NZ];
    /** Gated solutions in a row after which the filter restarts on the next one, 1..1000. */
    int reset_after;
    /** Longest sub-step of the state prediction, s, in (0, 1]. */
    auvmpc_real_t step_max;
    /** Longest step of the covariance prediction, s, in [step_max, 5]. */
    auvmpc_real_t cov_step;
    /** A time between fused solutions longer than this is counted as a gap, s, in (0, 1000]. */
    auvmpc_real_t gap;
} auvmpc_est_config_t;

/** What auvmpc_est_measure did with a solution. */
typedef enum {
    AUVMPC_EST_FUSED = 0,        /**< predicted to its time and fused */
    AUVMPC_EST_STARTED = 1,      /**< the filter (re)started on it */
    AUVMPC_EST_REJ_NONFINITE = 2, /**< NaN or Inf in it: refused */
    AUVMPC_EST_REJ_GATE = 3,     /**< a component outside the innovation gate: refused */
    AUVMPC_EST_REJ_OLD = 4       /**< older than the filter's state (out of order): refused */
} auvmpc_est_result_t;

/** Counters since init (they never decrease; reset keeps them). */
typedef struct {
    uint32_t fused;          /**< solutions fused */
    uint32_t starts;         /**< starts and restarts on a solution (the first included) */
    uint32_t rej_nonfinite;  /**< refused: NaN or Inf */
    uint32_t rej_gate;       /**< refused by the innovation gate */
    uint32_t rej_old;        /**< refused: out of order */
    uint32_t gaps;           /**< gaps longer than config.gap between fused solutions */
    uint32_t inputs_lost;    /**< inputs pushed out of the ring before a solution of their time came */
} auvmpc_est_counts_t;

/** The filter. Caller-owned; fields are the library's. */
typedef struct {
    uint32_t magic;
    auvmpc_est_config_t cfg;
    auvmpc_vehicle_t vehicle;
    auvmpc_real_t minv[AUVMPC_NDOF * AUVMPC_NDOF]; /**< M^-1 */
    bool have;                                     /**< started on a solution */
    bool cur_told;                                 /**< the current is told (held at cur_ned, not estimated) */
    int64_t t_us;                                  /**< time of the state, us */
    auvmpc_real_t x[AUVMPC_EST_NX];
    auvmpc_real_t p[AUVMPC_EST_NX * AUVMPC_EST_NX]; /**< covariance, row-major, symmetric */
    auvmpc_real_t work[AUVMPC_EST_NX * AUVMPC_EST_NX]; /**< scratch of the covariance prediction */
    auvmpc_real_t cur_ned[3];                      /**< the told current */
    int64_t in_t[AUVMPC_EST_INPUTS];               /**< input times, us, oldest first */
    auvmpc_real_t in_tau[AUVMPC_EST_INPUTS * AUVMPC_NDOF];
    int n_in;
    int n_gated;                                   /**< gated solutions in a row */
    /** Innovations of the last solution gated or fused, each in standard deviations of it. */
    auvmpc_real_t innov[AUVMPC_EST_NZ];
    auvmpc_real_t innov_max;                       /**< the largest |innov| of it */
    auvmpc_est_counts_t cnt;
} auvmpc_est_t;

/**
 * Defaults from the figures of a DVL-aided INS with a depth sensor (5 cm
 * north and east, 2 cm depth, 0.2 / 0.5 deg pitch and yaw, 1 cm/s velocity,
 * 0.002 rad/s rates; docs/estimator.md). @param c out, not NULL. O(1).
 */
void auvmpc_est_config_default(auvmpc_est_config_t *c);

/**
 * Check a configuration against the ranges documented in auvmpc_est_config_t
 * (a NaN or an infinity is out of every range).
 * @return AUVMPC_OK, AUVMPC_ERR_NULL or AUVMPC_ERR_SETTING. O(1).
 */
auvmpc_err_t auvmpc_est_config_check(const auvmpc_est_config_t *c);

/**
 * Initialise: check and copy the vehicle and configuration, invert M, forget
 * every solution and input, zero the counters.
 * @return AUVMPC_OK or the error of auvmpc_vehicle_check / auvmpc_est_config_check
 *         (then *e is not usable). O(1). Memory: *e only.
 */
auvmpc_err_t auvmpc_est_init(auvmpc_est_t *e, const auvmpc_vehicle_t *vehicle, const auvmpc_est_config_t *c);

/**
 * Replace the configuration, keeping the state (the new noise applies from the next solution).
 * @return as auvmpc_est_config_check, or AUVMPC_ERR_STATE. O(1).
 */
auvmpc_err_t auvmpc_est_set_config(auvmpc_est_t *e, const auvmpc_est_config_t *c);

/**
 * Forget the state and the inputs (the next solution starts the filter); the counters stay.
 * @return AUVMPC_OK or AUVMPC_ERR_STATE. O(1).
 */
auvmpc_err_t auvmpc_est_reset(auvmpc_est_t *e);

/**
 * The tau applied from time t_us on (until the next input). An input older
 * than the newest one restarts the filter (the clock went back). When the
 * ring is full the oldest input is dropped (counted when the filter still
 * needed it).
 * @return AUVMPC_OK, AUVMPC_ERR_NULL, AUVMPC_ERR_STATE or AUVMPC_ERR_NONFINITE (nothing kept). O(AUVMPC_EST_INPUTS).
 */
auvmpc_err_t auvmpc_est_input(auvmpc_est_t *e, int64_t t_us, const auvmpc_real_t tau[AUVMPC_NDOF]);

/**
 * Tell the current (NED, m/s), or stop telling it (told false: it is
 * estimated again, from the last value). A told current is the state's
 * current with no uncertainty. @return AUVMPC_OK, AUVMPC_ERR_NULL,
 * AUVMPC_ERR_STATE or AUVMPC_ERR_NONFINITE. O(AUVMPC_EST_NX).
 */
auvmpc_err_t auvmpc_est_tell_current(auvmpc_est_t *e, bool told, const auvmpc_real_t cur_ned[3]);

/**
 * A navigation solution measured at t_us: pose eta and body velocity nu.
 * The outcome is returned and counted (auvmpc_est_result_t); e->innov holds
 * its normalised innovations when it was gated or fused. NULL pointers or an
 * uninitialised e count as AUVMPC_EST_REJ_NONFINITE and change nothing.
 * Cost: the prediction from the state's time (see the file's text) and
 * ten scalar updates. Memory: *e only.
 */
auvmpc_est_result_t auvmpc_est_measure(auvmpc_est_t *e, int64_t t_us, const auvmpc_real_t eta[AUVMPC_NDOF],
                                       const auvmpc_real_t nu[AUVMPC_NDOF]);

/**
 * The estimate predicted to t_us (the control instant) with the inputs
 * applied since the state's time; the filter is unchanged. A t_us before the
 * state's time gives the state itself.
 * @param eta, nu, cur_ned out (cur_ned may be NULL): pose, body velocity, current (NED).
 * @return AUVMPC_OK, AUVMPC_ERR_NULL, AUVMPC_ERR_STATE (not initialised, or
 *         no solution yet: nothing written), AUVMPC_ERR_DIMENSION (the
 *         prediction would be longer than AUVMPC_EST_HORIZON_MAX: nothing
 *         written). Cost: two model evaluations per sub-step of the
 *         prediction (config.step_max).
 */
auvmpc_err_t auvmpc_est_estimate(const auvmpc_est_t *e, int64_t t_us, auvmpc_real_t eta[AUVMPC_NDOF],
                                 auvmpc_real_t nu[AUVMPC_NDOF], auvmpc_real_t cur_ned[3]);

/**
 * Microseconds from the state's time (the newest fused solution) to t_us;
 * saturated to the int64 range (the times come from the link); -1 when no
 * solution was fused yet (or e is NULL or not initialised). O(1).
 */
int64_t auvmpc_est_age_us(const auvmpc_est_t *e, int64_t t_us);

#endif /* AUVMPC_ESTIMATOR_H */
