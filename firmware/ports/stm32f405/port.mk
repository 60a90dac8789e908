# Board stm32f405: an STM32F405 thruster controller (168 MHz Cortex-M4F,
# 1 MiB flash, 128 KiB SRAM + 64 KiB CCM); QEMU's netduinoplus2 runs it.
# docs/firmware-stm32.md. Registry: mk/board.mk.
BOARDS += stm32f405
BOARD_stm32f405_DIR      := firmware/ports/stm32f405
# The board's own files (vector table, bring-up, USART driver, storage), the
# flash store, and the shared Cortex-M core, fault report and ring HAL of
# firmware/ports/common.
BOARD_stm32f405_SRC      := $(addprefix firmware/ports/stm32f405/,startup.c board.c usart.c hal_stm32.c) \
                            firmware/drivers/stm32/flash_store.c \
                            $(addprefix firmware/ports/common/,cortexm.c hal_uart.c)
BOARD_stm32f405_MAIN     := firmware/ports/stm32f405/main_app.c firmware/ports/common/mcu_hooks.c
# The thruster link runs over the SLCAN seam on USART2 (firmware/app/can_slcan.c)
# until the bxCAN driver implements the seam; that board variant then lists
# can_slcan.c here and the driver in SRC.
BOARD_stm32f405_APP_EXCLUDE :=
BOARD_stm32f405_LD       := firmware/ports/stm32f405/stm32f405.ld
# (both scripts INCLUDE stm32f405_sections.ld)
BOARD_stm32f405_CLOCK_HZ := 168000000
BOARD_stm32f405_CFLAGS   := -Ifirmware/drivers/stm32 -DAUVMPC_PORT_MAY_BE_EMULATED
# Flash 0x08000000 (768 KiB for code: the last two 128 KiB sectors are the
# parameter store's); SRAM 0x20000000 128 KiB and CCM 0x10000000 64 KiB;
# SysTick (the poll watchdog) pre-empts the USART handlers. The flash store's
# fl_hook calls a host register model's step through a pointer that is NULL
# on the part (flash_store.h): no target in this image.
BOARD_stm32f405_MAP      := --code-range 0x08000000:0x080C0000 --ram-range 0x20000000:0x20020000 \
                            --ram-range 0x10000000:0x10010000 --ram-range 0x20020000:0x20030000 \
                            --preempting auvmpc_isr_systick --no-indirect fl_hook
# flash < 768 KiB, static RAM < 184 KiB (SRAM + CCM less the 8 KiB stack region), stack < 8 KiB
BOARD_stm32f405_LIMITS   := --max-flash 786432 --max-ram 188416 --max-stack 8192
BOARD_stm32f405_QEMU     := netduinoplus2
# QEMU 7.2's netduinoplus2 maps no CCM: its image puts the CCM's contents at
# 0x20020000 (QEMU maps 192 KiB of SRAM there); stm32f405_qemu.ld.
BOARD_stm32f405_QEMU_LD  := firmware/ports/stm32f405/stm32f405_qemu.ld
