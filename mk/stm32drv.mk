# STM32F405 peripheral drivers (firmware/drivers/stm32: the bxCAN driver and
# the flash parameter store; docs/firmware-stm32-drivers.md), tested on the
# host against register-level models.
#
#   make stm32drv-check   everything below (in C_CHECKS)
#   make stm32drv-tests   the cmocka tests under ASan/UBSan
#   make stm32drv-arm     the drivers compiled for the Cortex-M4F (-Werror, float)
#
# The cmocka tests tests/c/test_bxcan.c and tests/c/test_flash_store.c are
# also CORE_TESTS (mk/core.mk's wildcard): that rule builds each per
# precision under ASan/UBSan, linked with the core library, and core-tests
# runs them. What they link besides (the drivers, the bxCAN model) is added
# here as prerequisites of those binaries (the rule links $^), and their
# include directories as target-specific flags of their objects.

STM32DRV_DIR   := firmware/drivers/stm32
STM32DRV_SRC   := $(STM32DRV_DIR)/bxcan.c $(STM32DRV_DIR)/flash_store.c
STM32DRV_INC   := -Ifirmware/app -I$(STM32DRV_DIR)

stm32drv_link_bxcan       := tests/c/bxcan_model.c $(STM32DRV_DIR)/bxcan.c
stm32drv_link_flash_store := $(STM32DRV_DIR)/flash_store.c
STM32DRV_TESTS := bxcan flash_store

define stm32drv_test
$(BUILD)/tests/$(2)/test_$(1): $(call obj_of,san-$(2),$(stm32drv_link_$(1)))
$(call obj_of,san-$(2),tests/c/test_$(1).c tests/c/bxcan_model.c): CFG_san-$(2) += $(STM32DRV_INC)
endef
$(foreach t,$(STM32DRV_TESTS),$(eval $(call stm32drv_test,$(t),double)))
$(foreach t,$(STM32DRV_TESTS),$(eval $(call stm32drv_test,$(t),float)))

STM32DRV_TEST_BINS := $(foreach t,$(STM32DRV_TESTS),$(BUILD)/tests/double/test_$(t))

# The drivers on the Cortex-M4F (mk/core.mk's arm-float: ARM_CFLAGS, float)
# and on the host with -O2 (host-double), as libraries for the symbol check.
stm32drv_lib = $(BUILD)/stm32drv/$(1)/libauvmpc_stm32drv.a
define stm32drv_config
$(call stm32drv_lib,$(1)): $(call obj_of,$(1),$(STM32DRV_SRC))
	@mkdir -p $$(@D) && rm -f $$@
	$(call cfg_ar,$(1)) rcs $$@ $$^
endef
$(foreach c,arm-float host-double,$(eval $(call stm32drv_config,$(c))))
STM32DRV_LIBS := $(call stm32drv_lib,arm-float) $(call stm32drv_lib,host-double)

# DroneCAN frames through the driver and the model, built with the
# firmware's DroneCAN code (tests/python/test_bxcan_dronecan.py runs it and
# decodes its output with the `dronecan` package).
STM32DRV_DC_BIN := $(BUILD)/stm32drv/bxcan_dc_frames
STM32DRV_DC_SRC := tests/c/bxcan_dc_frames.c tests/c/bxcan_dc_build.c tests/c/bxcan_model.c
$(call obj_of,host-double,$(STM32DRV_DC_SRC)): CFG_host-double += $(STM32DRV_INC)
$(STM32DRV_DC_BIN): $(call obj_of,host-double,$(STM32DRV_DC_SRC)) $(call stm32drv_lib,host-double) \
                    $(call can_lib,host-double) $(call core_lib,host-double)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lm -o $@

.PHONY: stm32drv-check stm32drv-tests stm32drv-arm stm32drv-nm stm32drv-cppcheck stm32drv-dc
stm32drv-tests: $(STM32DRV_TEST_BINS)
	@set -e; for t in $^; do echo "== $$t"; ASAN_OPTIONS=detect_leaks=1 $$t; done

stm32drv-arm: $(call stm32drv_lib,arm-float)
	$(ARM_SIZE) -t $<

stm32drv-nm: $(STM32DRV_LIBS)
	@bash tools/check_symbols.sh $(STM32DRV_LIBS) -- $(FORBIDDEN_SYMS)

stm32drv-cppcheck: | $(STAMPS)/sysdeps
	cppcheck --quiet --error-exitcode=1 --enable=warning,performance,portability \
	  --std=c99 --inline-suppr $(STM32DRV_INC) $(STM32DRV_SRC)

stm32drv-dc: $(STM32DRV_DC_BIN)

stm32drv-check: stm32drv-tests stm32drv-arm stm32drv-nm stm32drv-cppcheck stm32drv-dc

C_CHECKS += stm32drv-check

# The flash store's decoder and save under libFuzzer (tests/fuzz/
# fuzz_flash_store.c), one more harness of mk/fuzz.mk's: in fuzz-build,
# fuzz-smoke (make test: FUZZ_SMOKE_S seconds) and the fuzz campaign.
fuzz_src_flash_store := $(STM32DRV_DIR)/flash_store.c
fuzz_cov_flash_store := $(STM32DRV_DIR)/flash_store.c
$(eval $(call fuzz_harness,flash_store))
STM32DRV_FUZZ_OBJS := $(foreach f,san cov,$(FUZZ_DIR)/obj-$(f)/tests/fuzz/fuzz_flash_store.o \
                        $(FUZZ_DIR)/obj-$(f)/$(STM32DRV_DIR)/flash_store.o)
$(STM32DRV_FUZZ_OBJS): FUZZ_INC += -I$(STM32DRV_DIR)
$(STM32DRV_FUZZ_OBJS): $(STM32DRV_DIR)/flash_store.h
FUZZ_NAMES += flash_store
FUZZ_BINS  += $(FUZZ_DIR)/flash_store
fuzz-build fuzz-smoke: $(FUZZ_DIR)/flash_store
fuzz: $(FUZZ_DIR)/flash_store $(FUZZ_DIR)/cov/flash_store
