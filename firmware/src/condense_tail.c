/*
 * Condensing, the tail of the horizon (condense.h): the outputs after Nc,
 * whose row blocks are affine images of one basis, summed in 10 x 10 and
 * mapped into H and f once (docs/mpc.md, "Condensing").
 */
#include "condense.h"

#define N AUVMPC_NDOF

#if AUVMPC_NDOF != 5
#error "auvmpc: the fused kernels of the condensing are written out for 5 DOF (and 2 N even)"
#endif

/* ------------------------------------------------------------------ tail */

/* Offset of row a of the packed lower triangle. */
#define TAIL_ROW(a) (((a) * ((a) + 1)) / 2)

void auvmpc_condense_tail_add_output(auvmpc_condense_t *cd, const auvmpc_real_t m[2 * AUVMPC_NDOF * AUVMPC_NDOF],
                                     const auvmpc_real_t phi[AUVMPC_NDOF], const auvmpc_real_t yref[AUVMPC_NDOF],
                                     const auvmpc_real_t q[AUVMPC_NDOF])
{
    const auvmpc_real_t *m0 = m;
    const auvmpc_real_t *m1 = m + 2 * N;
    const auvmpc_real_t *m2 = m + 4 * N;
    const auvmpc_real_t *m3 = m + 6 * N;
    const auvmpc_real_t *m4 = m + 8 * N;
    auvmpc_real_t e[N];
    auvmpc_real_t q2[N];
    int a;
#define AUVMPC_TAIL_E(r)                          \
    do {                                          \
        e[r] = phi[r] - yref[r];                  \
        q2[r] = 2 * q[r];                         \
        cd->cost_const += q[r] * e[r] * e[r];     \
    } while (0)
    AUVMPC_TAIL_E(0);
    AUVMPC_TAIL_E(1);
    AUVMPC_TAIL_E(2);
    AUVMPC_TAIL_E(3);
    AUVMPC_TAIL_E(4);
#undef AUVMPC_TAIL_E
    /* The five rank-1 updates fused: one pass over the 55 entries, rows
     * 0-2, 3-5, 6-8 three at a time (their fifteen weighted entries in
     * registers, each column b of M loaded once for the three), then row 9;
     * every entry is the same five-term sum as one row at a time would add
     * (M is dense in the inner loop after a few steps; 0 * x adds nothing). */
    for (a = 0; a + 3 <= 2 * N; a += 3) {
        const auvmpc_real_t u0 = q2[0] * m0[a], u1 = q2[1] * m1[a], u2 = q2[2] * m2[a];
        const auvmpc_real_t u3 = q2[3] * m3[a], u4 = q2[4] * m4[a];
        const auvmpc_real_t v0 = q2[0] * m0[a + 1], v1 = q2[1] * m1[a + 1], v2 = q2[2] * m2[a + 1];
        const auvmpc_real_t v3 = q2[3] * m3[a + 1], v4 = q2[4] * m4[a + 1];
        const auvmpc_real_t t0 = q2[0] * m0[a + 2], t1 = q2[1] * m1[a + 2], t2 = q2[2] * m2[a + 2];
        const auvmpc_real_t t3 = q2[3] * m3[a + 2], t4 = q2[4] * m4[a + 2];
        auvmpc_real_t *row0 = cd->tail_p + TAIL_ROW(a);
        auvmpc_real_t *row1 = cd->tail_p + TAIL_ROW(a + 1);
        auvmpc_real_t *row2 = cd->tail_p + TAIL_ROW(a + 2);
        int b;
        cd->tail_f[a] += u0 * e[0] + u1 * e[1] + u2 * e[2] + u3 * e[3] + u4 * e[4];
        cd->tail_f[a + 1] += v0 * e[0] + v1 * e[1] + v2 * e[2] + v3 * e[3] + v4 * e[4];
        cd->tail_f[a + 2] += t0 * e[0] + t1 * e[1] + t2 * e[2] + t3 * e[3] + t4 * e[4];
        for (b = 0; b <= a; ++b) {
            const auvmpc_real_t x0 = m0[b];
            const auvmpc_real_t x1 = m1[b];
            const auvmpc_real_t x2 = m2[b];
            const auvmpc_real_t x3 = m3[b];
            const auvmpc_real_t x4 = m4[b];
            row0[b] += u0 * x0 + u1 * x1 + u2 * x2 + u3 * x3 + u4 * x4;
            row1[b] += v0 * x0 + v1 * x1 + v2 * x2 + v3 * x3 + v4 * x4;
            row2[b] += t0 * x0 + t1 * x1 + t2 * x2 + t3 * x3 + t4 * x4;
        }
        {
            const auvmpc_real_t x0 = m0[a + 1];
            const auvmpc_real_t x1 = m1[a + 1];
            const auvmpc_real_t x2 = m2[a + 1];
            const auvmpc_real_t x3 = m3[a + 1];
            const auvmpc_real_t x4 = m4[a + 1];
            row1[a + 1] += v0 * x0 + v1 * x1 + v2 * x2 + v3 * x3 + v4 * x4;
            row2[a + 1] += t0 * x0 + t1 * x1 + t2 * x2 + t3 * x3 + t4 * x4;
        }
        row2[a + 2] += t0 * m0[a + 2] + t1 * m1[a + 2] + t2 * m2[a + 2] + t3 * m3[a + 2] + t4 * m4[a + 2];
    }
    {
        /* a = 9, the last row */
        const auvmpc_real_t u0 = q2[0] * m0[a], u1 = q2[1] * m1[a], u2 = q2[2] * m2[a];
        const auvmpc_real_t u3 = q2[3] * m3[a], u4 = q2[4] * m4[a];
        auvmpc_real_t *row0 = cd->tail_p + TAIL_ROW(a);
        int b;
        cd->tail_f[a] += u0 * e[0] + u1 * e[1] + u2 * e[2] + u3 * e[3] + u4 * e[4];
        for (b = 0; b <= a; ++b) {
            row0[b] += u0 * m0[b] + u1 * m1[b] + u2 * m2[b] + u3 * m3[b] + u4 * m4[b];
        }
    }
}

