/**
 * @file flash_store.h
 * @brief Parameter storage of the STM32F405 in two flash sectors used
 *        alternately, so that a reset or a power loss at any instant of a
 *        save leaves the old image or the new one, never a mix and never
 *        nothing when something valid existed. It implements what hal.h's
 *        auvmpc_hal_storage_load()/save() promise (the board wraps them).
 *
 * Sectors: by default 10 and 11 of the STM32F405 (128 KB each at
 * 0x080C0000 and 0x080E0000), the last 256 KB of its 1 MB flash, which the
 * board's linker script leaves out of the code region (its FLASH region is
 * the first 768 KB). Any other pair can be configured
 * (auvmpc_flash_store_sectors()): sectors 1 and 2 (16 KB at 0x08004000 and
 * 0x08008000) erase four times faster but need a code region that skips
 * them (docs/firmware-stm32-drivers.md weighs the two).
 *
 * Records (32-bit words, programmed x32): magic, sequence number, length in
 * bytes, CRC-32 over those three words and the payload, then the payload
 * padded to a word with 0xFF. A sector holds records one after the other;
 * a save appends to the sector that holds the newest valid record when its
 * erased room suffices, otherwise erases the other sector (which holds only
 * older records) and writes there. The newest valid record of both sectors
 * (sequence numbers compared modulo 2^32) is the image. Nothing is ever
 * erased or overwritten that holds the newest valid record, so a cut at any
 * word program or during an erase leaves it readable.
 *
 * The medium is reached through auvmpc_flash_ops_t: on the part the RM0090
 * program/erase sequence (auvmpc_stm32_flash_ops, below); on the host a
 * flash model that can cut a save anywhere (tests/c/test_flash_store.c).
 *
 * Memory: caller-owned structs, no heap; every loop is bounded by the sector
 * size or by a wait bound. A save blocks for its erase when it needs one (a
 * 128 KB sector: typically 1 s, at most 2 s; 16 KB: at most 0.5 s; the CPU
 * stalls on flash reads meanwhile) and its programming
 * (about 16 us a word): call it only on a parameter change, disarmed.
 */
#ifndef AUVMPC_FLASH_STORE_H
#define AUVMPC_FLASH_STORE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/** Operations on the flash medium (addresses are the part's addresses). */
typedef struct {
    /** Copy len bytes at addr into buf. @return false on failure. */
    bool (*read)(void *ctx, uint32_t addr, uint8_t *buf, size_t len);
    /** Erase sector number snb (every byte 0xFF). @return false on failure. */
    bool (*erase)(void *ctx, uint8_t snb);
    /** Program one 32-bit word at addr (word-aligned, erased before).
     *  @return false on failure (programming error, verify mismatch). */
    bool (*program)(void *ctx, uint32_t addr, uint32_t word);
    void *ctx;
} auvmpc_flash_ops_t;

/** Default sectors: numbers, addresses and size (RM0090 sectors 10, 11). */
#define AUVMPC_FLASH_STORE_SNB_A 10u
#define AUVMPC_FLASH_STORE_SNB_B 11u
#define AUVMPC_FLASH_STORE_ADDR_A 0x080C0000u
#define AUVMPC_FLASH_STORE_ADDR_B 0x080E0000u
#define AUVMPC_FLASH_STORE_SECTOR_SIZE 131072u

/** Largest image, bytes (hal.h's AUVMPC_HAL_STORAGE_MAX). */
#define AUVMPC_FLASH_STORE_IMAGE_MAX 2048u
/** Record header, bytes. */
#define AUVMPC_FLASH_STORE_HEADER 16u
/** Record magic ("PRM1"). */
#define AUVMPC_FLASH_STORE_MAGIC 0x314D5250u

/** A store: the medium and its two sectors. */
typedef struct {
    const auvmpc_flash_ops_t *ops;
    uint32_t addr[2];     /**< base address of each sector */
    uint8_t snb[2];       /**< sector number of each (FLASH_CR SNB) */
    uint32_t sector_size; /**< bytes of each sector (multiple of 4, >= one largest record) */
} auvmpc_flash_store_t;

/** Where the newest valid record is. */
typedef struct {
    bool found;
    uint8_t sector;   /**< 0 or 1 */
    uint32_t offset;  /**< of its header in the sector */
    uint32_t seq;
    uint32_t len;
} auvmpc_flash_store_info_t;

/** A store on the default sectors (10 and 11) through ops. O(1). */
void auvmpc_flash_store_default(auvmpc_flash_store_t *s, const auvmpc_flash_ops_t *ops);

/** A store on two given sectors (numbers for the erase, base addresses, the
 *  size of each: the smaller of the two if they differ). O(1). */
void auvmpc_flash_store_sectors(auvmpc_flash_store_t *s, const auvmpc_flash_ops_t *ops, uint8_t snb_a,
                                uint32_t addr_a, uint8_t snb_b, uint32_t addr_b, uint32_t size);

/**
 * Find the newest valid record (magic, length within the image maximum and
 * the sector, CRC) of both sectors.
 * @return false when there is none (erased, corrupt) or s is unusable.
 * Cost O(sector bytes) reads and CRC. Memory: a 64-byte stack buffer.
 */
bool auvmpc_flash_store_find(const auvmpc_flash_store_t *s, auvmpc_flash_store_info_t *info);

/**
 * Load the newest image (hal.h's auvmpc_hal_storage_load()).
 * @return false when there is no valid image or it does not fit cap.
 * Cost as auvmpc_flash_store_find() plus the copy.
 */
bool auvmpc_flash_store_load(const auvmpc_flash_store_t *s, uint8_t *buf, size_t cap, size_t *len);

