/*
 * The inner model over one sample (docs/mpc.md, "Discretisation"):
 * explicit Euler and the trapezoidal (Tustin) model, kept factorised, with
 * the kernels that apply them to the condensing's row blocks.
 */
#include "inner_model.h"
#include "model_couplings.h"
#include "realmath.h"
#include "mpc_internal.h"
#include "auvmpc/vehicles.h"


/* auvmpc_mpc_inner_model for Euler, the same values entry by entry: C(v)
 * (eqs. 6, 7) and D(v) written out as auvmpc_model_c and auvmpc_model_d
 * give them, so that K = M^-1 (C + D) has its 13 structural nonzeros only
 * (the zeros of A stay zeros). */
static void auvmpc_mpc_inner_model_euler(const auvmpc_controller_t *ctl, const auvmpc_real_t v[N],
                                         auvmpc_real_t a[N * N], auvmpc_real_t bm[N * N], bool zeros,
                                         auvmpc_real_t h)
{
    const auvmpc_vehicle_t *vh = &ctl->vehicle;
    const auvmpc_real_t ts = ctl->settings.ts;
    auvmpc_real_t cp[4];
    auvmpc_real_t c03, c04, c14, c23;
    auvmpc_real_t hm[N];
    auvmpc_model_c_couplings(vh, v, cp);
    c03 = cp[0];
    c04 = cp[1];
    c14 = cp[2];
    c23 = cp[3];
    hm[0] = h * ctl->cache.minv[0];
    hm[1] = h * ctl->cache.minv[1];
    hm[2] = h * ctl->cache.minv[2];
    hm[3] = h * ctl->cache.minv[3];
    hm[4] = h * ctl->cache.minv[4];
    /* The constant entries (B's zeros and diagonal, A's zeros) only when
     * the arrays are new: along a prediction they keep them. */
    if (zeros) {
        bm[0] = ts * ctl->cache.minv[0];
        bm[1] = 0;
        bm[2] = 0;
        bm[3] = 0;
        bm[4] = 0;
        bm[5] = 0;
        bm[6] = ts * ctl->cache.minv[1];
        bm[7] = 0;
        bm[8] = 0;
        bm[9] = 0;
        bm[10] = 0;
        bm[11] = 0;
        bm[12] = ts * ctl->cache.minv[2];
        bm[13] = 0;
        bm[14] = 0;
        bm[15] = 0;
        bm[16] = 0;
        bm[17] = 0;
        bm[18] = ts * ctl->cache.minv[3];
        bm[19] = 0;
        bm[20] = 0;
        bm[21] = 0;
        bm[22] = 0;
        bm[23] = 0;
        bm[24] = ts * ctl->cache.minv[4];
        a[0 * N + 1] = 0;
        a[0 * N + 2] = 0;
        a[1 * N + 0] = 0;
        a[1 * N + 2] = 0;
        a[1 * N + 3] = 0;
        a[2 * N + 0] = 0;
        a[2 * N + 1] = 0;
        a[2 * N + 4] = 0;
        a[3 * N + 1] = 0;
        a[3 * N + 4] = 0;
        a[4 * N + 2] = 0;
        a[4 * N + 3] = 0;
    }
    a[0 * N + 3] = -(hm[0] * c03);
    a[0 * N + 4] = -(hm[0] * c04);
    a[1 * N + 4] = -(hm[1] * c14);
    a[2 * N + 3] = -(hm[2] * c23);
    a[3 * N + 0] = -(hm[3] * -c03);
    a[3 * N + 2] = -(hm[3] * -c23);
    a[4 * N + 0] = -(hm[4] * -c04);
    a[4 * N + 1] = -(hm[4] * -c14);
    /* The diagonal, DOF by DOF: 1 - Ts M^-1 D(v) */
#define AUVMPC_EULER_DIAG(r)                                                          \
    do {                                                                              \
        const auvmpc_real_t d = vh->d_lin[r] + vh->d_quad[r] * AUVMPC_FABSR(v[r]);   \
        const auvmpc_real_t hk = hm[r] * d;                                           \
        a[(r) * N + (r)] = -hk;                                                       \
        a[(r) * N + (r)] += 1;                                                        \
    } while (0)
    AUVMPC_EULER_DIAG(0);
    AUVMPC_EULER_DIAG(1);
    AUVMPC_EULER_DIAG(2);
    AUVMPC_EULER_DIAG(3);
    AUVMPC_EULER_DIAG(4);
#undef AUVMPC_EULER_DIAG
}

