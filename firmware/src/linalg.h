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

/*
 * The dot products (linalg_dot.h), the innermost loops of the solver. A
 * speed build (-O2: host, cffi) inlines them into every caller, so they are
 * static inline, and a position-independent build does not call them
 * through the PLT. A size build (-Os: the Cortex-M4F) calls them anyway, so
 * there they are external, one copy in linalg.c for every file of the
 * solver instead of one per file; the same code and sums either way.
 */
#if defined(__OPTIMIZE_SIZE__) && defined(AUVMPC_LA_DOT_SHARED)
/** Dot product of a and b (n entries, unit stride), four partial sums in a
 *  fixed order. 2n flops. */
auvmpc_real_t auvmpc_la_dot(const auvmpc_real_t *a, const auvmpc_real_t *b, int n);
/** *r0 = auvmpc_la_dot(a0, b, n), *r1 = auvmpc_la_dot(a1, b, n), bit for
 *  bit, each load of b serving both. 4n flops. */
void auvmpc_la_dot2(const auvmpc_real_t *a0, const auvmpc_real_t *a1, const auvmpc_real_t *b, int n,
                    auvmpc_real_t *r0, auvmpc_real_t *r1);
#else
#define AUVMPC_LA_DOT_DEF static inline
#include "linalg_dot.h"
#endif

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
 * @param rel_tol a pivot (A_jj less the squares of row j of L left of
 *        the diagonal) not above rel_tol * A_jj, or not positive, means A is
 *        not numerically positive definite. The test is relative to each
 *        column's own diagonal, so it does not change when A is scaled
 *        D A D by a positive diagonal D: variables of very different scales
 *        (a QP's slack beside thrust increments) do not fail it.
 * @return 0 on success, -1 when A is not positive definite (a is then
 *         partially overwritten). n^3/3 flops, left-looking, by 2 x 2
 *         register blocks (columns j, j+1 where their sums have the same
 *         blocks of four; rows two at a time): bit for bit the factor one
 *         column at a time with auvmpc_la_dot's sums. No memory beyond a.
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
