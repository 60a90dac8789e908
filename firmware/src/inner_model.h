/*
 * Private to the core (firmware/src): the inner model over one sample
 * (inner_model.c; docs/mpc.md, "Discretisation"), for the inner loop's build
 * (inner.c) and the current estimate's one-step prediction (current.c).
 *
 * nu_r(k+1) = A nu_r(k) + B (tau(k) - g), K = M^-1 (C(v) + D(v)) at the
 * velocity v. Euler: A = I - Ts K, B = Ts M^-1. Tustin: A = P^-1 (I - Ts/2 K),
 * B = P^-1 Ts M^-1 with P = I + Ts/2 K, kept factorised: the arrays a and bm
 * hold Euler's pattern (the numerators), the callers apply P^-1 after them.
 */
#ifndef AUVMPC_INNER_MODEL_H
#define AUVMPC_INNER_MODEL_H

#include "auvmpc/mpc.h"

/* The trapezoidal model's P = I + Ts/2 K factorised along its couplings
 * (C couples surge with pitch and yaw rate, sway with yaw rate, heave with
 * pitch rate: a tree, so eliminating sway, heave, pitch rate, yaw rate, then
 * surge fills nothing in): what auvmpc_mpc_tustin_solve needs. */
typedef struct {
    auvmpc_real_t l41, l32, l03, l04;  /* multipliers */
    auvmpc_real_t p30, p40, p14, p23;  /* the couplings left in U */
    auvmpc_real_t i00, i11, i22, i33, i44; /* inverse pivots (every pivot >= 1, see below) */
} auvmpc_mpc_tustin_lu_t;

/**
 * The inner model of ctl linearised at v into a (A, or Tustin's numerator)
 * and bm (B, or its numerator Ts M^-1), 5 x 5 row-major, and with Tustin the
 * factor of P into *lu. first: write the constant entries too (new arrays);
 * along a prediction they keep them. O(1).
 */
void auvmpc_mpc_inner_model(const auvmpc_controller_t *ctl, const auvmpc_real_t v[AUVMPC_NDOF],
                            auvmpc_real_t a[AUVMPC_NDOF * AUVMPC_NDOF], auvmpc_real_t bm[AUVMPC_NDOF * AUVMPC_NDOF],
                            auvmpc_mpc_tustin_lu_t *lu, bool first);

/**
 * The cache of the generic path (controller init): whether the vehicle's
 * model fits the kernels' masks (auvmpc_vehicle_fits_kernels; if not,
 * ctl->cache.inner_generic = 1 and auvmpc_mpc_inner_model takes the dense
 * path) and M^-1 in full. About 300 flops, once.
 */
void auvmpc_mpc_inner_model_cache(auvmpc_controller_t *ctl);

/**
 * The generic inner model at v: A and B (Euler's, or Tustin's with P^-1
 * applied) in full, 5 x 5 row-major, from auvmpc_model_c and _d and the
 * cached M^-1. What auvmpc_mpc_inner_model gives for a vehicle outside the
 * kernels' masks. About 1 400 flops.
 */
void auvmpc_mpc_inner_model_dense(const auvmpc_controller_t *ctl, const auvmpc_real_t v[AUVMPC_NDOF],
                                  auvmpc_real_t a[AUVMPC_NDOF * AUVMPC_NDOF],
                                  auvmpc_real_t bm[AUVMPC_NDOF * AUVMPC_NDOF], bool tustin);

/** mat <- A mat for a dense 5 x 5 A and the 5 x ncol matrix mat (leading
 *  dimension ld), in place: 25 multiply-adds per column. */
void auvmpc_mpc_left_mul_a_dense(const auvmpc_real_t a[AUVMPC_NDOF * AUVMPC_NDOF], auvmpc_real_t *mat, int ld,
                                 int ncol);

void auvmpc_mpc_left_mul_a_euler(const auvmpc_real_t a[AUVMPC_NDOF * AUVMPC_NDOF], auvmpc_real_t *mat, int ld,
                                 int ncol); /* documented below */

/** Whether the callers apply P^-1 after a and bm: Tustin on the fast
 *  kernels (the generic path hands out A and B themselves). O(1). */
static inline bool auvmpc_mpc_inner_factored(const auvmpc_controller_t *ctl)
{
    return ctl->settings.inner_disc == AUVMPC_DISC_TUSTIN && !ctl->cache.inner_generic;
}

/** mat <- A mat with the kernel that fits the model: the 13-nonzero one
 *  (auvmpc_mpc_left_mul_a_euler) or the dense one. */
static inline void auvmpc_mpc_left_mul_a(const auvmpc_controller_t *ctl, const auvmpc_real_t a[AUVMPC_NDOF * AUVMPC_NDOF],
                                         auvmpc_real_t *mat, int ld, int ncol)
{
#ifndef AUVMPC_INNER_FAST_ONLY
    if (ctl->cache.inner_generic) {
        auvmpc_mpc_left_mul_a_dense(a, mat, ld, ncol);
        return;
    }
#else
    (void)ctl;
#endif
    auvmpc_mpc_left_mul_a_euler(a, mat, ld, ncol);
}

