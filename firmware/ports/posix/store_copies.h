/*
 * The format of one stored copy of the application's image (POSIX port):
 * a 16-byte header (magic "AUVS", sequence number, length, CRC-32 of the
 * sequence number, the length and the image) and the image. Pure functions
 * (no I/O), shared by the port's storage (storage_posix.c) and the storage
 * fuzz harness (tests/fuzz/fuzz_storage.c). Internal to the port.
 */
#ifndef AUVMPC_STORE_COPIES_H
#define AUVMPC_STORE_COPIES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hal.h"

#define STORE_COPY_MAGIC 0x53565541u /* "AUVS" little-endian */
#define STORE_COPY_HDR 16u
#define STORE_COPY_MAX (STORE_COPY_HDR + AUVMPC_HAL_STORAGE_MAX)
#define STORE_LEGACY_MAGIC 0x50564155u /* "AUVP": an image written before copies (no header) */

/** CRC-32 (IEEE, reflected) continued from crc (start with 0). O(n). */
uint32_t store_crc32(uint32_t crc, const uint8_t *p, size_t n);

/** Write the copy of img (len <= AUVMPC_HAL_STORAGE_MAX) with sequence seq to out; its length. O(len). */
size_t store_copy_encode(uint8_t *out, uint32_t seq, const uint8_t *img, size_t len);

/** One file's content as read: absent (no file), or n bytes. */
typedef struct {
    const uint8_t *bytes;
    size_t n;
    bool present;  /* the file exists and was read */
    bool unreadable; /* the file exists (or may) but could not be read */
} store_file_t;

/** The choice among the copies. */
typedef struct {
    int copy;          /* the copy whose image to load, -1: none */
    size_t off, len;   /* the image within that file */
    uint32_t seq;      /* its sequence number (0 for a legacy image) */
    uint8_t valid, bad; /* copies valid; copies present (or expected) but invalid */
    bool legacy;       /* an image of the format before copies (one file, no header) */
} store_pick_t;

/** Whether the n bytes at b are a valid copy; its sequence number and image length. O(n). */
bool store_copy_check(const uint8_t *b, size_t n, uint32_t *seq, size_t *len);

/**
 * Pick the newest valid copy of AUVMPC_HAL_STORAGE_COPIES files. A copy is
 * expected in every file once any file exists (a save writes all of them):
 * a missing or unreadable one counts as bad. O(total bytes).
 */
void store_copies_pick(const store_file_t files[AUVMPC_HAL_STORAGE_COPIES], store_pick_t *out);

#endif /* AUVMPC_STORE_COPIES_H */
