/*
 * Sections of the auvmpc firmware on the STM32F405, shared by the image for
 * the part (stm32f405.ld) and the one for QEMU 7.2's netduinoplus2
 * (stm32f405_qemu.ld), which differ only in where the CCM region lies.
 * Included by them; not a linker script on its own.
 */
SECTIONS
{
    .text :
    {
        KEEP(*(.auvmpc_vectors))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
    .ARM.exidx :
    {
        __exidx_start = .;
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
        __exidx_end = .;
    } > FLASH

    .auvmpc_stack (NOLOAD) :
    {
        auvmpc_ld_stack_guard = .;
        . += 256;
        auvmpc_ld_stack_bottom = .;
        . += AUVMPC_STACK_SIZE;
        . = ALIGN(8);
        auvmpc_ld_stack_top = .;
    } > CCM

    .ccm_bss (NOLOAD) :
    {
        . = ALIGN(4);
        auvmpc_ld_ccm_bss_start = .;
        *libauvmpc.a:*(.bss .bss.* COMMON)
        *app.o(.bss .bss.*)
        *app_*.o(.bss .bss.*)
        *can_link.o(.bss .bss.*)
        *fw_main.o(.bss .bss.*)
        . = ALIGN(4);
        auvmpc_ld_ccm_bss_end = .;
    } > CCM

    .data :
    {
        . = ALIGN(4);
        auvmpc_ld_data_start = .;
        *(.data .data.*)
        . = ALIGN(4);
        auvmpc_ld_data_end = .;
    } > RAM AT > FLASH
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

    /* The emulation's parameter image (hal_stm32.c) is no section, only an
       address: a section would put an ELF segment there, which QEMU's loader
       zero-fills over the image its runner preloads (and refuses as an
       overlap); the start-up code does not zero it either. */
    auvmpc_ld_emu_store = ORIGIN(EMUSTORE);
    auvmpc_ld_emu_store_size = LENGTH(EMUSTORE);

    /DISCARD/ : { *(.ARM.attributes.discard) }
}
