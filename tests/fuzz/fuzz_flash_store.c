/*
 * libFuzzer harness: the flash parameter store's decoder and its save
 * (firmware/drivers/stm32/flash_store.c) on any pair of sector images, under
 * ASan and UBSan.
 *
 * Input: byte 0 picks the mode, the rest is the sectors' content. Mode bit 0:
 * sector B is filled first. Bit 1: the rest is instead a list of records
 * (sequence u32, length u16, flags u8, payload) that the harness writes in
 * the documented format with its own CRC-32 (flags bit 0: a wrong CRC, bit 1:
 * a jump to the other sector), so that the fuzzer reaches valid and
 * near-valid records. Bits 2-4 pick the length of the image saved afterwards.
 *
 * Invariants: every read and program stays inside the sectors; what load
 * returns is the payload of a record the harness's own walk of the format
 * finds valid, and that walk's newest record (sequence numbers modulo 2^32)
 * is the store's; when the valid records' sequence numbers are ordered (all
 * within 2^30 behind the newest, as the store's own saves keep them), a save
 * then succeeds on this fault-free medium, leaves the record that was newest
 * byte for byte untouched, and load returns the new image with the next
 * sequence number.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "flash_store.h"

#define FAIL(msg)                                                           \
    do {                                                                    \
        fprintf(stderr, "invariant broken: %s (line %d)\n", msg, __LINE__); \
        abort();                                                            \
    } while (0)

#define SEC 2560u
#define BASE_A 0x08004000u
#define BASE_B 0x08008000u

static uint8_t mem[2][SEC];
static long ops;

static uint8_t *at(uint32_t addr, size_t len)
{
    if (addr >= BASE_A && addr - BASE_A + len <= SEC) {
        return &mem[0][addr - BASE_A];
    }
    if (addr >= BASE_B && addr - BASE_B + len <= SEC) {
        return &mem[1][addr - BASE_B];
    }
    FAIL("access outside the sectors");
    return NULL;
}

static bool f_read(void *ctx, uint32_t addr, uint8_t *buf, size_t len)
{
    (void)ctx;
    memcpy(buf, at(addr, len), len);
    return true;
}

static bool f_erase(void *ctx, uint8_t snb)
{
    (void)ctx;
    if (snb != 1u && snb != 2u) {
        FAIL("erase of a sector that is not the store's");
    }
    memset(mem[snb - 1u], 0xFF, SEC);
    ops++;
    return true;
}

static bool f_program(void *ctx, uint32_t addr, uint32_t word)
{
    uint8_t *p = at(addr, 4u);
    uint32_t old, now;
    (void)ctx;
    if ((addr & 3u) != 0u) {
        FAIL("unaligned program");
    }
    memcpy(&old, p, 4u);
    now = old & word;
    memcpy(p, &now, 4u);
    ops++;
    return now == word;
}

/* The reference CRC-32 (bitwise) and walk of the documented format. */
static uint32_t ref_crc(uint32_t crc, const uint8_t *p, size_t n)
{
    size_t i;
    int b;
    for (i = 0; i < n; ++i) {
        crc ^= p[i];
        for (b = 0; b < 8; ++b) {
            crc = (crc & 1u) ? (crc >> 1) ^ 0xEDB88320u : crc >> 1;
        }
    }
    return crc;
}

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

typedef struct {
    int found, sector;
    uint32_t off, seq, len;
    int n_valid;
    uint32_t valid_seq[2 * SEC / 16];
} ref_t;

/* The store's own saves keep the valid records' sequence numbers within a
 * few of each other; forged images may spread them around the circle, where
 * "newest" modulo 2^32 has no meaning. The save invariants are checked when
 * every valid record is at most 2^30 behind the newest. */
static int ordered(const ref_t *r)
{
    int i;
    for (i = 0; i < r->n_valid; ++i) {
        uint32_t behind = r->seq - r->valid_seq[i];
        if (behind >= (1u << 30)) {
            return 0;
        }
    }
    return 1;
}

static void ref_walk(ref_t *r)
{
    int k;
    memset(r, 0, sizeof *r);
    for (k = 0; k < 2; ++k) {
        uint32_t off = 0;
        while (off + 16u <= SEC) {
            const uint8_t *h = &mem[k][off];
            uint32_t len = rd32(h + 8), pad;
            if (rd32(h) != AUVMPC_FLASH_STORE_MAGIC || len > AUVMPC_FLASH_STORE_IMAGE_MAX) {
                break;
            }
            pad = (len + 3u) & ~3u;
            if (off + 16u + pad > SEC) {
                break;
            }
            if (~ref_crc(ref_crc(0xFFFFFFFFu, h, 12u), h + 16, len) != rd32(h + 12)) {
                off += 16u + pad;
                continue;
            }
            r->valid_seq[r->n_valid++] = rd32(h + 4);
            if (!r->found || (int32_t)(rd32(h + 4) - r->seq) > 0) {
                r->found = 1;
                r->sector = k;
                r->off = off;
                r->seq = rd32(h + 4);
                r->len = len;
            }
            off += 16u + pad;
        }
    }
}

