/*
 * Parameter storage in two alternating flash sectors, and the STM32F405
 * flash program/erase sequences of RM0090. See flash_store.h.
 */
#include "flash_store.h"

#include <string.h>

#include "hal.h"

/* The store holds every image the HAL's storage promises to keep. */
typedef char auvmpc_flash_store_fits_hal[AUVMPC_FLASH_STORE_IMAGE_MAX >= AUVMPC_HAL_STORAGE_MAX ? 1 : -1];

#define ERASED_WORD 0xFFFFFFFFu

/* ---------------------------------------------------------------- CRC */

uint32_t auvmpc_flash_store_crc32(uint32_t crc, const uint8_t *p, size_t len)
{
    /* Half-byte table: 64 bytes of constants, two steps a byte. */
    static const uint32_t tab[16] = { 0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u,
                                      0x4DB26158u, 0x5005713Cu, 0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu,
                                      0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu };
    size_t i;
    if (p == NULL) {
        return crc;
    }
    for (i = 0u; i < len; ++i) {
        crc ^= p[i];
        crc = (crc >> 4) ^ tab[crc & 0xFu];
        crc = (crc >> 4) ^ tab[crc & 0xFu];
    }
    return crc;
}

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void put_le32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static uint32_t padded(uint32_t len)
{
    return (len + 3u) & ~3u;
}

static bool store_ok(const auvmpc_flash_store_t *s)
{
    return s != NULL && s->ops != NULL && s->ops->read != NULL && s->ops->erase != NULL && s->ops->program != NULL &&
           s->sector_size >= AUVMPC_FLASH_STORE_HEADER + AUVMPC_FLASH_STORE_IMAGE_MAX && (s->sector_size & 3u) == 0u;
}

void auvmpc_flash_store_default(auvmpc_flash_store_t *s, const auvmpc_flash_ops_t *ops)
{
    if (s == NULL) {
        return;
    }
    s->ops = ops;
    s->addr[0] = AUVMPC_FLASH_STORE_ADDR_A;
    s->addr[1] = AUVMPC_FLASH_STORE_ADDR_B;
    s->snb[0] = AUVMPC_FLASH_STORE_SNB_A;
    s->snb[1] = AUVMPC_FLASH_STORE_SNB_B;
    s->sector_size = AUVMPC_FLASH_STORE_SECTOR_SIZE;
}

void auvmpc_flash_store_sectors(auvmpc_flash_store_t *s, const auvmpc_flash_ops_t *ops, uint8_t snb_a,
                                uint32_t addr_a, uint8_t snb_b, uint32_t addr_b, uint32_t size)
{
    if (s == NULL) {
        return;
    }
    s->ops = ops;
    s->addr[0] = addr_a;
    s->addr[1] = addr_b;
    s->snb[0] = snb_a;
    s->snb[1] = snb_b;
    s->sector_size = size;
}

/* --------------------------------------------------------------- scan */

/* CRC of a record: its first three header words, then len payload bytes. */
static bool record_crc(const auvmpc_flash_store_t *s, uint32_t addr, const uint8_t hdr[16], uint32_t len,
                       uint32_t *crc_out)
{
    uint8_t chunk[64];
    uint32_t done = 0u;
    uint32_t crc = auvmpc_flash_store_crc32(0xFFFFFFFFu, hdr, 12u);
    while (done < len) {
        uint32_t n = len - done > sizeof chunk ? (uint32_t)sizeof chunk : len - done;
        if (!s->ops->read(s->ops->ctx, addr + AUVMPC_FLASH_STORE_HEADER + done, chunk, n)) {
            return false;
        }
        crc = auvmpc_flash_store_crc32(crc, chunk, n);
        done += n;
    }
    *crc_out = ~crc;
    return true;
}

/* Walk the records of sector k: the newest valid one into *best (when newer
 * than what it holds), and *end: the offset where erased room starts, or the
 * sector size when the walk met something it cannot step over. */
