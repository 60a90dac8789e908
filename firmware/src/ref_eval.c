/* A planned path at a time (reference.h): the node's phase (corner arc,
 * stop and turn, straight through) or the leg's S-curve, and the leash that
 * holds the path's clock when the vehicle falls behind. */
#include "ref_internal.h"

static void ref_zero(auvmpc_real_t *v, int n)
{
    int k;
    if (v != NULL) {
        for (k = 0; k < n; ++k) {
            v[k] = REF_ZERO;
        }
    }
}

/* Node i's stop-and-turn at local time x, from the attitude (th_in, ps_in). */
static void ref_eval_turn(const auvmpc_ref_node_t *nd, auvmpc_real_t th_in, auvmpc_real_t ps_in, auvmpc_real_t x,
                          auvmpc_real_t *eta, auvmpc_real_t *eta_dot)
{
    const auvmpc_real_t T = nd->t_line - nd->t_node;
    auvmpc_real_t w = REF_ONE;
    auvmpc_real_t wd = REF_ZERO;
    int k;
    if (T > REF_ZERO && x < T) {
        const auvmpc_real_t ph = REF_PI * (x > REF_ZERO ? x : REF_ZERO) / T;
        w = AUVMPC_R(0.5) * (REF_ONE - REF_COS(ph));
        wd = AUVMPC_R(0.5) * REF_PI / T * REF_SIN(ph);
    }
    for (k = 0; k < 3; ++k) {
        eta[k] = nd->p[k];
    }
    eta[3] = th_in + (nd->th_leg - th_in) * w;
    eta[4] = ps_in + (nd->ps_leg - ps_in) * w;
    if (eta_dot != NULL) {
        eta_dot[0] = REF_ZERO;
        eta_dot[1] = REF_ZERO;
        eta_dot[2] = REF_ZERO;
        eta_dot[3] = (nd->th_leg - th_in) * wd;
        eta_dot[4] = (nd->ps_leg - ps_in) * wd;
    }
}

/* Node i's arc at local time x (node i > 0, speed v > 0, d > 0). */
static void ref_eval_arc(const auvmpc_ref_node_t *prev, const auvmpc_ref_node_t *nd, auvmpc_real_t x,
                         auvmpc_real_t *eta, auvmpc_real_t *eta_dot, auvmpc_real_t *acc)
{
    const auvmpc_real_t R = nd->radius;
    const auvmpc_real_t v = nd->v;
    auvmpc_real_t al = v * x / R;
    auvmpc_real_t sa, ca, T[3], Tp[3], h2, h;
    int k;
    if (al < REF_ZERO) {
        al = REF_ZERO;
    }
    if (al > nd->angle) {
        al = nd->angle;
    }
    sa = REF_SIN(al);
    ca = REF_COS(al);
    for (k = 0; k < 3; ++k) {
        const auvmpc_real_t u = prev->u[k];
        const auvmpc_real_t w = nd->nrm[k];
        eta[k] = nd->p[k] - nd->d * u + R * sa * u + R * (REF_ONE - ca) * w;
        T[k] = ca * u + sa * w;
        Tp[k] = (-sa * u + ca * w) / R;
    }
    if (prev->u[2] == REF_ZERO && nd->nrm[2] == REF_ZERO) {
        /* a level arc: the heading turns with the arc's angle (no atan2 on the Cortex-M4F's horizon) */
        const auvmpc_real_t sg = prev->u[0] * nd->nrm[1] - prev->u[1] * nd->nrm[0] < REF_ZERO ? -REF_ONE : REF_ONE;
        eta[3] = REF_ZERO;
        eta[4] = prev->ps_leg + sg * al;
        if (eta_dot != NULL) {
            for (k = 0; k < 3; ++k) {
                eta_dot[k] = v * T[k];
            }
            eta_dot[3] = REF_ZERO;
            eta_dot[4] = sg * v / R;
        }
        if (acc != NULL) {
            for (k = 0; k < 3; ++k) {
                acc[k] = v * v * Tp[k];
            }
        }
        return;
    }
    h2 = T[0] * T[0] + T[1] * T[1];
    h = REF_SQRT(h2);
    {
        const auvmpc_real_t th = REF_ATAN2(-T[2], h);
        const auvmpc_real_t psi_leg = prev->ps_leg;
        eta[3] = ref_clamp(th, AUVMPC_REF_PITCH_MAX);
        eta[4] = psi_leg + auvmpc_wrap_pi(REF_ATAN2(T[1], T[0]) - psi_leg);
        if (eta_dot != NULL) {
            const auvmpc_real_t hp = (T[0] * Tp[0] + T[1] * Tp[1]) / h;
            for (k = 0; k < 3; ++k) {
                eta_dot[k] = v * T[k];
            }
            eta_dot[3] = REF_FABS(th) > AUVMPC_REF_PITCH_MAX ? REF_ZERO
                                                              : v * (h * (-Tp[2]) + T[2] * hp) / (h2 + T[2] * T[2]);
            eta_dot[4] = v * (T[0] * Tp[1] - T[1] * Tp[0]) / h2;
        }
    }
    if (acc != NULL) {
        for (k = 0; k < 3; ++k) {
            acc[k] = v * v * Tp[k];
        }
    }
}

