/*
 * The loops' constraints (docs/mpc.md, "Constraints"): where the soft rows
 * go (soft steps) and the rows themselves, in the head and the tail of the
 * horizon; the hard amplitude rows and their slots; the first step's input
 * range; the warm start's amplitude rows kept by slot (constraints.h).
 */
#include "constraints.h"
#include "mpc_internal.h"

/* ------------------------------------------------------ amplitude rows */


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

/* ----------------------------------------------------------- soft rows */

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

/* ------------------------------------------------ the loops' settings */

/* Range of the loop's input at the first step: [u_min, u_max] intersected
 * with u_prev +- du_max; when they do not meet (u_prev already outside the
 * amplitude bounds, e.g. after new settings) the nearest end of the
 * increment range, i.e. back toward the bounds at the fastest allowed rate. */
void auvmpc_mpc_first_step_range(const auvmpc_loop_settings_t *ls, const auvmpc_real_t u_prev[N],
                                 auvmpc_real_t lo[N], auvmpc_real_t hi[N])
{
    int d;
    for (d = 0; d < N; ++d) {
        const auvmpc_real_t a = u_prev[d] - ls->du_max[d];
        const auvmpc_real_t b = u_prev[d] + ls->du_max[d];
        lo[d] = auvmpc_mpc_clamp(ls->u_min[d], a, b);
        hi[d] = auvmpc_mpc_clamp(ls->u_max[d], a, b);
    }
}

/* Does the loop carry soft rows (some step and some finite output bound)? */
bool auvmpc_mpc_has_slack(const auvmpc_loop_settings_t *ls)
{
    int d;
    if (ls->n_soft_steps <= 0) {
        return false;
    }
    for (d = 0; d < N; ++d) {
        if (!auvmpc_condense_absent(ls->y_min[d]) || !auvmpc_condense_absent(ls->y_max[d])) {
            return true;
        }
    }
    return false;
}

/* Number of soft rows the condensing writes (before the amplitude rows):
 * the present sides of every DOF at every soft step. */
int auvmpc_mpc_soft_rows(const auvmpc_loop_settings_t *ls)
{
    int per = 0;
    int d;
    if (!auvmpc_mpc_has_slack(ls)) {
        return 0;
    }
    for (d = 0; d < N; ++d) {
        per += (auvmpc_condense_absent(ls->y_min[d]) ? 0 : 1) + (auvmpc_condense_absent(ls->y_max[d]) ? 0 : 1);
    }
    return per * ls->n_soft_steps;
}

/* Soft steps spread over 1..np: the first step (where a disturbance shows up
 * first), the last, and the others evenly in between. */
void auvmpc_mpc_soft_steps(int np, int n_soft, int steps[AUVMPC_SOFT_STEPS_MAX])
{
    int k;
    for (k = 0; k < AUVMPC_SOFT_STEPS_MAX; ++k) {
        steps[k] = 0;
    }
    if (n_soft == 1) {
        steps[0] = 1;
        return;
    }
    for (k = 0; k < n_soft && k < AUVMPC_SOFT_STEPS_MAX; ++k) {
        /* 1 + round(k (np - 1) / (n_soft - 1)), integer arithmetic */
        steps[k] = 1 + (2 * k * (np - 1) + (n_soft - 1)) / (2 * (n_soft - 1));
    }
}

/* --------------------------------------------------------- warm start */

int auvmpc_mpc_warm_in(const auvmpc_loop_settings_t *ls, const auvmpc_real_t u_prev[N], int base,
                       const int16_t *warm, int n_in, int16_t warm_now[AUVMPC_QP_ACTIVE_MAX],
                       int16_t slots[2 * N * AUVMPC_NC_MAX], int *n_amp)
{
    int n_now = 0;
    int b;
    for (b = 0; b < n_in && b < AUVMPC_QP_ACTIVE_MAX; ++b) {
        const int k = warm[b];
        if (k < base) {
            warm_now[n_now++] = (int16_t)k;
        } else {
            int j;
            if (*n_amp < 0) {
                *n_amp = auvmpc_condense_amplitude_slots(ls->nc, u_prev, ls->u_min, ls->u_max, ls->du_max, slots);
            }
            for (j = 0; j < *n_amp; ++j) {
                if (slots[j] == k - base) {
                    warm_now[n_now++] = (int16_t)(base + j);
                    break;
                }
            }
        }
    }
    return n_now;
}

void auvmpc_mpc_warm_out(const auvmpc_loop_settings_t *ls, const auvmpc_real_t u_prev[N], int base,
                         const int16_t *active, int n_active, int16_t *warm, int16_t slots[2 * N * AUVMPC_NC_MAX],
                         int *n_amp)
{
    int b;
    for (b = 0; b < n_active && b < AUVMPC_QP_ACTIVE_MAX; ++b) {
        const int k = active[b];
        if (k >= base && *n_amp < 0) {
            *n_amp = auvmpc_condense_amplitude_slots(ls->nc, u_prev, ls->u_min, ls->u_max, ls->du_max, slots);
        }
        warm[b] = (int16_t)(k >= base && k - base < *n_amp ? base + slots[k - base] : k);
    }
}
