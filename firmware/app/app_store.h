/**
 * @file app_store.h
 * @brief Storage image: parameters, signing key and clock, origin, mission.
 *
 * State: what start-up found (a repaired copy, a lost image and why) and
 * when the next reminder of a fault is due; the image buffer (scratch).
 * Private to firmware/app: included through app_ctx.h.
 */
#ifndef AUVMPC_APP_STORE_H
#define AUVMPC_APP_STORE_H

/* Storage image layout version (app_store.c). */
#define APP_STORE_MAGIC 0x50564155u /* "AUVP" */
#define APP_STORE_VERSION 2u /* 1: parameters and key; 2: + origin and mission */

#define APP_STORE_TEXT_MAX 200u         /* longest storage report (4 STATUSTEXT chunks) */
#define APP_STORE_REPORT_US 5000000u    /* a storage fault is repeated this often on every link */

typedef struct {
    uint64_t report_due;  /* HAL clock of the next reminder of a fault */
    uint16_t text_id;     /* id of the last chunked STATUSTEXT */
    bool repaired;        /* start-up loaded one copy, another was bad */
    char lost_reason[96]; /* start-up found no image it could use: the port's reason */
} app_store_t;

/** CRC-16/MCRF4XX (MAVLink X.25) of a buffer, the check of the storage image. */
uint16_t app_crc(const uint8_t *buf, size_t len);

/**
 * Write parameters, signing key and clock, origin and mission to storage; false (and a STATUSTEXT on every link
 * with the port's path and reason) if that failed. O(image) plus the port's write.
 */
bool app_store_save(void);

/**
 * Start-up from storage: load the image (and check every value), else the defaults; an image that exists but
 * cannot be used locks signing (app.sign.locked). Returns whether the stored image is in force. O(image).
 */
bool app_store_boot(void);

/** STATUSTEXTs of what app_store_boot found wrong and of a storage that cannot be written (none when all is well). */
void app_store_report(void);

/** Repeat app_store_report every APP_STORE_REPORT_US while a fault lasts (stations that joined later). O(1). */
void app_store_poll(uint64_t now);

/**
 * Read the storage image into the context; false (context partly written, the caller resets it) when missing, of
 * another layout or parameter table, or corrupt.
 */
bool app_store_load(void);

#endif /* AUVMPC_APP_STORE_H */
