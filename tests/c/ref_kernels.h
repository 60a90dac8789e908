/*
 * Reference kernels for the tests: plain, slow code written from the math of
 * docs/model.md and docs/mpc.md, sharing no code with firmware/src (no call
 * into the library, no include of its private headers). They are the
 * independent twins the fast paths are compared with (docs/kernels.md):
 *
 *  - ref_qp_*: the condensed QP of one loop, in double whatever the build's
 *    precision, H formed whole (both triangles) as 2 sum Gamma_i' Q_i
 *    Gamma_i + 2 diag(r s^2), the soft and amplitude rows as docs/mpc.md
 *    states them;
 *  - ref_j, ref_current_body, ref_c, ref_d, ref_g, ref_minv, ref_wrap_pi:
 *    the vehicle model (docs/model.md), in double;
 *  - ref_seq_add_output: one output's H and f update in the library's
 *    precision, each entry's five terms added one after the other in row
 *    order (the order the library's sparse pass claims, for the bit-for-bit
 *    comparisons);
 *  - ref_dot4: a dot product in the library's precision with four partial
 *    sums combined as (s0 + s1) + (s2 + s3) (the order linalg.h claims).
 *
 * Everything is static inline: each test file that includes this header gets its
 * own copy. Sizes are the library's compile-time maxima (config.h).
 */
#ifndef AUVMPC_TESTS_REF_KERNELS_H
#define AUVMPC_TESTS_REF_KERNELS_H

#include <math.h>
#include <stdbool.h>
#include <string.h>

#include "auvmpc/config.h"
#include "auvmpc/model.h"
#include "auvmpc/qp.h"

#define REF_N AUVMPC_NDOF
#define REF_NV AUVMPC_QP_NV_MAX
#define REF_NC AUVMPC_QP_NC_MAX
#define REF_PI 3.14159265358979323846

/* ------------------------------------------------------------- the model */

/* J(eta) = blockdiag(J1, J2), J1 = R_z(psi) R_y(theta), J2 = diag(1, 1/cos
 * theta) with |cos theta| kept >= 1e-3 (docs/model.md). */
static inline void ref_j(double theta, double psi, double j[REF_N * REF_N])
{
    const double st = sin(theta), ct = cos(theta), sp = sin(psi), cp = cos(psi);
    double ct_safe = ct;
    int k;
    for (k = 0; k < REF_N * REF_N; ++k) {
        j[k] = 0;
    }
    j[0 * REF_N + 0] = cp * ct;
    j[0 * REF_N + 1] = -sp;
    j[0 * REF_N + 2] = cp * st;
    j[1 * REF_N + 0] = sp * ct;
    j[1 * REF_N + 1] = cp;
    j[1 * REF_N + 2] = sp * st;
    j[2 * REF_N + 0] = -st;
    j[2 * REF_N + 2] = ct;
    j[3 * REF_N + 3] = 1;
    if (fabs(ct_safe) < 1e-3) {
        ct_safe = ct_safe < 0 ? -1e-3 : 1e-3;
    }
    j[4 * REF_N + 4] = 1 / ct_safe;
}

/* nu_c = [J1' v_c; 0; 0]: a NED current seen in the body frame. */
static inline void ref_current_body(double theta, double psi, const double v_c[3], double nu_c[REF_N])
{
    double j[REF_N * REF_N];
    int r;
    int c;
    ref_j(theta, psi, j);
    for (r = 0; r < REF_N; ++r) {
        nu_c[r] = 0;
    }
    for (r = 0; r < 3; ++r) {
        for (c = 0; c < 3; ++c) {
            nu_c[r] += j[c * REF_N + r] * v_c[c];
        }
    }
}

/* M^-1 (diagonal): 1 / (m - X_udot), ..., 1 / (Iz - N_rdot). */
static inline void ref_minv(const auvmpc_vehicle_t *v, double minv[REF_N])
{
    minv[0] = 1 / ((double)v->m - (double)v->x_udot);
    minv[1] = 1 / ((double)v->m - (double)v->y_vdot);
    minv[2] = 1 / ((double)v->m - (double)v->z_wdot);
    minv[3] = 1 / ((double)v->iy - (double)v->m_qdot);
    minv[4] = 1 / ((double)v->iz - (double)v->n_rdot);
}

/* C(nu) = C_RB + C_A for nu = [u v w q r] (docs/model.md): C03 = (m - Z_wdot) w,
 * C04 = -(m - Y_vdot) v, C14 = (m - X_udot) u, C23 = -(m - X_udot) u, skew. */
