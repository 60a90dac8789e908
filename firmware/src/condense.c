/*
 * Condensing of one MPC loop into a dense QP by recursion over the horizon
 * (condense.h; derivation in docs/mpc.md).
 */
#include "condense.h"

#define N AUVMPC_NDOF

#if AUVMPC_NDOF != 5
#error "auvmpc: the fused kernels of the condensing are written out for 5 DOF (and 2 N even)"
#endif

#if AUVMPC_QP_NV_MAX < N * AUVMPC_NC_MAX + 1
#error "auvmpc: AUVMPC_QP_NV_MAX must hold 5 Nc increments and one slack"
#endif
#if AUVMPC_QP_NC_MAX < 2 * N * (AUVMPC_NC_MAX + AUVMPC_SOFT_STEPS_MAX)
#error "auvmpc: AUVMPC_QP_NC_MAX must hold the amplitude rows and the soft rows"
#endif

void auvmpc_condense_begin(auvmpc_condense_t *cd, auvmpc_qp_problem_t *prob, int nc, bool has_slack,
                           const auvmpc_real_t r[AUVMPC_NDOF], const auvmpc_real_t scale[AUVMPC_NDOF])
{
    const int nz = N * nc;
    const int n = nz + (has_slack ? 1 : 0);
    int i;
    cd->prob = prob;
    cd->nc = nc;
    cd->nz = nz;
    cd->has_slack = has_slack;
    cd->cost_const = 0;
    for (i = 0; i < AUVMPC_CONDENSE_TAIL_PACKED; ++i) {
        cd->tail_p[i] = 0;
    }
    for (i = 0; i < 2 * N; ++i) {
        cd->tail_f[i] = 0;
    }
    prob->n = n;
    prob->m = 0;
    for (i = 0; i < n * n; ++i) {
        prob->H[i] = 0;
    }
    for (i = 0; i < nz; ++i) {
        const int d = i % N;
        prob->H[i * n + i] = 2 * r[d] * scale[d] * scale[d];
        prob->f[i] = 0;
        prob->lb[i] = -1;
        prob->ub[i] = 1;
    }
    if (has_slack) {
        prob->f[nz] = 0;
        prob->lb[nz] = 0;
        prob->ub[nz] = AUVMPC_QP_INF;
    }
}

/* No zero among the count entries of v. */
static bool auvmpc_condense_dense(const auvmpc_real_t *v, int count)
{
    int i;
    for (i = 0; i < count; ++i) {
        if (v[i] == 0) {
            return false;
        }
    }
    return true;
}

/* auvmpc_condense_add_output for a row block without zeros (the inner loop
 * from its second output on): the five rank-1 updates fused into one pass
 * over the lower triangle, the column's five weighted entries in registers. */
static void auvmpc_condense_add_output_dense(auvmpc_condense_t *cd, const auvmpc_real_t *gamma,
                                             const auvmpc_real_t phi[AUVMPC_NDOF],
                                             const auvmpc_real_t yref[AUVMPC_NDOF], const auvmpc_real_t q[AUVMPC_NDOF])
{
    auvmpc_qp_problem_t *prob = cd->prob;
    const int nz = cd->nz;
    const int n = prob->n;
    const auvmpc_real_t *g0 = gamma;
    const auvmpc_real_t *g1 = gamma + nz;
    const auvmpc_real_t *g2 = gamma + 2 * nz;
    const auvmpc_real_t *g3 = gamma + 3 * nz;
    const auvmpc_real_t *g4 = gamma + 4 * nz;
    auvmpc_real_t e[N];
    auvmpc_real_t q2[N];
    int r;
    int a;
    for (r = 0; r < N; ++r) {
        e[r] = phi[r] - yref[r];
        q2[r] = 2 * q[r];
        cd->cost_const += q[r] * e[r] * e[r];
    }
    for (a = 0; a < nz; ++a) {
        const auvmpc_real_t w0 = q2[0] * g0[a];
        const auvmpc_real_t w1 = q2[1] * g1[a];
        const auvmpc_real_t w2 = q2[2] * g2[a];
        const auvmpc_real_t w3 = q2[3] * g3[a];
        const auvmpc_real_t w4 = q2[4] * g4[a];
        auvmpc_real_t *row = prob->H + a * n;
        int b;
        prob->f[a] += w0 * e[0] + w1 * e[1] + w2 * e[2] + w3 * e[3] + w4 * e[4];
        for (b = 0; b <= a; ++b) {
            row[b] += w0 * g0[b] + w1 * g1[b] + w2 * g2[b] + w3 * g3[b] + w4 * g4[b];
        }
    }
}

