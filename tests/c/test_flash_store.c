/*
 * cmocka tests of the flash parameter store (firmware/drivers/stm32/
 * flash_store.c): a save cut at every word program and at every erase (a
 * clean cut and one that leaves the word or the sector half done), then a
 * load after the "reset": the old image or the new one, never a mix, never
 * nothing once something valid existed; corrupted records, sequence-number
 * wrap, both sectors erased, bad arguments, medium failures; and the RM0090
 * program/erase sequence (auvmpc_stm32_flash_ops) on a register-level model
 * of the STM32F405 flash interface.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "flash_store.h"

/* The flash model has two 16 KB sectors, 1 and 2 (the store's small-sector
 * configuration); the default pair (10 and 11, 128 KB) has its own test. */
#define SECTOR 16384u
#define SNB_A 1u
#define SNB_B 2u
#define ADDR_A 0x08004000u
#define ADDR_B 0x08008000u
#define IMG_MAX AUVMPC_FLASH_STORE_IMAGE_MAX

/* ------------------------------------------------ an ops-level flash model */

typedef struct {
    uint8_t mem[2][SECTOR];
    long ops;       /* erases and word programs performed or attempted */
    long cut_at;    /* the operation during which power is lost; -1 never */
    int cut_kind;   /* 0: the operation does not happen; 1: half of it happens */
    bool dead;      /* power lost: every later operation fails */
    bool fail_program; /* the medium refuses every program */
    long erases;
    uint32_t rng;
} flash_model_t;

static flash_model_t fm, snap;
static auvmpc_flash_ops_t fm_ops;
static auvmpc_flash_store_t store;

static uint32_t rnd(flash_model_t *m)
{
    m->rng = m->rng * 1664525u + 1013904223u;
    return m->rng >> 8;
}

static uint8_t *fm_at(flash_model_t *m, uint32_t addr, size_t len)
{
    int k;
    for (k = 0; k < 2; ++k) {
        uint32_t base = k == 0 ? ADDR_A : ADDR_B;
        if (addr >= base && addr - base + len <= SECTOR) {
            return &m->mem[k][addr - base];
        }
    }
    return NULL;
}

static bool fm_read(void *ctx, uint32_t addr, uint8_t *buf, size_t len)
{
    uint8_t *p = fm_at((flash_model_t *)ctx, addr, len);
    if (p == NULL) {
        return false;
    }
    memcpy(buf, p, len);
    return true;
}

static bool fm_erase(void *ctx, uint8_t snb)
{
    flash_model_t *m = (flash_model_t *)ctx;
    int k = snb == SNB_A ? 0 : (snb == SNB_B ? 1 : -1);
    if (m->dead || k < 0) {
        return false;
    }
    if (m->ops++ == m->cut_at) {
        m->dead = true;
        if (m->cut_kind == 1) { /* half erased, the rest indeterminate */
            uint32_t i;
            for (i = 0; i < SECTOR; ++i) {
                uint32_t r = rnd(m);
                m->mem[k][i] = i < SECTOR / 2u ? 0xFFu : (r & 1u ? 0xFFu : (uint8_t)(m->mem[k][i] & (r >> 1)));
            }
        }
        return false;
    }
    memset(m->mem[k], 0xFF, SECTOR);
    m->erases++;
    return true;
}

