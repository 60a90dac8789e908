/*
 * Linker script of the auvmpc firmware for the MPS2 AN386 (QEMU mps2-an386).
 *
 * Memory map (ARM AN386 / QEMU hw/arm/mps2.c):
 *   0x00000000  ZBT SSRAM1, 4 MiB: code memory (the "flash"). Reset reads the
 *               vector table at 0. The last 8 KiB hold the parameter storage (two 4 KiB pages).
 *   0x20000000  ZBT SSRAM2/3, 4 MiB: data. From the bottom: a 256-byte MPU
 *               guard, the main stack (grows down towards the guard), .data,
 *               .bss. No heap.
 */
ENTRY(auvmpc_isr_reset)

AUVMPC_STACK_SIZE = DEFINED(AUVMPC_STACK_SIZE) ? AUVMPC_STACK_SIZE : 4K;

MEMORY
{
    CODE    (rx)  : ORIGIN = 0x00000000, LENGTH = 4M - 8K
    STORAGE (rw)  : ORIGIN = 0x003FE000, LENGTH = 8K
    RAM     (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

SECTIONS
{
    .text :
    {
        KEEP(*(.auvmpc_vectors))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > CODE

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
    .ARM.exidx :
    {
        __exidx_start = .;
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
        __exidx_end = .;
    } > CODE

    .auvmpc_stack (NOLOAD) :
    {
        . = ALIGN(256);
        auvmpc_ld_stack_guard = .;
        . += 256;
        auvmpc_ld_stack_bottom = .;
        . += AUVMPC_STACK_SIZE;
        . = ALIGN(8);
        auvmpc_ld_stack_top = .;
    } > RAM

    .data :
    {
        . = ALIGN(4);
        auvmpc_ld_data_start = .;
        *(.data .data.*)
        . = ALIGN(4);
        auvmpc_ld_data_end = .;
    } > RAM AT > CODE
    auvmpc_ld_data_load = LOADADDR(.data);

    .bss (NOLOAD) :
    {
        . = ALIGN(4);
        auvmpc_ld_bss_start = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(4);
        auvmpc_ld_bss_end = .;
    } > RAM

    /* The storage area is no section at all, only an address: a section
     * (even NOLOAD) would get a program header, and QEMU would zero the area
     * at every reset and refuse to preload it (-device loader). */
    auvmpc_ld_storage_start = ORIGIN(STORAGE);
    auvmpc_ld_storage_size = LENGTH(STORAGE);

    /DISCARD/ : { *(.ARM.attributes.discard) }
}