static inline void ref_c(const auvmpc_vehicle_t *v, const double nu[REF_N], double c[REF_N * REF_N])
{
    const double m = (double)v->m;
    const double c03 = (m - (double)v->z_wdot) * nu[2];
    const double c04 = -(m - (double)v->y_vdot) * nu[1];
    const double c14 = (m - (double)v->x_udot) * nu[0];
    const double c23 = -(m - (double)v->x_udot) * nu[0];
    int k;
    for (k = 0; k < REF_N * REF_N; ++k) {
        c[k] = 0;
    }
    c[0 * REF_N + 3] = c03;
    c[3 * REF_N + 0] = -c03;
    c[0 * REF_N + 4] = c04;
    c[4 * REF_N + 0] = -c04;
    c[1 * REF_N + 4] = c14;
    c[4 * REF_N + 1] = -c14;
    c[2 * REF_N + 3] = c23;
    c[3 * REF_N + 2] = -c23;
}

/* D(nu) = diag(d_lin + d_quad |nu|). */
static inline void ref_d(const auvmpc_vehicle_t *v, const double nu[REF_N], double d[REF_N * REF_N])
{
    int k;
    for (k = 0; k < REF_N * REF_N; ++k) {
        d[k] = 0;
    }
    for (k = 0; k < REF_N; ++k) {
        d[k * REF_N + k] = (double)v->d_lin[k] + (double)v->d_quad[k] * fabs(nu[k]);
    }
}

/* g(eta) = [0 0 0 W GM_L sin(theta) 0]. */
static inline void ref_g(const auvmpc_vehicle_t *v, double theta, double g[REF_N])
{
    int k;
    for (k = 0; k < REF_N; ++k) {
        g[k] = 0;
    }
    g[3] = (double)v->w_gml * sin(theta);
}

/* An angle mapped to (-pi, pi]. */
static inline double ref_wrap_pi(double a)
{
    while (a > REF_PI) {
        a -= 2 * REF_PI;
    }
    while (a <= -REF_PI) {
        a += 2 * REF_PI;
    }
    return a;
}

/* ------------------------------------------------------ the condensed QP */

/* A bound of magnitude AUVMPC_QP_INF or more is absent. */
static inline bool ref_absent(double v)
{
    return fabs(v) >= (double)AUVMPC_QP_INF;
}

typedef struct {
    int nz;         /* 5 nc increments */
    int n;          /* nz (+1: the slack) */
    int m;          /* rows */
    bool has_slack;
    double H[REF_NV * REF_NV];
    double f[REF_NV];
    double lb[REF_NV];
    double ub[REF_NV];
    double A[REF_NC * REF_NV];
    double b[REF_NC];
    double cost_const; /* sum of e' Q e for dU = 0 */
} ref_qp_t;

/* H = 2 diag(r s^2) over the Nc blocks, f = 0, -1 <= z <= 1, 0 <= slack. */
static inline void ref_qp_begin(ref_qp_t *q, int nc, bool has_slack, const auvmpc_real_t r[REF_N],
                         const auvmpc_real_t s[REF_N])
{
    int i;
    memset(q, 0, sizeof *q);
    q->nz = REF_N * nc;
    q->has_slack = has_slack;
    q->n = q->nz + (has_slack ? 1 : 0);
    for (i = 0; i < q->nz; ++i) {
        const int d = i % REF_N;
        q->H[i * q->n + i] = 2 * (double)r[d] * (double)s[d] * (double)s[d];
        q->lb[i] = -1;
        q->ub[i] = 1;
    }
    if (has_slack) {
        q->lb[q->nz] = 0;
        q->ub[q->nz] = (double)AUVMPC_QP_INF;
    }
}

/* One output y = phi + G z (G: 5 x nz, row-major) with weight diag(w) and
 * reference yref: H += 2 G' W G (whole matrix), f += 2 G' W (phi - yref). */
static inline void ref_qp_add_output(ref_qp_t *q, const double *g, const double phi[REF_N], const double yref[REF_N],
                              const auvmpc_real_t w[REF_N])
{
    double e[REF_N];
    int r;
    int a;
    int b;
    for (r = 0; r < REF_N; ++r) {
        e[r] = phi[r] - yref[r];
        q->cost_const += (double)w[r] * e[r] * e[r];
    }
    for (a = 0; a < q->nz; ++a) {
        for (r = 0; r < REF_N; ++r) {
            q->f[a] += 2 * (double)w[r] * g[r * q->nz + a] * e[r];
        }
        for (b = 0; b < q->nz; ++b) {
            double h = 0;
            for (r = 0; r < REF_N; ++r) {
                h += g[r * q->nz + a] * (double)w[r] * g[r * q->nz + b];
            }
            q->H[a * q->n + b] += 2 * h;
        }
    }
}

/* The soft rows of one output: y_min - s w <= phi + G z <= y_max + s w,
 * divided by w = (y_max - y_min) / 2 when both sides are bounded (else 1),
 * upper side first, for each DOF. */
