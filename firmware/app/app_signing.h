/**
 * @file app_signing.h
 * @brief MAVLink 2 signing: the key, signing outgoing frames, unsigned exceptions.
 *
 * State: whether keyed, the key and clock, the incoming streams.
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_SIGNING_H
#define AUVMPC_APP_SIGNING_H

typedef struct {
    mavlink_signing_t signing;
    mavlink_signing_streams_t signing_streams;
    bool keyed;
} app_signing_t;

/** Point the MAVLink channel at the signing state when keyed (sign outgoing, check incoming), or at none. */
void app_signing_apply(void);

/** SETUP_SIGNING: set the key and clock (stored), or disable signing with an all-zero key. */
void app_on_setup_signing(const mavlink_message_t *m);

#endif /* AUVMPC_APP_SIGNING_H */
