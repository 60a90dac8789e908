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

#ifdef AUVMPC_SINGLE_PRECISION
#define AUVMPC_SQRT(v) sqrtf(v)
#define AUVMPC_FABS(v) fabsf(v)
#else
#define AUVMPC_SQRT(v) sqrt(v)
#define AUVMPC_FABS(v) fabs(v)
#endif

/** True when v is neither NaN nor infinite. */
#define AUVMPC_IS_FINITE(v) (isfinite(v) != 0)

/** Dot product of a and b (n entries, unit stride). 2n flops. */
auvmpc_real_t auvmpc_la_dot(const auvmpc_real_t *a, const auvmpc_real_t *b, int n);

/** Euclidean norm of a (n entries), scaled so that it neither overflows nor
 *  underflows for finite input. 3n flops. */
auvmpc_real_t auvmpc_la_norm(const auvmpc_real_t *a, int n);

/**
 * Cholesky factor A = L L' in place: reads the lower triangle of the n x n
 * matrix a (leading dimension lda), writes L into it, zeroes the strict upper
 * triangle.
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

#endif /* AUVMPC_LINALG_H */
