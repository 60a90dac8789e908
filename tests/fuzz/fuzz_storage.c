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
 */
#include "app_harness.h"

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