/**
 * Save an image as a new record with the next sequence number (hal.h's
 * auvmpc_hal_storage_save()): appended after the newest record when that
 * sector has erased room, else in the other sector after erasing it; then
 * the newest valid record must be the one written, its bytes read back.
 * @return false when len > AUVMPC_FLASH_STORE_IMAGE_MAX, buf is NULL with
 *         len > 0, or the medium failed (the previous image stays).
 * Cost: one sector erase at most, (16 + len) / 4 word programs, three scans.
 */
bool auvmpc_flash_store_save(auvmpc_flash_store_t *s, const uint8_t *buf, size_t len);

/** CRC-32 (IEEE 802.3, reflected, poly 0xEDB88320) continued over len bytes;
 *  start with 0xFFFFFFFF, finish with ~. O(8 len). */
uint32_t auvmpc_flash_store_crc32(uint32_t crc, const uint8_t *p, size_t len);

/* ------------------------------------------- STM32F405 flash interface */

/** The embedded flash interface registers (RM0090, FLASH at 0x40023C00). */
typedef struct {
    uint32_t ACR;     /**< 0x00 access control (latency, caches) */
    uint32_t KEYR;    /**< 0x04 key */
    uint32_t OPTKEYR; /**< 0x08 option key */
    uint32_t SR;      /**< 0x0C status */
    uint32_t CR;      /**< 0x10 control */
    uint32_t OPTCR;   /**< 0x14 option control */
} auvmpc_stm32_flash_regs_t;

#define AUVMPC_STM32_FLASH_BASE 0x40023C00u
#define AUVMPC_STM32_FLASH_KEY1 0x45670123u
#define AUVMPC_STM32_FLASH_KEY2 0xCDEF89ABu
/* SR */
#define AUVMPC_STM32_FLASH_SR_EOP (1u << 0)
#define AUVMPC_STM32_FLASH_SR_OPERR (1u << 1)
#define AUVMPC_STM32_FLASH_SR_WRPERR (1u << 4)
#define AUVMPC_STM32_FLASH_SR_PGAERR (1u << 5)
#define AUVMPC_STM32_FLASH_SR_PGPERR (1u << 6)
#define AUVMPC_STM32_FLASH_SR_PGSERR (1u << 7)
#define AUVMPC_STM32_FLASH_SR_BSY (1u << 16)
#define AUVMPC_STM32_FLASH_SR_ERRORS                                                                  \
    (AUVMPC_STM32_FLASH_SR_OPERR | AUVMPC_STM32_FLASH_SR_WRPERR | AUVMPC_STM32_FLASH_SR_PGAERR |    \
     AUVMPC_STM32_FLASH_SR_PGPERR | AUVMPC_STM32_FLASH_SR_PGSERR)
/* CR */
#define AUVMPC_STM32_FLASH_CR_PG (1u << 0)
#define AUVMPC_STM32_FLASH_CR_SER (1u << 1)
#define AUVMPC_STM32_FLASH_CR_SNB_SHIFT 3u
#define AUVMPC_STM32_FLASH_CR_SNB_MASK (0xFu << 3)
#define AUVMPC_STM32_FLASH_CR_PSIZE_X32 (2u << 8)
#define AUVMPC_STM32_FLASH_CR_PSIZE_MASK (3u << 8)
#define AUVMPC_STM32_FLASH_CR_STRT (1u << 16)
#define AUVMPC_STM32_FLASH_CR_LOCK (1u << 31)
/* ACR */
#define AUVMPC_STM32_FLASH_ACR_DCEN (1u << 10)
#define AUVMPC_STM32_FLASH_ACR_DCRST (1u << 12)

/** Context of the STM32 operations. */
typedef struct {
    volatile auvmpc_stm32_flash_regs_t *regs; /**< FLASH interface */
    volatile uint8_t *mem;  /**< where address mem_addr is mapped: the part's own flash */
    uint32_t mem_addr;      /**< address of mem[0] (0x08000000 on the part) */
    uint32_t wait_max;      /**< iterations of each BSY wait (an erase needs the most) */
    void (*hook)(void *hook_ctx); /**< NULL on the part; a host model's step */
    void *hook_ctx;
    uint32_t last_sr;       /**< SR error bits of the last failed operation */
} auvmpc_stm32_flash_t;

/**
 * The STM32F405/407 sector map (RM0090, 1 MB parts): sectors 0-3 of 16 KB
 * from 0x08000000, 4 of 64 KB, 5-11 of 128 KB.
 * @return false for a sector number above 11. O(1).
 */
bool auvmpc_stm32_flash_sector(uint8_t snb, uint32_t *addr, uint32_t *size);

/**
 * The RM0090 sequences, ctx an auvmpc_stm32_flash_t: unlock (KEYR keys when
 * CR.LOCK), wait BSY, clear stale SR flags; erase: CR = PSIZE x32 | SER |
 * SNB, then STRT, wait BSY, check OPERR/WRPERR/PGAERR/PGPERR/PGSERR; program:
 * CR = PSIZE x32 | PG, the word written at its address, wait BSY, check
 * errors; after either the data cache is reset (DCRST, DCEN restored) so that
 * no stale word is read, and a program is read back; then
 * CR.LOCK again. Cost: the hardware's (erase: 16 KB up to 0.5 s, 128 KB
 * up to 2 s; word: ~16 us); waits bounded by wait_max. Fills ops for ctx. O(1).
 */
void auvmpc_stm32_flash_ops(auvmpc_flash_ops_t *ops, auvmpc_stm32_flash_t *ctx);

#endif /* AUVMPC_FLASH_STORE_H */
