/*
 * firmware/app/hal.h's storage on the stm32f405 board. The streams (USART1
 * MAVLink, USART2 SLCAN: the CAN frame seam is firmware/app/can_slcan.c on
 * top of it), the clocks (the cost clock: core cycles at 168 MHz) and the
 * MAVLink peer are the shared ring HAL's over board.h
 * (firmware/ports/common/hal_uart.c).
 *
 * Storage: on the part, the two-sector flash store
 * (firmware/drivers/stm32/flash_store.[ch]: sectors 10 and 11 used
 * alternately, records with a sequence number and CRC) through the RM0090
 * sequences. Under emulation (QEMU's flash is ROM and its flash interface
 * reads 0) a RAM image stands in, which QEMU's runner keeps in a file
 * across runs (--storage). A save that
 * erases stalls the CPU up to 2 s: the poll watchdog is held meanwhile and
 * the IWDG's window (about 4 s) covers it; the board clock loses the stall.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>
#include <string.h>

#include "hal.h"
#include "board.h"
#include "flash_store.h"

/* ---- storage: the flash store on the part, a RAM image under emulation ---- */
/* The emulation's image: at the linker's auvmpc_ld_emu_store (the top 4 KiB
 * of SRAM, 0x2001F000), which the start-up code does not zero, so that QEMU's
 * runner (qemu_run.py) can preload it from a file before the reset and save
 * it when QEMU ends: the parameters then survive a restart as on the part.
 * magic marks an image written by a save (QEMU's RAM starts zeroed); len
 * beyond the image is no image. The application checks its own record. */
#define AUVMPC_EMU_MAGIC 0x45535450u /* "PTSE" */
#if AUVMPC_HAL_STORAGE_MAX + 8u > 4096u
#error "hal_stm32: the emulation's parameter image does not fit the linker's 4 KiB EMUSTORE"
#endif
typedef struct {
    uint32_t magic;
    uint32_t len;
    uint8_t data[AUVMPC_HAL_STORAGE_MAX];
} auvmpc_emu_image_t;
extern auvmpc_emu_image_t auvmpc_ld_emu_store; /* the linker script's address */
#define auvmpc_emu_image auvmpc_ld_emu_store

static auvmpc_stm32_flash_t auvmpc_flash;
static auvmpc_flash_ops_t auvmpc_flash_ops;
static auvmpc_flash_store_t auvmpc_store;
static bool auvmpc_store_ready;

/* What hal.h's auvmpc_hal_storage_info() reports (below). */
static auvmpc_hal_storage_info_t auvmpc_hal_info = { 0u, 0u, true, true, "" };

static auvmpc_flash_store_t *auvmpc_hal_store(void)
{
    if (!auvmpc_store_ready) {
        auvmpc_flash.regs = (volatile auvmpc_stm32_flash_regs_t *)(uintptr_t)AUVMPC_STM32_FLASH_BASE;
        auvmpc_flash.mem = (volatile uint8_t *)(uintptr_t)0x08000000u;
        auvmpc_flash.mem_addr = 0x08000000u;
        auvmpc_flash.wait_max = 50000000u; /* BSY polls: a 128 KB erase is at most 2 s */
        auvmpc_flash.hook = NULL;
        auvmpc_flash.hook_ctx = NULL;
        auvmpc_stm32_flash_ops(&auvmpc_flash_ops, &auvmpc_flash);
        auvmpc_flash_store_default(&auvmpc_store, &auvmpc_flash_ops); /* sectors 10 and 11 */
        auvmpc_store_ready = true;
    }
    return &auvmpc_store;
}

bool auvmpc_hal_storage_load(uint8_t *buf, size_t cap, size_t *len)
{
    if (buf == NULL || len == NULL) {
        return false;
    }
    if (!auvmpc_board_emulated()) {
        const bool found = auvmpc_flash_store_load(auvmpc_hal_store(), buf, cap, len);
        auvmpc_hal_info.copies_valid = found ? 1u : 0u;
        return found;
    }
    if (auvmpc_emu_image.magic != AUVMPC_EMU_MAGIC || auvmpc_emu_image.len > AUVMPC_HAL_STORAGE_MAX
        || auvmpc_emu_image.len > cap) {
        return false;
    }
    memcpy(buf, auvmpc_emu_image.data, auvmpc_emu_image.len);
    *len = auvmpc_emu_image.len;
    return true;
}

bool auvmpc_hal_storage_save(const uint8_t *buf, size_t len)
{
    bool ok;
    uint32_t held;
    if ((buf == NULL && len > 0u) || len > AUVMPC_HAL_STORAGE_MAX) {
        return false;
    }
    if (!auvmpc_board_emulated()) {
        held = auvmpc_board_watchdog_hold();
        ok = auvmpc_flash_store_save(auvmpc_hal_store(), buf, len);
        auvmpc_board_watchdog_release(held);
        auvmpc_hal_info.writable = ok;
        auvmpc_hal_info.reason = ok ? "" : "flash store: save failed";
        return ok;
    }
    auvmpc_emu_image.magic = 0u; /* a restart in the middle: no image, not half of one */
    if (len > 0u) {
        memcpy(auvmpc_emu_image.data, buf, len);
    }
    auvmpc_emu_image.len = (uint32_t)len;
    auvmpc_emu_image.magic = AUVMPC_EMU_MAGIC;
    return true;
}

/* ---- hal.h's storage health and peer functions (docs/reliability.md) ----
 * The flash store keeps records in two sectors used alternately: what it
 * knows of a damaged record is not reported here (copies_bad stays 0), only
 * whether the last load found an image and whether the last save worked. */

void auvmpc_hal_storage_info(auvmpc_hal_storage_info_t *out)
{
    *out = auvmpc_hal_info;
}