static void put32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

/* Mode bit 1: records from the input. */
static void write_records(const uint8_t *d, size_t n)
{
    size_t i = 0;
    int k = 0;
    uint32_t off = 0;
    while (i + 7u <= n) {
        uint32_t seq = rd32(d + i), len = (uint32_t)(d[i + 4] | (d[i + 5] << 8)) % 600u, pad;
        uint8_t flags = d[i + 6];
        uint8_t *h;
        i += 7u;
        if ((flags & 2u) != 0u && k == 0) {
            k = 1;
            off = 0;
        }
        pad = (len + 3u) & ~3u;
        if (off + 16u + pad > SEC) {
            return;
        }
        h = &mem[k][off];
        put32(h, AUVMPC_FLASH_STORE_MAGIC);
        put32(h + 4, seq);
        put32(h + 8, len);
        memset(h + 16, 0xFF, pad);
        memcpy(h + 16, d + i, n - i < len ? n - i : len);
        put32(h + 12, ~ref_crc(ref_crc(0xFFFFFFFFu, h, 12u), h + 16, len) ^ ((flags & 1u) ? 1u : 0u));
        i += n - i < len ? n - i : len;
        off += 16u + pad;
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const size_t save_len[8] = { 0u, 1u, 3u, 7u, 64u, 301u, 1024u, 2048u };
    static uint8_t buf[AUVMPC_FLASH_STORE_IMAGE_MAX], img[AUVMPC_FLASH_STORE_IMAGE_MAX], before[16 + 2048];
    auvmpc_flash_ops_t o = { f_read, f_erase, f_program, NULL };
    auvmpc_flash_store_t s;
    auvmpc_flash_store_info_t info;
    ref_t ref;
    size_t len = 0, n, i;
    bool ok;
    if (size < 1u) {
        return 0;
    }
    memset(mem, 0xFF, sizeof mem);
    if ((data[0] & 2u) != 0u) {
        write_records(data + 1, size - 1u);
    } else {
        int first = data[0] & 1u;
        n = size - 1u < SEC ? size - 1u : SEC;
        memcpy(mem[first], data + 1, n);
        if (size - 1u > SEC) {
            memcpy(mem[first ^ 1], data + 1 + SEC, size - 1u - SEC < SEC ? size - 1u - SEC : SEC);
        }
    }
    s.ops = &o;
    s.addr[0] = BASE_A;
    s.addr[1] = BASE_B;
    s.snb[0] = 1u;
    s.snb[1] = 2u;
    s.sector_size = SEC;
    ref_walk(&ref);
    ok = auvmpc_flash_store_load(&s, buf, sizeof buf, &len);
    if (ok != (ref.found != 0)) {
        FAIL("load and the reference walk disagree on whether an image exists");
    }
    if (ok) {
        if (!auvmpc_flash_store_find(&s, &info) || info.sector != (uint8_t)ref.sector || info.offset != ref.off ||
            info.seq != ref.seq || len != ref.len) {
            FAIL("the store's newest record is not the reference's");
        }
        if (memcmp(buf, &mem[ref.sector][ref.off + 16u], len) != 0) {
            FAIL("load returned bytes that are not the record's payload");
        }
        memcpy(before, &mem[ref.sector][ref.off], 16u + ref.len);
    }
    if (ok && !ordered(&ref)) {
        return 0;
    }
    /* a save on this medium always succeeds and never touches the newest record */
    n = save_len[(data[0] >> 2) & 7u];
    for (i = 0; i < n; ++i) {
        img[i] = (uint8_t)(i < size ? data[i] : i * 13u);
    }
    ops = 0;
    if (!auvmpc_flash_store_save(&s, img, n)) {
        FAIL("save failed on a working medium");
    }
    if (ops > 1 + (long)(16u + n + 3u) / 4) {
        FAIL("save did more than one erase and one record's programs");
    }
    if (ok && memcmp(before, &mem[ref.sector][ref.off], 16u + ref.len) != 0) {
        FAIL("save changed the record that was the newest");
    }
    if (!auvmpc_flash_store_load(&s, buf, sizeof buf, &len) || len != n || memcmp(buf, img, n) != 0) {
        FAIL("load after save did not return the saved image");
    }
    if (!auvmpc_flash_store_find(&s, &info) || info.seq != (ok ? ref.seq + 1u : 1u)) {
        FAIL("the saved record does not carry the next sequence number");
    }
    return 0;
}