/** mat <- P^-1 mat for the 5 x ncol matrix mat (leading dimension ld): per
 *  column 8 multiply-adds and 5 multiplies. */
void auvmpc_mpc_tustin_solve(const auvmpc_mpc_tustin_lu_t *lu, auvmpc_real_t *mat, int ld, int ncol);

/** mat <- A mat for the 5 x ncol matrix mat (leading dimension ld), in place,
 *  for an A of Euler's pattern (Euler's A or Tustin's numerator): its 13
 *  structural nonzeros only. */
void auvmpc_mpc_left_mul_a_euler(const auvmpc_real_t a[AUVMPC_NDOF * AUVMPC_NDOF], auvmpc_real_t *mat, int ld,
                                 int ncol);


/* The trapezoidal model's tail step in one pass: mat <- P^-1 (N mat + [0
 * diag(bs)]) for the 5 x 2N basis [Phi Psi] (leading dimension 2N), N the
 * numerator I - Ts/2 K (auvmpc_mpc_left_mul_a_euler's 13 nonzeros) and bs
 * the diagonal of Ts M^-1 diag(du_max): the same operations, in the same
 * order, as left_mul_a_euler, the diagonal add and auvmpc_mpc_tustin_solve
 * one after the other, each column loaded and stored once. */
static inline void auvmpc_mpc_tustin_tail_step(const auvmpc_real_t a[AUVMPC_NDOF * AUVMPC_NDOF], const auvmpc_mpc_tustin_lu_t *lu,
                                        const auvmpc_real_t bs[AUVMPC_NDOF], auvmpc_real_t *mat)
{
    const auvmpc_real_t a00 = a[0], a03 = a[3], a04 = a[4];
    const auvmpc_real_t a11 = a[6], a14 = a[9];
    const auvmpc_real_t a22 = a[12], a23 = a[13];
    const auvmpc_real_t a30 = a[15], a32 = a[17], a33 = a[18];
    const auvmpc_real_t a40 = a[20], a41 = a[21], a44 = a[24];
    const auvmpc_real_t l41 = lu->l41, l32 = lu->l32, l03 = lu->l03, l04 = lu->l04;
    const auvmpc_real_t p30 = lu->p30, p40 = lu->p40, p14 = lu->p14, p23 = lu->p23;
    const auvmpc_real_t i00 = lu->i00, i11 = lu->i11, i22 = lu->i22, i33 = lu->i33, i44 = lu->i44;
    auvmpc_real_t *m0 = mat;
    auvmpc_real_t *m1 = mat + 2 * AUVMPC_NDOF;
    auvmpc_real_t *m2 = mat + 4 * AUVMPC_NDOF;
    auvmpc_real_t *m3 = mat + 6 * AUVMPC_NDOF;
    auvmpc_real_t *m4 = mat + 8 * AUVMPC_NDOF;
    int col;
    for (col = 0; col < 2 * AUVMPC_NDOF; ++col) {
        const auvmpc_real_t x0 = m0[col];
        const auvmpc_real_t x1 = m1[col];
        const auvmpc_real_t x2 = m2[col];
        const auvmpc_real_t x3 = m3[col];
        const auvmpc_real_t x4 = m4[col];
        auvmpc_real_t v0 = a00 * x0 + a03 * x3 + a04 * x4;
        auvmpc_real_t v1 = a11 * x1 + a14 * x4;
        auvmpc_real_t v2 = a22 * x2 + a23 * x3;
        auvmpc_real_t v3 = a30 * x0 + a32 * x2 + a33 * x3;
        auvmpc_real_t v4 = a40 * x0 + a41 * x1 + a44 * x4;
        if (col >= AUVMPC_NDOF) {
            switch (col - AUVMPC_NDOF) {
            case 0: v0 += bs[0]; break;
            case 1: v1 += bs[1]; break;
            case 2: v2 += bs[2]; break;
            case 3: v3 += bs[3]; break;
            default: v4 += bs[4]; break;
            }
        }
        {
            const auvmpc_real_t w4 = v4 - l41 * v1;
            const auvmpc_real_t w3 = v3 - l32 * v2;
            const auvmpc_real_t y0 = (v0 - l03 * w3 - l04 * w4) * i00;
            const auvmpc_real_t y3 = (w3 - p30 * y0) * i33;
            const auvmpc_real_t y4 = (w4 - p40 * y0) * i44;
            m0[col] = y0;
            m1[col] = (v1 - p14 * y4) * i11;
            m2[col] = (v2 - p23 * y3) * i22;
            m3[col] = y3;
            m4[col] = y4;
        }
    }
}

#endif /* AUVMPC_INNER_MODEL_H */
