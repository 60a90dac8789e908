# Board stm32f405-can: the stm32f405 board with the thruster link on its
# bxCAN controller (CAN1, 1 Mbit/s, PB8/PB9) instead of SLCAN on USART2:
# the image for a thruster controller on a real DroneCAN bus. Same port
# sources as stm32f405 plus the bxCAN driver and its seam file; the app's
# SLCAN seam (can_slcan.c) left out. QEMU models no CAN, so this variant is
# built and checked (footprint, stack bound) but flown only on a part.
# docs/firmware-stm32.md. Registry: mk/board.mk. (Recursive variables: this
# file is read before stm32f405's, whose values it takes.)
BOARDS += stm32f405-can
BOARD_stm32f405-can_DIR      = firmware/ports/stm32f405
BOARD_stm32f405-can_SRC      = $(BOARD_stm32f405_SRC) firmware/ports/stm32f405/can_bxcan.c \
                                firmware/drivers/stm32/bxcan.c
BOARD_stm32f405-can_MAIN     = $(BOARD_stm32f405_MAIN)
BOARD_stm32f405-can_APP_EXCLUDE = firmware/app/can_slcan.c
BOARD_stm32f405-can_LD       = $(BOARD_stm32f405_LD)
BOARD_stm32f405-can_CLOCK_HZ = $(BOARD_stm32f405_CLOCK_HZ)
BOARD_stm32f405-can_CFLAGS   = $(BOARD_stm32f405_CFLAGS) -DAUVMPC_BOARD_BXCAN
# The driver's hook calls a host register model's step; NULL on the part.
BOARD_stm32f405-can_MAP      = $(BOARD_stm32f405_MAP) --no-indirect hook
BOARD_stm32f405-can_LIMITS   = $(BOARD_stm32f405_LIMITS)
BOARD_stm32f405-can_QEMU     =
BOARD_stm32f405-can_QEMU_LD  =
