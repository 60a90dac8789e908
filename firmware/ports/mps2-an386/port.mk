# Board mps2-an386: ARM's MPS2 with the AN386 Cortex-M4F image, as QEMU's
# mps2-an386 machine models it (25 MHz, CMSDK UARTs and timers).
# docs/firmware-m4.md. Registry: mk/board.mk.
BOARDS += mps2-an386
BOARD_mps2-an386_DIR      := firmware/ports/mps2-an386
# The board's own files (vector table, bring-up, UART driver, storage) and the
# shared Cortex-M core, fault report and ring HAL of firmware/ports/common.
BOARD_mps2-an386_SRC      := $(addprefix firmware/ports/mps2-an386/,startup.c board.c uart.c hal_mps2.c) \
                             $(addprefix firmware/ports/common/,cortexm.c hal_uart.c fmt.c)
BOARD_mps2-an386_MAIN     := firmware/ports/mps2-an386/main_app.c firmware/ports/common/mcu_hooks.c
BOARD_mps2-an386_APP_EXCLUDE :=
BOARD_mps2-an386_LD       := firmware/ports/mps2-an386/mps2_an386.ld
BOARD_mps2-an386_CLOCK_HZ := 25000000
# Receive rings of 512 B (board_common.h's default 1 KiB): more than the largest
# MAVLink frame (280 B) and, at 115200 baud, 44 ms of bytes, twice the
# longest control step measured (the cold first one, about 555 000
# instructions = 22 ms at 25 MHz); under QEMU a full ring is back-pressure.
# A test image's BOARD_EXTRA_CFLAGS may set its own size.
BOARD_mps2-an386_CFLAGS   := -DAUVMPC_SMOKE_HAVE_MPC -DAUVMPC_PORT_ESC_REPORTS_LATE \
                             $(if $(filter -DAUVMPC_BOARD_RX_RING=%,$(BOARD_EXTRA_CFLAGS)),,-DAUVMPC_BOARD_RX_RING=512u)
BOARD_mps2-an386_MAP      :=
# flash < 116 KiB (112 KiB until DO_CHANGE_SPEED was taken anywhere in a
# mission, +432 B, 312 B were left), static RAM < 48 KiB, stack < 4 KiB. (Until the state
# estimator, the ground-station face, the presets and the thruster-fault
# logic the image kept within 96 KiB of flash; with them it is about
# 106 KiB after the behaviour-neutral savings of docs/firmware-m4.md
# "Flash", which says what 96 KiB would cost. The board has 4 MiB of code
# SRAM, the STM32F405 768 KiB of code flash: the limit is ours, raised with
# the features and kept tight so that growth shows. Static RAM is back
# within 48 KiB with the 512-byte receive rings above.)
BOARD_mps2-an386_LIMITS   := --max-flash 118784 --max-ram 49152 --max-stack 4096
BOARD_mps2-an386_QEMU     := mps2-an386
