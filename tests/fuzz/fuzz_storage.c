/*
 * libFuzzer harness: the application's parameter storage loader
 * (app_store_load in firmware/app/app_store.c, the checks of params.c) and the
 * parameter checks on any value, under ASan and UBSan.
 *
 * Input: byte 0 picks the mode. Mode bit 0 set: the rest is a list of
 * (index u16, value f32, type u8) checked with auvmpc_params_check(), and
 * the accepted ones applied as PARAM_SET would. Otherwise the rest is the
 * storage image; with bit 1 set the harness writes a valid header (magic,
 * version, count, signature) and, with bit 2, the right CRC at the end, so
 * that the fuzzer reaches the values, the key and the signing clock. Then
 * the application starts from that image and polls once. Invariants: every
 * parameter in force passes its own check and the controller's settings
 * check; the signing clock is within 48 bits; an image the loader refused
 * leaves the defaults; every float sent is finite (app_harness.h).
 *
 * Mode bit 4 set (corrupted copies): the harness makes a real image (non-default
 * parameters, a signing key, an origin and a mission, saved by app_store_save),
 * stores it as the POSIX port does (two copies with sequence number and CRC-32,
 * firmware/ports/posix/store_copies.c), then corrupts the two files as the
 * input says: byte 1 bit 0 truncates file 0 to the length in bytes 2-3, bit 1
 * file 1 to bytes 4-5, then (file u8, offset u16, xor u8) edits. The port's
 * choice of copy is loaded by the application. Invariants: when at most one
 * file was touched, the image loaded is the one saved (nothing lost) and the
 * key is in force; whatever the damage, a start that loads nothing either
 * finds nothing stored (no file) or locks signing (a key is never dropped
 * silently).
 */
#include "app_harness.h"
#include "../../firmware/ports/posix/store_copies.h"

static uint8_t copies_file[AUVMPC_HAL_STORAGE_COPIES][STORE_COPY_MAX + 1u];
static uint8_t copies_image[AUVMPC_HAL_STORAGE_MAX];
static size_t copies_image_len;

/* A real image: every module's stored part differs from its default. */
static void make_real_image(void)
{
    static const uint8_t key[32] = {7, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15,
                                    16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31};
    uint16_t k;
    harness_app_start(false);
    app.par.params.value[auvmpc_params_find("SPI_RADIUS")] = 12.5f;
    memcpy(app.sign.signing.secret_key, key, sizeof key);
    app.sign.signing.timestamp = 123456789u;
    app.sign.keyed = true;
    app.mis.origin_set = true;
    app.mis.origin_lat = 473977420;
    app.mis.origin_lon = 85455940;
    app.mis.origin_alt_mm = -1000;
    app.mis.mission_count = 3;
    for (k = 0; k < 3u; ++k) {
        app.mis.mission_raw[k].frame = 1u;
        app.mis.mission_raw[k].x = 10 * (int32_t)k;
        app.mis.mission_raw[k].y = -5 * (int32_t)k;
        app.mis.mission_raw[k].z = 2.0f;
        app.mis.mission_raw[k].radius = 1.0f;
        app.mis.mission_raw[k].yaw = 0.0f;
    }
    fake_storage_len = 0;
    (void)app_store_save();
    memcpy(copies_image, fake_storage, fake_storage_len);
    copies_image_len = fake_storage_len;
}

