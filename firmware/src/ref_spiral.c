/* The paper's spiral reference, exact and sampled (reference.h). */
#include "ref_internal.h"

void auvmpc_ref_spiral_sample(const auvmpc_ref_spiral_t *s, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF])
{
    const auvmpc_real_t ph = s->omega * t;
    const auvmpc_real_t dx = s->radius * s->omega * REF_COS(ph);
    const auvmpc_real_t dy = -s->radius * s->omega * REF_SIN(ph);
    const auvmpc_real_t h = REF_SQRT(dx * dx + dy * dy);
    eta[0] = s->cx + s->radius * REF_SIN(ph);
    eta[1] = s->cy + s->radius * REF_COS(ph);
    eta[2] = s->z0 + s->vz * t;
    eta[3] = (h > REF_ZERO || s->vz != REF_ZERO) ? REF_ATAN2(-s->vz, h) : REF_ZERO;
    eta[4] = h > REF_ZERO ? REF_ATAN2(dy, dx) : REF_ZERO;
}

void auvmpc_ref_spiral_horizon(const auvmpc_ref_spiral_t *s, auvmpc_real_t t, auvmpc_real_t dt, int n,
                               auvmpc_real_t psi_now, auvmpc_real_t *now, auvmpc_real_t *eta)
{
    const auvmpc_real_t t1 = t + dt;
    const auvmpc_real_t step = s->omega * dt;
    const auvmpc_real_t cd = REF_COS(step);
    const auvmpc_real_t sd = REF_SIN(step);
    const auvmpc_real_t ph = s->omega * t1;
    auvmpc_real_t sn = REF_SIN(ph);
    auvmpc_real_t cs = REF_COS(ph);
    auvmpc_real_t here[AUVMPC_NDOF];
    auvmpc_real_t prev_psi;
    int k;
    auvmpc_ref_spiral_sample(s, t, here);
    prev_psi = psi_now + auvmpc_wrap_pi(here[4] - psi_now);
    here[4] = prev_psi;
    if (now != NULL) {
        for (k = 0; k < AUVMPC_NDOF; ++k) {
            now[k] = here[k];
        }
    }
    if (n < 1) {
        return;
    }
    auvmpc_ref_spiral_sample(s, t1, eta);
    for (k = 1; k < n; ++k) {
        const auvmpc_real_t *prev = eta + (k - 1) * AUVMPC_NDOF;
        auvmpc_real_t *row = eta + k * AUVMPC_NDOF;
        const auvmpc_real_t sn_next = sn * cd + cs * sd;
        const auvmpc_real_t cs_next = cs * cd - sn * sd;
        sn = sn_next;
        cs = cs_next;
        row[0] = s->cx + s->radius * sn;
        row[1] = s->cy + s->radius * cs;
        row[2] = s->z0 + s->vz * (t + dt * (auvmpc_real_t)(k + 1));
        row[3] = prev[3];
        row[4] = s->radius * s->omega == REF_ZERO ? REF_ZERO : prev[4] - step;
    }
    /* Continuous yaw (after the rows: each row's raw yaw steps from the raw one before). */
    for (k = 0; k < n; ++k) {
        auvmpc_real_t *row = eta + k * AUVMPC_NDOF;
        row[4] = prev_psi + auvmpc_wrap_pi(row[4] - prev_psi);
        prev_psi = row[4];
    }
}

/* numpy's mod(x, p) for p > 0: fmod, moved into [0, p). */
static auvmpc_real_t ref_np_mod(auvmpc_real_t x, auvmpc_real_t p)
{
    auvmpc_real_t m = REF_FMOD(x, p);
    if (m != REF_ZERO) {
        if (m < REF_ZERO) {
            m += p;
        }
    } else {
        m = REF_ZERO;
    }
    return m;
}