static void scan_sector(const auvmpc_flash_store_t *s, uint8_t k, auvmpc_flash_store_info_t *best, uint32_t *end)
{
    uint32_t off = 0u;
    *end = s->sector_size;
    while (off + AUVMPC_FLASH_STORE_HEADER <= s->sector_size) {
        uint8_t hdr[AUVMPC_FLASH_STORE_HEADER];
        uint32_t magic, seq, len, crc;
        if (!s->ops->read(s->ops->ctx, s->addr[k] + off, hdr, sizeof hdr)) {
            return;
        }
        magic = le32(&hdr[0]);
        seq = le32(&hdr[4]);
        len = le32(&hdr[8]);
        if (magic == ERASED_WORD) {
            *end = off;
            return;
        }
        if (magic != AUVMPC_FLASH_STORE_MAGIC || len > AUVMPC_FLASH_STORE_IMAGE_MAX ||
            off + AUVMPC_FLASH_STORE_HEADER + padded(len) > s->sector_size) {
            return; /* a header cut short or garbage: the rest of the sector is not used */
        }
        if (record_crc(s, s->addr[k] + off, hdr, len, &crc) && crc == le32(&hdr[12]) &&
            (!best->found || (int32_t)(seq - best->seq) > 0)) {
            best->found = true;
            best->sector = k;
            best->offset = off;
            best->seq = seq;
            best->len = len;
        }
        off += AUVMPC_FLASH_STORE_HEADER + padded(len);
    }
}

bool auvmpc_flash_store_find(const auvmpc_flash_store_t *s, auvmpc_flash_store_info_t *info)
{
    uint32_t end;
    uint8_t k;
    if (info == NULL) {
        return false;
    }
    memset(info, 0, sizeof *info);
    if (!store_ok(s)) {
        return false;
    }
    for (k = 0u; k < 2u; ++k) {
        scan_sector(s, k, info, &end);
    }
    return info->found;
}

bool auvmpc_flash_store_load(const auvmpc_flash_store_t *s, uint8_t *buf, size_t cap, size_t *len)
{
    auvmpc_flash_store_info_t info;
    if (buf == NULL || len == NULL || !auvmpc_flash_store_find(s, &info) || info.len > cap) {
        return false;
    }
    if (!s->ops->read(s->ops->ctx, s->addr[info.sector] + info.offset + AUVMPC_FLASH_STORE_HEADER, buf, info.len)) {
        return false;
    }
    *len = info.len;
    return true;
}

/* --------------------------------------------------------------- save */

static bool region_erased(const auvmpc_flash_store_t *s, uint8_t k, uint32_t off, uint32_t n)
{
    uint8_t chunk[64];
    uint32_t done = 0u, i;
    while (done < n) {
        uint32_t m = n - done > sizeof chunk ? (uint32_t)sizeof chunk : n - done;
        if (!s->ops->read(s->ops->ctx, s->addr[k] + off + done, chunk, m)) {
            return false;
        }
        for (i = 0u; i < m; ++i) {
            if (chunk[i] != 0xFFu) {
                return false;
            }
        }
        done += m;
    }
    return true;
}

/* Program a record at (k, off): the header first, then the payload. */
static bool write_record(const auvmpc_flash_store_t *s, uint8_t k, uint32_t off, uint32_t seq, const uint8_t *buf,
                         uint32_t len)
{
    uint8_t hdr[AUVMPC_FLASH_STORE_HEADER];
    uint32_t crc, i, addr = s->addr[k] + off;
    put_le32(&hdr[0], AUVMPC_FLASH_STORE_MAGIC);
    put_le32(&hdr[4], seq);
    put_le32(&hdr[8], len);
    crc = ~auvmpc_flash_store_crc32(auvmpc_flash_store_crc32(0xFFFFFFFFu, hdr, 12u), buf, len);
    put_le32(&hdr[12], crc);
    for (i = 0u; i < AUVMPC_FLASH_STORE_HEADER; i += 4u) {
        if (!s->ops->program(s->ops->ctx, addr + i, le32(&hdr[i]))) {
            return false;
        }
    }
    for (i = 0u; i < len; i += 4u) {
        uint8_t w[4] = { 0xFFu, 0xFFu, 0xFFu, 0xFFu };
        memcpy(w, &buf[i], len - i >= 4u ? 4u : len - i);
        if (!s->ops->program(s->ops->ctx, addr + AUVMPC_FLASH_STORE_HEADER + i, le32(w))) {
            return false;
        }
    }
    return true;
}

/* The newest valid record is now the one just written: its sequence number,
 * its length and its bytes (read back). Its place is not required: with
 * sequence numbers 2^31 apart the order is not total, and an earlier copy
 * of the same record may win. */
