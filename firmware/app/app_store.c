/*
 * Storage image of the firmware application: parameters, signing key and
 * clock, origin and mission, in one image with a CRC (little-endian on every
 * supported target); the port keeps it in redundant copies (hal.h). Start-up
 * from storage, and reporting its faults on every link (docs/reliability.md).
 */
#include <string.h>

#include "mavlink_cfg.h"
#include "app_ctx.h"

/* Image: magic u32, version u16, count u16, signature u32, values[count]
 * float, keyed u8, key[32], sign timestamp u64, then (version 2) origin set
 * u8, lat i32, lon i32, alt mm i32, mission count u16, count items of
 * (frame u8, x i32, y i32, z f32, radius f32, yaw f32), and a crc16 over all
 * before it. A version 1 image (no origin, no mission) still loads. */
static uint8_t app_store_img[AUVMPC_HAL_STORAGE_MAX]; /* one buffer for load and save */

static size_t app_put(uint8_t *img, size_t off, const void *src, size_t n)
{
    memcpy(img + off, src, n);
    return off + n;
}

uint16_t app_crc(const uint8_t *buf, size_t len)
{
    uint16_t crc;
    crc_init(&crc);
    crc_accumulate_buffer(&crc, (const char *)buf, (uint16_t)len);
    return crc;
}

/* STATUSTEXT of a text longer than one message (the path and reason of a
 * storage fault): MAVLink 2 chunks (id, chunk_seq), as ArduPilot sends them. */
static void app_store_text(uint8_t severity, const char *a, const char *b)
{
    char text[APP_STORE_TEXT_MAX + 1u];
    size_t n = 0, k;
    const char *parts[2];
    parts[0] = a;
    parts[1] = b;
    for (k = 0; k < 2u; ++k) {
        size_t j;
        for (j = 0; parts[k] != NULL && parts[k][j] != '\0' && n < APP_STORE_TEXT_MAX; ++j) {
            text[n++] = parts[k][j];
        }
    }
    text[n] = '\0';
    if (n <= APP_STATUSTEXT_LEN) {
        app_statustext(severity, text);
        return;
    }
    app.store.text_id = (uint16_t)(app.store.text_id + 1u == 0u ? 1u : app.store.text_id + 1u);
    /* The last chunk ends with a NUL: an empty one after a text of whole chunks. */
    for (k = 0; k * APP_STATUSTEXT_LEN <= n; ++k) {
        mavlink_message_t msg;
        char chunk[APP_STATUSTEXT_LEN + 1u];
        const size_t at = k * APP_STATUSTEXT_LEN;
        const size_t len = n - at < APP_STATUSTEXT_LEN ? n - at : APP_STATUSTEXT_LEN;
        memset(chunk, 0, sizeof chunk);
        memcpy(chunk, text + at, len);
        mavlink_msg_statustext_pack_chan(app.par.sysid, APP_COMPID, APP_CHAN, &msg, severity, chunk,
                                         app.store.text_id, (uint8_t)k);
        app_send(&msg);
    }
}

void app_store_report(void)
{
    auvmpc_hal_storage_info_t info;
    auvmpc_hal_storage_info(&info);
    if (app.store.repaired) {
        app_store_text(MAV_SEVERITY_WARNING, "storage: a copy was bad, restored from the other: ", info.reason);
    }
    if (app.sign.locked) {
        app_store_text(MAV_SEVERITY_CRITICAL, "storage lost, defaults in force: ", app.store.lost_reason);
        app_statustext(MAV_SEVERITY_CRITICAL, "signing locked: send SETUP_SIGNING to unlock");
    }
    if (!info.writable) {
        app_store_text(MAV_SEVERITY_ERROR, "storage cannot be written: ", info.reason);
    }
}

void app_store_poll(uint64_t now)
{
    auvmpc_hal_storage_info_t info;
    auvmpc_hal_storage_info(&info);
    if ((app.sign.locked || !info.writable) && now >= app.store.report_due) {
        app.store.repaired = false; /* said once, at boot */
        app_store_report();
        app.store.report_due = now + APP_STORE_REPORT_US;
    }
}

bool app_store_boot(void)
{
    auvmpc_hal_storage_info_t info;
    bool loaded = app_store_load();
    uint16_t i;
    size_t k;
    for (i = 0; loaded && i < auvmpc_params_count(); ++i) {
        if (auvmpc_params_check(i, app.par.params.value[i], 0) != AUVMPC_PARAM_OK) {
            loaded = false; /* every stored value must still pass its own check */
        }
    }
    auvmpc_hal_storage_info(&info);
    if (!loaded) {
        const char *why = info.reason;
        auvmpc_params_defaults(&app.par.params);
        app.sign.keyed = false;
        memset(&app.sign.signing, 0, sizeof app.sign.signing);
        app.mis.origin_set = false;
        app.mis.mission_count = 0;
        /* Something is stored (or may be) that cannot be proven unkeyed: a key
         * it held must not be dropped silently (app_signing.h). */
        app.sign.locked = info.copies_bad > 0u || info.copies_valid > 0u || !info.readable;
        if (info.copies_valid > 0u) {
            why = "an image of another layout, parameter table or range";
        }
        for (k = 0; why != NULL && why[k] != '\0' && k + 1u < sizeof app.store.lost_reason; ++k) {
            app.store.lost_reason[k] = why[k];
        }
        app.store.lost_reason[k] = '\0';
    } else if (info.copies_bad > 0u) {
        app.store.repaired = true;
    }
    return loaded;
}

