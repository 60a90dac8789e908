/* Reference trajectories sampled on board (see trajectory.h). */
#include "trajectory.h"

#include "appmath.h"

static auvmpc_real_t auvmpc_traj_clamp(auvmpc_real_t v, auvmpc_real_t lim)
{
    return v > lim ? lim : (v < -lim ? -lim : v);
}

void auvmpc_traj_spiral_sample(const auvmpc_traj_spiral_t *s, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF])
{
    auvmpc_traj_spiral_memo_t memo;
    memo.h = AUVMPC_R(0.0);
    memo.pitch = AUVMPC_R(0.0);
    auvmpc_traj_spiral_sample_memo(s, t, eta, &memo);
}

void auvmpc_traj_spiral_sample_memo(const auvmpc_traj_spiral_t *s, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF],
                                    auvmpc_traj_spiral_memo_t *memo)
{
    const auvmpc_real_t ph = s->omega * t;
    const auvmpc_real_t dx = s->radius * s->omega * APP_COS(ph);
    const auvmpc_real_t dy = -s->radius * s->omega * APP_SIN(ph);
    const auvmpc_real_t h = APP_SQRT(dx * dx + dy * dy);
    eta[0] = s->cx + s->radius * APP_SIN(ph);
    eta[1] = s->cy + s->radius * APP_COS(ph);
    eta[2] = s->z0 + s->vz * t;
    if (h > AUVMPC_R(0.0) && h == memo->h) {
        eta[3] = memo->pitch; /* the same atan2(-vz, h) */
    } else {
        eta[3] = (h > AUVMPC_R(0.0) || s->vz != AUVMPC_R(0.0)) ? APP_ATAN2(-s->vz, h) : AUVMPC_R(0.0);
        memo->h = h;
        memo->pitch = eta[3];
    }
    eta[4] = h > AUVMPC_R(0.0) ? APP_ATAN2(dy, dx) : AUVMPC_R(0.0);
}

int auvmpc_traj_path_sample(const auvmpc_traj_path_t *p, auvmpc_real_t t, auvmpc_real_t eta[AUVMPC_NDOF])
{
    auvmpc_real_t from[3];
    auvmpc_real_t dist = p->speed * (t > AUVMPC_R(0.0) ? t : AUVMPC_R(0.0));
    auvmpc_real_t psi = p->start_psi;
    auvmpc_real_t theta = AUVMPC_R(0.0);
    int i;
    int n = p->n < AUVMPC_TRAJ_WAYPOINTS_MAX ? p->n : AUVMPC_TRAJ_WAYPOINTS_MAX;
    from[0] = p->start[0];
    from[1] = p->start[1];
    from[2] = p->start[2];
    for (i = 0; i < n; ++i) {
        const auvmpc_real_t dx = p->wp[i].x - from[0];
        const auvmpc_real_t dy = p->wp[i].y - from[1];
        const auvmpc_real_t dz = p->wp[i].z - from[2];
        const auvmpc_real_t h = APP_SQRT(dx * dx + dy * dy);
        const auvmpc_real_t len = APP_SQRT(h * h + dz * dz);
        if (h > AUVMPC_R(1e-3)) {
            psi = APP_ATAN2(dy, dx);
        }
        theta = len > AUVMPC_R(1e-3) ? auvmpc_traj_clamp(APP_ATAN2(-dz, h), AUVMPC_TRAJ_PITCH_MAX) : theta;
        if (dist < len) {
            const auvmpc_real_t a = dist / len;
            eta[0] = from[0] + a * dx;
            eta[1] = from[1] + a * dy;
            eta[2] = from[2] + a * dz;
            eta[3] = theta;
            eta[4] = psi;
            return i;
        }
        dist -= len;
        from[0] = p->wp[i].x;
        from[1] = p->wp[i].y;
        from[2] = p->wp[i].z;
    }
    /* Path done: hold the last point, level, last heading. */
    eta[0] = from[0];
    eta[1] = from[1];
    eta[2] = from[2];
    eta[3] = AUVMPC_R(0.0);
    eta[4] = psi;
    return n;
}