void auvmpc_ref_spiral_sample_sampled(const auvmpc_ref_spiral_t *s, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF],
                                      auvmpc_real_t *eta_dot, auvmpc_real_t *acc)
{
    const auvmpc_real_t R = s->radius;
    const auvmpc_real_t w = s->omega;
    const auvmpc_real_t sn = REF_SIN(w * t);
    const auvmpc_real_t cs = REF_COS(w * t);
    const auvmpc_real_t xd = R * w * cs;
    const auvmpc_real_t yd = -R * w * sn;
    const auvmpc_real_t zd = s->vz;
    const auvmpc_real_t xdd = -R * w * w * sn;
    const auvmpc_real_t ydd = -R * w * w * cs;
    const auvmpc_real_t zdd = REF_ZERO;
    const auvmpc_real_t h2 = xd * xd + yd * yd;
    const auvmpc_real_t h = REF_SQRT(h2);
    auvmpc_real_t theta = REF_ZERO;
    auvmpc_real_t psi = REF_ZERO;
    auvmpc_real_t theta_dot = REF_ZERO;
    auvmpc_real_t psi_dot = REF_ZERO;
    auvmpc_real_t wp;
    const auvmpc_real_t two_pi = AUVMPC_R(2.0) * REF_PI;
    if (h < AUVMPC_R(1e-9) && REF_FABS(zd) < AUVMPC_R(1e-9)) {
        /* at rest: the hold attitude (0, 0) */
    } else if (h < AUVMPC_R(1e-9)) {
        theta = REF_ATAN2(-zd, REF_ZERO);
    } else {
        const auvmpc_real_t h_dot = (xd * xdd + yd * ydd) / h;
        psi = REF_ATAN2(yd, xd);
        psi_dot = (xd * ydd - yd * xdd) / h2;
        theta = REF_ATAN2(-zd, h);
        theta_dot = (h * (-zdd) + zd * h_dot) / (h2 + zd * zd);
    }
    eta[0] = s->cx + R * sn;
    eta[1] = s->cy + R * cs;
    eta[2] = s->z0 + zd * t;
    eta[3] = theta;
    wp = ref_np_mod(psi + REF_PI, two_pi) - REF_PI;
    eta[4] = wp == -REF_PI ? REF_PI : wp;
    if (eta_dot != NULL) {
        eta_dot[0] = xd;
        eta_dot[1] = yd;
        eta_dot[2] = zd;
        eta_dot[3] = theta_dot;
        eta_dot[4] = psi_dot;
    }
    if (acc != NULL) {
        acc[0] = xdd;
        acc[1] = ydd;
        acc[2] = zdd;
    }
}

void auvmpc_ref_spiral_horizon_sampled(const auvmpc_ref_spiral_t *s, auvmpc_real_t t, auvmpc_real_t dt, int n,
                                       auvmpc_real_t psi_now, auvmpc_real_t *eta)
{
    const auvmpc_real_t two_pi = AUVMPC_R(2.0) * REF_PI;
    auvmpc_real_t raw_prev = REF_ZERO;
    auvmpc_real_t cum = REF_ZERO;
    auvmpc_real_t shift = REF_ZERO;
    int k;
    if (n < 1 || n > AUVMPC_NP_MAX) {
        return;
    }
    for (k = 0; k < n; ++k) {
        auvmpc_real_t *row = eta + k * AUVMPC_NDOF;
        auvmpc_real_t raw;
        auvmpc_ref_spiral_sample_sampled(s, t + (auvmpc_real_t)(k + 1) * dt, row, NULL, NULL);
        raw = row[4];
        if (k == 0) {
            shift = two_pi * REF_RINT((psi_now - raw) / two_pi);
        } else {
            /* numpy.unwrap, step by step: the correction of this difference, summed */
            const auvmpc_real_t dd = raw - raw_prev;
            auvmpc_real_t ddmod = ref_np_mod(dd - (-REF_PI), two_pi) + (-REF_PI);
            auvmpc_real_t pc;
            if (ddmod == -REF_PI && dd > REF_ZERO) {
                ddmod = REF_PI;
            }
            pc = ddmod - dd;
            if (REF_FABS(dd) < REF_PI) {
                pc = REF_ZERO;
            }
            cum = cum + pc;
            row[4] = raw + cum;
        }
        raw_prev = raw;
        row[4] = row[4] + shift;
    }
}
