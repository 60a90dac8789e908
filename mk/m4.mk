# Cortex-M4F firmware for the MPS2 AN386 board (QEMU mps2-an386): port in
# firmware/ports/mps2-an386, linked with the core's arm-float library
# (mk/core.mk; compiled with -fstack-usage / -fcallgraph-info so that the
# footprint report covers it), footprint report and limits check. See
# docs/firmware-m4.md.
#
#   make firmware   build/mps2-an386/auvmpc-fw.elf (+ .bin, .map, footprint)
#   make m4-smoke   build/mps2-an386/auvmpc-smoke.elf (the port's smoke app)
#
# The firmware ELF is the smoke app until the application exists: once
# firmware/app/app.c is there (M4_WITH_APP=1, or force 0/1 on the command
# line) it is the application of mk/fw.mk ($(FW_APP_SRC), its includes
# $(FW_INC) with the mavgen headers, built first through $(FW_MAVLINK_H)) with
# the port's main_app.c. The smoke ELF is always built, for the port's tests.

M4_PORT   := firmware/ports/mps2-an386
M4_DIR    := $(BUILD)/mps2-an386
M4_LD     := $(M4_PORT)/mps2_an386.ld
M4_ELF    := $(M4_DIR)/auvmpc-fw.elf
M4_SMOKE  := $(M4_DIR)/auvmpc-smoke.elf
ARM_OBJCOPY ?= arm-none-eabi-objcopy
ARM_OBJDUMP ?= arm-none-eabi-objdump

M4_PORT_SRC := $(M4_PORT)/startup.c $(M4_PORT)/board.c $(M4_PORT)/uart.c $(M4_PORT)/fmt.c $(M4_PORT)/hal_mps2.c
M4_WITH_APP ?= $(if $(wildcard firmware/app/app.c),1,0)
ifeq ($(M4_WITH_APP),1)
M4_APP_SRC   = $(FW_APP_SRC) $(M4_PORT)/main_app.c
M4_APP_INC   = $(FW_INC)
M4_APP_DEPS  = $(FW_MAVLINK_H)
else
M4_APP_SRC   = $(M4_PORT)/smoke_main.c
M4_APP_INC   =
M4_APP_DEPS  =
endif

# The port's and the app's objects: the core's arm-float configuration
# (ARM_CFLAGS with the stack and call-graph output of the footprint report,
# mk/core.mk) plus the port's defines and include directories. The core
# itself is the arm-float library.
M4_CFLAGS  = $(ARM_CFLAGS) $(ARM_REPORT) -DAUVMPC_HAL_COST_CLOCK_HZ=25000000u \
             -Ifirmware/include -I$(M4_PORT) -Ifirmware/app $(M4_APP_INC) \
             $(if $(CORE_SRC),-DAUVMPC_SMOKE_HAVE_MPC)
M4_LDFLAGS := $(ARM_FLAGS) -T $(M4_LD) -nostartfiles --specs=nano.specs \
              -Wl,--gc-sections -Wl,--emit-relocs -Wl,--fatal-warnings -Wl,--no-warn-rwx-segments
M4_LIBS    := -lm -lc -lgcc

# One object directory that mirrors the source tree, so that one pattern rule
# serves the core, the port and the application; lists are expanded late
# (.SECONDEXPANSION) because mk/fw.mk's FW_APP_SRC may take parts from
# fragments included after this one.
M4_OBJ       = $(patsubst %.c,$(M4_DIR)/obj/%.o,$(1))
M4_CORE_OBJ  = $(call obj_of,arm-float,$(CORE_SRC))
M4_CORE_LIB  = $(call core_lib,arm-float)
m4_core_whole = -Wl,--whole-archive $(M4_CORE_LIB) -Wl,--no-whole-archive
M4_PORT_OBJ  = $(call M4_OBJ,$(M4_PORT_SRC))
M4_SMOKE_OBJ = $(call M4_OBJ,$(M4_PORT)/smoke_main.c)
M4_APP_OBJ   = $(call M4_OBJ,$(M4_APP_SRC))

