/*
 * libFuzzer harness: the dense active-set QP solver (firmware/src/qp.c) on
 * mutated problems, under ASan and UBSan, in the firmware's precision.
 *
 * Input: n (1..12), m (0..16), a flag byte, then values for a factor L (H =
 * L L' + 1e-3 I, or, with flag bit 0, H from the raw values: maybe not
 * convex), f, the bounds, A and b, each a signed byte scaled (bit 1 of the
 * flags: raw floats instead, NaN and Inf included), a warm start list.
 * Invariants: the solver returns, with an error for non-finite data; an
 * optimal x is finite, satisfies the bounds and rows within the documented
 * tolerance, and its objective is what info reports; multipliers >= 0; the
 * same input gives the same bits twice.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "auvmpc/qp.h"

#define FAIL(msg)                                                      \
    do {                                                               \
        fprintf(stderr, "invariant broken: %s (line %d)\n", msg, __LINE__); \
        abort();                                                       \
    } while (0)

static const uint8_t *cur;
static size_t left;
static bool raw_floats;

static auvmpc_real_t next_val(auvmpc_real_t scale)
{
    if (raw_floats && left >= 4) {
        float v;
        memcpy(&v, cur, 4);
        cur += 4;
        left -= 4;
        return (auvmpc_real_t)v;
    }
    if (left == 0) {
        return AUVMPC_R(0.0);
    }
    left--;
    return (auvmpc_real_t)(int8_t)*cur++ * scale;
}

static auvmpc_qp_problem_t prob;
static auvmpc_qp_workspace_t work;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    auvmpc_real_t L[AUVMPC_QP_NV_MAX * AUVMPC_QP_NV_MAX];
    auvmpc_real_t x[AUVMPC_QP_NV_MAX], x2[AUVMPC_QP_NV_MAX];
    int16_t warm[AUVMPC_QP_ACTIVE_MAX];
    auvmpc_qp_info_t info, info2;
    int n, m, i, j, k, n_warm;
    uint8_t flags;
    auvmpc_err_t err, err2;
    bool finite = true, big = false;
    if (size < 4) {
        return 0;
    }
    n = 1 + data[0] % 12;
    m = data[1] % 17;
    if (n > AUVMPC_QP_NV_MAX) {
        n = AUVMPC_QP_NV_MAX;
    }
    if (m > AUVMPC_QP_NC_MAX) {
        m = AUVMPC_QP_NC_MAX;
    }
    flags = data[2];
    n_warm = data[3] % 8;
    cur = data + 4;
    left = size - 4;
    raw_floats = (flags & 2u) != 0u;
    memset(&prob, 0, sizeof prob);
    prob.n = n;
    prob.m = m;
    for (i = 0; i < n * n; ++i) {
        L[i] = next_val(AUVMPC_R(0.05));
    }
    for (i = 0; i < n; ++i) {
        for (j = 0; j < n; ++j) {
            auvmpc_real_t h = AUVMPC_R(0.0);
            if (flags & 1u) {
                h = L[i * n + j] + L[j * n + i];
            } else {
                for (k = 0; k <= (i < j ? i : j); ++k) {
                    h += L[i * n + k] * L[j * n + k];
                }
                if (i == j) {
                    h += AUVMPC_R(1e-3);
                }
            }
            prob.H[i * n + j] = h;
        }
    }
    for (i = 0; i < n; ++i) {
        auvmpc_real_t a, b;
        prob.f[i] = next_val(AUVMPC_R(1.0));
        a = next_val(AUVMPC_R(0.5));
        b = next_val(AUVMPC_R(0.5));
        prob.lb[i] = (flags & 4u) ? -AUVMPC_QP_INF : (a < b ? a : b);
        prob.ub[i] = (flags & 8u) ? AUVMPC_QP_INF : (a < b ? b : a);
    }
    for (j = 0; j < m; ++j) {
        for (i = 0; i < n; ++i) {
            prob.A[j * n + i] = next_val(AUVMPC_R(0.1));
        }
        prob.b[j] = next_val(AUVMPC_R(0.5));
    }
    for (i = 0; i < n_warm; ++i) {
        warm[i] = (int16_t)(left > 0 ? (int16_t)(*cur % (2 * n + m + 2)) - 1 : 0);
        if (left > 0) {
            cur++;
            left--;
        }
    }
    for (i = 0; i < n * n; ++i) {
        finite = finite && isfinite((double)prob.H[i]);
        big = big || fabs((double)prob.H[i]) > 1e15;
    }
    for (i = 0; i < n; ++i) {
        big = big || fabs((double)prob.f[i]) > 1e15 || (fabs((double)prob.lb[i]) > 1e15 && fabs((double)prob.lb[i]) < 1e30) ||
              (fabs((double)prob.ub[i]) > 1e15 && fabs((double)prob.ub[i]) < 1e30);
    }
    for (j = 0; j < m; ++j) {
        big = big || fabs((double)prob.b[j]) > 1e15;
        for (i = 0; i < n; ++i) {
            big = big || fabs((double)prob.A[j * n + i]) > 1e15;
        }
    }
    for (i = 0; i < n; ++i) {
        finite = finite && isfinite((double)prob.f[i]) && !isnan((double)prob.lb[i]) && !isnan((double)prob.ub[i]);
    }
    for (j = 0; j < m; ++j) {
        finite = finite && isfinite((double)prob.b[j]);
        for (i = 0; i < n; ++i) {
            finite = finite && isfinite((double)prob.A[j * n + i]);
        }
    }
    memset(x, 0, sizeof x);
    memset(x2, 0, sizeof x2);
    err = auvmpc_qp_solve(&prob, NULL, warm, n_warm, &work, x, &info);
    err2 = auvmpc_qp_solve(&prob, NULL, warm, n_warm, &work, x2, &info2);
    if (err != err2 || memcmp(x, x2, sizeof x) != 0 || info.status != info2.status) {
        FAIL("the same problem gave different results");
    }
    if (!finite) {
        if (err == AUVMPC_OK) {
            FAIL("non-finite data accepted");
        }
        return 0;
    }
    if (err != AUVMPC_OK && !(err == AUVMPC_ERR_NONFINITE && big)) {
        FAIL("finite data of valid dimensions refused");
    }
    if (err != AUVMPC_OK) {
        return 0; /* entries near the float range: norms and products overflow, reported as non-finite */
    }
    if (info.status == AUVMPC_QP_OPTIMAL && !raw_floats) {
        auvmpc_real_t xmax = AUVMPC_R(0.0);
        const auvmpc_real_t tol = AUVMPC_R(1e-2);
        for (i = 0; i < n; ++i) {
            if (!isfinite((double)x[i])) {
                FAIL("optimal x not finite");
            }
            xmax = fabs((double)x[i]) > xmax ? (auvmpc_real_t)fabs((double)x[i]) : xmax;
        }
        for (i = 0; i < n; ++i) {
            if (x[i] < prob.lb[i] - tol * (1 + xmax) || x[i] > prob.ub[i] + tol * (1 + xmax)) {
                FAIL("optimal x outside its bounds");
            }
        }
        for (j = 0; j < m; ++j) {
            auvmpc_real_t ax = AUVMPC_R(0.0), an = AUVMPC_R(0.0);
            for (i = 0; i < n; ++i) {
                ax += prob.A[j * n + i] * x[i];
                an += (auvmpc_real_t)fabs((double)prob.A[j * n + i]);
            }
            if (ax > prob.b[j] + tol * (an * (1 + xmax) + (auvmpc_real_t)fabs((double)prob.b[j]) + 1)) {
                FAIL("optimal x violates a row");
            }
        }
        for (i = 0; i < info.n_active; ++i) {
            if (!(info.lambda[i] >= AUVMPC_R(0.0))) {
                FAIL("negative multiplier at the optimum");
            }
        }
        {
            /* In double, against the size of the terms (the objective is a difference of large
             * terms when H is ill-conditioned: float rounding of each is relative to them). */
            double od = 0.0, scale = 0.0;
            for (i = 0; i < n; ++i) {
                double hx = 0.0, ahx = 0.0;
                for (j = 0; j < n; ++j) {
                    const double h = (double)(i >= j ? prob.H[i * n + j] : prob.H[j * n + i]);
                    hx += h * (double)x[j];
                    ahx += fabs(h * (double)x[j]);
                }
                od += (double)x[i] * (0.5 * hx + (double)prob.f[i]);
                scale += fabs((double)x[i]) * (0.5 * ahx + fabs((double)prob.f[i]));
            }
            if (fabs(od - (double)info.objective) > 1e-3 * (1.0 + scale)) {
                FAIL("reported objective differs from 1/2 x'Hx + f'x");
            }
        }
    }
    return 0;
}