static bool fm_program(void *ctx, uint32_t addr, uint32_t word)
{
    flash_model_t *m = (flash_model_t *)ctx;
    uint8_t *p = fm_at(m, addr, 4u);
    uint32_t old, now;
    if (m->dead || p == NULL || (addr & 3u) != 0u || m->fail_program) {
        return false;
    }
    old = (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
    now = old & word; /* flash programming only clears bits */
    if (m->ops++ == m->cut_at) {
        m->dead = true;
        if (m->cut_kind == 0) {
            return false;
        }
        now = old & (word | rnd(m)); /* some of the bits */
    }
    p[0] = (uint8_t)now;
    p[1] = (uint8_t)(now >> 8);
    p[2] = (uint8_t)(now >> 16);
    p[3] = (uint8_t)(now >> 24);
    return !m->dead && now == word;
}

static int setup(void **state)
{
    (void)state;
    memset(&fm, 0xFF, sizeof fm.mem);
    fm.ops = 0;
    fm.cut_at = -1;
    fm.cut_kind = 0;
    fm.dead = false;
    fm.fail_program = false;
    fm.erases = 0;
    fm.rng = 12345u;
    fm_ops.read = fm_read;
    fm_ops.erase = fm_erase;
    fm_ops.program = fm_program;
    fm_ops.ctx = &fm;
    auvmpc_flash_store_sectors(&store, &fm_ops, SNB_A, ADDR_A, SNB_B, ADDR_B, SECTOR);
    return 0;
}

static void make_image(uint8_t *img, size_t len, unsigned tag)
{
    size_t i;
    for (i = 0; i < len; ++i) {
        img[i] = (uint8_t)(tag * 31u + i * 7u + (i >> 8));
    }
}

/* Load after a reset: true with its bytes, or false. */
static bool load(uint8_t *buf, size_t *len)
{
    auvmpc_flash_store_t fresh = store; /* the configuration only: no state survives */
    return auvmpc_flash_store_load(&fresh, buf, IMG_MAX, len);
}

/* --------------------------------------------------------------- tests */

static void test_both_erased(void **state)
{
    uint8_t buf[IMG_MAX], img[100];
    size_t len = 77u;
    auvmpc_flash_store_info_t info;
    (void)state;
    assert_false(load(buf, &len));
    assert_false(auvmpc_flash_store_find(&store, &info));
    assert_false(info.found);
    make_image(img, sizeof img, 1u);
    assert_true(auvmpc_flash_store_save(&store, img, sizeof img));
    assert_int_equal(fm.erases, 0); /* erased already: no erase needed */
    assert_true(load(buf, &len));
    assert_int_equal(len, sizeof img);
    assert_memory_equal(buf, img, sizeof img);
    assert_true(auvmpc_flash_store_find(&store, &info));
    assert_int_equal(info.seq, 1u);
    assert_int_equal(info.sector, 0u);
    /* an empty image is an image */
    assert_true(auvmpc_flash_store_save(&store, NULL, 0u));
    assert_true(load(buf, &len));
    assert_int_equal(len, 0u);
}

static const size_t sizes[] = { 2048u, 0u, 37u, 2048u, 1000u, 2048u, 2048u, 2048u, 5u, 2048u, 2048u, 2048u, 700u };
#define N_SAVES (sizeof sizes / sizeof sizes[0])

static void test_cut_at_every_operation(void **state)
{
    static uint8_t img[N_SAVES][IMG_MAX];
    uint8_t buf[IMG_MAX];
    size_t i, len;
    long c, n_ops, cuts = 0, got_new = 0, got_old = 0;
    int kind;
    (void)state;
    /* sectors of 4 KB (one largest record each): a switch, and an erase, every few saves */
    store.sector_size = 4096u;
    for (i = 0; i < N_SAVES; ++i) {
        make_image(img[i], sizes[i], (unsigned)i + 1u);
    }
    /* the last image ends in an erased-looking word: a cut before its program
     * leaves the complete new record (new, not a mix) */
    memset(&img[N_SAVES - 1u][sizes[N_SAVES - 1u] - 4u], 0xFF, 4u);
    for (i = 0; i < N_SAVES; ++i) {
        flash_model_t done;
        snap = fm;
        /* the save uncut: how many operations it takes */
        assert_true(auvmpc_flash_store_save(&store, img[i], sizes[i]));
        n_ops = fm.ops - snap.ops;
        assert_true(n_ops >= 4);
        done = fm;
        for (c = 0; c < n_ops; ++c) {
            for (kind = 0; kind < 2; ++kind) {
                bool ok;
                fm = snap;
                fm.cut_at = snap.ops + c;
                fm.cut_kind = kind;
                assert_false(auvmpc_flash_store_save(&store, img[i], sizes[i]));
                fm.dead = false; /* power back, reset */
                fm.cut_at = -1;
                ok = load(buf, &len);
                cuts++;
                if (i == 0u) {
                    if (ok) { /* nothing before: nothing or the new image */
                        assert_int_equal(len, sizes[0]);
                        assert_memory_equal(buf, img[0], len);
                    }
                    continue;
                }
                assert_true(ok); /* something valid existed: never nothing */
                if (len == sizes[i] && memcmp(buf, img[i], len) == 0) {
                    got_new++;
                } else {
                    assert_int_equal(len, sizes[i - 1u]);
                    assert_memory_equal(buf, img[i - 1u], len);
                    got_old++;
                }
                /* and the store works after the cut */
                if (c % 97 == 0) {
                    assert_true(auvmpc_flash_store_save(&store, img[i], sizes[i]));
                    assert_true(load(buf, &len));
                    assert_int_equal(len, sizes[i]);
                    assert_memory_equal(buf, img[i], len);
                }
            }
        }
        fm = done;
        assert_true(load(buf, &len));
        assert_int_equal(len, sizes[i]);
        assert_memory_equal(buf, img[i], len);
    }
    /* the sequence went through both sectors several times (erases cut too) */
    assert_true(fm.erases >= 5);
    assert_true(got_old > 1000);
    assert_true(got_new >= 1);
    assert_true(cuts > 2 * 4000);
    print_message("flash_store: %ld cuts, old %ld, new %ld, %ld erases\n", cuts, got_old, got_new, fm.erases);
}

/* A record written by hand (the documented format, independently). */
static void put_record(int k, uint32_t off, uint32_t seq, const uint8_t *img, uint32_t len)
{
    uint8_t *p = fm.mem[k] + off;
    uint32_t crc;
    uint32_t words[3] = { AUVMPC_FLASH_STORE_MAGIC, seq, len };
    int i;
    for (i = 0; i < 12; ++i) {
        p[i] = (uint8_t)(words[i / 4] >> (8 * (i % 4)));
    }
    crc = ~auvmpc_flash_store_crc32(auvmpc_flash_store_crc32(0xFFFFFFFFu, p, 12u), img, len);
    for (i = 0; i < 4; ++i) {
        p[12 + i] = (uint8_t)(crc >> (8 * i));
    }
    memcpy(p + 16, img, len);
}

static void test_sequence_wrap(void **state)
{
    uint8_t a[40], b[40], c[40], d[40], buf[IMG_MAX];
    size_t len;
    auvmpc_flash_store_info_t info;
    (void)state;
    make_image(a, sizeof a, 1u);
    make_image(b, sizeof b, 2u);
    make_image(c, sizeof c, 3u);
    make_image(d, sizeof d, 4u);
    put_record(0, 0u, 0xFFFFFFFEu, a, sizeof a);
    put_record(0, 56u, 0xFFFFFFFFu, b, sizeof b);
    assert_true(load(buf, &len));
    assert_memory_equal(buf, b, sizeof b);
    put_record(1, 0u, 0u, c, sizeof c); /* 0 follows 0xFFFFFFFF */
    assert_true(load(buf, &len));
    assert_memory_equal(buf, c, sizeof c);
    assert_true(auvmpc_flash_store_save(&store, d, sizeof d));
    assert_true(auvmpc_flash_store_find(&store, &info));
    assert_int_equal(info.seq, 1u);
    assert_int_equal(info.sector, 1u); /* appended after its predecessor */
    assert_int_equal(info.offset, 56u);
    assert_true(load(buf, &len));
    assert_memory_equal(buf, d, sizeof d);
    assert_int_equal(fm.erases, 0);
}

static void test_corrupted_records(void **state)
{
    static uint8_t big[IMG_MAX];
    uint8_t a[300], b[300], c[300], buf[IMG_MAX];
    size_t len;
    auvmpc_flash_store_info_t info;
    (void)state;
    make_image(a, sizeof a, 1u);
    make_image(b, sizeof b, 2u);
    make_image(c, sizeof c, 3u);
    assert_true(auvmpc_flash_store_save(&store, a, sizeof a));
    assert_true(auvmpc_flash_store_save(&store, b, sizeof b));
    assert_true(auvmpc_flash_store_find(&store, &info));
    assert_int_equal(info.offset, 316u);
    /* a flipped payload bit of the newest: the one before */
    fm.mem[0][316u + 16u + 100u] ^= 0x04u;
    assert_true(load(buf, &len));
    assert_memory_equal(buf, a, sizeof a);
    fm.mem[0][316u + 16u + 100u] ^= 0x04u;
    assert_true(load(buf, &len));
    assert_memory_equal(buf, b, sizeof b);
    /* its CRC word, its length, its sequence number */
    fm.mem[0][316u + 12u] ^= 0x80u;
    assert_true(load(buf, &len));
    assert_memory_equal(buf, a, sizeof a);
    fm.mem[0][316u + 12u] ^= 0x80u;
    fm.mem[0][316u + 8u] ^= 0x01u;
    assert_true(load(buf, &len));
    assert_memory_equal(buf, a, sizeof a);
    fm.mem[0][316u + 8u] ^= 0x01u;
    fm.mem[0][316u + 4u] ^= 0x10u;
    assert_true(load(buf, &len));
    assert_memory_equal(buf, a, sizeof a);
    /* a broken magic: the rest of that sector is unusable, the next save goes to the other */
    fm.mem[0][316u + 4u] ^= 0x10u;
    fm.mem[0][316u] = 0x00u;
    assert_true(load(buf, &len));
    assert_memory_equal(buf, a, sizeof a);
    assert_true(auvmpc_flash_store_save(&store, c, sizeof c));
    assert_true(auvmpc_flash_store_find(&store, &info));
    assert_int_equal(info.sector, 1u);
    assert_int_equal(info.seq, 2u);
    assert_true(load(buf, &len));
    assert_memory_equal(buf, c, sizeof c);
    /* every record broken: nothing */
    fm.mem[0][20] ^= 0xFFu;
    fm.mem[1][20] ^= 0xFFu;
    assert_false(load(buf, &len));
    /* a record whose length runs past the sector is refused, not read past */
    memset(fm.mem, 0xFF, sizeof fm.mem);
    store.sector_size = 2100u;
    make_image(big, sizeof big, 7u);
    put_record(0, 0u, 5u, big, 2048u - 252u);
    put_record(0, 2048u - 252u + 16u, 6u, b, 36u);
    assert_true(load(buf, &len));
    assert_int_equal(len, 36u);
    fm.mem[0][2048u - 252u + 16u + 8u] = 40u; /* 16 + 40 bytes from 1812: past 2100 */
    fm.mem[0][2048u - 252u + 16u + 9u] = 1u;
    assert_true(load(buf, &len));
    assert_int_equal(len, 2048u - 252u);
}

static void test_bad_arguments_and_medium(void **state)
{
    uint8_t img[IMG_MAX + 4u], buf[IMG_MAX];
    size_t len;
    auvmpc_flash_store_t bad;
    (void)state;
    make_image(img, sizeof img, 9u);
    assert_false(auvmpc_flash_store_save(&store, img, IMG_MAX + 1u));
    assert_false(auvmpc_flash_store_save(&store, NULL, 3u));
    assert_true(auvmpc_flash_store_save(&store, img, 500u));
    assert_false(auvmpc_flash_store_load(&store, buf, 499u, &len)); /* does not fit */
    assert_false(auvmpc_flash_store_load(&store, NULL, 600u, &len));
    assert_true(auvmpc_flash_store_load(&store, buf, 500u, &len));
    bad = store;
    bad.ops = NULL;
    assert_false(auvmpc_flash_store_save(&bad, img, 10u));
    assert_false(auvmpc_flash_store_load(&bad, buf, sizeof buf, &len));
    bad = store;
    bad.sector_size = 1000u; /* smaller than a largest record */
    assert_false(auvmpc_flash_store_save(&bad, img, 10u));
    /* the medium refuses to program: save fails, the old image stays */
    fm.fail_program = true;
    assert_false(auvmpc_flash_store_save(&store, img + 1, 200u));
    fm.fail_program = false;
    assert_true(load(buf, &len));
    assert_int_equal(len, 500u);
    assert_memory_equal(buf, img, 500u);
}

/* ------------------------- a register-level model of the flash interface */

#define FL_MEM (64u * 1024u) /* sectors 0..3, 16 KB each, from 0x08000000 */
#define MARK_SR (1u << 31)

typedef struct {
    auvmpc_stm32_flash_regs_t regs;
    uint8_t mem[FL_MEM];
    uint8_t shadow[FL_MEM];
    uint32_t cr, sr;
    int key_state;
    bool key_locked_until_reset;
    uint32_t wrp;     /* write-protected sectors (option bytes nWRP cleared) */
    int busy_ticks, busy_left;
    bool stuck_busy;
    int erase_snb[8];
    int n_erases;
    long programs;
    uint32_t program_cr; /* CR seen at the last program */
} fl_model_t;

static fl_model_t flm;

static void fl_publish(fl_model_t *m)
{
    m->regs.SR = (m->sr | (m->busy_left > 0 || m->stuck_busy ? AUVMPC_STM32_FLASH_SR_BSY : 0u)) | MARK_SR;
    m->regs.CR = m->cr;
    m->regs.KEYR = 0u;
}

static void fl_step(void *ctx)
{
    fl_model_t *m = (fl_model_t *)ctx;
    bool locked = (m->cr & AUVMPC_STM32_FLASH_CR_LOCK) != 0u;
    uint32_t i;
    if (m->busy_left > 0) {
        m->busy_left--;
    }
    if ((m->regs.SR & MARK_SR) == 0u) { /* rc_w1 */
        m->sr &= ~(m->regs.SR & (AUVMPC_STM32_FLASH_SR_ERRORS | AUVMPC_STM32_FLASH_SR_EOP));
    }
    if (m->regs.KEYR != 0u) {
        if (m->key_locked_until_reset || !locked) {
            m->key_locked_until_reset = true; /* a key written out of sequence */
        } else if (m->key_state == 0 && m->regs.KEYR == AUVMPC_STM32_FLASH_KEY1) {
            m->key_state = 1;
        } else if (m->key_state == 1 && m->regs.KEYR == AUVMPC_STM32_FLASH_KEY2) {
            m->key_state = 0;
            m->cr &= ~AUVMPC_STM32_FLASH_CR_LOCK;
            locked = false;
        } else {
            m->key_locked_until_reset = true;
        }
    } else if (m->regs.CR != m->cr && !locked) {
        m->cr = m->regs.CR; /* CR is writable only when unlocked */
        locked = (m->cr & AUVMPC_STM32_FLASH_CR_LOCK) != 0u;
    }
    if (!locked && (m->cr & AUVMPC_STM32_FLASH_CR_STRT) != 0u && (m->cr & AUVMPC_STM32_FLASH_CR_SER) != 0u) {
        uint32_t snb = (m->cr & AUVMPC_STM32_FLASH_CR_SNB_MASK) >> AUVMPC_STM32_FLASH_CR_SNB_SHIFT;
        m->cr &= ~AUVMPC_STM32_FLASH_CR_STRT;
        if ((m->wrp >> snb) & 1u) {
            m->sr |= AUVMPC_STM32_FLASH_SR_WRPERR;
        } else if (snb < 4u) {
            memset(&m->mem[snb * 16384u], 0xFF, 16384u);
            memset(&m->shadow[snb * 16384u], 0xFF, 16384u);
            if (m->n_erases < 8) {
                m->erase_snb[m->n_erases] = (int)snb;
            }
            m->n_erases++;
            m->busy_left = m->busy_ticks;
        }
    }
    if (memcmp(m->mem, m->shadow, FL_MEM) != 0) {
        for (i = 0; i < FL_MEM; i += 4u) {
            uint32_t w, old;
            if ((i & 255u) == 0u && memcmp(&m->mem[i], &m->shadow[i], 256u) == 0) {
                i += 252u; /* an unchanged block */
                continue;
            }
            if (memcmp(&m->mem[i], &m->shadow[i], 4u) == 0) {
                continue;
            }
            memcpy(&w, &m->mem[i], 4u);
            memcpy(&old, &m->shadow[i], 4u);
            if (locked || (m->cr & AUVMPC_STM32_FLASH_CR_PG) == 0u) {
                m->sr |= AUVMPC_STM32_FLASH_SR_PGSERR;
                w = old;
            } else if ((m->cr & AUVMPC_STM32_FLASH_CR_PSIZE_MASK) != AUVMPC_STM32_FLASH_CR_PSIZE_X32) {
                m->sr |= AUVMPC_STM32_FLASH_SR_PGPERR;
                w = old;
            } else if ((m->wrp >> (i / 16384u)) & 1u) {
                m->sr |= AUVMPC_STM32_FLASH_SR_WRPERR;
                w = old;
            } else {
                w &= old;
                m->programs++;
                m->program_cr = m->cr;
                m->busy_left = m->busy_ticks;
            }
            memcpy(&m->mem[i], &w, 4u);
            memcpy(&m->shadow[i], &w, 4u);
        }
    }
    fl_publish(m);
}

static auvmpc_stm32_flash_t fl_ctx;
static auvmpc_flash_ops_t fl_ops;

static int setup_stm32(void **state)
{
    (void)state;
    memset(&flm, 0, sizeof flm);
    memset(flm.mem, 0xFF, FL_MEM);
    memset(flm.shadow, 0xFF, FL_MEM);
    flm.cr = AUVMPC_STM32_FLASH_CR_LOCK; /* reset value 0x80000000 */
    flm.busy_ticks = 3;
    fl_publish(&flm);
    memset(&fl_ctx, 0, sizeof fl_ctx);
    fl_ctx.regs = &flm.regs;
    fl_ctx.mem = flm.mem;
    fl_ctx.mem_addr = 0x08000000u;
    fl_ctx.wait_max = 100u;
    fl_ctx.hook = fl_step;
    fl_ctx.hook_ctx = &flm;
    auvmpc_stm32_flash_ops(&fl_ops, &fl_ctx);
    auvmpc_flash_store_sectors(&store, &fl_ops, SNB_A, ADDR_A, SNB_B, ADDR_B, SECTOR);
    return 0;
}

static void test_stm32_sequence(void **state)
{
    uint8_t img[IMG_MAX], buf[IMG_MAX];
    size_t len;
    int i;
    (void)state;
    /* sectors 1 and 2 hold garbage: the first save (nothing valid) erases sector 1, the 8th sector 2 */
    flm.mem[0x4000u + 100u] = 0x00u;
    flm.shadow[0x4000u + 100u] = 0x00u;
    flm.mem[0x8000u + 5000u] = 0x12u; /* and sector 2 */
    flm.shadow[0x8000u + 5000u] = 0x12u;
    for (i = 0; i < 10; ++i) {
        make_image(img, IMG_MAX, (unsigned)i);
        assert_true(auvmpc_flash_store_save(&store, img, IMG_MAX));
        assert_true(auvmpc_flash_store_load(&store, buf, sizeof buf, &len));
        assert_int_equal(len, IMG_MAX);
        assert_memory_equal(buf, img, IMG_MAX);
        /* locked again after every operation, flags clear */
        assert_true((flm.cr & AUVMPC_STM32_FLASH_CR_LOCK) != 0u);
        assert_int_equal(flm.sr & AUVMPC_STM32_FLASH_SR_ERRORS, 0u);
    }
    assert_int_equal(flm.n_erases, 2); /* sector 1 at first, sector 2 when 1 was full */
    assert_int_equal(flm.erase_snb[0], 1);
    assert_int_equal(flm.erase_snb[1], 2);
    assert_int_equal(flm.programs, 10 * (16 + IMG_MAX) / 4);
    assert_int_equal(flm.program_cr & ~AUVMPC_STM32_FLASH_CR_LOCK,
                     AUVMPC_STM32_FLASH_CR_PSIZE_X32 | AUVMPC_STM32_FLASH_CR_PG);
    assert_false(flm.key_locked_until_reset);
    /* sector 0 (the vector table) was never written */
    for (i = 0; i < 0x4000; ++i) {
        if (flm.mem[i] != 0xFFu) {
            fail_msg("sector 0 written at %d", i);
        }
    }
}

static void test_stm32_errors(void **state)
{
    uint8_t img[64], buf[IMG_MAX];
    size_t len;
    (void)state;
    make_image(img, sizeof img, 3u);
    assert_true(auvmpc_flash_store_save(&store, img, sizeof img));
    /* write protection of both sectors: WRPERR, save refused, old image kept */
    flm.wrp = (1u << 1) | (1u << 2);
    assert_false(auvmpc_flash_store_save(&store, img + 1, 10u));
    assert_true((fl_ctx.last_sr & AUVMPC_STM32_FLASH_SR_WRPERR) != 0u);
    flm.wrp = 0u;
    assert_true(auvmpc_flash_store_load(&store, buf, sizeof buf, &len));
    assert_int_equal(len, sizeof img);
    assert_memory_equal(buf, img, sizeof img);
    /* BSY never clears: the wait is bounded and the save fails */
    flm.stuck_busy = true;
    fl_publish(&flm);
    assert_false(auvmpc_flash_store_save(&store, img, 20u));
    flm.stuck_busy = false;
    fl_publish(&flm);
    /* a key sequence gone wrong locks CR until reset: every save fails */
    flm.key_locked_until_reset = true;
    assert_false(auvmpc_flash_store_save(&store, img, 20u));
    assert_true(auvmpc_flash_store_load(&store, buf, sizeof buf, &len));
    assert_memory_equal(buf, img, sizeof img);
}

static void test_default_sectors(void **state)
{
    auvmpc_flash_store_t d;
    uint32_t addr, size, k;
    (void)state;
    auvmpc_flash_store_default(&d, &fm_ops);
    /* the default pair is RM0090's sectors 10 and 11: the last 256 KB, above
     * the first 768 KB that the board's linker script gives the code */
    for (k = 0; k < 2u; ++k) {
        assert_true(auvmpc_stm32_flash_sector(d.snb[k], &addr, &size));
        assert_int_equal(addr, d.addr[k]);
        assert_int_equal(size, d.sector_size);
        assert_true(addr >= 0x08000000u + 768u * 1024u);
    }
    assert_int_equal(d.snb[0], 10);
    assert_int_equal(d.addr[1] + d.sector_size, 0x08100000u);
    /* the small pair of this file's model, and the rest of the map */
    assert_true(auvmpc_stm32_flash_sector(SNB_A, &addr, &size));
    assert_int_equal(addr, ADDR_A);
    assert_int_equal(size, SECTOR);
    assert_true(auvmpc_stm32_flash_sector(SNB_B, &addr, &size));
    assert_int_equal(addr, ADDR_B);
    assert_true(auvmpc_stm32_flash_sector(4u, &addr, &size));
    assert_int_equal(addr, 0x08010000u);
    assert_int_equal(size, 65536u);
    assert_true(auvmpc_stm32_flash_sector(5u, &addr, &size));
    assert_int_equal(addr, 0x08020000u);
    assert_false(auvmpc_stm32_flash_sector(12u, &addr, &size));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_default_sectors, setup),
        cmocka_unit_test_setup(test_both_erased, setup),
        cmocka_unit_test_setup(test_cut_at_every_operation, setup),
        cmocka_unit_test_setup(test_sequence_wrap, setup),
        cmocka_unit_test_setup(test_corrupted_records, setup),
        cmocka_unit_test_setup(test_bad_arguments_and_medium, setup),
        cmocka_unit_test_setup(test_stm32_sequence, setup_stm32),
        cmocka_unit_test_setup(test_stm32_errors, setup_stm32),
    };
    return cmocka_run_group_tests_name("flash_store", tests, NULL, NULL);
}
