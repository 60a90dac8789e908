/**
 * @file linalg.h
 * @brief Internal dense linear algebra of the core library: Cholesky factor,
 *        triangular inverse, dot products and Givens rotations.
 *
 * Not part of the public API. Matrices are row-major with an explicit leading
 * dimension. No memory beyond the arguments; every loop is bounded by the
 * dimensions passed in.
 */
#ifndef AUVMPC_LINALG_H
#define AUVMPC_LINALG_H

#include <math.h>

#include "auvmpc/config.h"

#if defined(AUVMPC_SINGLE_PRECISION) && defined(__ARM_FP) && ((__ARM_FP & 4) != 0)
/* The FPU's square root (IEEE, correctly rounded: the bits of sqrtf, NaN
 * for a negative argument as well) without the library call and its errno
 * check, about 15 instructions each on the Cortex-M4F. */
static inline float auvmpc_la_vsqrt(float v)
{
    float r;
    __asm__("vsqrt.f32 %0, %1" : "=t"(r) : "t"(v));
    return r;
}
#define AUVMPC_SQRT(v) auvmpc_la_vsqrt(v)
#define AUVMPC_FABS(v) fabsf(v)
#elif defined(AUVMPC_SINGLE_PRECISION)
#define AUVMPC_SQRT(v) sqrtf(v)
#define AUVMPC_FABS(v) fabsf(v)
#else
#define AUVMPC_SQRT(v) sqrt(v)
#define AUVMPC_FABS(v) fabs(v)
#endif

/** True when v is neither NaN nor infinite. */
#define AUVMPC_IS_FINITE(v) (isfinite(v) != 0)

/**
 * Dot product of a and b (n entries, unit stride). 2n flops.
 * Four partial sums break the chain of dependent additions (the compiler may
 * not reorder them without -ffast-math); the order of the additions is fixed
 * by the code, so the result is the same on every target. Inline: it is the
 * innermost loop of the solver, and a position-independent build would
 * otherwise call it through the PLT.
 */
static inline auvmpc_real_t auvmpc_la_dot(const auvmpc_real_t *a, const auvmpc_real_t *b, int n)
{
    /* Pointer walks rather than int indices: the loop stays tight even when
     * built with -fwrapv (Python's extension flags), which forbids widening
     * an int index. */
    auvmpc_real_t s0 = AUVMPC_R(0.0), s1 = AUVMPC_R(0.0), s2 = AUVMPC_R(0.0), s3 = AUVMPC_R(0.0);
    const auvmpc_real_t *end4 = a + (n / 4) * 4;
    const auvmpc_real_t *end = a + (n > 0 ? n : 0);
    for (; a < end4; a += 4, b += 4) {
        s0 += a[0] * b[0];
        s1 += a[1] * b[1];
        s2 += a[2] * b[2];
        s3 += a[3] * b[3];
    }
    for (; a < end; ++a, ++b) {
        s0 += *a * *b;
    }
    return (s0 + s1) + (s2 + s3);
}

/**
 * Two dot products sharing b: *r0 = auvmpc_la_dot(a0, b, n) and
 * *r1 = auvmpc_la_dot(a1, b, n), bit for bit (the same four partial sums in
 * the same order), with each load of b serving both. 4n flops.
 */
