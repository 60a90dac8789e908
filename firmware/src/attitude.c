/*
 * The attitudes the loops linearise along (docs/mpc.md, "Prediction
 * modes"): the sines of the reference rows, shared by both loops of a step,
 * and the RTI rollout of the previous plan from the measured attitude.
 */
#include "realmath.h"
#include "mpc_internal.h"

/* The sines of the reference rows (scratch.ref_trig), computed for the rows
 * whose angles are not those of the last call: both loops of a step share
 * them, and a step_inner on another input still gets its own. */
static const auvmpc_real_t *auvmpc_mpc_ref_trig(auvmpc_controller_t *ctl, const auvmpc_input_t *in)
{
    const int np = ctl->settings.outer.np;
    const auvmpc_real_t *last = NULL; /* the row before, when computed or checked */
    int row;
    for (row = 0; row < np; ++row) {
        const auvmpc_real_t *e = in->eta_ref + row * N;
        auvmpc_real_t *at = ctl->scratch.ref_trig_at + 2 * row;
        auvmpc_real_t *sc = ctl->scratch.ref_trig + 4 * row;
        /* The same angles, bit for bit; zeros are recomputed (+0 and -0
         * compare equal but their sines differ). */
        if (!(at[0] == e[3] && at[1] == e[4] && e[3] != 0 && e[4] != 0)) {
            /* A reference often keeps its pitch from row to row (a helix,
             * straight legs): the same angle, the same sines. */
            if (last != NULL && at[-2] == e[3] && e[3] != 0) {
                sc[0] = last[0];
                sc[1] = last[1];
            } else {
                sc[0] = AUVMPC_SIN(e[3]);
                sc[1] = AUVMPC_COS(e[3]);
            }
            sc[2] = AUVMPC_SIN(e[4]);
            sc[3] = AUVMPC_COS(e[4]);
            at[0] = e[3];
            at[1] = e[4];
        }
        last = sc;
    }
    return ctl->scratch.ref_trig;
}

/* sin and cos of x: a Taylor polynomial for the small angles of one
 * prediction step (|x| <= 1/16: the first omitted terms, x^9/9! and
 * x^10/10!, are below 1e-17), the library's functions otherwise. */
static void auvmpc_mpc_sincos_step(auvmpc_real_t x, auvmpc_real_t *s, auvmpc_real_t *c)
{
    if (AUVMPC_FABSR(x) <= AUVMPC_R(0.0625)) {
        const auvmpc_real_t x2 = x * x;
        *s = x * (1 - x2 / 6 * (1 - x2 / 20 * (1 - x2 / 42 * (1 - x2 / 72))));
        *c = 1 - x2 / 2 * (1 - x2 / 12 * (1 - x2 / 30 * (1 - x2 / 56)));
    } else {
        *s = AUVMPC_SIN(x);
        *c = AUVMPC_COS(x);
    }
}

/* RTI mode (docs/mpc.md, "Prediction modes"): the sines [sin theta, cos
 * theta, sin psi, cos psi] of the attitude predicted for steps k+1 .. k+np
 * (rows 0 .. np-1, as the reference rows), from the measured attitude by
 * the kinematics of J2 (roll zero): theta(k+i+1) = theta(k+i) + Ts q_i,
 * psi(k+i+1) = psi(k+i) + Ts r_i / cos theta(k+i), with (q_i, r_i) the
 * previous step's plan shifted by one step (its row min(i + 1, nc - 1), the
 * last row held after the control horizon); without a plan (first step,
 * after a reset or new settings) the attitude is held, as in paper mode.
 * The angles are advanced by rotating their sines (angle addition), which
 * costs one pair of small-angle polynomials per step instead of four calls
 * of sin/cos. */
