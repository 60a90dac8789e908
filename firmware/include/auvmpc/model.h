/**
 * @file model.h
 * @brief The 5-DOF AUV model of the paper (section 2, typos corrected as in
 *        docs/model.md): kinematics J(eta), inertia M, Coriolis C(nu),
 *        damping D(nu), restoring g(eta).
 *
 * eta = [x y z theta psi] (NED, z down), nu = [u v w q r] (body). Matrices are
 * 5 x 5 row-major arrays of auvmpc_real_t. All functions are pure: no state,
 * no memory beyond their arguments, O(25) flops unless stated.
 */
#ifndef AUVMPC_MODEL_H
#define AUVMPC_MODEL_H

#include "auvmpc/config.h"

/** |cos theta| is taken as at least this in J2 = diag(1, 1/cos theta) (pitch near +-pi/2). */
#define AUVMPC_MODEL_COS_MIN AUVMPC_R(1e-3)

/** Vehicle parameters in SI units (Table 1 of the paper). */
typedef struct {
    auvmpc_real_t m;          /**< mass, kg */
    auvmpc_real_t iy, iz;     /**< moments of inertia, kg m^2 */
    auvmpc_real_t x_udot, y_vdot, z_wdot, m_qdot, n_rdot; /**< added mass (negative), kg or kg m^2 */
    auvmpc_real_t d_lin[AUVMPC_NDOF];  /**< linear damping X_u .. N_r (positive) */
    auvmpc_real_t d_quad[AUVMPC_NDOF]; /**< quadratic damping X_|u|u .. N_|r|r (positive) */
    auvmpc_real_t w_gml;      /**< W * GM_L, N m: pitch restoring moment W GM_L sin(theta) */
    auvmpc_real_t zg;         /**< centre of gravity below the body origin, m (0: the origin is the CG);
                                   couples surge with pitch in M and adds its rigid-body Coriolis terms
                                   (docs/model.md); a nonzero zg takes the generic inner-model path */
} auvmpc_vehicle_t;

/**
 * The paper's vehicle (Table 1) with the documented W*GM_L choice: the
 * model of preset 0 of vehicles.h. O(1).
 * @param v out, not NULL.
 */
void auvmpc_vehicle_default(auvmpc_vehicle_t *v);

/**
 * Check a parameter set: finite, m, iy, iz > 0, added masses <= 0, damping >= 0,
 * w_gml >= 0, M positive definite (|m zg| below the surge-pitch bound).
 * @return AUVMPC_OK, AUVMPC_ERR_NULL, AUVMPC_ERR_NONFINITE or AUVMPC_ERR_SETTING.
 */
auvmpc_err_t auvmpc_vehicle_check(const auvmpc_vehicle_t *v);

/** Kinematic transform J(eta) (5x5), eta_dot = J nu. Depends on theta, psi only. */
void auvmpc_model_j(const auvmpc_real_t eta[AUVMPC_NDOF], auvmpc_real_t j_out[AUVMPC_NDOF * AUVMPC_NDOF]);

/**
 * auvmpc_model_j from sc = [sin theta, cos theta, sin psi, cos psi] (the
 * same bits as auvmpc_model_j on those angles). For callers that need
 * several functions of one attitude and compute its sines once. O(1).
 */
void auvmpc_model_j_sc(const auvmpc_real_t sc[4], auvmpc_real_t j_out[AUVMPC_NDOF * AUVMPC_NDOF]);

/**
 * auvmpc_model_j_sc writing only the entries that depend on the attitude
 * (J1 without its (2,1) zero, and 1/cos(theta)): for a j_out that already
 * holds a J (its constant zeros and the 1), e.g. along a prediction. O(1).
 */
void auvmpc_model_j_sc_update(const auvmpc_real_t sc[4], auvmpc_real_t j_out[AUVMPC_NDOF * AUVMPC_NDOF]);

/** Inertia M = M_RB + M_A (diagonal when zg = 0, else with M_03 = M_30 = m zg; full 5x5). */
void auvmpc_model_m(const auvmpc_vehicle_t *v, auvmpc_real_t m_out[AUVMPC_NDOF * AUVMPC_NDOF]);

/** Coriolis and centripetal C(nu) = C_RB + C_A, eqs. (6), (7), plus with zg != 0
 *  C_13 = m zg r, C_23 = -m zg q and their skew-symmetric partners (docs/model.md). */
void auvmpc_model_c(const auvmpc_vehicle_t *v, const auvmpc_real_t nu[AUVMPC_NDOF],
                    auvmpc_real_t c_out[AUVMPC_NDOF * AUVMPC_NDOF]);

/** Damping D(nu) = diag(d_lin) + diag(d_quad .* |nu|) (diagonal; full 5x5). */
void auvmpc_model_d(const auvmpc_vehicle_t *v, const auvmpc_real_t nu[AUVMPC_NDOF],
                    auvmpc_real_t d_out[AUVMPC_NDOF * AUVMPC_NDOF]);

/** Restoring forces g(eta) = [0 0 0 w_gml sin(theta) 0]. */
void auvmpc_model_g(const auvmpc_vehicle_t *v, const auvmpc_real_t eta[AUVMPC_NDOF],
                    auvmpc_real_t g_out[AUVMPC_NDOF]);

/**
 * Body-frame current nu_c = [J1(eta)^T v_c; 0; 0] for a current v_c in NED.
 */
void auvmpc_model_current_body(const auvmpc_real_t eta[AUVMPC_NDOF], const auvmpc_real_t v_c_ned[3],
                               auvmpc_real_t nu_c_out[AUVMPC_NDOF]);

/**
 * auvmpc_model_current_body from sc = [sin theta, cos theta, sin psi,
 * cos psi] (the same bits as auvmpc_model_current_body on those angles). O(1).
 */
void auvmpc_model_current_body_sc(const auvmpc_real_t sc[4], const auvmpc_real_t v_c_ned[3],
                                  auvmpc_real_t nu_c_out[AUVMPC_NDOF]);

/**
 * Wrap an angle to (-pi, pi].
 */
auvmpc_real_t auvmpc_wrap_pi(auvmpc_real_t angle);

#endif /* AUVMPC_MODEL_H */
