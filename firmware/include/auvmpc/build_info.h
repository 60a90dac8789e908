/**
 * @file build_info.h
 * @brief What this build of the core library was compiled with: its
 *        compile-time maxima, its precision, the QP's "no bound" magnitude,
 *        the largest current window and the library's version.
 *
 * The values are macros and constants of config.h, qp.h and mpc.h; a binding
 * (the cffi module of host/auvmpc/native, which cannot see macros) asks this
 * call instead of copying them. No heap, no I/O; the struct is filled from
 * compile-time constants, O(1).
 */
#ifndef AUVMPC_BUILD_INFO_H
#define AUVMPC_BUILD_INFO_H

#include "auvmpc/config.h"

/** Version of the core library (major.minor.patch). */
#define AUVMPC_VERSION_MAJOR 0
#define AUVMPC_VERSION_MINOR 1
#define AUVMPC_VERSION_PATCH 0
/** The version as a string, "major.minor.patch". */
#define AUVMPC_VERSION_STRING "0.1.0"

/** The build's constants (see auvmpc_build_info). */
typedef struct {
    int32_t version_major;       /**< AUVMPC_VERSION_MAJOR */
    int32_t version_minor;       /**< AUVMPC_VERSION_MINOR */
    int32_t version_patch;       /**< AUVMPC_VERSION_PATCH */
    int32_t real_bytes;          /**< sizeof(auvmpc_real_t): 4 (AUVMPC_SINGLE_PRECISION) or 8 */
    int32_t ndof;                /**< AUVMPC_NDOF */
    int32_t np_max;              /**< AUVMPC_NP_MAX: largest prediction horizon of either loop */
    int32_t nc_max;              /**< AUVMPC_NC_MAX: largest control horizon of either loop */
    int32_t soft_steps_max;      /**< AUVMPC_SOFT_STEPS_MAX: largest number of soft-bounded steps per loop */
    int32_t qp_nv_max;           /**< AUVMPC_QP_NV_MAX: largest number of QP variables */
    int32_t qp_nc_max;           /**< AUVMPC_QP_NC_MAX: largest number of general QP rows */
    int32_t current_window_max;  /**< AUVMPC_MPC_CURRENT_WINDOW_MAX: largest current_mean_window */
    auvmpc_real_t qp_inf;        /**< AUVMPC_QP_INF: a bound of this magnitude or more is absent */
    auvmpc_real_t eps;           /**< AUVMPC_EPS: machine epsilon of auvmpc_real_t */
} auvmpc_build_info_t;

/**
 * Fill *info with this build's constants. NULL is ignored. O(1).
 */
void auvmpc_build_info(auvmpc_build_info_t *info);

/** AUVMPC_VERSION_STRING of this build (a static string). O(1). */
const char *auvmpc_version(void);

#endif /* AUVMPC_BUILD_INFO_H */