int auvmpc_ref_path_eval(auvmpc_ref_path_t *path, auvmpc_real_t tau, auvmpc_real_t eta[AUVMPC_NDOF],
                         auvmpc_real_t *eta_dot, auvmpc_real_t *acc)
{
    const auvmpc_ref_limits_t *l = &path->lim;
    const auvmpc_ref_node_t *nd;
    int m = path->n;
    int i;
    if (m < 1 || m > AUVMPC_REF_POINTS_MAX) {
        ref_zero(eta, AUVMPC_NDOF);
        ref_zero(eta_dot, AUVMPC_NDOF);
        ref_zero(acc, 3);
        return 0;
    }
    if (!(tau > REF_ZERO)) {
        tau = REF_ZERO;
    }
    i = path->cursor;
    if (i < 0 || i >= m || path->node[i].t_node > tau) {
        i = 0;
    }
    while (i + 1 < m && path->node[i + 1].t_node <= tau) {
        ++i;
    }
    path->cursor = i;
    nd = &path->node[i];
    ref_zero(acc, 3);
    if (tau < nd->t_line || i + 1 >= m) {
        /* the node's phase (the end node holds for ever) */
        if (nd->v > REF_ZERO && nd->d > REF_ZERO && i > 0) {
            ref_eval_arc(&path->node[i - 1], nd, tau - nd->t_node, eta, eta_dot, acc);
        } else if (nd->v > REF_ZERO) {
            /* straight through: the point itself, along the leg */
            int k;
            for (k = 0; k < 3; ++k) {
                eta[k] = nd->p[k];
            }
            eta[3] = nd->th_leg;
            eta[4] = nd->ps_leg;
            if (eta_dot != NULL) {
                for (k = 0; k < 3; ++k) {
                    eta_dot[k] = nd->v * nd->u[k];
                }
                eta_dot[3] = REF_ZERO;
                eta_dot[4] = REF_ZERO;
            }
        } else {
            const auvmpc_real_t th_in = i == 0 ? path->th0 : path->node[i - 1].th_leg;
            const auvmpc_real_t ps_in = i == 0 ? path->ps0 : path->node[i - 1].ps_leg;
            ref_eval_turn(nd, th_in, ps_in, tau - nd->t_node, eta, eta_dot);
        }
        return i;
    }
    {
        /* the leg's straight part: accelerate, cruise, decelerate */
        const auvmpc_real_t v0 = nd->v;
        const auvmpc_real_t v1 = path->node[i + 1].v;
        const auvmpc_real_t vp = nd->v_peak;
        const auvmpc_real_t x = tau - nd->t_line;
        auvmpc_real_t s, v, a;
        int k;
        if (x < nd->t_dec) {
            /* the ramp up, then cruise */
            const auvmpc_real_t T1 = auvmpc_ref_scurve(l, v0, vp - v0, x, &s, &v, &a);
            if (x > T1) {
                s += vp * (x - T1);
                v = vp;
                a = REF_ZERO;
            }
        } else {
            (void)auvmpc_ref_scurve(l, vp, v1 - vp, x - nd->t_dec, &s, &v, &a);
            s += nd->s_dec;
        }
        for (k = 0; k < 3; ++k) {
            eta[k] = nd->p[k] + (nd->d + s) * nd->u[k];
        }
        eta[3] = nd->th_leg;
        eta[4] = nd->ps_leg;
        if (eta_dot != NULL) {
            for (k = 0; k < 3; ++k) {
                eta_dot[k] = v * nd->u[k];
            }
            eta_dot[3] = REF_ZERO;
            eta_dot[4] = REF_ZERO;
        }
        if (acc != NULL) {
            for (k = 0; k < 3; ++k) {
                acc[k] = a * nd->u[k];
            }
        }
    }
    return i;
}

