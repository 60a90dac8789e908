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
