/**
 * @file app_store.h
 * @brief Storage image: parameters, signing key and clock, origin, mission.
 *
 * No state of its own besides the image buffer (scratch).
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_STORE_H
#define AUVMPC_APP_STORE_H

/* Storage image layout version (app_store.c). */
#define APP_STORE_MAGIC 0x50564155u /* "AUVP" */
#define APP_STORE_VERSION 2u /* 1: parameters and key; 2: + origin and mission */

/** CRC-16/MCRF4XX (MAVLink X.25) of a buffer, the check of the storage image. */
uint16_t app_crc(const uint8_t *buf, size_t len);

/** Write parameters, signing key and clock, origin and mission to storage (a STATUSTEXT if that fails). */
void app_store_save(void);

/**
 * Read the storage image into the context; false (context partly written, the caller resets it) when missing, of
 * another layout or parameter table, or corrupt.
 */
bool app_store_load(void);

#endif /* AUVMPC_APP_STORE_H */
