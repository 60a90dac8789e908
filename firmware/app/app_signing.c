/*
 * MAVLink 2 signing of the firmware application: the key (SETUP_SIGNING,
 * stored), signing outgoing frames and the messages accepted unsigned.
 */
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"

/* Once keyed, these (read-only or navigation) messages are still accepted
 * unsigned; everything that changes the vehicle must be signed. */
static bool app_accept_unsigned(const mavlink_status_t *status, uint32_t msgid)
{
    (void)status;
    switch (msgid) {
    case MAVLINK_MSG_ID_HEARTBEAT:
    case MAVLINK_MSG_ID_ODOMETRY:
    case MAVLINK_MSG_ID_AUVMPC_WATER_CURRENT:
    case MAVLINK_MSG_ID_PARAM_REQUEST_LIST:
    case MAVLINK_MSG_ID_PARAM_REQUEST_READ:
    case MAVLINK_MSG_ID_MISSION_REQUEST_LIST:
    case MAVLINK_MSG_ID_MISSION_REQUEST_INT:
    case MAVLINK_MSG_ID_MISSION_REQUEST:
    case MAVLINK_MSG_ID_MISSION_ACK:
    case MAVLINK_MSG_ID_TIMESYNC:
    case MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL:
    case MAVLINK_MSG_ID_REQUEST_DATA_STREAM:
        return true;
    default:
        return false;
    }
}

/* Locked (a stored image was lost, it may have held a key): what keyed
 * accepts unsigned, and SETUP_SIGNING, the way out (docs/reliability.md).
 * Called for every frame the parser could not verify: without streams
 * (app_signing_apply) no signature verifies, unsigned or signed. */
static bool app_accept_locked(const mavlink_status_t *status, uint32_t msgid)
{
    return msgid == MAVLINK_MSG_ID_SETUP_SIGNING || app_accept_unsigned(status, msgid);
}

void app_signing_apply(void)
{
    mavlink_status_t *st = mavlink_get_channel_status(APP_CHAN);
    if (app.sign.locked && !app.sign.keyed) {
        /* Check incoming frames, sign none (no key); no stream table: every
         * signature fails and app_accept_locked decides. */
        app.sign.signing.link_id = 0;
        app.sign.signing.flags = 0;
        app.sign.signing.accept_unsigned_callback = app_accept_locked;
        st->signing = &app.sign.signing;
        st->signing_streams = NULL;
    } else if (app.sign.keyed) {
        app.sign.signing.link_id = 0;
        app.sign.signing.flags = MAVLINK_SIGNING_FLAG_SIGN_OUTGOING;
        app.sign.signing.accept_unsigned_callback = app_accept_unsigned;
        memset(&app.sign.signing_streams, 0, sizeof app.sign.signing_streams);
        st->signing = &app.sign.signing;
        st->signing_streams = &app.sign.signing_streams;
    } else {
        st->signing = NULL;
        st->signing_streams = NULL;
    }
}

void app_on_setup_signing(const mavlink_message_t *m)
{
    mavlink_setup_signing_t s;
    size_t i;
    bool zero = true;
    mavlink_msg_setup_signing_decode(m, &s);
    if (!app_for_us(s.target_system, s.target_component)) {
        return;
    }
    for (i = 0; i < sizeof s.secret_key; ++i) {
        zero = zero && s.secret_key[i] == 0u;
    }
    if (zero && app.sign.locked) {
        /* Disabling needs the proof a lost image cannot give: a key first. */
        app.cnt.command_rejected++;
        app_statustext(MAV_SEVERITY_WARNING, "signing locked: a zero key cannot unlock, send a key");
        return;
    }
    if (zero) {
        app.sign.keyed = false;
        memset(app.sign.signing.secret_key, 0, sizeof app.sign.signing.secret_key);
        app.sign.signing.timestamp = 0;
        app_signing_apply();
        app_statustext(MAV_SEVERITY_NOTICE, app_store_save() ? "signing disabled" : "signing disabled, not stored");
        return;
    }
    if (s.initial_timestamp > APP_SIGN_TS_MAX) {
        /* Signed frames carry 48 bits of timestamp: a clock beyond them would
         * make every later frame stale (a lock-out only erasing the storage
         * would end). Refused, nothing changes. */
        app.cnt.command_rejected++;
        app_statustext(MAV_SEVERITY_WARNING, "signing refused: timestamp beyond 48 bits");
        return;
    }
    memcpy(app.sign.signing.secret_key, s.secret_key, sizeof s.secret_key);
    if (s.initial_timestamp > app.sign.signing.timestamp || !app.sign.keyed) {
        app.sign.signing.timestamp = s.initial_timestamp;
    }
    {
        const bool was_locked = app.sign.locked && !app.sign.keyed;
        app.sign.keyed = true;
        app.sign.locked = false;
        app_signing_apply();
        if (!app_store_save()) {
            app_statustext(MAV_SEVERITY_WARNING, "signing key set in RAM only, not stored");
        } else {
            app_statustext(MAV_SEVERITY_NOTICE, was_locked ? "signing key set, storage lock lifted" : "signing key set");
        }
    }
}
