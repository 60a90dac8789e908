/*
 * Private to linalg.h / linalg.c: the bodies of the two dot products, with
 * their storage class AUVMPC_LA_DOT_DEF set by the includer (linalg.h).
 */
#ifndef AUVMPC_LINALG_DOT_H
#define AUVMPC_LINALG_DOT_H

/**
 * Dot product of a and b (n entries, unit stride). 2n flops.
 * Four partial sums break the chain of dependent additions (the compiler may
 * not reorder them without -ffast-math); the order of the additions is fixed
 * by the code, so the result is the same on every target.
 */
AUVMPC_LA_DOT_DEF auvmpc_real_t auvmpc_la_dot(const auvmpc_real_t *a, const auvmpc_real_t *b, int n)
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
AUVMPC_LA_DOT_DEF void auvmpc_la_dot2(const auvmpc_real_t *a0, const auvmpc_real_t *a1,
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

#endif /* AUVMPC_LINALG_DOT_H */
