/**
 * @file app_signing.h
 * @brief MAVLink 2 signing: the key, signing outgoing frames, unsigned exceptions.
 *
 * State: whether keyed, the key and clock, the incoming streams, and whether
 * locked: start-up found a stored image it could not use (corrupt copies, an
 * unreadable medium), so it cannot prove no key was configured. Locked and
 * unkeyed, the firmware takes unsigned only what a keyed one takes unsigned
 * (read-only and navigation messages) plus SETUP_SIGNING with a non-zero
 * key, which sets the key and lifts the lock (docs/reliability.md).
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_SIGNING_H
#define AUVMPC_APP_SIGNING_H

typedef struct {
    mavlink_signing_t signing;
    mavlink_signing_streams_t signing_streams;
    bool keyed;
    bool locked; /* a lost image may have held a key: unsigned changes refused until a key is set */
} app_signing_t;

/**
 * Point the MAVLink channel at the signing state when keyed (sign outgoing, check incoming), locked (check
 * incoming, nothing verifies, the locked list decides), or at none.
 */
void app_signing_apply(void);

/**
 * SETUP_SIGNING: set the key and clock (stored; lifts the lock), or disable signing with an all-zero key (refused
 * while locked).
 */
void app_on_setup_signing(const mavlink_message_t *m);

#endif /* AUVMPC_APP_SIGNING_H */
