/*
 * AUTO's direct lines joined at their corners: a mission of sharp turns
 * flown without a stop at each waypoint (app_mission.h, trajectory.h).
 */
#include "appmath.h"

#include "mavlink_cfg.h"
#include "app_ctx.h"

uint16_t app_mission_scan(uint16_t k, bool speed)
{
    while (k < app.mis.mission_count && APP_ITEM_SPEED(app.mis.mission_raw[k]) != speed) {
        ++k;
    }
    return k;
}

uint16_t app_mission_nav_first(void)
{
    return app_mission_skip(app_mission_first());
}

void app_leg_speed(uint16_t k, auvmpc_ref_limits_t *lim)
{
    uint16_t j = k;
    while (j > app_mission_first() && app.modes.speed_override <= 0.0f) {
        const app_item_t *it = &app.mis.mission_raw[--j];
        if (APP_ITEM_SPEED(*it) && it->radius > 0.0f) { /* -1, -2: no change */
            lim->speed = (auvmpc_real_t)it->radius;
            return;
        }
    }
}

bool app_join_ok(uint16_t k)
{
    const app_item_t *raw = app.mis.mission_raw;
    const uint16_t n = app_mission_skip((uint16_t)(k + 1u));
    return n < app.mis.mission_count && APP_ITEM_KIND(raw[k].frame) == APP_KIND_WAYPOINT &&
           app.mis.mission[k].yaw != app.mis.mission[k].yaw && APP_ITEM_KIND(raw[n].frame) != APP_KIND_DELAY &&
           app_p(app.modes.idx_mis_parts) != 0.0f;
}

/* Item k's position, not above the surface. */
static void app_item_point(uint16_t k, auvmpc_real_t p[3])
{
    const auvmpc_traj_waypoint_t *w = &app.mis.mission[k];
    p[0] = w->x;
    p[1] = w->y;
    p[2] = w->z > AUVMPC_R(0.0) ? w->z : AUVMPC_R(0.0);
}

/* The speed at item k coming from a (the leg in at lim): its corner's, no more than the leg
 * out allows (its own speed, app_leg_speed), 0 where it is not joined. */
static auvmpc_real_t app_join_speed(uint16_t k, const auvmpc_real_t a[3], const auvmpc_ref_limits_t *lim)
{
    auvmpc_real_t c[3], b[3];
    const uint16_t n = app_mission_skip((uint16_t)(k + 1u));
    auvmpc_ref_limits_t out = *lim;
    const auvmpc_real_t r = app.mis.mission[k].accept_radius > AUVMPC_R(0.0)
                                ? app.mis.mission[k].accept_radius
                                : (auvmpc_real_t)app_p(app.mis.idx_mis_acc);
    if (!app_join_ok(k)) {
        return AUVMPC_R(0.0);
    }
    app_item_point(k, c);
    app_item_point(n, b);
    app_leg_speed(n, &out);
    out.speed = out.speed < lim->speed ? out.speed : lim->speed; /* the slower leg's */
    return auvmpc_traj_corner_speed(&out, a, c, b, r);
}

auvmpc_err_t app_mission_direct(uint16_t from, const auvmpc_ref_limits_t *lim, bool shift, auvmpc_traj_direct_t *line,
                                auvmpc_traj_direct_t *next, uint16_t *join_item, uint64_t *t0_us)
{
    auvmpc_real_t to[3], nx[3], end[AUVMPC_NDOF];
    auvmpc_err_t err = AUVMPC_OK;
    const uint16_t n = app_mission_skip((uint16_t)(from + 1u)); /* over DO_CHANGE_SPEED items */
    auvmpc_ref_limits_t out = *lim;
    app_item_point(from, to);
    if (shift) {
        /* the line from the corner just reached: already the reference, its clock from that corner */
        *t0_us += (uint64_t)(line->t_end * AUVMPC_R(1e6));
        *line = *next;
    } else {
        err = auvmpc_traj_line_plan(line, lim, app.nav.eta, app.nav.eta[4], to, app.mis.mission[from].yaw,
                                    AUVMPC_R(0.0), app_join_speed(from, app.nav.eta, lim));
    }
    *join_item = 0u;
    if (err != AUVMPC_OK || !app_join_ok(from)) {
        return err;
    }
    app_item_point(n, nx);
    app_leg_speed(n, &out); /* the line on at its own speed */
    auvmpc_traj_direct_sample(line, line->t_end, end);
    err = auvmpc_traj_line_plan(next, &out, to, end[4], nx, app.mis.mission[n].yaw, line->v1,
                                app_join_speed(n, to, &out));
    if (err == AUVMPC_OK) {
        *join_item = n;
    }
    return err;
}
