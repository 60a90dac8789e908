/*
 * Private to the core (firmware/src): the couplings of C(nu) that
 * auvmpc_model_c (model.c) and the inner loop's written-out Euler model
 * (inner_model.c) share, so that both compute them with the same operations.
 * (Not in the public model.h: cffi's cdef does not take function bodies.)
 */
#ifndef AUVMPC_MODEL_COUPLINGS_H
#define AUVMPC_MODEL_COUPLINGS_H

#include "auvmpc/model.h"

/**
 * The four couplings of C(nu) = C_RB + C_A (eqs. 6, 7), which
 * auvmpc_model_c places skew-symmetrically: c[0] = C_03 = (m - Z_wdot) w,
 * c[1] = C_04 = -(m - Y_vdot) v, c[2] = C_14 = (m - X_udot) u,
 * c[3] = C_23 = -(m - X_udot) u (the products written as m w - Z_wdot w, ...:
 * every user gets the same bits). O(1).
 */
static inline void auvmpc_model_c_couplings(const auvmpc_vehicle_t *v, const auvmpc_real_t nu[AUVMPC_NDOF],
                                            auvmpc_real_t c[4])
{
    c[0] = v->m * nu[2] - v->z_wdot * nu[2];
    c[1] = -v->m * nu[1] + v->y_vdot * nu[1];
    c[2] = v->m * nu[0] - v->x_udot * nu[0];
    c[3] = -v->m * nu[0] + v->x_udot * nu[0];
}

#endif /* AUVMPC_MODEL_COUPLINGS_H */
