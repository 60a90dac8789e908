/*
 * The 5-DOF AUV model of the paper, section 2, with the typos corrected as
 * derived in docs/model.md. Pure functions, no state.
 */
#include "auvmpc/model.h"
#include "model_couplings.h"

#include "realmath.h"

#define N AUVMPC_NDOF

/* |cos(theta)| is kept at or above AUVMPC_MODEL_COS_MIN (model.h) in J2 =
 * diag(1, 1/cos(theta)), so that a pitch at +-90 deg (outside the model's
 * domain) gives a large but finite J instead of Inf. */

static bool auvmpc_model_finite(auvmpc_real_t x)
{
    return AUVMPC_ISFINITE(x);
}

auvmpc_err_t auvmpc_vehicle_check(const auvmpc_vehicle_t *v)
{
    auvmpc_real_t all[8 + 2 * N + 2];
    int i;
    int k = 0;
    if (v == NULL) {
        return AUVMPC_ERR_NULL;
    }
    all[k++] = v->m;
    all[k++] = v->iy;
    all[k++] = v->iz;
    all[k++] = v->x_udot;
    all[k++] = v->y_vdot;
    all[k++] = v->z_wdot;
    all[k++] = v->m_qdot;
    all[k++] = v->n_rdot;
    for (i = 0; i < N; ++i) {
        all[k++] = v->d_lin[i];
        all[k++] = v->d_quad[i];
    }
    all[k++] = v->w_gml;
    all[k++] = v->zg;
    for (i = 0; i < k; ++i) {
        if (!auvmpc_model_finite(all[i])) {
            return AUVMPC_ERR_NONFINITE;
        }
    }
    if (!(v->m > 0) || !(v->iy > 0) || !(v->iz > 0)) {
        return AUVMPC_ERR_SETTING;
    }
    if (v->x_udot > 0 || v->y_vdot > 0 || v->z_wdot > 0 || v->m_qdot > 0 || v->n_rdot > 0) {
        return AUVMPC_ERR_SETTING;
    }
    for (i = 0; i < N; ++i) {
        if (v->d_lin[i] < 0 || v->d_quad[i] < 0) {
            return AUVMPC_ERR_SETTING;
        }
    }
    if (v->w_gml < 0) {
        return AUVMPC_ERR_SETTING;
    }
#ifdef AUVMPC_INNER_FAST_ONLY
    if (v->zg != 0) {
        return AUVMPC_ERR_SETTING; /* a build with the fast inner kernels only (inner_model.c) */
    }
#endif
    /* M's surge-pitch block [[m - X_udot, m zg], [m zg, iy - M_qdot]] positive definite */
    if (!((v->m * v->zg) * (v->m * v->zg) < (v->m - v->x_udot) * (v->iy - v->m_qdot))) {
        return AUVMPC_ERR_SETTING;
    }
    return AUVMPC_OK;
}

static void auvmpc_model_zero(auvmpc_real_t a[N * N])
{
    int i;
    for (i = 0; i < N * N; ++i) {
        a[i] = 0;
    }
}

void auvmpc_model_j(const auvmpc_real_t eta[AUVMPC_NDOF], auvmpc_real_t j_out[AUVMPC_NDOF * AUVMPC_NDOF])
{
    auvmpc_real_t sc[4];
    sc[0] = AUVMPC_SIN(eta[3]);
    sc[1] = AUVMPC_COS(eta[3]);
    sc[2] = AUVMPC_SIN(eta[4]);
    sc[3] = AUVMPC_COS(eta[4]);
    auvmpc_model_j_sc(sc, j_out);
}

