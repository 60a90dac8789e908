/*
 * Frames of the firmware application (app_frames.h): the local NED frame
 * around the origin (home) and the global frames, a mission item or guided
 * target in the local frame, the distance limit from home. A leaf: it
 * calls only app_text.h (the limit's STATUSTEXT).
 */
#include "mavlink_cfg.h"
#include "app_ctx.h"

/* Local NED metres to global degrees * 1e7 around the origin (flat earth). */
void app_local_to_global(float north, float east, int32_t *lat, int32_t *lon)
{
    *lat = app.mis.origin_lat + (int32_t)(north / APP_M_PER_E7);
    *lon = app.mis.origin_lon + (int32_t)(east / (APP_M_PER_E7 * app.mis.origin_lon_scale));
}

static void app_global_to_local(int32_t lat, int32_t lon, float *north, float *east)
{
    *north = (float)((int64_t)lat - (int64_t)app.mis.origin_lat) * APP_M_PER_E7;
    *east = (float)((int64_t)lon - (int64_t)app.mis.origin_lon) * APP_M_PER_E7 * app.mis.origin_lon_scale;
}

bool app_frame_global(uint8_t frame)
{
    return frame == MAV_FRAME_GLOBAL || frame == MAV_FRAME_GLOBAL_INT || frame == MAV_FRAME_GLOBAL_RELATIVE_ALT ||
           frame == MAV_FRAME_GLOBAL_RELATIVE_ALT_INT;
}

/* An item (or a guided target) in the local NED frame. Local frames: x, y in
 * m * 10^MIS_LOC_SCALE, z m down. Global frames (needs the origin): x, y in
 * degrees * 1e7, z m up above mean sea level (GLOBAL, GLOBAL_INT) or above
 * home (the RELATIVE_ALT frames); depth is its negative.
 * @return MAV_MISSION_ACCEPTED, or the error of MISSION_ACK. */
uint8_t app_item_to_local(const app_item_t *it, auvmpc_traj_waypoint_t *w)
{
    static const float scale[8] = {1.0f, 1e-1f, 1e-2f, 1e-3f, 1e-4f, 1e-5f, 1e-6f, 1e-7f};
    float x, y, z;
    if (it->frame == MAV_FRAME_LOCAL_NED) {
        int e = (int)app_p(app.mis.idx_loc_scale);
        e = e < 0 ? 0 : (e > 7 ? 7 : e);
        x = (float)it->x * scale[e];
        y = (float)it->y * scale[e];
        z = it->z;
    } else if (app_frame_global(it->frame)) {
        if (!app.mis.origin_set) {
            return MAV_MISSION_UNSUPPORTED_FRAME;
        }
        if (it->x < -900000000 || it->x > 900000000) {
            return MAV_MISSION_INVALID_PARAM5_X;
        }
        if (it->y < -1800000000 || it->y > 1800000000) {
            return MAV_MISSION_INVALID_PARAM6_Y;
        }
        app_global_to_local(it->x, it->y, &x, &y);
        z = (it->frame == MAV_FRAME_GLOBAL || it->frame == MAV_FRAME_GLOBAL_INT)
                ? -(it->z - (float)app.mis.origin_alt_mm * 1e-3f)
                : -it->z;
    } else {
        return MAV_MISSION_UNSUPPORTED_FRAME;
    }
    if (!(x >= -APP_MISSION_XY_MAX && x <= APP_MISSION_XY_MAX)) {
        return MAV_MISSION_INVALID_PARAM5_X;
    }
    if (!(y >= -APP_MISSION_XY_MAX && y <= APP_MISSION_XY_MAX)) {
        return MAV_MISSION_INVALID_PARAM6_Y;
    }
    if (!(z >= -APP_MISSION_Z_MAX && z <= APP_MISSION_Z_MAX)) {
        return MAV_MISSION_INVALID_PARAM7;
    }
    if (!(it->radius >= 0.0f && it->radius <= 1000.0f)) {
        return MAV_MISSION_INVALID_PARAM2;
    }
    if (it->yaw == it->yaw && !(it->yaw >= -360.0f && it->yaw <= 360.0f)) {
        return MAV_MISSION_INVALID_PARAM4; /* yaw: NaN (none) or an angle in degrees (MAVLink's unit) */
    }
    w->x = (auvmpc_real_t)x;
    w->y = (auvmpc_real_t)y;
    w->z = (auvmpc_real_t)z;
    w->accept_radius = (auvmpc_real_t)it->radius;
    w->yaw = (auvmpc_real_t)(it->yaw * 0.017453292519943295f); /* degrees -> rad; NaN stays NaN */
    return MAV_MISSION_ACCEPTED;
}

/* Distance of a local point from home (the local origin), m. */
static float app_home_dist(const auvmpc_traj_waypoint_t *w)
{
    return (float)APP_SQRT(w->x * w->x + w->y * w->y + w->z * w->z);
}

/* STATUSTEXT "<what> <n>: <d> m > MIS_MAX_DIST <lim>" (d: from home) when beyond the limit. */
bool app_within_limit(const auvmpc_traj_waypoint_t *w, const char *what, int n)
{
    const float d = app_home_dist(w);
    const float lim = app_p(app.mis.idx_max_dist);
    app_text_t t = {{0}, 0u};
    if (d <= lim) {
        return true;
    }
    app_text_s(&t, what);
    if (n >= 0) {
        app_text_s(&t, " ");
        app_text_u(&t, (uint32_t)n);
    }
    app_text_s(&t, ": ");
    app_text_u(&t, (uint32_t)(d + 0.5f));
    app_text_s(&t, " m > MIS_MAX_DIST ");
    app_text_u(&t, (uint32_t)(lim + 0.5f));
    app_statustext(MAV_SEVERITY_WARNING, t.buf);
    return false;
}