/* Whether auvmpc_ref_path_eval, just called at tau (cursor set), gives the
 * same eta at every later time: the end node's phase once nothing in it
 * moves any more (its stop-and-turn over, or straight through; an arc still
 * turns). Later times keep the cursor there (nodes are in time order), and
 * these branches read tau only through x < T. */
static int ref_path_settled(const auvmpc_ref_path_t *path, auvmpc_real_t tau)
{
    const int i = path->cursor;
    const auvmpc_ref_node_t *nd = &path->node[i];
    if (i != path->n - 1 || !(tau > REF_ZERO)) {
        return 0;
    }
    if (nd->v > REF_ZERO) {
        return !(nd->d > REF_ZERO && i > 0);
    }
    return !(nd->t_line - nd->t_node > REF_ZERO && tau - nd->t_node < nd->t_line - nd->t_node);
}

/* The leash's rate one step on. */
static auvmpc_real_t ref_rate_next(const auvmpc_ref_path_t *p, auvmpc_real_t rate, int held, auvmpc_real_t dt)
{
    const auvmpc_real_t target = held ? REF_ZERO : REF_ONE;
    const auvmpc_real_t ramp = dt * p->lim.accel / p->lim.speed;
    auvmpc_real_t r = rate + ref_clamp(target - rate, ramp);
    return r < REF_ZERO ? REF_ZERO : (r > REF_ONE ? REF_ONE : r);
}

void auvmpc_ref_path_update(auvmpc_ref_path_t *path, auvmpc_real_t dt, const auvmpc_real_t *eta, int n,
                            auvmpc_real_t *now, auvmpc_real_t *rows)
{
    auvmpc_real_t here[AUVMPC_NDOF];
    auvmpc_real_t prev_psi;
    auvmpc_real_t tau = path->tau;
    auvmpc_real_t rate = path->rate;
    auvmpc_real_t tau1 = tau;
    auvmpc_real_t rate1 = rate;
    auvmpc_real_t raw_psi = REF_ZERO;
    int settled = 0;
    int j;
    int k;
    if (path->n < 1 || path->n > AUVMPC_REF_POINTS_MAX) {
        /* not planned: nothing to fly */
        ref_zero(now, AUVMPC_NDOF);
        ref_zero(rows, n > 0 ? n * AUVMPC_NDOF : 0);
        return;
    }
    (void)auvmpc_ref_path_eval(path, tau, here, NULL, NULL);
    if (eta != NULL) {
        const auvmpc_real_t ex = eta[0] - here[0];
        const auvmpc_real_t ey = eta[1] - here[1];
        const auvmpc_real_t ez = eta[2] - here[2];
        path->lag = REF_SQRT(ex * ex + ey * ey + ez * ez);
        path->held = path->lim.leash > REF_ZERO && path->lag > path->lim.leash ? 1 : 0;
    }
    prev_psi = eta != NULL ? eta[4] + auvmpc_wrap_pi(here[4] - eta[4]) : here[4];
    if (now != NULL) {
        for (k = 0; k < 4; ++k) {
            now[k] = here[k];
        }
        now[4] = prev_psi;
    }
    if (!(dt > REF_ZERO)) {
        dt = REF_ZERO;
    }
    for (k = 0; k < n; ++k) {
        auvmpc_real_t *row = rows + k * AUVMPC_NDOF;
        if (settled > 1) {
            /* the previous row is its own successor: the same pose, the same unwrapped yaw */
            for (j = 0; j < AUVMPC_NDOF; ++j) {
                row[j] = row[j - AUVMPC_NDOF];
            }
            continue;
        }
        rate = ref_rate_next(path, rate, path->held, dt);
        tau += rate * dt;
        if (k == 0) {
            tau1 = tau;
            rate1 = rate;
        }
        if (settled) {
            /* the end of the path: the rows' times only grow, the same pose */
            for (j = 0; j < 4; ++j) {
                row[j] = row[j - AUVMPC_NDOF];
            }
            row[4] = raw_psi;
        } else {
            (void)auvmpc_ref_path_eval(path, tau, row, NULL, NULL);
            settled = ref_path_settled(path, tau);
        }
        raw_psi = row[4];
        row[4] = prev_psi + auvmpc_wrap_pi(row[4] - prev_psi);
        /* settled and the yaw unwrapped onto itself: every later row is this one
         * (only row 0's time and rate are kept, the later ones only fed the evaluation) */
        settled += settled && row[4] == prev_psi;
        prev_psi = row[4];
    }
    if (n < 1) {
        rate1 = ref_rate_next(path, rate, path->held, dt);
        tau1 = tau + rate1 * dt;
    }
    path->tau = tau1 > path->t_end ? path->t_end : tau1;
    path->rate = rate1;
}