void auvmpc_model_j_sc(const auvmpc_real_t sc[4], auvmpc_real_t j_out[AUVMPC_NDOF * AUVMPC_NDOF])
{
    /* Every entry written once (no zero pass: this runs per prediction step). */
    j_out[0 * N + 3] = 0;
    j_out[0 * N + 4] = 0;
    j_out[1 * N + 3] = 0;
    j_out[1 * N + 4] = 0;
    j_out[2 * N + 1] = 0;
    j_out[2 * N + 3] = 0;
    j_out[2 * N + 4] = 0;
    j_out[3 * N + 0] = 0;
    j_out[3 * N + 1] = 0;
    j_out[3 * N + 2] = 0;
    j_out[3 * N + 3] = 1;
    j_out[3 * N + 4] = 0;
    j_out[4 * N + 0] = 0;
    j_out[4 * N + 1] = 0;
    j_out[4 * N + 2] = 0;
    j_out[4 * N + 3] = 0;
    auvmpc_model_j_sc_update(sc, j_out);
}

void auvmpc_model_j_sc_update(const auvmpc_real_t sc[4], auvmpc_real_t j_out[AUVMPC_NDOF * AUVMPC_NDOF])
{
    const auvmpc_real_t st = sc[0];
    const auvmpc_real_t ct = sc[1];
    const auvmpc_real_t sp = sc[2];
    const auvmpc_real_t cp = sc[3];
    auvmpc_real_t ct_safe = ct;
    /* J1: rotation body -> NED with roll = 0 (R_z(psi) R_y(theta)). */
    j_out[0 * N + 0] = cp * ct;
    j_out[0 * N + 1] = -sp;
    j_out[0 * N + 2] = cp * st;
    j_out[1 * N + 0] = sp * ct;
    j_out[1 * N + 1] = cp;
    j_out[1 * N + 2] = sp * st;
    j_out[2 * N + 0] = -st;
    j_out[2 * N + 2] = ct;
    /* J2 = diag(1, 1/cos(theta)) */
    if (ct_safe >= 0 && ct_safe < AUVMPC_MODEL_COS_MIN) {
        ct_safe = AUVMPC_MODEL_COS_MIN;
    } else if (ct_safe < 0 && ct_safe > -AUVMPC_MODEL_COS_MIN) {
        ct_safe = -AUVMPC_MODEL_COS_MIN;
    }
    j_out[4 * N + 4] = 1 / ct_safe;
}

void auvmpc_model_m(const auvmpc_vehicle_t *v, auvmpc_real_t m_out[AUVMPC_NDOF * AUVMPC_NDOF])
{
    auvmpc_model_zero(m_out);
    m_out[0 * N + 0] = v->m - v->x_udot;
    m_out[1 * N + 1] = v->m - v->y_vdot;
    m_out[2 * N + 2] = v->m - v->z_wdot;
    m_out[3 * N + 3] = v->iy - v->m_qdot;
    m_out[4 * N + 4] = v->iz - v->n_rdot;
#ifndef AUVMPC_INNER_FAST_ONLY
    if (v->zg != 0) {
        m_out[0 * N + 3] = v->m * v->zg;
        m_out[3 * N + 0] = v->m * v->zg;
    }
#endif
}

void auvmpc_model_c(const auvmpc_vehicle_t *v, const auvmpc_real_t nu[AUVMPC_NDOF],
                    auvmpc_real_t c_out[AUVMPC_NDOF * AUVMPC_NDOF])
{
    /* Eq. (6) (rigid body) plus eq. (7) (added mass); both skew-symmetric. */
    auvmpc_real_t cp[4];
    auvmpc_real_t c03, c04, c14, c23;
    auvmpc_model_c_couplings(v, nu, cp);
    c03 = cp[0];
    c04 = cp[1];
    c14 = cp[2];
    c23 = cp[3];
    auvmpc_model_zero(c_out);
    c_out[0 * N + 3] = c03;
    c_out[0 * N + 4] = c04;
    c_out[1 * N + 4] = c14;
    c_out[2 * N + 3] = c23;
    c_out[3 * N + 0] = -c03;
    c_out[3 * N + 2] = -c23;
    c_out[4 * N + 0] = -c04;
    c_out[4 * N + 1] = -c14;
#ifndef AUVMPC_INNER_FAST_ONLY
    if (v->zg != 0) {
        /* C_RB of a CG zg below the origin, roll rate zero: m zg (q r) in
         * sway, -m zg q^2 in heave, m zg (w q - v r) in pitch, skew-symmetric. */
        const auvmpc_real_t mz = v->m * v->zg;
        c_out[1 * N + 3] = mz * nu[4];
        c_out[3 * N + 1] = -(mz * nu[4]);
        c_out[2 * N + 3] = -(mz * nu[3]);
        c_out[3 * N + 2] = mz * nu[3];
    }
#endif
}

