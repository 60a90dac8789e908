# Board registry: every firmware/ports/<board>/port.mk names one Cortex-M
# board (its sources, main, linker script, clock, memory map and limits) and
# these rules build any of them the same way. docs/firmware-m4.md,
# docs/firmware-stm32.md.
#
#   make firmware                      build/$(BOARD)/auvmpc-fw.elf (+ .bin .hex .map, footprint)
#   make firmware BOARD=stm32f405      the same for another board
#   make <board>-fw                    one board's image, whatever BOARD is
#   make <board>-footprint             its limits check (flash, static RAM, stack bound, no heap/stdio)
#
# A port.mk appends its name to BOARDS and sets, for BOARD_<name>_...:
#   DIR       the port's folder (its headers and linker scripts; a variant
#             of a board may name the board's)
#   SRC       the port's sources (startup, board, drivers, hal), not its main
#   MAIN      the file with main() and the hooks of the shared main loop
#             (firmware/ports/common/fw_main.h)
#   APP_EXCLUDE  app sources the board leaves out (a board with a CAN
#             controller driver leaves out the SLCAN seam, can_slcan.c)
#   LD        linker script
#   CLOCK_HZ  core clock = the cost clock (AUVMPC_HAL_COST_CLOCK_HZ)
#   CFLAGS    extra compiler flags of the port and app objects
#   MAP       footprint.py's memory map (--code-range, --ram-range, --preempting)
#   LIMITS    footprint.py's limits (--max-flash, --max-ram, --max-stack)
#   QEMU      the qemu-system-arm machine that runs the image (-M), if any
#   QEMU_LD   a linker script for the image that machine runs, when it maps
#             memory differently from the part (stm32f405: QEMU 7.2 has no
#             CCM): build/<board>/auvmpc-fw-qemu.elf, the same objects