bool app_store_save(void)
{
    uint8_t *img = app_store_img;
    const uint32_t magic = APP_STORE_MAGIC;
    const uint16_t version = APP_STORE_VERSION;
    const uint16_t count = auvmpc_params_count();
    const uint32_t sig = auvmpc_params_signature();
    const uint8_t keyed = app.sign.keyed ? 1u : 0u;
    uint16_t crc;
    size_t off = 0;
    off = app_put(img, off, &magic, sizeof magic);
    off = app_put(img, off, &version, sizeof version);
    off = app_put(img, off, &count, sizeof count);
    off = app_put(img, off, &sig, sizeof sig);
    off = app_put(img, off, app.par.params.value, sizeof(float) * count);
    off = app_put(img, off, &keyed, sizeof keyed);
    off = app_put(img, off, app.sign.signing.secret_key, sizeof app.sign.signing.secret_key);
    off = app_put(img, off, &app.sign.signing.timestamp, sizeof app.sign.signing.timestamp);
    {
        const uint8_t oset = app.mis.origin_set ? 1u : 0u;
        uint16_t k;
        off = app_put(img, off, &oset, 1);
        off = app_put(img, off, &app.mis.origin_lat, 4);
        off = app_put(img, off, &app.mis.origin_lon, 4);
        off = app_put(img, off, &app.mis.origin_alt_mm, 4);
        off = app_put(img, off, &app.mis.mission_count, 2);
        for (k = 0; k < app.mis.mission_count; ++k) {
            const app_item_t *it = &app.mis.mission_raw[k];
            off = app_put(img, off, &it->frame, 1);
            off = app_put(img, off, &it->x, 4);
            off = app_put(img, off, &it->y, 4);
            off = app_put(img, off, &it->z, 4);
            off = app_put(img, off, &it->radius, 4);
            off = app_put(img, off, &it->yaw, 4);
        }
    }
    crc = app_crc(img, off);
    off = app_put(img, off, &crc, sizeof crc);
    if (!auvmpc_hal_storage_save(img, off)) {
        auvmpc_hal_storage_info_t info;
        auvmpc_hal_storage_info(&info);
        app_store_text(MAV_SEVERITY_ERROR, "storage: save failed: ", info.reason);
        return false;
    }
    return true;
}

bool app_store_load(void)
{
    uint8_t *img = app_store_img;
    size_t len = 0;
    uint32_t magic, sig;
    uint16_t version, count, crc;
    uint8_t keyed;
    size_t off = 0;
    size_t need;
    if (!auvmpc_hal_storage_load(img, sizeof app_store_img, &len) || len < 12u) {
        return false;
    }
    memcpy(&magic, img + 0, 4);
    memcpy(&version, img + 4, 2);
    memcpy(&count, img + 6, 2);
    memcpy(&sig, img + 8, 4);
    need = 12u + sizeof(float) * count + 1u + 32u + 8u + 2u;
    if (version == 2u) {
        uint16_t nm = 0;
        if (len < need + 15u) {
            return false;
        }
        memcpy(&nm, img + need - 2u + 13u, 2);
        if (nm > AUVMPC_TRAJ_WAYPOINTS_MAX) {
            return false;
        }
        need += 15u + APP_ITEM_BYTES * nm;
    }
    if (magic != APP_STORE_MAGIC || (version != 1u && version != APP_STORE_VERSION) ||
        count != auvmpc_params_count() || sig != auvmpc_params_signature() || len != need) {
        return false;
    }
    memcpy(&crc, img + need - 2u, 2);
    if (crc != app_crc(img, need - 2u)) {
        return false;
    }
    off = 12u;
    memcpy(app.par.params.value, img + off, sizeof(float) * count);
    off += sizeof(float) * count;
    memcpy(&keyed, img + off, 1);
    off += 1u;
    memcpy(app.sign.signing.secret_key, img + off, 32);
    off += 32u;
    memcpy(&app.sign.signing.timestamp, img + off, 8);
    off += 8u;
    app.sign.keyed = keyed != 0u;
    if (version == 2u) {
        uint8_t oset;
        uint16_t k, nm;
        memcpy(&oset, img + off, 1);
        memcpy(&app.mis.origin_lat, img + off + 1u, 4);
        memcpy(&app.mis.origin_lon, img + off + 5u, 4);
        memcpy(&app.mis.origin_alt_mm, img + off + 9u, 4);
        memcpy(&nm, img + off + 13u, 2);
        off += 15u;
        app.mis.origin_set = oset != 0u;
        for (k = 0; k < nm; ++k) {
            app_item_t *it = &app.mis.mission_raw[k];
            memcpy(&it->frame, img + off, 1);
            memcpy(&it->x, img + off + 1u, 4);
            memcpy(&it->y, img + off + 5u, 4);
            memcpy(&it->z, img + off + 9u, 4);
            memcpy(&it->radius, img + off + 13u, 4);
            memcpy(&it->yaw, img + off + 17u, 4);
            off += APP_ITEM_BYTES;
        }
        app.mis.mission_count = nm;
    }
    if (app.sign.signing.timestamp > APP_SIGN_TS_MAX) {
        /* An image written before timestamps were checked: keep the key,
         * restart the signing clock rather than lock every sender out. */
        app.sign.signing.timestamp = 0;
    }
    return true;
}