static inline void ref_qp_soft_rows(ref_qp_t *q, const double *g, const double phi[REF_N], const auvmpc_real_t y_min[REF_N],
                             const auvmpc_real_t y_max[REF_N])
{
    int d;
    if (!q->has_slack) {
        return;
    }
    for (d = 0; d < REF_N; ++d) {
        const bool lo = !ref_absent((double)y_min[d]);
        const bool hi = !ref_absent((double)y_max[d]);
        const double w = lo && hi ? ((double)y_max[d] - (double)y_min[d]) / 2 : 1;
        int side;
        for (side = 0; side < 2; ++side) {
            const double sign = side == 0 ? 1 : -1;
            const double bound = side == 0 ? (double)y_max[d] : (double)y_min[d];
            double *row;
            int k;
            if (!(side == 0 ? hi : lo)) {
                continue;
            }
            row = q->A + q->m * q->n;
            for (k = 0; k < q->nz; ++k) {
                row[k] = sign * g[d * q->nz + k] / w;
            }
            row[q->nz] = -1;
            q->b[q->m] = sign * (bound - phi[d]) / w;
            q->m += 1;
        }
    }
}

/* The hard amplitude rows u_min <= u_prev + sum_{j <= i} s z_j <= u_max of
 * steps i = 0..nc-1, upper side first, divided by s; a right-hand side is
 * raised to -(i + 1) (what i + 1 increments can reach), and a row whose
 * right-hand side is >= i + 1 is implied by the increment bounds and left
 * out (docs/mpc.md). */
static inline void ref_qp_amplitude_rows(ref_qp_t *q, int nc, const auvmpc_real_t u_prev[REF_N],
                                  const auvmpc_real_t u_min[REF_N], const auvmpc_real_t u_max[REF_N],
                                  const auvmpc_real_t s[REF_N])
{
    int i;
    int d;
    int side;
    for (i = 0; i < nc; ++i) {
        for (d = 0; d < REF_N; ++d) {
            for (side = 0; side < 2; ++side) {
                const double sign = side == 0 ? 1 : -1;
                const double bound = side == 0 ? (double)u_max[d] : (double)u_min[d];
                double rhs;
                double *row;
                int j;
                if (ref_absent(bound)) {
                    continue;
                }
                rhs = sign * (bound - (double)u_prev[d]) / (double)s[d];
                if (rhs < -(i + 1)) {
                    rhs = -(i + 1);
                }
                if (rhs >= i + 1) {
                    continue;
                }
                row = q->A + q->m * q->n;
                memset(row, 0, sizeof(double) * (size_t)q->n);
                for (j = 0; j <= i; ++j) {
                    row[j * REF_N + d] = sign;
                }
                q->b[q->m] = rhs;
                q->m += 1;
            }
        }
    }
}

/* The slack's cost l1 s + 1/2 l2 s^2. */
static inline void ref_qp_finish(ref_qp_t *q, auvmpc_real_t l1, auvmpc_real_t l2)
{
    if (q->has_slack) {
        q->H[q->nz * q->n + q->nz] = (double)l2;
        q->f[q->nz] = (double)l1;
    }
}

/* -------------------------------- the library's precision, its claimed order */

/* One output's H (lower triangle) and f update with the five terms of every
 * entry added one after the other in row order, all five (zeros included):
 * the sums that condense.h's sparse pass and its J-block pass claim. */
static inline void ref_seq_add_output(auvmpc_real_t *H, auvmpc_real_t *f, auvmpc_real_t *cost, int n, int nz,
                               const auvmpc_real_t *g, const auvmpc_real_t phi[REF_N],
                               const auvmpc_real_t yref[REF_N], const auvmpc_real_t q[REF_N])
{
    auvmpc_real_t e[REF_N];
    auvmpc_real_t w[REF_N];
    int r;
    int a;
    int b;
    for (r = 0; r < REF_N; ++r) {
        e[r] = phi[r] - yref[r];
        *cost += q[r] * e[r] * e[r];
    }
    for (a = 0; a < nz; ++a) {
        for (r = 0; r < REF_N; ++r) {
            w[r] = 2 * q[r] * g[r * nz + a];
        }
        for (r = 0; r < REF_N; ++r) {
            f[a] += w[r] * e[r];
        }
        for (b = 0; b <= a; ++b) {
            for (r = 0; r < REF_N; ++r) {
                H[a * n + b] += w[r] * g[r * nz + b];
            }
        }
    }
}

/* sum a_k b_k with four partial sums s_(k mod 4) over the first 4 floor(n/4)
 * terms, the rest into s0, combined as (s0 + s1) + (s2 + s3). */
static inline auvmpc_real_t ref_dot4(const auvmpc_real_t *a, const auvmpc_real_t *b, int n)
{
    auvmpc_real_t s[4] = {0, 0, 0, 0};
    const int n4 = (n / 4) * 4;
    int k;
    for (k = 0; k < n4; ++k) {
        s[k % 4] += a[k] * b[k];
    }
    for (; k < n; ++k) {
        s[0] += a[k] * b[k];
    }
    return (s[0] + s[1]) + (s[2] + s[3]);
}

#endif /* AUVMPC_TESTS_REF_KERNELS_H */