static bool written_ok(const auvmpc_flash_store_t *s, uint32_t seq, const uint8_t *buf, uint32_t len)
{
    auvmpc_flash_store_info_t info;
    uint8_t chunk[64];
    uint32_t done = 0u;
    if (!auvmpc_flash_store_find(s, &info) || info.seq != seq || info.len != len) {
        return false;
    }
    while (done < len) {
        uint32_t n = len - done > sizeof chunk ? (uint32_t)sizeof chunk : len - done;
        if (!s->ops->read(s->ops->ctx, s->addr[info.sector] + info.offset + AUVMPC_FLASH_STORE_HEADER + done, chunk,
                          n) ||
            memcmp(chunk, &buf[done], n) != 0) {
            return false;
        }
        done += n;
    }
    return true;
}

bool auvmpc_flash_store_save(auvmpc_flash_store_t *s, const uint8_t *buf, size_t len)
{
    auvmpc_flash_store_info_t info;
    uint32_t need, end = 0u, seq;
    uint8_t k;
    if (!store_ok(s) || len > AUVMPC_FLASH_STORE_IMAGE_MAX || (buf == NULL && len > 0u)) {
        return false;
    }
    need = AUVMPC_FLASH_STORE_HEADER + padded((uint32_t)len);
    memset(&info, 0, sizeof info);
    for (k = 0u; k < 2u; ++k) {
        uint32_t e;
        scan_sector(s, k, &info, &e);
        if (info.found && info.sector == k) {
            end = e;
        }
    }
    seq = info.found ? info.seq + 1u : 1u;
    /* Append after the newest record when its sector has erased room. */
    if (info.found && end + need <= s->sector_size && region_erased(s, info.sector, end, need) &&
        write_record(s, info.sector, end, seq, buf, (uint32_t)len) && written_ok(s, seq, buf, (uint32_t)len)) {
        return true;
    }
    /* Otherwise the other sector (only older records there), erased first;
     * with nothing valid anywhere, sector 0. */
    k = info.found ? (uint8_t)(info.sector ^ 1u) : 0u;
    if (!region_erased(s, k, 0u, s->sector_size) && !s->ops->erase(s->ops->ctx, s->snb[k])) {
        return false;
    }
    return write_record(s, k, 0u, seq, buf, (uint32_t)len) && written_ok(s, seq, buf, (uint32_t)len);
}

/* ------------------------------------------------ STM32F405 (RM0090) */

static void fl_hook(const auvmpc_stm32_flash_t *f)
{
    if (f->hook != NULL) {
        f->hook(f->hook_ctx);
    }
}

static bool fl_wait(const auvmpc_stm32_flash_t *f)
{
    uint32_t i;
    for (i = 0u; i < f->wait_max; ++i) {
        if ((f->regs->SR & AUVMPC_STM32_FLASH_SR_BSY) == 0u) {
            return true;
        }
        fl_hook(f);
    }
    return (f->regs->SR & AUVMPC_STM32_FLASH_SR_BSY) == 0u;
}

/* Unlock CR, wait until idle, clear the flags of an earlier operation. */
static bool fl_begin(auvmpc_stm32_flash_t *f)
{
    if ((f->regs->CR & AUVMPC_STM32_FLASH_CR_LOCK) != 0u) {
        f->regs->KEYR = AUVMPC_STM32_FLASH_KEY1;
        fl_hook(f);
        f->regs->KEYR = AUVMPC_STM32_FLASH_KEY2;
        fl_hook(f);
    }
    if ((f->regs->CR & AUVMPC_STM32_FLASH_CR_LOCK) != 0u || !fl_wait(f)) {
        return false; /* a wrong key sequence locks CR until the next reset */
    }
    f->regs->SR = AUVMPC_STM32_FLASH_SR_ERRORS | AUVMPC_STM32_FLASH_SR_EOP; /* rc_w1 */
    fl_hook(f);
    return true;
}

/* Wait for the end of the operation; false (SR kept in last_sr) on an error. */
static bool fl_end(auvmpc_stm32_flash_t *f)
{
    bool ok = fl_wait(f);
    uint32_t sr = f->regs->SR;
    if (!ok || (sr & AUVMPC_STM32_FLASH_SR_ERRORS) != 0u) {
        f->last_sr = sr;
        ok = false;
    }
    f->regs->SR = sr & (AUVMPC_STM32_FLASH_SR_ERRORS | AUVMPC_STM32_FLASH_SR_EOP);
    fl_hook(f);
    return ok;
}