/* mat <- P^-1 mat for the 5 x ncol matrix mat (leading dimension ld): per
 * column 8 multiply-adds and 5 multiplies. */
void auvmpc_mpc_tustin_solve(const auvmpc_mpc_tustin_lu_t *lu, auvmpc_real_t *mat, int ld, int ncol)
{
    /* The factor in locals: mat's stores cannot then force reloads. */
    const auvmpc_real_t l41 = lu->l41, l32 = lu->l32, l03 = lu->l03, l04 = lu->l04;
    const auvmpc_real_t p30 = lu->p30, p40 = lu->p40, p14 = lu->p14, p23 = lu->p23;
    const auvmpc_real_t i00 = lu->i00, i11 = lu->i11, i22 = lu->i22, i33 = lu->i33, i44 = lu->i44;
    auvmpc_real_t *m0 = mat;
    auvmpc_real_t *m1 = mat + ld;
    auvmpc_real_t *m2 = mat + 2 * ld;
    auvmpc_real_t *m3 = mat + 3 * ld;
    auvmpc_real_t *m4 = mat + 4 * ld;
    int col;
    for (col = 0; col < ncol; ++col) {
        const auvmpc_real_t w1 = m1[col];
        const auvmpc_real_t w2 = m2[col];
        const auvmpc_real_t w4 = m4[col] - l41 * w1;
        const auvmpc_real_t w3 = m3[col] - l32 * w2;
        const auvmpc_real_t y0 = (m0[col] - l03 * w3 - l04 * w4) * i00;
        const auvmpc_real_t y3 = (w3 - p30 * y0) * i33;
        const auvmpc_real_t y4 = (w4 - p40 * y0) * i44;
        m0[col] = y0;
        m1[col] = (w1 - p14 * y4) * i11;
        m2[col] = (w2 - p23 * y3) * i22;
        m3[col] = y3;
        m4[col] = y4;
    }
}

/* The inner model over one sample, linearised at the velocity v:
 * nu_r(k+1) = A nu_r(k) + B (tau(k) - g), K = M^-1 (C(v) + D(v)).
 * Euler: A = I - Ts K, B = Ts M^-1 (a, bm). Tustin: A = P^-1 (I - Ts/2 K),
 * B = P^-1 Ts M^-1 with P = I + Ts/2 K, kept factorised: a and bm get the
 * numerators I - Ts/2 K and Ts M^-1 (Euler's pattern), *lu the factor of P,
 * and the callers apply P^-1 after a and bm. P needs no pivoting: M^1/2 P
 * M^-1/2 = I + Ts/2 M^-1/2 (C + D) M^-1/2 has the symmetric part
 * I + Ts/2 M^-1/2 D M^-1/2 >= I (C is skew-symmetric, D >= 0), so every pivot
 * of the elimination, in any order, is at least 1. */