void auvmpc_condense_tail_add_output_unit(auvmpc_condense_t *cd, const auvmpc_real_t m[2 * AUVMPC_NDOF * AUVMPC_NDOF],
                                          const auvmpc_real_t phi[AUVMPC_NDOF],
                                          const auvmpc_real_t yref[AUVMPC_NDOF], const auvmpc_real_t q[AUVMPC_NDOF])
{
    const auvmpc_real_t *s0 = m + N;
    const auvmpc_real_t *s1 = m + 3 * N;
    const auvmpc_real_t *s2 = m + 5 * N;
    const auvmpc_real_t *s3 = m + 7 * N;
    const auvmpc_real_t *s4 = m + 9 * N;
    auvmpc_real_t e[N];
    auvmpc_real_t q2[N];
    /* M = [I Psi]: P11 += 2Q, P21 += Psi' 2Q, P22 += Psi' 2Q Psi. Written
     * out per DOF (the tail runs this for every output after Nc). */
#define AUVMPC_TAIL_UNIT_DIAG(r)                                 \
    do {                                                         \
        e[r] = phi[r] - yref[r];                                 \
        q2[r] = 2 * q[r];                                        \
        cd->cost_const += q[r] * e[r] * e[r];                    \
        cd->tail_p[TAIL_ROW(r) + (r)] += q2[r];                  \
        cd->tail_f[r] += q2[r] * e[r];                           \
    } while (0)
    AUVMPC_TAIL_UNIT_DIAG(0);
    AUVMPC_TAIL_UNIT_DIAG(1);
    AUVMPC_TAIL_UNIT_DIAG(2);
    AUVMPC_TAIL_UNIT_DIAG(3);
    AUVMPC_TAIL_UNIT_DIAG(4);
#undef AUVMPC_TAIL_UNIT_DIAG
    /* Psi has J's blocks {0, 1, 2}, {3}, {4}: the terms between blocks are
     * zero and left out (adding them changed nothing). Written out: the
     * tail runs this for every output after Nc. */
    {
        const auvmpc_real_t s00 = s0[0], s01 = s0[1], s02 = s0[2];
        const auvmpc_real_t s10 = s1[0], s11 = s1[1], s12 = s1[2];
        const auvmpc_real_t s20 = s2[0], s21 = s2[1], s22 = s2[2];
        auvmpc_real_t *p = cd->tail_p;
        auvmpc_real_t *tf = cd->tail_f;
        const auvmpc_real_t w00 = q2[0] * s00, w01 = q2[1] * s10, w02 = q2[2] * s20;
        const auvmpc_real_t w10 = q2[0] * s01, w11 = q2[1] * s11, w12 = q2[2] * s21;
        const auvmpc_real_t w20 = q2[0] * s02, w21 = q2[1] * s12, w22 = q2[2] * s22;
        const auvmpc_real_t w3 = q2[3] * s3[3];
        const auvmpc_real_t w4 = q2[4] * s4[4];
        /* row N + a of the packed P: [P21 row a (5) | P22 row a (a + 1)] */
        auvmpc_real_t *r5 = p + TAIL_ROW(N + 0);
        auvmpc_real_t *r6 = p + TAIL_ROW(N + 1);
        auvmpc_real_t *r7 = p + TAIL_ROW(N + 2);
        auvmpc_real_t *r8 = p + TAIL_ROW(N + 3);
        auvmpc_real_t *r9 = p + TAIL_ROW(N + 4);
        tf[N + 0] += w00 * e[0] + w01 * e[1] + w02 * e[2];
        r5[0] += w00;
        r5[1] += w01;
        r5[2] += w02;
        r5[N + 0] += w00 * s00 + w01 * s10 + w02 * s20;
        tf[N + 1] += w10 * e[0] + w11 * e[1] + w12 * e[2];
        r6[0] += w10;
        r6[1] += w11;
        r6[2] += w12;
        r6[N + 0] += w10 * s00 + w11 * s10 + w12 * s20;
        r6[N + 1] += w10 * s01 + w11 * s11 + w12 * s21;
        tf[N + 2] += w20 * e[0] + w21 * e[1] + w22 * e[2];
        r7[0] += w20;
        r7[1] += w21;
        r7[2] += w22;
        r7[N + 0] += w20 * s00 + w21 * s10 + w22 * s20;
        r7[N + 1] += w20 * s01 + w21 * s11 + w22 * s21;
        r7[N + 2] += w20 * s02 + w21 * s12 + w22 * s22;
        tf[N + 3] += w3 * e[3];
        tf[N + 4] += w4 * e[4];
        r8[3] += w3;
        r9[4] += w4;
        r8[N + 3] += w3 * s3[3];
        r9[N + 4] += w4 * s4[4];
    }
}

