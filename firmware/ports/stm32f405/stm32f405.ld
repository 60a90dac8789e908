/*
 * Linker script of the auvmpc firmware for the STM32F405 (RM0090 memory map).
 *
 *   0x08000000  flash, 1 MiB: vector table, code, constants, .data's image.
 *               (Sectors 10 and 11, the last 256 KiB, are left free for the
 *               two-sector parameter store.)
 *   0x10000000  CCM, 64 KiB, core-coupled: the CPU's D-bus only, no DMA.
 *               From the bottom: a 256-byte MPU guard, the main stack, then
 *               the controller's hot data: the zero-initialised statics of
 *               the core library (libauvmpc.a: QP and condensing work areas)
 *               and of the application's context (app*.o, can_link.o),
 *               which no DMA stream ever reads or writes.
 *   0x20000000  SRAM1+2, 128 KiB: .data and the remaining .bss, among them
 *               the USART rings (what a DMA-driven driver would touch).
 *               Its top 4 KiB (0x2001F000) hold the parameter image when
 *               the board runs under emulation (hal_stm32.c; not zeroed at
 *               start, so that QEMU's runner can preload and save it); the
 *               part keeps its parameters in the flash store instead.
 */
ENTRY(auvmpc_isr_reset)

AUVMPC_STACK_SIZE = DEFINED(AUVMPC_STACK_SIZE) ? AUVMPC_STACK_SIZE : 8K;

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 768K
    CCM   (rw)  : ORIGIN = 0x10000000, LENGTH = 64K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 124K
    EMUSTORE (rw) : ORIGIN = 0x2001F000, LENGTH = 4K  /* the parameter image under emulation */
}

INCLUDE stm32f405_sections.ld
