/**
 * @file attitude.h
 * @brief The attitude of an ODOMETRY message as the application takes it: the
 *        quaternion [w x y z] normalised, then pitch, yaw and roll (ZYX) in
 *        float arithmetic with asinf/atan2f.
 *
 * Header-only (static inline), so that the application's ODOMETRY intake
 * (app_nav.c, its only decode of the quaternion) costs no call. The host binds these very functions (the cffi module
 * auvmpc.native._auvmpc_app), so that hil_sim's view of what the firmware
 * sees (hil_sim.fwview.navigation_seen) is this code, not a copy of it.
 */
#ifndef AUVMPC_APP_ATTITUDE_H
#define AUVMPC_APP_ATTITUDE_H

#include <math.h>

/**
 * Squared norm of a quaternion, summed left to right in float (the
 * application refuses an ODOMETRY whose value is outside [0.81, 1.21]).
 * @param q  [w x y z], not NULL. O(1).
 */
static inline float auvmpc_attitude_norm2(const float q[4])
{
    return q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
}

/**
 * Pitch, yaw and roll of the quaternion q scaled by 1 / sqrt(qn).
 * @param q    [w x y z], not NULL.
 * @param qn   auvmpc_attitude_norm2(q), > 0.
 * @param att  out: [pitch theta, yaw psi, roll phi] in rad; the sine of the
 *             pitch is clamped to [-1, 1] before asinf. Not NULL. O(1).
 */
/* newlib's asinf is a wrapper: __ieee754_asinf, then errno for |x| > 1,
 * which links errno and newlib's reentrancy structure (0.1 KB of flash and
 * of RAM) into the Cortex-M4F images for an argument that is clamped to
 * [-1, 1] here (NaN: both return the kernel's NaN). The kernel is called
 * directly there; every other build calls asinf. */
#if defined(_NEWLIB_VERSION) && defined(__ARM_EABI__)
float __ieee754_asinf(float x);
#define AUVMPC_ATTITUDE_ASINF(x) __ieee754_asinf(x)
#else
#define AUVMPC_ATTITUDE_ASINF(x) asinf(x)
#endif

static inline void auvmpc_attitude_decode(const float q[4], float qn, float att[3])
{
    const float s = 1.0f / sqrtf(qn);
    const float qw = q[0] * s;
    const float qx = q[1] * s;
    const float qy = q[2] * s;
    const float qz = q[3] * s;
    float sp = 2.0f * (qw * qy - qz * qx);
    sp = sp > 1.0f ? 1.0f : (sp < -1.0f ? -1.0f : sp);
    att[0] = AUVMPC_ATTITUDE_ASINF(sp);
    att[1] = atan2f(2.0f * (qw * qz + qx * qy), 1.0f - 2.0f * (qy * qy + qz * qz));
    att[2] = atan2f(2.0f * (qw * qx + qy * qz), 1.0f - 2.0f * (qx * qx + qy * qy));
}

#endif /* AUVMPC_APP_ATTITUDE_H */