void auvmpc_model_d(const auvmpc_vehicle_t *v, const auvmpc_real_t nu[AUVMPC_NDOF],
                    auvmpc_real_t d_out[AUVMPC_NDOF * AUVMPC_NDOF])
{
    int i;
    auvmpc_model_zero(d_out);
    for (i = 0; i < N; ++i) {
        d_out[i * N + i] = v->d_lin[i] + v->d_quad[i] * AUVMPC_FABSR(nu[i]);
    }
}

void auvmpc_model_g(const auvmpc_vehicle_t *v, const auvmpc_real_t eta[AUVMPC_NDOF],
                    auvmpc_real_t g_out[AUVMPC_NDOF])
{
    int i;
    for (i = 0; i < N; ++i) {
        g_out[i] = 0;
    }
    g_out[3] = v->w_gml * AUVMPC_SIN(eta[3]);
}

void auvmpc_model_current_body(const auvmpc_real_t eta[AUVMPC_NDOF], const auvmpc_real_t v_c_ned[3],
                               auvmpc_real_t nu_c_out[AUVMPC_NDOF])
{
    auvmpc_real_t sc[4];
    sc[0] = AUVMPC_SIN(eta[3]);
    sc[1] = AUVMPC_COS(eta[3]);
    sc[2] = AUVMPC_SIN(eta[4]);
    sc[3] = AUVMPC_COS(eta[4]);
    auvmpc_model_current_body_sc(sc, v_c_ned, nu_c_out);
}

void auvmpc_model_current_body_sc(const auvmpc_real_t sc[4], const auvmpc_real_t v_c_ned[3],
                                  auvmpc_real_t nu_c_out[AUVMPC_NDOF])
{
    const auvmpc_real_t st = sc[0];
    const auvmpc_real_t ct = sc[1];
    const auvmpc_real_t sp = sc[2];
    const auvmpc_real_t cp = sc[3];
    /* Horizontal current in the heading frame, then pitched: J1^T v_c. */
    const auvmpc_real_t along = cp * v_c_ned[0] + sp * v_c_ned[1];
    nu_c_out[0] = ct * along - st * v_c_ned[2];
    nu_c_out[1] = -sp * v_c_ned[0] + cp * v_c_ned[1];
    nu_c_out[2] = st * along + ct * v_c_ned[2];
    nu_c_out[3] = 0;
    nu_c_out[4] = 0;
}

auvmpc_real_t auvmpc_wrap_pi(auvmpc_real_t angle)
{
    const auvmpc_real_t two_pi = AUVMPC_R(6.283185307179586);
    const auvmpc_real_t pi = AUVMPC_R(3.141592653589793);
    auvmpc_real_t a;
    if (!auvmpc_model_finite(angle)) {
        return angle;
    }
    if (angle > AUVMPC_R(-3.0) && angle < AUVMPC_R(3.0)) {
        /* (angle + pi) / 2 pi is in (0.02, 0.98): the floor is 0 and the
         * formula below gives angle itself; the common case (differences of
         * consecutive headings) skips floor and the division. */
        return angle;
    }
    a = angle - two_pi * AUVMPC_FLOOR((angle + pi) / two_pi);
    /* a is in [-pi, pi) up to rounding; map the closed end to +pi. */
    if (a <= -pi) {
        a += two_pi;
    } else if (a > pi) {
        a -= two_pi;
    }
    return a;
}