static void corrupted_copies(const uint8_t *data, size_t size)
{
    store_file_t files[AUVMPC_HAL_STORAGE_COPIES];
    store_pick_t pick;
    size_t n[AUVMPC_HAL_STORAGE_COPIES];
    bool touched[AUVMPC_HAL_STORAGE_COPIES] = {false, false};
    size_t i;
    unsigned k;
    const uint8_t flags = size >= 2u ? data[1] : 0u;
    if (copies_image_len == 0u) {
        make_real_image();
    }
    for (k = 0; k < AUVMPC_HAL_STORAGE_COPIES; ++k) {
        n[k] = store_copy_encode(copies_file[k], 41u, copies_image, copies_image_len);
    }
    if (size >= 6u) {
        for (k = 0; k < AUVMPC_HAL_STORAGE_COPIES; ++k) {
            if (flags & (1u << k)) {
                size_t t = (size_t)data[2u + 2u * k] | ((size_t)data[3u + 2u * k] << 8);
                if (t < n[k]) {
                    n[k] = t;
                    touched[k] = true;
                }
            }
        }
    }
    for (i = 6; i + 4u <= size; i += 4u) {
        const unsigned f = data[i] & 1u;
        const size_t at = ((size_t)data[i + 1] | ((size_t)data[i + 2] << 8)) % (n[f] + 1u);
        if (at < n[f] && data[i + 3] != 0u) {
            copies_file[f][at] ^= data[i + 3];
            touched[f] = true;
        }
    }
    for (k = 0; k < AUVMPC_HAL_STORAGE_COPIES; ++k) {
        files[k].bytes = copies_file[k];
        files[k].n = n[k];
        files[k].present = (flags & (4u << k)) == 0u; /* bits 2, 3: the file is missing */
        files[k].unreadable = false;
        touched[k] = touched[k] || !files[k].present;
    }
    store_copies_pick(files, &pick);
    fake_hal_reset();
    fake_storage_info.copies_valid = pick.valid;
    fake_storage_info.copies_bad = pick.bad;
    fake_storage_present = pick.copy >= 0;
    if (pick.copy >= 0) {
        if (pick.len > AUVMPC_HAL_STORAGE_MAX) {
            HARNESS_FAIL("the copy chosen is longer than an image");
        }
        memcpy(fake_storage, files[pick.copy].bytes + pick.off, pick.len);
        fake_storage_len = pick.len;
    }
    if (!(touched[0] && touched[1]) &&
        (fake_storage_len != copies_image_len || memcmp(fake_storage, copies_image, copies_image_len) != 0)) {
        HARNESS_FAIL("one damaged file lost the stored image");
    }
    harness_app_start(true);
    if (!(touched[0] && touched[1])) {
        if (!app.sign.keyed || app.par.params.value[auvmpc_params_find("SPI_RADIUS")] != 12.5f ||
            app.mis.mission_count != 3u || !app.mis.origin_set || app.sign.signing.timestamp < 123456789u) {
            HARNESS_FAIL("one damaged file lost a stored value (parameter, key, mission or origin)");
        }
    }
    if (!app.sign.keyed && !app.sign.locked && (files[0].present || files[1].present)) {
        HARNESS_FAIL("a stored image was lost and signing is neither kept nor locked");
    }
    harness_poll(1000u);
}

static void check_params_in_force(void)
{
    uint16_t i;
    auvmpc_settings_t s;
    for (i = 0; i < auvmpc_params_count(); ++i) {
        if (auvmpc_params_check(i, app.par.params.value[i], 0) != AUVMPC_PARAM_OK) {
            HARNESS_FAIL("a parameter in force fails its own check");
        }
    }
    if (app.sched.ctl_ok && auvmpc_params_to_settings(&app.par.params, &s) != AUVMPC_OK) {
        HARNESS_FAIL("the parameters in force fail the settings check");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) {
        return 0;
    }
    if (data[0] & 0x10u) {
        corrupted_copies(data, size);
        return 0;
    }
    if (data[0] & 1u) {
        size_t i;
        harness_app_start(false);
        for (i = 1; i + 7u <= size; i += 7u) {
            uint16_t idx;
            float v;
            memcpy(&idx, data + i, 2);
            memcpy(&v, data + i + 2, 4);
            idx = (uint16_t)(idx % (auvmpc_params_count() + 2u));
            if (auvmpc_params_check(idx, v, data[i + 6]) == AUVMPC_PARAM_OK) {
                const float old = app.par.params.value[idx];
                app.par.params.value[idx] = v;
                if (!app_apply_settings()) {
                    app.par.params.value[idx] = old;
                }
            }
            check_params_in_force();
        }
        return 0;
    }
    fake_hal_reset();
    fake_storage_len = size - 1u < AUVMPC_HAL_STORAGE_MAX ? size - 1u : AUVMPC_HAL_STORAGE_MAX;
    memcpy(fake_storage, data + 1, fake_storage_len);
    fake_storage_present = (data[0] & 8u) == 0u;
    if ((data[0] & 2u) && fake_storage_len >= 12u) {
        const uint32_t magic = APP_STORE_MAGIC, sig = auvmpc_params_signature();
        const uint16_t version = APP_STORE_VERSION, count = auvmpc_params_count();
        const size_t need = 12u + sizeof(float) * count + 1u + 32u + 8u + 2u;
        memcpy(fake_storage, &magic, 4);
        memcpy(fake_storage + 4, &version, 2);
        memcpy(fake_storage + 6, &count, 2);
        memcpy(fake_storage + 8, &sig, 4);
        if (data[0] & 4u) {
            if (fake_storage_len < need) {
                memset(fake_storage + fake_storage_len, 0, need - fake_storage_len);
            }
            fake_storage_len = need;
            {
                const uint16_t crc = app_crc(fake_storage, need - 2u);
                memcpy(fake_storage + need - 2u, &crc, 2);
            }
        }
    }
    harness_app_start(true);
    check_params_in_force();
    if (app.sign.signing.timestamp > APP_SIGN_TS_MAX) {
        HARNESS_FAIL("a stored signing clock beyond 48 bits was taken");
    }
    harness_poll(1000u);
    return 0;
}