static void fl_lock(const auvmpc_stm32_flash_t *f)
{
    f->regs->CR = AUVMPC_STM32_FLASH_CR_LOCK;
    fl_hook(f);
}

bool auvmpc_stm32_flash_sector(uint8_t snb, uint32_t *addr, uint32_t *size)
{
    uint32_t a, n;
    if (snb > 11u || addr == NULL || size == NULL) {
        return false;
    }
    if (snb < 4u) {
        a = 0x08000000u + 0x4000u * snb;
        n = 0x4000u;
    } else if (snb == 4u) {
        a = 0x08010000u;
        n = 0x10000u;
    } else {
        a = 0x08020000u + 0x20000u * (uint32_t)(snb - 5u);
        n = 0x20000u;
    }
    *addr = a;
    *size = n;
    return true;
}

/* The data cache may hold words read before an erase or a program (the
 * scan reads the room it then programs): reset it (DCRST works with DCEN
 * cleared), then restore DCEN as it was. */
static void dcache_reset(const auvmpc_stm32_flash_t *f)
{
    uint32_t acr = f->regs->ACR;
    f->regs->ACR = acr & ~AUVMPC_STM32_FLASH_ACR_DCEN;
    f->regs->ACR = (acr & ~AUVMPC_STM32_FLASH_ACR_DCEN) | AUVMPC_STM32_FLASH_ACR_DCRST;
    f->regs->ACR = acr & ~AUVMPC_STM32_FLASH_ACR_DCRST;
}

static bool stm32_read(void *ctx, uint32_t addr, uint8_t *buf, size_t len)
{
    const auvmpc_stm32_flash_t *f = (const auvmpc_stm32_flash_t *)ctx;
    size_t i;
    if (f == NULL || buf == NULL || addr < f->mem_addr) {
        return false;
    }
    for (i = 0u; i < len; ++i) {
        buf[i] = f->mem[addr - f->mem_addr + i];
    }
    return true;
}

static bool stm32_erase(void *ctx, uint8_t snb)
{
    auvmpc_stm32_flash_t *f = (auvmpc_stm32_flash_t *)ctx;
    bool ok;
    if (f == NULL || snb > 11u || !fl_begin(f)) {
        return false;
    }
    f->regs->CR = AUVMPC_STM32_FLASH_CR_PSIZE_X32 | AUVMPC_STM32_FLASH_CR_SER |
                  ((uint32_t)snb << AUVMPC_STM32_FLASH_CR_SNB_SHIFT);
    f->regs->CR |= AUVMPC_STM32_FLASH_CR_STRT;
    fl_hook(f);
    ok = fl_end(f);
    f->regs->CR &= ~(AUVMPC_STM32_FLASH_CR_SER | AUVMPC_STM32_FLASH_CR_SNB_MASK);
    dcache_reset(f);
    fl_lock(f);
    return ok;
}

static bool stm32_program(void *ctx, uint32_t addr, uint32_t word)
{
    auvmpc_stm32_flash_t *f = (auvmpc_stm32_flash_t *)ctx;
    volatile uint32_t *p;
    bool ok;
    if (f == NULL || (addr & 3u) != 0u || addr < f->mem_addr || !fl_begin(f)) {
        return false;
    }
    p = (volatile uint32_t *)(volatile void *)(f->mem + (addr - f->mem_addr));
    f->regs->CR = AUVMPC_STM32_FLASH_CR_PSIZE_X32 | AUVMPC_STM32_FLASH_CR_PG;
    *p = word;
    fl_hook(f);
    ok = fl_end(f);
    f->regs->CR &= ~AUVMPC_STM32_FLASH_CR_PG;
    dcache_reset(f);
    fl_lock(f);
    return ok && *p == word;
}

void auvmpc_stm32_flash_ops(auvmpc_flash_ops_t *ops, auvmpc_stm32_flash_t *ctx)
{
    if (ops == NULL) {
        return;
    }
    ops->read = stm32_read;
    ops->erase = stm32_erase;
    ops->program = stm32_program;
    ops->ctx = ctx;
}