void auvmpc_mpc_rollout_trig(const auvmpc_controller_t *ctl, const auvmpc_input_t *in, auvmpc_real_t *trig)
{
    const int np = ctl->settings.outer.np;
    const int nc = ctl->settings.outer.nc;
    const auvmpc_real_t ts = ctl->settings.ts;
    auvmpc_real_t st = AUVMPC_SIN(in->eta[3]);
    auvmpc_real_t ct = AUVMPC_COS(in->eta[3]);
    auvmpc_real_t sp = AUVMPC_SIN(in->eta[4]);
    auvmpc_real_t cp = AUVMPC_COS(in->eta[4]);
    auvmpc_real_t dth_last = AUVMPC_R(0.0), dps_last = AUVMPC_R(0.0);
    auvmpc_real_t s_th = AUVMPC_R(0.0), c_th = AUVMPC_R(1.0), s_ps = AUVMPC_R(0.0), c_ps = AUVMPC_R(1.0);
    int i;
    for (i = 0; i < np; ++i) {
        const int row = i + 1 < nc ? i + 1 : nc - 1;
        static const auvmpc_real_t still[N] = {0, 0, 0, 0, 0};
        const auvmpc_real_t *u = ctl->plan_valid ? ctl->scratch.nu_plan + row * N : still;
        auvmpc_real_t ct_safe = ct;
        auvmpc_real_t dth, dps, t;
        if (ct_safe >= 0 && ct_safe < AUVMPC_MODEL_COS_MIN) {
            ct_safe = AUVMPC_MODEL_COS_MIN;
        } else if (ct_safe < 0 && ct_safe > -AUVMPC_MODEL_COS_MIN) {
            ct_safe = -AUVMPC_MODEL_COS_MIN;
        }
        dth = ts * u[3];
        dps = ts * u[4] / ct_safe;
        /* Held rates (the tail) with a level attitude repeat their increments. */
        if (i == 0 || dth != dth_last) {
            auvmpc_mpc_sincos_step(dth, &s_th, &c_th);
            dth_last = dth;
        }
        if (i == 0 || dps != dps_last) {
            auvmpc_mpc_sincos_step(dps, &s_ps, &c_ps);
            dps_last = dps;
        }
        t = st * c_th + ct * s_th;
        ct = ct * c_th - st * s_th;
        st = t;
        t = sp * c_ps + cp * s_ps;
        cp = cp * c_ps - sp * s_ps;
        sp = t;
        trig[4 * i + 0] = st;
        trig[4 * i + 1] = ct;
        trig[4 * i + 2] = sp;
        trig[4 * i + 3] = cp;
    }
}


/* The attitudes the loops linearise along: the rollout (outer RTI), the
 * reference (LTV) or none (paper: the measurement). */
const auvmpc_real_t *auvmpc_mpc_lin_trig(auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                                auvmpc_pred_mode_t mode)
{
    if (ctl->settings.outer.mode == AUVMPC_PRED_RTI && mode != AUVMPC_PRED_PAPER) {
        return ctl->scratch.lin_trig; /* computed by run_outer for this step */
    }
    return mode == AUVMPC_PRED_LTV ? auvmpc_mpc_ref_trig(ctl, in) : NULL;
}

const auvmpc_real_t *auvmpc_mpc_lin_trig_fresh(const auvmpc_controller_t *ctl, const auvmpc_input_t *in,
                                               auvmpc_pred_mode_t mode, auvmpc_real_t *trig)
{
    int row;
    if (ctl->settings.outer.mode == AUVMPC_PRED_RTI && mode != AUVMPC_PRED_PAPER) {
        auvmpc_mpc_rollout_trig(ctl, in, trig);
        return trig;
    }
    if (mode != AUVMPC_PRED_LTV) {
        return NULL;
    }
    for (row = 0; row < ctl->settings.outer.np; ++row) {
        const auvmpc_real_t *e = in->eta_ref + row * N;
        trig[4 * row] = AUVMPC_SIN(e[3]);
        trig[4 * row + 1] = AUVMPC_COS(e[3]);
        trig[4 * row + 2] = AUVMPC_SIN(e[4]);
        trig[4 * row + 3] = AUVMPC_COS(e[4]);
    }
    return trig;
}
