/**
 * @file app_text.h
 * @brief Frames out and STATUSTEXT: the lowest layer of the application.
 *
 * No state of its own (it counts in app.cnt). Every module may call it; it
 * calls no other module of the application (only the HAL and mavgen's code).
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_TEXT_H
#define AUVMPC_APP_TEXT_H

/* A STATUSTEXT assembled from pieces and numbers, without stdio. */
typedef struct {
    char buf[APP_STATUSTEXT_LEN + 1];
    size_t n;
} app_text_t;

/** Frame one message and write it to the MAVLink stream (counts tx_frames or
 * tx_overflow). O(frame length), one frame buffer on the stack. */
void app_send(const mavlink_message_t *msg);

/** STATUSTEXT of a severity; text cut at APP_STATUSTEXT_LEN characters. O(text). */
void app_statustext(uint8_t severity, const char *text);

/** STATUSTEXT "<a><b><c>" without stdio (NULL pieces are empty). O(text). */
void app_statustext3(uint8_t severity, const char *a, const char *b, const char *c);

/** Append a string to a STATUSTEXT under construction (cut at its room). O(text). */
void app_text_s(app_text_t *t, const char *s);

/** Append an unsigned number in decimal to a STATUSTEXT under construction. O(digits). */
void app_text_u(app_text_t *t, uint32_t v);

#endif /* AUVMPC_APP_TEXT_H */
