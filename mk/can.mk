# CAN thruster link of the firmware application (firmware/app/dronecan.*,
# slcan.*): warning-free builds on the host and the Cortex-M4F, no heap or
# stdio symbols, cppcheck, a cmocka robustness test under ASan/UBSan, and the
# cffi test module that tests/python/test_dronecan.py and test_slcan.py load
# (they rebuild it themselves when it is stale; `make can-ffi` does it ahead).

CAN_SRC := firmware/app/dronecan.c firmware/app/slcan.c
CAN_HDR := firmware/app/dronecan.h firmware/app/slcan.h firmware/include/auvmpc/config.h
CAN_INC := -Ifirmware/include -Ifirmware/app

can_cc_host := $(HOST_CC) $(WARN) $(OPT) $(CAN_INC)
can_cc_arm  := $(ARM_CC) $(ARM_FLAGS) $(WARN) -Os -ffunction-sections -fdata-sections $(CAN_INC) -DAUVMPC_SINGLE_PRECISION
can_ar_host := ar
can_ar_arm  := arm-none-eabi-ar

define can_variant
$(BUILD)/can/$(1)/%.o: firmware/app/%.c $(CAN_HDR) | $(STAMPS)/sysdeps
	@mkdir -p $$(@D)
	$$(can_cc_$(1)) -c $$< -o $$@
$(BUILD)/can/$(1)/libauvmpc_can.a: $(patsubst firmware/app/%.c,$(BUILD)/can/$(1)/%.o,$(CAN_SRC))
	@rm -f $$@
	$$(can_ar_$(1)) rcs $$@ $$^
endef
$(foreach v,host arm,$(eval $(call can_variant,$(v))))

CAN_LIBS := $(BUILD)/can/host/libauvmpc_can.a $(BUILD)/can/arm/libauvmpc_can.a

CAN_TEST_BIN := $(BUILD)/tests/app/test_can_robust
$(CAN_TEST_BIN): tests/app/test_can_robust.c $(CAN_SRC) $(CAN_HDR) firmware/src/util.c | $(STAMPS)/sysdeps
	@mkdir -p $(@D)
	$(HOST_CC) $(WARN) $(SAN) $(CAN_INC) $< $(CAN_SRC) firmware/src/util.c -lcmocka -o $@

.PHONY: can can-tests can-nm can-cppcheck can-ffi can-check
can: $(CAN_LIBS)

can-tests: $(CAN_TEST_BIN)
	ASAN_OPTIONS=detect_leaks=1 $(CAN_TEST_BIN)

can-nm: $(CAN_LIBS)
	@bash tools/check_symbols.sh $(CAN_LIBS) -- $(FORBIDDEN_SYMS)

can-cppcheck: | $(STAMPS)/sysdeps
	cppcheck --quiet --error-exitcode=1 --enable=warning,performance,portability \
	  --std=c99 --inline-suppr $(CAN_INC) $(CAN_SRC)

can-ffi: $(STAMPS)/venv
	$(PY) tests/app/can_ffi.py

can-check: can can-tests can-nm can-cppcheck

C_CHECKS += can-check
