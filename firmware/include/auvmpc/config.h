/**
 * @file config.h
 * @brief Scalar type, compile-time maxima and error codes shared by the whole
 *        auvmpc core library.
 *
 * Every size in the library is a compile-time maximum, so that the caller can
 * own every byte statically. Override the maxima with -D on the compiler
 * command line; the defaults suit a host build, the firmware build selects the
 * paper's sizes (see firmware/README or the top-level Makefile).
 *
 * Define AUVMPC_SINGLE_PRECISION to build the library in float; the default is
 * double. Tolerances scale with the precision through AUVMPC_EPS.
 */
#ifndef AUVMPC_CONFIG_H
#define AUVMPC_CONFIG_H

#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#ifdef AUVMPC_SINGLE_PRECISION
/** The one scalar type of the library: float in this build. */
typedef float auvmpc_real_t;
/** Machine epsilon of auvmpc_real_t. */
#define AUVMPC_EPS 1.1920929e-07f
/** Largest finite auvmpc_real_t. */
#define AUVMPC_REAL_MAX 3.402823466e+38f
/** Write a literal in the library's precision. */
#define AUVMPC_R(x) ((auvmpc_real_t)(x##f))
#else
/** The one scalar type of the library: double in this build. */
typedef double auvmpc_real_t;
/** Machine epsilon of auvmpc_real_t. */
#define AUVMPC_EPS 2.220446049250313e-16
/** Largest finite auvmpc_real_t. */
#define AUVMPC_REAL_MAX 1.7976931348623157e+308
/** Write a literal in the library's precision. */
#define AUVMPC_R(x) ((auvmpc_real_t)(x))
#endif

/** Number of degrees of freedom modelled: surge, sway, heave, pitch, yaw
 *  (roll neglected). eta = [x y z theta psi], nu = [u v w q r]. */
#define AUVMPC_NDOF 5

/** Largest prediction horizon Np accepted at run time (either loop). */
#ifndef AUVMPC_NP_MAX
#define AUVMPC_NP_MAX 60
#endif

/** Largest control horizon Nc accepted at run time (either loop). */
#ifndef AUVMPC_NC_MAX
#define AUVMPC_NC_MAX 10
#endif

/** Largest number of prediction steps that carry soft state bounds in one
 *  loop. The steps are spread over the horizon (see mpc.h); keeping this
 *  number small is what keeps the inner loop's constraint matrix small. */
#ifndef AUVMPC_SOFT_STEPS_MAX
#define AUVMPC_SOFT_STEPS_MAX 10
#endif

/** Largest number of QP variables: Nc increments of 5 inputs plus one slack. */
#ifndef AUVMPC_QP_NV_MAX
#define AUVMPC_QP_NV_MAX (AUVMPC_NDOF * AUVMPC_NC_MAX + 1)
#endif

/** Largest number of general (non-box) QP rows: two-sided input amplitude
 *  bounds over Nc steps and two-sided soft state bounds over the soft steps. */
#ifndef AUVMPC_QP_NC_MAX
#define AUVMPC_QP_NC_MAX (2 * AUVMPC_NDOF * (AUVMPC_NC_MAX + AUVMPC_SOFT_STEPS_MAX))
#endif

#if AUVMPC_NC_MAX < 1 || AUVMPC_NP_MAX < AUVMPC_NC_MAX
#error "auvmpc: need 1 <= AUVMPC_NC_MAX <= AUVMPC_NP_MAX"
#endif
#if AUVMPC_QP_NV_MAX < 1 || AUVMPC_QP_NC_MAX < 0
#error "auvmpc: QP maxima must be positive"
#endif

/**
 * Error codes returned by library functions. They report misuse or bad data;
 * the outcome of a successful call (e.g. a QP found infeasible) is reported in
 * the call's info struct instead.
 */
typedef enum {
    AUVMPC_OK = 0,              /**< success */
    AUVMPC_ERR_NULL = -1,       /**< a required pointer was NULL */
    AUVMPC_ERR_DIMENSION = -2,  /**< a dimension is < 1 or above its maximum */
    AUVMPC_ERR_NONFINITE = -3,  /**< NaN or Inf in input data */
    AUVMPC_ERR_SETTING = -4,    /**< a setting is out of its documented range */
    AUVMPC_ERR_STATE = -5       /**< called on an object that was not initialised */
} auvmpc_err_t;

/**
 * Name of an error code, e.g. "AUVMPC_ERR_NONFINITE".
 * @param err any value; unknown values give "AUVMPC_ERR_UNKNOWN".
 * @return a static string, never NULL. O(1), no memory.
 */
const char *auvmpc_err_str(auvmpc_err_t err);

#endif /* AUVMPC_CONFIG_H */