void auvmpc_mpc_inner_model(const auvmpc_controller_t *ctl, const auvmpc_real_t v[N], auvmpc_real_t a[N * N],
                                   auvmpc_real_t bm[N * N], auvmpc_mpc_tustin_lu_t *lu, bool first)
{
    auvmpc_real_t p11, p22, p33, p44, p00;
    auvmpc_real_t p03, p04, p32, p41;
    const bool tustin = ctl->settings.inner_disc == AUVMPC_DISC_TUSTIN;
#ifndef AUVMPC_INNER_FAST_ONLY
    if (ctl->cache.inner_generic) {
        auvmpc_mpc_inner_model_dense(ctl, v, a, bm, tustin);
        return;
    }
#endif
    /* Euler's pattern, I - h K, rewritten on every call in its varying
     * entries and on the first in the rest (zeros, Ts M^-1): h = Ts gives
     * Euler's A, h = Ts/2 the trapezoidal numerator I - Ts/2 K, and then
     * P = I + Ts/2 K = 2 I - a. */
    auvmpc_mpc_inner_model_euler(ctl, v, a, bm, first, tustin ? ctl->settings.ts * AUVMPC_R(0.5) : ctl->settings.ts);
    if (!tustin) {
        return;
    }
    p00 = 2 - a[0];
    p11 = 2 - a[6];
    p22 = 2 - a[12];
    p33 = 2 - a[18];
    p44 = 2 - a[24];
    p03 = -a[3];
    p04 = -a[4];
    lu->p14 = -a[9];
    lu->p23 = -a[13];
    lu->p30 = -a[15];
    p32 = -a[17];
    lu->p40 = -a[20];
    p41 = -a[21];
    lu->i11 = 1 / p11;
    lu->i22 = 1 / p22;
    lu->l41 = p41 * lu->i11;
    lu->l32 = p32 * lu->i22;
    p44 -= lu->l41 * lu->p14;
    p33 -= lu->l32 * lu->p23;
    lu->i33 = 1 / p33;
    lu->i44 = 1 / p44;
    lu->l03 = p03 * lu->i33;
    lu->l04 = p04 * lu->i44;
    p00 -= lu->l03 * lu->p30 + lu->l04 * lu->p40;
    lu->i00 = 1 / p00;
}

/* mat <- A mat for the 5 x ncol matrix mat (leading dimension ld), in place
 * column by column, for an A of auvmpc_mpc_inner_model_euler's pattern (Euler's
 * A, or the trapezoidal model's numerator I - Ts/2 K): only its 13 structural
 * nonzeros. */
void auvmpc_mpc_left_mul_a_euler(const auvmpc_real_t a[N * N], auvmpc_real_t *mat, int ld, int ncol)
{
    const auvmpc_real_t a00 = a[0], a03 = a[3], a04 = a[4];
    const auvmpc_real_t a11 = a[6], a14 = a[9];
    const auvmpc_real_t a22 = a[12], a23 = a[13];
    const auvmpc_real_t a30 = a[15], a32 = a[17], a33 = a[18];
    const auvmpc_real_t a40 = a[20], a41 = a[21], a44 = a[24];
    auvmpc_real_t *m0 = mat;
    auvmpc_real_t *m1 = mat + ld;
    auvmpc_real_t *m2 = mat + 2 * ld;
    auvmpc_real_t *m3 = mat + 3 * ld;
    auvmpc_real_t *m4 = mat + 4 * ld;
    int col;
    for (col = 0; col < ncol; ++col) {
        const auvmpc_real_t x0 = m0[col];
        const auvmpc_real_t x1 = m1[col];
        const auvmpc_real_t x2 = m2[col];
        const auvmpc_real_t x3 = m3[col];
        const auvmpc_real_t x4 = m4[col];
        m0[col] = a00 * x0 + a03 * x3 + a04 * x4;
        m1[col] = a11 * x1 + a14 * x4;
        m2[col] = a22 * x2 + a23 * x3;
        m3[col] = a30 * x0 + a32 * x2 + a33 * x3;
        m4[col] = a40 * x0 + a41 * x1 + a44 * x4;
    }
}

#ifdef AUVMPC_INNER_FAST_ONLY
/* A build with the fast kernels only (the Cortex-M4F image, for flash): every
 * vehicle it accepts fits their mask (auvmpc_vehicle_check refuses zg != 0). */
void auvmpc_mpc_inner_model_cache(auvmpc_controller_t *ctl)
{
    ctl->cache.inner_generic = 0;
}
#else
/* ------------------------------------------------ the generic dense path */

/* x <- P^-1 x for the 5 x ncol matrix x (leading dimension ld), P given
 * factorised in place by auvmpc_mpc_dense_lu (unit lower L below the
 * diagonal, U on and above it; no pivoting: see auvmpc_mpc_inner_model). */
static void auvmpc_mpc_dense_lu_solve(const auvmpc_real_t lu[N * N], auvmpc_real_t *x, int ld, int ncol)
{
    int col, i, k;
    for (col = 0; col < ncol; ++col) {
        for (i = 1; i < N; ++i) {
            auvmpc_real_t s = x[i * ld + col];
            for (k = 0; k < i; ++k) {
                s -= lu[i * N + k] * x[k * ld + col];
            }
            x[i * ld + col] = s;
        }
        for (i = N - 1; i >= 0; --i) {
            auvmpc_real_t s = x[i * ld + col];
            for (k = i + 1; k < N; ++k) {
                s -= lu[i * N + k] * x[k * ld + col];
            }
            x[i * ld + col] = s / lu[i * N + i];
        }
    }
}