void auvmpc_condense_add_output(auvmpc_condense_t *cd, const auvmpc_real_t *gamma,
                                const auvmpc_real_t phi[AUVMPC_NDOF], const auvmpc_real_t yref[AUVMPC_NDOF],
                                const auvmpc_real_t q[AUVMPC_NDOF])
{
    auvmpc_qp_problem_t *prob = cd->prob;
    const int nz = cd->nz;
    const int n = prob->n;
    const auvmpc_real_t *g0 = gamma;
    const auvmpc_real_t *g1 = gamma + nz;
    const auvmpc_real_t *g2 = gamma + 2 * nz;
    const auvmpc_real_t *g3 = gamma + 3 * nz;
    const auvmpc_real_t *g4 = gamma + 4 * nz;
    auvmpc_real_t e[N];
    auvmpc_real_t q2[N];
    int ncols;
    int r;
    int a;
    if (auvmpc_condense_dense(gamma, N * nz)) {
        auvmpc_condense_add_output_dense(cd, gamma, phi, yref, q);
        return;
    }
    for (r = 0; r < N; ++r) {
        e[r] = phi[r] - yref[r];
        q2[r] = 2 * q[r];
        cd->cost_const += q[r] * e[r] * e[r];
    }
    /* A row block with zeros (J's structure, the blocks beyond step i): the
     * five rank-1 updates H += q2_r g_r g_r', one row after the other, with
     * each entry's five terms added in row order in one pass over the
     * columns up to the last nonzero one. A zero of g_r only adds zeros:
     * the sums are those of one rank-1 update per row over its nonzeros. */
    for (ncols = nz; ncols > 0; --ncols) {
        const int c = ncols - 1;
        if (g0[c] != 0 || g1[c] != 0 || g2[c] != 0 || g3[c] != 0 || g4[c] != 0) {
            break;
        }
    }
    for (a = 0; a < ncols; ++a) {
        const auvmpc_real_t w0 = q2[0] * g0[a];
        const auvmpc_real_t w1 = q2[1] * g1[a];
        const auvmpc_real_t w2 = q2[2] * g2[a];
        const auvmpc_real_t w3 = q2[3] * g3[a];
        const auvmpc_real_t w4 = q2[4] * g4[a];
        auvmpc_real_t *row = prob->H + a * n;
        auvmpc_real_t fa = prob->f[a];
        const int nw = (w0 != 0) + (w1 != 0) + (w2 != 0) + (w3 != 0) + (w4 != 0);
        int b;
        if (nw == 1) {
            /* One row carries column a (B diag(s), the newest block): its
             * term alone, the others are zeros. */
            const int r1 = w0 != 0 ? 0 : (w1 != 0 ? 1 : (w2 != 0 ? 2 : (w3 != 0 ? 3 : 4)));
            const auvmpc_real_t wr = q2[r1] * gamma[r1 * nz + a];
            const auvmpc_real_t *gr = gamma + r1 * nz;
            prob->f[a] = fa + wr * e[r1];
            for (b = 0; b <= a; ++b) {
                row[b] += wr * gr[b];
            }
            continue;
        }
        fa += w0 * e[0];
        fa += w1 * e[1];
        fa += w2 * e[2];
        fa += w3 * e[3];
        fa += w4 * e[4];
        prob->f[a] = fa;
        for (b = 0; b <= a; ++b) {
            auvmpc_real_t h = row[b];
            h += w0 * g0[b];
            h += w1 * g1[b];
            h += w2 * g2[b];
            h += w3 * g3[b];
            h += w4 * g4[b];
            row[b] = h;
        }
    }
}