BOARD ?= mps2-an386
BOARDS :=
include $(sort $(wildcard firmware/ports/*/port.mk))
ifeq ($(filter $(BOARD),$(BOARDS)),)
$(error BOARD=$(BOARD): not a board of firmware/ports/*/port.mk (expected one of: $(BOARDS)))
endif

ARM_OBJCOPY ?= arm-none-eabi-objcopy
ARM_OBJDUMP ?= arm-none-eabi-objdump
FOOTPRINT   := firmware/ports/mps2-an386/tools/footprint.py
BOARD_COMMON_SRC := firmware/ports/common/fw_main.c firmware/ports/common/fmt.c firmware/ports/common/rt_helpers.c

board_elf      = $(BUILD)/$(1)/auvmpc-fw.elf
board_obj      = $(patsubst %.c,$(BUILD)/$(1)/obj/%.o,$(2))
board_app_src  = $(filter-out $(BOARD_$(1)_APP_EXCLUDE),$(FW_APP_SRC)) $(BOARD_COMMON_SRC) $(BOARD_$(1)_MAIN)
board_port_obj = $(call board_obj,$(1),$(BOARD_$(1)_SRC))
board_app_obj  = $(call board_obj,$(1),$(call board_app_src,$(1)))
# The port's and the app's objects: the core's arm-float configuration
# (ARM_CFLAGS with the stack and call-graph output of the footprint report,
# mk/core.mk), the board's cost clock, defines and include directories. The
# core itself is the arm-float library.
board_cflags   = $(ARM_CFLAGS) $(ARM_REPORT) -DAUVMPC_HAL_COST_CLOCK_HZ=$(BOARD_$(1)_CLOCK_HZ)u \
                 -Ifirmware/include -I$(BOARD_$(1)_DIR) -Ifirmware/ports/common -Ifirmware/app $(FW_INC) \
                 $(BOARD_$(1)_CFLAGS) $(BOARD_EXTRA_CFLAGS)
# BOARD_EXTRA_CFLAGS (command line only, with another BUILD directory): a
# test image, e.g. receive rings smaller than one frame
# (-DAUVMPC_BOARD_RX_RING=128u) to drive the drivers' full-ring path.
BOARD_EXTRA_CFLAGS ?=
BOARD_LDFLAGS  := $(ARM_FLAGS) -nostartfiles --specs=nano.specs -Wl,--gc-sections -Wl,--emit-relocs \
                  -Wl,--fatal-warnings -Wl,--no-warn-rwx-segments
BOARD_LIBS     := -lm -lc -lgcc
BOARD_CORE_LIB  = $(call core_lib,arm-float)
BOARD_CORE_OBJ  = $(call obj_of,arm-float,$(CORE_SRC))
board_core_whole = -Wl,--whole-archive $(BOARD_CORE_LIB) -Wl,--no-whole-archive

# The ELF that QEMU runs: the -qemu link when the board has one.
board_qemu_elf = $(if $(BOARD_$(1)_QEMU_LD),$(BUILD)/$(1)/auvmpc-fw-qemu.elf,$(call board_elf,$(1)))

# board_link(board[, linker script]): link, then .bin, .hex and the footprint report next to
# the ELF. The core library goes in whole (--whole-archive; --gc-sections
# drops what is unused), so its members are laid out in their order.
# --emit-relocs only keeps the relocations in the ELF (for the stack bound's
# indirect calls); the loaded image is the same without it.
define board_link
	$(ARM_CC) $(BOARD_LDFLAGS) -L $(BOARD_$(1)_DIR) -T $(or $(2),$(BOARD_$(1)_LD)) -Wl,-Map=$(basename $@).map $(filter %.o,$^) \
	  $(board_core_whole) $(BOARD_LIBS) -o $@
	$(ARM_OBJCOPY) -O binary $@ $(basename $@).bin
	$(ARM_OBJCOPY) -O ihex $@ $(basename $@).hex
	python3 $(FOOTPRINT) --elf $@ --objdump $(ARM_OBJDUMP) $(BOARD_$(1)_MAP) \
	  --objs $(filter %.o,$^) $(BOARD_CORE_OBJ) --json $(basename $@).footprint.json > $(basename $@).footprint.txt
	@cat $(basename $@).footprint.txt
endef

# One object directory per board that mirrors the source tree; lists are
# expanded late (.SECONDEXPANSION) because FW_APP_SRC may take parts from
# fragments included after this one.
.SECONDEXPANSION:
define board_rules
$(BUILD)/$(1)/obj/%.o: %.c Makefile mk/core.mk mk/board.mk firmware/ports/$(1)/port.mk $$$$(FW_MAVLINK_H) | $(STAMPS)/sysdeps
	@mkdir -p $$(@D)
	$(ARM_CC) $$(call board_cflags,$(1)) $(DEPFLAGS) -c $$< -o $$@
$(call board_elf,$(1)): $$$$(call board_port_obj,$(1)) $$$$(call board_app_obj,$(1)) $$$$(BOARD_CORE_LIB) \
                        $(BOARD_$(1)_LD) $(FOOTPRINT)
	$$(call board_link,$(1))
$(if $(BOARD_$(1)_QEMU_LD),$(call board_qemu_elf,$(1)): $$$$(call board_port_obj,$(1)) $$$$(call board_app_obj,$(1)) \
    $$$$(BOARD_CORE_LIB) $(BOARD_$(1)_LD) $(BOARD_$(1)_QEMU_LD) $(FOOTPRINT)
	$$(call board_link,$(1),$(BOARD_$(1)_QEMU_LD)))
.PHONY: $(1)-fw $(1)-footprint
$(1)-fw: $(call board_elf,$(1)) $(call board_qemu_elf,$(1))
$(1)-footprint: $(call board_elf,$(1))
	python3 $(FOOTPRINT) --elf $(call board_elf,$(1)) --objdump $(ARM_OBJDUMP) $(BOARD_$(1)_MAP) \
	  $(BOARD_$(1)_LIMITS) --objs $$(call board_port_obj,$(1)) $$(call board_app_obj,$(1)) $$(BOARD_CORE_OBJ) \
	  --forbid $(FORBIDDEN_SYMS)
endef
$(foreach b,$(BOARDS),$(eval $(call board_rules,$(b))))

firmware: $(call board_elf,$(BOARD)) $(call board_qemu_elf,$(BOARD))

# Every board's image builds (-Werror) and keeps its limits in make test.
C_CHECKS += $(foreach b,$(BOARDS),$(b)-footprint)