/* p <- its LU factors in place (Doolittle, no pivoting). */
static void auvmpc_mpc_dense_lu(auvmpc_real_t p[N * N])
{
    int i, j, k;
    for (k = 0; k < N; ++k) {
        for (i = k + 1; i < N; ++i) {
            const auvmpc_real_t l = p[i * N + k] / p[k * N + k];
            p[i * N + k] = l;
            for (j = k + 1; j < N; ++j) {
                p[i * N + j] -= l * p[k * N + j];
            }
        }
    }
}

void auvmpc_mpc_inner_model_cache(auvmpc_controller_t *ctl)
{
    auvmpc_real_t m[N * N];
    int i;
    ctl->cache.inner_generic = auvmpc_vehicle_fits_kernels(&ctl->vehicle) ? 0 : 1;
    /* M^-1 in full (M is SPD: auvmpc_vehicle_check), for the generic path */
    auvmpc_model_m(&ctl->vehicle, m);
    auvmpc_mpc_dense_lu(m);
    for (i = 0; i < N * N; ++i) {
        ctl->cache.minv_full[i] = (i % (N + 1)) == 0 ? 1 : 0;
    }
    auvmpc_mpc_dense_lu_solve(m, ctl->cache.minv_full, N, N);
}

/* The generic inner model: A and B in full from the model's functions,
 * K = M^-1 (C(v) + D(v)) (auvmpc_model_c, _d; M^-1 from the cache).
 * Euler: A = I - Ts K, B = Ts M^-1. Tustin: A = P^-1 (I - Ts/2 K),
 * B = P^-1 Ts M^-1, P = I + Ts/2 K, formed here (the callers apply nothing
 * after). About 1 400 flops (Tustin). */
void auvmpc_mpc_inner_model_dense(const auvmpc_controller_t *ctl, const auvmpc_real_t v[N], auvmpc_real_t a[N * N],
                                  auvmpc_real_t bm[N * N], bool tustin)
{
    const auvmpc_real_t ts = ctl->settings.ts;
    const auvmpc_real_t h = tustin ? ts * AUVMPC_R(0.5) : ts;
    const auvmpc_real_t *mi = ctl->cache.minv_full;
    auvmpc_real_t cd[N * N];
    auvmpc_real_t dm[N * N];
    auvmpc_real_t p[N * N];
    int i, j, k;
    auvmpc_model_c(&ctl->vehicle, v, cd);
    auvmpc_model_d(&ctl->vehicle, v, dm);
    for (i = 0; i < N * N; ++i) {
        cd[i] += dm[i];
    }
    for (i = 0; i < N; ++i) {
        for (j = 0; j < N; ++j) {
            auvmpc_real_t kij = 0;
            for (k = 0; k < N; ++k) {
                kij += mi[i * N + k] * cd[k * N + j];
            }
            a[i * N + j] = (i == j ? 1 : 0) - h * kij;
            p[i * N + j] = (i == j ? 1 : 0) + h * kij;
            bm[i * N + j] = ts * mi[i * N + j];
        }
    }
    if (!tustin) {
        return;
    }
    auvmpc_mpc_dense_lu(p);
    auvmpc_mpc_dense_lu_solve(p, a, N, N);
    auvmpc_mpc_dense_lu_solve(p, bm, N, N);
}

void auvmpc_mpc_left_mul_a_dense(const auvmpc_real_t a[N * N], auvmpc_real_t *mat, int ld, int ncol)
{
    int col, i, k;
    for (col = 0; col < ncol; ++col) {
        auvmpc_real_t x[N];
        for (k = 0; k < N; ++k) {
            x[k] = mat[k * ld + col];
        }
        for (i = 0; i < N; ++i) {
            auvmpc_real_t s = 0;
            for (k = 0; k < N; ++k) {
                s += a[i * N + k] * x[k];
            }
            mat[i * ld + col] = s;
        }
    }
}
#endif /* AUVMPC_INNER_FAST_ONLY */