void auvmpc_condense_tail_finish(auvmpc_condense_t *cd, const auvmpc_real_t *gamma_nc)
{
    auvmpc_qp_problem_t *prob = cd->prob;
    const int n = prob->n;
    const int nz = cd->nz;
    auvmpc_real_t p11[N * N];
    auvmpc_real_t p21[N * N];
    auvmpc_real_t p22[N * N];
    int a;
    int b;
    int r;
    int s;
    /* Unpack P = [P11 P21'; P21 P22] from the packed lower triangle. */
    for (r = 0; r < N; ++r) {
        for (s = 0; s <= r; ++s) {
            p11[r * N + s] = cd->tail_p[TAIL_ROW(r) + s];
            p11[s * N + r] = p11[r * N + s];
            p22[r * N + s] = cd->tail_p[TAIL_ROW(N + r) + N + s];
            p22[s * N + r] = p22[r * N + s];
        }
        for (s = 0; s < N; ++s) {
            p21[r * N + s] = cd->tail_p[TAIL_ROW(N + r) + s];
        }
    }
    /* With G = [Gamma; E] and columns a, b of z (DOFs ca = a mod 5,
     * cb = b mod 5), entry (a, b) of G'PG is
     *   Gamma_a' (P11 Gamma_b + P21[cb,:]') + (P21 Gamma_b)[ca] + P22[ca][cb],
     * so one pass over the columns b needs two 5-vectors per column. */
    for (b = 0; b < nz; ++b) {
        const int cb = b % N;
        const auvmpc_real_t gb0 = gamma_nc[b];
        const auvmpc_real_t gb1 = gamma_nc[nz + b];
        const auvmpc_real_t gb2 = gamma_nc[2 * nz + b];
        const auvmpc_real_t gb3 = gamma_nc[3 * nz + b];
        const auvmpc_real_t gb4 = gamma_nc[4 * nz + b];
        const auvmpc_real_t *p21c = p21 + cb * N;
        auvmpc_real_t w[N];
        auvmpc_real_t v[N];
        auvmpc_real_t acc_f = cd->tail_f[N + cb];
        /* Written out per r (the same five-term sums as a loop over r). */
#define AUVMPC_TAIL_WV(r)                                                                                    \
    do {                                                                                                     \
        const auvmpc_real_t *p11r = p11 + (r) * N;                                                           \
        const auvmpc_real_t *p21r = p21 + (r) * N;                                                           \
        w[r] = p21c[r] + p11r[0] * gb0 + p11r[1] * gb1 + p11r[2] * gb2 + p11r[3] * gb3 + p11r[4] * gb4;       \
        v[r] = p21r[0] * gb0 + p21r[1] * gb1 + p21r[2] * gb2 + p21r[3] * gb3 + p21r[4] * gb4;                 \
    } while (0)
        AUVMPC_TAIL_WV(0);
        AUVMPC_TAIL_WV(1);
        AUVMPC_TAIL_WV(2);
        AUVMPC_TAIL_WV(3);
        AUVMPC_TAIL_WV(4);
#undef AUVMPC_TAIL_WV
        acc_f += cd->tail_f[0] * gb0;
        acc_f += cd->tail_f[1] * gb1;
        acc_f += cd->tail_f[2] * gb2;
        acc_f += cd->tail_f[3] * gb3;
        acc_f += cd->tail_f[4] * gb4;
        prob->f[b] += acc_f;
        {
            const auvmpc_real_t w0 = w[0];
            const auvmpc_real_t w1 = w[1];
            const auvmpc_real_t w2 = w[2];
            const auvmpc_real_t w3 = w[3];
            const auvmpc_real_t w4 = w[4];
            const auvmpc_real_t *p22b = p22 + cb * N;
            auvmpc_real_t vp[N];
            int blk;
            for (r = 0; r < N; ++r) {
                vp[r] = v[r] + p22b[r];
            }
            /* Rows a >= b, block by block (a = blk + ca). */
            for (blk = b - cb; blk < nz; blk += N) {
                int ca;
                for (ca = blk < b ? cb : 0; ca < N; ++ca) {
                    a = blk + ca;
                    prob->H[a * n + b] += vp[ca] + gamma_nc[a] * w0 + gamma_nc[nz + a] * w1 + gamma_nc[2 * nz + a] * w2 +
                                          gamma_nc[3 * nz + a] * w3 + gamma_nc[4 * nz + a] * w4;
                }
            }
        }
    }
}

