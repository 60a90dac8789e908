/**
 * @file app_frames.h
 * @brief Frames: local NED around the origin (home), the global frames, items in the local frame.
 *
 * No state of its own: it reads the origin and the item type of app.mis
 * (app_mission.h) and the MIS_LOC_SCALE and MIS_MAX_DIST parameters. A
 * leaf below telemetry, modes and mission: it calls only app_text.h.
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_FRAMES_H
#define AUVMPC_APP_FRAMES_H

/** Local NED metres to global degrees * 1e7 around the origin (flat earth). O(1). */
void app_local_to_global(float north, float east, int32_t *lat, int32_t *lon);

/** Whether a MAV_FRAME is one of the global frames (degrees * 1e7, needs the origin). O(1). */
bool app_frame_global(uint8_t frame);

/** An item (or a guided target) in the local NED frame. Local frames: x, y in
 * m * 10^MIS_LOC_SCALE, z m down. Global frames (needs the origin): x, y in
 * degrees * 1e7, z m up above mean sea level (GLOBAL, GLOBAL_INT) or above
 * home (the RELATIVE_ALT frames); depth is its negative. The item's yaw
 * (param4, degrees as MAVLink gives it, NaN: none) in radians. O(1).
 * @return MAV_MISSION_ACCEPTED, or the error of MISSION_ACK. */
uint8_t app_item_to_local(const app_item_t *it, auvmpc_traj_waypoint_t *w);

/** Whether w is within MIS_MAX_DIST of home; if not, STATUSTEXT
 * "<what> <n>: <d> m > MIS_MAX_DIST <lim>" (n < 0: no number). O(1). */
bool app_within_limit(const auvmpc_traj_waypoint_t *w, const char *what, int n);

#endif /* AUVMPC_APP_FRAMES_H */
