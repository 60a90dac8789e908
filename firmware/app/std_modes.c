/*
 * The MAVLink standard modes protocol (see std_modes.h): the firmware's
 * modes as AVAILABLE_MODES, CURRENT_MODE, and the standard modes among them
 * for MAV_CMD_DO_SET_STANDARD_MODE.
 */
#include "std_modes.h"

#include <string.h>

#include "mavlink_cfg.h"

/* One mode: custom_mode (AUVMPC_MODE), standard mode, MAV_MODE_PROPERTY
 * flags, name (also for the standard ones: ground stations without the
 * protocol's names show it; QGroundControl names standard modes itself). */
typedef struct {
    uint8_t custom;
    uint8_t standard;
    uint8_t properties;
    char name[10];
} std_mode_t;

/* The order is the index of AVAILABLE_MODES (1-based). CIRCLE (the paper's
 * spiral from the SPI_* parameters) is no MAV_STANDARD_MODE_ORBIT (a circle
 * around a point given by the ground station), and QGroundControl offers no
 * ORBIT in its mode list: custom, marked advanced. */
static const std_mode_t std_modes[AUVMPC_STD_MODES_N] = {
    {AUVMPC_MODE_POSHOLD, MAV_STANDARD_MODE_POSITION_HOLD, 0u, "POSHOLD"},
    {AUVMPC_MODE_AUTO, MAV_STANDARD_MODE_MISSION, 0u, "AUTO"},
    {AUVMPC_MODE_GUIDED, MAV_STANDARD_MODE_NON_STANDARD, 0u, "GUIDED"},
    {AUVMPC_MODE_CIRCLE, MAV_STANDARD_MODE_NON_STANDARD, MAV_MODE_PROPERTY_ADVANCED, "CIRCLE"},
    {AUVMPC_MODE_MANUAL, MAV_STANDARD_MODE_NON_STANDARD, 0u, "MANUAL"},
    {AUVMPC_MODE_STABILIZE, MAV_STANDARD_MODE_NON_STANDARD, 0u, "STABILIZE"},
    {AUVMPC_MODE_ALT_HOLD, MAV_STANDARD_MODE_ALTITUDE_HOLD, 0u, "ALT_HOLD"},
    {AUVMPC_MODE_SURFACE, MAV_STANDARD_MODE_NON_STANDARD, 0u, "SURFACE"},
    {AUVMPC_MODE_ACRO, MAV_STANDARD_MODE_NON_STANDARD, MAV_MODE_PROPERTY_ADVANCED, "ACRO"},
};

uint8_t auvmpc_std_modes_request(auvmpc_std_modes_t *s, uint32_t msgid, float index)
{
    uint8_t i;
    if (msgid != MAVLINK_MSG_ID_AVAILABLE_MODES || index < 0.0f || index >= (float)AUVMPC_STD_MODES_N + 1.0f) {
        return MAV_RESULT_DENIED;
    }
    i = index >= 1.0f ? (uint8_t)index : 0u; /* 0 (or NaN: unset): every mode; a fraction: its integer part */
    s->next = i != 0u ? i : 1u;
    s->last = i != 0u ? i : (uint8_t)AUVMPC_STD_MODES_N;
    return MAV_RESULT_ACCEPTED;
}

bool auvmpc_std_modes_next(auvmpc_std_modes_t *s, mavlink_available_modes_t *am)
{
    const std_mode_t *e;
    if (s->next == 0u || s->next > s->last) {
        return false;
    }
    e = &std_modes[s->next - 1u];
    memset(am, 0, sizeof *am);
    am->number_modes = (uint8_t)AUVMPC_STD_MODES_N;
    am->mode_index = s->next;
    am->standard_mode = e->standard;
    am->custom_mode = e->custom;
    am->properties = e->properties;
    memcpy(am->mode_name, e->name, sizeof e->name);
    s->next++;
    return true;
}

void auvmpc_std_modes_current(uint32_t mode, mavlink_current_mode_t *cm)
{
    unsigned k;
    cm->standard_mode = MAV_STANDARD_MODE_NON_STANDARD;
    cm->custom_mode = mode;
    cm->intended_custom_mode = 0u;
    for (k = 0; k < AUVMPC_STD_MODES_N; ++k) {
        if (std_modes[k].custom == mode) {
            cm->standard_mode = std_modes[k].standard;
        }
    }
}

bool auvmpc_std_modes_changed(auvmpc_std_modes_t *s, uint32_t mode)
{
    const bool changed = mode + 1u != s->seen;
    s->seen = mode + 1u;
    return changed;
}

uint32_t auvmpc_std_modes_custom_of(float standard_mode)
{
    /* the three standard modes of the table */
    if (standard_mode == (float)MAV_STANDARD_MODE_POSITION_HOLD) {
        return AUVMPC_MODE_POSHOLD;
    }
    if (standard_mode == (float)MAV_STANDARD_MODE_ALTITUDE_HOLD) {
        return AUVMPC_MODE_ALT_HOLD;
    }
    return standard_mode == (float)MAV_STANDARD_MODE_MISSION ? (uint32_t)AUVMPC_MODE_AUTO : 0u;
}

const char *auvmpc_std_modes_name(uint32_t mode)
{
    unsigned k;
    for (k = 0; k < AUVMPC_STD_MODES_N; ++k) {
        if (std_modes[k].custom == mode) {
            return std_modes[k].name;
        }
    }
    return "?";
}
