/*
 * The STM32F405 image as QEMU 7.2's netduinoplus2 can run it: the same
 * objects and sections as stm32f405.ld (stm32f405_sections.ld), but QEMU
 * 7.2 maps no CCM at 0x10000000 (an access there is a bus fault) and maps
 * 192 KiB of SRAM from 0x20000000 instead of 128 KiB. The region that holds
 * the CCM's contents on the part (the stack and the controller's hot data)
 * is therefore placed at 0x20020000, right above the part's 128 KiB, where
 * QEMU has RAM. Same code, same instruction counts; only those addresses
 * differ. docs/firmware-stm32.md.
 */
ENTRY(auvmpc_isr_reset)

AUVMPC_STACK_SIZE = DEFINED(AUVMPC_STACK_SIZE) ? AUVMPC_STACK_SIZE : 8K;

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 768K
    CCM   (rw)  : ORIGIN = 0x20020000, LENGTH = 64K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 124K
    EMUSTORE (rw) : ORIGIN = 0x2001F000, LENGTH = 4K  /* the parameter image under emulation */
}

INCLUDE stm32f405_sections.ld
