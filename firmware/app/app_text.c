/*
 * Frames out and STATUSTEXT (app_text.h): the application's lowest layer.
 */
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"

void app_send(const mavlink_message_t *msg)
{
    uint8_t buf[MAVLINK_MAX_PACKET_LEN];
    const uint16_t len = mavlink_msg_to_send_buffer(buf, msg);
    if (auvmpc_hal_write(AUVMPC_HAL_STREAM_MAVLINK, buf, len)) {
        app.cnt.tx_frames++;
    } else {
        app.cnt.tx_overflow++;
    }
}

void app_statustext(uint8_t severity, const char *text)
{
    mavlink_message_t msg;
    char buf[APP_STATUSTEXT_LEN + 1];
    strncpy(buf, text, APP_STATUSTEXT_LEN);
    buf[APP_STATUSTEXT_LEN] = '\0';
    mavlink_msg_statustext_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, severity, buf, 0, 0);
    app_send(&msg);
}

/* STATUSTEXT "<prefix><name>: <reason>" without stdio. */
void app_statustext3(uint8_t severity, const char *a, const char *b, const char *c)
{
    char buf[APP_STATUSTEXT_LEN + 1];
    size_t n = 0;
    const char *parts[3];
    size_t k;
    parts[0] = a;
    parts[1] = b;
    parts[2] = c;
    for (k = 0; k < 3; ++k) {
        const char *p = parts[k];
        size_t j;
        for (j = 0; p != NULL && p[j] != '\0' && j < AUVMPC_PARAM_NAME_LEN * 4u && n < APP_STATUSTEXT_LEN; ++j) {
            buf[n++] = p[j];
        }
    }
    buf[n] = '\0';
    app_statustext(severity, buf);
}

void app_text_s(app_text_t *t, const char *s)
{
    const char *c = s;
    while (*c != '\0' && t->n < APP_STATUSTEXT_LEN) { /* bounded by the text's room */
        t->buf[t->n++] = *c++;
    }
    t->buf[t->n] = '\0';
}

void app_text_u(app_text_t *t, uint32_t v)
{
    char d[11];
    int k = 0;
    do {
        d[k++] = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v != 0u && k < 10);
    while (k > 0 && t->n < APP_STATUSTEXT_LEN) {
        t->buf[t->n++] = d[--k];
    }
    t->buf[t->n] = '\0';
}