void auvmpc_condense_tail_finish_unit(auvmpc_condense_t *cd, const auvmpc_real_t *gamma_nc)
{
    auvmpc_qp_problem_t *prob = cd->prob;
    const int n = prob->n;
    const int nz = cd->nz;
    const auvmpc_real_t *tp = cd->tail_p;
    const auvmpc_real_t *g0 = gamma_nc;
    const auvmpc_real_t *g1 = gamma_nc + nz;
    const auvmpc_real_t *g2 = gamma_nc + 2 * nz;
    /* P21 row r: tp + TAIL_ROW(N + r); P11[r][r]: tp[TAIL_ROW(r) + r]. */
    const auvmpc_real_t *q0 = tp + TAIL_ROW(N + 0);
    const auvmpc_real_t *q1 = tp + TAIL_ROW(N + 1);
    const auvmpc_real_t *q2 = tp + TAIL_ROW(N + 2);
    int b;
    /* auvmpc_condense_tail_finish with its zero terms left out: P11 = sum 2Q
     * is diagonal, P21, P22 and Gamma_Nc have J's blocks {0, 1, 2}, {3},
     * {4}, so entry (a, b) is zero unless the DOFs of a and b share a block,
     * and only the block's rows r contribute. The terms kept are added in
     * the same order. */
    for (b = 0; b < nz; ++b) {
        const int cb = b % N;
        int blk;
        if (cb < 3) {
            const auvmpc_real_t gb0 = g0[b];
            const auvmpc_real_t gb1 = g1[b];
            const auvmpc_real_t gb2 = g2[b];
            const auvmpc_real_t *pc = tp + TAIL_ROW(N + cb); /* P21 row cb, then P22 row cb */
            const auvmpc_real_t w0 = pc[0] + tp[TAIL_ROW(0) + 0] * gb0;
            const auvmpc_real_t w1 = pc[1] + tp[TAIL_ROW(1) + 1] * gb1;
            const auvmpc_real_t w2 = pc[2] + tp[TAIL_ROW(2) + 2] * gb2;
            /* (P21 Gamma_b)[r] + P22[cb][r] for the block's rows r */
            const auvmpc_real_t vp0 = q0[0] * gb0 + q0[1] * gb1 + q0[2] * gb2 + (0 <= cb ? pc[N + 0] : q0[N + cb]);
            const auvmpc_real_t vp1 = q1[0] * gb0 + q1[1] * gb1 + q1[2] * gb2 + (1 <= cb ? pc[N + 1] : q1[N + cb]);
            const auvmpc_real_t vp2 = q2[0] * gb0 + q2[1] * gb1 + q2[2] * gb2 + (2 <= cb ? pc[N + 2] : q2[N + cb]);
            auvmpc_real_t acc_f = cd->tail_f[N + cb];
            acc_f += cd->tail_f[0] * gb0;
            acc_f += cd->tail_f[1] * gb1;
            acc_f += cd->tail_f[2] * gb2;
            prob->f[b] += acc_f;
            /* Rows a >= b whose DOF ca is in {0, 1, 2}. */
            for (blk = b - cb; blk < nz; blk += N) {
                int ca;
                for (ca = (blk < b ? cb : 0); ca < 3; ++ca) {
                    const int a = blk + ca;
                    const auvmpc_real_t vpa = ca == 0 ? vp0 : (ca == 1 ? vp1 : vp2);
                    prob->H[a * n + b] += vpa + g0[a] * w0 + g1[a] * w1 + g2[a] * w2;
                }
            }
        } else {
            const auvmpc_real_t *gr = gamma_nc + cb * nz;
            const auvmpc_real_t gb = gr[b];
            const auvmpc_real_t *pc = tp + TAIL_ROW(N + cb);
            const auvmpc_real_t wr = pc[cb] + tp[TAIL_ROW(cb) + cb] * gb;
            const auvmpc_real_t vp = pc[cb] * gb + pc[N + cb];
            prob->f[b] += cd->tail_f[N + cb] + cd->tail_f[cb] * gb;
            for (blk = b; blk < nz; blk += N) {
                prob->H[blk * n + b] += vp + gr[blk] * wr;
            }
        }
    }
}

