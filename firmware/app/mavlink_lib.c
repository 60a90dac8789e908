/*
 * The MAVLink C library's helpers (mavgen's mavlink_helpers.h: framing,
 * parser, channel status, signing), compiled once for every module of the
 * app (mavlink_cfg.h: MAVLINK_SEPARATE_HELPERS declares them elsewhere),
 * and the one piece of the project's own: the message table's lookup.
 *
 * mavgen's mavlink_get_msg_entry bisects a table of mavlink_msg_entry_t,
 * 12 B an entry (a 32-bit msgid, padding) for every message of the dialect:
 * 2.6 KB of the Cortex-M4F's flash. The same table (MAVLINK_MESSAGE_CRCS,
 * same order, same bisection, so the same answer for every msgid) is kept
 * here with 16-bit msgids, 8 B an entry; a dialect message numbered above
 * 65535 would not fit and breaks the build (-Werror=overflow), rather than
 * being looked up wrongly. The entry found is copied to one static
 * mavlink_msg_entry_t that the caller reads at once (the helpers run on the
 * application's thread only: the parser and the framing of sends).
 */
#include "mavlink_cfg.h"

#define MAVLINK_GET_MSG_ENTRY /* ours, below */
#include "../mavlink_helpers.h" /* next to mavgen's protocol.h (-isystem .../c/auvmpc) */

typedef struct {
    uint16_t msgid;
    uint8_t crc_extra;
    uint8_t min_msg_len;
    uint8_t max_msg_len;
    uint8_t flags;
    uint8_t target_system_ofs;
    uint8_t target_component_ofs;
} app_msg_entry16_t;

static const app_msg_entry16_t app_msg_entries[] = MAVLINK_MESSAGE_CRCS;

const mavlink_msg_entry_t *mavlink_get_msg_entry(uint32_t msgid)
{
    static mavlink_msg_entry_t found;
    const app_msg_entry16_t *e;
    uint32_t low = 0u;
    uint32_t high = (uint32_t)(sizeof app_msg_entries / sizeof app_msg_entries[0]) - 1u;
    while (low < high) { /* mavgen's bisection: log2(entries) steps */
        uint32_t mid = (low + 1u + high) / 2u;
        if (msgid < app_msg_entries[mid].msgid) {
            high = mid - 1u;
            continue;
        }
        if (msgid > app_msg_entries[mid].msgid) {
            low = mid;
            continue;
        }
        low = mid;
        break;
    }
    e = &app_msg_entries[low];
    if (e->msgid != msgid) {
        return NULL; /* not in the table */
    }
    found.msgid = e->msgid;
    found.crc_extra = e->crc_extra;
    found.min_msg_len = e->min_msg_len;
    found.max_msg_len = e->max_msg_len;
    found.flags = e->flags;
    found.target_system_ofs = e->target_system_ofs;
    found.target_component_ofs = e->target_component_ofs;
    return &found;
}