void auvmpc_condense_add_output_jblocks(auvmpc_condense_t *cd, const auvmpc_real_t *gamma,
                                        const auvmpc_real_t phi[AUVMPC_NDOF], const auvmpc_real_t yref[AUVMPC_NDOF],
                                        const auvmpc_real_t q[AUVMPC_NDOF])
{
    auvmpc_qp_problem_t *prob = cd->prob;
    const int nz = cd->nz;
    const int n = prob->n;
    const auvmpc_real_t *g0 = gamma;
    const auvmpc_real_t *g1 = gamma + nz;
    const auvmpc_real_t *g2 = gamma + 2 * nz;
    const auvmpc_real_t *g3 = gamma + 3 * nz;
    const auvmpc_real_t *g4 = gamma + 4 * nz;
    auvmpc_real_t e[N];
    auvmpc_real_t q2[N];
    int ncols;
    int r;
    int a;
    for (r = 0; r < N; ++r) {
        e[r] = phi[r] - yref[r];
        q2[r] = 2 * q[r];
        cd->cost_const += q[r] * e[r] * e[r];
    }
    for (ncols = nz; ncols > 0; --ncols) {
        const int c = ncols - 1;
        if (g0[c] != 0 || g1[c] != 0 || g2[c] != 0 || g3[c] != 0 || g4[c] != 0) {
            break;
        }
    }
    /* auvmpc_condense_add_output's five-row pass where only entries within
     * a block of DOFs can be nonzero: rows 0-2 at DOFs {0, 1, 2}, row 3 at
     * DOF 3, row 4 at DOF 4; the other terms are zeros (left out, the rest
     * added in the same order). */
    for (a = 0; a < ncols; ++a) {
        const int ca = a % N;
        auvmpc_real_t *row = prob->H + a * n;
        int b;
        if (ca < 3) {
            const auvmpc_real_t w0 = q2[0] * g0[a];
            const auvmpc_real_t w1 = q2[1] * g1[a];
            const auvmpc_real_t w2 = q2[2] * g2[a];
            auvmpc_real_t fa = prob->f[a];
            fa += w0 * e[0];
            fa += w1 * e[1];
            fa += w2 * e[2];
            prob->f[a] = fa;
#define AUVMPC_JBLOCK_ENTRY(c)          \
    do {                                \
        auvmpc_real_t h = row[c];       \
        h += w0 * g0[c];                \
        h += w1 * g1[c];                \
        h += w2 * g2[c];                \
        row[c] = h;                     \
    } while (0)
            /* the earlier blocks' DOFs 0-2, then a's own block up to a */
            for (b = 0; b + N <= a; b += N) {
                AUVMPC_JBLOCK_ENTRY(b);
                AUVMPC_JBLOCK_ENTRY(b + 1);
                AUVMPC_JBLOCK_ENTRY(b + 2);
            }
            for (; b <= a; ++b) {
                AUVMPC_JBLOCK_ENTRY(b);
            }
#undef AUVMPC_JBLOCK_ENTRY
        } else {
            const auvmpc_real_t *gr = ca == 3 ? g3 : g4;
            const auvmpc_real_t wr = q2[ca] * gr[a];
            prob->f[a] += wr * e[ca];
            for (b = ca; b <= a; b += N) {
                row[b] += wr * gr[b];
            }
        }
    }
}

/* Right-hand side of amplitude row slot (i, d, side) relaxed to what the
 * increments reach; *kept false when the row is absent or implied by the
 * increment bounds (rhs >= i + 1): the test of
 * auvmpc_condense_add_amplitude_rows, operation for operation. */