.SECONDEXPANSION:
$(M4_DIR)/obj/%.o: %.c Makefile mk/core.mk mk/m4.mk $$(M4_APP_DEPS) | $(STAMPS)/sysdeps
	@mkdir -p $(@D)
	$(ARM_CC) $(M4_CFLAGS) $(DEPFLAGS) -c $< -o $@

# Link, then .bin and the footprint report next to the ELF. The core library
# goes in whole (--whole-archive; --gc-sections drops what is unused), so its
# members are laid out in their order, as the objects were before it was a
# library: the same image. --emit-relocs only
# keeps the relocations in the ELF (for the stack bound's indirect calls); the
# loaded image and the .bin are the same without it.
define m4_link
	$(ARM_CC) $(M4_LDFLAGS) -Wl,-Map=$(basename $@).map $(filter %.o,$^) $(m4_core_whole) $(M4_LIBS) -o $@
	$(ARM_OBJCOPY) -O binary $@ $(basename $@).bin
	python3 $(M4_PORT)/tools/footprint.py --elf $@ --objdump $(ARM_OBJDUMP) \
	  --objs $(filter %.o,$^) $(M4_CORE_OBJ) --json $(basename $@).footprint.json > $(basename $@).footprint.txt
	@cat $(basename $@).footprint.txt
endef

$(M4_ELF): $$(M4_PORT_OBJ) $$(M4_APP_OBJ) $$(M4_CORE_LIB) $(M4_LD) $(M4_PORT)/tools/footprint.py
	$(m4_link)
$(M4_SMOKE): $$(M4_PORT_OBJ) $$(M4_SMOKE_OBJ) $$(M4_CORE_LIB) $(M4_LD) $(M4_PORT)/tools/footprint.py
	$(m4_link)

# The firmware with a 0.1 ms poll watchdog: a control step (the cold first
# one about 0.5 M instructions, 0.5 ms under -icount shift=0; the median
# about 0.3 M) then looks like a stuck solver, which the PIL tests use to
# check that the watchdog's fault report stops a hil_sim run with that report
# (tests/python/test_pil.py).
M4_WD_ELF := $(M4_DIR)/auvmpc-fw-wd100us.elf
$(M4_DIR)/obj-wd/main_app.o: $(M4_PORT)/main_app.c Makefile mk/core.mk mk/m4.mk $$(M4_APP_DEPS) | $(STAMPS)/sysdeps
	@mkdir -p $(@D)
	$(ARM_CC) $(M4_CFLAGS) $(DEPFLAGS) -DAUVMPC_PORT_POLL_TIMEOUT_US=100u -c $< -o $@
$(M4_WD_ELF): $$(M4_PORT_OBJ) $$(filter-out %/main_app.o,$$(M4_APP_OBJ)) $(M4_DIR)/obj-wd/main_app.o $$(M4_CORE_LIB) $(M4_LD)
	$(ARM_CC) $(M4_LDFLAGS) $(filter %.o,$^) $(m4_core_whole) $(M4_LIBS) -o $@

.PHONY: m4-smoke m4-footprint m4-wd
firmware: $(M4_ELF)
m4-smoke: $(M4_SMOKE)
m4-wd: $(M4_WD_ELF)

# The limits of issue 6: flash < 96 KiB, static RAM < 48 KiB, stack < 4 KiB;
# also no heap/stdio symbol in the linked image.
M4_LIMITS := --max-flash 98304 --max-ram 49152 --max-stack 4096
m4-footprint: $(M4_ELF) $(M4_SMOKE)
	python3 $(M4_PORT)/tools/footprint.py --elf $(M4_ELF) --objdump $(ARM_OBJDUMP) $(M4_LIMITS) \
	  --objs $(M4_PORT_OBJ) $(M4_APP_OBJ) $(M4_CORE_OBJ) --forbid $(FORBIDDEN_SYMS)
	python3 $(M4_PORT)/tools/footprint.py --elf $(M4_SMOKE) --objdump $(ARM_OBJDUMP) $(M4_LIMITS) \
	  --objs $(M4_PORT_OBJ) $(M4_SMOKE_OBJ) $(M4_CORE_OBJ) --forbid $(FORBIDDEN_SYMS)

C_CHECKS += m4-footprint
