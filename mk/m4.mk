# The mps2-an386 board's extras (the board itself is built by the registry,
# mk/board.mk with firmware/ports/mps2-an386/port.mk): the port's smoke app,
# the firmware with a short poll watchdog, and the limits check of both.
# See docs/firmware-m4.md.
#
#   make firmware   build/mps2-an386/auvmpc-fw.elf (+ .bin, .hex, .map, footprint)
#   make m4-smoke   build/mps2-an386/auvmpc-smoke.elf (the port's smoke app)

M4_PORT   := $(BOARD_mps2-an386_DIR)
M4_DIR    := $(BUILD)/mps2-an386
M4_LD     := $(BOARD_mps2-an386_LD)
M4_ELF    := $(call board_elf,mps2-an386)
M4_SMOKE  := $(M4_DIR)/auvmpc-smoke.elf

M4_PORT_OBJ  = $(call board_port_obj,mps2-an386)
M4_APP_OBJ   = $(call board_app_obj,mps2-an386)
M4_SMOKE_OBJ = $(call board_obj,mps2-an386,$(M4_PORT)/smoke_main.c)
M4_CORE_OBJ  = $(BOARD_CORE_OBJ)

$(M4_SMOKE): $$(M4_PORT_OBJ) $$(M4_SMOKE_OBJ) $$(BOARD_CORE_LIB) $(M4_LD) $(FOOTPRINT)
	$(call board_link,mps2-an386)

# The firmware with a 0.1 ms poll watchdog: a control step (the cold first
# one about 0.5 M instructions, 0.5 ms under -icount shift=0; the median
# about 0.3 M) then looks like a stuck solver, which the PIL tests use to
# check that the watchdog's fault report stops a hil_sim run with that report
# (tests/python/test_pil.py). The shared main loop (fw_main.c) holds the
# timeout.
M4_WD_ELF := $(M4_DIR)/auvmpc-fw-wd100us.elf
$(M4_DIR)/obj-wd/fw_main.o: firmware/ports/common/fw_main.c Makefile mk/core.mk mk/m4.mk $$(FW_MAVLINK_H) | $(STAMPS)/sysdeps
	@mkdir -p $(@D)
	$(ARM_CC) $(call board_cflags,mps2-an386) $(DEPFLAGS) -DAUVMPC_PORT_POLL_TIMEOUT_US=100u -c $< -o $@
$(M4_WD_ELF): $$(M4_PORT_OBJ) $$(filter-out %/fw_main.o,$$(M4_APP_OBJ)) $(M4_DIR)/obj-wd/fw_main.o $$(BOARD_CORE_LIB) $(M4_LD)
	$(ARM_CC) $(BOARD_LDFLAGS) -T $(M4_LD) $(filter %.o,$^) $(board_core_whole) $(BOARD_LIBS) -o $@

.PHONY: m4-smoke m4-footprint m4-wd
m4-smoke: $(M4_SMOKE)
m4-wd: $(M4_WD_ELF)

# The board's limits (port.mk) on the firmware and on the smoke app.
m4-footprint: mps2-an386-footprint $(M4_SMOKE)
	python3 $(FOOTPRINT) --elf $(M4_SMOKE) --objdump $(ARM_OBJDUMP) $(BOARD_mps2-an386_LIMITS) \
	  --objs $(M4_PORT_OBJ) $(M4_SMOKE_OBJ) $(M4_CORE_OBJ) --forbid $(FORBIDDEN_SYMS)

C_CHECKS += m4-footprint
