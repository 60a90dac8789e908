/*
 * Condensing of one MPC loop into a dense QP by recursion over the horizon
 * (condense.h; derivation in docs/mpc.md).
 */
#include "condense.h"

#define N AUVMPC_NDOF

#if AUVMPC_QP_NV_MAX < N * AUVMPC_NC_MAX + 1
#error "auvmpc: AUVMPC_QP_NV_MAX must hold 5 Nc increments and one slack"
#endif
#if AUVMPC_QP_NC_MAX < 2 * N * (AUVMPC_NC_MAX + AUVMPC_SOFT_STEPS_MAX)
#error "auvmpc: AUVMPC_QP_NC_MAX must hold the amplitude rows and the soft rows"
#endif

bool auvmpc_condense_absent(auvmpc_real_t v)
{
    return v >= AUVMPC_QP_INF || v <= -AUVMPC_QP_INF;
}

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

void auvmpc_condense_add_output(auvmpc_condense_t *cd, const auvmpc_real_t *gamma,
                                const auvmpc_real_t phi[AUVMPC_NDOF], const auvmpc_real_t yref[AUVMPC_NDOF],
                                const auvmpc_real_t q[AUVMPC_NDOF])
{
    auvmpc_qp_problem_t *prob = cd->prob;
    const int nz = cd->nz;
    const int n = prob->n;
    int16_t nonzero[AUVMPC_NDOF * AUVMPC_NC_MAX];
    int r;
    for (r = 0; r < N; ++r) {
        const auvmpc_real_t *g = gamma + r * nz;
        const auvmpc_real_t e = phi[r] - yref[r];
        const auvmpc_real_t q2 = 2 * q[r];
        int count = 0;
        int a;
        int ia;
        cd->cost_const += q[r] * e * e;
        /* Structural zeros of the increment-form models (J block diagonal,
         * blocks beyond step i) are skipped: H += q2 g g' over the nonzeros. */
        for (a = 0; a < nz; ++a) {
            if (g[a] != 0) {
                nonzero[count++] = (int16_t)a;
            }
        }
        if (count == nz) {
            for (a = 0; a < nz; ++a) {
                const auvmpc_real_t ga = q2 * g[a];
                auvmpc_real_t *row = prob->H + a * n;
                int b;
                prob->f[a] += ga * e;
                for (b = 0; b <= a; ++b) {
                    row[b] += ga * g[b];
                }
            }
            continue;
        }
        for (ia = 0; ia < count; ++ia) {
            const int ca = nonzero[ia];
            const auvmpc_real_t ga = q2 * g[ca];
            auvmpc_real_t *row = prob->H + ca * n;
            int ib;
            prob->f[ca] += ga * e;
            for (ib = 0; ib <= ia; ++ib) {
                const int cb = nonzero[ib];
                row[cb] += ga * g[cb];
            }
        }
    }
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

void auvmpc_condense_add_soft_rows(auvmpc_condense_t *cd, const auvmpc_real_t *gamma,
                                   const auvmpc_real_t phi[AUVMPC_NDOF], const auvmpc_real_t y_min[AUVMPC_NDOF],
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
        const bool lo = !auvmpc_condense_absent(y_min[d]);
        const bool hi = !auvmpc_condense_absent(y_max[d]);
        const auvmpc_real_t w = (lo && hi) ? (y_max[d] - y_min[d]) / 2 : AUVMPC_R(1.0);
        const auvmpc_real_t inv_w = w > 0 ? 1 / w : AUVMPC_R(1.0);
        int side;
        for (side = 0; side < 2; ++side) {
            const bool present = side == 0 ? hi : lo;
            const auvmpc_real_t sign = side == 0 ? AUVMPC_R(1.0) : AUVMPC_R(-1.0);
            const auvmpc_real_t bound = side == 0 ? y_max[d] : y_min[d];
            auvmpc_real_t *row;
            int k;
            if (!present || prob->m >= AUVMPC_QP_NC_MAX) {
                continue;
            }
            /* sign (phi + Gamma z - bound) / w - s <= 0 */
            row = prob->A + prob->m * n;
            for (k = 0; k < nz; ++k) {
                row[k] = sign * gamma[d * nz + k] * inv_w;
            }
            row[nz] = AUVMPC_R(-1.0);
            prob->b[prob->m] = sign * (bound - phi[d]) * inv_w;
            prob->m += 1;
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