static inline auvmpc_real_t auvmpc_condense_amplitude_rhs(int i, int d, int side, const auvmpc_real_t u_prev[AUVMPC_NDOF],
                                                   const auvmpc_real_t u_min[AUVMPC_NDOF],
                                                   const auvmpc_real_t u_max[AUVMPC_NDOF],
                                                   const auvmpc_real_t scale[AUVMPC_NDOF], bool *kept)
{
    /* After i+1 increments of at most 1 (scaled) the input moved at most this far. */
    const auvmpc_real_t reach = (auvmpc_real_t)(i + 1);
    const auvmpc_real_t bound = side == 0 ? u_max[d] : u_min[d];
    const auvmpc_real_t sign = side == 0 ? AUVMPC_R(1.0) : AUVMPC_R(-1.0);
    auvmpc_real_t rhs;
    if (auvmpc_condense_absent(bound)) {
        *kept = false;
        return 0;
    }
    /* sign * sum_j z_j,d <= sign * (bound - u_prev) / scale, relaxed to >= -reach */
    rhs = sign * (bound - u_prev[d]) / scale[d];
    if (rhs < -reach) {
        rhs = -reach;
    }
    /* Implied by -1 <= z <= 1 (the sum is at most i + 1): never active at
     * the optimum, left out. */
    *kept = rhs < reach;
    return rhs;
}

int auvmpc_condense_amplitude_slots(int nc, const auvmpc_real_t u_prev[AUVMPC_NDOF],
                                    const auvmpc_real_t u_min[AUVMPC_NDOF], const auvmpc_real_t u_max[AUVMPC_NDOF],
                                    const auvmpc_real_t scale[AUVMPC_NDOF],
                                    int16_t slots[2 * AUVMPC_NDOF * AUVMPC_NC_MAX])
{
    int count = 0;
    int i;
    int d;
    int side;
    for (i = 0; i < nc && i < AUVMPC_NC_MAX; ++i) {
        for (d = 0; d < N; ++d) {
            for (side = 0; side < 2; ++side) {
                bool kept;
                (void)auvmpc_condense_amplitude_rhs(i, d, side, u_prev, u_min, u_max, scale, &kept);
                if (kept) {
                    slots[count++] = (int16_t)((i * N + d) * 2 + side);
                }
            }
        }
    }
    return count;
}

void auvmpc_condense_add_amplitude_rows(auvmpc_condense_t *cd, const auvmpc_real_t u_prev[AUVMPC_NDOF],
                                        const auvmpc_real_t u_min[AUVMPC_NDOF],
                                        const auvmpc_real_t u_max[AUVMPC_NDOF],
                                        const auvmpc_real_t scale[AUVMPC_NDOF])
{
    auvmpc_qp_problem_t *prob = cd->prob;
    const int n = prob->n;
    int i;
    int d;
    for (i = 0; i < cd->nc; ++i) {
        /* After i+1 increments of at most 1 (scaled) the input moved at most this far. */
        const auvmpc_real_t reach = (auvmpc_real_t)(i + 1);
        for (d = 0; d < N; ++d) {
            int side;
            for (side = 0; side < 2; ++side) {
                const auvmpc_real_t bound = side == 0 ? u_max[d] : u_min[d];
                const auvmpc_real_t sign = side == 0 ? AUVMPC_R(1.0) : AUVMPC_R(-1.0);
                auvmpc_real_t rhs;
                auvmpc_real_t *row;
                int j;
                int k;
                if (auvmpc_condense_absent(bound) || prob->m >= AUVMPC_QP_NC_MAX) {
                    continue;
                }
                /* sign * sum_j z_j,d <= sign * (bound - u_prev) / scale, relaxed to >= -reach */
                rhs = sign * (bound - u_prev[d]) / scale[d];
                if (rhs < -reach) {
                    rhs = -reach;
                }
                if (rhs >= reach) {
                    /* Implied by -1 <= z <= 1 (the sum is at most i + 1):
                     * never active at the optimum, left out. */
                    continue;
                }
                row = prob->A + prob->m * n;
                for (k = 0; k < n; ++k) {
                    row[k] = 0;
                }
                for (j = 0; j <= i; ++j) {
                    row[j * N + d] = sign;
                }
                prob->b[prob->m] = rhs;
                prob->m += 1;
            }
        }
    }
}

/* The one or two soft rows of DOF d of an output whose row of Gamma is grow
 * (5 Nc entries): sign (phi_d + grow z - bound) / w - s <= 0. */