static inline void auvmpc_la_dot2(const auvmpc_real_t *a0, const auvmpc_real_t *a1,
                                  const auvmpc_real_t *b, int n, auvmpc_real_t *r0, auvmpc_real_t *r1)
{
    auvmpc_real_t s0 = AUVMPC_R(0.0), s1 = AUVMPC_R(0.0), s2 = AUVMPC_R(0.0), s3 = AUVMPC_R(0.0);
    auvmpc_real_t t0 = AUVMPC_R(0.0), t1 = AUVMPC_R(0.0), t2 = AUVMPC_R(0.0), t3 = AUVMPC_R(0.0);
    const auvmpc_real_t *end4 = b + (n / 4) * 4;
    const auvmpc_real_t *end = b + (n > 0 ? n : 0);
    for (; b < end4; a0 += 4, a1 += 4, b += 4) {
        auvmpc_real_t b0 = b[0], b1 = b[1], b2 = b[2], b3 = b[3];
        s0 += a0[0] * b0;
        s1 += a0[1] * b1;
        s2 += a0[2] * b2;
        s3 += a0[3] * b3;
        t0 += a1[0] * b0;
        t1 += a1[1] * b1;
        t2 += a1[2] * b2;
        t3 += a1[3] * b3;
    }
    for (; b < end; ++a0, ++a1, ++b) {
        s0 += *a0 * *b;
        t0 += *a1 * *b;
    }
    *r0 = (s0 + s1) + (s2 + s3);
    *r1 = (t0 + t1) + (t2 + t3);
}

/** Euclidean norm of a (n entries), rescaled when the plain sum of squares
 *  would overflow or underflow. The result is NaN or Inf exactly when an
 *  entry is, so it doubles as a finiteness check. 2n flops (5n when rescaled). */
auvmpc_real_t auvmpc_la_norm(const auvmpc_real_t *a, int n);

/** The norms of two rows a0 and a1 (n entries each), bit for bit those of
 *  auvmpc_la_norm, every entry loaded once. 4n flops (more when rescaled). */
void auvmpc_la_norm2(const auvmpc_real_t *a0, const auvmpc_real_t *a1, int n, auvmpc_real_t *r0,
                     auvmpc_real_t *r1);

/**
 * Cholesky factor A = L L' in place: reads the lower triangle of the n x n
 * matrix a (leading dimension lda) and writes L into it; the strict upper
 * triangle is neither read nor written (auvmpc_la_lower_inverse_transpose
 * does not read it either).
 * @param rel_tol a pivot below rel_tol * max_i |A_ii| (or not positive)
 *        means A is not numerically positive definite.
 * @return 0 on success, -1 when A is not positive definite (a is then
 *         partially overwritten). n^3/3 flops.
 */
int auvmpc_la_cholesky(auvmpc_real_t *a, int n, int lda, auvmpc_real_t rel_tol);

/**
 * Replace the transpose: from a lower triangular L with a positive diagonal
 * (as left by auvmpc_la_cholesky) compute the upper triangular L^-T in place.
 * n^3/3 flops.
 */
void auvmpc_la_lower_inverse_transpose(auvmpc_real_t *a, int n, int lda);

/**
 * Givens rotation that maps (a, b) to (rho, 0) with rho = hypot(a, b) >= 0:
 * [c s; -s c] [a; b] = [rho; 0]. Computed without overflow. 6 flops + sqrt.
 */
void auvmpc_la_givens(auvmpc_real_t a, auvmpc_real_t b, auvmpc_real_t *c, auvmpc_real_t *s,
                      auvmpc_real_t *rho);

/**
 * Apply the rotation of auvmpc_la_givens to two columns j and j+1 of an
 * nrow-row matrix (leading dimension lda): col_j <- c col_j + s col_j+1,
 * col_j+1 <- -s col_j + c col_j+1. 6 nrow flops.
 */
void auvmpc_la_rotate_columns(auvmpc_real_t *a, int nrow, int lda, int j, auvmpc_real_t c,
                              auvmpc_real_t s);

/**
 * A sweep of rotations on adjacent columns of an nrow-row matrix (leading
 * dimension lda): for j = top down to lo + 1, the rotation (c[j], s[j]) of
 * auvmpc_la_rotate_columns on columns j-1 and j. Bit for bit the same as
 * those calls in that order, walking each row once (the running column in a
 * register). 0 <= lo <= top < lda. 6 nrow (top - lo) flops.
 */
void auvmpc_la_rotate_sweep(auvmpc_real_t *a, int nrow, int lda, int lo, int top,
                            const auvmpc_real_t *c, const auvmpc_real_t *s);

#endif /* AUVMPC_LINALG_H */