static void auvmpc_condense_soft_rows_of_dof(auvmpc_condense_t *cd, const auvmpc_real_t *grow, auvmpc_real_t phi_d,
                                             auvmpc_real_t y_min_d, auvmpc_real_t y_max_d)
{
    auvmpc_qp_problem_t *prob = cd->prob;
    const int n = prob->n;
    const int nz = cd->nz;
    const bool lo = !auvmpc_condense_absent(y_min_d);
    const bool hi = !auvmpc_condense_absent(y_max_d);
    const auvmpc_real_t w = (lo && hi) ? (y_max_d - y_min_d) / 2 : AUVMPC_R(1.0);
    const auvmpc_real_t inv_w = w > 0 ? 1 / w : AUVMPC_R(1.0);
    const auvmpc_real_t *first = NULL; /* the upper side's row, when written */
    int side;
    for (side = 0; side < 2; ++side) {
        const bool present = side == 0 ? hi : lo;
        const auvmpc_real_t sign = side == 0 ? AUVMPC_R(1.0) : AUVMPC_R(-1.0);
        const auvmpc_real_t bound = side == 0 ? y_max_d : y_min_d;
        auvmpc_real_t *row;
        int k;
        if (!present || prob->m >= AUVMPC_QP_NC_MAX) {
            continue;
        }
        row = prob->A + prob->m * n;
        if (first != NULL) {
            /* (-g) w^-1 is exactly -(g w^-1): the lower side negates the upper. */
            for (k = 0; k < nz; ++k) {
                row[k] = -first[k];
            }
        } else {
            for (k = 0; k < nz; ++k) {
                row[k] = sign * grow[k] * inv_w;
            }
            first = row;
        }
        row[nz] = AUVMPC_R(-1.0);
        prob->b[prob->m] = sign * (bound - phi_d) * inv_w;
        prob->m += 1;
    }
}

void auvmpc_condense_add_soft_rows(auvmpc_condense_t *cd, const auvmpc_real_t *gamma,
                                   const auvmpc_real_t phi[AUVMPC_NDOF], const auvmpc_real_t y_min[AUVMPC_NDOF],
                                   const auvmpc_real_t y_max[AUVMPC_NDOF])
{
    int d;
    if (!cd->has_slack) {
        return;
    }
    for (d = 0; d < N; ++d) {
        auvmpc_condense_soft_rows_of_dof(cd, gamma + d * cd->nz, phi[d], y_min[d], y_max[d]);
    }
}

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

/* (sign g) / w is exactly g (sign / w): negation is exact. */
void auvmpc_condense_tail_soft_row(auvmpc_real_t *out, auvmpc_real_t *out_neg, const auvmpc_real_t *gamma_nc, int nz,
                                   const auvmpc_real_t *md, auvmpc_real_t scale)
{
    const auvmpc_real_t *g0 = gamma_nc;
    const auvmpc_real_t *g1 = gamma_nc + nz;
    const auvmpc_real_t *g2 = gamma_nc + 2 * nz;
    const auvmpc_real_t *g3 = gamma_nc + 3 * nz;
    const auvmpc_real_t *g4 = gamma_nc + 4 * nz;
    const auvmpc_real_t *end = out + nz;
    const auvmpc_real_t p0 = md[0];
    const auvmpc_real_t p1 = md[1];
    const auvmpc_real_t p2 = md[2];
    const auvmpc_real_t p3 = md[3];
    const auvmpc_real_t p4 = md[4];
    const auvmpc_real_t s0 = md[N];
    const auvmpc_real_t s1 = md[N + 1];
    const auvmpc_real_t s2 = md[N + 2];
    const auvmpc_real_t s3 = md[N + 3];
    const auvmpc_real_t s4 = md[N + 4];
    /* One block of five columns per pass, Psi's row in registers. */
#define AUVMPC_TAIL_SOFT_ENTRY(sk, neg)                                                               \
    do {                                                                                              \
        const auvmpc_real_t g = (sk) + p0 * *g0++ + p1 * *g1++ + p2 * *g2++ + p3 * *g3++ + p4 * *g4++; \
        const auvmpc_real_t v = g * scale;                                                            \
        *out++ = v;                                                                                   \
        if (neg) {                                                                                    \
            *out_neg++ = -v;                                                                          \
        }                                                                                             \
    } while (0)
    if (out_neg != NULL) {
        while (out < end) {
            AUVMPC_TAIL_SOFT_ENTRY(s0, 1);
            AUVMPC_TAIL_SOFT_ENTRY(s1, 1);
            AUVMPC_TAIL_SOFT_ENTRY(s2, 1);
            AUVMPC_TAIL_SOFT_ENTRY(s3, 1);
            AUVMPC_TAIL_SOFT_ENTRY(s4, 1);
        }
    } else {
        while (out < end) {
            AUVMPC_TAIL_SOFT_ENTRY(s0, 0);
            AUVMPC_TAIL_SOFT_ENTRY(s1, 0);
            AUVMPC_TAIL_SOFT_ENTRY(s2, 0);
            AUVMPC_TAIL_SOFT_ENTRY(s3, 0);
            AUVMPC_TAIL_SOFT_ENTRY(s4, 0);
        }
    }
#undef AUVMPC_TAIL_SOFT_ENTRY
}

void auvmpc_condense_tail_add_soft_rows(auvmpc_condense_t *cd, const auvmpc_real_t *gamma_nc,
                                        const auvmpc_real_t m[2 * AUVMPC_NDOF * AUVMPC_NDOF],
                                        const auvmpc_real_t phi[AUVMPC_NDOF],
                                        const auvmpc_real_t y_min[AUVMPC_NDOF],
                                        const auvmpc_real_t y_max[AUVMPC_NDOF])
{
    auvmpc_qp_problem_t *prob = cd->prob;
    const int n = prob->n;
    const int nz = cd->nz;
    int d;
    if (!cd->has_slack) {
        return;
    }
    for (d = 0; d < N; ++d) {
        /* auvmpc_condense_soft_rows_of_dof with the row of Gamma_i formed in
         * the first QP row itself. */
        const bool lo = !auvmpc_condense_absent(y_min[d]);
        const bool hi = !auvmpc_condense_absent(y_max[d]);
        const auvmpc_real_t w = (lo && hi) ? (y_max[d] - y_min[d]) / 2 : AUVMPC_R(1.0);
        const auvmpc_real_t inv_w = w > 0 ? 1 / w : AUVMPC_R(1.0);
        const auvmpc_real_t sign = hi ? AUVMPC_R(1.0) : AUVMPC_R(-1.0);
        auvmpc_real_t *first;
        bool both;
        if ((!lo && !hi) || prob->m >= AUVMPC_QP_NC_MAX) {
            continue;
        }
        first = prob->A + prob->m * n;
        both = lo && hi && prob->m + 1 < AUVMPC_QP_NC_MAX;
        auvmpc_condense_tail_soft_row(first, both ? first + n : NULL, gamma_nc, nz, m + d * 2 * N, sign * inv_w);
        first[nz] = AUVMPC_R(-1.0);
        prob->b[prob->m] = sign * ((hi ? y_max[d] : y_min[d]) - phi[d]) * inv_w;
        prob->m += 1;
        if (both) {
            /* the lower side's row, -first, written by the kernel */
            prob->A[prob->m * n + nz] = AUVMPC_R(-1.0);
            prob->b[prob->m] = -(y_min[d] - phi[d]) * inv_w;
            prob->m += 1;
        }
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

void auvmpc_condense_finish(auvmpc_condense_t *cd, auvmpc_real_t soft_l1, auvmpc_real_t soft_l2)
{
    auvmpc_qp_problem_t *prob = cd->prob;
    const int n = prob->n;
    int a;
    int b;
    if (cd->has_slack) {
        prob->H[cd->nz * n + cd->nz] = soft_l2;
        prob->f[cd->nz] = soft_l1;
    }
    for (a = 0; a < n; ++a) {
        for (b = a + 1; b < n; ++b) {
            prob->H[a * n + b] = prob->H[b * n + a];
        }
    }
}
